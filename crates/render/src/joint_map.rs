//! [`JointMap`]: a joint 1 × joint 2 map (shaded cells, joint-space paths, markers) as SVG.

use svg::Document;
use svg::node::element::{Circle, Group, Line, Polyline, Rectangle, Text, Title};

use crate::axes::{FONT, multiples, text_at, white_background};
use crate::error::RenderError;
use crate::text::check_colour;
use crate::text::trimmed_px as fmt;

/// How a [`JointMap`] path is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stroke {
    /// A thin solid line.
    #[default]
    Solid,
    /// A thicker dashed line (e.g. while the part is held).
    Dashed,
}

#[derive(Debug, Clone)]
struct MapPath {
    name: String,
    points: Vec<[f64; 2]>,
    colour: String,
    stroke: Stroke,
}

#[derive(Debug, Clone)]
struct MapMarker {
    label: String,
    point: [f64; 2],
    colour: String,
}

#[derive(Debug, Clone)]
struct Shades {
    label: String,
    /// Quantised shade per cell, `i1 + n1 * i2`, in `0..=LEVELS`.
    levels: Vec<u8>,
}

/// A figure over joint 1 (x axis) × joint 2 (y axis, up) in radians, drawn with axes in
/// degrees: an `n1 × n2` grid of shaded cells (one shade in `0..=1` per cell, merged into
/// horizontal runs of equal shade, with a colour bar), joint-space paths as polylines and point
/// markers, each named in the legend.
///
/// Shades are rounded to steps of 1/[`JointMap::LEVELS`]; 0 is drawn dark, 1 white. Points
/// outside the map's range are drawn on its border (clamped), so every point lands inside the
/// plot area. The SVG is deterministic: the same calls give the same bytes.
///
/// ```
/// use handey_render::JointMap;
/// let mut map = JointMap::new("joints", [-2.8, 2.8], [-3.9, 0.8], 40, 30)?;
/// map.shades(|i1, _i2| i1 as f64 / 39.0, "legal share of joint 3");
/// map.path("transit", &[[0.0, -1.0], [1.0, -0.5]], "#1060c0")?;
/// map.marker("start", [0.0, -1.0], "#208020")?;
/// let svg = map.to_svg();
/// assert!(svg.starts_with("<svg") && svg.contains("joint 1 (°)") && svg.contains("transit"));
/// # Ok::<(), handey_render::RenderError>(())
/// ```
#[derive(Debug, Clone)]
pub struct JointMap {
    title: String,
    q1: [f64; 2],
    q2: [f64; 2],
    n1: usize,
    n2: usize,
    shades: Option<Shades>,
    paths: Vec<MapPath>,
    markers: Vec<MapMarker>,
    captions: Vec<String>,
}

/// Longer side of the plot area, px.
const PLOT_PX: f64 = 600.0;
const LEFT_PX: f64 = 64.0;
const TOP_PX: f64 = 48.0;
const BOTTOM_PX: f64 = 52.0;
const LEGEND_GAP_PX: f64 = 24.0;
const LEGEND_W_PX: f64 = 240.0;
const LEGEND_LINE_PX: f64 = 18.0;
const BAR_W_PX: f64 = 160.0;
const CAPTION_LINE_PX: f64 = 15.0;
const MARKER_R_PX: f64 = 6.0;
const MARKER_RING_PX: f64 = 4.0;
const MARKER_NEAR_PX: f64 = 4.0;
const BAR_STEPS: usize = 20;

/// Largest grid the map takes (cells), so that a figure stays a figure.
const MAX_CELLS: usize = 1 << 22;

impl JointMap {
    /// Number of distinct shades: a shade `s` is drawn as `round(s · LEVELS) / LEVELS`.
    pub const LEVELS: u8 = 100;

