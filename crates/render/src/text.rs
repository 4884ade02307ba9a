//! Text helpers shared by the figures and the 3-D view: compact, stable number formatting and
//! colour validation.

use crate::error::RenderError;

/// `v` with `decimals` decimals, trailing zeros trimmed and no `-0` (stable, compact output).
pub(crate) fn trimmed(v: f64, decimals: usize) -> String {
    fast_trimmed(v, decimals).unwrap_or_else(|| exact_trimmed(v, decimals))
}

/// [`trimmed`] through `format!` (the exact decimal expansion of `v`, rounded half to even).
fn exact_trimmed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s.as_str()
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// [`exact_trimmed`] by integer arithmetic, where that is provably the same: `|v · 10^decimals|`
/// is below 1e9 (so the computed product is within 1e-7 of the exact one) and more than 1e-6
/// from a rounding tie, so both round to the same integer. `None` otherwise (the caller formats exactly).
fn fast_trimmed(v: f64, decimals: usize) -> Option<String> {
    const POWERS: [f64; 7] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6];
    let scale = *POWERS.get(decimals)?;
    let x = v * scale;
    if x.is_nan() || x.abs() >= 1e9 {
        return None;
    }
    let floor = x.floor();
    if (x - floor - 0.5).abs() < 1e-6 {
        return None;
    }
    // In range and not a tie: the rounded value is exact in an i64.
    let n = x.round() as i64;
    if n == 0 {
        return Some("0".to_string());
    }
    let digits = n.unsigned_abs().to_string();
    let (int, frac) = if digits.len() > decimals {
        digits.split_at(digits.len() - decimals)
    } else {
        ("", digits.as_str())
    };
    let frac = frac.trim_end_matches('0');
    let mut out = String::with_capacity(digits.len() + decimals + 3);
    if n < 0 {
        out.push('-');
    }
    out.push_str(if int.is_empty() { "0" } else { int });
    if !frac.is_empty() {
        out.push('.');
        // Leading zeros of the fraction when `v` has fewer significant digits than decimals.
        let zeros = decimals.saturating_sub(digits.len());
        for _ in 0..zeros {
            out.push('0');
        }
        out.push_str(frac);
    }
    Some(out)
}

/// A pixel coordinate: two decimals, trimmed.
pub(crate) fn trimmed_px(v: f64) -> String {
    trimmed(v, 2)
}

/// `colour` (`#rgb` or `#rrggbb`) as lower-case `#rrggbb`, or [`RenderError::BadColour`] naming
/// the `kind` and `name` of the item it was given for.
pub(crate) fn check_colour(
    kind: &'static str,
    name: &str,
    colour: &str,
) -> Result<String, RenderError> {
    let bad = || RenderError::BadColour {
        kind,
        name: name.to_string(),
        colour: colour.to_string(),
    };
    let hex = colour.strip_prefix('#').ok_or_else(bad)?;
    if !hex.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let hex = hex.to_ascii_lowercase();
    match hex.len() {
        3 => Ok(hex.chars().fold(String::from("#"), |mut s, c| {
            s.push(c);
            s.push(c);
            s
        })),
        6 => Ok(format!("#{hex}")),
        _ => Err(bad()),
    }
}

