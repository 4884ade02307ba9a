//! RRT-Connect in joint space (Kuffner & LaValle 2000) with seeded sampling, then random
//! shortcutting with the same seed.

use crate::error::{Endpoint, GrossError, Result};
use crate::model::{CollisionModel, Resolution, lerp};
use crate::path::{JointPath, joint_distance};
use crate::rng::SplitMix64;

/// Settings of [`plan`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerSettings {
    /// Seed of the sampler and the shortcutter: same seed and inputs → same path.
    pub seed: u64,
    /// Largest number of RRT-Connect iterations (one sample each) before [`GrossError::NoPath`].
    pub max_iterations: usize,
    /// Largest extension of a tree towards a sample, Euclidean joint distance (radians).
    pub step: f64,
    /// Random shortcut attempts after a path is found (0: none).
    pub shortcut_attempts: usize,
    /// Resolution of every motion check ([`MotionCheck::Sampled`]; the certified check needs
    /// none).
    pub resolution: Resolution,
    /// How every straight motion of the planner is checked.
    pub check: MotionCheck,
}

/// How the planner checks a straight joint-space motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MotionCheck {
    /// [`CollisionModel::motion_certified`]: free at every configuration of the motion, by
    /// conservative advancement with clearance bounds (the default).
    #[default]
    Certified,
    /// [`CollisionModel::motion_free`]: free at the configurations sampled at
    /// [`PlannerSettings::resolution`] (the dense check, kept as the baseline).
    Sampled,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            seed: 0x4a4f_4e45_535f_4c50,
            max_iterations: 4000,
            step: 0.3,
            shortcut_attempts: 150,
            resolution: Resolution::default(),
            check: MotionCheck::default(),
        }
    }
}

impl PlannerSettings {
    /// Whether the straight motion `qa → qb` passes this planner's check.
    fn free(&self, model: &CollisionModel, qa: &[f64; 6], qb: &[f64; 6]) -> bool {
        match self.check {
            MotionCheck::Certified => model.motion_certified(qa, qb),
            MotionCheck::Sampled => model.motion_free(qa, qb, &self.resolution),
        }
    }

    fn validate(&self) -> Result<()> {
        self.resolution.validate()?;
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(GrossError::InvalidSettings {
                field: "step",
                value: self.step,
                problem: "must be a finite positive joint distance (radians)",
            });
        }
        Ok(())
    }
}

/// A tree of collision-free configurations; `parent[0]` is the root's own index.
struct Tree {
    nodes: Vec<[f64; 6]>,
    parent: Vec<usize>,
}

enum Extend {
    Trapped,
    Advanced,
    Reached,
}

impl Tree {
    fn new(root: [f64; 6]) -> Self {
        Self {
            nodes: vec![root],
            parent: vec![0],
        }
    }

    /// Index of the node nearest `q` (lowest index on ties).
    fn nearest(&self, q: &[f64; 6]) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, n) in self.nodes.iter().enumerate() {
            let d: f64 = (0..6).map(|k| (n[k] - q[k]).powi(2)).sum();
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    /// One step from the nearest node towards `target`; a new node is the last one.
    fn extend(
        &mut self,
        model: &CollisionModel,
        target: &[f64; 6],
        settings: &PlannerSettings,
    ) -> Extend {
        let near = self.nearest(target);
        let Some(q_near) = self.nodes.get(near).copied() else {
            return Extend::Trapped;
        };
        let d = joint_distance(&q_near, target);
        let (q_new, reached) = if d <= settings.step {
            (*target, true)
        } else {
            (lerp(&q_near, target, settings.step / d), false)
        };
        if !settings.free(model, &q_near, &q_new) {
            return Extend::Trapped;
        }
        self.nodes.push(q_new);
        self.parent.push(near);
        if reached {
            Extend::Reached
        } else {
            Extend::Advanced
        }
    }

    /// Extends towards `target` until it is reached or the tree is trapped.
    fn connect(
        &mut self,
        model: &CollisionModel,
        target: &[f64; 6],
        settings: &PlannerSettings,
    ) -> Extend {
        loop {
            match self.extend(model, target, settings) {
                Extend::Advanced => {}
                other => return other,
            }
        }
    }

    /// The configurations from the root to node `i`.
    fn branch(&self, mut i: usize) -> Vec<[f64; 6]> {
        let mut out = Vec::new();
        while let (Some(q), Some(&p)) = (self.nodes.get(i), self.parent.get(i)) {
            out.push(*q);
            if p == i {
                break;
            }
            i = p;
        }
        out.reverse();
        out
    }
}

