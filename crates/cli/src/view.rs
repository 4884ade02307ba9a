//! `plan.html`: the whole plan as a self-contained 3-D page (scene, robot at key configurations, gripper path).
//!
//! [`plan_view`] turns a scene, the robot (if planned for) and the planner's [`PlanOutcome`]
//! (full precision) into neutral world-frame geometry for [`handey_render::View3d`]; shapes are
//! meshed by parry3d-f64 (`to_trimesh`), so URDF primitives and mesh hulls look as they are
//! checked:
//!
//! - layer `scene` (visible): every obstacle (the table grey, the others in distinct colours), the
//!   part at pickup (opaque) and at putdown (the same colour, see-through);
//! - with a robot and a complete motion (the plan's segments): one layer per key configuration —
//!   `robot at start`, `robot at approach point`, `robot at grasp (pickup)`, `robot at grasp
//!   (putdown)`, `robot at departure point`, `robot at final`, hidden at first — each with the
//!   robot's collision shapes posed by forward kinematics, the gripper's four boxes at the
//!   segment's opening and, at the grasps, the held part;
//! - layer `gripper path` (visible): the gripper reference point over every segment (one polyline
//!   per segment, named after it) and markers at the key configurations;
//! - layer `robot (timeline)` (visible) and the animation `complete motion`: the robot, the
//!   gripper and the part along every segment, one keyframe per configuration labelled with its
//!   segment, the part held from lift-off to set-down (the page's slider and play button);
//! - with a robot, the camera starts from the robot's side, fitted to everything drawn;
//! - notes: every rejected feature pair with its stage, reason and the obstacles within the
//!   blocking it where it failed (see `explain`), every grasp whose complete motion
//!   failed, every candidate the verification refused; without a plan those obstacles (and
//!   any a motion failure names; the table only when no other obstacle blocks) are
//!   highlighted in red;
//! - without a robot or without segments: the gripper (or the robot, when the plan has joint
//!   angles) at the grasp at pickup and putdown, and the approach and departure paths;
//! - without a plan: the scene only.

use glam::{DAffine3, DVec3};
use handey_kinematics::Robot;
use handey_planner::{PlanOutcome, Planned, Segment, SegmentKind, SegmentName};
use handey_render::{AnimatedMeshId, Keyframe, LayerId, Pose3d, View3d};
use handey_scene::{GripperPart, Polyhedron, Role, Scene};
use handey_world::affine_to_parry;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Cuboid, Shape};

use crate::error::CliError;
use crate::style::segment_colour;

/// The table's colour (neutral grey).
const TABLE_COLOUR: &str = "#a3a3a0";
/// Colours of the other obstacles, in scene order (cycled).
const OBSTACLE_COLOURS: [&str; 6] = [
    "#4e79a7", "#59a14f", "#b07aa1", "#76b7b2", "#edc948", "#9c755f",
];
/// The part's colour (at pickup, at putdown and in the gripper).
const PART_COLOUR: &str = "#e8762b";
/// Opacity of the part at putdown.
const PUTDOWN_OPACITY: f64 = 0.35;
/// The robot's fixed base (link 0).
const BASE_COLOUR: &str = "#7d8794";
/// Robot links 1, 3, 5 and 2, 4, 6: alternating, so that neighbouring links can be told apart.
const LINK_COLOURS: [&str; 2] = ["#d6dbe1", "#8494a8"];
/// The gripper's fingers.
const FINGER_COLOUR: &str = "#30353c";
/// The gripper's body and flange.
const BODY_COLOUR: &str = "#58606c";
/// Colour of the key-configuration markers.
const MARKER_COLOUR: &str = "#111111";
/// Subdivisions around a cylinder, capsule or sphere (parry's `to_trimesh`).
const ROUND_SEGMENTS: u32 = 16;
/// Latitude subdivisions of a sphere or a capsule's caps.
const SPHERE_BANDS: u32 = 8;
/// Largest joint step (rad, any joint) between points of the gripper path of a gross motion:
/// its consecutive configurations are joint-interpolated, so a gross motion given by a few
/// configurations is drawn along its true (curved) gripper path.
const PATH_STEP_RAD: f64 = 0.05;
/// At most this many interpolation steps between two configurations (bounds the work on
/// absurd input).
const MAX_PATH_STEPS: usize = 1000;

/// The HTML page of a 3-D view of the whole plan, world frame (see the module docs for the
/// layers). Deterministic: the same input gives the same bytes.
///
/// # Errors
/// [`CliError::View`] when some geometry cannot be drawn (a non-finite coordinate, e.g. from a
/// degenerate pose in the report).
pub fn plan_view(
    scene: &Scene,
    robot: Option<&Robot>,
    outcome: &PlanOutcome,
) -> Result<String, CliError> {
    let verdict = if outcome.plan.is_some() {
        "plan found"
    } else {
        "no plan"
    };
    let mut view = View3d::new(&format!("handey — {}: {verdict}", scene.name));
    let scene_layer = add_scene(&mut view, scene)?;
    if robot.is_some() {
        // From the robot's side, oblique, fitted to everything drawn.
        view.default_view_from(scene.robot.base.translation)
            .map_err(view_error)?;
    }
    if let Some(plan) = &outcome.plan {
        match robot {
            Some(robot) if !plan.segments.is_empty() => {
                add_motion(&mut view, scene, robot, &plan.segments)?;
                add_timeline(&mut view, robot, &[(scene, &plan.segments)])?;
            }
            _ => add_grasps(&mut view, scene, robot, outcome, plan)?,
        }
    }
    add_rejections(&mut view, scene_layer, scene, outcome)?;
    Ok(view.to_html())
}

