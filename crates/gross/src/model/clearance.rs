//! The certified motion check: conservative advancement along a straight joint-space motion
//! with clearance lower bounds, so that a motion is called free only when every configuration
//! on it (not only sampled ones) is.
//!
//! Every moving body (link shape, gripper box, held part) has a conservative bounding sphere
//! and a local box, precomputed once; at a configuration they are placed with one affine
//! product per body and bound the body's distance to an obstacle's world box from below. Only
//! when that bound is too small to certify the rest of the motion is the exact test run (the
//! world crate's overlap test, then parry's distance), and only then is the body's pose
//! converted to a parry pose.

use glam::{DAffine3, DVec3};
use handey_world::piece_points;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Pose;
use parry3d_f64::query::{distance, intersection_test};
use parry3d_f64::shape::{Shape, SharedShape};

use handey_world::affine_to_parry;
use parry3d_f64::bounding_volume::BoundingVolume;

use super::{CollisionModel, SELF_CHECK_LINKS, lerp};

/// Subtracted from every distance before it certifies a stretch of motion (metres): covers
/// the rounding of poses and of parry's distance (an upper bound within its tolerance).
pub const CLEARANCE_MARGIN_M: f64 = 1e-7;

/// A moving body closer than this to an obstacle (metres, after the margin) cannot be
/// certified to move at all: the motion is reported not free (conservative).
pub const CLEARANCE_FLOOR_M: f64 = 1e-5;

/// Most clearance probes spent on one motion; past it the motion is reported not free
/// (conservative; a motion grazing an obstacle over a long stretch).
pub const MAX_PROBES: usize = 4096;

/// What a moving body is, for the self-check of the gripper and held part against the arm.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    /// A robot link shape on link `frame`.
    Link,
    /// A gripper box or the held part (on frame 6).
    Attached,
}

/// A moving body prepared for the clearance probe.
#[derive(Clone)]
pub(super) struct Mover {
    /// The link frame it rides on (1..=6).
    frame: usize,
    /// Frame ← parry shape frame.
    pose_frame_shape: DAffine3,
    shape: SharedShape,
    /// For a non-convex shape, its convex hull (contains it: distances to it bound the
    /// shape's from below).
    hull: Option<SharedShape>,
    /// One point of each piece, parry shape frame.
    points: Vec<DVec3>,
    /// A sphere containing the shape: centre (link frame) and radius.
    sphere_centre: DVec3,
    sphere_radius: f64,
    /// The shape's local box (parry shape frame): centre and half extents.
    box_centre: DVec3,
    box_half: DVec3,
    /// Per joint `i` (0-based): a bound on the distance from joint `i`'s axis to any point of
    /// the body, valid at every configuration (0 for joints that do not move it).
    radii: [f64; 6],
    role: Role,
}

/// A mover placed at one configuration.
struct Placed {
    pose: DAffine3,
    centre: DVec3,
    aabb: Aabb,
    /// How far any point of it can move.
    bound: Displacement,
    /// Per joint `i`: the bound from joints `i..` alone, how far it moves relative to link
    /// frame `i` (for the self pairs: joints before a link move it and the hand together).
    from: [Displacement; 7],
    parry: Option<Pose>,
}

impl Placed {
    fn parry_pose(&mut self) -> Pose {
        *self
            .parry
            .get_or_insert_with(|| affine_to_parry(&self.pose))
    }
}

/// The result of one probe: in collision, or free with this much of the motion parameter
/// certified on either side of the probe.
enum Probe {
    Collision,
    /// Certified for `|t' − t| ≤` this (may be infinite).
    Free(f64),
    /// Free at the probe but closer than [`CLEARANCE_FLOOR_M`] to something it moves towards.
    Uncertifiable,
}

