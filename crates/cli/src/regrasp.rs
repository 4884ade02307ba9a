//! `handey plan --regrasp`: the outputs of a plan with regrasps. Each leg (one grasp, from one
//! placement to the next) goes to `leg-K/` as a plan of its own (plan.json, the figures,
//! plan.html); the top-level plan.json's `regrasp` section lists the chain: the placements,
//! each leg's feature pair and grasp, and what the search explored.

use std::path::Path;

use handey_kinematics::Robot;
use handey_planner::regrasp::RegraspOutcome;
use handey_planner::{PlanReport, to_json};

use crate::CliError;
use crate::output::Outputs;

/// Adds every leg's plan.json, figures and plan.html to `outputs`.
///
/// # Errors
/// [`CliError::Internal`] when a report cannot be formatted; as the figures and the view.
pub fn add_outputs(
    outputs: &mut Outputs,
    r: &RegraspOutcome,
    robot: Option<&Robot>,
) -> Result<(), CliError> {
    for (k, leg) in r.legs.iter().enumerate() {
        let dir = format!("leg-{}", k + 1);
        let report = PlanReport::new(&leg.scene, &leg.outcome);
        let json = to_json(&report)
            .map_err(|e| CliError::Internal(format!("cannot format {dir}/plan.json: {e}")))?;
        outputs.add(format!("{dir}/plan.json"), format!("{json}\n"));
        // The legs' Figure 14 shows the constraints inside the gripper-free region only.
        for (name, svg) in crate::figures(&leg.scene, &leg.outcome, &[None, None]) {
            outputs.add(format!("{dir}/{name}"), svg);
        }
        outputs.add(
            format!("{dir}/plan.html"),
            crate::view::plan_view(&leg.scene, robot, &leg.outcome)?,
        );
    }
    Ok(())
}

/// Prints what the regrasp search found after the single-grasp summary.
pub fn print_summary(r: &RegraspOutcome, out: &Path) {
    let c = r.counts;
    let mut text = match r.regrasps() {
        Some(n) => format!(
            "regrasp: plan found with {n} regrasp{} ({} legs in {}/leg-1 … leg-{}; the chain in {}/plan.json, `regrasp`)\n",
            if n == 1 { "" } else { "s" },
            r.legs.len(),
            out.display(),
            r.legs.len(),
            out.display()
        ),
        None => "regrasp: no plan with regrasps either\n".to_string(),
    };
    for (k, leg) in r.legs.iter().enumerate() {
        let report = PlanReport::new(&leg.scene, &leg.outcome);
        if let (Some(p), Some(g)) = (&report.feature_pair, &report.grasp) {
            let t = leg.scene.part.putdown.translation;
            text += &format!(
                "  leg {}: faces {}-{}, θ = {:.4} rad, to ({:.3}, {:.3}, {:.3}) m\n",
                k + 1,
                p.face_a,
                p.face_b,
                g.theta,
                t[0],
                t[1],
                t[2]
            );
        }
    }
    text += &format!(
        "  explored: {} stable poses, {} intermediate placements, {} legs planned, {} ruled out without planning (a grasp face flat on a support), {} chains completed\n",
        c.stable_poses, c.placements, c.legs_planned, c.legs_ruled_out, c.chains_completed
    );
    let escaped: Vec<String> = text.lines().map(crate::escape).collect();
    let mut w = std::io::stdout().lock();
    let _ = std::io::Write::write_all(&mut w, format!("{}\n", escaped.join("\n")).as_bytes());
}
