//! A self-contained 3-D HTML page (inline JavaScript on a 2-D canvas) of world-frame geometry.
//!
//! [`View3d`] collects neutral geometry — triangle meshes, polylines and labelled markers, each in
//! a named [`LayerId`] layer, and animated meshes posed per [`Keyframe`] — in the world frame
//! (metres, z up) and writes one HTML page with no external resources: the geometry is embedded
//! as JSON (coordinates rounded to 0.1 mm, poses to 10 µm and 10⁻⁶) in a
//! `<script type="application/json" id="handey-view3d-data">` element and drawn by the inline
//! script `view3d.js` on a 2-D canvas. The page needs no WebGL or GPU, so it also renders in
//! headless browsers.
//!
//! Drawing: perspective projection and flat Lambert shading from the face normal (light from
//! the camera, a little above). Triangles crossing the camera's near plane are clipped to it
//! (Sutherland–Hodgman in camera space), so zooming into a large table keeps the table. Opaque
//! meshes are taken as closed solids (back faces culled) and filled through a software depth
//! buffer, supersampled 2 × 2 when the window is small enough, so touching solids (a part on a
//! table) occlude each other correctly; see-through meshes are then blended farthest first
//! (painter's algorithm), shaded on both sides. Polylines, markers, their labels (placed
//! greedily so that they do not overlap each other, the markers, or the axes triad) and the
//! world-axes triad (bottom right, clear of the legend) are drawn on top.
//!
//! The initial camera looks at the visible geometry from the side — azimuth −60°, elevation 25°,
//! or 50° beside the direction of [`View3d::default_view_from`]'s point (e.g. the robot's base),
//! never along the long horizontal axis of the geometry's bounding box — at the distance that
//! fits the geometry into the part of the window the legend and the timeline leave free;
//! [`View3d::view_direction`] and [`View3d::look_at`] set it explicitly.
//!
//! With [`View3d::animation`]s the page has a timeline: play/pause, a slider over the keyframe
//! times, the current keyframe's label, a speed choice. The URL fragment `#t=1.5&anim=<name or
//! index>` sets the time (and animation) at load and on change; `#eye=x,y,z&target=x,y,z`
//! (world metres) puts the camera at `eye` looking at `target` (e.g. to share a view).
//!
//! After every frame the script sets, on `<body>`: `data-render="ok"`; `data-triangles` (the
//! triangles of visible layers at least partly in front of the near plane, culled back faces
//! included; animated meshes count when shown); `data-filled` (those that coloured a pixel);
//! `data-clipped` (the drawn ones, facing the camera, that were split at the near plane); `data-covered` (the share of the canvas
//! covered by opaque geometry); `data-labels` and `data-label-overlaps` (labels drawn, pairs
//! of them overlapping); `data-notes` (the number of note lines); `data-highlighted` (JSON:
//! the names of the highlighted meshes drawn); `data-camera` (JSON: target, azimuth, elevation, distance, and the
//! free `viewport` `[x0, y0, x1, y1]` in CSS pixels, whose centre the target projects to); with
//! an animation `data-animation`, `data-t`, `data-keyframe`, `data-keyframe-label` and
//! `data-animated` (JSON: per animated mesh its name, whether it is shown, its pose's position
//! and the centroid of its posed vertices). An uncaught script error sets
//! `data-render="error: <message>"` instead.

use crate::animation::{AnimatedMeshId, Keyframe, Pose3d};
use crate::error::RenderError;
use crate::json::{FlatIndices, FlatPoints, round, script_json};
use crate::text::check_colour;
use serde::Serialize;
use serde::ser::SerializeSeq;
use std::fmt::Write as _;

/// A layer of a [`View3d`], returned by [`View3d::layer`]; only valid on the view that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LayerId(usize);

#[derive(Debug, Clone, PartialEq)]
struct Layer {
    name: String,
    visible: bool,
}