impl CollisionModel {
    /// The movers of this model (links 1–6, then the attached bodies).
    pub(super) fn compute_movers(&self) -> Vec<Mover> {
        let poses = self.robot.link_poses(&[0.0; 6]);
        // d[k]: distance between the origins of frames k and k+1 (independent of q).
        let mut d = [0.0f64; 7];
        for k in 1..6 {
            d[k] = poses[k + 1].translation.distance(poses[k].translation);
        }
        let radii_for = |frame: usize, rho: f64| -> [f64; 6] {
            // Joint i (0-based) rotates about an axis through frame i+1's origin and moves
            // frames i+1..=6: a point of a body on `frame` is within Σ d[i+1..frame] + rho.
            std::array::from_fn(|i| {
                if i + 1 > frame {
                    0.0
                } else {
                    d[(i + 1)..frame].iter().sum::<f64>() + rho
                }
            })
        };
        let make = |frame: usize, pose_frame_shape: DAffine3, shape: &SharedShape, role: Role| {
            let local = shape.compute_local_aabb();
            let sphere = shape.compute_local_bounding_sphere();
            let box_centre = local.center();
            let box_half = local.half_extents();
            let rho = pose_frame_shape.transform_point3(box_centre).length() + box_half.length();
            Mover {
                frame,
                pose_frame_shape,
                shape: shape.clone(),
                hull: hull_of(shape.as_ref()),
                points: piece_points(shape.as_ref()),
                sphere_centre: pose_frame_shape.transform_point3(sphere.center()),
                sphere_radius: sphere.radius(),
                box_centre,
                box_half,
                radii: radii_for(frame, rho),
                role,
            }
        };
        let mut out = Vec::new();
        for (k, link_shapes) in self
            .robot
            .link_collision_shapes()
            .iter()
            .enumerate()
            .skip(1)
        {
            for s in link_shapes {
                let p = s.parry_pose_link_shape();
                let pose = DAffine3::from_rotation_translation(p.rotation, p.translation);
                out.push(make(k, pose, &s.shape, Role::Link));
            }
        }
        for a in &self.attached {
            let pose = self.pose_link6_flange * a.pose_flange_body;
            out.push(make(6, pose, a.solid.shape(), Role::Attached));
        }
        out
    }

    /// Whether the straight joint-space motion `qa → qb` is collision-free at **every**
    /// configuration `qa + t (qb − qa)`, `t ∈ [0, 1]`, both ends included: a certificate, not
    /// a sampled check.
    ///
    /// The ends are probed, then the middle of every stretch not yet certified, breadth first
    /// (coarse to fine, so that blocked motions are found early). At a probed configuration
    /// every pair (moving
    /// body, obstacle) and (gripper or held part, arm link 1..=[`SELF_CHECK_LINKS`]) gets a
    /// lower bound `c` of its distance (bounding sphere and box against the obstacle's box,
    /// else the exact test and parry's distance), and no point of the body moves more than
    /// `Σᵢ |Δqᵢ| Rᵢ` per unit of `t` (`Rᵢ` bounds the distance from joint `i`'s axis to the
    /// body, as in [`CollisionModel::sweep_radii`], per body), so the pair stays apart while
    /// the motion moves the body less than `c` (for a self pair, the hand body's motion relative to the link's frame, from the later joints):
    /// the probe certifies the stretch of `t` around it where that holds for every pair.
    /// Collisions count as at [`CollisionModel::collision`] (touching collides).
    ///
    /// Conservative answers: a motion passing within [`CLEARANCE_FLOOR_M`] of an obstacle, or
    /// needing more than [`MAX_PROBES`] probes, is reported not free. A motion this calls
    /// free is therefore free at every resolution of [`CollisionModel::motion_collision`].
    pub fn motion_certified(&self, qa: &[f64; 6], qb: &[f64; 6]) -> bool {
        let dq: [f64; 6] = std::array::from_fn(|i| (qb[i] - qa[i]).abs());
        let mut probes = 0usize;
        let mut scratch = Scratch::default();
        let mut probe = |t: f64, need: f64| -> Option<f64> {
            probes += 1;
            if probes > MAX_PROBES {
                return None;
            }
            match self.probe(&lerp(qa, qb, t), &dq, need, &mut scratch) {
                Probe::Free(dt) => Some(dt),
                Probe::Collision | Probe::Uncertifiable => None,
            }
        };
        // The far end first (blocked motions are often blocked there), then the start.
        let Some(dt_b) = probe(1.0, 1.0) else {
            return false;
        };
        if dt_b >= 1.0 {
            return true;
        }
        let Some(dt_a) = probe(0.0, 1.0 - dt_b) else {
            return false;
        };
        // Then coarse to fine: the middle of each stretch not yet certified, breadth first,
        // so that a blocked motion is found blocked early.
        let mut open = std::collections::VecDeque::from([(dt_a, 1.0 - dt_b)]);
        while let Some((lo, hi)) = open.pop_front() {
            if lo >= hi {
                continue;
            }
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let Some(dt) = probe(mid, half) else {
                return false;
            };
            if dt < half {
                open.push_back((lo, mid - dt));
                open.push_back((mid + dt, hi));
            }
        }
        true
    }

