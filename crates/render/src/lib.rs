//! SVG figures of grasp-plane regions, C-space slices and plans, drawn from the real data.
//!
//! A [`Sheet`] is a grid of [`Panel`]s; each panel shows one scan-line [`Frame`](handey_scanline::Frame) (grasp-plane
//! metres, y up) with layers drawn in order: regions (solid fill or the paper's horizontal
//! scan lines, one line per run), polygon outlines, paths and markers. Every panel carries a
//! legend and a scale bar. The crate only builds SVG text; writing files is the caller's job.
//!
//! ```
//! use handey_render::{Fill, Panel, Sheet};
//! use handey_scanline::{Frame, Region};
//!
//! let frame = Frame::new([0.0, 0.0], 0.002, 50, 40).unwrap();
//! let obstacle = Region::rect(50, 40, 10, 10, 30, 20);
//! let mut panel = Panel::new("pickup, finger +x", frame);
//! panel.region("obstacles", &obstacle, Fill::ScanLines("#b03030"));
//! panel.path("approach", &[[0.01, 0.01], [0.05, 0.07]], "#1060c0");
//! let svg = Sheet::new("Figure 9", 1).with_panel(panel).to_svg();
//! assert!(svg.starts_with("<svg"));
//! assert!(svg.contains("finger +x"));
//! ```

mod figure;

pub use figure::{Fill, Panel, Sheet};