    /// A map over joint 1 ∈ `[q1[0], q1[1]]` (x axis) × joint 2 ∈ `[q2[0], q2[1]]` (y axis),
    /// radians, cut into `n1 × n2` equal cells.
    ///
    /// # Errors
    /// [`RenderError::BadJointRange`] for a non-finite or empty range,
    /// [`RenderError::BadCellCount`] for zero cells or more than 2²² cells.
    pub fn new(
        title: &str,
        q1: [f64; 2],
        q2: [f64; 2],
        n1: usize,
        n2: usize,
    ) -> Result<JointMap, RenderError> {
        for (joint, [lo, hi]) in [(1u8, q1), (2u8, q2)] {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(RenderError::BadJointRange { joint, lo, hi });
            }
        }
        if n1 == 0 || n2 == 0 || n1.saturating_mul(n2) > MAX_CELLS {
            return Err(RenderError::BadCellCount {
                n1,
                n2,
                max: MAX_CELLS,
            });
        }
        Ok(JointMap {
            title: title.to_string(),
            q1,
            q2,
            n1,
            n2,
            shades: None,
            paths: Vec::new(),
            markers: Vec::new(),
            captions: Vec::new(),
        })
    }

    /// Shades every cell `(i1, i2)` (`i1 < n1` along joint 1, `i2 < n2` along joint 2) with
    /// `f(i1, i2)`, clamped to `0..=1` (NaN counts as 0); `label` names the shade in the
    /// colour bar. Replaces earlier shades.
    pub fn shades(&mut self, f: impl Fn(usize, usize) -> f64, label: &str) {
        let mut levels = Vec::with_capacity(self.n1 * self.n2);
        for i2 in 0..self.n2 {
            for i1 in 0..self.n1 {
                levels.push(level(f(i1, i2)));
            }
        }
        self.shades = Some(Shades {
            label: label.to_string(),
            levels,
        });
    }

    /// Adds a joint-space path: a polyline through `(q1, q2)` points (radians) in a thin solid
    /// `colour` (CSS hex), named `name` in the legend.
    ///
    /// # Errors
    /// [`RenderError::EmptyJointPath`], [`RenderError::NonFiniteJoint`],
    /// [`RenderError::BadColour`].
    pub fn path(
        &mut self,
        name: &str,
        points: &[[f64; 2]],
        colour: &str,
    ) -> Result<(), RenderError> {
        self.path_with(name, points, colour, Stroke::Solid)
    }

    /// Like [`path`](Self::path) with the given [`Stroke`].
    ///
    /// # Errors
    /// As [`path`](Self::path).
    pub fn path_with(
        &mut self,
        name: &str,
        points: &[[f64; 2]],
        colour: &str,
        stroke: Stroke,
    ) -> Result<(), RenderError> {
        if points.is_empty() {
            return Err(RenderError::EmptyJointPath {
                name: name.to_string(),
            });
        }
        check_points("joint-map path", name, points)?;
        let colour = check_colour("joint-map path", name, colour)?;
        self.paths.push(MapPath {
            name: name.to_string(),
            points: points.to_vec(),
            colour,
            stroke,
        });
        Ok(())
    }

    /// Adds a ring marker at `(q1, q2)` (radians), named `label` in the legend. A marker within
    /// a few pixels of earlier ones is drawn as a larger ring around them.
    ///
    /// # Errors
    /// [`RenderError::NonFiniteJoint`], [`RenderError::BadColour`].
    pub fn marker(&mut self, label: &str, p: [f64; 2], colour: &str) -> Result<(), RenderError> {
        check_points("joint-map marker", label, &[p])?;
        let colour = check_colour("joint-map marker", label, colour)?;
        self.markers.push(MapMarker {
            label: label.to_string(),
            point: p,
            colour,
        });
        Ok(())
    }

    /// Adds a line of text under the plot (e.g. what the shades and strokes mean).
    pub fn caption(&mut self, text: &str) {
        self.captions.push(text.to_string());
    }

    /// Number of cell rectangles [`to_svg`](Self::to_svg) draws: the runs of equal (rounded)
    /// shade along joint 1, per joint-2 row; 0 without shades.
    pub fn cell_runs(&self) -> usize {
        self.runs().len()
    }

    /// Pixels per radian (equal on both axes).
    fn scale(&self) -> f64 {
        PLOT_PX / (self.q1[1] - self.q1[0]).max(self.q2[1] - self.q2[0])
    }

    fn plot_size(&self) -> (f64, f64) {
        let s = self.scale();
        ((self.q1[1] - self.q1[0]) * s, (self.q2[1] - self.q2[0]) * s)
    }

    /// Maps `(q1, q2)` radians to document pixels, clamped to the plot area (y flipped).
    fn to_px(&self, p: [f64; 2]) -> (f64, f64) {
        let s = self.scale();
        let (_, h) = self.plot_size();
        let q1 = p[0].clamp(self.q1[0], self.q1[1]);
        let q2 = p[1].clamp(self.q2[0], self.q2[1]);
        (
            LEFT_PX + (q1 - self.q1[0]) * s,
            TOP_PX + h - (q2 - self.q2[0]) * s,
        )
    }

    /// `(i2, a, b, level)`: cells `a..b` of row `i2` share `level`.
    fn runs(&self) -> Vec<(usize, usize, usize, u8)> {
        let mut out = Vec::new();
        let Some(shades) = &self.shades else {
            return out;
        };
        for (i2, row) in shades.levels.chunks(self.n1).enumerate() {
            let mut a = 0;
            for i1 in 1..=row.len() {
                if i1 == row.len() || row.get(i1) != row.get(a) {
                    if let Some(&l) = row.get(a) {
                        out.push((i2, a, i1, l));
                    }
                    a = i1;
                }
            }
        }
        out
    }

    /// The SVG document as text (deterministic).
    pub fn to_svg(&self) -> String {
        let (w, h) = self.plot_size();
        let s = self.scale();
        let cw = w / self.n1 as f64;
        let ch = h / self.n2 as f64;
        let mut doc = Document::new();
        let legend_x = LEFT_PX + w + LEGEND_GAP_PX;
        let width = legend_x + LEGEND_W_PX;

        // Cells.
        let mut cells = Group::new().set("class", "cells");
        if let Some(shades) = &self.shades {
            cells = cells.add(Title::new(shades.label.clone()));
        }
        for (i2, a, b, l) in self.runs() {
            let y = TOP_PX + h - (i2 + 1) as f64 * ch;
            cells = cells.add(
                Rectangle::new()
                    .set("class", "cell")
                    .set("x", fmt(LEFT_PX + a as f64 * cw))
                    .set("y", fmt(y))
                    // A hair wider and taller so that anti-aliasing leaves no seams.
                    .set("width", fmt((b - a) as f64 * cw + 0.3))
                    .set("height", fmt(ch + 0.3))
                    .set("fill", shade_colour(l)),
            );
        }
        let mut plot = Group::new()
            .add(
                Rectangle::new()
                    .set("x", fmt(LEFT_PX))
                    .set("y", fmt(TOP_PX))
                    .set("width", fmt(w))
                    .set("height", fmt(h))
                    .set("fill", "white"),
            )
            .add(cells);

        // Grid lines and ticks every 30° or 45° (or 90° on very wide ranges).
        let mut axes = Group::new().set("class", "axes");
        for (joint, [lo, hi]) in [(1, self.q1), (2, self.q2)] {
            for deg in tick_degrees(lo, hi) {
                let q = deg.to_radians();
                let (x, y) = if joint == 1 {
                    (LEFT_PX + (q - lo) * s, TOP_PX + h)
                } else {
                    (LEFT_PX, TOP_PX + h - (q - lo) * s)
                };
                let (x2, y2) = if joint == 1 {
                    (x, TOP_PX)
                } else {
                    (LEFT_PX + w, y)
                };
                axes = axes
                    .add(
                        Line::new()
                            .set("x1", fmt(x))
                            .set("y1", fmt(y))
                            .set("x2", fmt(x2))
                            .set("y2", fmt(y2))
                            .set("stroke", "#8090a0")
                            .set("stroke-width", 0.5)
                            .set("stroke-opacity", 0.6),
                    )
                    .add(if joint == 1 {
                        text_at(format!("{deg:.0}"), x, y + 15.0, 11, "middle")
                    } else {
                        text_at(format!("{deg:.0}"), x - 5.0, y + 4.0, 11, "end")
                    });
            }
        }
        axes = axes
            .add(text_at(
                "joint 1 (°)",
                LEFT_PX + w / 2.0,
                TOP_PX + h + 36.0,
                13,
                "middle",
            ))
            .add(
                Text::new("joint 2 (°)")
                    .set("x", 0)
                    .set("y", 0)
                    .set(
                        "transform",
                        format!("translate(18,{}) rotate(-90)", fmt(TOP_PX + h / 2.0)),
                    )
                    .set("font-size", 13)
                    .set("font-family", FONT)
                    .set("text-anchor", "middle"),
            );
        plot = plot.add(axes);

        // Paths, then markers on top.
        for p in &self.paths {
            let pts: Vec<String> = p
                .points
                .iter()
                .map(|&q| {
                    let (x, y) = self.to_px(q);
                    format!("{},{}", fmt(x), fmt(y))
                })
                .collect();
            let line = Polyline::new()
                .set("class", "path")
                .set("points", pts.join(" "))
                .set("fill", "none")
                .set("stroke", p.colour.clone())
                .set("stroke-linejoin", "round")
                .set("stroke-linecap", "round");
            let line = match p.stroke {
                Stroke::Solid => line.set("stroke-width", 2),
                Stroke::Dashed => line.set("stroke-width", 3.5).set("stroke-dasharray", "8,4"),
            };
            plot = plot.add(Group::new().add(Title::new(p.name.clone())).add(line));
        }
        let mut placed: Vec<(f64, f64)> = Vec::new();
        for m in &self.markers {
            let (x, y) = self.to_px(m.point);
            // Markers at (nearly) the same place are drawn as concentric rings, so none hides.
            let under = placed
                .iter()
                .filter(|&&(px, py)| (px - x).hypot(py - y) < MARKER_NEAR_PX)
                .count();
            placed.push((x, y));
            let r = MARKER_R_PX + MARKER_RING_PX * under as f64;
            plot = plot.add(
                Group::new().add(Title::new(m.label.clone())).add(
                    Circle::new()
                        .set("class", "marker")
                        .set("cx", fmt(x))
                        .set("cy", fmt(y))
                        .set("r", fmt(r))
                        .set("fill", "none")
                        .set("stroke", m.colour.clone())
                        .set("stroke-width", 2.5),
                ),
            );
        }
        plot = plot.add(
            Rectangle::new()
                .set("x", fmt(LEFT_PX))
                .set("y", fmt(TOP_PX))
                .set("width", fmt(w))
                .set("height", fmt(h))
                .set("fill", "none")
                .set("stroke", "#444")
                .set("stroke-width", 1),
        );

        // Legend: colour bar, then one line per path and marker.
        let mut legend = Group::new().set("class", "legend");
        let mut yl = TOP_PX;
        if let Some(shades) = &self.shades {
            legend = legend.add(
                Text::new(shades.label.clone())
                    .set("x", fmt(legend_x))
                    .set("y", fmt(yl + 10.0))
                    .set("font-size", 11)
                    .set("font-family", FONT),
            );
            yl += 16.0;
            let step_w = BAR_W_PX / BAR_STEPS as f64;
            for k in 0..BAR_STEPS {
                let l = level((k as f64 + 0.5) / BAR_STEPS as f64);
                legend = legend.add(
                    Rectangle::new()
                        .set("class", "bar")
                        .set("x", fmt(legend_x + k as f64 * step_w))
                        .set("y", fmt(yl))
                        .set("width", fmt(step_w + 0.3))
                        .set("height", 12)
                        .set("fill", shade_colour(l)),
                );
            }
            legend = legend.add(
                Rectangle::new()
                    .set("x", fmt(legend_x))
                    .set("y", fmt(yl))
                    .set("width", fmt(BAR_W_PX))
                    .set("height", 12)
                    .set("fill", "none")
                    .set("stroke", "#444")
                    .set("stroke-width", 0.75),
            );
            for (v, anchor) in [(0.0, "start"), (0.5, "middle"), (1.0, "end")] {
                legend = legend.add(text_at(
                    fmt(v),
                    legend_x + v * BAR_W_PX,
                    yl + 25.0,
                    10,
                    anchor,
                ));
            }
            yl += 38.0;
        }
        for p in &self.paths {
            let swatch = Line::new()
                .set("x1", fmt(legend_x))
                .set("y1", fmt(yl + 5.0))
                .set("x2", fmt(legend_x + 24.0))
                .set("y2", fmt(yl + 5.0))
                .set("stroke", p.colour.clone());
            let swatch = match p.stroke {
                Stroke::Solid => swatch.set("stroke-width", 2),
                Stroke::Dashed => swatch
                    .set("stroke-width", 3.5)
                    .set("stroke-dasharray", "8,4"),
            };
            legend = legend.add(swatch).add(legend_text(&p.name, legend_x, yl));
            yl += LEGEND_LINE_PX;
        }
        for m in &self.markers {
            legend = legend
                .add(
                    Circle::new()
                        .set("cx", fmt(legend_x + 12.0))
                        .set("cy", fmt(yl + 5.0))
                        .set("r", 5)
                        .set("fill", "none")
                        .set("stroke", m.colour.clone())
                        .set("stroke-width", 2.5),
                )
                .add(legend_text(&m.label, legend_x, yl));
            yl += LEGEND_LINE_PX;
        }

        let mut yc = TOP_PX + h + BOTTOM_PX;
        let mut captions = Group::new().set("class", "captions");
        for c in &self.captions {
            captions = captions.add(
                Text::new(c.clone())
                    .set("x", fmt(LEFT_PX))
                    .set("y", fmt(yc))
                    .set("font-size", 11)
                    .set("font-family", FONT),
            );
            yc += CAPTION_LINE_PX;
        }
        let height = (yc - CAPTION_LINE_PX + 16.0).max(yl + 12.0);
        doc = doc
            .set("viewBox", (0, 0, fmt(width), fmt(height)))
            .set("width", fmt(width))
            .set("height", fmt(height))
            .add(white_background())
            .add(
                Text::new(self.title.clone())
                    .set("x", fmt(LEFT_PX))
                    .set("y", 28)
                    .set("font-size", 16)
                    .set("font-family", FONT)
                    .set("font-weight", "bold"),
            )
            .add(plot)
            .add(legend)
            .add(captions);
        crate::text::printable(doc.to_string())
    }
}