    /// Every mover placed at `q`, with its displacement bound for joint displacements `dq`.
    fn place(&self, q: &[f64; 6], dq: &[f64; 6], placed: &mut Vec<Placed>) {
        let links = self.robot.link_poses_world(&self.pose_world_base, q);
        let axes = self.robot.chain().joint_axes_local();
        placed.clear();
        placed.extend(self.movers.iter().map(|m| {
            let pose = links[m.frame] * m.pose_frame_shape;
            let centre = links[m.frame].transform_point3(m.sphere_centre);
            let c = pose.transform_point3(m.box_centre);
            let half = pose.matrix3.abs() * m.box_half;
            // Joint i moves the body when i < frame; S_i: the displacement bound per unit
            // of the joints after i, which move the body relative to joint i's axis.
            // from[i]: the bound of joints i.. alone (the body's motion relative to frame i).
            let mut from = [Displacement::ZERO; 7];
            let (mut a, mut b, mut after) = (0.0, 0.0, 0.0);
            for i in (0..m.frame.min(6)).rev() {
                let (o, d) = (links[i + 1].translation, links[i + 1].matrix3 * axes[i]);
                let v = centre - o;
                let off_axis = (v - v.dot(d) * d).length();
                a += dq[i] * (off_axis + m.sphere_radius);
                b += dq[i] * after;
                after += dq[i] * m.radii[i];
                from[i] = Displacement { rate: after, a, b };
            }
            Placed {
                pose,
                centre,
                aabb: Aabb::new(c - half, c + half),
                bound: from[0],
                from,
                parry: None,
            }
        }));
    }

