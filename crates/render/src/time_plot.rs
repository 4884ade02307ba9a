//! [`TimePlot`]: joint positions and velocities against time (two stacked panels), with the
//! motion's steps marked, as SVG.

use svg::Document;
use svg::node::element::{Group, Line, Polyline, Rectangle, Text, Title};

use crate::axes::{FONT, text_at, white_background};
use crate::error::RenderError;
use crate::text::trimmed_px as fmt;

/// How a marked span of time is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpanKind {
    /// A motion (tinted band, label at the top).
    Motion,
    /// A gripper action or another event (orange band, or a vertical line when it takes no
    /// time, label at the bottom).
    Event,
}

#[derive(Debug, Clone)]
struct Piece {
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
}

#[derive(Debug, Clone)]
struct Span {
    label: String,
    start: f64,
    end: f64,
    kind: SpanKind,
}

/// Joint positions (upper panel, radians) and velocities (lower panel, rad/s) of an
/// `n`-joint trajectory against time (seconds), one colour per joint, drawn from pieces of
/// samples (a gap between pieces is left open), with marked spans of time ([`SpanKind`]) and
/// optional ± velocity limits (dashed, per joint).
///
/// The SVG is deterministic: the same calls give the same bytes.
///
/// ```
/// use handey_render::{SpanKind, TimePlot};
/// let names = ["j1".to_string(), "j2".to_string()];
/// let mut plot = TimePlot::new("trajectory", &names)?;
/// let t = [0.0, 0.5, 1.0];
/// let q = [vec![0.0, 0.0], vec![0.2, -0.1], vec![0.4, -0.2]];
/// let qd = [vec![0.0, 0.0], vec![0.8, -0.4], vec![0.0, 0.0]];
/// plot.piece(&t, &q, &qd)?;
/// plot.span("move", 0.0, 1.0, SpanKind::Motion)?;
/// plot.span("close gripper", 1.0, 1.5, SpanKind::Event)?;
/// plot.velocity_limits(&[1.0, 1.0])?;
/// let svg = plot.to_svg();
/// assert!(svg.starts_with("<svg") && svg.contains("j2") && svg.contains("close gripper"));
/// # Ok::<(), handey_render::RenderError>(())
/// ```
#[derive(Debug, Clone)]
pub struct TimePlot {
    title: String,
    joints: Vec<String>,
    pieces: Vec<Piece>,
    spans: Vec<Span>,
    velocity_limits: Option<Vec<f64>>,
    captions: Vec<String>,
}

const PLOT_W_PX: f64 = 880.0;
const PANEL_H_PX: f64 = 260.0;
const PANEL_GAP_PX: f64 = 64.0;
const LEFT_PX: f64 = 70.0;
const TOP_PX: f64 = 100.0;
const LEGEND_GAP_PX: f64 = 24.0;
const LEGEND_W_PX: f64 = 200.0;
const LEGEND_LINE_PX: f64 = 18.0;
const CAPTION_LINE_PX: f64 = 15.0;
/// Colours of the joints, in order (repeated past six).
const JOINT_COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
];
/// Most samples over all pieces.
const MAX_SAMPLES: usize = 1 << 22;

fn bad(item: impl Into<String>, message: impl Into<String>) -> RenderError {
    RenderError::BadPlotData {
        item: item.into(),
        message: message.into(),
    }
}

impl TimePlot {
    /// A plot of the joints named `joint_names` (one colour each, in the legend).
    ///
    /// # Errors
    /// [`RenderError::BadPlotData`] without joints.
    pub fn new(title: &str, joint_names: &[String]) -> Result<TimePlot, RenderError> {
        if joint_names.is_empty() {
            return Err(bad("joints", "give at least one joint name"));
        }
        Ok(TimePlot {
            title: title.to_string(),
            joints: joint_names.to_vec(),
            pieces: Vec::new(),
            spans: Vec::new(),
            velocity_limits: None,
            captions: Vec::new(),
        })
    }