fn legend_text(label: &str, x: f64, y: f64) -> Text {
    Text::new(label.to_string())
        .set("x", fmt(x + 32.0))
        .set("y", fmt(y + 9.0))
        .set("font-size", 11)
        .set("font-family", FONT)
}

/// The rounded shade level of `s` (clamped to 0..=1, NaN → 0).
fn level(s: f64) -> u8 {
    let s = if s.is_nan() { 0.0 } else { s.clamp(0.0, 1.0) };
    // In 0..=LEVELS after the clamp, so the cast is exact.
    (s * f64::from(JointMap::LEVELS)).round() as u8
}

/// Dark slate (level 0: nothing legal) to white (level LEVELS: everything legal).
fn shade_colour(l: u8) -> String {
    let t = f64::from(l.min(JointMap::LEVELS)) / f64::from(JointMap::LEVELS);
    let dark = [0x3a_u8, 0x40, 0x4a];
    let c = dark.map(|d| {
        let d = f64::from(d);
        // Between d and 255, so the cast is exact.
        (d + (255.0 - d) * t).round() as u8
    });
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// Tick positions (degrees, multiples of 30°, 45° or 90°) within `[lo, hi]` radians.
fn tick_degrees(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).to_degrees();
    let step = if span <= 360.0 {
        30.0
    } else if span <= 540.0 {
        45.0
    } else {
        90.0 * (span / 720.0).ceil()
    };
    multiples(lo.to_degrees(), hi.to_degrees(), step)
}