    /// Probes configuration `q` of a motion with joint displacements `dq` (absolute, per unit
    /// of the motion parameter): collision, or how far in the parameter the configuration's
    /// clearance certifies the motion; bounds beyond `need` are not refined.
    ///
    /// Every pair first gets its cheap bound; then the pairs are refined exactly in the order
    /// of their cheap spans, until the next cheap span is no shorter than the shortest refined
    /// one (a pair whose cheap bound does not clear it is always refined, so every possible
    /// contact is tested exactly).
    fn probe(&self, q: &[f64; 6], dq: &[f64; 6], need: f64, scratch: &mut Scratch) -> Probe {
        let Scratch { placed, pairs } = scratch;
        pairs.clear();
        self.place(q, dq, placed);
        // The parameter span a clearance `c` certifies for a body moving within `bound`.
        let span = |c: f64, bound: &Displacement| -> f64 {
            let c = c - CLEARANCE_MARGIN_M;
            if c <= 0.0 { 0.0 } else { bound.span(c) }
        };
        // (cheap span, cheap bound, displacement bound, mover, obstacle or arm link).
        for (mi, (m, p)) in self.movers.iter().zip(placed.iter()).enumerate() {
            // A body whose box is farther from every obstacle's box than it can move over
            // the stretch still to certify needs no pair of its own (squared, no roots).
            let far = p.bound.displacement(need) + CLEARANCE_MARGIN_M;
            let far2 = far * far;
            let near_obstacles = self
                .obstacles_box
                .as_ref()
                .is_some_and(|u| box_box_gap2(&p.aabb, u) < far2);
            for (oi, o) in self.obstacles.iter().enumerate() {
                if !near_obstacles || box_box_gap2(&p.aabb, o.aabb()) >= far2 {
                    continue;
                }
                let lb = (sphere_box_distance(p.centre, o.aabb()) - m.sphere_radius)
                    .max(box_box_distance(&p.aabb, o.aabb()));
                let s = span(lb, &p.bound);
                if s < need {
                    pairs.push((s, lb, p.bound, mi, Pair::Obstacle(oi)));
                }
            }
            if m.role != Role::Attached {
                continue;
            }
            // The gripper and held part against links 1..=SELF_CHECK_LINKS.
            for (li, (l, pl)) in self.movers.iter().zip(placed.iter()).enumerate() {
                if l.role != Role::Link || l.frame > SELF_CHECK_LINKS {
                    continue;
                }
                // Distances within link frame `l.frame` do not change with the joints before
                // it, which carry the link and the hand rigidly together.
                let rate = p.from[l.frame.min(6)];
                let far = rate.displacement(need) + CLEARANCE_MARGIN_M;
                if box_box_gap2(&p.aabb, &pl.aabb) >= far * far {
                    continue;
                }
                let lb = (p.centre.distance(pl.centre) - m.sphere_radius - l.sphere_radius)
                    .max(box_box_distance(&p.aabb, &pl.aabb));
                let s = span(lb, &rate);
                if s < need {
                    pairs.push((s, lb, rate, mi, Pair::Link(li)));
                }
            }
        }
        pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = need;
        for &(cheap, lb, rate, mi, pair) in pairs.iter() {
            if cheap >= best && cheap > 0.0 {
                break;
            }
            let m = &self.movers[mi];
            let pose = placed[mi].parry_pose();
            let c = match pair {
                Pair::Obstacle(oi) => {
                    let o = &self.obstacles[oi];
                    let hull = self.obstacle_hulls.get(oi).and_then(Option::as_ref);
                    pair_clearance(
                        (&pose, m.shape.as_ref(), m.hull.as_ref()),
                        (o.pose(), o.shape().as_ref(), hull),
                        rate.displacement(best),
                        || {
                            let points: Vec<DVec3> =
                                m.points.iter().map(|v| pose.transform_point(*v)).collect();
                            let aabb = placed[mi].aabb.loosened(1e-12);
                            o.overlaps(m.shape.as_ref(), &pose, &aabb, &points)
                        },
                    )
                }
                Pair::Link(li) => {
                    let l = &self.movers[li];
                    let pl = placed[li].parry_pose();
                    pair_clearance(
                        (&pose, m.shape.as_ref(), m.hull.as_ref()),
                        (&pl, l.shape.as_ref(), l.hull.as_ref()),
                        rate.displacement(best),
                        || {
                            let touches =
                                intersection_test(&pose, m.shape.as_ref(), &pl, l.shape.as_ref())
                                    .map_or(true, |r| r.intersecting);
                            touches
                                || l.points.first().is_some_and(|v| {
                                    m.shape.contains_point(&pose, pl.transform_point(*v))
                                })
                        },
                    )
                }
            };
            let Some(c) = c else {
                return Probe::Collision;
            };
            let s = span(c.max(lb), &rate);
            if s < best {
                if c.max(lb) - CLEARANCE_MARGIN_M <= CLEARANCE_FLOOR_M {
                    return Probe::Uncertifiable;
                }
                best = s;
            }
        }
        Probe::Free(best)
    }
}

/// A bound on how far any point of a body (or a hand body relative to an arm link's frame)
/// moves when the motion parameter changes by `τ` from a probed configuration: the
/// smaller of `rate · τ` (the configuration-independent radii) and `a τ + b τ² / 2`.
///
/// The second: a point's speed is at most `Σᵢ |Δqᵢ| ρᵢ`, `ρᵢ` its distance from joint `i`'s
/// axis; at the probe `ρᵢ` is at most the body's sphere centre's distance from the axis plus
/// the sphere's radius (their sum over `i`, weighted, is `a`), and it grows no faster than the
/// point moves relative to that axis, which only the later joints do, at most
/// `Sᵢ = Σ_{j>i} |Δq_j| R_j` per unit (`b = Σᵢ |Δqᵢ| Sᵢ`). Integrating gives `a τ + b τ² / 2`.
#[derive(Clone, Copy)]
struct Displacement {
    rate: f64,
    a: f64,
    b: f64,
}

impl Displacement {
    const ZERO: Displacement = Displacement {
        rate: 0.0,
        a: 0.0,
        b: 0.0,
    };

    /// The bound at parameter change `tau`.
    fn displacement(&self, tau: f64) -> f64 {
        (self.rate * tau).min(self.a * tau + 0.5 * self.b * tau * tau)
    }