/// Notes: every rejected feature pair with its reason, every verified grasp whose complete
/// motion failed, every candidate the verification refused. Without a plan, the obstacles a
/// reason names are highlighted.
fn add_rejections(
    view: &mut View3d,
    scene_layer: LayerId,
    scene: &Scene,
    outcome: &PlanOutcome,
) -> Result<(), CliError> {
    const SECTION: &str = "rejected feature pairs";
    let mut named: Vec<String> = Vec::new();
    for d in outcome
        .pairs
        .iter()
        .filter(|d| d.stage != handey_planner::Stage::Planned)
    {
        let blocking = crate::explain::blocking_names(scene, d);
        view.note(
            SECTION,
            &format!(
                "faces {}-{} (rank {}): {} — {}{}",
                d.pair.face_a,
                d.pair.face_b,
                d.rank,
                d.stage.name().replace('_', " "),
                d.reason,
                if blocking.is_empty() {
                    String::new()
                } else {
                    format!(" (blocking: {})", blocking.join(", "))
                }
            ),
        );
        named.extend(blocking);
    }
    for m in &outcome.motion_failures {
        view.note(
            "grasps without a complete motion",
            &format!(
                "faces {}-{} at x = {:.4} m, y = {:.4} m, θ = {:.3} rad: {}{}",
                m.face_a,
                m.face_b,
                m.grasp.x,
                m.grasp.y,
                m.grasp.theta,
                m.failure
                    .segment
                    .map(|s| format!("{} failed: ", s.as_str()))
                    .unwrap_or_default(),
                m.failure.reason
            ),
        );
        named.extend(
            scene
                .obstacles
                .iter()
                .filter(|o| mentions(&m.failure.reason, &o.name))
                .map(|o| o.name.clone()),
        );
    }
    for v in &outcome.verification_failures {
        view.note("candidates refused by the verification", v);
    }
    if outcome.plan.is_none() {
        named.sort_unstable();
        named.dedup();
        // The table blocks nearly every grasp near it: highlighted only when nothing else is.
        let is_table = |n: &String| {
            scene
                .obstacles
                .iter()
                .any(|o| &o.name == n && o.role == Role::Table)
        };
        if named.iter().any(|n| !is_table(n)) {
            named.retain(|n| !is_table(n));
        }
        for name in &named {
            view.highlight(scene_layer, name, HIGHLIGHT_COLOUR)
                .map_err(view_error)?;
        }
    }
    Ok(())
}

/// Whether `text` names `name` as a word (not inside a longer name: "block" is not in
/// "blocker").
pub(crate) fn mentions(text: &str, name: &str) -> bool {
    let word = |c: char| c.is_alphanumeric() || c == '_' || c == '-';
    !name.is_empty()
        && text.match_indices(name).any(|(i, _)| {
            let before = text[..i].chars().next_back();
            let after = text[i + name.len()..].chars().next();
            !before.is_some_and(word) && !after.is_some_and(word)
        })
}

/// The layer of the robot animated along the whole plan.
const TIMELINE_LAYER: &str = "robot (timeline)";
/// The timeline moves the joints at this speed (rad/s, largest joint)...
const TIMELINE_RAD_PER_S: f64 = 1.0;
/// ...gives each segment at least this long (s)...
const MIN_SEGMENT_S: f64 = 0.5;
/// ...and pauses this long (s) where a segment starts.
const SEGMENT_PAUSE_S: f64 = 0.1;
/// Highlighted (blocking) obstacles.
const HIGHLIGHT_COLOUR: &str = "#e00000";

fn pose3d(a: &DAffine3) -> Pose3d {
    let (m, t) = (a.matrix3, a.translation);
    Pose3d::from_matrix(&[
        [m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x],
        [m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y],
        [m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z],
        [0.0, 0.0, 0.0, 1.0],
    ])
}

/// The timeline (layer [`TIMELINE_LAYER`], animation `complete motion`): the robot, the
/// gripper (its fingers at each segment's opening) and the part along every segment in
/// execution order, one keyframe per configuration (gross motions joint-interpolated as
/// drawn), each labelled with its segment's name. The part rests at pickup until lift-off,
/// moves with the gripper while a segment holds it, and rests at putdown after set-down.
/// The timeline of the complete motion of `legs` (each leg's scene, with the part's pickup and
/// putdown of that leg, and its segments), one after the other: the robot, the gripper and the
/// part animated. The robot, gripper and part are those of the first leg's scene (the legs of
/// one plan share them).
fn add_timeline(
    view: &mut View3d,
    robot: &Robot,
    legs: &[(&Scene, &[Segment])],
) -> Result<(), CliError> {
    let Some(&(scene, _)) = legs.first() else {
        return Ok(());
    };
    let layer = view.layer(TIMELINE_LAYER, true);
    let names = robot.chain().link_names();
    let mut links = Vec::new();
    for (k, shapes) in robot.link_collision_shapes().iter().enumerate() {
        let mut mesh = TriMesh::default();
        for shape in shapes {
            let pose = shape.parry_pose_world_shape(&DAffine3::IDENTITY);
            if let Some(m) = shape_mesh(shape.shape.as_ref(), &pose) {
                mesh.append(&m)?;
            }
        }
        if mesh.triangles.is_empty() {
            links.push(None);
            continue;
        }
        let colour = if k == 0 {
            BASE_COLOUR
        } else {
            LINK_COLOURS[(k + 1) % 2]
        };
        let name = names
            .get(k)
            .map_or_else(|| format!("link {k}"), Clone::clone);
        links.push(Some(animated(view, layer, &name, &mesh, colour)?));
    }
    let mut body = TriMesh::default();
    for part in [GripperPart::Body, GripperPart::Flange] {
        let b = scene.gripper.part_box(part, 0.0);
        body.append(&box_mesh(
            &DAffine3::from_translation(b.centre),
            b.half_extents,
        ))?;
    }
    let body = animated(view, layer, "gripper body and flange", &body, BODY_COLOUR)?;
    // One finger mesh per opening used.
    let mut openings: Vec<f64> = legs
        .iter()
        .flat_map(|(_, segments)| segments.iter().map(|s| s.gripper_opening_m))
        .collect();
    openings.sort_by(f64::total_cmp);
    openings.dedup();
    let mut fingers = Vec::new();
    for &opening in &openings {
        let mut mesh = TriMesh::default();
        for part in [GripperPart::FingerPos, GripperPart::FingerNeg] {
            let b = scene.gripper.part_box(part, opening);
            mesh.append(&box_mesh(
                &DAffine3::from_translation(b.centre),
                b.half_extents,
            ))?;
        }
        let name = format!("gripper fingers ({:.1} mm apart)", opening * 1e3);
        fingers.push((opening, animated(view, layer, &name, &mesh, FINGER_COLOUR)?));
    }
    let part_mesh = polyhedron_mesh(&scene.part.solid, &DAffine3::IDENTITY)?;
    let part = animated(view, layer, &scene.part.name, &part_mesh, PART_COLOUR)?;
    let base = scene.robot.base.to_affine();
    let mut times = Vec::new();
    let mut keyframes = Vec::new();
    let mut t = 0.0;
    for (k, &(leg, segments)) in legs.iter().enumerate() {
        // gripper ← part, from the first configuration that holds the part (at pickup).
        let pose_gripper_part = segments
            .iter()
            .find(|s| s.holding_part)
            .and_then(|s| s.configurations.first())
            .map(|q| pose_world_gripper(leg, robot, q).inverse() * leg.part.pickup.to_affine());
        let mut released = false;
        let mut held_once = false;
        for seg in segments {
            if held_once && !seg.holding_part {
                released = true;
            }
            held_once |= seg.holding_part;
            let qs = match seg.kind {
                SegmentKind::Gross => densified(&seg.configurations),
                SegmentKind::Cartesian => seg.configurations.clone(),
            };
            let steps: Vec<f64> = qs
                .windows(2)
                .map(|w| {
                    (0..6)
                        .map(|j| (w[1][j] - w[0][j]).abs())
                        .fold(0.0, f64::max)
                })
                .map(|step| if step.is_finite() { step } else { 0.0 })
                .collect();
            let total: f64 = steps.iter().sum::<f64>() / TIMELINE_RAD_PER_S;
            let stretch = if total > 0.0 && total < MIN_SEGMENT_S {
                MIN_SEGMENT_S / total
            } else {
                1.0
            };
            let finger = fingers
                .iter()
                .find(|(o, _)| o.total_cmp(&seg.gripper_opening_m).is_eq())
                .map(|(_, id)| *id);
            let label = if legs.len() > 1 {
                format!("leg {}: {}", k + 1, seg.name.as_str())
            } else {
                seg.name.as_str().to_string()
            };
            for (i, q) in qs.iter().enumerate() {
                if !keyframes.is_empty() {
                    let dt = if i == 0 {
                        SEGMENT_PAUSE_S
                    } else {
                        steps.get(i - 1).copied().unwrap_or(0.0) / TIMELINE_RAD_PER_S * stretch
                    };
                    t += dt.max(1e-3);
                }
                let poses = robot.link_poses_world(&base, q);
                let mut key = Keyframe::labelled(&label);
                for (id, pose) in links.iter().zip(poses.iter()) {
                    if let Some(id) = id {
                        key.set_pose(*id, pose3d(pose));
                    }
                }
                let gripper = poses[6] * leg.gripper.pose_flange_gripper();
                key.set_pose(body, pose3d(&gripper));
                if let Some(f) = finger {
                    key.set_pose(f, pose3d(&gripper));
                }
                let part_pose = match (seg.holding_part, pose_gripper_part) {
                    (true, Some(g_p)) => gripper * g_p,
                    _ if released => leg.part.putdown.to_affine(),
                    _ => leg.part.pickup.to_affine(),
                };
                key.set_pose(part, pose3d(&part_pose));
                times.push(t);
                keyframes.push(key);
            }
        }
    }
    if keyframes.is_empty() {
        return Ok(());
    }
    view.animation("complete motion", &times, keyframes)
        .map_err(view_error)
}