/// A static mesh (world-frame vertices) or an animated one (vertices in its own frame).
#[derive(Debug, Clone, PartialEq)]
struct Mesh {
    layer: usize,
    name: String,
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    colour: String,
    opacity: f64,
    highlight: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
struct Polyline3d {
    layer: usize,
    name: String,
    points: Vec<[f64; 3]>,
    colour: String,
}

#[derive(Debug, Clone, PartialEq)]
struct Marker {
    layer: usize,
    label: String,
    point: [f64; 3],
    colour: String,
}

#[derive(Debug, Clone, PartialEq)]
struct Animation {
    name: String,
    times: Vec<f64>,
    labels: Vec<Option<String>>,
    /// `poses[k][i]`: animated mesh `i` at keyframe `k` (unit quaternion), `None` when hidden;
    /// meshes added after the animation are hidden in it (the rows are shorter).
    poses: Vec<Vec<Option<Pose3d>>>,
}

/// How the initial camera is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
enum CameraSpec {
    /// From the side, fitted to the visible geometry; optionally from the side of a point.
    #[default]
    Default,
    /// From the side where this world point is (e.g. the robot's base).
    From([f64; 3]),
    /// Along this unit direction (target → eye), fitted.
    Direction([f64; 3]),
    /// Exactly this target and eye.
    LookAt { target: [f64; 3], eye: [f64; 3] },
}

/// A 3-D scene of meshes, polylines and markers in named layers, written as one HTML page.
///
/// Coordinates are world-frame metres with z up. Items are drawn per layer; each layer gets a
/// checkbox (initially `visible`) and a legend entry. [`View3d::to_html`] is deterministic.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct View3d {
    title: String,
    layers: Vec<Layer>,
    meshes: Vec<Mesh>,
    animated: Vec<Mesh>,
    polylines: Vec<Polyline3d>,
    markers: Vec<Marker>,
    animations: Vec<Animation>,
    notes: Vec<(String, Vec<String>)>,
    camera: CameraSpec,
}

/// Default camera azimuth (from +x about +z) without a hint, and elevation.
const DEFAULT_AZIMUTH_DEG: f64 = -60.0;
const DEFAULT_ELEVATION_DEG: f64 = 25.0;
/// With a [`View3d::default_view_from`] point: the azimuth this far (clockwise seen from
/// above) from the direction towards the point, so the view is from that side but oblique.
const SIDE_OFFSET_DEG: f64 = -50.0;
/// The view is kept at least this far off the long horizontal axis of an elongated bounding
/// box (long side over short side above [`ELONGATED`]).
const MIN_OFF_AXIS_DEG: f64 = 35.0;
const ELONGATED: f64 = 1.25;

/// World coordinates are written on a 0.1 mm grid; pose positions on 10 µm, quaternions and
/// times on 10⁻⁶.
const COORD_SCALE: f64 = 1e4;
const POSE_SCALE: f64 = 1e5;
const UNIT_SCALE: f64 = 1e6;

impl View3d {
    /// An empty view with a page title.
    pub fn new(title: &str) -> View3d {
        View3d {
            title: title.to_string(),
            ..View3d::default()
        }
    }

    /// Adds a named layer (e.g. "scene", "robot at start", "robot at grasp (pickup)");
    /// `visible` is its initial checkbox state.
    pub fn layer(&mut self, name: &str, visible: bool) -> LayerId {
        self.layers.push(Layer {
            name: name.to_string(),
            visible,
        });
        LayerId(self.layers.len() - 1) // just pushed: len >= 1
    }

    /// Adds a triangle mesh: `vertices` in the world frame, `triangles` as 0-based vertex indices
    /// ordered counter-clockwise seen from outside, flat-shaded in `colour` (CSS hex, `"#rgb"` or
    /// `"#rrggbb"`) with `opacity` in `0..=1`. An opaque mesh (`opacity == 1`) should be a
    /// closed solid: its back faces are not drawn.
    ///
    /// # Errors
    /// [`RenderError::UnknownLayer`], [`RenderError::BadColour`],
    /// [`RenderError::NonFiniteCoordinate`], [`RenderError::TriangleIndexOutOfRange`],
    /// [`RenderError::BadOpacity`].
    pub fn mesh(
        &mut self,
        layer: LayerId,
        name: &str,
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        colour: &str,
        opacity: f64,
    ) -> Result<(), RenderError> {
        let mesh = self.checked_mesh("mesh", layer, name, vertices, triangles, colour, opacity)?;
        self.meshes.push(mesh);
        Ok(())
    }

    /// Adds an animated mesh: like [`mesh`](Self::mesh), but `vertices` are in the mesh's own
    /// frame and each [`Keyframe`] of an [`animation`](Self::animation) gives its pose (world ←
    /// mesh); it is hidden where the animation does not pose it.
    ///
    /// # Errors
    /// As [`mesh`](Self::mesh).
    pub fn animated_mesh(
        &mut self,
        layer: LayerId,
        name: &str,
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        colour: &str,
        opacity: f64,
    ) -> Result<AnimatedMeshId, RenderError> {
        let mesh = self.checked_mesh(
            "animated mesh",
            layer,
            name,
            vertices,
            triangles,
            colour,
            opacity,
        )?;
        self.animated.push(mesh);
        Ok(AnimatedMeshId(self.animated.len() - 1)) // just pushed: len >= 1
    }

