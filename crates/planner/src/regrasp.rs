//! Regrasping (Tournassoud, Lozano-Pérez and Mazer, 1987): when no single grasp works at both
//! ends, put the part down in an intermediate stable placement on a table and pick it up
//! again with another grasp.
//!
//! - [`stable_poses`]: the part's resting orientations: faces of its convex hull whose centre
//!   of mass projection falls inside with a stability margin.
//! - [`intermediate_placements`]: those orientations, turned about the vertical, on a grid over
//!   the top of every `Table` object, where the part overlaps no solid of the scene.
//! - [`plan_with_regrasps`]: the single-grasp plan first; then a breadth-first search over
//!   legs (one grasp each: pickup → intermediate → … → putdown), fewest regrasps first, each
//!   leg a complete [`Planner::plan`] of a scene with the part's poses replaced. The search
//!   plans legs grasp-only (no gross motions) and the chosen chain is planned again with the
//!   caller's options; a chain whose motion fails is dropped and the search goes on.
//!
//! Between legs the robot goes to its final configuration (the scene's `robot.final`, by
//! default its start) and the next leg starts from the scene's start: with the defaults the
//! legs meet at the start configuration.

use glam::{DQuat, DVec2, DVec3};
use handey_scene::{Polyhedron, Pose, Role, Scene};
use handey_world::{MovingSolid, Placement, Solid, World};

use crate::error::PlannerError;
use crate::plan::{ArmInputs, PlanOptions, PlanOutcome, Planner};

/// A resting orientation of the part on a horizontal support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StablePose {
    /// world ← object rotation that puts the resting face down (its outward normal along
    /// world −z), before any turn about the vertical.
    pub rotation: DQuat,
    /// The resting face's outward normal in the object frame.
    pub normal_object: DVec3,
    /// Distance (m) from the centre of mass's projection to the nearest edge of the resting
    /// face (the stability margin).
    pub margin_m: f64,
}

/// The stable resting orientations of `part` (object frame): one per face of its convex hull
/// (hull triangles merged by normal) whose centre-of-mass projection lies inside it by at
/// least `min_margin_m`, the most stable (largest margin) first.
pub fn stable_poses(part: &Polyhedron, min_margin_m: f64) -> Vec<StablePose> {
    let (points, triangles) = parry3d_f64::transformation::convex_hull(part.vertices());
    let com = part.centre_of_mass();
    // Hull faces: triangles grouped by outward normal.
    let mut faces: Vec<(DVec3, Vec<DVec3>)> = Vec::new();
    for t in &triangles {
        let [a, b, c] = t.map(|i| points.get(i as usize).copied().unwrap_or(DVec3::ZERO));
        let n = (b - a).cross(c - a);
        if n.length() < 1e-15 {
            continue;
        }
        let n = n.normalize();
        match faces.iter_mut().find(|(m, _)| m.dot(n) > 1.0 - 1e-9) {
            Some((_, pts)) => pts.extend([a, b, c]),
            None => faces.push((n, vec![a, b, c])),
        }
    }
    let mut out = Vec::new();
    for (n, pts) in faces {
        // The face in its own plane (u, v), the centre of mass projected into it.
        let u = n.any_orthonormal_vector();
        let v = n.cross(u);
        let flat: Vec<glam::DVec2> = pts.iter().map(|p| DVec2::new(p.dot(u), p.dot(v))).collect();
        let hull = convex_hull_2d(flat);
        let c = DVec2::new(com.dot(u), com.dot(v));
        let Some(margin) = inside_margin(&hull, c) else {
            continue;
        };
        if margin < min_margin_m {
            continue;
        }
        out.push(StablePose {
            rotation: DQuat::from_rotation_arc(n, DVec3::NEG_Z),
            normal_object: n,
            margin_m: margin,
        });
    }
    out.sort_by(|a, b| b.margin_m.total_cmp(&a.margin_m));
    out
}