fn animated(
    view: &mut View3d,
    layer: LayerId,
    name: &str,
    mesh: &TriMesh,
    colour: &str,
) -> Result<AnimatedMeshId, CliError> {
    view.animated_mesh(layer, name, &mesh.vertices, &mesh.triangles, colour, 1.0)
        .map_err(view_error)
}

fn view_error(e: handey_render::RenderError) -> CliError {
    CliError::View(e.to_string())
}

/// A triangle mesh in the world frame, triangles counter-clockwise seen from outside.
#[derive(Debug, Clone, Default, PartialEq)]
struct TriMesh {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    fn add_to(
        &self,
        view: &mut View3d,
        layer: LayerId,
        name: &str,
        colour: &str,
        opacity: f64,
    ) -> Result<(), CliError> {
        view.mesh(
            layer,
            name,
            &self.vertices,
            &self.triangles,
            colour,
            opacity,
        )
        .map_err(view_error)
    }

    /// Appends `other`'s vertices and triangles.
    fn append(&mut self, other: &TriMesh) -> Result<(), CliError> {
        let offset = vertex_index(self.vertices.len())?;
        self.vertices.extend_from_slice(&other.vertices);
        for t in &other.triangles {
            let shifted = t.map(|v| v.checked_add(offset));
            let [Some(a), Some(b), Some(c)] = shifted else {
                return Err(CliError::View("mesh vertex index exceeds u32".into()));
            };
            self.triangles.push([a, b, c]);
        }
        Ok(())
    }

    /// Six times the signed enclosed volume (positive when the triangles face outwards).
    fn signed_volume6(&self) -> f64 {
        let v = |i: u32| {
            self.vertices
                .get(i as usize)
                .map_or(DVec3::ZERO, |p| DVec3::from_array(*p))
        };
        self.triangles
            .iter()
            .map(|t| v(t[0]).dot(v(t[1]).cross(v(t[2]))))
            .sum()
    }
}

fn vertex_index(i: usize) -> Result<u32, CliError> {
    u32::try_from(i).map_err(|_| CliError::View(format!("mesh vertex index {i} exceeds u32")))
}

/// A validated polyhedron placed at world ← object. Its faces are counter-clockwise from
/// outside by construction; the signed volume is checked anyway and the winding reversed if
/// it came out negative (it cannot for a rotation, but an inside-out mesh would show its
/// inside with back faces culled).
fn polyhedron_mesh(solid: &Polyhedron, pose_world_object: &DAffine3) -> Result<TriMesh, CliError> {
    let vertices = solid
        .vertices_world(pose_world_object)
        .iter()
        .map(DVec3::to_array)
        .collect();
    let triangles = solid
        .triangles()
        .into_iter()
        .map(|[a, b, c]| Ok([vertex_index(a)?, vertex_index(b)?, vertex_index(c)?]))
        .collect::<Result<Vec<_>, CliError>>()?;
    let mut mesh = TriMesh {
        vertices,
        triangles,
    };
    if mesh.signed_volume6() < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
    }
    Ok(mesh)
}

/// A parry shape placed at world ← shape, meshed by parry (`to_trimesh`): boxes, cylinders,
/// balls, capsules, cones and convex hulls (URDF primitives and mesh hulls), outward-facing.
/// `None` for a shape type parry cannot mesh here.
fn shape_mesh(shape: &dyn Shape, pose_world_shape: &Pose) -> Option<TriMesh> {
    let (vertices, triangles) = if let Some(c) = shape.as_cuboid() {
        c.to_trimesh()
    } else if let Some(c) = shape.as_cylinder() {
        c.to_trimesh(ROUND_SEGMENTS)
    } else if let Some(b) = shape.as_ball() {
        b.to_trimesh(ROUND_SEGMENTS, SPHERE_BANDS)
    } else if let Some(c) = shape.as_capsule() {
        c.to_trimesh(ROUND_SEGMENTS, SPHERE_BANDS)
    } else if let Some(c) = shape.as_cone() {
        c.to_trimesh(ROUND_SEGMENTS)
    } else if let Some(c) = shape.as_convex_polyhedron() {
        c.to_trimesh()
    } else {
        return None;
    };
    let mut mesh = TriMesh {
        vertices: vertices
            .iter()
            .map(|v| pose_world_shape.transform_point(*v).to_array())
            .collect(),
        triangles,
    };
    if mesh.signed_volume6() < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
    }
    Some(mesh)
}

