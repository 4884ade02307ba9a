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
    /// Metres of displacement bound per unit of the motion parameter.
    rate: f64,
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
    /// the motion moves the body less than `c` (for a self pair, both bodies' bounds added):
    /// the probe certifies the stretch of `t` around it where that holds for every pair.
    /// Collisions count as at [`CollisionModel::collision`] (touching collides).
    ///
    /// Conservative answers: a motion passing within [`CLEARANCE_FLOOR_M`] of an obstacle, or
    /// needing more than [`MAX_PROBES`] probes, is reported not free. A motion this calls
    /// free is therefore free at every resolution of [`CollisionModel::motion_collision`].
    pub fn motion_certified(&self, qa: &[f64; 6], qb: &[f64; 6]) -> bool {
        let dq: [f64; 6] = std::array::from_fn(|i| (qb[i] - qa[i]).abs());
        let mut probes = 0usize;
        let mut probe = |t: f64, need: f64| -> Option<f64> {
            probes += 1;
            if probes > MAX_PROBES {
                return None;
            }
            match self.probe(&lerp(qa, qb, t), &dq, need) {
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

    /// Probes configuration `q` of a motion with joint displacements `dq` (absolute, per unit
    /// of the motion parameter): collision, or how far in the parameter the configuration's
    /// clearance certifies the motion; bounds beyond `need` are not refined.
    ///
    /// Every pair first gets its cheap bound; then the pairs are refined exactly in the order
    /// of their cheap spans, until the next cheap span is no shorter than the shortest refined
    /// one (a pair whose cheap bound does not clear it is always refined, so every possible
    /// contact is tested exactly).
    fn probe(&self, q: &[f64; 6], dq: &[f64; 6], need: f64) -> Probe {
        let links = self.robot.link_poses_world(&self.pose_world_base, q);
        let mut placed: Vec<Placed> = self
            .movers
            .iter()
            .map(|m| {
                let pose = links[m.frame] * m.pose_frame_shape;
                let centre = links[m.frame].transform_point3(m.sphere_centre);
                let c = pose.transform_point3(m.box_centre);
                let half = pose.matrix3.abs() * m.box_half;
                let rate = (0..6).map(|i| dq[i] * m.radii[i]).sum::<f64>();
                Placed {
                    pose,
                    centre,
                    aabb: Aabb::new(c - half, c + half),
                    rate,
                    parry: None,
                }
            })
            .collect();
        // The parameter span a clearance `c` certifies at displacement `rate` per unit.
        let span = |c: f64, rate: f64| -> f64 {
            let c = c - CLEARANCE_MARGIN_M;
            if c <= 0.0 {
                0.0
            } else if rate <= 0.0 {
                f64::INFINITY
            } else {
                c / rate
            }
        };
        // (cheap span, cheap bound, rate, mover, obstacle or `None` with the link mover).
        let mut pairs: Vec<(f64, f64, f64, usize, Pair)> = Vec::new();
        for (mi, (m, p)) in self.movers.iter().zip(&placed).enumerate() {
            for (oi, o) in self.obstacles.iter().enumerate() {
                let lb = (sphere_box_distance(p.centre, o.aabb()) - m.sphere_radius)
                    .max(box_box_distance(&p.aabb, o.aabb()));
                let s = span(lb, p.rate);
                if s < need {
                    pairs.push((s, lb, p.rate, mi, Pair::Obstacle(oi)));
                }
            }
            if m.role != Role::Attached {
                continue;
            }
            // The gripper and held part against links 1..=SELF_CHECK_LINKS.
            for (li, (l, pl)) in self.movers.iter().zip(&placed).enumerate() {
                if l.role != Role::Link || l.frame > SELF_CHECK_LINKS {
                    continue;
                }
                let rate = p.rate + pl.rate;
                let lb = (p.centre.distance(pl.centre) - m.sphere_radius - l.sphere_radius)
                    .max(box_box_distance(&p.aabb, &pl.aabb));
                let s = span(lb, rate);
                if s < need {
                    pairs.push((s, lb, rate, mi, Pair::Link(li)));
                }
            }
        }
        pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = need;
        for &(cheap, lb, rate, mi, pair) in &pairs {
            if cheap >= best && cheap > 0.0 {
                break;
            }
            let m = &self.movers[mi];
            let pose = placed[mi].parry_pose();
            let c = match pair {
                Pair::Obstacle(oi) => {
                    let o = &self.obstacles[oi];
                    let points: Vec<DVec3> =
                        m.points.iter().map(|v| pose.transform_point(*v)).collect();
                    if o.overlaps(
                        m.shape.as_ref(),
                        &pose,
                        &placed[mi].aabb.loosened(1e-12),
                        &points,
                    ) {
                        return Probe::Collision;
                    }
                    self.exact_distance(
                        (&pose, m.shape.as_ref(), m.hull.as_ref()),
                        (
                            o.pose(),
                            o.shape().as_ref(),
                            self.obstacle_hulls.get(oi).and_then(Option::as_ref),
                        ),
                        best * rate,
                    )
                }
                Pair::Link(li) => {
                    let l = &self.movers[li];
                    let pl = placed[li].parry_pose();
                    let touches = intersection_test(&pose, m.shape.as_ref(), &pl, l.shape.as_ref())
                        .map_or(true, |r| r.intersecting);
                    let inside = l
                        .points
                        .first()
                        .is_some_and(|v| m.shape.contains_point(&pose, pl.transform_point(*v)));
                    if touches || inside {
                        return Probe::Collision;
                    }
                    self.exact_distance(
                        (&pose, m.shape.as_ref(), m.hull.as_ref()),
                        (&pl, l.shape.as_ref(), l.hull.as_ref()),
                        best * rate,
                    )
                }
            };
            let s = span(c.max(lb), rate);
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

/// The other member of a pair: an obstacle, or an arm link's mover (self-check).
#[derive(Clone, Copy)]
enum Pair {
    Obstacle(usize),
    Link(usize),
}

impl CollisionModel {
    /// A lower bound of the distance between two shapes that do not overlap (each: world
    /// pose, shape, convex hull when non-convex): the distance between the hulls when it
    /// is at least `enough` or 1 mm, else parry's exact distance (0 when parry cannot tell).
    #[allow(clippy::unused_self)]
    fn exact_distance(
        &self,
        (pa, sa, ha): (&Pose, &dyn Shape, Option<&SharedShape>),
        (pb, sb, hb): (&Pose, &dyn Shape, Option<&SharedShape>),
        enough: f64,
    ) -> f64 {
        if ha.is_some() || hb.is_some() {
            let hull_a = ha.map_or(sa, |h| h.as_ref());
            let hull_b = hb.map_or(sb, |h| h.as_ref());
            let c = distance(pa, hull_a, pb, hull_b).map_or(0.0, |r| r.distance);
            if c - CLEARANCE_MARGIN_M >= enough || c >= HULL_ENOUGH_M {
                return c;
            }
        }
        distance(pa, sa, pb, sb).map_or(0.0, |r| r.distance)
    }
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
    let gap = (a.mins - b.maxs).max(b.mins - a.maxs).max(DVec3::ZERO);
    gap.length()
}