    /// The largest parameter change whose displacement bound is at most `c > 0`.
    fn span(&self, c: f64) -> f64 {
        let linear = if self.rate > 0.0 {
            c / self.rate
        } else {
            f64::INFINITY
        };
        // a τ + b τ²/2 = c, in the form without cancellation.
        let root = self.a + (self.a * self.a + 2.0 * self.b * c).sqrt();
        let quadratic = if root > 0.0 {
            2.0 * c / root
        } else {
            f64::INFINITY
        };
        linear.max(quadratic)
    }
}

/// Buffers of one motion check, reused by its probes.
#[derive(Default)]
struct Scratch {
    placed: Vec<Placed>,
    /// (cheap span, cheap bound, displacement bound, mover, obstacle or arm link).
    pairs: Vec<(f64, f64, Displacement, usize, Pair)>,
}

/// The other member of a pair: an obstacle, or an arm link's mover (self-check).
#[derive(Clone, Copy)]
enum Pair {
    Obstacle(usize),
    Link(usize),
}

/// A lower bound of the distance between two shapes (each: world pose, shape, convex hull
/// when non-convex), or `None` when they overlap as the model's exact test says (`overlap`,
/// run only when needed). `enough`: a bound this large needs no refinement.
///
/// The convex stand-ins (the shapes themselves when convex, else their hulls) contain the
/// shapes, so their distance bounds the shapes' from below, and a positive one proves the
/// shapes apart. For two convex shapes it is the exact distance (0 when they overlap or
/// touch). Only when a hull is involved and its distance is small is the exact test run, then
/// parry's distance between the shapes themselves (a triangle mesh counts as the closed solid
/// it bounds: a shape outside it is as far from the solid as from its surface).
fn pair_clearance(
    (pa, sa, ha): (&Pose, &dyn Shape, Option<&SharedShape>),
    (pb, sb, hb): (&Pose, &dyn Shape, Option<&SharedShape>),
    enough: f64,
    overlap: impl FnOnce() -> bool,
) -> Option<f64> {
    let hull_a = ha.map_or(sa, |h| h.as_ref());
    let hull_b = hb.map_or(sb, |h| h.as_ref());
    let c = distance(pa, hull_a, pb, hull_b).map_or(0.0, |r| r.distance);
    let convex = ha.is_none() && hb.is_none();
    if convex {
        // 0 (touching, overlapping or not measurable): reported as a collision, which the
        // certified check treats as "not free" like any clearance under the floor.
        return (c > 0.0).then_some(c);
    }
    if c - CLEARANCE_MARGIN_M >= enough || c >= HULL_ENOUGH_M {
        return Some(c);
    }
    if overlap() {
        return None;
    }
    Some(c.max(distance(pa, sa, pb, sb).map_or(0.0, |r| r.distance)))
}

/// A hull distance at least this (metres) is used as the clearance without the exact one.
const HULL_ENOUGH_M: f64 = 1e-3;

/// The convex hull of a non-convex shape (triangle mesh or compound), `None` for a convex one.
pub(super) fn hull_of(shape: &dyn Shape) -> Option<SharedShape> {
    let mut points = Vec::new();
    if let Some(mesh) = shape.as_trimesh() {
        points.extend_from_slice(mesh.vertices());
    } else if let Some(compound) = shape.as_compound() {
        for (pose, part) in compound.shapes() {
            if let Some(c) = part.as_convex_polyhedron() {
                points.extend(c.points().iter().map(|p| pose.transform_point(*p)));
            } else {
                return None;
            }
        }
    } else {
        return None;
    }
    SharedShape::convex_hull(&points)
}

/// Distance from `p` to the box (0 inside).
fn sphere_box_distance(p: DVec3, aabb: &Aabb) -> f64 {
    (p.clamp(aabb.mins, aabb.maxs) - p).length()
}

/// Distance between two boxes (0 when they meet).
fn box_box_distance(a: &Aabb, b: &Aabb) -> f64 {
    box_box_gap2(a, b).sqrt()
}