/// A box with `half_extents` centred on the origin of its frame, placed at world ← box.
fn box_mesh(pose_world_box: &DAffine3, half_extents: DVec3) -> TriMesh {
    shape_mesh(&Cuboid::new(half_extents), &affine_to_parry(pose_world_box)).unwrap_or_default()
}

fn add_scene(view: &mut View3d, scene: &Scene) -> Result<LayerId, CliError> {
    let layer = view.layer("scene", true);
    let mut others = OBSTACLE_COLOURS.iter().cycle();
    for o in &scene.obstacles {
        let colour = match o.role {
            Role::Table => TABLE_COLOUR,
            // `cycle` over a non-empty array never ends.
            Role::Obstacle => others.next().copied().unwrap_or(TABLE_COLOUR),
        };
        polyhedron_mesh(&o.solid, &o.pose_world_object.to_affine())?
            .add_to(view, layer, &o.name, colour, 1.0)?;
    }
    let part = &scene.part;
    polyhedron_mesh(&part.solid, &part.pickup.to_affine())?.add_to(
        view,
        layer,
        &format!("{} at pickup", part.name),
        PART_COLOUR,
        1.0,
    )?;
    polyhedron_mesh(&part.solid, &part.putdown.to_affine())?.add_to(
        view,
        layer,
        &format!("{} at putdown", part.name),
        PART_COLOUR,
        PUTDOWN_OPACITY,
    )?;
    Ok(layer)
}

/// The gripper's four boxes at world ← gripper with the fingers `opening` apart, as two
/// meshes (fingers; body and flange).
fn add_gripper(
    view: &mut View3d,
    layer: LayerId,
    scene: &Scene,
    pose_world_gripper: &DAffine3,
    opening: f64,
) -> Result<(), CliError> {
    let mut fingers = TriMesh::default();
    let mut body = TriMesh::default();
    for part in GripperPart::ALL {
        let b = scene.gripper.part_box(part, opening);
        let mesh = box_mesh(
            &(*pose_world_gripper * DAffine3::from_translation(b.centre)),
            b.half_extents,
        );
        match part {
            GripperPart::FingerPos | GripperPart::FingerNeg => fingers.append(&mesh)?,
            GripperPart::Body | GripperPart::Flange => body.append(&mesh)?,
        }
    }
    fingers.add_to(view, layer, "gripper fingers", FINGER_COLOUR, 1.0)?;
    body.add_to(view, layer, "gripper body and flange", BODY_COLOUR, 1.0)
}

/// world ← gripper at `q`: world ← flange (link 6, as the planner's checks use it) · flange ←
/// gripper.
fn pose_world_gripper(scene: &Scene, robot: &Robot, q: &[f64; 6]) -> DAffine3 {
    let links = robot.link_poses_world(&scene.robot.base.to_affine(), q);
    links[6] * scene.gripper.pose_flange_gripper()
}

/// The robot's collision shapes at `q` — the fixed base (link 0) and links 1–6, the links in
/// two alternating colours (one mesh each: a short legend) — and the gripper.
fn add_robot(
    view: &mut View3d,
    layer: LayerId,
    scene: &Scene,
    robot: &Robot,
    q: &[f64; 6],
    opening: f64,
) -> Result<(), CliError> {
    let links = robot.link_poses_world(&scene.robot.base.to_affine(), q);
    // [base, odd links, even links]
    let mut meshes = [TriMesh::default(), TriMesh::default(), TriMesh::default()];
    for (k, (pose_world_link, shapes)) in links
        .iter()
        .zip(robot.link_collision_shapes().iter())
        .enumerate()
    {
        let group = if k == 0 { 0 } else { 2 - k % 2 };
        for shape in shapes {
            let pose = shape.parry_pose_world_shape(pose_world_link);
            let mesh = shape_mesh(shape.shape.as_ref(), &pose).ok_or_else(|| {
                CliError::View(format!(
                    "link {k}: a collision shape parry cannot mesh ({:?})",
                    shape.shape.shape_type()
                ))
            })?;
            meshes[group].append(&mesh)?;
        }
    }
    let base_name = robot.chain().link_names()[0].as_str();
    let [base, odd, even] = &meshes;
    for (mesh, name, colour) in [
        (base, base_name, BASE_COLOUR),
        (odd, "links 1, 3, 5", LINK_COLOURS[0]),
        (even, "links 2, 4, 6", LINK_COLOURS[1]),
    ] {
        if !mesh.triangles.is_empty() {
            mesh.add_to(view, layer, name, colour, 1.0)?;
        }
    }
    add_gripper(
        view,
        layer,
        scene,
        &(links[6] * scene.gripper.pose_flange_gripper()),
        opening,
    )
}

/// A key configuration of the motion: its layer, marker label, joints, the opening there and
/// whether the part is in the gripper.
struct KeyConfig {
    layer: &'static str,
    label: &'static str,
    q: [f64; 6],
    opening: f64,
    holding: bool,
}

/// The key configurations present in `segments`, in execution order. At the two grasps the
/// gripper is shown closed on the part: the opening (and `holding`) is that of the segment
/// holding the part there (lift-off, set-down), when it exists.
fn key_configs(segments: &[Segment]) -> Vec<KeyConfig> {
    use SegmentName as S;
    let find = |name: SegmentName| segments.iter().find(|s| s.name == name);
    let spec: [(&str, &str, SegmentName, bool, Option<SegmentName>); 6] = [
        ("robot at start", "start", S::ToApproach, true, None),
        (
            "robot at approach point",
            "approach point",
            S::Approach,
            true,
            None,
        ),
        (
            "robot at grasp (pickup)",
            "grasp (pickup)",
            S::Approach,
            false,
            Some(S::LiftOff),
        ),
        (
            "robot at grasp (putdown)",
            "grasp (putdown)",
            S::Departure,
            true,
            Some(S::SetDown),
        ),
        (
            "robot at departure point",
            "departure point",
            S::Departure,
            false,
            None,
        ),
        ("robot at final", "final", S::ToFinal, false, None),
    ];
    spec.iter()
        .filter_map(|&(layer, label, segment, first, holder)| {
            let seg = find(segment)?;
            let q = if first {
                seg.configurations.first()
            } else {
                seg.configurations.last()
            }?;
            let holder = holder
                .and_then(find)
                .filter(|h| h.holding_part)
                .unwrap_or(seg);
            Some(KeyConfig {
                layer,
                label,
                q: *q,
                opening: holder.gripper_opening_m,
                holding: holder.holding_part,
            })
        })
        .collect()
}