/// Plans a collision-free joint-space path from `start` to `goal`: RRT-Connect with
/// uniform seeded samples within the joint limits (a direct motion is tried first), then
/// `shortcut_attempts` random shortcuts. Every segment of the returned path passes
/// `settings.check`: with [`MotionCheck::Certified`] it is free at every configuration (and
/// so a shortcut's pieces along the old path need no check of their own), with
/// [`MotionCheck::Sampled`] it passes [`CollisionModel::motion_free`] at
/// `settings.resolution`.
///
/// # Errors
/// [`GrossError::NonFinite`], [`GrossError::OutsideLimits`] or [`GrossError::InCollision`]
/// naming the start or the goal; [`GrossError::InvalidSettings`]; [`GrossError::NoPath`] when
/// `max_iterations` pass without a connection.
pub fn plan(
    model: &CollisionModel,
    start: &[f64; 6],
    goal: &[f64; 6],
    settings: &PlannerSettings,
) -> Result<JointPath> {
    settings.validate()?;
    model.check_endpoint(Endpoint::Start, start)?;
    model.check_endpoint(Endpoint::Goal, goal)?;
    if settings.free(model, start, goal) {
        return JointPath::new(vec![*start, *goal]);
    }
    let mut rng = SplitMix64::new(settings.seed);
    let limits = *model.robot().joint_limits();
    let mut trees = [Tree::new(*start), Tree::new(*goal)];
    // `a` is the tree extended towards the sample this iteration; the trees swap roles.
    let mut a = 0usize;
    for _ in 0..settings.max_iterations {
        let sample: [f64; 6] =
            std::array::from_fn(|i| rng.uniform(limits.lower[i], limits.upper[i]));
        let b = 1 - a;
        let [t0, t1] = &mut trees;
        let (ta, tb) = if a == 0 { (t0, t1) } else { (t1, t0) };
        if !matches!(ta.extend(model, &sample, settings), Extend::Trapped) {
            let Some(q_new) = ta.nodes.last().copied() else {
                continue;
            };
            if matches!(tb.connect(model, &q_new, settings), Extend::Reached) {
                let (ia, ib) = (ta.nodes.len() - 1, tb.nodes.len() - 1);
                let (from_start, from_goal) = if a == 0 {
                    (ta.branch(ia), tb.branch(ib))
                } else {
                    (tb.branch(ib), ta.branch(ia))
                };
                let mut waypoints = from_start;
                // The connection node appears at the end of both branches.
                waypoints.extend(from_goal.into_iter().rev().skip(1));
                let waypoints = shortcut(model, waypoints, settings, &mut rng);
                return JointPath::new(waypoints);
            }
        }
        a = b;
    }
    Err(GrossError::NoPath {
        iterations: settings.max_iterations,
        start_nodes: trees[0].nodes.len(),
        goal_nodes: trees[1].nodes.len(),
        seed: settings.seed,
    })
}

/// Random shortcutting: two random points on the path (by arc length) are joined directly when
/// the three resulting segments are free; consecutive duplicates are dropped. Then a greedy
/// pass removes every waypoint whose neighbours are joined by a free motion.
fn shortcut(
    model: &CollisionModel,
    mut path: Vec<[f64; 6]>,
    settings: &PlannerSettings,
    rng: &mut SplitMix64,
) -> Vec<[f64; 6]> {
    // A certified segment is free at every configuration, so are its pieces: only the new
    // shortcut needs a check (sampled checks see other configurations on the pieces).
    let pieces_free = settings.check == MotionCheck::Certified;
    for _ in 0..settings.shortcut_attempts {
        if path.len() < 3 {
            break;
        }
        let cumulative: Vec<f64> = std::iter::once(0.0)
            .chain(path.windows(2).scan(0.0, |acc, w| {
                if let [p, q] = w {
                    *acc += joint_distance(p, q);
                }
                Some(*acc)
            }))
            .collect();
        let total = cumulative.last().copied().unwrap_or(0.0);
        let (mut u, mut v) = (rng.uniform(0.0, total), rng.uniform(0.0, total));
        if u > v {
            std::mem::swap(&mut u, &mut v);
        }
        let (Some((i, qa)), Some((j, qb))) =
            (locate(&path, &cumulative, u), locate(&path, &cumulative, v))
        else {
            continue;
        };
        if i >= j {
            continue;
        }
        let (Some(pi), Some(pj1)) = (path.get(i).copied(), path.get(j + 1).copied()) else {
            continue;
        };
        if settings.free(model, &qa, &qb)
            && (pieces_free || (settings.free(model, &pi, &qa) && settings.free(model, &qb, &pj1)))
        {
            let mut next = Vec::with_capacity(path.len());
            next.extend_from_slice(path.get(..=i).unwrap_or(&[]));
            next.push(qa);
            next.push(qb);
            next.extend_from_slice(path.get(j + 1..).unwrap_or(&[]));
            next.dedup();
            path = next;
        }
    }
    // Drop waypoints whose neighbours see each other directly (shortcuts add two each).
    let mut i = 0;
    while let (Some(a), Some(c)) = (path.get(i).copied(), path.get(i + 2).copied()) {
        if settings.free(model, &a, &c) {
            path.remove(i + 1);
        } else {
            i += 1;
        }
    }
    path
}

/// The segment index `k` containing arc length `t` and the configuration there.
fn locate(path: &[[f64; 6]], cumulative: &[f64], t: f64) -> Option<(usize, [f64; 6])> {
    for k in 0..path.len().saturating_sub(1) {
        let (c0, c1) = (*cumulative.get(k)?, *cumulative.get(k + 1)?);
        if t <= c1 {
            let f = if c1 > c0 { (t - c0) / (c1 - c0) } else { 0.0 };
            return Some((k, lerp(path.get(k)?, path.get(k + 1)?, f)));
        }
    }
    None
}
