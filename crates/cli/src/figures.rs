//! The figures of a plan, drawn from the planner's real intermediate data (paper Figures 9-14).
//!
//! Every panel has axes in the pair's grasp frame (metres: `x` along `u`, `y` along `v`), the
//! world's up direction at the phase it shows (one arrow per phase on panels about both), a
//! legend entry for every colour drawn (white: free), and, where a grasp is shown, the
//! gripper's outline (fingers, body, flange; the footprint in the grasp plane) at the grasp,
//! the approach point and the departure point.

use glam::{DAffine3, DVec3};
use handey_planner::{Config, PairDetail, PlanOutcome, Planner, SegmentName, slice_of};
use handey_render::{Fill, Panel, Sheet, Stroke};
use handey_scanline::{Polygon, Region};
use handey_scene::{GripperPart, Scene};

use crate::style::{ARM, FACE, GRASP, OBSTACLE, segment_colour};

const APPROACH: SegmentName = SegmentName::Approach;
const DEPART: SegmentName = SegmentName::Departure;
/// The gripper's outline.
pub(crate) const GRIPPER: &str = "#e08a00";
/// The gripper-free cells' boundary on the constraint panels.
const GRIPPER_FREE: &str = "#1f6fc0";

/// Axis labels of every grasp-plane panel.
pub(crate) const X_LABEL: &str = "x (m, grasp frame u)";
/// See [`X_LABEL`].
pub(crate) const Y_LABEL: &str = "y (m, grasp frame v)";

fn face_outline(d: &PairDetail) -> Polygon {
    Polygon::new(vec![d.pair.polygon_a.iter().map(|p| [p.x, p.y]).collect()])
}

fn faces(panel: &mut Panel, d: &PairDetail) {
    panel.outline("grasp face", &face_outline(d), FACE);
}

/// A phase a panel shows (its world-up arrow): pickup, putdown, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Phases {
    Pickup,
    Putdown,
    Both,
}

/// The world's up direction (+z) in the grasp frame of `d` with the part at `pose_world_part`:
/// its in-plane components `(u, v)`.
fn up_in_plane(d: &PairDetail, pose_world_part: &DAffine3) -> [f64; 2] {
    let r = (*pose_world_part * d.pair.frame.pose_object_grasp).matrix3;
    let up = r.transpose() * DVec3::Z;
    [up.x, up.y]
}

/// A panel over the pair's window with axes, the white background named "free" and the up
/// arrow(s) of `phases`.
pub(crate) fn panel(
    title: impl Into<String>,
    scene: &Scene,
    d: &PairDetail,
    phases: Phases,
) -> Panel {
    let mut p = Panel::new(title, d.projection.frame);
    p.axes(X_LABEL, Y_LABEL).background("free");
    let pickup = up_in_plane(d, &scene.part.pickup.to_affine());
    let putdown = up_in_plane(d, &scene.part.putdown.to_affine());
    match phases {
        Phases::Pickup => {
            p.up_arrow_labelled(pickup, "world up");
        }
        Phases::Putdown => {
            p.up_arrow_labelled(putdown, "world up");
        }
        Phases::Both => {
            p.up_arrow_labelled(pickup, "up at pickup")
                .up_arrow_labelled(putdown, "up at putdown");
        }
    }
    p
}

/// The gripper's footprint in the grasp plane at θ = 0 (reference point at the origin): the
/// fingers' ring first (centred on the reference point), then the body's and the flange's.
pub(crate) fn gripper_footprint(scene: &Scene) -> Polygon {
    let ring = |part| {
        handey_projection::part_polygon(&scene.gripper, part)
            .rings
            .into_iter()
            .next()
            .unwrap_or_default()
    };
    Polygon::new(vec![
        ring(GripperPart::FingerPos),
        ring(GripperPart::Body),
        ring(GripperPart::Flange),
    ])
}

