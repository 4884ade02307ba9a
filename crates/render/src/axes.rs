//! What the figures and their axes are drawn with: the white page, the one font, text placed
//! at a point, and the round multiples that ticks stand at.

use svg::node::element::{Rectangle, Text};

use crate::text::trimmed_px as fmt;

/// The figures' font.
pub(crate) const FONT: &str = "sans-serif";

/// A white rectangle over the whole page (the figures' background).
pub(crate) fn white_background() -> Rectangle {
    Rectangle::new()
        .set("width", "100%")
        .set("height", "100%")
        .set("fill", "white")
}

/// `content` at `(x, y)` px in the figures' font, `size` px high, anchored at its `anchor`
/// (`"start"`, `"middle"` or `"end"`): a tick label, an axis caption, a legend entry.
pub(crate) fn text_at(content: impl Into<String>, x: f64, y: f64, size: u32, anchor: &str) -> Text {
    Text::new(content.into())
        .set("x", fmt(x))
        .set("y", fmt(y))
        .set("font-size", size)
        .set("font-family", FONT)
        .set("text-anchor", anchor)
}

/// The multiples `k · step` within `[lo, hi]` (10⁻⁹ of a step of slack at both ends), at most
/// 100 (a figure has a handful of ticks; the bound only guards absurd input).
pub(crate) fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).take(100).map(|k| k as f64 * step).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multiples_lie_in_the_range() {
        assert_eq!(
            multiples(-0.05, 0.05, 0.02),
            vec![-0.04, -0.02, 0.0, 0.02, 0.04]
        );
        assert_eq!(multiples(0.0, 90.0, 30.0), vec![0.0, 30.0, 60.0, 90.0]);
        assert!(multiples(1.0, 0.0, 1.0).is_empty());
        assert_eq!(multiples(0.0, 1e9, 1.0).len(), 100);
    }
}
