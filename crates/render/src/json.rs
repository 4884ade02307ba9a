//! JSON for inline `<script type="application/json">` elements: serde_json with strings that
//! cannot end the element and numbers rounded to a stated grid.

use serde::Serialize;
use serde::ser::SerializeSeq;
use serde_json::ser::Formatter;
use std::io;

/// `value` as compact JSON that is safe as the text of an HTML `<script>` element: `<`, `>`
/// and `&` inside strings are written as `\u003c`, `\u003e`, `\u0026` (so no `</script`,
/// `<!--` or markup can appear in the text), and so are U+2028, U+2029, DEL, the C1 controls
/// and U+FFFE/U+FFFF (serde_json escapes the C0 controls).
///
/// The values given here are plain structs, sequences and finite numbers, which serde_json
/// always serializes; should it fail anyway, the result is `null` (the page then reports that
/// it has no data) rather than a panic.
pub(crate) fn script_json<T: Serialize>(value: &T) -> String {
    let mut out = Vec::with_capacity(16 * 1024);
    let mut ser = serde_json::Serializer::with_formatter(&mut out, ScriptSafe);
    if value.serialize(&mut ser).is_err() {
        return "null".to_string();
    }
    // serde_json writes UTF-8 (it escapes nothing into invalid bytes); lossless here.
    String::from_utf8_lossy(&out).into_owned()
}

/// serde_json's compact format with HTML-significant characters in strings escaped.
struct ScriptSafe;

impl Formatter for ScriptSafe {
    fn write_string_fragment<W: ?Sized + io::Write>(
        &mut self,
        writer: &mut W,
        fragment: &str,
    ) -> io::Result<()> {
        let mut start = 0;
        for (i, c) in fragment.char_indices() {
            let escaped = match c {
                '<' | '>' | '&' | '\u{2028}' | '\u{2029}' => format!("\\u{:04x}", u32::from(c)),
                // DEL, the C1 controls and the non-characters U+FFFE/U+FFFF, which an HTML
                // page may not hold raw (serde_json escapes the C0 controls itself).
                '\u{7f}'..='\u{9f}' | '\u{fffe}' | '\u{ffff}' => {
                    format!("\\u{:04x}", u32::from(c))
                }
                _ => continue,
            };
            writer.write_all(&fragment.as_bytes()[start..i])?;
            writer.write_all(escaped.as_bytes())?;
            start = i + c.len_utf8();
        }
        writer.write_all(&fragment.as_bytes()[start..])
    }
}

/// `v` rounded to a multiple of `1 / scale` (e.g. `scale = 1e4`: 0.1 mm), never `-0`.
pub(crate) fn round(v: f64, scale: f64) -> f64 {
    // Adding +0.0 turns -0.0 into +0.0 and leaves every other value alone.
    (v * scale).round() / scale + 0.0
}

/// Points written as one flat array `[x0, y0, z0, x1, …]`, each rounded to `1 / scale`.
pub(crate) struct FlatPoints<'a, const N: usize> {
    /// The points.
    pub points: &'a [[f64; N]],
    /// The grid: values are rounded to multiples of `1 / scale`.
    pub scale: f64,
}

impl<const N: usize> Serialize for FlatPoints<'_, N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(N * self.points.len()))?;
        for &v in self.points.iter().flatten() {
            seq.serialize_element(&round(v, self.scale))?;
        }
        seq.end()
    }
}

/// Index triples written as one flat array `[a0, b0, c0, a1, …]`.
pub(crate) struct FlatIndices<'a>(pub &'a [[u32; 3]]);

impl Serialize for FlatIndices<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().flatten())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn strings_cannot_close_the_script_element() {
        let s = script_json(&"a</script>\"\\\n\u{1}<!-- & \u{2028}");
        assert_eq!(
            s,
            r#""a\u003c/script\u003e\"\\\n\u0001\u003c!-- \u0026 \u2028""#
        );
        let back: String = serde_json::from_str(&s).unwrap();
        assert_eq!(back, "a</script>\"\\\n\u{1}<!-- & \u{2028}");
    }

    #[test]
    fn del_c1_controls_and_non_characters_are_escaped() {
        let text = "a\u{7f}\u{80}\u{9b}\u{9f}\u{a0}\u{fffe}\u{ffff}\u{1b}";
        let s = script_json(&text);
        // U+00A0 (no-break space) is not a control: it stays.
        assert_eq!(
            s,
            "\"a\\u007f\\u0080\\u009b\\u009f\u{a0}\\ufffe\\uffff\\u001b\""
        );
        let back: String = serde_json::from_str(&s).unwrap();
        assert_eq!(back, text);
    }

    #[test]
    fn numbers_round_to_the_grid_without_negative_zero() {
        let v = [0.12345678, 1.0, -0.00001, -2.5, 0.3, 1e-7];
        let s = script_json(&v.map(|x| round(x, 1e4)));
        assert_eq!(s, "[0.1235,1.0,0.0,-2.5,0.3,0.0]");
        let p = script_json(&FlatPoints {
            points: &[[1.0, -0.0, 2.00004], [3.0, 4.0, 5.0]],
            scale: 1e4,
        });
        assert_eq!(p, "[1.0,0.0,2.0,3.0,4.0,5.0]");
        assert_eq!(
            script_json(&FlatIndices(&[[0, 1, 2], [2, 1, 3]])),
            "[0,1,2,2,1,3]"
        );
    }
}