    /// Adds an animation: `keyframes[k]` is the state at `times[k]` (seconds, strictly
    /// increasing), see [`Keyframe`] for what happens between keyframes. The first animation is
    /// shown first, at its first time; with several, the page offers a choice.
    ///
    /// # Errors
    /// [`RenderError::DuplicateAnimation`], [`RenderError::KeyframeCount`],
    /// [`RenderError::BadKeyframeTime`], [`RenderError::UnknownAnimatedMesh`],
    /// [`RenderError::BadPose`]. Nothing is added on error.
    pub fn animation(
        &mut self,
        name: &str,
        times: &[f64],
        keyframes: Vec<Keyframe>,
    ) -> Result<(), RenderError> {
        if self.animations.iter().any(|a| a.name == name) {
            return Err(RenderError::DuplicateAnimation {
                animation: name.to_string(),
            });
        }
        if times.len() != keyframes.len() || times.is_empty() {
            return Err(RenderError::KeyframeCount {
                animation: name.to_string(),
                times: times.len(),
                keyframes: keyframes.len(),
            });
        }
        for (index, &time) in times.iter().enumerate() {
            let after_previous = index == 0 || times.get(index - 1).is_some_and(|&p| time > p);
            if !time.is_finite() || !after_previous {
                return Err(RenderError::BadKeyframeTime {
                    animation: name.to_string(),
                    index,
                    time,
                });
            }
        }
        let mut labels = Vec::with_capacity(keyframes.len());
        let mut poses = Vec::with_capacity(keyframes.len());
        for (k, frame) in keyframes.into_iter().enumerate() {
            let mut row: Vec<Option<Pose3d>> = vec![None; self.animated.len()];
            for (id, pose) in frame.poses {
                let bad_pose = |problem| RenderError::BadPose {
                    animation: name.to_string(),
                    keyframe: k,
                    mesh: self
                        .animated
                        .get(id.0)
                        .map_or_else(String::new, |m| m.name.clone()),
                    problem,
                };
                let Some(slot) = row.get_mut(id.0) else {
                    return Err(RenderError::UnknownAnimatedMesh {
                        animation: name.to_string(),
                        keyframe: k,
                        mesh: id.0,
                        mesh_count: self.animated.len(),
                    });
                };
                if slot.is_some() {
                    return Err(bad_pose("a second pose in the same keyframe"));
                }
                if !pose.position.iter().all(|x| x.is_finite()) {
                    return Err(bad_pose("a non-finite position"));
                }
                let Some(quaternion) = pose.unit_quaternion() else {
                    return Err(bad_pose("a zero or non-finite quaternion"));
                };
                *slot = Some(Pose3d::new(pose.position, quaternion));
            }
            labels.push(frame.label);
            poses.push(row);
        }
        self.animations.push(Animation {
            name: name.to_string(),
            times: times.to_vec(),
            labels,
            poses,
        });
        Ok(())
    }

    /// Draws every mesh and animated mesh named `name` in `layer` in `colour` instead of its
    /// own (e.g. the links in collision in red); the legend marks them. Returns how many
    /// meshes it changed (at least one).
    ///
    /// # Errors
    /// [`RenderError::UnknownLayer`], [`RenderError::BadColour`], [`RenderError::UnknownMesh`]
    /// when the layer has no mesh of that name.
    pub fn highlight(
        &mut self,
        layer: LayerId,
        name: &str,
        colour: &str,
    ) -> Result<usize, RenderError> {
        const KIND: &str = "highlight";
        self.check_layer(KIND, name, layer)?;
        let colour = check_colour(KIND, name, colour)?;
        let mut changed = 0;
        for m in self.meshes.iter_mut().chain(self.animated.iter_mut()) {
            if m.layer == layer.0 && m.name == name {
                m.highlight = Some(colour.clone());
                changed += 1;
            }
        }
        if changed == 0 {
            return Err(RenderError::UnknownMesh {
                layer: self
                    .layers
                    .get(layer.0)
                    .map_or_else(String::new, |l| l.name.clone()),
                name: name.to_string(),
            });
        }
        Ok(changed)
    }

    /// Adds a line of text under the heading `section` in the page's notes (e.g. section
    /// "rejected pairs", text "faces 2-5: no grasp point free at both pickup and putdown").
    /// Sections appear in the order first used; the notes sit above the legend.
    pub fn note(&mut self, section: &str, text: &str) {
        match self.notes.iter_mut().find(|(s, _)| s == section) {
            Some((_, lines)) => lines.push(text.to_string()),
            None => self
                .notes
                .push((section.to_string(), vec![text.to_string()])),
        }
    }

