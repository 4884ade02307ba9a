//! SVG figures of grasp-plane regions, C-space slices and plans, and self-contained 3-D HTML views
//! of world-frame geometry, drawn from the real data.
//!
//! A [`Sheet`] is a grid of [`Panel`]s; each panel shows one scan-line
//! [`Frame`](handey_scanline::Frame) (grasp-plane metres, y up) with layers drawn in order:
//! regions (solid fill or the paper's horizontal scan lines, one line per run), polygon
//! outlines (also placed at a pose, e.g. a gripper footprint: [`Panel::outline_at`]), paths and
//! markers, then small regions again, ringed, so that a few cells stay visible. Every panel
//! carries a legend with a swatch per colour (the white background too, named by
//! [`Panel::background`]) and a scale bar; optionally [`Panel::axes`] with ticks and an
//! [`Panel::up_arrow`].
//!
//! A [`View3d`] holds triangle meshes, polylines and markers in the world frame (metres, z up),
//! grouped in named layers ([`LayerId`]), and writes one HTML page with no external resources
//! that a browser draws on a 2-D canvas (orbit, pan, zoom, a checkbox per layer, near-plane
//! clipping, a side view fitted to the geometry, labels kept apart, an axes triad). Animated
//! meshes ([`AnimatedMeshId`]) are posed per [`Keyframe`] ([`Pose3d`]) of an animation the
//! page plays on a timeline; notes and highlighted meshes explain a plan (or why there is none).
//! It knows nothing of robots or scenes. Bad input gives a [`RenderError`] naming the item.
//!
//! A [`JointMap`] draws joint space: a joint 1 × joint 2 grid of shaded cells (e.g. the share of
//! joint 3 that keeps the arm clear) with a colour bar, joint-space paths ([`Stroke`]) and
//! markers, axes in degrees.
//!
//! A [`TimePlot`] draws a timed trajectory: joint positions and velocities against time, with
//! the motion's steps marked ([`SpanKind`]) and the velocity limits.
//!
//! The crate only builds SVG and HTML text; writing files is the caller's job.
//!
//! ```
//! use handey_render::{Fill, Keyframe, Panel, Pose3d, Sheet, Stroke, View3d};
//! use handey_scanline::{Frame, Polygon, Region};
//!
//! let frame = Frame::new([0.0, 0.0], 0.002, 50, 40).unwrap();
//! let obstacle = Region::rect(50, 40, 10, 10, 30, 20);
//! let mut panel = Panel::new("pickup, finger +x", frame);
//! panel
//!     .background("free")
//!     .region("obstacles", &obstacle, Fill::ScanLines("#b03030"))
//!     .path("approach", &[[0.01, 0.01], [0.05, 0.07]], "#1060c0")
//!     .outline_at("gripper", &Polygon::rect([-0.005, -0.01], [0.005, 0.0]), [0.05, 0.07, 0.3], "#202020", Stroke::Solid)
//!     .axes("x (m, grasp frame)", "y (m, grasp frame)")
//!     .up_arrow([0.0, 1.0]);
//! let svg = Sheet::new("Figure 9", 1).with_panel(panel).to_svg();
//! assert!(svg.starts_with("<svg"));
//! assert!(svg.contains("finger +x") && svg.contains("x (m, grasp frame)"));
//!
//! let mut view = View3d::new("plan");
//! let scene = view.layer("scene", true);
//! let tetra = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]];
//! let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
//! view.mesh(scene, "obstacle", &tetra, &faces, "#808080", 1.0)?;
//! view.polyline(scene, "gripper path", &[[0.2, 0.0, 0.3], [0.05, 0.05, 0.2]], "#1060c0")?;
//! view.marker(scene, "grasp", [0.05, 0.05, 0.05], "#1060c0")?;
//! assert!(view.mesh(scene, "bad", &tetra, &[[0, 1, 4]], "#000", 1.0).is_err());
//! // The part moves from pickup to putdown; the view looks from the robot's side.
//! let part = view.animated_mesh(scene, "part", &tetra, &faces, "#e8762b", 1.0)?;
//! let at = |p| Keyframe::new().pose(part, Pose3d::from_translation(p));
//! view.animation("pick and place", &[0.0, 2.0], vec![at([0.3, 0.0, 0.0]), at([0.3, 0.2, 0.0])])?;
//! view.default_view_from([0.0, 0.0, 0.0])?;
//! view.highlight(scene, "obstacle", "#ff0000")?;
//! view.note("verification", "the gripper clears every obstacle");
//! let html = view.to_html();
//! assert!(html.starts_with("<!DOCTYPE html>") && !html.contains("http"));
//! # Ok::<(), handey_render::RenderError>(())
//! ```

mod animation;
mod axes;
mod error;
mod figure;
mod joint_map;
mod json;
mod text;
mod time_plot;
mod view3d;

pub use animation::{AnimatedMeshId, Keyframe, Pose3d};
pub use error::RenderError;
pub use figure::{Fill, Panel, Sheet};
pub use joint_map::{JointMap, Stroke};
pub use time_plot::{SpanKind, TimePlot};
pub use view3d::{LayerId, View3d};