fn check_points(kind: &'static str, name: &str, points: &[[f64; 2]]) -> Result<(), RenderError> {
    for (index, p) in points.iter().enumerate() {
        for (joint, &value) in [(1u8, &p[0]), (2u8, &p[1])] {
            if !value.is_finite() {
                return Err(RenderError::NonFiniteJoint {
                    kind,
                    name: name.to_string(),
                    index,
                    joint,
                    value,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The `(x, y)` pairs of every `points="…"` of a polyline with `class="path"`.
    fn path_points(svg: &str) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for chunk in svg.split("<polyline").skip(1) {
            let tag = chunk.split('>').next().unwrap();
            assert!(tag.contains("class=\"path\""), "{tag}");
            let pts = tag
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            for pair in pts.split_whitespace() {
                let (x, y) = pair.split_once(',').unwrap();
                out.push((x.parse().unwrap(), y.parse().unwrap()));
            }
        }
        out
    }

    /// Independent count of runs: a cell starts a run when it is first in its row or its
    /// rounded shade differs from its left neighbour's.
    fn brute_runs(n1: usize, n2: usize, f: &dyn Fn(usize, usize) -> f64) -> usize {
        let r = |i1, i2| (f(i1, i2).clamp(0.0, 1.0) * 100.0).round() as i64;
        (0..n2)
            .map(|i2| {
                (0..n1)
                    .filter(|&i1| i1 == 0 || r(i1, i2) != r(i1 - 1, i2))
                    .count()
            })
            .sum()
    }

    fn sample() -> JointMap {
        let mut m = JointMap::new("t", [-2.0, 2.0], [-3.0, 1.0], 8, 6).unwrap();
        m.shades(
            |i1, i2| if i1 < 3 { 0.0 } else { (i2 as f64) / 5.0 },
            "legal",
        );
        m.path("a", &[[0.0, 0.0], [1.0, -1.0]], "#123").unwrap();
        m.path_with("b", &[[0.5, 0.5]], "#a0b0c0", Stroke::Dashed)
            .unwrap();
        m.marker("start", [0.0, 0.0], "#208020").unwrap();
        m.caption("dashed: held");
        m
    }

    #[test]
    fn svg_is_deterministic_and_labelled() {
        let svg = sample().to_svg();
        assert_eq!(svg, sample().to_svg());
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        for s in [
            "joint 1 (°)",
            "joint 2 (°)",
            "\na\n",
            "\nb\n",
            "\nstart\n",
            "\nlegal\n",
        ] {
            assert!(svg.contains(s), "missing {s}");
        }
        assert!(svg.contains("#112233"));
        assert!(svg.contains("stroke-dasharray=\"8,4\""));
    }

    #[test]
    fn cell_rects_are_the_runs() {
        let m = sample();
        // Rows: cells 0..3 at 0, cells 3..8 at i2/5 (row 0: all 0 → one run).
        assert_eq!(m.cell_runs(), 1 + 5 * 2);
        assert_eq!(m.to_svg().matches("class=\"cell\"").count(), 11);
        let mut bare = JointMap::new("t", [0.0, 1.0], [0.0, 1.0], 3, 3).unwrap();
        assert_eq!(bare.to_svg().matches("class=\"cell\"").count(), 0);
        bare.shades(|_, _| f64::NAN, "nan");
        assert_eq!(bare.cell_runs(), 3);
        assert!(bare.to_svg().contains(&shade_colour(0)));
    }

    #[test]
    fn ticks_are_round_degrees_inside_the_range() {
        assert_eq!(
            tick_degrees((-160f64).to_radians(), 160f64.to_radians()),
            (-5..=5).map(|k| f64::from(k) * 30.0).collect::<Vec<_>>()
        );
        assert_eq!(
            tick_degrees(0.0, 400f64.to_radians()),
            (0..=8).map(|k| f64::from(k) * 45.0).collect::<Vec<_>>()
        );
        let svg = JointMap::new("t", [-2.0, 2.0], [-1.0, 1.0], 1, 1)
            .unwrap()
            .to_svg();
        assert!(svg.contains("\n-90\n") && svg.contains("\n90\n") && !svg.contains("\n120\n"));
    }

    #[test]
    fn bad_input_is_refused_with_the_item() {
        assert!(matches!(
            JointMap::new("t", [0.0, 1.0], [0.0, 1.0], 0, 3),
            Err(RenderError::BadCellCount { n1: 0, .. })
        ));
        assert!(matches!(
            JointMap::new("t", [1.0, 1.0], [0.0, 1.0], 2, 3),
            Err(RenderError::BadJointRange { joint: 1, .. })
        ));
        assert!(matches!(
            JointMap::new("t", [0.0, 1.0], [0.0, f64::NAN], 2, 3),
            Err(RenderError::BadJointRange { joint: 2, .. })
        ));
        let mut m = JointMap::new("t", [0.0, 1.0], [0.0, 1.0], 2, 2).unwrap();
        assert!(matches!(
            m.path("p", &[], "#000"),
            Err(RenderError::EmptyJointPath { .. })
        ));
        let e = m
            .path("p", &[[0.0, 0.0], [f64::INFINITY, 0.0]], "#000")
            .unwrap_err();
        assert!(matches!(
            e,
            RenderError::NonFiniteJoint {
                index: 1,
                joint: 1,
                ..
            }
        ));
        assert!(e.to_string().contains("`p`"));
        assert!(matches!(
            m.marker("m", [0.0, 0.0], "red"),
            Err(RenderError::BadColour { .. })
        ));
        assert!(m.path("p", &[[0.0, 0.0]], "#00000").is_err());
        assert!(m.to_svg().matches("<polyline").count() == 0);
    }

    #[test]
    fn coincident_markers_are_concentric_rings() {
        let mut m = JointMap::new("t", [0.0, 1.0], [0.0, 1.0], 2, 2).unwrap();
        m.marker("start", [0.5, 0.5], "#111").unwrap();
        m.marker("final", [0.5, 0.5], "#2b2").unwrap();
        m.marker("elsewhere", [0.1, 0.1], "#22b").unwrap();
        let svg = m.to_svg();
        let radii: Vec<&str> = svg
            .split("class=\"marker\"")
            .skip(1)
            .map(|t| t.split("r=\"").nth(1).unwrap().split('"').next().unwrap())
            .collect();
        assert_eq!(radii, ["6", "10", "6"]);
    }

    #[test]
    fn the_colour_bar_is_in_the_legend_with_its_label_and_ends() {
        let svg = sample().to_svg();
        let legend = svg.split("class=\"legend\"").nth(1).unwrap();
        assert!(
            legend.contains("\nlegal\n"),
            "the shade's label heads the bar"
        );
        assert_eq!(legend.matches("class=\"bar\"").count(), BAR_STEPS);
        // Dark at 0, white at 1, and the values under it.
        let first = legend.split("class=\"bar\"").nth(1).unwrap();
        let last = legend.split("class=\"bar\"").nth(BAR_STEPS).unwrap();
        let fill = |t: &str| t.split("fill=\"").nth(1).unwrap()[..7].to_string();
        assert!(fill(first) < fill(last), "{} {}", fill(first), fill(last));
        for v in ["\n0\n", "\n0.5\n", "\n1\n"] {
            assert!(legend.contains(v), "{v:?}");
        }
        // Without shades, no bar.
        let bare = JointMap::new("t", [0.0, 1.0], [0.0, 1.0], 2, 2)
            .unwrap()
            .to_svg();
        assert!(!bare.contains("class=\"bar\""));
    }

    #[test]
    fn colours_run_from_dark_to_white() {
        assert_eq!(shade_colour(JointMap::LEVELS), "#ffffff");
        assert_eq!(shade_colour(0), "#3a404a");
        assert_eq!(level(0.504), 50);
        assert_eq!(level(2.0), 100);
        assert_eq!(level(-1.0), 0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn runs_points_and_bytes(
            n1 in 1usize..30,
            n2 in 1usize..20,
            seed in any::<u64>(),
            levels in 1u64..6,
            lo1 in -4.0f64..0.0, w1 in 0.1f64..6.0,
            lo2 in -4.0f64..0.0, w2 in 0.1f64..6.0,
            pts in prop::collection::vec((-8.0f64..8.0, -8.0f64..8.0), 1..20),
        ) {
            // A pseudo-random shade with few distinct values, so runs are long and short.
            let f = move |i1: usize, i2: usize| {
                let h = (i1 as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
                    ^ (i2 as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f) ^ seed;
                let h = h ^ (h >> 29);
                (h % (levels + 1)) as f64 / levels as f64
            };
            let q1 = [lo1, lo1 + w1];
            let q2 = [lo2, lo2 + w2];
            let mut m = JointMap::new("p", q1, q2, n1, n2).unwrap();
            m.shades(f, "s");
            let points: Vec<[f64; 2]> = pts.iter().map(|&(a, b)| [a, b]).collect();
            m.path("path", &points, "#1060c0").unwrap();
            let svg = m.to_svg();
            prop_assert_eq!(&svg, &m.clone().to_svg());
            let want = brute_runs(n1, n2, &f);
            prop_assert_eq!(m.cell_runs(), want);
            prop_assert_eq!(svg.matches("class=\"cell\"").count(), want);
            let (w, h) = m.plot_size();
            let got = path_points(&svg);
            prop_assert_eq!(got.len(), points.len());
            for (x, y) in got {
                prop_assert!(x >= LEFT_PX - 0.01 && x <= LEFT_PX + w + 0.01, "x {}", x);
                prop_assert!(y >= TOP_PX - 0.01 && y <= TOP_PX + h + 0.01, "y {}", y);
            }
            // Points inside the range map linearly (no clamping).
            let c = [(q1[0] + q1[1]) / 2.0, (q2[0] + q2[1]) / 2.0];
            let (x, y) = m.to_px(c);
            prop_assert!((x - (LEFT_PX + w / 2.0)).abs() < 1e-9 && (y - (TOP_PX + h / 2.0)).abs() < 1e-9);
        }
    }
}