    /// Starts the view from the side of the world point `p_world` (e.g. the robot's base):
    /// 50° beside the horizontal direction from the geometry's centre towards it, elevation
    /// 25°, fitted to the visible geometry.
    ///
    /// # Errors
    /// [`RenderError::BadCamera`] for a non-finite point.
    pub fn default_view_from(&mut self, p_world: [f64; 3]) -> Result<(), RenderError> {
        check_camera_point("default_view_from", p_world)?;
        self.camera = CameraSpec::From(p_world);
        Ok(())
    }

    /// Starts the view looking along `-direction`, i.e. with the eye in `direction` from the
    /// target (world frame, any length), target and distance fitted to the visible geometry.
    ///
    /// # Errors
    /// [`RenderError::BadCamera`] for a zero or non-finite direction.
    pub fn view_direction(&mut self, direction: [f64; 3]) -> Result<(), RenderError> {
        self.camera = CameraSpec::Direction(unit_direction("view_direction", direction)?);
        Ok(())
    }

    /// Starts the view with the eye at `eye` looking at `target` (world frame, m), not fitted.
    ///
    /// # Errors
    /// [`RenderError::BadCamera`] for non-finite points or an eye at the target.
    pub fn look_at(&mut self, target: [f64; 3], eye: [f64; 3]) -> Result<(), RenderError> {
        check_camera_point("look_at", target)?;
        check_camera_point("look_at", eye)?;
        unit_direction("look_at", sub(eye, target))?;
        self.camera = CameraSpec::LookAt { target, eye };
        Ok(())
    }

    /// Adds a polyline through `points` (e.g. the gripper reference point's path), drawn on top
    /// of the meshes with a dot at every point; a non-empty `name` is written beside its last
    /// point.
    ///
    /// # Errors
    /// [`RenderError::UnknownLayer`], [`RenderError::BadColour`],
    /// [`RenderError::EmptyPolyline`], [`RenderError::NonFiniteCoordinate`].
    pub fn polyline(
        &mut self,
        layer: LayerId,
        name: &str,
        points: &[[f64; 3]],
        colour: &str,
    ) -> Result<(), RenderError> {
        const KIND: &str = "polyline";
        self.check_layer(KIND, name, layer)?;
        let colour = check_colour(KIND, name, colour)?;
        if points.is_empty() {
            return Err(RenderError::EmptyPolyline {
                name: name.to_string(),
            });
        }
        check_points(KIND, name, points)?;
        self.polylines.push(Polyline3d {
            layer: layer.0,
            name: name.to_string(),
            points: points.to_vec(),
            colour,
        });
        Ok(())
    }

    /// Adds a labelled point marker at `p` (world frame), drawn on top of everything.
    ///
    /// # Errors
    /// [`RenderError::UnknownLayer`], [`RenderError::BadColour`],
    /// [`RenderError::NonFiniteCoordinate`].
    pub fn marker(
        &mut self,
        layer: LayerId,
        label: &str,
        p: [f64; 3],
        colour: &str,
    ) -> Result<(), RenderError> {
        const KIND: &str = "marker";
        self.check_layer(KIND, label, layer)?;
        let colour = check_colour(KIND, label, colour)?;
        check_points(KIND, label, &[p])?;
        self.markers.push(Marker {
            layer: layer.0,
            label: label.to_string(),
            point: p,
            colour,
        });
        Ok(())
    }

    /// The number of triangles the first frame draws in initially visible layers — the
    /// meshes', plus the animated meshes' shown at the first time of the first animation — and
    /// so its `data-triangles` when the whole scene is in front of the camera (it is for a
    /// fitted view, which looks at the visible geometry from outside it).
    pub fn visible_triangle_count(&self) -> usize {
        let visible = |m: &&Mesh| self.layers.get(m.layer).is_some_and(|l| l.visible);
        let shown = |i: usize| {
            self.animations
                .first()
                .and_then(|a| a.poses.first())
                .and_then(|row| row.get(i))
                .is_some_and(Option::is_some)
        };
        let still: usize = self
            .meshes
            .iter()
            .filter(visible)
            .map(|m| m.triangles.len())
            .sum();
        let moving: usize = self
            .animated
            .iter()
            .enumerate()
            .filter(|(i, m)| shown(*i) && visible(m))
            .map(|(_, m)| m.triangles.len())
            .sum();
        still + moving
    }