/// The convex hull of points in the plane, counter-clockwise (Andrew's monotone chain; parry's
/// 2-D hull lives in parry2d, not in the 3-D crate).
fn convex_hull_2d(mut points: Vec<DVec2>) -> Vec<DVec2> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup_by(|a, b| (*a - *b).length() < 1e-12);
    if points.len() < 3 {
        return points;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * points.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The smallest distance from `c` to the edges of the convex polygon `hull` (counter-clockwise
/// or clockwise), when `c` is inside; `None` outside or for a degenerate polygon.
fn inside_margin(hull: &[DVec2], c: DVec2) -> Option<f64> {
    if hull.len() < 3 {
        return None;
    }
    let area2: f64 = (0..hull.len())
        .map(|i| hull[i].perp_dot(hull[(i + 1) % hull.len()]))
        .sum();
    let sign = area2.signum();
    let mut margin = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let e = b - a;
        let len = e.length();
        if len < 1e-15 {
            continue;
        }
        // Signed distance, positive inside.
        let d = sign * e.perp_dot(c - a) / len;
        margin = margin.min(d);
    }
    (margin > 0.0 && margin.is_finite()).then_some(margin)
}

/// How the regrasp search explores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegraspOptions {
    /// At most this many regrasps (intermediate placements) in a plan.
    pub max_regrasps: usize,
    /// Spacing (m) of the grid of intermediate positions on each table top.
    pub grid_m: f64,
    /// Turns about the vertical per stable pose (evenly spaced over a full turn).
    pub yaw_steps: usize,
    /// At most this many intermediate placements are tried (nearest to the pickup and putdown
    /// first).
    pub max_placements: usize,
    /// Smallest stability margin (m) of a resting face.
    pub stability_margin_m: f64,
    /// Clearance (m) kept between the part's footprint and a table's edge.
    pub edge_clearance_m: f64,
    /// Clearance (m) between the footprints (bounding circles) of the part at an intermediate
    /// placement and at the pickup and putdown: room for the fingers.
    pub end_clearance_m: f64,
    /// Exact probes per pair while searching ([`crate::SearchOptions::max_exact_probes`]; the
    /// chosen chain is planned again with the caller's budget).
    pub search_exact_probes: usize,
}

impl Default for RegraspOptions {
    fn default() -> Self {
        Self {
            max_regrasps: 2,
            grid_m: 0.04,
            yaw_steps: 4,
            max_placements: 24,
            stability_margin_m: 0.003,
            edge_clearance_m: 0.01,
            end_clearance_m: 0.04,
            search_exact_probes: 2000,
        }
    }
}