/// The configurations of a segment with joint-interpolated points between consecutive ones so
/// that no joint moves more than [`PATH_STEP_RAD`] between points.
fn densified(configurations: &[[f64; 6]]) -> Vec<[f64; 6]> {
    let mut out = Vec::with_capacity(configurations.len());
    out.extend(configurations.first().copied());
    for pair in configurations.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let step = (0..6).map(|j| (b[j] - a[j]).abs()).fold(0.0, f64::max);
        let n = if step.is_finite() {
            ((step / PATH_STEP_RAD).ceil() as usize).clamp(1, MAX_PATH_STEPS)
        } else {
            1
        };
        for k in 1..=n {
            let t = k as f64 / n as f64;
            out.push(std::array::from_fn(|j| a[j] + t * (b[j] - a[j])));
        }
    }
    out
}

fn add_motion(
    view: &mut View3d,
    scene: &Scene,
    robot: &Robot,
    segments: &[Segment],
) -> Result<(), CliError> {
    let keys = key_configs(segments);
    // gripper ← part from the grasp at pickup: inverse(world ← gripper) · world ← part.
    let pose_gripper_part = keys
        .iter()
        .find(|k| k.label == "grasp (pickup)")
        .map(|k| pose_world_gripper(scene, robot, &k.q).inverse() * scene.part.pickup.to_affine());
    for key in &keys {
        // Hidden at first: the timeline shows the robot (these are for comparison).
        let layer = view.layer(key.layer, false);
        add_robot(view, layer, scene, robot, &key.q, key.opening)?;
        if let (true, Some(pose_gripper_part)) = (key.holding, pose_gripper_part) {
            let pose_world_part = pose_world_gripper(scene, robot, &key.q) * pose_gripper_part;
            polyhedron_mesh(&scene.part.solid, &pose_world_part)?.add_to(
                view,
                layer,
                &format!("{} (held)", scene.part.name),
                PART_COLOUR,
                1.0,
            )?;
        }
    }
    let path = add_paths(view, scene, robot, segments, "")?;
    for key in &keys {
        let p = pose_world_gripper(scene, robot, &key.q)
            .translation
            .to_array();
        view.marker(path, key.label, p, MARKER_COLOUR)
            .map_err(view_error)?;
    }
    Ok(())
}

/// The gripper reference point's path along every segment (named `prefix` + the segment's
/// name) in the "gripper path" layer, which it returns.
fn add_paths(
    view: &mut View3d,
    scene: &Scene,
    robot: &Robot,
    segments: &[Segment],
    prefix: &str,
) -> Result<LayerId, CliError> {
    let path = view.layer("gripper path", true);
    for seg in segments {
        let configurations = match seg.kind {
            SegmentKind::Gross => densified(&seg.configurations),
            // Listed densely along a straight line of the gripper already.
            SegmentKind::Cartesian => seg.configurations.clone(),
        };
        let points: Vec<[f64; 3]> = configurations
            .iter()
            .map(|q| pose_world_gripper(scene, robot, q).translation.to_array())
            .collect();
        if !points.is_empty() {
            view.polyline(
                path,
                &format!("{prefix}{}", seg.name.as_str()),
                &points,
                segment_colour(seg.name),
            )
            .map_err(view_error)?;
        }
    }
    Ok(path)
}

/// The HTML page of a 3-D view of a plan with regrasps: the scene, the part at every
/// intermediate placement, each leg's gripper paths (named `leg K: segment`), and one
/// timeline through all legs in order. `legs`: each leg's scene (its part's pickup and
/// putdown are the leg's placements) and its plan, in order.
///
/// # Errors
/// As [`plan_view`].
pub fn chain_view(
    scene: &Scene,
    robot: Option<&Robot>,
    legs: &[(&Scene, &PlanOutcome)],
) -> Result<String, CliError> {
    let mut view = View3d::new(&format!(
        "handey — {}: plan with {} regrasp{}",
        scene.name,
        legs.len().saturating_sub(1),
        if legs.len() == 2 { "" } else { "s" }
    ));
    let layer = add_scene(&mut view, scene)?;
    for (k, (leg, _)) in legs.iter().enumerate().skip(1) {
        polyhedron_mesh(&scene.part.solid, &leg.part.pickup.to_affine())?.add_to(
            &mut view,
            layer,
            &format!("{} at intermediate placement {k}", scene.part.name),
            PART_COLOUR,
            PUTDOWN_OPACITY,
        )?;
    }
    let Some(robot) = robot else {
        return Ok(view.to_html());
    };
    view.default_view_from(scene.robot.base.translation)
        .map_err(view_error)?;
    let mut timeline: Vec<(&Scene, &[Segment])> = Vec::new();
    for (k, (leg, outcome)) in legs.iter().enumerate() {
        if let Some(plan) = &outcome.plan {
            add_paths(
                &mut view,
                leg,
                robot,
                &plan.segments,
                &format!("leg {}: ", k + 1),
            )?;
            timeline.push((leg, &plan.segments));
        }
    }
    add_timeline(&mut view, robot, &timeline)?;
    Ok(view.to_html())
}