/// The squared distance between two boxes.
fn box_box_gap2(a: &Aabb, b: &Aabb) -> f64 {
    (a.mins - b.maxs)
        .max(b.mins - a.maxs)
        .max(DVec3::ZERO)
        .length_squared()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use handey_kinematics::Robot;
    use handey_world::{Placement, World};

    /// Along random motions, no point of any moving body (points of the shapes: their extreme
    /// points along many directions of their own frames) travels farther than the
    /// displacement bound, in the world and relative to each arm link 1..=4 (the self pairs'
    /// bound), measured by the length of its path sampled finely.
    #[test]
    fn displacement_bound_holds_along_random_motions() {
        let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
        let robot = Robot::from_urdf_file(format!("{fixtures}/robots/puma560.urdf")).unwrap();
        let gripper =
            handey_scene::Gripper::load(format!("{fixtures}/grippers/parallel-jaw.ron").as_ref())
                .unwrap();
        let world = World::from_solids(Placement::Holding, Vec::new());
        let model = CollisionModel::new(&robot, DAffine3::IDENTITY, &world)
            .unwrap()
            .with_gripper(&gripper, 0.03)
            .unwrap();
        let dirs: Vec<DVec3> = (0..26)
            .map(|k| {
                let (a, b) = (f64::from(k) * 2.4, f64::from(k) * 0.9 + 0.3);
                DVec3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos())
            })
            .collect();
        // Points in the frame of link `l` (0: the world).
        let points_in = |q: &[f64; 6], l: usize| -> Vec<DVec3> {
            let links = robot.link_poses_world(&DAffine3::IDENTITY, q);
            let to_frame = if l == 0 {
                DAffine3::IDENTITY
            } else {
                links[l].inverse()
            };
            let mut out = Vec::new();
            for m in &model.movers {
                // Material points: the extreme points along fixed directions of the body's
                // own frame.
                let pose = links[m.frame] * m.pose_frame_shape;
                let map = m.shape.as_support_map().unwrap();
                for d in &dirs {
                    out.push(
                        to_frame
                            .transform_point3(pose.transform_point3(map.local_support_point(*d))),
                    );
                }
            }
            out
        };
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut placed = Vec::new();
        let mut worst_ratio = 0.0f64;
        for _ in 0..40 {
            let qa: [f64; 6] = std::array::from_fn(|_| 6.0 * next() - 3.0);
            let qb: [f64; 6] = std::array::from_fn(|i| qa[i] + 1.6 * next() - 0.8);
            let dq: [f64; 6] = std::array::from_fn(|i| (qb[i] - qa[i]).abs());
            let (t0, tau) = (next(), next());
            model.place(&lerp(&qa, &qb, t0), &dq, &mut placed);
            // Forwards and backwards from t0 by tau, in the world and relative to links 1-4.
            for (sign, l) in [1.0, -1.0]
                .into_iter()
                .flat_map(|s| (0..=SELF_CHECK_LINKS).map(move |l| (s, l)))
            {
                let points = |q: &[f64; 6]| points_in(q, l);
                let steps = 200;
                let mut travelled = vec![0.0; points(&qa).len()];
                let mut prev = points(&lerp(&qa, &qb, t0));
                for k in 1..=steps {
                    let t = t0 + sign * tau * f64::from(k) / f64::from(steps);
                    let now = points(&lerp(&qa, &qb, t));
                    for (acc, (p, n)) in travelled.iter_mut().zip(prev.iter().zip(&now)) {
                        *acc += p.distance(*n);
                    }
                    prev = now;
                }
                let per = dirs.len();
                for (mi, p) in placed.iter().enumerate() {
                    // Relative to a link frame: the bodies it carries (the self pairs' case).
                    if model.movers[mi].frame < l {
                        continue;
                    }
                    let bound = p.from[l].displacement(tau);
                    assert_eq!(p.from[0].displacement(tau), p.bound.displacement(tau));
                    for d in &travelled[mi * per..(mi + 1) * per] {
                        assert!(*d <= bound + 1e-9, "mover {mi}: {d} > {bound}");
                        if bound > 0.0 {
                            worst_ratio = worst_ratio.max(d / bound);
                        }
                    }
                }
            }
        }
        println!("largest travelled / bound: {worst_ratio:.3}");
        assert!(worst_ratio > 0.05, "the bound is not vacuous");
    }
}
