//! Panels, sheets and their SVG output.

use crate::axes::{FONT, multiples, text_at, white_background};
use crate::joint_map::Stroke;
use crate::text::{trimmed, trimmed_px as fmt};
use handey_scanline::{Frame, Polygon, Region};
use std::fmt::Write as _;
use svg::Document;
use svg::node::Blob;
use svg::node::element::{
    Circle, Group, Line, Path, Polygon as SvgPolygon, Polyline, Rectangle, Text, Title,
};

/// How a region is painted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fill {
    /// A solid, slightly transparent fill of the given CSS colour.
    Solid(&'static str),
    /// The paper's convention: one horizontal line per run (scan line), in the given colour.
    ScanLines(&'static str),
    /// Only the region's boundary (the edges between its cells and the others), as a line in
    /// the given colour: e.g. the gripper-free cells outlined over constraints drawn inside
    /// and outside them.
    Outline(&'static str),
}

impl Fill {
    fn colour(self) -> &'static str {
        match self {
            Fill::Solid(c) | Fill::ScanLines(c) | Fill::Outline(c) => c,
        }
    }
}

#[derive(Debug, Clone)]
enum Item {
    Region {
        label: String,
        runs: Vec<(i32, i32, i32)>,
        cells: u64,
        fill: Fill,
    },
    Outline {
        label: String,
        rings: Vec<Vec<[f64; 2]>>,
        colour: &'static str,
        stroke: Stroke,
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

/// The "up" arrow of a panel: a direction in the panel's frame and its label.
#[derive(Debug, Clone)]
struct UpArrow {
    direction: [f64; 2],
    label: String,
}

/// One picture of a scan-line frame (grasp-plane coordinates in metres, y up).
///
/// Layers are drawn in order — regions, outlines, paths, markers — and then, on top, every
/// *small* region (a few cells, under [`Panel::SMALL_REGION_PX2`] square pixels) again at full
/// strength inside a ring in its colour, so that neither its size nor a marker on it hides it
/// (regions drawn as [`Fill::Outline`] excepted: their boundary is already a line on top).
/// The legend lists every label once with a swatch of how it is drawn, the white background
/// first when [`background`](Panel::background) names it; small regions say how many cells
/// they have, empty ones say "(none)". Optional: [`axes`](Panel::axes) with tick labels, an
/// [`up_arrow`](Panel::up_arrow).
#[derive(Debug, Clone)]
pub struct Panel {
    title: String,
    frame: Frame,
    items: Vec<Item>,
    axes: Option<(String, String)>,
    up: Vec<UpArrow>,
    background: Option<String>,
}

const PANEL_PX: f64 = 360.0;
const LEGEND_LINE_PX: f64 = 16.0;
const TITLE_PX: f64 = 22.0;
const SCALE_PX: f64 = 26.0;
/// The scale-bar row with an up arrow beside it; each further arrow adds a row below.
const SCALE_UP_PX: f64 = 44.0;
const UP_ROW_PX: f64 = 38.0;
const GAP_PX: f64 = 18.0;
/// Room left of the plot for the y tick labels and axis label, and below it for the x ones.
const AXIS_LEFT_PX: f64 = 50.0;
const AXIS_BOTTOM_PX: f64 = 34.0;
const TICK_PX: f64 = 4.0;
const UP_RADIUS_PX: f64 = 16.0;
const HALO: &str = "#ffffff";

impl Panel {
    /// Regions drawn on fewer square pixels than this are emphasised (ringed, drawn on top).
    pub const SMALL_REGION_PX2: f64 = 160.0;

    /// An empty panel over `frame`.
    pub fn new(title: impl Into<String>, frame: Frame) -> Panel {
        Panel {
            title: title.into(),
            frame,
            items: Vec::new(),
            axes: None,
            up: Vec::new(),
            background: None,
        }
    }

    /// Adds a region of the panel's grid (cells outside the frame are ignored).
    pub fn region(&mut self, label: impl Into<String>, region: &Region, fill: Fill) -> &mut Self {
        self.items.push(Item::Region {
            label: label.into(),
            runs: region.runs().collect(),
            cells: region.area(),
            fill,
        });
        self
    }

    /// Adds a polygon outline (grasp-plane metres), solid.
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
            stroke: Stroke::Solid,
        });
        self
    }

    /// Adds the outline of `polygon` (given in its own frame, metres) placed at `pose =
    /// [x, y, θ]` of the panel's frame: turned by θ (radians, counter-clockwise) about its
    /// origin, then moved by `(x, y)` — e.g. a gripper footprint (fingers, body, flange, as the
    /// rings of one polygon or as separate outlines) at a grasp-plane configuration.
    pub fn outline_at(
        &mut self,
        label: impl Into<String>,
        polygon: &Polygon,
        pose: [f64; 3],
        colour: &'static str,
        stroke: Stroke,
    ) -> &mut Self {
        let placed = polygon.rotated(pose[2]).translated([pose[0], pose[1]]);
        self.items.push(Item::Outline {
            label: label.into(),
            rings: placed.rings,
            colour,
            stroke,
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

    /// Draws axes with ticks and tick labels in the panel's frame (metres) along the bottom
    /// and the left of the plot, labelled `x_label` and `y_label` (say which frame and unit,
    /// e.g. `"x (m, grasp frame)"`).
    pub fn axes(&mut self, x_label: impl Into<String>, y_label: impl Into<String>) -> &mut Self {
        self.axes = Some((x_label.into(), y_label.into()));
        self
    }

    /// Draws an arrow labelled "up" beside the scale bar, pointing along `direction`: the world's
    /// up direction given in the panel's frame (its in-plane components; length at most 1, the
    /// arrow is shortened with it). A direction nearly normal to the plane (in-plane length
    /// under 0.2) is drawn as a dot with "(⟂ plane)"; non-finite components count as 0. The
    /// arrow's group carries the direction drawn as `data-direction="x y"`.
    pub fn up_arrow(&mut self, direction: [f64; 2]) -> &mut Self {
        self.up_arrow_labelled(direction, "up")
    }

    /// Like [`up_arrow`](Self::up_arrow) with another label (e.g. "up at putdown"). Each call
    /// adds an arrow (e.g. one per phase on a panel about both); the first sits beside the
    /// scale bar, the others below it.
    pub fn up_arrow_labelled(
        &mut self,
        direction: [f64; 2],
        label: impl Into<String>,
    ) -> &mut Self {
        self.up.push(UpArrow {
            direction: direction.map(|x| if x.is_finite() { x } else { 0.0 }),
            label: label.into(),
        });
        self
    }

    /// Names what the white background means (e.g. "free"): the legend's first entry.
    pub fn background(&mut self, label: impl Into<String>) -> &mut Self {
        self.background = Some(label.into());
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

    /// Left of the plot inside the panel.
    fn plot_x0(&self) -> f64 {
        if self.axes.is_some() {
            AXIS_LEFT_PX
        } else {
            0.0
        }
    }

    fn width(&self) -> f64 {
        self.plot_x0() + PANEL_PX
    }

    fn below_plot(&self) -> f64 {
        (if self.axes.is_some() {
            AXIS_BOTTOM_PX
        } else {
            0.0
        }) + if self.up.is_empty() {
            SCALE_PX
        } else {
            SCALE_UP_PX + UP_ROW_PX * (self.up.len() - 1) as f64
        }
    }

    /// The legend: (label, index of the first item with it), the background first as `None`.
    fn legend_entries(&self) -> Vec<(&str, Option<usize>)> {
        let mut out: Vec<(&str, Option<usize>)> = Vec::new();
        if let Some(b) = &self.background {
            out.push((b, None));
        }
        for (i, it) in self.items.iter().enumerate() {
            let l = it.label();
            if !l.is_empty() && !out.iter().any(|(seen, _)| *seen == l) {
                out.push((l, Some(i)));
            }
        }
        out
    }

    fn total_height(&self) -> f64 {
        TITLE_PX
            + PANEL_PX
            + self.below_plot()
            + LEGEND_LINE_PX * self.legend_entries().len() as f64
    }

    /// Maps grasp-plane metres to plot pixels (y flipped so that +y is up).
    fn to_px(&self, p: [f64; 2]) -> (f64, f64) {
        let s = self.scale();
        let (_, h) = self.plot_size();
        (
            (p[0] - self.frame.origin[0]) * s,
            h - (p[1] - self.frame.origin[1]) * s,
        )
    }

    fn cell_px(&self) -> f64 {
        self.frame.cell * self.scale()
    }

    /// A region drawn on fewer than [`Panel::SMALL_REGION_PX2`] square pixels, not empty.
    fn is_small(&self, cells: u64) -> bool {
        let c = self.cell_px();
        cells > 0 && (cells as f64) * c * c < Self::SMALL_REGION_PX2
    }

    fn render(&self, x0: f64, y0: f64) -> Group {
        let s = self.scale();
        let (w, h) = self.plot_size();
        let px0 = self.plot_x0();
        let mut g = Group::new()
            .set("class", "panel")
            .set("transform", format!("translate({x0:.2},{y0:.2})"));
        g = g.add(
            Text::new(self.title.clone())
                .set("x", 0)
                .set("y", 15)
                .set("font-size", 14)
                .set("font-family", FONT),
        );
        // The mapping back from plot pixels to metres, for readers of the SVG (and tests):
        // x = origin x + px / scale, y = origin y + (height - py) / scale.
        let mut plot = Group::new()
            .set("class", "plot")
            .set("transform", format!("translate({},{TITLE_PX})", fmt(px0)))
            .set(
                "data-origin",
                format!(
                    "{} {}",
                    trimmed(self.frame.origin[0], 9),
                    trimmed(self.frame.origin[1], 9)
                ),
            )
            .set("data-px-per-m", trimmed(s, 6))
            .set("data-height", fmt(h));
        plot = plot.add(
            Rectangle::new()
                .set("width", fmt(w))
                .set("height", fmt(h))
                .set("fill", "white"),
        );
        for item in &self.items {
            plot = plot.add(self.render_item(item));
        }
        // Small regions again on top of everything, ringed.
        for item in &self.items {
            if let Item::Region {
                label,
                runs,
                cells,
                fill,
            } = item
                && !matches!(fill, Fill::Outline(_))
                && self.is_small(*cells)
            {
                plot = plot.add(self.emphasis(label, runs, fill.colour()));
            }
        }
        plot = plot.add(
            Rectangle::new()
                .set("width", fmt(w))
                .set("height", fmt(h))
                .set("fill", "none")
                .set("stroke", "#444")
                .set("stroke-width", 1),
        );
        if let Some((xl, yl)) = &self.axes {
            plot = plot.add(self.render_axes(xl, yl));
        }
        g = g.add(plot);
        // Scale bar: a round length near a quarter of the panel's width.
        let width_m = f64::from(self.frame.width) * self.frame.cell;
        let bar_m = nice_length(width_m / 4.0);
        let bar_px = bar_m * s;
        let row = TITLE_PX
            + h
            + if self.axes.is_some() {
                AXIS_BOTTOM_PX
            } else {
                0.0
            };
        let yb = row + 12.0;
        g = g
            .add(
                Line::new()
                    .set("class", "scale-bar")
                    .set("x1", fmt(px0))
                    .set("y1", fmt(yb))
                    .set("x2", fmt(px0 + bar_px))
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
                .set("x", fmt(px0 + bar_px + 6.0))
                .set("y", fmt(yb + 4.0))
                .set("font-size", 11)
                .set("font-family", FONT),
            );
        for (i, up) in self.up.iter().enumerate() {
            g = g.add(render_up_arrow(
                up,
                px0 + w - UP_RADIUS_PX - 2.0,
                row + 4.0 + UP_RADIUS_PX + UP_ROW_PX * i as f64,
            ));
        }
        // Legend.
        let mut yl = TITLE_PX + h + self.below_plot();
        for (label, item) in self.legend_entries() {
            let (swatch, text) = match item.and_then(|i| self.items.get(i)) {
                Some(item) => (self.swatch(item), self.legend_text(label, item)),
                None => (
                    Group::new().add(
                        Rectangle::new()
                            .set("width", 12)
                            .set("height", 10)
                            .set("fill", "white")
                            .set("stroke", "#444"),
                    ),
                    label.to_string(),
                ),
            };
            g = g.add(
                Group::new()
                    .set("class", "legend-entry")
                    .add(swatch.set("transform", format!("translate({},{})", fmt(px0), fmt(yl))))
                    .add(
                        Text::new(text)
                            .set("x", fmt(px0 + 18.0))
                            .set("y", fmt(yl + 9.0))
                            .set("font-size", 11)
                            .set("font-family", FONT),
                    ),
            );
            yl += LEGEND_LINE_PX;
        }
        g
    }

    /// The legend text of `label`: with the cell count of a small region, "(none)" for an
    /// empty one (summed over the regions with that label).
    fn legend_text(&self, label: &str, item: &Item) -> String {
        let Item::Region { fill, .. } = item else {
            return label.to_string();
        };
        let cells: u64 = self
            .items
            .iter()
            .filter_map(|it| match it {
                Item::Region {
                    label: l, cells, ..
                } if l == label => Some(*cells),
                _ => None,
            })
            .sum();
        if cells == 0 {
            format!("{label} (none)")
        } else if !matches!(fill, Fill::Outline(_)) && self.is_small(cells) {
            let s = if cells == 1 { "" } else { "s" };
            format!("{label} ({cells} cell{s}, ringed)")
        } else {
            label.to_string()
        }
    }

    /// A 12 × 10 px swatch drawn as `item` is.
    fn swatch(&self, item: &Item) -> Group {
        let g = Group::new().set("class", "swatch");
        match item {
            Item::Region {
                fill: Fill::Solid(c),
                ..
            } => g.add(
                Rectangle::new()
                    .set("width", 12)
                    .set("height", 10)
                    .set("fill", *c)
                    .set("fill-opacity", 0.55)
                    .set("stroke", *c),
            ),
            Item::Region {
                fill: Fill::ScanLines(c),
                ..
            } => {
                let mut g = g.add(
                    Rectangle::new()
                        .set("width", 12)
                        .set("height", 10)
                        .set("fill", "white")
                        .set("stroke", *c)
                        .set("stroke-opacity", 0.5),
                );
                for y in [2.0, 5.0, 8.0] {
                    g = g.add(
                        Line::new()
                            .set("x1", 0)
                            .set("y1", fmt(y))
                            .set("x2", 12)
                            .set("y2", fmt(y))
                            .set("stroke", *c)
                            .set("stroke-width", fmt(self.scan_line_width().min(1.5))),
                    );
                }
                g
            }
            Item::Region {
                fill: Fill::Outline(c),
                ..
            } => g.add(
                Rectangle::new()
                    .set("width", 12)
                    .set("height", 10)
                    .set("fill", "white")
                    .set("stroke", *c)
                    .set("stroke-width", 2),
            ),
            Item::Outline { colour, stroke, .. } => {
                let r = Rectangle::new()
                    .set("width", 12)
                    .set("height", 10)
                    .set("fill", "none")
                    .set("stroke", *colour)
                    .set("stroke-width", 1.5);
                g.add(match stroke {
                    Stroke::Solid => r,
                    Stroke::Dashed => r.set("stroke-dasharray", "3,2"),
                })
            }
            Item::Path { colour, .. } => g
                .add(
                    Line::new()
                        .set("x1", 0)
                        .set("y1", 5)
                        .set("x2", 12)
                        .set("y2", 5)
                        .set("stroke", *colour)
                        .set("stroke-width", 2),
                )
                .add(
                    Circle::new()
                        .set("cx", 6)
                        .set("cy", 5)
                        .set("r", 2.5)
                        .set("fill", *colour),
                ),
            Item::Marker { colour, .. } => g.add(
                Circle::new()
                    .set("cx", 6)
                    .set("cy", 5)
                    .set("r", 4)
                    .set("fill", "none")
                    .set("stroke", *colour)
                    .set("stroke-width", 2),
            ),
        }
    }

    fn scan_line_width(&self) -> f64 {
        (self.cell_px() * 0.5).max(0.3)
    }

    fn points_attr(&self, points: impl IntoIterator<Item = [f64; 2]>) -> String {
        points
            .into_iter()
            .map(|p| {
                let (x, y) = self.to_px(p);
                format!("{},{}", fmt(x), fmt(y))
            })
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn render_item(&self, item: &Item) -> Group {
        let cell_px = self.cell_px();
        let (_, h) = self.plot_size();
        let mut g = Group::new().add(Title::new(item.label().to_string()));
        match item {
            Item::Region {
                runs,
                fill: Fill::Outline(c),
                ..
            } => {
                let d = boundary_path(runs, cell_px, h);
                g = g
                    .set("class", "region-outline")
                    .add(
                        Path::new()
                            .set("d", d.clone())
                            .set("fill", "none")
                            .set("stroke", HALO)
                            .set("stroke-opacity", 0.85)
                            .set("stroke-width", 4)
                            .set("stroke-linecap", "square"),
                    )
                    .add(
                        Path::new()
                            .set("d", d)
                            .set("fill", "none")
                            .set("stroke", *c)
                            .set("stroke-width", 2)
                            .set("stroke-linecap", "square"),
                    );
            }
            Item::Region { runs, fill, .. } => {
                g = g.set("class", "region");
                // One text node holding every run's element, written exactly as the svg
                // crate writes an element (attributes sorted by name, one per line): an
                // element object per run is slow to build and to write. The colours are
                // `#rrggbb` constants, which need no escaping.
                let mut runs_svg = String::with_capacity(runs.len() * 100);
                let line_width = fmt(self.scan_line_width());
                for &(j, a, b) in runs {
                    let x = f64::from(a) * cell_px;
                    let len = f64::from(b - a) * cell_px;
                    let y_top = h - f64::from(j + 1) * cell_px;
                    if !runs_svg.is_empty() && !matches!(fill, Fill::Outline(_)) {
                        runs_svg.push('\n');
                    }
                    // Writing into a String cannot fail.
                    let _ = match fill {
                        Fill::Solid(c) => write!(
                            runs_svg,
                            r#"<rect fill="{c}" fill-opacity="0.55" height="{}" width="{}" x="{}" y="{}"/>"#,
                            fmt(cell_px),
                            fmt(len),
                            fmt(x),
                            fmt(y_top)
                        ),
                        // Drawn by the arm above.
                        Fill::Outline(_) => Ok(()),
                        Fill::ScanLines(c) => {
                            let y = fmt(y_top + cell_px / 2.0);
                            write!(
                                runs_svg,
                                r#"<line stroke="{c}" stroke-width="{line_width}" x1="{}" x2="{}" y1="{y}" y2="{y}"/>"#,
                                fmt(x),
                                fmt(x + len)
                            )
                        }
                    };
                }
                if !runs_svg.is_empty() {
                    g = g.add(Blob::new(runs_svg));
                }
            }
            Item::Outline {
                rings,
                colour,
                stroke,
                ..
            } => {
                for ring in rings {
                    let mut pts = ring.clone();
                    pts.extend(ring.first().copied());
                    let pts = self.points_attr(pts);
                    // A white halo under the line keeps it readable over scan lines.
                    g = g.add(
                        Polyline::new()
                            .set("points", pts.clone())
                            .set("fill", "none")
                            .set("stroke", HALO)
                            .set("stroke-opacity", 0.85)
                            .set("stroke-width", 3.5)
                            .set("stroke-linejoin", "round"),
                    );
                    let line = Polyline::new()
                        .set("class", "outline")
                        .set("points", pts)
                        .set("fill", "none")
                        .set("stroke", *colour)
                        .set("stroke-width", 1.5)
                        .set("stroke-linejoin", "round");
                    g = g.add(match stroke {
                        Stroke::Solid => line,
                        Stroke::Dashed => line.set("stroke-dasharray", "5,3"),
                    });
                }
            }
            Item::Path { points, colour, .. } => {
                let pts = self.points_attr(points.iter().copied());
                g = g
                    .add(
                        Polyline::new()
                            .set("points", pts.clone())
                            .set("fill", "none")
                            .set("stroke", HALO)
                            .set("stroke-opacity", 0.85)
                            .set("stroke-width", 4)
                            .set("stroke-linejoin", "round"),
                    )
                    .add(
                        Polyline::new()
                            .set("class", "path")
                            .set("points", pts)
                            .set("fill", "none")
                            .set("stroke", *colour)
                            .set("stroke-width", 2)
                            .set("stroke-linejoin", "round"),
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
                g = g
                    .add(
                        Circle::new()
                            .set("cx", fmt(x))
                            .set("cy", fmt(y))
                            .set("r", 5)
                            .set("fill", "none")
                            .set("stroke", HALO)
                            .set("stroke-width", 4),
                    )
                    .add(
                        Circle::new()
                            .set("class", "marker")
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

    /// A small region drawn again at full strength, with a ring (white under the colour)
    /// around it — one ring when it is compact, one per run otherwise.
    fn emphasis(&self, label: &str, runs: &[(i32, i32, i32)], colour: &'static str) -> Group {
        let c = self.cell_px();
        let (_, h) = self.plot_size();
        let mut g = Group::new()
            .set("class", "small-region")
            .add(Title::new(label.to_string()));
        let rect = |j: i32, a: i32, b: i32| {
            (
                f64::from(a) * c,
                h - f64::from(j + 1) * c,
                f64::from(b - a) * c,
                c,
            )
        };
        for &(j, a, b) in runs {
            let (x, y, w, hh) = rect(j, a, b);
            g = g.add(
                Rectangle::new()
                    .set("x", fmt(x))
                    .set("y", fmt(y))
                    .set("width", fmt(w))
                    .set("height", fmt(hh))
                    .set("fill", colour),
            );
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &(j, a, b) in runs {
            let (x, y, w, hh) = rect(j, a, b);
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x + w), hi[1].max(y + hh)];
        }
        let compact = (hi[0] - lo[0]).hypot(hi[1] - lo[1]) <= 30.0;
        let rings: Vec<(f64, f64, f64)> = if compact {
            let r = 0.5 * (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
            vec![(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), r)]
        } else {
            runs.iter()
                .map(|&(j, a, b)| {
                    let (x, y, w, hh) = rect(j, a, b);
                    (x + 0.5 * w, y + 0.5 * hh, 0.5 * w.hypot(hh))
                })
                .collect()
        };
        for (cx, cy, r) in rings {
            let r = (r + 5.0).max(9.0);
            for (stroke, width) in [(HALO, 4.0), (colour, 2.0)] {
                g = g.add(
                    Circle::new()
                        .set("class", if stroke == HALO { "halo-under" } else { "halo" })
                        .set("cx", fmt(cx))
                        .set("cy", fmt(cy))
                        .set("r", fmt(r))
                        .set("fill", "none")
                        .set("stroke", stroke)
                        .set("stroke-width", width),
                );
            }
        }
        g
    }

    /// Ticks and tick labels (metres, the panel's frame) below and left of the plot, and the
    /// axis labels.
    fn render_axes(&self, x_label: &str, y_label: &str) -> Group {
        let (w, h) = self.plot_size();
        let [ox, oy] = self.frame.origin;
        let wm = f64::from(self.frame.width) * self.frame.cell;
        let hm = f64::from(self.frame.height) * self.frame.cell;
        let mut g = Group::new().set("class", "axes");
        for (along_x, lo, hi) in [(true, ox, ox + wm), (false, oy, oy + hm)] {
            let (step, values) = ticks(lo, hi);
            for v in values {
                let label = tick_label(v, step);
                let (x1, y1, x2, y2, tx, ty, anchor) = if along_x {
                    let (x, _) = self.to_px([v, oy]);
                    (x, h, x, h + TICK_PX, x, h + TICK_PX + 11.0, "middle")
                } else {
                    let (_, y) = self.to_px([ox, v]);
                    (0.0, y, -TICK_PX, y, -TICK_PX - 2.0, y + 4.0, "end")
                };
                g = g
                    .add(
                        Line::new()
                            .set("class", "tick")
                            .set("x1", fmt(x1))
                            .set("y1", fmt(y1))
                            .set("x2", fmt(x2))
                            .set("y2", fmt(y2))
                            .set("stroke", "#444")
                            .set("stroke-width", 1),
                    )
                    .add(text_at(label, tx, ty, 10, anchor).set("class", "tick-label"));
            }
        }
        g.add(
            text_at(
                x_label.to_string(),
                w / 2.0,
                h + AXIS_BOTTOM_PX - 6.0,
                11,
                "middle",
            )
            .set("class", "axis-label"),
        )
        .add(
            Text::new(y_label.to_string())
                .set("class", "axis-label")
                .set("x", 0)
                .set("y", 0)
                .set(
                    "transform",
                    format!(
                        "translate({},{}) rotate(-90)",
                        fmt(12.0 - AXIS_LEFT_PX),
                        fmt(h / 2.0)
                    ),
                )
                .set("font-size", 11)
                .set("font-family", FONT)
                .set("text-anchor", "middle"),
        )
    }
}

/// The up arrow centred at `(cx, cy)` (panel pixels) with its label to the left.
fn render_up_arrow(up: &UpArrow, cx: f64, cy: f64) -> Group {
    let [ux, uy] = up.direction;
    let len = ux.hypot(uy);
    let mut g = Group::new()
        .set("class", "up-arrow")
        .set(
            "data-direction",
            format!("{} {}", trimmed(ux, 6), trimmed(uy, 6)),
        )
        .add(
            Circle::new()
                .set("cx", fmt(cx))
                .set("cy", fmt(cy))
                .set("r", fmt(UP_RADIUS_PX))
                .set("fill", "white")
                .set("stroke", "#999")
                .set("stroke-width", 1),
        );
    let label = if len < 0.2 {
        g = g.add(
            Circle::new()
                .set("cx", fmt(cx))
                .set("cy", fmt(cy))
                .set("r", 3)
                .set("fill", "#222"),
        );
        format!("{} (⟂ plane)", up.label)
    } else {
        // Screen direction: y flipped; length shrinks with the in-plane part (at most 1).
        let k = (UP_RADIUS_PX - 3.0) * len.min(1.0) / len;
        let (dx, dy) = (ux * k, -uy * k);
        let (tip_x, tip_y) = (cx + dx, cy + dy);
        let n = dx.hypot(dy);
        let (bx, by) = (dx / n, dy / n);
        let head = [
            (tip_x, tip_y),
            (tip_x - 6.0 * bx - 3.5 * by, tip_y - 6.0 * by + 3.5 * bx),
            (tip_x - 6.0 * bx + 3.5 * by, tip_y - 6.0 * by - 3.5 * bx),
        ];
        g = g
            .add(
                Line::new()
                    .set("x1", fmt(cx - dx))
                    .set("y1", fmt(cy - dy))
                    .set("x2", fmt(tip_x - 4.0 * bx))
                    .set("y2", fmt(tip_y - 4.0 * by))
                    .set("stroke", "#222")
                    .set("stroke-width", 2),
            )
            .add(
                SvgPolygon::new()
                    .set(
                        "points",
                        head.iter()
                            .map(|(x, y)| format!("{},{}", fmt(*x), fmt(*y)))
                            .collect::<Vec<_>>()
                            .join(" "),
                    )
                    .set("fill", "#222"),
            );
        up.label.clone()
    };
    g.add(text_at(label, cx - UP_RADIUS_PX - 5.0, cy + 4.0, 11, "end"))
}

/// A titled grid of panels, rendered as one SVG document.
#[derive(Debug, Clone)]
pub struct Sheet {
    title: String,
    columns: usize,
    panels: Vec<Panel>,
    captions: Vec<String>,
}

/// Caption lines: font size, line height and the average character width used to wrap them.
const CAPTION_FONT_PX: f64 = 12.0;
const CAPTION_LINE_PX: f64 = 16.0;
const CAPTION_CHAR_PX: f64 = 6.4;

impl Sheet {
    /// An empty sheet with `columns` panels per row (at least one).
    pub fn new(title: impl Into<String>, columns: usize) -> Sheet {
        Sheet {
            title: title.into(),
            columns: columns.max(1),
            panels: Vec::new(),
            captions: Vec::new(),
        }
    }

    /// Adds a paragraph under the title (e.g. why a feature pair was rejected), wrapped at
    /// word boundaries to the sheet's width; each line is a `<text class="caption">`.
    pub fn caption(&mut self, text: impl Into<String>) -> &mut Self {
        self.captions.push(text.into());
        self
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
        let column_w = self
            .panels
            .iter()
            .map(Panel::width)
            .fold(PANEL_PX, f64::max);
        let width =
            GAP_PX + self.columns.min(self.panels.len().max(1)) as f64 * (column_w + GAP_PX);
        let chars = (((width - 2.0 * GAP_PX) / CAPTION_CHAR_PX) as usize).max(20);
        let lines: Vec<String> = self.captions.iter().flat_map(|c| wrap(c, chars)).collect();
        let mut y = 40.0 + CAPTION_LINE_PX * lines.len() as f64;
        let mut doc_groups = Vec::new();
        for row in self.panels.chunks(self.columns) {
            let row_h = row.iter().map(Panel::total_height).fold(0.0, f64::max);
            for (c, panel) in row.iter().enumerate() {
                let x = GAP_PX + c as f64 * (column_w + GAP_PX);
                doc_groups.push(panel.render(x, y));
            }
            y += row_h + GAP_PX;
        }
        let mut doc = Document::new()
            .set("viewBox", (0, 0, fmt(width), fmt(y)))
            .set("width", fmt(width))
            .set("height", fmt(y))
            .add(white_background())
            .add(
                Text::new(self.title.clone())
                    .set("x", GAP_PX)
                    .set("y", 26)
                    .set("font-size", 18)
                    .set("font-family", FONT)
                    .set("font-weight", "bold"),
            );
        for (i, line) in lines.into_iter().enumerate() {
            doc = doc.add(
                Text::new(line)
                    .set("class", "caption")
                    .set("x", GAP_PX)
                    .set("y", fmt(46.0 + CAPTION_LINE_PX * i as f64))
                    .set("font-size", CAPTION_FONT_PX)
                    .set("font-family", FONT),
            );
        }
        for g in doc_groups {
            doc = doc.add(g);
        }
        crate::text::printable(doc.to_string())
    }
}

/// `text` cut into lines of at most `width` characters at spaces (a longer word stands alone).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// The boundary of the cells of `runs` (row, start, end; sorted by row, then start) as an SVG
/// path in plot pixels (`cell_px` per cell, plot height `h`, rows counted upwards): one
/// horizontal segment per maximal stretch of each row boundary with a cell on one side only,
/// one vertical segment per run end, merged over consecutive rows.
fn boundary_path(runs: &[(i32, i32, i32)], cell_px: f64, h: f64) -> String {
    use std::collections::BTreeMap;
    let mut rows: BTreeMap<i32, Vec<(i32, i32)>> = BTreeMap::new();
    for &(j, a, b) in runs {
        if b > a {
            rows.entry(j).or_default().push((a, b));
        }
    }
    let empty: Vec<(i32, i32)> = Vec::new();
    let mut d = String::new();
    // Horizontal edges: the boundary below row j is the symmetric difference of rows j-1, j.
    let mut boundaries: Vec<i32> = rows.keys().flat_map(|&j| [j, j + 1]).collect();
    boundaries.sort_unstable();
    boundaries.dedup();
    for j in boundaries {
        let below = rows.get(&(j - 1)).unwrap_or(&empty);
        let above = rows.get(&j).unwrap_or(&empty);
        let y = h - f64::from(j) * cell_px;
        for (a, b) in symmetric_difference(below, above) {
            d.push_str(&format!(
                "M{} {}H{}",
                fmt(f64::from(a) * cell_px),
                fmt(y),
                fmt(f64::from(b) * cell_px)
            ));
        }
    }
    // Vertical edges at every run end, merged over consecutive rows at the same x.
    let mut verticals: BTreeMap<i32, Vec<i32>> = BTreeMap::new();
    for (&j, runs) in &rows {
        for &(a, b) in runs {
            verticals.entry(a).or_default().push(j);
            verticals.entry(b).or_default().push(j);
        }
    }
    for (x, mut js) in verticals {
        js.sort_unstable();
        js.dedup();
        let mut k = 0;
        while let Some(&j0) = js.get(k) {
            let mut j1 = j0;
            while js.get(k + 1) == Some(&(j1 + 1)) {
                j1 += 1;
                k += 1;
            }
            d.push_str(&format!(
                "M{} {}V{}",
                fmt(f64::from(x) * cell_px),
                fmt(h - f64::from(j0) * cell_px),
                fmt(h - f64::from(j1 + 1) * cell_px)
            ));
            k += 1;
        }
    }
    d
}

/// The cells covered by exactly one of two sorted, disjoint interval lists, as sorted,
/// maximal intervals.
fn symmetric_difference(a: &[(i32, i32)], b: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut events: Vec<i32> = a.iter().chain(b).flat_map(|&(s, e)| [s, e]).collect();
    events.sort_unstable();
    // Each interval end toggles coverage parity; equal events cancel.
    let mut out: Vec<(i32, i32)> = Vec::new();
    let mut i = 0;
    let mut open: Option<i32> = None;
    while let Some(&x) = events.get(i) {
        let mut n = 0;
        while events.get(i) == Some(&x) {
            n += 1;
            i += 1;
        }
        if n % 2 == 1 {
            match open.take() {
                Some(s) => match out.last_mut() {
                    Some(last) if last.1 == s => last.1 = x,
                    _ => out.push((s, x)),
                },
                None => open = Some(x),
            }
        }
    }
    out
}

/// The largest 1, 2 or 5 × 10^k not above `x` (x > 0), or 1 when `x` is not finite/positive.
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

/// Tick step (a round length giving 4 to 10 ticks) and the multiples of it in `[lo, hi]`.
fn ticks(lo: f64, hi: f64) -> (f64, Vec<f64>) {
    let step = nice_length((hi - lo) / 4.0);
    (step, multiples(lo, hi, step))
}

/// A tick value with as many decimals as its step needs, never "-0".
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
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
    fn ticks_are_round_multiples_inside_the_range() {
        let (step, v) = ticks(-0.05, 0.05);
        assert!((step - 0.02).abs() < 1e-12);
        let labels: Vec<String> = v.iter().map(|&x| tick_label(x, step)).collect();
        assert_eq!(labels, ["-0.04", "-0.02", "0.00", "0.02", "0.04"]);
        let (step, v) = ticks(0.0, 260.0);
        assert_eq!(step, 50.0);
        assert_eq!(v.len(), 6);
        assert_eq!(tick_label(-1e-17, 0.01), "0.00");
        assert_eq!(tick_label(150.0, 50.0), "150");
    }

    #[test]
    fn region_boundaries_are_the_edges_between_inside_and_outside() {
        // An L of three cells: (0,0), (1,0), (0,1); 1 px cells, plot height 2.
        let runs = [(0, 0, 2), (1, 0, 1)];
        let d = boundary_path(&runs, 1.0, 2.0);
        // Bottom edge y=2 from 0 to 2; y=1 from 1 to 2 (row 0 cell 1 has nothing above);
        // top y=0 from 0 to 1; verticals x=0 rows 0-1, x=1 row 1, x=2 row 0.
        assert_eq!(d, "M0 2H2M1 1H2M0 0H1M0 2V0M1 1V0M2 2V1");
        assert_eq!(symmetric_difference(&[(0, 4)], &[(1, 2)]), [(0, 1), (2, 4)]);
        assert_eq!(symmetric_difference(&[(0, 2)], &[(2, 4)]), [(0, 4)]);
        assert!(symmetric_difference(&[(0, 2)], &[(0, 2)]).is_empty());
        assert_eq!(wrap("a bb ccc dddd", 6), ["a bb", "ccc", "dddd"]);
        assert_eq!(wrap("  ", 6), Vec::<String>::new());
    }

    #[test]
    fn format_trims_and_has_no_negative_zero() {
        assert_eq!(fmt(1.50), "1.5");
        assert_eq!(fmt(2.0), "2");
        assert_eq!(fmt(-0.001), "0");
    }
}
