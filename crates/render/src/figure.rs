//! Panels, sheets and their SVG output.

use crate::text::trimmed_px as fmt;
use handey_scanline::{Frame, Polygon, Region};
use svg::Document;
use svg::node::element::{Circle, Group, Line, Polyline, Rectangle, Text, Title};

/// How a region is painted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fill {
    /// A solid, slightly transparent fill of the given CSS colour.
    Solid(&'static str),
    /// The paper's convention: one horizontal line per run (scan line), in the given colour.
    ScanLines(&'static str),
}

#[derive(Debug, Clone)]
enum Item {
    Region {
        label: String,
        runs: Vec<(i32, i32, i32)>,
        fill: Fill,
    },
    Outline {
        label: String,
        rings: Vec<Vec<[f64; 2]>>,
        colour: &'static str,
    },
    Path {
        label: String,
        points: Vec<[f64; 2]>,
        colour: &'static str,
    },
    Marker {
        label: String,
        point: [f64; 2],
        colour: &'static str,
    },
}

impl Item {
    fn label(&self) -> &str {
        match self {
            Item::Region { label, .. }
            | Item::Outline { label, .. }
            | Item::Path { label, .. }
            | Item::Marker { label, .. } => label,
        }
    }
}

/// One picture of a scan-line frame (grasp-plane coordinates in metres, y up).
#[derive(Debug, Clone)]
pub struct Panel {
    title: String,
    frame: Frame,
    items: Vec<Item>,
}

const PANEL_PX: f64 = 360.0;
const LEGEND_LINE_PX: f64 = 16.0;
const TITLE_PX: f64 = 22.0;
const SCALE_PX: f64 = 26.0;
const GAP_PX: f64 = 18.0;

impl Panel {
    /// An empty panel over `frame`.
    pub fn new(title: impl Into<String>, frame: Frame) -> Panel {
        Panel {
            title: title.into(),
            frame,
            items: Vec::new(),
        }
    }

    /// Adds a region of the panel's grid (cells outside the frame are ignored).
    pub fn region(&mut self, label: impl Into<String>, region: &Region, fill: Fill) -> &mut Self {
        self.items.push(Item::Region {
            label: label.into(),
            runs: region.runs().collect(),
            fill,
        });
        self
    }

    /// Adds a polygon outline (grasp-plane metres).
    pub fn outline(
        &mut self,
        label: impl Into<String>,
        polygon: &Polygon,
        colour: &'static str,
    ) -> &mut Self {
        self.items.push(Item::Outline {
            label: label.into(),
            rings: polygon.rings.clone(),
            colour,
        });
        self
    }

    /// Adds a polyline path (grasp-plane metres).
    pub fn path(
        &mut self,
        label: impl Into<String>,
        points: &[[f64; 2]],
        colour: &'static str,
    ) -> &mut Self {
        self.items.push(Item::Path {
            label: label.into(),
            points: points.to_vec(),
            colour,
        });
        self
    }

    /// Adds a point marker (grasp-plane metres).
    pub fn marker(
        &mut self,
        label: impl Into<String>,
        point: [f64; 2],
        colour: &'static str,
    ) -> &mut Self {
        self.items.push(Item::Marker {
            label: label.into(),
            point,
            colour,
        });
        self
    }

    fn scale(&self) -> f64 {
        let w = f64::from(self.frame.width.max(1)) * self.frame.cell;
        let h = f64::from(self.frame.height.max(1)) * self.frame.cell;
        PANEL_PX / w.max(h)
    }

    fn plot_size(&self) -> (f64, f64) {
        let s = self.scale();
        (
            f64::from(self.frame.width) * self.frame.cell * s,
            f64::from(self.frame.height) * self.frame.cell * s,
        )
    }

    fn legend_entries(&self) -> usize {
        let mut seen: Vec<&str> = Vec::new();
        for it in &self.items {
            if !it.label().is_empty() && !seen.contains(&it.label()) {
                seen.push(it.label());
            }
        }
        seen.len()
    }

    fn total_height(&self) -> f64 {
        TITLE_PX + PANEL_PX + SCALE_PX + LEGEND_LINE_PX * self.legend_entries() as f64
    }

    /// Maps grasp-plane metres to panel pixels (y flipped so that +y is up).
    fn to_px(&self, p: [f64; 2]) -> (f64, f64) {
        let s = self.scale();
        let (_, h) = self.plot_size();
        (
            (p[0] - self.frame.origin[0]) * s,
            h - (p[1] - self.frame.origin[1]) * s,
        )
    }

    fn render(&self, x0: f64, y0: f64) -> Group {
        let s = self.scale();
        let cell_px = self.frame.cell * s;
        let (w, h) = self.plot_size();
        let mut g = Group::new().set("transform", format!("translate({x0:.2},{y0:.2})"));
        g = g.add(
            Text::new(self.title.clone())
                .set("x", 0)
                .set("y", 15)
                .set("font-size", 14)
                .set("font-family", "sans-serif"),
        );
        let mut plot = Group::new().set("transform", format!("translate(0,{TITLE_PX})"));
        plot = plot.add(
            Rectangle::new()
                .set("width", fmt(w))
                .set("height", fmt(h))
                .set("fill", "white")
                .set("stroke", "#444")
                .set("stroke-width", 1),
        );
        for item in &self.items {
            plot = plot.add(self.render_item(item, cell_px));
        }
        g = g.add(plot);
        // Scale bar: a round length near a quarter of the panel's width.
        let width_m = f64::from(self.frame.width) * self.frame.cell;
        let bar_m = nice_length(width_m / 4.0);
        let bar_px = bar_m * s;
        let yb = TITLE_PX + h + 12.0;
        g = g
            .add(
                Line::new()
                    .set("x1", 0)
                    .set("y1", fmt(yb))
                    .set("x2", fmt(bar_px))
                    .set("y2", fmt(yb))
                    .set("stroke", "black")
                    .set("stroke-width", 3),
            )
            .add(
                Text::new(format!(
                    "{} (cell {} mm)",
                    length_label(bar_m),
                    fmt(self.frame.cell * 1e3)
                ))
                .set("x", fmt(bar_px + 6.0))
                .set("y", fmt(yb + 4.0))
                .set("font-size", 11)
                .set("font-family", "sans-serif"),
            );
        // Legend.
        let mut seen: Vec<&str> = Vec::new();
        let mut yl = TITLE_PX + h + SCALE_PX;
        for item in &self.items {
            let label = item.label();
            if label.is_empty() || seen.contains(&label) {
                continue;
            }
            seen.push(label);
            let swatch = match item {
                Item::Region {
                    fill: Fill::Solid(c),
                    ..
                } => Rectangle::new().set("fill", *c).set("fill-opacity", 0.55),
                Item::Region {
                    fill: Fill::ScanLines(c),
                    ..
                } => Rectangle::new()
                    .set("fill", "white")
                    .set("stroke", *c)
                    .set("stroke-dasharray", "1,1"),
                Item::Outline { colour, .. } => {
                    Rectangle::new().set("fill", "none").set("stroke", *colour)
                }
                Item::Path { colour, .. } | Item::Marker { colour, .. } => {
                    Rectangle::new().set("fill", *colour)
                }
            };
            g = g
                .add(
                    swatch
                        .set("x", 0)
                        .set("y", fmt(yl))
                        .set("width", 12)
                        .set("height", 10),
                )
                .add(
                    Text::new(label.to_string())
                        .set("x", 18)
                        .set("y", fmt(yl + 9.0))
                        .set("font-size", 11)
                        .set("font-family", "sans-serif"),
                );
            yl += LEGEND_LINE_PX;
        }
        g
    }

    fn render_item(&self, item: &Item, cell_px: f64) -> Group {
        let (_, h) = self.plot_size();
        let mut g = Group::new().add(Title::new(item.label().to_string()));
        match item {
            Item::Region { runs, fill, .. } => {
                for &(j, a, b) in runs {
                    let x = f64::from(a) * cell_px;
                    let len = f64::from(b - a) * cell_px;
                    let y_top = h - f64::from(j + 1) * cell_px;
                    match fill {
                        Fill::Solid(c) => {
                            g = g.add(
                                Rectangle::new()
                                    .set("x", fmt(x))
                                    .set("y", fmt(y_top))
                                    .set("width", fmt(len))
                                    .set("height", fmt(cell_px))
                                    .set("fill", *c)
                                    .set("fill-opacity", 0.55),
                            );
                        }
                        Fill::ScanLines(c) => {
                            let y = y_top + cell_px / 2.0;
                            g = g.add(
                                Line::new()
                                    .set("x1", fmt(x))
                                    .set("y1", fmt(y))
                                    .set("x2", fmt(x + len))
                                    .set("y2", fmt(y))
                                    .set("stroke", *c)
                                    .set("stroke-width", fmt((cell_px * 0.5).max(0.3))),
                            );
                        }
                    }
                }
            }
            Item::Outline { rings, colour, .. } => {
                for ring in rings {
                    let mut pts: Vec<String> = ring
                        .iter()
                        .map(|&p| {
                            let (x, y) = self.to_px(p);
                            format!("{},{}", fmt(x), fmt(y))
                        })
                        .collect();
                    if let Some(first) = pts.first().cloned() {
                        pts.push(first);
                    }
                    g = g.add(
                        Polyline::new()
                            .set("points", pts.join(" "))
                            .set("fill", "none")
                            .set("stroke", *colour)
                            .set("stroke-width", 1.5),
                    );
                }
            }
            Item::Path { points, colour, .. } => {
                let pts: Vec<String> = points
                    .iter()
                    .map(|&p| {
                        let (x, y) = self.to_px(p);
                        format!("{},{}", fmt(x), fmt(y))
                    })
                    .collect();
                g = g.add(
                    Polyline::new()
                        .set("points", pts.join(" "))
                        .set("fill", "none")
                        .set("stroke", *colour)
                        .set("stroke-width", 2),
                );
                for &p in points {
                    let (x, y) = self.to_px(p);
                    g = g.add(
                        Circle::new()
                            .set("cx", fmt(x))
                            .set("cy", fmt(y))
                            .set("r", 2.5)
                            .set("fill", *colour),
                    );
                }
            }
            Item::Marker { point, colour, .. } => {
                let (x, y) = self.to_px(*point);
                g = g.add(
                    Circle::new()
                        .set("cx", fmt(x))
                        .set("cy", fmt(y))
                        .set("r", 5)
                        .set("fill", "none")
                        .set("stroke", *colour)
                        .set("stroke-width", 2),
                );
            }
        }
        g
    }
}

/// A titled grid of panels, rendered as one SVG document.
#[derive(Debug, Clone)]
pub struct Sheet {
    title: String,
    columns: usize,
    panels: Vec<Panel>,
}

impl Sheet {
    /// An empty sheet with `columns` panels per row (at least one).
    pub fn new(title: impl Into<String>, columns: usize) -> Sheet {
        Sheet {
            title: title.into(),
            columns: columns.max(1),
            panels: Vec::new(),
        }
    }

    /// Adds a panel (builder style).
    pub fn with_panel(mut self, panel: Panel) -> Sheet {
        self.panels.push(panel);
        self
    }

    /// Adds a panel.
    pub fn push(&mut self, panel: Panel) {
        self.panels.push(panel);
    }

    /// Number of panels.
    pub fn len(&self) -> usize {
        self.panels.len()
    }

    /// True when the sheet has no panel.
    pub fn is_empty(&self) -> bool {
        self.panels.is_empty()
    }

    /// The SVG document as text (deterministic: the same input gives the same bytes).
    pub fn to_svg(&self) -> String {
        let rows = self.panels.chunks(self.columns);
        let mut y = 40.0;
        let mut doc_groups = Vec::new();
        for row in rows {
            let row_h = row.iter().map(Panel::total_height).fold(0.0, f64::max);
            for (c, panel) in row.iter().enumerate() {
                let x = GAP_PX + c as f64 * (PANEL_PX + GAP_PX);
                doc_groups.push(panel.render(x, y));
            }
            y += row_h + GAP_PX;
        }
        let width =
            GAP_PX + self.columns.min(self.panels.len().max(1)) as f64 * (PANEL_PX + GAP_PX);
        let mut doc = Document::new()
            .set("viewBox", (0, 0, fmt(width), fmt(y)))
            .set("width", fmt(width))
            .set("height", fmt(y))
            .add(
                Rectangle::new()
                    .set("width", "100%")
                    .set("height", "100%")
                    .set("fill", "white"),
            )
            .add(
                Text::new(self.title.clone())
                    .set("x", GAP_PX)
                    .set("y", 26)
                    .set("font-size", 18)
                    .set("font-family", "sans-serif")
                    .set("font-weight", "bold"),
            );
        for g in doc_groups {
            doc = doc.add(g);
        }
        doc.to_string()
    }
}

/// The largest 1, 2 or 5 × 10^k not above `x` (x > 0), or `x` itself when not finite/positive.
fn nice_length(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    let m = x / p;
    let k = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    k * p
}

fn length_label(m: f64) -> String {
    if m >= 1.0 {
        format!("{} m", fmt(m))
    } else if m >= 0.01 {
        format!("{} cm", fmt(m * 100.0))
    } else {
        format!("{} mm", fmt(m * 1000.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_lengths_are_round_and_not_above_the_input() {
        for (x, want) in [
            (0.023, 0.02),
            (0.06, 0.05),
            (0.0013, 0.001),
            (1.7, 1.0),
            (9.9, 5.0),
        ] {
            let got = nice_length(x);
            assert!((got - want).abs() < 1e-12, "{x} -> {got}, want {want}");
        }
        assert_eq!(length_label(0.02), "2 cm");
        assert_eq!(length_label(0.005), "5 mm");
    }

    #[test]
    fn format_trims_and_has_no_negative_zero() {
        assert_eq!(fmt(1.50), "1.5");
        assert_eq!(fmt(2.0), "2");
        assert_eq!(fmt(-0.001), "0");
    }
}