    /// The self-contained HTML page (deterministic: the same input gives the same bytes).
    pub fn to_html(&self) -> String {
        let title = escape_html(&self.title);
        let mut html = String::with_capacity(32 * 1024);
        html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        html.push_str("<meta name=\"generator\" content=\"handey-render view3d\">\n");
        let _ = writeln!(html, "<title>{title}</title>");
        let _ = writeln!(html, "<style>\n{STYLE}</style>");
        html.push_str("</head>\n<body>\n<canvas id=\"view\"></canvas>\n<div id=\"panel\">\n");
        let _ = writeln!(html, "<h1>{title}</h1>");
        if !self.notes.is_empty() {
            html.push_str("<div id=\"notes\">\n");
            for (section, lines) in &self.notes {
                let _ = writeln!(html, "<h2>{}</h2>\n<ul>", escape_html(section));
                for line in lines {
                    let _ = writeln!(html, "<li>{}</li>", escape_html(line));
                }
                html.push_str("</ul>\n");
            }
            html.push_str("</div>\n");
        }
        html.push_str(
            "<div id=\"legend\"></div>\n<button id=\"reset\" type=\"button\">reset view</button>\n\
             <p class=\"hint\">drag: orbit &middot; shift-drag or right-drag: pan &middot; \
             wheel: zoom</p>\n</div>\n",
        );
        html.push_str("<script id=\"handey-view3d-data\" type=\"application/json\">");
        html.push_str(&self.data_json());
        html.push_str("</script>\n");
        let _ = writeln!(html, "<script>\n{SCRIPT}</script>");
        html.push_str("</body>\n</html>\n");
        html
    }

    #[allow(clippy::too_many_arguments)]
    fn checked_mesh(
        &self,
        kind: &'static str,
        layer: LayerId,
        name: &str,
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        colour: &str,
        opacity: f64,
    ) -> Result<Mesh, RenderError> {
        self.check_layer(kind, name, layer)?;
        let colour = check_colour(kind, name, colour)?;
        check_points(kind, name, vertices)?;
        for (t, tri) in triangles.iter().enumerate() {
            for &v in tri {
                if usize::try_from(v).map_or(true, |v| v >= vertices.len()) {
                    return Err(RenderError::TriangleIndexOutOfRange {
                        mesh: name.to_string(),
                        triangle: t,
                        vertex: v,
                        vertex_count: vertices.len(),
                    });
                }
            }
        }
        if !(0.0..=1.0).contains(&opacity) {
            return Err(RenderError::BadOpacity {
                mesh: name.to_string(),
                opacity,
            });
        }
        Ok(Mesh {
            layer: layer.0,
            name: name.to_string(),
            vertices: vertices.to_vec(),
            triangles: triangles.to_vec(),
            colour,
            opacity,
            highlight: None,
        })
    }

    fn check_layer(
        &self,
        kind: &'static str,
        name: &str,
        layer: LayerId,
    ) -> Result<(), RenderError> {
        if layer.0 < self.layers.len() {
            Ok(())
        } else {
            Err(RenderError::UnknownLayer {
                kind,
                name: name.to_string(),
                layer: layer.0,
                layer_count: self.layers.len(),
            })
        }
    }

    fn layer_visible(&self, layer: usize) -> bool {
        self.layers.get(layer).is_some_and(|l| l.visible)
    }