/// Draws the gripper's outline (fingers, body, flange) at `c`, solid at the grasp, dashed
/// elsewhere.
pub(crate) fn gripper_at(panel: &mut Panel, scene: &Scene, label: &str, c: &Config, solid: bool) {
    let stroke = if solid { Stroke::Solid } else { Stroke::Dashed };
    panel.outline_at(
        label,
        &gripper_footprint(scene),
        [c.x, c.y, c.theta],
        GRIPPER,
        stroke,
    );
}

/// One of the grasp-plane figures [`figures`] draws (each can be drawn on its own, e.g. on
/// its own thread, by [`figures_of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Figure {
    /// Figure 9: obstacles per gripper part.
    Projections,
    /// Figure 10: candidate points.
    Candidates,
    /// Figure 11: the C-space slices built.
    Slices,
    /// Figure 12: grasp, approach and departure points at the grasp's θ.
    Grasp,
    /// Figure 14: gripper and arm constraints.
    Constraints,
    /// `plan.svg`: the plan over the part's face.
    Plan,
}

impl Figure {
    /// Every figure, in the order [`figures`] returns them.
    pub const ALL: [Figure; 6] = [
        Figure::Projections,
        Figure::Candidates,
        Figure::Slices,
        Figure::Grasp,
        Figure::Constraints,
        Figure::Plan,
    ];

    /// The file the figure is written to.
    pub fn file_name(self) -> &'static str {
        match self {
            Figure::Projections => "fig09-projections.svg",
            Figure::Candidates => "fig10-candidates.svg",
            Figure::Slices => "fig11-cspace-slices.svg",
            Figure::Grasp => "fig12-grasp-approach-departure.svg",
            Figure::Constraints => "fig14-arm-constraints.svg",
            Figure::Plan => "plan.svg",
        }
    }

    /// The short name of the figure in the wall-time breakdown.
    pub fn short_name(self) -> &'static str {
        match self {
            Figure::Projections => "fig09",
            Figure::Candidates => "fig10",
            Figure::Slices => "fig11",
            Figure::Grasp => "fig12",
            Figure::Constraints => "fig14",
            Figure::Plan => "plan.svg",
        }
    }
}

/// Every figure, as (file name, SVG text). Empty when no pair was tried.
///
/// The θ slices are those of the pair's recorded search (the scene's resolution, or the
/// refinement it was last searched at).
/// `constraints[phase]`: the kinematic and arm constraints of the chosen grasp's slice and
/// branch over the whole window (`constraints_everywhere`), drawn on Figure 14 beside those
/// the planner evaluated (inside the gripper-free cells) when given.
pub fn figures(
    scene: &Scene,
    outcome: &PlanOutcome,
    constraints: &[Option<Region>; 2],
) -> Vec<(String, String)> {
    figures_of(scene, outcome, constraints, &Figure::ALL)
}

