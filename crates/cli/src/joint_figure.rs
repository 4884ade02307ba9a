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
/// Joint-3 cell size of the figure's region map (coarser than the joint 1-2 cells: the map
/// shows only the share of joint 3's range, and each box is conservative).
pub(crate) const FIGURE_Q3_DEG: f64 = 10.0;

/// Joints 1 and 2 shown either side of the plan's own range, degrees: the figure's window.
pub(crate) const FIGURE_MARGIN_DEG: f64 = 10.0;

/// The shading of the joint-space figure: per (joint 1, joint 2) cell of the figure's window
/// (the plan's joint 1–2 range and [`FIGURE_MARGIN_DEG`] either side, within the joint
/// limits) the share of joint 3's range whose boxes keep links 1–4 clear of the transit's
/// obstacles.
#[derive(Debug, Clone)]
pub struct JointShares {
    /// The window: lower and upper bounds of joints 1 and 2, radians (on the grid's cells).
    lower: [f64; 2],
    upper: [f64; 2],
    /// The joint limits of joints 1 and 2 (the whole grid), radians.
    limits: [[f64; 2]; 2],
    counts: [usize; 2],
    share: Vec<f64>,
}

impl JointShares {
    /// The shares over the scene's obstacles without the part (the transit's obstacles: the
    /// holding world) at the figure's resolution, on the cells of the window around `plan`'s
    /// configurations, filled by block proofs ([`fill_window`]). `None` without segments.
    ///
    /// # Errors
    /// [`CliError::Figure`] when the obstacles or the region map cannot be built.
    pub fn new(
        scene: &Scene,
        robot: &Robot,
        plan: &Planned,
    ) -> Result<Option<JointShares>, CliError> {
        let holding = handey_world::World::new(scene, handey_world::Placement::Holding)
            .map_err(|e| figure_error(&e))?;
        let mut regions = figure_regions(scene, robot, &holding)?;
        let Some(window) = plan_window(&regions, plan) else {
            return Ok(None);
        };
        let legal = fill_window(&mut regions, window);
        let n = regions.cell_counts();
        let (lower, upper, size) = (regions.lower(), regions.upper(), regions.cell_size());
        let range3 = upper[2] - lower[2];
        let [(a1, b1), (a2, b2)] = window;
        let counts = [b1 - a1, b2 - a2];
        // A cell edge in joint angle: the upper limit for the last (as the intervals of
        // `JointRegions::cell_intervals` end there).
        let edge = |k: usize, i: usize| {
            if i >= n[k] {
                upper[k]
            } else {
                lower[k] + i as f64 * size[k]
            }
        };
        let mut share = vec![0.0; counts[0] * counts[1]];
        for i2 in 0..counts[1] {
            for i1 in 0..counts[0] {
                let legal_length: f64 = (0..n[2])
                    .filter(|&s| legal[i1 + counts[0] * (i2 + counts[1] * s)])
                    .map(|s| edge(2, s + 1) - edge(2, s))
                    .sum();
                share[i1 + counts[0] * i2] = if range3 > 0.0 {
                    legal_length / range3
                } else {
                    0.0
                };
            }
        }
        Ok(Some(JointShares {
            lower: [edge(0, a1), edge(1, a2)],
            upper: [edge(0, b1), edge(1, b2)],
            limits: [[lower[0], upper[0]], [lower[1], upper[1]]],
            counts,
            share,
        }))
    }
}

/// The (joint 1, joint 2) cells of the figure's window, half-open per joint: those holding
/// `plan`'s configurations and [`FIGURE_MARGIN_DEG`] either side, within the grid. `None`
/// without configurations.
fn plan_window(regions: &JointRegions, plan: &Planned) -> Option<[(usize, usize); 2]> {
    let mut range = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
    for q in plan.segments.iter().flat_map(|s| &s.configurations) {
        for (k, r) in range.iter_mut().enumerate() {
            r[0] = r[0].min(q[k]);
            r[1] = r[1].max(q[k]);
        }
    }
    if !range.iter().all(|[lo, hi]| lo <= hi) {
        return None;
    }
    let (lower, upper, size) = (regions.lower(), regions.upper(), regions.cell_size());
    let n = regions.cell_counts();
    let margin = FIGURE_MARGIN_DEG.to_radians();
    let cells = |k: usize| {
        let lo = (range[k][0] - margin).clamp(lower[k], upper[k]);
        let hi = (range[k][1] + margin).clamp(lower[k], upper[k]);
        let a = (((lo - lower[k]) / size[k]).floor() as usize).min(n[k] - 1);
        let b = (((hi - lower[k]) / size[k]).ceil() as usize).clamp(a + 1, n[k]);
        (a, b)
    };
    Some([cells(0), cells(1)])
}