/// The intermediate placements of `scene`'s part (world ← object poses, resting on a table
/// top, overlapping no solid of the scene nor the part at pickup or putdown), nearest to
/// the pickup and putdown first (sum of the distances), at most
/// [`RegraspOptions::max_placements`].
///
/// # Errors
/// [`PlannerError`] when the scene's solids cannot be built.
pub fn intermediate_placements(
    scene: &Scene,
    options: &RegraspOptions,
) -> Result<Vec<Pose>, PlannerError> {
    let poses = stable_poses(&scene.part.solid, options.stability_margin_m);
    // The part at an intermediate placement must miss every solid and the part itself at
    // pickup and at putdown (the legs' own obstacles).
    let worlds = [
        World::new(scene, Placement::Pickup)?,
        World::new(scene, Placement::Putdown)?,
    ];
    let part = MovingSolid::from_polyhedron(&scene.part.name, &scene.part.solid)?;
    // The part's footprints at pickup and putdown: (centre, radius) in the xy plane.
    let footprint = |pose: &glam::DAffine3| {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for v in scene.part.solid.vertices() {
            let w = pose.transform_point3(*v).truncate();
            lo = lo.min(w);
            hi = hi.max(w);
        }
        (0.5 * (lo + hi), 0.5 * (hi - lo).length())
    };
    let ends = [
        footprint(&scene.part.pickup.to_affine()),
        footprint(&scene.part.putdown.to_affine()),
    ];
    let (start, goal) = (ends[0].0, ends[1].0);
    let mut found: Vec<(usize, f64, Pose)> = Vec::new();
    for table in scene.obstacles.iter().filter(|o| o.role == Role::Table) {
        let pose_world_table = table.pose_world_object.to_affine();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for v in table.solid.vertices() {
            let w = pose_world_table.transform_point3(*v);
            lo = lo.min(w);
            hi = hi.max(w);
        }
        let top = hi.z;
        for (si, stable) in poses.iter().enumerate() {
            for k in 0..options.yaw_steps.max(1) {
                let orientation = si * options.yaw_steps.max(1) + k;
                let yaw = std::f64::consts::TAU * k as f64 / options.yaw_steps.max(1) as f64;
                let rotation = DQuat::from_rotation_z(yaw) * stable.rotation;
                // The part's footprint at this orientation (object origin at 0).
                let (mut plo, mut phi) =
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
                for v in scene.part.solid.vertices() {
                    let w = rotation * *v;
                    plo = plo.min(w);
                    phi = phi.max(w);
                }
                let margin = options.edge_clearance_m;
                let (x0, x1) = (lo.x - plo.x + margin, hi.x - phi.x - margin);
                let (y0, y1) = (lo.y - plo.y + margin, hi.y - phi.y - margin);
                if x0 > x1 || y0 > y1 || options.grid_m <= 0.0 {
                    continue;
                }
                let nx = ((x1 - x0) / options.grid_m).floor() as usize;
                let ny = ((y1 - y0) / options.grid_m).floor() as usize;
                for i in 0..=nx.min(10_000) {
                    for j in 0..=ny.min(10_000) {
                        let t = DVec3::new(
                            x0 + i as f64 * options.grid_m,
                            y0 + j as f64 * options.grid_m,
                            top - plo.z,
                        );
                        let pose = Pose::from_parts(t, rotation);
                        // 10 µm above the table for the overlap test: resting contact with
                        // the support is not a collision.
                        let lifted = Pose::from_parts(t + DVec3::Z * 1e-5, rotation).to_parry();
                        if worlds
                            .iter()
                            .any(|w| w.moving_hit(&part, &lifted).is_some())
                        {
                            continue;
                        }
                        // The test the leg's planner makes of a resting part (surfaces apart
                        // within rounding may still read as one inside the other): a
                        // placement it would refuse is no placement.
                        let resting = Solid::from_polyhedron(
                            &scene.part.name,
                            &scene.part.solid,
                            pose.to_affine(),
                        )?;
                        if worlds[0]
                            .solids()
                            .iter()
                            .take(scene.obstacles.len())
                            .any(|o| resting.interpenetration(o).is_some())
                        {
                            continue;
                        }
                        let (c, r) = footprint(&pose.to_affine());
                        if ends
                            .iter()
                            .any(|(e, re)| (c - *e).length() < r + re + options.end_clearance_m)
                        {
                            continue;
                        }
                        let cost = (c - start).length() + (c - goal).length();
                        found.push((orientation, cost, pose));
                    }
                }
            }
        }
    }
    // Every orientation's best spots first: rank each placement among those of its
    // orientation (stable pose × yaw) by cost, then order by (rank, cost), so the first
    // placements cover every orientation at its best spot before any orientation's second.
    found.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut ranked: Vec<(usize, f64, Pose)> = Vec::with_capacity(found.len());
    let mut previous: Option<usize> = None;
    let mut rank = 0;
    for (orientation, cost, pose) in found {
        rank = if previous == Some(orientation) {
            rank + 1
        } else {
            0
        };
        previous = Some(orientation);
        ranked.push((rank, cost, pose));
    }
    ranked.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    ranked.truncate(options.max_placements);
    Ok(ranked.into_iter().map(|(_, _, p)| p).collect())
}