    /// The bounding box of the initially visible geometry: meshes, polylines, markers, and the
    /// animated meshes' bounding boxes at every keyframe of the first animation that shows them.
    fn visible_bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut b = Bounds::default();
        for m in self.meshes.iter().filter(|m| self.layer_visible(m.layer)) {
            m.vertices.iter().for_each(|&p| b.add(p));
        }
        for p in self
            .polylines
            .iter()
            .filter(|p| self.layer_visible(p.layer))
        {
            p.points.iter().for_each(|&q| b.add(q));
        }
        for m in self.markers.iter().filter(|m| self.layer_visible(m.layer)) {
            b.add(m.point);
        }
        if let Some(a) = self.animations.first() {
            for (i, m) in self.animated.iter().enumerate() {
                if !self.layer_visible(m.layer) {
                    continue;
                }
                let mut local = Bounds::default();
                m.vertices.iter().for_each(|&p| local.add(p));
                let Some((lo, hi)) = local.get() else {
                    continue;
                };
                for pose in a
                    .poses
                    .iter()
                    .filter_map(|row| row.get(i).copied().flatten())
                {
                    for c in 0..8 {
                        let corner =
                            std::array::from_fn(|k| if c >> k & 1 == 0 { lo[k] } else { hi[k] });
                        b.add(pose.transform_point(corner));
                    }
                }
            }
        }
        b.get()
    }

    /// The initial camera direction (unit, target → eye) for the page.
    fn initial_direction(&self) -> [f64; 3] {
        let bounds = self.visible_bounds();
        let azimuth = match self.camera {
            CameraSpec::Direction(d) => return d,
            CameraSpec::LookAt { target, eye } => {
                return unit_direction("look_at", sub(eye, target)).unwrap_or([0.0, 0.0, 1.0]);
            }
            CameraSpec::From(p) => {
                let centre = bounds.map_or([0.0; 3], |(lo, hi)| mid(lo, hi));
                let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
                if dx.hypot(dy) > 1e-9 {
                    dy.atan2(dx) + SIDE_OFFSET_DEG.to_radians()
                } else {
                    DEFAULT_AZIMUTH_DEG.to_radians()
                }
            }
            CameraSpec::Default => DEFAULT_AZIMUTH_DEG.to_radians(),
        };
        let azimuth = bounds.map_or(azimuth, |(lo, hi)| {
            off_long_axis(azimuth, [hi[0] - lo[0], hi[1] - lo[1]])
        });
        let el = DEFAULT_ELEVATION_DEG.to_radians();
        [el.cos() * azimuth.cos(), el.cos() * azimuth.sin(), el.sin()]
    }

    /// The page's data: serde_json with numbers on their grids (see [`crate::json`]).
    fn data_json(&self) -> String {
        let (target, distance) = match self.camera {
            CameraSpec::LookAt { target, eye } => {
                let d = sub(eye, target);
                (
                    Some(target.map(|x| round(x, POSE_SCALE))),
                    Some(round(dot(d, d).sqrt(), POSE_SCALE)),
                )
            }
            _ => (None, None),
        };
        let data = DataJson {
            title: &self.title,
            layers: self
                .layers
                .iter()
                .map(|l| LayerJson {
                    name: &l.name,
                    visible: l.visible,
                })
                .collect(),
            meshes: self.meshes.iter().map(mesh_json).collect(),
            polylines: self
                .polylines
                .iter()
                .map(|p| PolylineJson {
                    layer: p.layer,
                    name: &p.name,
                    colour: &p.colour,
                    points: FlatPoints {
                        points: &p.points,
                        scale: COORD_SCALE,
                    },
                })
                .collect(),
            markers: self
                .markers
                .iter()
                .map(|m| MarkerJson {
                    layer: m.layer,
                    label: &m.label,
                    colour: &m.colour,
                    point: FlatPoints {
                        points: std::slice::from_ref(&m.point),
                        scale: COORD_SCALE,
                    },
                })
                .collect(),
            animated: self.animated.iter().map(mesh_json).collect(),
            animations: self
                .animations
                .iter()
                .map(|a| AnimationJson {
                    name: &a.name,
                    times: a.times.iter().map(|&t| round(t, UNIT_SCALE)).collect(),
                    labels: a.labels.iter().map(Option::as_deref).collect(),
                    poses: a
                        .poses
                        .iter()
                        .map(|row| PoseRow {
                            poses: row,
                            count: self.animated.len(),
                        })
                        .collect(),
                })
                .collect(),
            camera: CameraJson {
                direction: self.initial_direction().map(|x| round(x, UNIT_SCALE)),
                target,
                distance,
            },
        };
        script_json(&data)
    }
}

/// A running bounding box.
#[derive(Debug, Clone, Copy, Default)]
struct Bounds(Option<([f64; 3], [f64; 3])>);

impl Bounds {
    fn add(&mut self, p: [f64; 3]) {
        let (lo, hi) = self.0.get_or_insert((p, p));
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }

    fn get(&self) -> Option<([f64; 3], [f64; 3])> {
        self.0
    }
}