/// Which joint boxes of the window are legal, indexed `i1 + w1·(i2 + w2·s)` relative to the
/// window (`w1`, `w2` its widths in cells; `s` the joint-3 cell): blocks of boxes proved
/// collision-free at once by [`JointRegions::box_free`] (links 1–2 clear over every grid
/// cell the block meets, links 3–4 at its centre clear by the margin of its half-widths),
/// halved along their longest side otherwise, down to single boxes tested by
/// [`JointRegions::is_legal`] (as [`JointRegions::fill_all`] does over the whole grid). Every
/// box marked legal is collision-free: conservative.
pub(crate) fn fill_window(regions: &mut JointRegions, window: [(usize, usize); 2]) -> Vec<bool> {
    let n = regions.cell_counts();
    let (lower, upper, size) = (regions.lower(), regions.upper(), regions.cell_size());
    let [(a1, b1), (a2, b2)] = window;
    let (w1, w2) = (b1 - a1, b2 - a2);
    let mut legal = vec![false; w1 * w2 * n[2]];
    // A cell edge in joint angle: the upper limit for the last.
    let edge = |k: usize, i: usize| {
        if i >= n[k] {
            upper[k]
        } else {
            lower[k] + i as f64 * size[k]
        }
    };
    let centre = |k: usize, i: usize| lower[k] + (i as f64 + 0.5) * size[k];
    let mut stack = vec![([a1, a2, 0usize], [b1, b2, n[2]])];
    while let Some((lo, hi)) = stack.pop() {
        let count: [usize; 3] = std::array::from_fn(|k| hi[k] - lo[k]);
        if count.contains(&0) {
            continue;
        }
        let proved = if count == [1, 1, 1] {
            regions.is_legal(centre(0, lo[0]), centre(1, lo[1]), centre(2, lo[2]))
        } else {
            let block_lo: [f64; 3] = std::array::from_fn(|k| edge(k, lo[k]));
            let block_hi: [f64; 3] = std::array::from_fn(|k| edge(k, hi[k]));
            regions.box_free(block_lo, block_hi)
        };
        if proved {
            for s in lo[2]..hi[2] {
                for i2 in lo[1]..hi[1] {
                    for i1 in lo[0]..hi[0] {
                        if let Some(b) = legal.get_mut((i1 - a1) + w1 * ((i2 - a2) + w2 * s)) {
                            *b = true;
                        }
                    }
                }
            }
            continue;
        }
        if count == [1, 1, 1] {
            continue;
        }
        // Halve the longest side (in joint angle), as the arm space's own fill does.
        let [a, b] = handey_armspace::halve_box(lo, hi, size);
        stack.push(b);
        stack.push(a);
    }
    legal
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
    let Some(plan) = plan.filter(|p| wants_figure(Some(p))) else {
        return Ok(None);
    };
    match JointShares::new(scene, robot, plan)? {
        Some(shares) => joint_figure(scene, &shares, Some(plan)),
        None => Ok(None),
    }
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
    let ([n1, n2], lower, upper, limits) =
        (shares.counts, shares.lower, shares.upper, shares.limits);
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
    map.caption(&format!(
        "Joints 1 and 2 shown over the plan's range and {FIGURE_MARGIN_DEG}° either side \
         (joint limits: joint 1 {:.0}° to {:.0}°, joint 2 {:.0}° to {:.0}°); the map is \
         computed only there.",
        limits[0][0].to_degrees(),
        limits[0][1].to_degrees(),
        limits[1][0].to_degrees(),
        limits[1][1].to_degrees()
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

    /// The window's fill loses no legal box and adds no colliding one: every box its own test
    /// proves legal is marked legal, and a random configuration of every box marked legal
    /// (any joint 4) has links 1–4 clear by the gross planner's exact collision model.
    #[test]
    fn the_window_fill_keeps_every_legal_box_and_is_collision_free() {
        let (scene, robot) = fig6();
        let holding = handey_world::World::new(&scene, handey_world::Placement::Holding).unwrap();
        let mut regions = figure_regions(&scene, &robot, &holding).unwrap();
        let n = regions.cell_counts();
        let window = [(n[0] / 2 - 6, n[0] / 2 + 6), (0, n[1])];
        let (w1, w2) = (window[0].1 - window[0].0, window[1].1 - window[1].0);
        let legal = fill_window(&mut regions, window);
        assert_eq!(legal.len(), w1 * w2 * n[2]);
        let mut single = figure_regions(&scene, &robot, &holding).unwrap();
        let model = CollisionModel::new(&robot, scene.robot.base.to_affine(), &holding).unwrap();
        let (lo, size) = (single.lower(), single.cell_size());
        let limits = robot.joint_limits();
        let mut rng = Rng(20);
        let mut marked = 0;
        for s in 0..n[2] {
            for i2 in 0..w2 {
                for i1 in 0..w1 {
                    let (c1, c2) = single.cell_centre(window[0].0 + i1, window[1].0 + i2);
                    let c3 = lo[2] + (s as f64 + 0.5) * size[2];
                    let is_marked = legal[i1 + w1 * (i2 + w2 * s)];
                    if single.is_legal(c1, c2, c3) {
                        assert!(is_marked, "box ({i1}, {i2}, {s}) of the window lost");
                    }
                    if !is_marked {
                        continue;
                    }
                    marked += 1;
                    let q = [
                        c1 + (rng.next() - 0.5) * size[0],
                        c2 + (rng.next() - 0.5) * size[1],
                        c3 + (rng.next() - 0.5) * size[2],
                        rng.range(limits.lower[3], limits.upper[3]),
                        0.0,
                        0.0,
                    ];
                    if let Some(c) = model.collision(&q) {
                        assert!(
                            matches!(c.body, Body::Link { index, .. } if index > 4),
                            "q = {q:?} is marked legal but {} touches {}",
                            c.body,
                            c.obstacle
                        );
                    }
                }
            }
        }
        // Both kinds of boxes are in the window, so the test has teeth.
        assert!(marked > 100 && marked < w1 * w2 * n[2], "{marked}");
    }
}