/// One leg of a plan with regrasps: one grasp, from one placement to the next.
#[derive(Debug, Clone)]
pub struct Leg {
    /// The leg's problem: the scene with the part's pickup and putdown replaced.
    pub scene: Scene,
    /// The leg's plan.
    pub outcome: PlanOutcome,
}

/// What the regrasp search explored.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RegraspCounts {
    /// Stable resting orientations of the part.
    pub stable_poses: usize,
    /// Intermediate placements tried.
    pub placements: usize,
    /// Legs planned during the search (grasp only).
    pub legs_planned: usize,
    /// Chains planned again with the complete motion.
    pub chains_completed: usize,
    /// Legs ruled out without planning: every feature pair uses a face that lies flat on a
    /// support at one end (see [`covered_faces`]), or, in the cheap pass, failed before with
    /// no gripper-free grasp at the leg's pickup.
    pub legs_ruled_out: usize,
}

/// A plan with up to [`RegraspOptions::max_regrasps`] regrasps.
#[derive(Debug, Clone)]
pub struct RegraspOutcome {
    /// The legs in order (one: no regrasp was needed); empty when no plan exists.
    pub legs: Vec<Leg>,
    /// The single-grasp attempt (its rejections explain why a regrasp was needed).
    pub direct: PlanOutcome,
    /// What was explored.
    pub counts: RegraspCounts,
}

impl RegraspOutcome {
    /// Whether a plan was found.
    pub fn feasible(&self) -> bool {
        !self.legs.is_empty()
    }

    /// The number of regrasps of the plan (legs − 1), `None` without a plan.
    pub fn regrasps(&self) -> Option<usize> {
        self.legs.len().checked_sub(1)
    }
}

/// `scene` with the part moved from `from` to `to`.
fn leg_scene(scene: &Scene, from: Pose, to: Pose, index: usize) -> Scene {
    let mut s = scene.clone();
    s.part.pickup = from;
    s.part.putdown = to;
    s.name = format!("{}-leg{}", scene.name, index + 1);
    s
}

/// Plans `scene` with up to [`RegraspOptions::max_regrasps`] regrasps (see the module docs).
///
/// # Errors
/// As [`Planner::plan`] and [`intermediate_placements`].
pub fn plan_with_regrasps(
    scene: &Scene,
    arm: Option<ArmInputs<'_>>,
    options: &PlanOptions,
    regrasp: &RegraspOptions,
) -> Result<RegraspOutcome, PlannerError> {
    let direct = Planner::new(scene, arm, *options).plan()?;
    search_regrasps(scene, arm, options, regrasp, direct)
}