/// `azimuth` (rad), turned away from the long horizontal axis of a box with horizontal
/// `extent` when it looks along it: for a box whose long side is over [`ELONGATED`] times its
/// short side, the view direction stays at least [`MIN_OFF_AXIS_DEG`] off the long axis.
fn off_long_axis(azimuth: f64, extent: [f64; 2]) -> f64 {
    let (ex, ey) = (extent[0].abs(), extent[1].abs());
    if ex.max(ey) <= ELONGATED * ex.min(ey) {
        return azimuth;
    }
    let axis = if ex >= ey {
        0.0
    } else {
        std::f64::consts::FRAC_PI_2
    };
    // The angle between the view line and the axis line, in (-90°, 90°].
    let pi = std::f64::consts::PI;
    let mut off = (azimuth - axis).rem_euclid(pi);
    if off > pi / 2.0 {
        off -= pi;
    }
    let min = MIN_OFF_AXIS_DEG.to_radians();
    if off.abs() >= min {
        azimuth
    } else {
        let sign = if off < 0.0 { -1.0 } else { 1.0 };
        azimuth + sign * min - off
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn mid(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        0.5 * (a[0] + b[0]),
        0.5 * (a[1] + b[1]),
        0.5 * (a[2] + b[2]),
    ]
}

fn check_camera_point(call: &'static str, p: [f64; 3]) -> Result<(), RenderError> {
    if p.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(RenderError::BadCamera {
            call,
            problem: "a coordinate is not finite",
        })
    }
}

fn unit_direction(call: &'static str, d: [f64; 3]) -> Result<[f64; 3], RenderError> {
    let n = dot(d, d).sqrt();
    if !n.is_finite() {
        return Err(RenderError::BadCamera {
            call,
            problem: "the direction is not finite",
        });
    }
    if n < 1e-12 {
        return Err(RenderError::BadCamera {
            call,
            problem: "the direction is zero (eye at the target)",
        });
    }
    Ok(d.map(|x| x / n))
}

#[derive(Serialize)]
struct DataJson<'a> {
    title: &'a str,
    layers: Vec<LayerJson<'a>>,
    meshes: Vec<MeshJson<'a>>,
    polylines: Vec<PolylineJson<'a>>,
    markers: Vec<MarkerJson<'a>>,
    animated: Vec<MeshJson<'a>>,
    animations: Vec<AnimationJson<'a>>,
    camera: CameraJson,
}

#[derive(Serialize)]
struct LayerJson<'a> {
    name: &'a str,
    visible: bool,
}

fn mesh_json(m: &Mesh) -> MeshJson<'_> {
    MeshJson {
        layer: m.layer,
        name: &m.name,
        colour: &m.colour,
        opacity: round(m.opacity, COORD_SCALE),
        vertices: FlatPoints {
            points: &m.vertices,
            scale: COORD_SCALE,
        },
        triangles: FlatIndices(&m.triangles),
        highlight: m.highlight.as_deref(),
    }
}

#[derive(Serialize)]
struct MeshJson<'a> {
    layer: usize,
    name: &'a str,
    colour: &'a str,
    opacity: f64,
    vertices: FlatPoints<'a, 3>,
    triangles: FlatIndices<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    highlight: Option<&'a str>,
}

#[derive(Serialize)]
struct PolylineJson<'a> {
    layer: usize,
    name: &'a str,
    colour: &'a str,
    points: FlatPoints<'a, 3>,
}

#[derive(Serialize)]
struct MarkerJson<'a> {
    layer: usize,
    label: &'a str,
    colour: &'a str,
    point: FlatPoints<'a, 3>,
}

#[derive(Serialize)]
struct AnimationJson<'a> {
    name: &'a str,
    times: Vec<f64>,
    labels: Vec<Option<&'a str>>,
    /// Per keyframe, per animated mesh: `null` (hidden) or `[x, y, z, qx, qy, qz, qw]`.
    poses: Vec<PoseRow<'a>>,
}

/// One keyframe's poses, padded with `null` to `count` animated meshes.
struct PoseRow<'a> {
    poses: &'a [Option<Pose3d>],
    count: usize,
}

impl Serialize for PoseRow<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.count))?;
        for i in 0..self.count {
            match self.poses.get(i).copied().flatten() {
                Some(p) => {
                    let [x, y, z] = p.position.map(|v| round(v, POSE_SCALE));
                    let [qx, qy, qz, qw] = p.quaternion.map(|v| round(v, UNIT_SCALE));
                    seq.serialize_element(&[x, y, z, qx, qy, qz, qw])?;
                }
                None => seq.serialize_element(&None::<()>)?,
            }
        }
        seq.end()
    }
}

#[derive(Serialize)]
struct CameraJson {
    /// Unit, from the target towards the eye.
    direction: [f64; 3],
    /// Set by [`View3d::look_at`]; otherwise fitted by the page.
    target: Option<[f64; 3]>,
    distance: Option<f64>,
}