/// Without a complete motion: the gripper (or, with joint angles and a robot, the robot) at
/// both grasps, and the approach and departure paths of the gripper reference point.
fn add_grasps(
    view: &mut View3d,
    scene: &Scene,
    robot: Option<&Robot>,
    outcome: &PlanOutcome,
    plan: &Planned,
) -> Result<(), CliError> {
    let Some(pair) = outcome.pairs.get(plan.pair).map(|d| &d.pair) else {
        return Ok(());
    };
    // Closed on the part (its faces `distance` apart).
    let opening = pair.distance;
    let cand = &plan.candidate;
    let poses_part = [
        scene.part.pickup.to_affine(),
        scene.part.putdown.to_affine(),
    ];
    let gripper_at = |pose_part: &DAffine3, c: &handey_planner::Config| {
        pair.frame.pose_world_gripper(pose_part, c.x, c.y, c.theta)
    };
    // The grasp's joints: the approach's last waypoint, the departure's first.
    let paths = &plan.verification.paths;
    let joints = [
        paths.first().and_then(|p| p.waypoint_joints.last()),
        paths.get(1).and_then(|p| p.waypoint_joints.first()),
    ];
    for (i, phase) in ["pickup", "putdown"].into_iter().enumerate() {
        match (robot, joints[i]) {
            (Some(robot), Some(q)) => {
                let layer = view.layer(&format!("robot at grasp ({phase})"), i == 0);
                add_robot(view, layer, scene, robot, q, opening)?;
            }
            _ => {
                let layer = view.layer(&format!("gripper at grasp ({phase})"), true);
                let pose = gripper_at(&poses_part[i], &cand.grasp);
                add_gripper(view, layer, scene, &pose, opening)?;
            }
        }
    }
    let path = view.layer("gripper path", true);
    let position = |pose_part: &DAffine3, c: &handey_planner::Config| {
        gripper_at(pose_part, c).translation.to_array()
    };
    for (name, waypoints, pose_part) in [
        (SegmentName::Approach, &cand.approach, &poses_part[0]),
        (SegmentName::Departure, &cand.departure, &poses_part[1]),
    ] {
        let points: Vec<[f64; 3]> = waypoints.iter().map(|c| position(pose_part, c)).collect();
        if !points.is_empty() {
            view.polyline(path, name.as_str(), &points, segment_colour(name))
                .map_err(view_error)?;
        }
    }
    let markers = [
        (
            "approach point",
            cand.approach.first().map(|c| position(&poses_part[0], c)),
        ),
        (
            "grasp (pickup)",
            Some(position(&poses_part[0], &cand.grasp)),
        ),
        (
            "grasp (putdown)",
            Some(position(&poses_part[1], &cand.grasp)),
        ),
        (
            "departure point",
            cand.departure.last().map(|c| position(&poses_part[1], c)),
        ),
    ];
    for (label, p) in markers {
        if let Some(p) = p {
            view.marker(path, label, p, MARKER_COLOUR)
                .map_err(view_error)?;
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use glam::DQuat;
    use handey_planner::{PlanOptions, Planner, SegmentCheck};
    use parry3d_f64::shape::{Ball, Capsule, Cylinder};
    use std::path::PathBuf;

    fn root() -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
    }

    fn fig6() -> (Scene, Robot) {
        let scene = Scene::load(root().join("fixtures/scenes/fig6-sample.ron")).unwrap();
        let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
        (scene, robot)
    }

    /// (name, visible) of every layer, in order.
    fn layers(json: &serde_json::Value) -> Vec<(String, bool)> {
        json["layers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| {
                (
                    l["name"].as_str().unwrap().to_string(),
                    l["visible"].as_bool().unwrap(),
                )
            })
            .collect()
    }

    fn layer_index(json: &serde_json::Value, name: &str) -> u64 {
        json["layers"]
            .as_array()
            .unwrap()
            .iter()
            .position(|l| l["name"] == name)
            .unwrap_or_else(|| panic!("no layer {name}")) as u64
    }

    /// The meshes of one layer.
    fn meshes_of<'a>(json: &'a serde_json::Value, layer: &str) -> Vec<&'a serde_json::Value> {
        let l = layer_index(json, layer);
        json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|m| m["layer"] == l)
            .collect()
    }

    fn segment(name: SegmentName, configurations: Vec<[f64; 6]>, holding: bool) -> Segment {
        Segment {
            name,
            kind: name.kind(),
            holding_part: holding,
            gripper_opening_m: if holding { 0.03 } else { 0.046 },
            branch: None,
            direction: None,
            s: (0..configurations.len()).map(|i| i as f64).collect(),
            configurations,
            check: SegmentCheck {
                passed: true,
                samples: 0,
                max_joint_step_rad: 0.0,
                max_point_step_m: 0.0,
                failure: None,
            },
        }
    }

    /// fig6's real gripper-only plan (grasp, approach, departure), with `segments` as its
    /// complete motion.
    fn outcome(segments: Vec<Segment>) -> PlanOutcome {
        let (scene, _) = fig6();
        let mut o = Planner::new(&scene, None, PlanOptions::default())
            .plan()
            .unwrap();
        o.plan.as_mut().unwrap().segments = segments;
        o
    }

    fn no_plan() -> PlanOutcome {
        let mut o = outcome(vec![]);
        o.plan = None;
        o
    }

    /// A made-up complete motion: configurations chosen only to be distinct.
    fn motion() -> Vec<Segment> {
        let q = |k: f64| [0.1 * k, 0.4 + 0.01 * k, -3.3, 0.2, -0.3, -1.1 + 0.1 * k];
        use SegmentName as S;
        vec![
            segment(S::ToApproach, vec![[0.0; 6], q(1.0)], false),
            segment(S::Approach, vec![q(1.0), q(1.2), q(1.4)], false),
            segment(S::LiftOff, vec![q(1.4), q(1.6)], true),
            segment(S::Transit, vec![q(1.6), q(3.0)], true),
            segment(S::SetDown, vec![q(3.0), q(3.2)], true),
            segment(S::Departure, vec![q(3.2), q(3.4)], false),
            segment(S::ToFinal, vec![q(3.4), [0.0; 6]], false),
        ]
    }

    #[test]
    fn gripper_path_starts_at_the_start_configuration_and_names_every_segment() {
        let (scene, robot) = fig6();
        let segments = motion();
        let html = plan_view(&scene, Some(&robot), &outcome(segments.clone())).unwrap();
        assert!(html.contains("handey — fig6-sample: plan found"));
        let all: Vec<&str> = SegmentName::ALL.iter().map(|n| n.as_str()).collect();
        for name in &all {
            assert!(html.contains(&format!("\"{name}\"")), "{name} missing");
        }
        let json = handey_testkit::view3d_json(&html);
        let path = layer_index(&json, "gripper path");
        let lines: Vec<&serde_json::Value> = json["polylines"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["layer"] == path)
            .collect();
        let names: Vec<&str> = lines.iter().map(|p| p["name"].as_str().unwrap()).collect();
        assert_eq!(names, all);
        // Independent FK: world ← base · base ← flange (Robot::fk) · flange ← gripper.
        let q0 = segments[0].configurations[0];
        let expected =
            (scene.robot.base.to_affine() * robot.fk(&q0) * scene.gripper.pose_flange_gripper())
                .translation;
        let first = handey_testkit::floats(&lines[0]["points"]);
        for (axis, (got, want)) in first.iter().zip(expected.to_array()).enumerate() {
            assert!(
                (got - want).abs() <= 0.51e-4,
                "axis {axis}: {got} vs {want}"
            );
        }
        // The start marker is there too, at the same point.
        let start = json["markers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["label"] == "start")
            .unwrap();
        assert_eq!(handey_testkit::floats(&start["point"]), first[..3].to_vec());
        // Each polyline ends where the next begins (one continuous path).
        for w in lines.windows(2) {
            let a = handey_testkit::floats(&w[0]["points"]);
            let b = handey_testkit::floats(&w[1]["points"]);
            assert_eq!(a[a.len() - 3..], b[..3]);
        }
    }

    #[test]
    fn robot_layers_at_the_key_configurations_hidden_the_timeline_visible() {
        let (scene, robot) = fig6();
        let html = plan_view(&scene, Some(&robot), &outcome(motion())).unwrap();
        let json = handey_testkit::view3d_json(&html);
        let expected = [
            ("scene", true),
            ("robot at start", false),
            ("robot at approach point", false),
            ("robot at grasp (pickup)", false),
            ("robot at grasp (putdown)", false),
            ("robot at departure point", false),
            ("robot at final", false),
            ("gripper path", true),
            ("robot (timeline)", true),
        ];
        let expected: Vec<(String, bool)> =
            expected.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        assert_eq!(layers(&json), expected);
        // Every robot layer: base, odd links, even links, fingers, body and flange; the two
        // grasps also hold the part.
        for (name, _) in &expected[1..7] {
            let meshes = meshes_of(&json, name);
            let held = meshes
                .iter()
                .filter(|m| m["name"] == "l_block (held)")
                .count();
            let grasp = name.contains("grasp");
            assert_eq!(held, usize::from(grasp), "{name}");
            assert_eq!(meshes.len(), 3 + 2 + held, "{name}");
        }
        // At the pickup grasp the held part is exactly where the part is at pickup.
        let held = meshes_of(&json, "robot at grasp (pickup)")
            .into_iter()
            .find(|m| m["name"] == "l_block (held)")
            .unwrap();
        let at_pickup = meshes_of(&json, "scene")
            .into_iter()
            .find(|m| m["name"] == "l_block at pickup")
            .unwrap();
        let (a, b) = (
            handey_testkit::floats(&held["vertices"]),
            handey_testkit::floats(&at_pickup["vertices"]),
        );
        assert_eq!(a.len(), b.len());
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1.01e-4));
        // The gripper at the pickup grasp is drawn closed on the part (lift-off's opening):
        // the fingers' inner faces 0.03 m apart.
        let finger = |n: &str| {
            meshes_of(&json, "robot at grasp (pickup)")
                .into_iter()
                .find(|m| m["name"] == n)
                .map(|m| handey_testkit::floats(&m["vertices"]))
                .unwrap()
        };
        let centre = |v: &[f64]| {
            let n = v.len() / 3;
            DVec3::new(
                v.iter().step_by(3).sum::<f64>() / n as f64,
                v.iter().skip(1).step_by(3).sum::<f64>() / n as f64,
                v.iter().skip(2).step_by(3).sum::<f64>() / n as f64,
            )
        };
        // Two boxes of 8 vertices: the +x finger, then the -x finger.
        let fingers = finger("gripper fingers");
        assert_eq!(fingers.len(), 2 * 8 * 3);
        let gap = (centre(&fingers[..24]) - centre(&fingers[24..])).length();
        let want = 0.03 + scene.gripper.finger.thickness;
        assert!((gap - want).abs() < 2e-4, "{gap} vs {want}");
    }

    #[test]
    fn without_robot_the_gripper_at_both_grasps_and_the_waypoint_paths() {
        let (scene, _) = fig6();
        let r = outcome(vec![]);
        let html = plan_view(&scene, None, &r).unwrap();
        let json = handey_testkit::view3d_json(&html);
        let names: Vec<String> = layers(&json).into_iter().map(|(n, _)| n).collect();
        assert_eq!(
            names,
            [
                "scene",
                "gripper at grasp (pickup)",
                "gripper at grasp (putdown)",
                "gripper path"
            ]
        );
        // The fingers straddle the grasp point: their centres' midpoint is the reference point.
        let fingers: Vec<Vec<f64>> = meshes_of(&json, "gripper at grasp (pickup)")
            .into_iter()
            .filter(|m| m["name"].as_str().unwrap().contains("finger"))
            .map(|m| handey_testkit::floats(&m["vertices"]))
            .collect();
        assert_eq!(fingers.len(), 1);
        assert_eq!(fingers[0].len(), 2 * 8 * 3);
        let mid: Vec<f64> = (0..3)
            .map(|k| {
                fingers
                    .iter()
                    .flat_map(|v| v.iter().skip(k).step_by(3))
                    .sum::<f64>()
                    / 16.0
            })
            .collect();
        let plan = r.plan.as_ref().unwrap();
        let g = plan.candidate.grasp;
        let want = r.pairs[plan.pair]
            .pair
            .frame
            .pose_world_gripper(&scene.part.pickup.to_affine(), g.x, g.y, g.theta)
            .translation
            .to_array();
        for k in 0..3 {
            assert!((mid[k] - want[k]).abs() < 1e-4, "{mid:?} vs {want:?}");
        }
        let lines: Vec<&str> = json["polylines"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["name"].as_str().unwrap())
            .collect();
        assert_eq!(lines, ["approach", "departure"]);
        let labels: Vec<&str> = json["markers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["label"].as_str().unwrap())
            .collect();
        assert_eq!(
            labels,
            [
                "approach point",
                "grasp (pickup)",
                "grasp (putdown)",
                "departure point"
            ]
        );
    }

    #[test]
    fn without_a_plan_the_scene_only() {
        let (scene, robot) = fig6();
        let html = plan_view(&scene, Some(&robot), &no_plan()).unwrap();
        assert!(html.contains("handey — fig6-sample: no plan"));
        let json = handey_testkit::view3d_json(&html);
        assert_eq!(layers(&json), [("scene".to_string(), true)]);
        // Every obstacle and the part twice; the table grey, the part's two copies alike.
        let meshes = meshes_of(&json, "scene");
        assert_eq!(meshes.len(), scene.obstacles.len() + 2);
        assert_eq!(meshes[0]["name"], "table");
        assert_eq!(meshes[0]["colour"], TABLE_COLOUR);
        let colours: std::collections::BTreeSet<&str> = meshes[1..scene.obstacles.len()]
            .iter()
            .map(|m| m["colour"].as_str().unwrap())
            .collect();
        assert_eq!(colours.len(), scene.obstacles.len() - 1, "distinct colours");
        let part = &meshes[scene.obstacles.len()..];
        assert_eq!(part[0]["colour"], part[1]["colour"]);
        assert_eq!(part[0]["opacity"], 1.0);
        assert_eq!(part[1]["opacity"], PUTDOWN_OPACITY);
        assert_eq!(json["polylines"].as_array().unwrap().len(), 0);
    }

    /// The `<body>` tag of `html` loaded in headless Chromium at `fragment`, `None` when
    /// skipped (no Chromium, said loudly; mandatory with `HANDEY_REQUIRE_CHROMIUM=1`).
    fn body_at(test: &str, html: &str, fragment: &str) -> Option<String> {
        let chromium = handey_testkit::require_chromium_or_skip(test)?;
        let dir = tempfile::tempdir().unwrap();
        let page = dir.path().join("plan.html");
        std::fs::write(&page, html).unwrap();
        let body = handey_testkit::headless_body_tag_with(&chromium, &page, fragment);
        assert_eq!(
            handey_testkit::attribute(&body, "data-render"),
            Some("ok"),
            "{body}"
        );
        Some(body)
    }

    #[test]
    fn the_table_stays_drawn_with_the_camera_5_cm_from_it() {
        const TEST: &str = "the_table_stays_drawn_with_the_camera_5_cm_from_it";
        let (scene, robot) = fig6();
        let html = plan_view(&scene, Some(&robot), &outcome(motion())).unwrap();
        // fig6's table top is at z = -0.4; look at a point of it near its corner from 5 cm,
        // obliquely (the eye above the table, the table extending behind the camera).
        let target = [0.3, 0.35, -0.4];
        let (az, el) = ((-60.0f64).to_radians(), 25.0f64.to_radians());
        let d = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let eye: Vec<String> = (0..3)
            .map(|i| format!("{}", target[i] + 0.05 * d[i]))
            .collect();
        let fragment = format!("#eye={}&target=0.3,0.35,-0.4", eye.join(","));
        let Some(body) = body_at(TEST, &html, &fragment) else {
            return;
        };
        let number = |name: &str| -> f64 {
            handey_testkit::attribute(&body, name)
                .unwrap_or_else(|| panic!("no {name}: {body}"))
                .parse()
                .unwrap()
        };
        let camera = handey_testkit::attribute_json(&body, "data-camera");
        assert!(
            (camera["distance"].as_f64().unwrap() - 0.05).abs() < 1e-6,
            "{body}"
        );
        // The table's top crosses the near plane: split, not dropped; it fills most of the
        // window.
        assert!(number("data-clipped") >= 1.0, "{body}");
        assert!(number("data-filled") >= 1.0, "{body}");
        assert!(number("data-covered") > 0.5, "{body}");
    }

    #[test]
    fn the_page_is_deterministic() {
        let (scene, robot) = fig6();
        let a = plan_view(&scene, Some(&robot), &outcome(motion())).unwrap();
        let b = plan_view(&scene, Some(&robot), &outcome(motion())).unwrap();
        assert_eq!(a, b);
    }

    /// Every triangle of a convex mesh faces away from `centre` (outward), by the reference
    /// definition: the right-hand normal points from the centre towards the triangle.
    fn assert_outward(mesh: &TriMesh, centre: DVec3, what: &str) {
        let v = |i: u32| DVec3::from_array(mesh.vertices[i as usize]);
        for t in &mesh.triangles {
            let (a, b, c) = (v(t[0]), v(t[1]), v(t[2]));
            let n = (b - a).cross(c - a);
            assert!(n.length() > 0.0, "{what}: degenerate triangle {t:?}");
            assert!(
                n.dot((a + b + c) / 3.0 - centre) > 0.0,
                "{what}: triangle {t:?} faces inward"
            );
        }
    }

    #[test]
    fn primitive_meshes_face_outward_and_enclose_the_right_volume() {
        let n = ROUND_SEGMENTS as f64;
        let polygon_area = |r: f64| 0.5 * n * r * r * (std::f64::consts::TAU / n).sin();
        for (i, pose) in [
            DAffine3::IDENTITY,
            DAffine3::from_rotation_translation(
                DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.2, 2.0),
                DVec3::new(0.5, -0.2, 0.1),
            ),
        ]
        .iter()
        .enumerate()
        {
            let centre = pose.translation;
            let half = DVec3::new(0.1, 0.02, 0.05);
            let m = box_mesh(pose, half);
            assert_eq!(m.triangles.len(), 12);
            assert_outward(&m, centre, "box");
            let want = 8.0 * half.x * half.y * half.z;
            assert!(
                (m.signed_volume6() / 6.0 - want).abs() < 1e-12 * 8.0,
                "box {i}"
            );

            let (r, h) = (0.03, 0.07);
            let parry_pose = affine_to_parry(pose);
            let m = shape_mesh(&Cylinder::new(h, r), &parry_pose).unwrap();
            assert_outward(&m, centre, "cylinder");
            let want = polygon_area(r) * 2.0 * h;
            assert!(
                (m.signed_volume6() / 6.0 - want).abs() < 1e-12,
                "cylinder {i}: {} vs {want}",
                m.signed_volume6() / 6.0
            );
            // Along the shape's axis (parry's y): the extreme vertices are at ±h along it.
            let axis = pose.transform_vector3(DVec3::Y);
            let extent = m
                .vertices
                .iter()
                .map(|p| (DVec3::from_array(*p) - centre).dot(axis))
                .fold(0.0, f64::max);
            assert!((extent - h).abs() < 1e-12);

            let m = shape_mesh(&Ball::new(r), &parry_pose).unwrap();
            assert_outward(&m, centre, "sphere");
            let ball = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            let v = m.signed_volume6() / 6.0;
            assert!(v < ball && v > 0.85 * ball, "sphere {i}: {v} vs {ball}");

            let m = shape_mesh(&Capsule::new_y(h, r), &parry_pose).unwrap();
            assert_outward(&m, centre, "capsule");
            let capsule = ball + std::f64::consts::PI * r * r * 2.0 * h;
            let v = m.signed_volume6() / 6.0;
            assert!(
                v < capsule && v > 0.85 * capsule,
                "capsule {i}: {v} vs {capsule}"
            );
        }
    }

    #[test]
    fn scene_solids_are_drawn_outward_with_their_volume() {
        let (scene, _) = fig6();
        let solids = scene
            .obstacles
            .iter()
            .map(|o| (&o.solid, o.pose_world_object.to_affine()))
            .chain([
                (&scene.part.solid, scene.part.pickup.to_affine()),
                (&scene.part.solid, scene.part.putdown.to_affine()),
            ]);
        for (solid, pose) in solids {
            let m = polyhedron_mesh(solid, &pose).unwrap();
            assert_eq!(m.triangles.len(), solid.triangles().len());
            let v = m.signed_volume6() / 6.0;
            assert!(
                (v - solid.volume()).abs() <= 1e-9 * solid.volume(),
                "{v} vs {}",
                solid.volume()
            );
        }
    }

    #[test]
    fn densified_paths_keep_every_configuration_and_bound_the_step() {
        let configs = [
            [0.0; 6],
            [0.3, -0.2, 0.0, 0.0, 0.0, 0.01],
            [0.3, -0.2, 0.0, 0.0, 0.0, 0.01],
            [0.31, 1.0, 0.0, 0.0, 2.0, 0.01],
        ];
        let d = densified(&configs);
        assert_eq!(d.first(), configs.first());
        assert_eq!(d.last(), configs.last());
        // Every input configuration appears, in order.
        let mut at = 0;
        for c in &configs {
            at += d[at..].iter().position(|q| q == c).unwrap();
        }
        for w in d.windows(2) {
            let step = (0..6)
                .map(|j| (w[1][j] - w[0][j]).abs())
                .fold(0.0, f64::max);
            assert!(step <= PATH_STEP_RAD + 1e-12, "{step}");
        }
        // 6 + 1 + 40 steps (the largest joint move / 0.05, rounded up; at least 1 each).
        assert_eq!(d.len(), 1 + 6 + 1 + 40);
        assert!(densified(&[]).is_empty());
    }
}