    /// Adds a piece of trajectory: times `t` (s, non-decreasing, after every earlier piece's
    /// end) with the joint positions `q` (rad) and velocities `qd` (rad/s) at each, one value
    /// per joint.
    ///
    /// # Errors
    /// [`RenderError::BadPlotData`] naming the sample: mismatched lengths, a vector without one
    /// value per joint, a non-finite value, or times out of order.
    pub fn piece(&mut self, t: &[f64], q: &[Vec<f64>], qd: &[Vec<f64>]) -> Result<(), RenderError> {
        let n = self.joints.len();
        let item = format!("piece {}", self.pieces.len());
        if q.len() != t.len() || qd.len() != t.len() {
            return Err(bad(
                item,
                format!(
                    "{} times but {} position and {} velocity vectors; give one of each per time",
                    t.len(),
                    q.len(),
                    qd.len()
                ),
            ));
        }
        let total: usize = self.pieces.iter().map(|p| p.t.len()).sum::<usize>() + t.len();
        if total > MAX_SAMPLES {
            return Err(bad(
                item,
                format!("more than {MAX_SAMPLES} samples in all; sample more coarsely"),
            ));
        }
        let mut last = self
            .pieces
            .last()
            .and_then(|p| p.t.last())
            .copied()
            .unwrap_or(f64::NEG_INFINITY);
        for (i, &ti) in t.iter().enumerate() {
            if !ti.is_finite() || ti < last {
                return Err(bad(
                    item,
                    format!(
                        "sample {i}: time {ti} is not finite or is before the sample before it ({last})"
                    ),
                ));
            }
            last = ti;
            for (what, v) in [("position", &q[i]), ("velocity", &qd[i])] {
                if v.len() != n {
                    return Err(bad(
                        item,
                        format!("sample {i}: {} {what} values for {n} joints", v.len()),
                    ));
                }
                if let Some((j, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                    return Err(bad(
                        item,
                        format!("sample {i}: {what} of joint {j} is {x}, not finite"),
                    ));
                }
            }
        }
        self.pieces.push(Piece {
            t: t.to_vec(),
            q: q.to_vec(),
            qd: qd.to_vec(),
        });
        Ok(())
    }

    /// Marks the time span `[start, end]` (s) with `label`.
    ///
    /// # Errors
    /// [`RenderError::BadPlotData`] for non-finite times or `end < start`.
    pub fn span(
        &mut self,
        label: &str,
        start: f64,
        end: f64,
        kind: SpanKind,
    ) -> Result<(), RenderError> {
        if !(start.is_finite() && end.is_finite() && end >= start) {
            return Err(bad(
                format!("span `{label}`"),
                format!("[{start}, {end}] s is not a finite span with end ≥ start"),
            ));
        }
        self.spans.push(Span {
            label: label.to_string(),
            start,
            end,
            kind,
        });
        Ok(())
    }

    /// Draws ± these velocity limits (rad/s, one per joint) as dashed lines.
    ///
    /// # Errors
    /// [`RenderError::BadPlotData`] unless there is one positive, finite limit per joint.
    pub fn velocity_limits(&mut self, limits: &[f64]) -> Result<(), RenderError> {
        if limits.len() != self.joints.len() || limits.iter().any(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err(bad(
                "velocity limits",
                format!(
                    "{limits:?}: give one positive, finite limit per joint ({})",
                    self.joints.len()
                ),
            ));
        }
        self.velocity_limits = Some(limits.to_vec());
        Ok(())
    }

    /// Adds a line of text under the plot.
    pub fn caption(&mut self, text: &str) {
        self.captions.push(text.to_string());
    }

    /// The time range drawn: every sample and span, or `[0, 1]` when there is none.
    fn time_range(&self) -> [f64; 2] {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for p in &self.pieces {
            for &t in &p.t {
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
        for s in &self.spans {
            lo = lo.min(s.start);
            hi = hi.max(s.end);
        }
        if lo.is_finite() && hi > lo {
            [lo, hi]
        } else if lo.is_finite() {
            [lo, lo + 1.0]
        } else {
            [0.0, 1.0]
        }
    }

    /// The value range of one panel (positions or velocities, and the limits), with a margin.
    fn value_range(&self, velocity: bool) -> [f64; 2] {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for p in &self.pieces {
            for v in if velocity { &p.qd } else { &p.q } {
                for &x in v {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
        }
        if velocity && let Some(l) = &self.velocity_limits {
            for &x in l {
                lo = lo.min(-x);
                hi = hi.max(x);
            }
        }
        if !lo.is_finite() {
            return [-1.0, 1.0];
        }
        let margin = ((hi - lo) * 0.05).max(1e-3);
        [lo - margin, hi + margin]
    }

    /// The SVG document as text (deterministic).
    pub fn to_svg(&self) -> String {
        let [t0, t1] = self.time_range();
        let legend_x = LEFT_PX + PLOT_W_PX + LEGEND_GAP_PX;
        let width = legend_x + LEGEND_W_PX;
        let panels_bottom = TOP_PX + 2.0 * PANEL_H_PX + PANEL_GAP_PX;
        let height = panels_bottom + 48.0 + CAPTION_LINE_PX * self.captions.len() as f64 + 12.0;
        let x_of = |t: f64| LEFT_PX + (t - t0) / (t1 - t0) * PLOT_W_PX;

        let mut doc = Document::new()
            .set("width", fmt(width))
            .set("height", fmt(height))
            .set("viewBox", format!("0 0 {} {}", fmt(width), fmt(height)))
            .add(white_background())
            .add(
                Text::new(self.title.clone())
                    .set("x", fmt(LEFT_PX))
                    .set("y", 28)
                    .set("font-size", 16)
                    .set("font-family", FONT),
            );
        for (panel, velocity) in [(0usize, false), (1usize, true)] {
            let top = TOP_PX + panel as f64 * (PANEL_H_PX + PANEL_GAP_PX);
            let [v0, v1] = self.value_range(velocity);
            let y_of = |v: f64| top + PANEL_H_PX - (v - v0) / (v1 - v0) * PANEL_H_PX;
            let mut g =
                Group::new().set("class", if velocity { "velocities" } else { "positions" });
            // Spans first, as bands behind the curves.
            let mut motion_index = 0usize;
            // Labels go on top of every band (a later band would hide an earlier label).
            let mut labels = Group::new().set("class", "labels");
            for s in &self.spans {
                let (xa, xb) = (x_of(s.start), x_of(s.end));
                let (fill, opacity) = match s.kind {
                    SpanKind::Motion => {
                        motion_index += 1;
                        if motion_index.is_multiple_of(2) {
                            ("#e8eef6", 1.0)
                        } else {
                            ("#f6f8fb", 1.0)
                        }
                    }
                    SpanKind::Event => ("#f5c77e", 0.55),
                };
                let mut band = Group::new()
                    .set(
                        "class",
                        match s.kind {
                            SpanKind::Motion => "motion",
                            SpanKind::Event => "event",
                        },
                    )
                    .add(Title::new(format!(
                        "{}: {:.3}–{:.3} s",
                        s.label, s.start, s.end
                    )));
                if xb - xa >= 0.5 {
                    band = band.add(
                        Rectangle::new()
                            .set("x", fmt(xa))
                            .set("y", fmt(top))
                            .set("width", fmt(xb - xa))
                            .set("height", fmt(PANEL_H_PX))
                            .set("fill", fill)
                            .set("fill-opacity", opacity),
                    );
                } else {
                    band = band.add(
                        Line::new()
                            .set("x1", fmt(xa))
                            .set("y1", fmt(top))
                            .set("x2", fmt(xa))
                            .set("y2", fmt(top + PANEL_H_PX))
                            .set("stroke", "#c07000")
                            .set("stroke-width", 1.2),
                    );
                }
                if panel == 0 {
                    // Motions: above the panel, slanted; events: upright inside the panel, at
                    // its foot, inside the band (left of the line for an instant).
                    let (transform, class) = match s.kind {
                        SpanKind::Motion => (
                            format!(
                                "translate({},{}) rotate(-30)",
                                fmt(0.5 * (xa + xb)),
                                fmt(top - 6.0)
                            ),
                            "motion",
                        ),
                        SpanKind::Event => (
                            format!(
                                "translate({},{}) rotate(-90)",
                                fmt(if xb - xa >= 0.5 { xa + 10.0 } else { xa - 3.0 }),
                                fmt(top + PANEL_H_PX - 4.0)
                            ),
                            "event",
                        ),
                    };
                    labels = labels.add(
                        Text::new(s.label.clone())
                            .set("class", class)
                            .set("x", 0)
                            .set("y", 0)
                            .set("transform", transform)
                            .set("font-size", 10)
                            .set("font-family", FONT),
                    );
                }
                g = g.add(band);
            }
            g = g.add(labels);
            // Axes: horizontal grid lines at nice values, time ticks.
            let mut axes = Group::new().set("class", "axes");
            for v in nice_ticks(v0, v1) {
                let y = y_of(v);
                axes = axes
                    .add(
                        Line::new()
                            .set("x1", fmt(LEFT_PX))
                            .set("y1", fmt(y))
                            .set("x2", fmt(LEFT_PX + PLOT_W_PX))
                            .set("y2", fmt(y))
                            .set("stroke", if v == 0.0 { "#606060" } else { "#c0c8d0" })
                            .set("stroke-width", 0.6),
                    )
                    .add(text_at(tick_label(v), LEFT_PX - 6.0, y + 4.0, 11, "end"));
            }
            for t in nice_ticks(t0, t1) {
                let x = x_of(t);
                axes = axes.add(text_at(
                    tick_label(t),
                    x,
                    top + PANEL_H_PX + if panel == 0 { 28.0 } else { 15.0 },
                    11,
                    "middle",
                ));
            }
            let label = if velocity {
                "joint velocity (rad/s)"
            } else {
                "joint position (rad)"
            };
            axes = axes.add(
                Text::new(label)
                    .set("x", 0)
                    .set("y", 0)
                    .set(
                        "transform",
                        format!("translate(18,{}) rotate(-90)", fmt(top + PANEL_H_PX / 2.0)),
                    )
                    .set("font-size", 13)
                    .set("font-family", FONT)
                    .set("text-anchor", "middle"),
            );
            if velocity {
                axes = axes.add(text_at(
                    "time (s)",
                    LEFT_PX + PLOT_W_PX / 2.0,
                    top + PANEL_H_PX + 34.0,
                    13,
                    "middle",
                ));
            }
            g = g.add(axes);
            // Velocity limits, dashed.
            if velocity && let Some(limits) = &self.velocity_limits {
                for (j, &l) in limits.iter().enumerate() {
                    for v in [l, -l] {
                        let y = y_of(v);
                        g = g.add(
                            Line::new()
                                .set("class", "limit")
                                .set("x1", fmt(LEFT_PX))
                                .set("y1", fmt(y))
                                .set("x2", fmt(LEFT_PX + PLOT_W_PX))
                                .set("y2", fmt(y))
                                .set("stroke", joint_colour(j))
                                .set("stroke-width", 1)
                                .set("stroke-dasharray", "6,4"),
                        );
                    }
                }
            }
            // Curves: one polyline per joint and piece, thinned to about one point per half
            // pixel (the ends of each piece kept).
            for j in 0..self.joints.len() {
                let mut joint = Group::new()
                    .set("class", "joint")
                    .add(Title::new(self.joints[j].clone()));
                for p in &self.pieces {
                    let values = if velocity { &p.qd } else { &p.q };
                    let mut pts = String::with_capacity(p.t.len() * 14);
                    let mut last_x = f64::NEG_INFINITY;
                    for (i, (&t, v)) in p.t.iter().zip(values).enumerate() {
                        let x = x_of(t);
                        if x - last_x >= 0.5 || i + 1 == p.t.len() {
                            let y = y_of(v.get(j).copied().unwrap_or(0.0));
                            if !pts.is_empty() {
                                pts.push(' ');
                            }
                            pts.push_str(&fmt(x));
                            pts.push(',');
                            pts.push_str(&fmt(y));
                            last_x = x;
                        }
                    }
                    joint = joint.add(
                        Polyline::new()
                            .set("points", pts)
                            .set("fill", "none")
                            .set("stroke", joint_colour(j))
                            .set("stroke-width", 1.6)
                            .set("stroke-linejoin", "round"),
                    );
                }
                g = g.add(joint);
            }
            g = g.add(
                Rectangle::new()
                    .set("x", fmt(LEFT_PX))
                    .set("y", fmt(top))
                    .set("width", fmt(PLOT_W_PX))
                    .set("height", fmt(PANEL_H_PX))
                    .set("fill", "none")
                    .set("stroke", "#444")
                    .set("stroke-width", 1),
            );
            doc = doc.add(g);
        }
        // Legend: a swatch per joint, then the bands and limits.
        let mut legend = Group::new().set("class", "legend");
        let mut y = TOP_PX + 8.0;
        let entry = |legend: Group, colour: &str, text: &str, dashed: bool, y: f64| {
            let mut line = Line::new()
                .set("x1", fmt(legend_x))
                .set("y1", fmt(y - 4.0))
                .set("x2", fmt(legend_x + 24.0))
                .set("y2", fmt(y - 4.0))
                .set("stroke", colour.to_string())
                .set("stroke-width", if dashed { 1.0 } else { 6.0 });
            if dashed {
                line = line.set("stroke-dasharray", "6,4");
            }
            legend.add(line).add(
                Text::new(text.to_string())
                    .set("x", fmt(legend_x + 32.0))
                    .set("y", fmt(y))
                    .set("font-size", 12)
                    .set("font-family", FONT),
            )
        };
        for (j, name) in self.joints.iter().enumerate() {
            legend = entry(legend, joint_colour(j), name, false, y);
            y += LEGEND_LINE_PX;
        }
        y += 6.0;
        legend = entry(legend, "#e8eef6", "motion (tinted bands)", false, y);
        y += LEGEND_LINE_PX;
        legend = entry(legend, "#f5c77e", "gripper action / event", false, y);
        y += LEGEND_LINE_PX;
        if self.velocity_limits.is_some() {
            legend = entry(legend, "#606060", "± velocity limit", true, y);
        }
        doc = doc.add(legend);
        let mut cy = panels_bottom + 48.0;
        for c in &self.captions {
            doc = doc.add(
                Text::new(c.clone())
                    .set("class", "caption")
                    .set("x", fmt(LEFT_PX))
                    .set("y", fmt(cy))
                    .set("font-size", 12)
                    .set("font-family", FONT),
            );
            cy += CAPTION_LINE_PX;
        }
        crate::text::printable(doc.to_string())
    }
}

fn joint_colour(j: usize) -> &'static str {
    JOINT_COLOURS[j % JOINT_COLOURS.len()]
}

/// Tick values in `[lo, hi]` at a step of 1, 2 or 5 × 10ᵏ giving about six ticks.
fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let range = hi - lo;
    if !(range.is_finite() && range > 0.0) {
        return Vec::new();
    }
    let raw = range / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil();
    let last = (hi / step).floor();
    if !(first.is_finite() && last.is_finite()) || last - first > 100.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut k = first;
    while k <= last {
        let v = k * step;
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        k += 1.0;
    }
    out
}

/// A tick's label: at most three decimals, trimmed.
fn tick_label(v: f64) -> String {
    crate::text::trimmed(v, 3)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["a".into(), "b".into()]
    }

    #[test]
    fn ticks_are_round_and_inside() {
        assert_eq!(
            nice_ticks(0.0, 12.0),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
        );
        let t = nice_ticks(-1.05, 1.05);
        assert!(t.contains(&0.0) && t.iter().all(|v| (-1.05..=1.05).contains(v)));
        assert!(nice_ticks(1.0, 1.0).is_empty());
    }

    #[test]
    fn bad_samples_are_refused_with_the_sample() {
        let mut p = TimePlot::new("t", &names()).unwrap();
        let e = p
            .piece(&[0.0, 1.0], &[vec![0.0, 0.0]], &[vec![0.0, 0.0]])
            .unwrap_err();
        assert!(e.to_string().contains("2 times but 1 position"), "{e}");
        let e = p
            .piece(&[0.0], &[vec![0.0]], &[vec![0.0, 0.0]])
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("sample 0: 1 position values for 2 joints"),
            "{e}"
        );
        let e = p
            .piece(&[0.0], &[vec![0.0, f64::NAN]], &[vec![0.0, 0.0]])
            .unwrap_err();
        assert!(e.to_string().contains("joint 1 is NaN"), "{e}");
        p.piece(
            &[0.0, 1.0],
            &[vec![0.0; 2], vec![1.0; 2]],
            &[vec![0.0; 2], vec![0.0; 2]],
        )
        .unwrap();
        // A later piece may not start before the earlier one ends.
        let e = p
            .piece(&[0.5], &[vec![0.0; 2]], &[vec![0.0; 2]])
            .unwrap_err();
        assert!(e.to_string().contains("before the sample before it"), "{e}");
        assert!(p.span("x", 1.0, 0.5, SpanKind::Motion).is_err());
        assert!(p.velocity_limits(&[1.0]).is_err());
        assert!(p.velocity_limits(&[1.0, 0.0]).is_err());
        assert!(TimePlot::new("t", &[]).is_err());
    }

    #[test]
    fn draws_a_polyline_per_joint_and_piece_and_is_deterministic() {
        let mut p = TimePlot::new("title", &names()).unwrap();
        let t: Vec<f64> = (0..=100).map(|i| f64::from(i) * 0.01).collect();
        let q: Vec<Vec<f64>> = t.iter().map(|&t| vec![t, -t]).collect();
        p.piece(&t, &q, &q).unwrap();
        let t2: Vec<f64> = t.iter().map(|x| x + 1.5).collect();
        p.piece(&t2, &q, &q).unwrap();
        p.span("first", 0.0, 1.0, SpanKind::Motion).unwrap();
        p.span("grip", 1.0, 1.5, SpanKind::Event).unwrap();
        p.span("attach", 1.5, 1.5, SpanKind::Event).unwrap();
        p.velocity_limits(&[1.0, 2.0]).unwrap();
        p.caption("a caption");
        let svg = p.to_svg();
        assert_eq!(svg, p.to_svg());
        // 2 panels × 2 joints × 2 pieces.
        assert_eq!(svg.matches("<polyline").count(), 8);
        // ± limits per joint, velocity panel only.
        assert_eq!(svg.matches("class=\"limit\"").count(), 4);
        assert!(svg.contains("joint position (rad)") && svg.contains("time (s)"));
        assert!(svg.contains("a caption") && svg.contains("grip") && svg.contains("attach"));
        // Each span is drawn on both panels, labelled once.
        assert_eq!(svg.matches("<g class=\"event\"").count(), 4);
        assert_eq!(svg.matches("<g class=\"motion\"").count(), 2);
    }
}
