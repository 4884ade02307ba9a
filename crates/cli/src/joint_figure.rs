//! The joint-space figure: the plan's segments over the joint 1–2 region map of the transit's obstacles.

use handey_armspace::{JointRegions, JointResolution};
use handey_kinematics::Robot;
use handey_planner::{Planned, SegmentName};
use handey_render::{JointMap, Stroke};
use handey_scene::Scene;

use crate::error::CliError;
use crate::style::segment_colour;

/// Joint 1–2 cell size of the figure's region map (coarser than the planner's 2°: a figure).
pub(crate) const FIGURE_Q12_DEG: f64 = 5.0;
/// Joint-3 cell size of the figure's region map.
pub(crate) const FIGURE_Q3_DEG: f64 = 5.0;

/// The shading of the joint-space figure: per (joint 1, joint 2) cell the share of joint 3's
/// range whose boxes keep links 1–4 clear of the transit's obstacles. It needs only the scene
/// and the robot, so it can be computed while the plan is being made.
#[derive(Debug, Clone)]
pub struct JointShares {
    lower: [f64; 3],
    upper: [f64; 3],
    counts: [usize; 2],
    share: Vec<f64>,
}

impl JointShares {
    /// The shares over the scene's obstacles without the part (the transit's obstacles: the
    /// holding world) at the figure's resolution, every cell filled ([`JointRegions::fill_all`]).
    ///
    /// # Errors
    /// [`CliError::Figure`] when the obstacles or the region map cannot be built.
    pub fn new(scene: &Scene, robot: &Robot) -> Result<JointShares, CliError> {
        let holding = handey_world::World::new(scene, handey_world::Placement::Holding)
            .map_err(|e| figure_error(&e))?;
        let mut regions = figure_regions(scene, robot, &holding)?;
        regions.fill_all();
        let [n1, n2, _] = regions.cell_counts();
        let (lower, upper) = (regions.lower(), regions.upper());
        let range3 = upper[2] - lower[2];
        let mut share = vec![0.0; n1 * n2];
        for i2 in 0..n2 {
            for i1 in 0..n1 {
                let legal: f64 = regions
                    .cell_intervals(i1, i2)
                    .iter()
                    .map(|(a, b)| b - a)
                    .sum();
                if let Some(s) = share.get_mut(i1 + n1 * i2) {
                    *s = if range3 > 0.0 { legal / range3 } else { 0.0 };
                }
            }
        }
        Ok(JointShares {
            lower,
            upper,
            counts: [n1, n2],
            share,
        })
    }
}

/// Whether `plan` has the segments Figure 15 draws (so its shares are worth computing).
pub fn wants_figure(plan: Option<&Planned>) -> bool {
    plan.is_some_and(|p| !p.segments.is_empty())
}

/// Whether Figure 15 can be drawn for `robot`: its map is the joint 1–3 regions of the
/// wrist-circle construction, which needs a spherical wrist.
pub fn drawable_for(robot: &Robot) -> bool {
    robot.opw_parameters().is_some()
}

/// Figure 15 of `plan` for `robot` in one step (shares, then the drawing), `None` without
/// segments.
///
/// # Errors
/// As [`JointShares::new`] and [`joint_figure`].
pub fn joint_figure_of(
    scene: &Scene,
    robot: &Robot,
    plan: Option<&Planned>,
) -> Result<Option<String>, CliError> {
    if !wants_figure(plan) {
        return Ok(None);
    }
    joint_figure(scene, &JointShares::new(scene, robot)?, plan)
}

fn figure_error(e: &dyn std::fmt::Display) -> CliError {
    CliError::Figure {
        figure: "fig15-joint-space.svg",
        message: e.to_string(),
    }
}