/// The figures of `which` that [`figures`] draws, in its order.
pub fn figures_of(
    scene: &Scene,
    outcome: &PlanOutcome,
    constraints: &[Option<Region>; 2],
    which: &[Figure],
) -> Vec<(String, String)> {
    let want = |f: Figure| which.contains(&f);
    let Some(d) = outcome.pairs.last() else {
        return Vec::new();
    };
    let num_slices = d.resolution.theta_slices as usize;
    let frame = d.projection.frame;
    let pair = format!("faces {}-{}", d.pair.face_a, d.pair.face_b);
    let mut out = Vec::new();

    // Figure 9: obstacles per gripper part at pickup and putdown.
    if want(Figure::Projections) {
        let mut s9 = Sheet::new(
            format!("Figure 9 — projected obstacles per gripper part ({pair})"),
            4,
        );
        for (phase, ph, obs) in [
            ("pickup", Phases::Pickup, &d.projection.pickup),
            ("putdown", Phases::Putdown, &d.projection.putdown),
        ] {
            for part in GripperPart::ALL {
                let mut p = panel(format!("{phase}: {}", part.name()), scene, d, ph);
                p.region("obstacles", obs.part(part), Fill::ScanLines(OBSTACLE));
                faces(&mut p, d);
                s9.push(p);
            }
        }
        out.push((Figure::Projections.file_name().to_string(), s9.to_svg()));
    }

    // Figure 10: candidate grasp and approach/departure points.
    if want(Figure::Candidates) {
        let mut s10 = Sheet::new(format!("Figure 10 — candidate points ({pair})"), 3);
        let mut p = panel("(a) candidate grasp points", scene, d, Phases::Both);
        p.region(
            "not a grasp point",
            &d.projection.grasp_candidates.complement(),
            Fill::ScanLines("#888888"),
        );
        faces(&mut p, d);
        s10.push(p);
        for (title, ph, r) in [
            (
                "(b) candidate approach points (pickup)",
                Phases::Pickup,
                &d.projection.approach_candidates,
            ),
            (
                "(b') candidate departure points (putdown)",
                Phases::Putdown,
                &d.projection.departure_candidates,
            ),
        ] {
            let mut p = panel(title, scene, d, ph);
            p.region(
                "not a candidate",
                &r.complement(),
                Fill::ScanLines("#888888"),
            );
            faces(&mut p, d);
            s10.push(p);
        }
        out.push((Figure::Candidates.file_name().to_string(), s10.to_svg()));
    }

    // Figure 11: the C-space slices that were built (gripper constraints), pickup then putdown.
    if want(Figure::Slices) {
        let mut s11 = Sheet::new(
            format!("Figure 11 — C-space slices built on demand ({pair})"),
            4,
        );
        for (phase, ph, blocked) in [
            ("pickup", Phases::Pickup, &d.blocked[0]),
            ("putdown", Phases::Putdown, &d.blocked[1]),
        ] {
            for (k, r) in blocked.iter().take(8) {
                let (t0, t1) = handey_planner::slice_range(*k, num_slices);
                let mut p = panel(
                    format!("{phase}, slice {k}: θ ∈ [{t0:.2}, {t1:.2}]"),
                    scene,
                    d,
                    ph,
                );
                p.region("C-space obstacle", r, Fill::ScanLines(OBSTACLE));
                faces(&mut p, d);
                s11.push(p);
            }
        }
        out.push((Figure::Slices.file_name().to_string(), s11.to_svg()));
    }

    if let Some(c) = &d.candidate {
        let k = slice_of(c.grasp.theta, num_slices);
        let free_of = |phase: usize, b: usize| {
            d.free[phase]
                .iter()
                .find(|(kk, bb, _)| *kk == k && *bb == b)
                .map(|(_, _, r)| r.clone())
        };
        let empty = Region::empty(frame.width, frame.height);
        let free_p = free_of(0, c.branch_pickup).unwrap_or_else(|| empty.clone());
        let free_d = free_of(1, c.branch_putdown).unwrap_or_else(|| empty.clone());
        // Figure 12: grasp set at both ends, viable approach and departure points at the grasp's θ.
        if want(Figure::Grasp) {
            let mut s12 = Sheet::new(
                format!("Figure 12 — at θ = {:.3} rad (slice {k})", c.grasp.theta),
                3,
            );
            let grasp_both = d
                .projection
                .grasp_candidates
                .intersection(&free_p)
                .intersection(&free_d);
            let mut p = panel(
                "(a) grasp at both pickup and putdown",
                scene,
                d,
                Phases::Both,
            );
            p.region(
                "unreachable",
                &free_p.intersection(&free_d).complement(),
                Fill::ScanLines(OBSTACLE),
            )
            .region("grasp points", &grasp_both, Fill::Solid(GRASP))
            .marker("chosen grasp", [c.grasp.x, c.grasp.y], FACE);
            faces(&mut p, d);
            gripper_at(&mut p, scene, "gripper at the grasp", &c.grasp, true);
            s12.push(p);
            let mut p = panel(
                "(b) viable approach points (pickup)",
                scene,
                d,
                Phases::Pickup,
            );
            p.region(
                "unreachable",
                &free_p.complement(),
                Fill::ScanLines(OBSTACLE),
            )
            .region(
                "approach points",
                &d.projection.approach_candidates.intersection(&free_p),
                Fill::Solid(segment_colour(APPROACH)),
            )
            .path("approach path", &xy(&c.approach), segment_colour(APPROACH));
            faces(&mut p, d);
            grippers_along(&mut p, scene, c, true);
            s12.push(p);
            let mut p = panel(
                "(c) viable departure points (putdown)",
                scene,
                d,
                Phases::Putdown,
            );
            p.region(
                "unreachable",
                &free_d.complement(),
                Fill::ScanLines(OBSTACLE),
            )
            .region(
                "departure points",
                &d.projection.departure_candidates.intersection(&free_d),
                Fill::Solid(segment_colour(DEPART)),
            )
            .path("departure path", &xy(&c.departure), segment_colour(DEPART));
            faces(&mut p, d);
            grippers_along(&mut p, scene, c, false);
            s12.push(p);
            out.push((Figure::Grasp.file_name().to_string(), s12.to_svg()));
        }

        // Figure 14: gripper constraints, arm constraints (kinematics + arm collisions), union.
        if want(Figure::Constraints) {
            let mut s14 = Sheet::new(
                format!("Figure 14 — gripper and arm constraints at slice {k}"),
                3,
            );
            let evaluated_only = constraints.iter().all(Option::is_none);
            if evaluated_only && outcome.robot.is_some() {
                s14.caption(
                "Arm constraints drawn where the planner evaluated them: inside the gripper-free \
                 cells (outlined); outside them the gripper alone already blocks, and the arm is \
                 not evaluated there; handey plan --whole-window-constraints draws them over \
                 the whole window.",
            );
            }
            let names = outcome
                .plan
                .as_ref()
                .map(|p| (p.branch_name(p.branches[0]), p.branch_name(p.branches[1])));
            let name = |pi: usize, b: usize| match &names {
                Some((p, _)) if pi == 0 => p.clone(),
                Some((_, d)) => d.clone(),
                None => format!("branch {b}"),
            };
            for (phase, ph, pi, b) in [
                ("pickup", Phases::Pickup, 0usize, c.branch_pickup),
                ("putdown", Phases::Putdown, 1, c.branch_putdown),
            ] {
                let blocked = d.blocked[pi]
                    .iter()
                    .find(|(kk, _)| *kk == k)
                    .map(|(_, r)| r.clone())
                    .unwrap_or_else(|| empty.clone());
                let free = if pi == 0 { &free_p } else { &free_d };
                let mut arm = free.complement().difference(&blocked);
                let whole = constraints.get(pi).and_then(Option::as_ref);
                if let Some(w) = whole {
                    arm.union_with(w);
                }
                let free_label = if whole.is_some() {
                    "gripper-free"
                } else {
                    "gripper-free (arm evaluated inside)"
                };
                let gripper_free = blocked.complement();
                let mut p = panel(format!("(a) {phase}: gripper and obstacles"), scene, d, ph);
                p.region(
                    "gripper C-space obstacle",
                    &blocked,
                    Fill::ScanLines(OBSTACLE),
                );
                faces(&mut p, d);
                s14.push(p);
                let mut p = panel(
                    format!("(b) {phase}: arm (kinematics, links 1-3), {}", name(pi, b)),
                    scene,
                    d,
                    ph,
                );
                p.region("arm constraint", &arm, Fill::ScanLines(ARM))
                    .region(free_label, &gripper_free, Fill::Outline(GRIPPER_FREE));
                faces(&mut p, d);
                s14.push(p);
                let mut p = panel(format!("(c) {phase}: union"), scene, d, ph);
                p.region(
                    "gripper C-space obstacle",
                    &blocked,
                    Fill::ScanLines(OBSTACLE),
                )
                .region("arm constraint", &arm, Fill::ScanLines(ARM))
                .region(free_label, &gripper_free, Fill::Outline(GRIPPER_FREE));
                faces(&mut p, d);
                s14.push(p);
            }
            out.push((Figure::Constraints.file_name().to_string(), s14.to_svg()));
        }

        // The plan over the part's face.
        if want(Figure::Plan) {
            let mut sp = Sheet::new(
                format!(
                    "Plan — {} (grasp at x = {:.4} m, y = {:.4} m, θ = {:.3} rad)",
                    scene.name, c.grasp.x, c.grasp.y, c.grasp.theta
                ),
                2,
            );
            let mut p = panel("pickup: approach → grasp", scene, d, Phases::Pickup);
            p.region(
                "obstacles (fingers)",
                &d.projection.pickup.fingers(),
                Fill::ScanLines(OBSTACLE),
            )
            .path("approach path", &xy(&c.approach), segment_colour(APPROACH))
            .marker("grasp point", [c.grasp.x, c.grasp.y], GRASP);
            faces(&mut p, d);
            grippers_along(&mut p, scene, c, true);
            sp.push(p);
            let mut p = panel("putdown: grasp → departure", scene, d, Phases::Putdown);
            p.region(
                "obstacles (fingers)",
                &d.projection.putdown.fingers(),
                Fill::ScanLines(OBSTACLE),
            )
            .path("departure path", &xy(&c.departure), segment_colour(DEPART))
            .marker("grasp point", [c.grasp.x, c.grasp.y], GRASP);
            faces(&mut p, d);
            grippers_along(&mut p, scene, c, false);
            sp.push(p);
            out.push((Figure::Plan.file_name().to_string(), sp.to_svg()));
        }
    }
    out
}

