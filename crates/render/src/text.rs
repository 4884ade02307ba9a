//! Text helpers shared by the figures and the 3-D view: compact, stable number formatting and
//! colour validation.

use crate::error::RenderError;

/// `v` with `decimals` decimals, trailing zeros trimmed and no `-0` (stable, compact output).
pub(crate) fn trimmed(v: f64, decimals: usize) -> String {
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

/// `text` (a whole SVG document, or escaped HTML text) with every [`unprintable`] character
/// written as its visible Rust escape (`\u{1b}` for ESC), as the terminal messages show it: a
/// name or path from a file cannot make the output ill-formed or hide text in it.
pub(crate) fn printable(text: String) -> String {
    if !text.chars().any(unprintable) {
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