/// The joint-space figure of `plan` (SVG text) over `shares`, or `None` without a plan with
/// segments (no robot, no complete motion, or no plan).
///
/// The map shades each (joint 1, joint 2) cell by the share of joint 3's range whose boxes
/// keep links 1–4 clear (0: no joint-3 value does); every segment's (q1, q2) projection is
/// drawn on it (dashed while the part is held), with markers at the start, the two grasps and
/// the final configuration.
///
/// # Errors
/// [`CliError::Figure`] when the figure cannot be drawn.
pub fn joint_figure(
    scene: &Scene,
    shares: &JointShares,
    plan: Option<&Planned>,
) -> Result<Option<String>, CliError> {
    let Some(plan) = plan.filter(|p| wants_figure(Some(p))) else {
        return Ok(None);
    };
    let fig_err = |e: &dyn std::fmt::Display| figure_error(e);
    let ([n1, n2], lower, upper) = (shares.counts, shares.lower, shares.upper);
    let share = &shares.share;
    let title = format!(
        "Figure 15: {} — joint-space path over the joint 1–2 region map",
        scene.name
    );
    let mut map = JointMap::new(&title, [lower[0], upper[0]], [lower[1], upper[1]], n1, n2)
        .map_err(|e| fig_err(&e))?;
    map.shades(
        |i1, i2| share.get(i1 + n1 * i2).copied().unwrap_or(0.0),
        "share of joint 3 keeping links 1–4 clear",
    );
    map.caption(
        "Region map of the transit's obstacles: the scene without the part (the part is held).",
    );
    map.caption(&format!(
        "Cells {FIGURE_Q12_DEG}° × {FIGURE_Q12_DEG}°, joint 3 in {FIGURE_Q3_DEG}° boxes; a box \
         counts when links 1–4 clear the obstacles over the whole box (conservative)."
    ));
    map.caption("Dashed: the part is held (the region map ignores the held part and the gripper).");
    for seg in &plan.segments {
        let points: Vec<[f64; 2]> = seg.configurations.iter().map(|q| [q[0], q[1]]).collect();
        if points.is_empty() {
            continue;
        }
        let stroke = if seg.holding_part {
            Stroke::Dashed
        } else {
            Stroke::Solid
        };
        let name = if seg.holding_part {
            format!("{} (holding the part)", seg.name)
        } else {
            seg.name.to_string()
        };
        map.path_with(&name, &points, segment_colour(seg.name), stroke)
            .map_err(|e| fig_err(&e))?;
    }
    let q12 = |q: &[f64; 6]| [q[0], q[1]];
    let find = |name: SegmentName| plan.segments.iter().find(|s| s.name == name);
    let markers = [
        (
            "start",
            plan.segments.first().and_then(|s| s.configurations.first()),
            "#111111",
        ),
        (
            "grasp (pickup)",
            find(SegmentName::Approach).and_then(|s| s.configurations.last()),
            "#e6a000",
        ),
        (
            "grasp (putdown)",
            find(SegmentName::Departure).and_then(|s| s.configurations.first()),
            "#0090e0",
        ),
        (
            "final",
            plan.segments.last().and_then(|s| s.configurations.last()),
            "#20b020",
        ),
    ];
    for (label, q, colour) in markers {
        if let Some(q) = q {
            map.marker(label, q12(q), colour).map_err(|e| fig_err(&e))?;
        }
    }
    Ok(Some(map.to_svg()))
}

/// The region map the figure shades, at the figure's resolution.
pub(crate) fn figure_regions(
    scene: &Scene,
    robot: &Robot,
    world: &handey_world::World,
) -> Result<JointRegions, CliError> {
    JointRegions::new(
        robot,
        &scene.robot.base.to_affine(),
        world,
        JointResolution {
            q12: FIGURE_Q12_DEG.to_radians(),
            q3: FIGURE_Q3_DEG.to_radians(),
        },
    )
    .map_err(|e| CliError::Figure {
        figure: "fig15-joint-space.svg",
        message: e.to_string(),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use handey_gross::{Body, CollisionModel};

    fn fig6() -> (Scene, Robot) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        );
        let scene = Scene::load(std::path::Path::new(path)).unwrap();
        let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
        (scene, robot)
    }

    /// A small deterministic generator (SplitMix64), so the samples are the same every run.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.next()
        }
    }

    /// The shading does not lie: configurations drawn as legal (a random point of a random
    /// cell, joint 3 in one of its legal intervals, any joint 4) have links 1–4 clear of the
    /// scene's obstacles by the gross planner's exact collision model (arm only, no gripper),
    /// and the crate's own exact reference agrees.
    #[test]
    fn legal_cells_are_collision_free_by_an_exact_check() {
        let (scene, robot) = fig6();
        let holding = handey_world::World::new(&scene, handey_world::Placement::Holding).unwrap();
        let mut regions = figure_regions(&scene, &robot, &holding).unwrap();
        regions.fill_all();
        let model = CollisionModel::new(&robot, scene.robot.base.to_affine(), &holding).unwrap();
        let [n1, n2, _] = regions.cell_counts();
        let (lo, size) = (regions.lower(), regions.cell_size());
        let limits = robot.joint_limits();
        let mut rng = Rng(15);
        let (mut checked, mut blocked_cells) = (0, 0);
        for _ in 0..400 {
            let i1 = ((rng.next() * n1 as f64) as usize).min(n1 - 1);
            let i2 = ((rng.next() * n2 as f64) as usize).min(n2 - 1);
            let intervals = regions.cell_intervals(i1, i2).to_vec();
            if intervals.is_empty() {
                blocked_cells += 1;
                continue;
            }
            let (a, b) = intervals
                [((rng.next() * intervals.len() as f64) as usize).min(intervals.len() - 1)];
            let q1 = lo[0] + (i1 as f64 + rng.next()) * size[0];
            let q2 = lo[1] + (i2 as f64 + rng.next()) * size[1];
            let q3 = rng.range(a, b);
            let q4 = rng.range(limits.lower[3], limits.upper[3]);
            let q = [q1, q2, q3, q4, 0.0, 0.0];
            if let Some(c) = model.collision(&q) {
                assert!(
                    matches!(c.body, Body::Link { index, .. } if index > 4),
                    "q = {q:?} is drawn legal (cell {i1},{i2}, joint 3 in [{a}, {b}]) but {} touches {}",
                    c.body,
                    c.obstacle
                );
            }
            assert!(regions.is_free_exact([q1, q2, q3]), "{q:?}");
            checked += 1;
        }
        // The samples cover both kinds of cells, so the test has teeth.
        assert!(
            checked > 100 && blocked_cells > 0,
            "{checked} {blocked_cells}"
        );
    }
}