/// [`plan_with_regrasps`] after the single-grasp attempt `direct` (the outcome of
/// [`Planner::plan`] on `scene` with `options`): searches only when it found no plan.
///
/// # Errors
/// As [`Planner::plan`] and [`intermediate_placements`].
pub fn search_regrasps(
    scene: &Scene,
    arm: Option<ArmInputs<'_>>,
    options: &PlanOptions,
    regrasp: &RegraspOptions,
    direct: PlanOutcome,
) -> Result<RegraspOutcome, PlannerError> {
    let mut counts = RegraspCounts::default();
    if direct.plan.is_some() || regrasp.max_regrasps == 0 {
        let legs = if direct.plan.is_some() {
            vec![Leg {
                scene: scene.clone(),
                outcome: direct.clone(),
            }]
        } else {
            Vec::new()
        };
        return Ok(RegraspOutcome {
            legs,
            direct,
            counts,
        });
    }
    counts.stable_poses = stable_poses(&scene.part.solid, regrasp.stability_margin_m).len();
    let placements = intermediate_placements(scene, regrasp)?;
    counts.placements = placements.len();
    // Nodes: 0 = pickup, 1 = putdown, 2.. = intermediate placements.
    let mut nodes = vec![scene.part.pickup, scene.part.putdown];
    nodes.extend(placements);
    // Legs are searched grasp only, first cheaply (the scene's resolution, no refinement, a
    // small exact budget), then, when that finds no chain, with the caller's refinement and
    // budget: so a chain is found fast when one exists, and "no plan" still means what the
    // caller's options would find. A leg feasible in the cheap pass is feasible in the full
    // one (the full search starts with the same pass), so its verdict is kept.
    let cheap = cheap_options(options, regrasp);
    let full = PlanOptions {
        complete_motion: false,
        ..*options
    };
    let mut cache: std::collections::BTreeMap<(usize, usize), bool> = Default::default();
    for (pass, search) in [cheap, full].iter().enumerate() {
        if pass == 1
            && search.refine_levels == cheap.refine_levels
            && search.search.max_exact_probes == cheap.search.max_exact_probes
        {
            break;
        }
        // Only the feasible verdicts carry over to the full pass.
        cache.retain(|_, ok| *ok);
        if let Some(legs) = search_chains(
            scene,
            arm,
            search,
            regrasp,
            &nodes,
            &direct,
            pass == 0,
            usize::MAX,
            &mut cache,
            &mut counts,
            &mut |chain| complete_chain(scene, arm, options, &nodes, chain),
        )? {
            return Ok(RegraspOutcome {
                legs,
                direct,
                counts,
            });
        }
    }
    Ok(RegraspOutcome {
        legs: Vec::new(),
        direct,
        counts,
    })
}

/// The search's cheap pass: grasp only, the scene's resolution without refinement, the
/// regrasp search's exact budget.
fn cheap_options(options: &PlanOptions, regrasp: &RegraspOptions) -> PlanOptions {
    PlanOptions {
        complete_motion: false,
        refine_levels: 0,
        search: crate::SearchOptions {
            max_exact_probes: regrasp
                .search_exact_probes
                .min(options.search.max_exact_probes),
            ..options.search
        },
        ..*options
    }
}

/// A cheap look for a plan with one regrasp, for the "no plan" summary of a run without
/// `--regrasp`: the search's cheap pass (grasp only, no refinement, a small exact budget) over
/// at most `max_legs` leg plans, without planning the complete motion. `Some` holds the
/// intermediate placement (world ← object) of a chain whose two legs both plan at the grasp
/// level; `None` says only that none was found within that budget. Deterministic (a work
/// budget, not a time one).
///
/// # Errors
/// As [`search_regrasps`].
pub fn regrasp_hint(
    scene: &Scene,
    arm: Option<ArmInputs<'_>>,
    options: &PlanOptions,
    direct: &PlanOutcome,
    max_legs: usize,
) -> Result<Option<Pose>, PlannerError> {
    if direct.plan.is_some() {
        return Ok(None);
    }
    let regrasp = RegraspOptions {
        max_regrasps: 1,
        ..RegraspOptions::default()
    };
    let mut nodes = vec![scene.part.pickup, scene.part.putdown];
    nodes.extend(intermediate_placements(scene, &regrasp)?);
    let cheap = cheap_options(options, &regrasp);
    let mut cache = Default::default();
    let mut counts = RegraspCounts::default();
    search_chains(
        scene,
        arm,
        &cheap,
        &regrasp,
        &nodes,
        direct,
        true,
        max_legs,
        &mut cache,
        &mut counts,
        &mut |chain| Ok(chain.get(1).and_then(|&m| nodes.get(m)).copied()),
    )
}

/// What a chain search does with a chain whose legs all plan (node indices): `Some` ends it.
type AcceptChain<'a, T> = dyn FnMut(&[usize]) -> Result<Option<T>, PlannerError> + 'a;