/// Every coordinate finite, or an error naming the first bad one.
fn check_points(kind: &'static str, name: &str, points: &[[f64; 3]]) -> Result<(), RenderError> {
    for (index, p) in points.iter().enumerate() {
        for (axis, &value) in ['x', 'y', 'z'].into_iter().zip(p) {
            if !value.is_finite() {
                return Err(RenderError::NonFiniteCoordinate {
                    kind,
                    name: name.to_string(),
                    index,
                    axis,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// `s` as HTML text: markup characters as entities, control characters as visible escapes
/// ([`crate::text::printable`]).
fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    crate::text::printable(out)
}

/// The page style, inlined into every page.
const STYLE: &str = include_str!("view3d.css");

/// The page script, inlined into every page (it holds no `</script` or `<!--`; tested).
const SCRIPT: &str = include_str!("view3d.js");

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_normalised_or_rejected() {
        assert_eq!(check_colour("mesh", "m", "#AbC").unwrap(), "#aabbcc");
        assert_eq!(check_colour("mesh", "m", "#b03030").unwrap(), "#b03030");
        for bad in ["b03030", "#b0303", "#ggg", "red", "#", "#b03030ff", "#ｂ03"] {
            assert!(check_colour("mesh", "m", bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_inlined_script_and_style_cannot_close_their_elements() {
        for (name, text) in [("view3d.js", SCRIPT), ("view3d.css", STYLE)] {
            let lower = text.to_ascii_lowercase();
            for bad in ["</script", "</style", "<!--"] {
                assert!(!lower.contains(bad), "{name} contains {bad}");
            }
        }
    }

    #[test]
    fn names_cannot_close_the_script_element() {
        let mut view = View3d::new("t");
        let l = view.layer("</script><script>alert(1)</script>", true);
        view.marker(l, "<!-- a & b -->", [-0.00001, 0.0, 0.0], "#000")
            .unwrap();
        view.note("<b>", "</script>");
        let json = view.data_json();
        assert!(
            !json.contains('<') && !json.contains('>') && !json.contains('&'),
            "{json}"
        );
        assert!(
            json.contains(r#""\u003c/script\u003e\u003cscript\u003ealert(1)"#),
            "{json}"
        );
        assert!(json.contains(r#""point":[0.0,0.0,0.0]"#), "{json}");
        let html = view.to_html();
        assert!(html.contains("<h2>&lt;b&gt;</h2>\n<ul>\n<li>&lt;/script&gt;</li>"));
    }

    #[test]
    fn the_view_keeps_off_the_long_axis_of_an_elongated_box() {
        let deg = f64::to_radians;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // Square: unchanged.
        assert!(close(off_long_axis(deg(5.0), [1.0, 1.1]), deg(5.0)));
        // Long in x: looking along x (either way) is turned 35° off, to the side it leans.
        assert!(close(off_long_axis(deg(5.0), [2.0, 1.0]), deg(35.0)));
        assert!(close(off_long_axis(deg(-5.0), [2.0, 1.0]), deg(-35.0)));
        assert!(close(off_long_axis(deg(180.0), [2.0, 1.0]), deg(215.0)));
        assert!(close(off_long_axis(deg(-60.0), [2.0, 1.0]), deg(-60.0)));
        // Long in y: -60° is 30° off the y axis, so it turns to -55°.
        assert!(close(off_long_axis(deg(-60.0), [1.0, 2.0]), deg(-55.0)));
        assert!(close(off_long_axis(deg(90.0), [1.0, 2.0]), deg(125.0)));
    }

    #[test]
    fn the_default_camera_is_oblique_and_can_come_from_a_side() {
        let mut view = View3d::new("t");
        let l = view.layer("scene", true);
        let cube = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];
        view.polyline(l, "diagonal", &cube, "#000").unwrap();
        let az = |v: &View3d| {
            let d = v.initial_direction();
            (d[1].atan2(d[0]).to_degrees(), d[2].asin().to_degrees())
        };
        let (a, e) = az(&view);
        assert!(
            (a + 60.0).abs() < 1e-9 && (e - 25.0).abs() < 1e-9,
            "{a} {e}"
        );
        // A robot at -x of the scene: 50° clockwise from the direction towards it.
        view.default_view_from([-3.0, 0.5, 0.0]).unwrap();
        let (a, _) = az(&view);
        assert!((a - 130.0).abs() < 1e-9, "{a}");
        view.view_direction([0.0, 0.0, 2.0]).unwrap();
        assert_eq!(view.initial_direction(), [0.0, 0.0, 1.0]);
        assert!(matches!(
            view.look_at([0.0; 3], [0.0; 3]),
            Err(RenderError::BadCamera {
                call: "look_at",
                ..
            })
        ));
        assert!(view.view_direction([f64::NAN, 0.0, 0.0]).is_err());
        assert!(view.default_view_from([f64::INFINITY, 0.0, 0.0]).is_err());
    }
}