/// Whether `c` may not appear raw in the SVG and HTML outputs: the control characters other
/// than tab, line feed and carriage return (C0, which XML 1.0 forbids even as character
/// references, DEL and C1), and the non-characters U+FFFE and U+FFFF.
fn unprintable(c: char) -> bool {
    (c.is_control() && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{fffe}' | '\u{ffff}')
}

/// Whether `text` holds an [`unprintable`] character, by its UTF-8 bytes (a whole document
/// is scanned, so not char by char): the C0 controls but tab, line feed and carriage return
/// and DEL are single bytes; C1 (U+0080–U+009F) is 0xC2 then 0x80–0x9F; U+FFFE and U+FFFF are
/// 0xEF 0xBF 0xBE/0xBF. In UTF-8, 0xC2 and 0xEF are only ever lead bytes.
fn has_unprintable(text: &str) -> bool {
    let b = text.as_bytes();
    b.iter().enumerate().any(|(i, &c)| match c {
        b'\t' | b'\n' | b'\r' => false,
        0x00..=0x1f | 0x7f => true,
        0xc2 => matches!(b.get(i + 1), Some(0x80..=0x9f)),
        0xef => b.get(i + 1) == Some(&0xbf) && matches!(b.get(i + 2), Some(0xbe | 0xbf)),
        _ => false,
    })
}

/// `text` (a whole SVG document, or escaped HTML text) with every [`unprintable`] character
/// written as its visible Rust escape (`\u{1b}` for ESC), as the terminal messages show it: a
/// name or path from a file cannot make the output ill-formed or hide text in it.
pub(crate) fn printable(text: String) -> String {
    if !has_unprintable(&text) {
        return text;
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if unprintable(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The byte scan finds exactly the texts with an unprintable character.
    #[test]
    fn the_byte_scan_agrees_with_the_char_test() {
        let samples = [
            "plain",
            "θ — 5° × 2",
            "a\tb\nc\r",
            "\u{1b}",
            "x\u{7f}",
            "\u{80}",
            "\u{9f}y",
            "\u{a0}",
            "\u{fffe}",
            "\u{ffff}",
            "\u{fffd}",
            "\u{ef}\u{bf}",
            "é\u{85}",
        ];
        for s in samples {
            assert_eq!(has_unprintable(s), s.chars().any(unprintable), "{s:?}");
        }
        for c in (0u32..0x3_0000).filter_map(char::from_u32) {
            let s = format!("a{c}b");
            assert_eq!(has_unprintable(&s), unprintable(c), "{:x}", c as u32);
        }
    }

    #[test]
    fn control_characters_become_visible_escapes() {
        assert_eq!(printable("plain <a>".into()), "plain <a>");
        assert_eq!(
            printable("a\u{1b}]0;x\u{7}b\tc\nd\u{7f}\u{9b}\u{fffe}".into()),
            "a\\u{1b}]0;x\\u{7}b\tc\nd\\u{7f}\\u{9b}\\u{fffe}"
        );
    }

    #[test]
    fn numbers_are_trimmed_and_never_minus_zero() {
        assert_eq!(trimmed(1.5, 2), "1.5");
        assert_eq!(trimmed(2.0, 2), "2");
        assert_eq!(trimmed(-0.0001, 2), "0");
        assert_eq!(trimmed(0.12345, 4), "0.1235");
        assert_eq!(trimmed(10.0, 0), "10");
        assert_eq!(trimmed(0.05, 2), exact_trimmed(0.05, 2));
        assert_eq!(trimmed(-0.0042, 3), "-0.004");
        assert_eq!(trimmed(0.0042, 6), "0.0042");
    }

    /// The integer path gives exactly what `format!` gives, ties and huge values included.
    #[test]
    fn the_fast_path_equals_the_exact_formatting() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let specials = [
            0.0,
            -0.0,
            0.005,
            0.015,
            0.125,
            -0.125,
            2.675,
            1e-7,
            -1e-7,
            0.5,
            -0.5,
            1.5,
            1e8,
            1e11,
            -3e12,
            1e300,
            f64::NAN,
            f64::INFINITY,
        ];
        for decimals in 0..=7 {
            for &v in &specials {
                assert_eq!(
                    trimmed(v, decimals),
                    exact_trimmed(v, decimals),
                    "{v} {decimals}"
                );
            }
            for _ in 0..20_000 {
                let r = next();
                // Pixel-like values, values on a 1/1000 grid (ties) and raw bit patterns.
                let v = match r % 3 {
                    0 => ((r >> 8) % 2_000_000) as f64 / 997.0 - 1000.0,
                    1 => ((r >> 8) % 200_000) as f64 / 1000.0 - 100.0,
                    _ => f64::from_bits(r),
                };
                assert_eq!(
                    trimmed(v, decimals),
                    exact_trimmed(v, decimals),
                    "{v:e} {decimals}"
                );
            }
        }
    }

    #[test]
    fn colours_are_normalised_or_refused() {
        assert_eq!(
            check_colour("mesh", "m", "#AbC").ok().as_deref(),
            Some("#aabbcc")
        );
        assert_eq!(
            check_colour("mesh", "m", "#102030").ok().as_deref(),
            Some("#102030")
        );
        for bad in ["red", "#12", "#12345g", "102030"] {
            assert!(check_colour("mesh", "m", bad).is_err(), "{bad}");
        }
    }
}