/// Breadth-first over chains pickup → m₁ → … → mₖ → putdown (node indices: 0 pickup, 1
/// putdown, 2.. intermediate), k = 1 ..= max_regrasps, each leg searched with `search`
/// (verdicts cached in `cache`), at most `max_legs` leg plans; the first chain (node indices)
/// that `accept` turns into `Some`.
#[allow(clippy::too_many_arguments)]
fn search_chains<T>(
    scene: &Scene,
    arm: Option<ArmInputs<'_>>,
    search: &PlanOptions,
    regrasp: &RegraspOptions,
    nodes: &[Pose],
    direct: &PlanOutcome,
    cheap: bool,
    max_legs: usize,
    cache: &mut std::collections::BTreeMap<(usize, usize), bool>,
    counts: &mut RegraspCounts,
    accept: &mut AcceptChain<'_, T>,
) -> Result<Option<T>, PlannerError> {
    // The pairs in the planner's order, and per node the part's faces covered by a support
    // there (a finger cannot reach them: pairs using one are surely infeasible at that node).
    let pairs: Vec<(usize, usize)> = Planner::new(scene, arm, *search)
        .feature_pairs()?
        .iter()
        .map(|p| (p.face_a, p.face_b))
        .collect();
    let covered: Vec<Vec<usize>> = nodes
        .iter()
        .map(|pose| covered_faces(scene, pose))
        .collect();
    // In the cheap pass: (node, pair) where the pair failed because no candidate grasp is free
    // for the gripper with the node as the pickup (the rasters' test there looks at the
    // pickup alone; the exact probes after it do not, so this is a heuristic of the cheap
    // pass, which the full pass does not use). The direct attempt gives node 0's.
    let mut pickup_fails: std::collections::BTreeSet<(usize, (usize, usize))> = direct
        .pairs
        .iter()
        .filter(|d| d.stage == crate::Stage::GripperCollisionAtPickup)
        .map(|d| (0, (d.pair.face_a, d.pair.face_b)))
        .collect();
    // Whether a single grasp carries the part from node a to node b (grasp only), cached.
    let mut leg_ok =
        |a: usize, b: usize, counts: &mut RegraspCounts| -> Result<bool, PlannerError> {
            if let Some(&ok) = cache.get(&(a, b)) {
                return Ok(ok);
            }
            if counts.legs_planned >= max_legs {
                return Ok(false);
            }
            let usable: Vec<(usize, usize)> = usable_pairs(&pairs, &covered, a, b)
                .into_iter()
                .filter(|&pair| !(cheap && pickup_fails.contains(&(a, pair))))
                .collect();
            let mut ok = false;
            if usable.is_empty() {
                counts.legs_ruled_out += 1;
            } else {
                counts.legs_planned += 1;
                // The usable pairs one by one, in the planner's order, until one plans.
                let mut s = leg_scene(scene, nodes[a], nodes[b], 0);
                for pair in usable {
                    s.features = Some(pair);
                    let outcome = Planner::new(&s, arm, *search).plan()?;
                    if outcome.plan.is_some() {
                        ok = true;
                        break;
                    }
                    if outcome
                        .pairs
                        .last()
                        .is_some_and(|d| d.stage == crate::Stage::GripperCollisionAtPickup)
                    {
                        pickup_fails.insert((a, pair));
                    }
                }
            }
            cache.insert((a, b), ok);
            Ok(ok)
        };
    let n = nodes.len();
    let mut frontier: Vec<Vec<usize>> = vec![vec![0]];
    for level in 1..=regrasp.max_regrasps {
        let mut next = Vec::new();
        for chain in &frontier {
            let last = chain[chain.len() - 1];
            for m in 2..n {
                if chain.contains(&m) {
                    continue;
                }
                // At the last level a placement must also reach the putdown: that leg (one per
                // placement, cached) is asked first, so the legs into it are planned only for
                // the placements it leaves.
                let to_goal = if level == regrasp.max_regrasps {
                    if !leg_ok(m, 1, counts)? {
                        continue;
                    }
                    Some(true)
                } else {
                    None
                };
                if !leg_ok(last, m, counts)? {
                    continue;
                }
                let mut extended = chain.clone();
                extended.push(m);
                let to_goal = match to_goal {
                    Some(ok) => ok,
                    None => leg_ok(m, 1, counts)?,
                };
                if to_goal {
                    let mut full = extended.clone();
                    full.push(1);
                    counts.chains_completed += 1;
                    if let Some(found) = accept(&full)? {
                        return Ok(Some(found));
                    }
                }
                next.push(extended);
            }
        }
        frontier = next;
    }
    Ok(None)
}