/// The kinematic and arm constraints (their union) at the chosen grasp's θ slice and branches,
/// per phase, over the whole window, for Figure 14; `None` for a phase without them (the
/// gripper alone, no plan, a pair searched at a refined resolution, or an error: the figure
/// then shows the constraints where the planner evaluated them).
pub fn constraints_everywhere(
    planner: &Planner<'_>,
    scene: &Scene,
    outcome: &PlanOutcome,
) -> [Option<Region>; 2] {
    let out = [None, None];
    let Some(plan) = &outcome.plan else {
        return out;
    };
    let Some(d) = outcome.pairs.get(plan.pair) else {
        return out;
    };
    if d.resolution != scene.resolution {
        return out;
    }
    let c = &plan.candidate;
    let k = slice_of(c.grasp.theta, d.resolution.theta_slices as usize);
    // The two phases are independent: one per core, both from the planner's projection.
    let phase = |phase: handey_world::Placement, b: usize| {
        let mut got = planner
            .constraints_over_window_at(&d.pair, &d.projection, &[(phase, k, b)])
            .ok()?;
        let (kinematic, arm) = got.pop()?;
        let mut r = Region::empty(d.projection.frame.width, d.projection.frame.height);
        for part in [kinematic, arm].into_iter().flatten() {
            r.union_with(&part);
        }
        Some(r)
    };
    let (pickup, putdown) = rayon::join(
        || phase(handey_world::Placement::Pickup, c.branch_pickup),
        || phase(handey_world::Placement::Putdown, c.branch_putdown),
    );
    [pickup, putdown]
}

/// The gripper's outline at the grasp and, dashed, at the approach point (`pickup`) or the
/// departure point.
fn grippers_along(p: &mut Panel, scene: &Scene, c: &handey_planner::Candidate, pickup: bool) {
    gripper_at(p, scene, "gripper at the grasp", &c.grasp, true);
    let end = if pickup {
        c.approach
            .first()
            .map(|e| ("gripper at the approach point", e))
    } else {
        c.departure
            .last()
            .map(|e| ("gripper at the departure point", e))
    };
    if let Some((label, e)) = end {
        gripper_at(p, scene, label, e, false);
    }
}

pub(crate) fn xy(cs: &[handey_planner::Config]) -> Vec<[f64; 2]> {
    cs.iter().map(|c| [c.x, c.y]).collect()
}