/// Margin (m) by which the points just outside a face must lie inside a support for
/// [`covered_faces`].
const COVER_DEPTH_M: f64 = 1e-5;

/// The faces of `scene`'s part at `pose` (world ← object) that lie flat on a convex obstacle
/// and are covered by it: every vertex of the face, moved `COVER_DEPTH_M` along the face's
/// outward normal, lies inside the obstacle (strictly, by every face plane of the convex
/// solid). The obstacle then holds the whole face's neighbourhood outside the part (the convex
/// hull of those points), so no finger pad can touch the face: a pair using it is infeasible
/// at that placement for certain (a finger is at least 0.1 mm thick). Non-convex obstacles are
/// not used (a "no" would need more than vertex tests).
pub fn covered_faces(scene: &Scene, pose: &Pose) -> Vec<usize> {
    let pose_world_part = pose.to_affine();
    let supports: Vec<(glam::DAffine3, &Polyhedron)> = scene
        .obstacles
        .iter()
        .filter(|o| o.solid.is_convex())
        .map(|o| (o.pose_world_object.to_affine().inverse(), &o.solid))
        .collect();
    let part = &scene.part.solid;
    let vertices = part.vertices();
    let mut out = Vec::new();
    for (i, face) in part.faces().iter().enumerate() {
        let shift = face.normal() * COVER_DEPTH_M;
        let points: Vec<DVec3> = face
            .outer()
            .iter()
            .filter_map(|&v| vertices.get(v))
            .map(|v| pose_world_part.transform_point3(*v + shift))
            .collect();
        let covered = supports.iter().any(|(pose_object_world, solid)| {
            points.iter().all(|p| {
                let q = pose_object_world.transform_point3(*p);
                solid
                    .faces()
                    .iter()
                    .all(|f| f.plane().normal.dot(q) < f.plane().offset)
            })
        });
        if covered && !points.is_empty() {
            out.push(i);
        }
    }
    out
}

/// The pairs of `pairs` (the planner's order) that use no face covered at node `a` or `b`.
fn usable_pairs(
    pairs: &[(usize, usize)],
    covered: &[Vec<usize>],
    a: usize,
    b: usize,
) -> Vec<(usize, usize)> {
    let blocked = |f: usize| {
        [a, b]
            .iter()
            .any(|&n| covered.get(n).is_some_and(|c| c.contains(&f)))
    };
    pairs
        .iter()
        .copied()
        .filter(|&(fa, fb)| !blocked(fa) && !blocked(fb))
        .collect()
}

/// The legs of `chain` (node indices) planned with the caller's options, if every one plans.
fn complete_chain(
    scene: &Scene,
    arm: Option<ArmInputs<'_>>,
    options: &PlanOptions,
    nodes: &[Pose],
    chain: &[usize],
) -> Result<Option<Vec<Leg>>, PlannerError> {
    let mut legs = Vec::new();
    for (index, w) in chain.windows(2).enumerate() {
        let s = leg_scene(scene, nodes[w[0]], nodes[w[1]], index);
        let outcome = Planner::new(&s, arm, *options).plan()?;
        if outcome.plan.is_none() {
            return Ok(None);
        }
        legs.push(Leg { scene: s, outcome });
    }
    Ok(Some(legs))
}
