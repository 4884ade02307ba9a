//! `handey plan` and `handey cspace`.

use std::path::{Path, PathBuf};

use clap::Args;
use handey_kinematics::Robot;
use handey_planner::{
    ArmInputs, DumpItem, ExecutionOptions, PlanOptions, PlanReport, Planner, to_json,
};
use handey_scanline::Region;
use handey_scene::{GripperPart, Scene};

use crate::error::CliError;
use crate::output::{OutputDir, Outputs, Staged};
use crate::tables::default_table;
use handey_planner::report::ActionOut;

/// Options shared by `plan` and `cspace`.
#[derive(Args, Debug, Clone)]
pub struct ProblemArgs {
    /// The scene file (RON).
    pub scene: PathBuf,
    /// Override the scene's number of θ slices.
    #[arg(long = "slices", value_name = "K")]
    pub slices: Option<u32>,
    /// Plan for the gripper alone: no robot kinematics, no arm collisions.
    #[arg(long)]
    pub gripper_only: bool,
    /// Skip the arm-collision constraint (joint 1-3 regions); the verification still checks links 1-3.
    #[arg(long)]
    pub no_arm_collisions: bool,
    /// The orientation-range table to use (default: the cached default table, built on first use).
    #[arg(long)]
    pub table: Option<PathBuf>,
    /// Where default tables are cached (default: $HANDEY_TABLES, else ~/.cache/handey).
    #[arg(long)]
    pub table_dir: Option<PathBuf>,
    /// Where the URDF's packages are and where its chain ends.
    #[command(flatten)]
    pub robot: crate::robot_args::RobotArgs,
}

/// Options of `handey plan`.
#[derive(Args, Debug, Clone)]
pub struct PlanArgs {
    #[command(flatten)]
    /// The problem.
    pub problem: ProblemArgs,
    /// Output directory for plan.json and the figures.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print plan.json to standard output as well.
    #[arg(long)]
    pub json: bool,
    /// Plan the grasp, approach and departure only (the paper's grasp planner): no gross
    /// motions, lift-off or set-down.
    #[arg(long)]
    pub no_motion: bool,
    /// Seed of the gross-motion planner (RRT-Connect and its shortcutting): the same seed and
    /// scene give the same plan.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Lift the part off and set it down straight up and down only (no tilted lines).
    #[arg(long)]
    pub vertical_lifts: bool,
    /// Factor in (0, 1] on every joint velocity limit when timing the plan [default: 1].
    #[arg(long, value_name = "FACTOR")]
    pub velocity_scaling: Option<f64>,
    /// Factor in (0, 1] on every joint acceleration limit when timing the plan [default: 1].
    #[arg(long, value_name = "FACTOR")]
    pub acceleration_scaling: Option<f64>,
    /// Speed limit (m/s) of the gripper's reference point on the approach, lift-off, set-down
    /// and departure [default: 0.1].
    #[arg(long, value_name = "M_PER_S")]
    pub cartesian_speed: Option<f64>,
    /// Time (s) the gripper takes to open or close [default: 0.5].
    #[arg(long, value_name = "SECONDS")]
    pub gripper_time: Option<f64>,
    /// Largest joint-space deviation (rad, Euclidean) of the timed path from the planned path
    /// [default: 0.001].
    #[arg(long, value_name = "RAD")]
    pub path_tolerance: Option<f64>,
    /// Period (s) of the timed samples written to plan.json [default: 0.01].
    #[arg(long, value_name = "SECONDS")]
    pub sample_period: Option<f64>,
    /// For each rejected feature pair, draw the stage and the C-space slice where it failed,
    /// the blocking obstacles highlighted, in the subfolder `explain/` of the output.
    #[arg(long)]
    pub explain: bool,
    /// When no single grasp works, search plans with up to N regrasps (default 2): put the
    /// part down in an intermediate stable placement on a table and grasp it again. Each leg
    /// goes to `leg-K/` (plan.json, figures, plan.html), the chain to plan.json's `regrasp`.
    #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "2")]
    pub regrasp: Option<usize>,
    /// Draw Figure 14's arm constraints (kinematics and arm collisions at the grasp's slice and
    /// branches) over the whole window, recomputed after planning (0.1-0.3 s); by default
    /// they are drawn where the planner evaluated them: inside the gripper-free cells.
    #[arg(long)]
    pub whole_window_constraints: bool,
}

impl PlanArgs {
    /// The execution options of these flags (defaults for the flags not given).
    ///
    /// # Errors
    /// [`CliError::Usage`] naming the flag whose value is out of range.
    pub fn execution_options(&self) -> Result<ExecutionOptions, CliError> {
        let d = ExecutionOptions::default();
        let o = ExecutionOptions {
            velocity_scaling: self.velocity_scaling.unwrap_or(d.velocity_scaling),
            acceleration_scaling: self.acceleration_scaling.unwrap_or(d.acceleration_scaling),
            path_tolerance_rad: self.path_tolerance.unwrap_or(d.path_tolerance_rad),
            cartesian_speed_m_s: self.cartesian_speed.unwrap_or(d.cartesian_speed_m_s),
            gripper_time_s: self.gripper_time.unwrap_or(d.gripper_time_s),
            sample_period_s: self.sample_period.unwrap_or(d.sample_period_s),
        };
        match o.validate() {
            Err(handey_planner::PlannerError::BadExecutionOption {
                field,
                value,
                expected,
            }) => {
                let flag = match field {
                    "velocity_scaling" => "--velocity-scaling",
                    "acceleration_scaling" => "--acceleration-scaling",
                    "path_tolerance_rad" => "--path-tolerance",
                    "cartesian_speed_m_s" => "--cartesian-speed",
                    "gripper_time_s" => "--gripper-time",
                    "sample_period_s" => "--sample-period",
                    other => other,
                };
                Err(CliError::Usage(format!("{flag} {value}: give {expected}")))
            }
            Err(e) => Err(CliError::Usage(e.to_string())),
            Ok(()) => Ok(o),
        }
    }
}

/// Options of `handey cspace`.
#[derive(Args, Debug, Clone)]
pub struct CspaceArgs {
    #[command(flatten)]
    /// The problem.
    pub problem: ProblemArgs,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Only this phase (default: both).
    #[arg(long, value_parser = ["pickup", "putdown"])]
    pub phase: Option<String>,
    /// Index of the feature pair in the planner's order (default 0, the first tried).
    #[arg(long, default_value_t = 0)]
    pub pair: usize,
}

/// A loaded problem.
struct Loaded {
    scene: Scene,
    robot: Option<Robot>,
    table: Option<handey_kinematics::Table>,
}

fn load(args: &ProblemArgs) -> Result<Loaded, CliError> {
    let mut scene = Scene::load(&args.scene)?;
    if let Some(k) = args.slices {
        if !(1..=handey_scene::MAX_THETA_SLICES).contains(&k) {
            return Err(CliError::Usage(format!(
                "--slices {k}: expected 1 ..= {}",
                handey_scene::MAX_THETA_SLICES
            )));
        }
        scene.resolution.theta_slices = k;
    }
    if args.gripper_only {
        return Ok(Loaded {
            scene,
            robot: None,
            table: None,
        });
    }
    let robot = args.robot.load(&scene.robot.urdf)?;
    let source = args.scene.display().to_string();
    let table = match &args.table {
        Some(path) => {
            let tool = crate::tables::tool_spec(&scene.gripper, &source);
            Some(handey_kinematics::Table::load(path, &robot, &tool, None)?)
        }
        // An arm without a spherical wrist has no table: the planner decides its reach by
        // exact IK at the configurations it visits.
        None if robot.opw_parameters().is_none() => None,
        None => {
            let dir = args
                .table_dir
                .clone()
                .unwrap_or_else(crate::tables::default_table_dir);
            Some(default_table(&dir, &robot, &scene.gripper, &source)?.0)
        }
    };
    Ok(Loaded {
        scene,
        robot: Some(robot),
        table,
    })
}

fn arm_inputs<'a>(l: &'a Loaded, args: &ProblemArgs) -> Option<ArmInputs<'a>> {
    l.robot.as_ref().map(|robot| ArmInputs {
        robot,
        table: l.table.as_ref(),
        arm_collisions: !args.no_arm_collisions,
    })
}

/// `handey plan`: plans, writes plan.json and the figures, prints a summary. Returns whether a
/// plan was found.
///
/// # Errors
/// Bad input (scene, robot, table) or IO.
pub fn plan(args: &PlanArgs) -> Result<bool, CliError> {
    let mut clock = crate::stopwatch::Stopwatch::new();
    let execution = args.execution_options()?;
    // An existing output folder is locked now, so that a concurrent run fails before planning.
    let early_lock = OutputDir::lock_existing(&args.out)?;
    clock.lap("locking");
    let loaded = load(&args.problem)?;
    let load_ms = clock.lap("loading");
    let mut options = PlanOptions {
        complete_motion: !args.no_motion,
        execution,
        ..PlanOptions::default()
    };
    if let Some(seed) = args.seed {
        options.motion.gross.seed = seed;
    }
    options.motion.tilted_lifts = !args.vertical_lifts;
    let scene = &loaded.scene;
    if let Some(robot) = loaded.robot.as_ref()
        && options.complete_motion
        && !crate::joint_figure::drawable_for(robot)
    {
        crate::output::warn(format_args!(
            "note: no fig15-joint-space.svg for {}: its joint 1-3 region map needs an arm with a spherical wrist",
            crate::escape(robot.name())
        ));
    }
    let planner = Planner::new(scene, arm_inputs(&loaded, &args.problem), options);
    let outcome = planner
        .plan()
        .map_err(CliError::planner(&args.problem.scene))?;
    clock.lap("planning");
    let regrasped = match args.regrasp {
        Some(n) if outcome.plan.is_none() && n > 0 => Some(
            handey_planner::regrasp::search_regrasps(
                scene,
                arm_inputs(&loaded, &args.problem),
                &options,
                &handey_planner::regrasp::RegraspOptions {
                    max_regrasps: n,
                    ..Default::default()
                },
                outcome.clone(),
            )
            .map_err(CliError::planner(&args.problem.scene))?,
        ),
        _ => None,
    };
    clock.lap("regrasping");
    // Without --regrasp, a failed plan says whether one regrasp would do, when that is
    // cheap to find (a bounded grasp-level search).
    let hint = match args.regrasp {
        None if outcome.plan.is_none() => Some(
            handey_planner::regrasp::regrasp_hint(
                scene,
                arm_inputs(&loaded, &args.problem),
                &options,
                &outcome,
                REGRASP_HINT_LEGS,
            )
            .map_err(CliError::planner(&args.problem.scene))?,
        ),
        _ => None,
    };
    clock.lap("regrasp hint");
    let mut report = PlanReport::new(scene, &outcome);
    report.regrasp = regrasped
        .as_ref()
        .map(handey_planner::report::RegraspOut::new);
    clock.lap("report");
    let whole = if args.whole_window_constraints {
        crate::figures::constraints_everywhere(&planner, scene, &outcome)
    } else {
        [None, None]
    };
    clock.lap("fig14 constraints");
    let explained = if args.explain {
        crate::explain::explain(scene, &outcome)
    } else {
        Vec::new()
    };
    clock.lap("explain");
    // The output folder is locked (created if missing) before the outputs are drawn, so that
    // each is staged, and its sync started, as soon as it is drawn.
    let out_dir = match early_lock {
        Some(l) => l,
        None => OutputDir::lock(&args.out)?,
    };
    clock.lap("locking");
    let drawn = Drawing {
        scene,
        robot: loaded.robot.as_ref(),
        outcome: &outcome,
        whole: &whole,
        regrasped: regrasped.as_ref(),
        explained: &explained,
    };
    let written = drawn
        .stage(&out_dir, &report, &mut clock)
        .and_then(|(staged, json, files)| {
            staged.commit(crate::output::PLAN_OUTPUTS)?;
            Ok((json, files))
        });
    let (json, files) = match written {
        Ok(w) => w,
        Err(e) => {
            out_dir.discard();
            return Err(e);
        }
    };
    clock.lap("writing");
    if args.json {
        crate::output::write_stdout(&format!("{json}\n"))?;
    }
    let explained: Vec<_> = explained.into_iter().map(|(_, _, e)| e).collect();
    print_summary(&report, &args.out, files, load_ms, &clock);
    if let Some(hint) = &hint {
        print_hint(hint.as_ref());
    }
    crate::explain::print_summary(&explained, &args.out);
    if let Some(r) = &regrasped {
        crate::regrasp::print_summary(r, &args.out);
        return Ok(r.feasible());
    }
    Ok(report.feasible)
}

/// What `handey plan` draws after planning: every output file but plan.json.
struct Drawing<'a> {
    scene: &'a Scene,
    robot: Option<&'a Robot>,
    outcome: &'a handey_planner::PlanOutcome,
    /// Figure 14's constraints over the whole window (`--whole-window-constraints`).
    whole: &'a [Option<Region>; 2],
    regrasped: Option<&'a handey_planner::regrasp::RegraspOutcome>,
    /// `--explain`'s figures, drawn already.
    explained: &'a [(String, String, crate::explain::Explanation)],
}

/// One output of [`Drawing`]: its name in the wall-time breakdown and how it is drawn (the
/// files it makes, relative to the output folder).
type Part<'a> = (
    String,
    Box<dyn FnOnce() -> Result<Vec<(PathBuf, Vec<u8>)>, CliError> + Send + 'a>,
);

impl<'a> Drawing<'a> {
    /// Every output but plan.json, one part per figure (in the order written).
    fn parts(&self) -> Vec<Part<'a>> {
        let Drawing {
            scene,
            robot,
            outcome,
            whole,
            regrasped,
            explained,
        } = *self;
        let mut parts: Vec<Part<'a>> = Vec::new();
        let files = |v: Vec<(String, String)>| -> Vec<(PathBuf, Vec<u8>)> {
            v.into_iter()
                .map(|(n, s)| (n.into(), s.into_bytes()))
                .collect()
        };
        for f in crate::figures::Figure::ALL {
            parts.push((
                f.short_name().to_string(),
                Box::new(move || {
                    Ok(files(crate::figures::figures_of(
                        scene,
                        outcome,
                        whole,
                        &[f],
                    )))
                }),
            ));
        }
        if !explained.is_empty() {
            parts.push((
                "explain".to_string(),
                Box::new(move || {
                    Ok(explained
                        .iter()
                        .map(|(n, s, _)| (n.into(), s.clone().into_bytes()))
                        .collect())
                }),
            ));
        }
        parts.push((
            "plan.html".to_string(),
            Box::new(move || {
                // With regrasps, the 3-D view shows the whole chain (each leg's own is in leg-K/).
                let html = match regrasped.filter(|r| r.feasible()) {
                    Some(r) => {
                        let legs: Vec<_> = r.legs.iter().map(|l| (&l.scene, &l.outcome)).collect();
                        crate::view::chain_view(scene, robot, &legs)?
                    }
                    None => crate::view::plan_view(scene, robot, outcome)?,
                };
                Ok(vec![("plan.html".into(), html.into_bytes())])
            }),
        ));
        if let Some(robot) = robot.filter(|r| crate::joint_figure::drawable_for(r)) {
            parts.push((
                "fig15".to_string(),
                Box::new(move || {
                    let svg =
                        crate::joint_figure::joint_figure_of(scene, robot, outcome.plan.as_ref())?;
                    Ok(svg
                        .map(|s| ("fig15-joint-space.svg".into(), s.into_bytes()))
                        .into_iter()
                        .collect())
                }),
            ));
        }
        parts.push((
            "fig16".to_string(),
            Box::new(move || {
                let svg = crate::trajectory_figure::trajectory_figure(&scene.name, outcome)?;
                Ok(svg
                    .map(|s| (crate::trajectory_figure::FIGURE.into(), s.into_bytes()))
                    .into_iter()
                    .collect())
            }),
        ));
        if let Some(r) = regrasped {
            parts.push((
                "regrasp outputs".to_string(),
                Box::new(move || {
                    let mut o = Outputs::default();
                    crate::regrasp::add_outputs(&mut o, r, robot)?;
                    Ok(o.into_files())
                }),
            ));
        }
        parts
    }

    /// Draws plan.json and every part on all cores, each staged in `out` as soon as it is
    /// drawn; records the parallel section as the lap "outputs" of `clock` and each part's
    /// own time within it. Returns the staged files, plan.json's text and the number of files.
    fn stage<'o>(
        &self,
        out: &'o OutputDir,
        report: &PlanReport,
        clock: &mut crate::stopwatch::Stopwatch,
    ) -> Result<(Staged<'o>, String, usize), CliError> {
        use rayon::prelude::*;
        let staged = std::sync::Mutex::new(Staged::new(out)?);
        let stage = |files: Vec<(PathBuf, Vec<u8>)>| -> Result<usize, CliError> {
            let mut s = staged
                .lock()
                .map_err(|_| CliError::Internal("a thread staging the outputs panicked".into()))?;
            for (name, bytes) in &files {
                s.add(name, bytes)?;
            }
            Ok(files.len())
        };
        let since = |t: std::time::Instant| t.elapsed().as_secs_f64() * 1e3;
        let parts = self.parts();
        let ((json, json_ms), drawn) = rayon::join(
            || {
                let t = std::time::Instant::now();
                let json = to_json(report)
                    .map_err(|e| CliError::Internal(format!("cannot format plan.json: {e}")))
                    .and_then(|json| {
                        stage(vec![("plan.json".into(), format!("{json}\n").into_bytes())])?;
                        Ok(json)
                    });
                (json, since(t))
            },
            || {
                parts
                    .into_par_iter()
                    .map(|(name, draw)| {
                        let t = std::time::Instant::now();
                        let r = draw().and_then(&stage);
                        (name, r, since(t))
                    })
                    .collect::<Vec<_>>()
            },
        );
        clock.lap("outputs");
        let json = json?;
        clock.within("plan.json", json_ms);
        let mut files = 1;
        for (name, r, ms) in drawn {
            files += r?;
            clock.within(&name, ms);
        }
        let staged = staged
            .into_inner()
            .map_err(|_| CliError::Internal("a thread staging the outputs panicked".into()))?;
        Ok((staged, json, files))
    }
}

/// Grasp-only leg plans the "no plan" summary's regrasp hint may spend.
const REGRASP_HINT_LEGS: usize = 16;

/// The regrasp hint line of a failed plan: where one regrasp would do, or that none was found
/// within the hint's budget.
fn print_hint(placement: Option<&handey_scene::Pose>) {
    let line = match placement {
        Some(p) => format!(
            "  hint: one regrasp would do at the grasp level (put the part down at ({:.3}, {:.3}, {:.3}) m and grasp it again): run with --regrasp",
            p.translation[0], p.translation[1], p.translation[2]
        ),
        None => format!(
            "  hint: no plan with one regrasp found within {REGRASP_HINT_LEGS} grasp-only leg plans; --regrasp[=N] searches every placement"
        ),
    };
    crate::output::say(format_args!("{line}"));
}

fn print_summary(
    report: &PlanReport,
    out: &Path,
    files: usize,
    load_ms: f64,
    clock: &crate::stopwatch::Stopwatch,
) {
    // Names come from files: control characters are escaped line by line, so a scene or
    // object name cannot retitle or clear the terminal. A closed pipe (e.g. `| head`) must
    // not turn a finished plan into a panic.
    let mut text = Vec::new();
    let _ = write_summary(&mut text, report, out, files, load_ms);
    let _ = std::io::Write::write_fmt(&mut text, format_args!("  {}\n", clock.line()));
    let text = String::from_utf8_lossy(&text);
    let escaped: Vec<String> = text.lines().map(crate::escape).collect();
    let mut w = std::io::stdout().lock();
    let _ = std::io::Write::write_all(&mut w, format!("{}\n", escaped.join("\n")).as_bytes());
}

fn write_summary(
    w: &mut impl std::io::Write,
    r: &PlanReport,
    out: &Path,
    files: usize,
    load_ms: f64,
) -> std::io::Result<()> {
    writeln!(
        w,
        "scene {}: {}",
        r.scene,
        if r.feasible { "plan found" } else { "no plan" }
    )?;
    if let (Some(p), Some(g), Some(b)) = (&r.feature_pair, &r.grasp, &r.branch) {
        writeln!(
            w,
            "  grasp: {} (rank {}), x = {:.4} m, y = {:.4} m, θ = {:.4} rad; branch {} at pickup, {} at putdown",
            p.second.label(p.face_a),
            p.rank,
            g.x,
            g.y,
            g.theta,
            b.pickup,
            b.putdown
        )?;
        let mm =
            |v: Option<f64>| v.map_or_else(|| "?".to_string(), |v| format!("{:.1} mm", v * 1e3));
        writeln!(
            w,
            "  approach: {} waypoints, {}; departure: {} waypoints, {}; grasp clearance {}",
            r.approach.len(),
            mm(r.approach_length_m),
            r.departure.len(),
            mm(r.departure_length_m),
            mm(r.grasp_clearance_m)
        )?;
        if let Some(v) = &r.verification {
            let samples: usize = v.paths.iter().map(|p| p.samples).sum();
            writeln!(
                w,
                "  verification: {} ({samples} configurations at ≤ {:.1} mm, ≤ {:.2}°; transit {})",
                if v.passed { "passed" } else { "FAILED" },
                v.options.max_step_m * 1e3,
                v.options.max_step_rad.to_degrees(),
                v.transit.replace('_', " ")
            )?;
            let m = &v.candidate_margins_m;
            writeln!(
                w,
                "  candidate conditions: margins {:.2} mm (grasp), {:.2} mm (approach point), {:.2} mm (departure point)",
                m.grasp * 1e3,
                m.approach * 1e3,
                m.departure * 1e3
            )?;
        }
    }
    if !r.segments.is_empty() {
        writeln!(w, "  segments (execution order):")?;
        for seg in &r.segments {
            let kind = seg.kind;
            let detail = match (&seg.branch, seg.direction) {
                (Some(b), Some(d)) => format!(
                    ", branch {b}, direction ({:.2}, {:.2}, {:.2})",
                    d[0], d[1], d[2]
                ),
                (Some(b), None) => format!(", branch {b}"),
                _ => String::new(),
            };
            let length = joint_length(&seg.configurations);
            writeln!(
                w,
                "    {:<11} {kind:<9} {:>3} configurations, {length:.3} rad{}{detail}; check {} ({} samples){}",
                seg.name,
                seg.configurations.len(),
                if seg.holding_part {
                    ", holding the part"
                } else {
                    ""
                },
                if seg.check.passed { "passed" } else { "FAILED" },
                seg.check.samples,
                seg.check
                    .failure
                    .as_ref()
                    .map(|f| format!(": {f}"))
                    .unwrap_or_default()
            )?;
        }
    }
    if let Some(e) = &r.execution {
        write_execution(w, e)?;
    }
    for m in &r.motion_failures {
        writeln!(
            w,
            "  no complete motion for faces {}-{} at x = {:.4} m, y = {:.4} m, θ = {:.4} rad: {} failed: {}",
            m.face_a, m.face_b, m.grasp.x, m.grasp.y, m.grasp.theta, m.segment, m.reason
        )?;
    }
    for rej in &r.rejected {
        writeln!(
            w,
            "  rejected {}: {}",
            rej.second.label(rej.face_a),
            rej.reason
        )?;
    }
    let t = &r.timing;
    writeln!(
        w,
        "  time: {:.2} ms planning (projection {:.2}, slices {:.2}, search {:.2}, verification {:.2}, motion {:.2}, timing {:.2}); {:.0} ms loading",
        t.total_ms,
        t.projection_ms,
        t.slices_ms,
        t.search_ms,
        t.verification_ms,
        t.motion_ms,
        t.execution_ms,
        load_ms
    )?;
    let c = &r.counts;
    writeln!(
        w,
        "  counts: {} pairs, {} slices built ({} full), {} branch slices, {} run pairs, {} exact probes, {} candidates verified",
        c.pairs_tried,
        c.slices_built,
        c.slices_full,
        c.branch_slices_built,
        c.runs_processed,
        c.exact_probes,
        c.candidates_verified
    )?;
    writeln!(w, "  wrote {files} files to {}", out.display())?;
    Ok(())
}

/// The execution sequence's lines of the summary: the total, the limits, each step, warnings.
fn write_execution(
    w: &mut impl std::io::Write,
    e: &handey_planner::report::ExecutionOut,
) -> std::io::Result<()> {
    let s = &e.settings;
    let l = &e.limits;
    let moving: f64 = e
        .steps
        .iter()
        .filter(|st| matches!(st.action, ActionOut::Move { .. }))
        .map(|st| st.duration)
        .sum();
    writeln!(
        w,
        "  execution: {} steps, {:.3} s ({:.3} s moving); joint limits × {} / × {}: velocity {} rad/s, acceleration {} rad/s²; ≤ {} m/s on Cartesian segments, path tolerance {} rad",
        e.steps.len(),
        e.duration,
        moving,
        s.velocity_scaling,
        s.acceleration_scaling,
        limit_list(&l.velocity, &l.velocity_source),
        limit_list(&l.acceleration, &l.acceleration_source),
        s.cartesian_speed_limit_m_s,
        s.path_tolerance_rad
    )?;
    for st in &e.steps {
        let what = match &st.action {
            ActionOut::OpenGripper { width } => format!("open gripper to {:.1} mm", width * 1e3),
            ActionOut::CloseGripper {
                width,
                contact_width,
            } => format!(
                "close gripper to {:.1} mm (contact expected at {:.1} mm)",
                width * 1e3,
                contact_width * 1e3
            ),
            ActionOut::Attach { part, link, .. } => format!("attach `{part}` to {link}"),
            ActionOut::Detach { part, .. } => format!("detach `{part}`"),
            ActionOut::Move {
                segment, samples, ..
            } => format!("move {segment} ({} samples)", samples.len()),
        };
        writeln!(w, "    {:>8.3} s  {:>6.3} s  {what}", st.start, st.duration)?;
    }
    for warning in &e.warnings {
        writeln!(w, "  warning: {warning}")?;
    }
    Ok(())
}

/// Six limits with their source, e.g. `1, 1, 1, 1, 1, 1 (urdf)`, or each with its own source
/// when they differ.
fn limit_list(values: &[f64; 6], sources: &[&str; 6]) -> String {
    let numbers: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
    if sources.iter().all(|s| *s == sources[0]) {
        format!("{} ({})", numbers.join(", "), sources[0])
    } else {
        numbers
            .iter()
            .zip(sources)
            .map(|(n, s)| format!("{n} ({s})"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Largest dump `handey cspace` writes, bytes (estimated before any slice is built): 16 GiB.
pub const MAX_CSPACE_DUMP_BYTES: u64 = 16 << 30;

/// `handey cspace`: dumps the stages of one pair's C-space as binary PBM files and meta.json.
///
/// The files are streamed: each slice is built, written into a hidden staging folder of the
/// output folder and forgotten, so memory holds one slice at a time; once every file is
/// written they are renamed into place together (an errored run replaces nothing). A dump
/// whose estimated size exceeds [`MAX_CSPACE_DUMP_BYTES`] or the free space of the output
/// folder's disk is refused before any slice is built, with the figure.
///
/// # Errors
/// Bad input or IO; [`CliError::DumpTooLarge`].
pub fn cspace(args: &CspaceArgs) -> Result<(), CliError> {
    let early_lock = OutputDir::lock_existing(&args.out)?;
    let loaded = load(&args.problem)?;
    let planner = Planner::new(
        &loaded.scene,
        arm_inputs(&loaded, &args.problem),
        PlanOptions::default(),
    );
    let pairs = planner
        .feature_pairs()
        .map_err(CliError::planner(&args.problem.scene))?;
    let pair = pairs.get(args.pair).ok_or_else(|| {
        CliError::Usage(format!(
            "--pair {}: the part has {} graspable feature pairs (0 ..= {})",
            args.pair,
            pairs.len(),
            pairs.len().saturating_sub(1)
        ))
    })?;
    let phases = ["pickup", "putdown"].map(|p| args.phase.as_deref().is_none_or(|a| a == p));
    let slices = loaded.scene.resolution.theta_slices as usize;
    // Sized before anything is built or created (the window alone is cheap).
    let window = planner
        .window(pair)
        .map_err(CliError::planner(&args.problem.scene))?;
    let existing = args
        .out
        .ancestors()
        .find(|d| d.is_dir())
        .unwrap_or(Path::new("."));
    check_dump_size(dump_size(window, slices, phases), existing)?;
    let out_dir = match early_lock {
        Some(l) => l,
        None => OutputDir::lock(&args.out)?,
    };
    match write_cspace(&planner, pair, phases, slices, args, &out_dir) {
        Ok(summary) => {
            crate::output::say(format_args!("{summary}"));
            Ok(())
        }
        Err(e) => {
            out_dir.discard();
            Err(e)
        }
    }
}

/// An error of the dump's sink: the planner's, or the command's own.
enum DumpError {
    Planner(handey_planner::PlannerError),
    Cli(CliError),
}

impl From<handey_planner::PlannerError> for DumpError {
    fn from(e: handey_planner::PlannerError) -> Self {
        DumpError::Planner(e)
    }
}

impl From<CliError> for DumpError {
    fn from(e: CliError) -> Self {
        DumpError::Cli(e)
    }
}

/// Size in bytes of [`pbm`] of a `width × height` region.
fn pbm_bytes(width: u32, height: u32) -> u64 {
    format!("P4\n{width} {height}\n").len() as u64
        + u64::from(width).div_ceil(8) * u64::from(height)
}

/// Free bytes for an unprivileged user on the disk of `dir` (`None` when unknown).
#[cfg(unix)]
fn free_bytes(dir: &Path) -> Option<u64> {
    let s = rustix::fs::statvfs(dir).ok()?;
    Some(s.f_bavail.saturating_mul(s.f_frsize))
}

#[cfg(not(unix))]
fn free_bytes(_dir: &Path) -> Option<u64> {
    None
}

/// The files and estimated bytes of a dump over `frame`, `slices` θ slices, `phases`: per
/// phase four obstacle images and two images per slice, each the window's size, plus the
/// parts' footprints (four per slice, small and not counted in the bytes) and meta.json.
fn dump_size(frame: handey_scanline::Frame, slices: usize, phases: [bool; 2]) -> (u64, u64) {
    let per_phase = 4 + 2 * slices as u64;
    let nphases = phases.iter().filter(|&&p| p).count() as u64;
    let files = nphases * per_phase + 4 * slices as u64 + 1;
    let bytes = (nphases * per_phase).saturating_mul(pbm_bytes(frame.width, frame.height));
    (files, bytes)
}

/// Refuses a dump of `files` files, `bytes` bytes, larger than [`MAX_CSPACE_DUMP_BYTES`] or
/// than the free space in `dir`.
fn check_dump_size((files, bytes): (u64, u64), dir: &Path) -> Result<(), CliError> {
    let refuse = |limit_bytes: u64, limit: String| CliError::DumpTooLarge {
        files,
        bytes,
        limit_bytes,
        limit,
    };
    if bytes > MAX_CSPACE_DUMP_BYTES {
        return Err(refuse(
            MAX_CSPACE_DUMP_BYTES,
            "the limit of handey cspace".to_string(),
        ));
    }
    if let Some(free) = free_bytes(dir)
        && bytes > free
    {
        return Err(refuse(
            free,
            format!(
                "the free space on the disk of {}",
                crate::escape(&dir.display().to_string())
            ),
        ));
    }
    Ok(())
}

/// Streams the dump of `pair` into `out` (see [`cspace`]); the summary line on success.
fn write_cspace(
    planner: &Planner<'_>,
    pair: &handey_scene::FeaturePair,
    phases: [bool; 2],
    slices: usize,
    args: &CspaceArgs,
    out: &OutputDir,
) -> Result<String, CliError> {
    let mut staged = Staged::new(out)?;
    let mut frame = None;
    let mut n = 0usize;
    let mut parts_meta: Vec<Vec<serde_json::Value>> = vec![Vec::new(); GripperPart::ALL.len()];
    let streamed = planner.cspace_dump_each(pair, phases, |item| -> Result<(), DumpError> {
        match item {
            DumpItem::Projection(projection) => {
                let f = projection.frame;
                frame = Some(f);
                n = slices;
                // Checked before with the window alone; again on the projection's frame.
                check_dump_size(dump_size(f, n, phases), out.path())?;
                for (pi, phase) in ["pickup", "putdown"].iter().enumerate() {
                    if !phases[pi] {
                        continue;
                    }
                    let obstacles = if pi == 0 {
                        &projection.pickup
                    } else {
                        &projection.putdown
                    };
                    for part in GripperPart::ALL {
                        staged.add(
                            format!("{phase}/obstacles-{}.pbm", part.name()),
                            &pbm(obstacles.part(part)),
                        )?;
                    }
                }
            }
            DumpItem::Parts { k, shapes } => {
                for ((part, shape), meta) in
                    GripperPart::ALL.iter().zip(shapes).zip(&mut parts_meta)
                {
                    let ((x0, y0), (x1, y1)) = shape.bbox().unwrap_or(((0, 0), (0, 0)));
                    let (w, h) = ((x1 - x0 + 1).max(1) as u32, (y1 - y0 + 1).max(1) as u32);
                    let reference = (-i64::from(x0), -i64::from(y0));
                    let file = format!("parts/{}-{k}.pbm", part.name());
                    staged.add(&file, &pbm(&shape.to_region(w, h, reference)))?;
                    meta.push(serde_json::json!({"slice": k, "file": file, "reference_cell": [reference.0, reference.1]}));
                }
            }
            DumpItem::Slice {
                phase,
                k,
                gripper,
                full,
            } => {
                if let Some(g) = gripper {
                    staged.add(format!("{phase}/cspace-gripper-{k}.pbm"), &pbm(g))?;
                }
                staged.add(format!("{phase}/cspace-{k}.pbm"), &pbm(full))?;
            }
        }
        Ok(())
    });
    match streamed {
        Ok(()) => {}
        Err(DumpError::Planner(e)) => return Err(CliError::planner(&args.problem.scene)(e)),
        Err(DumpError::Cli(e)) => return Err(e),
    }
    let frame = frame.ok_or_else(|| CliError::Internal("C-space dump without a frame".into()))?;
    let thetas: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let (a, b) = handey_planner::slice_range(k, n);
            [a, b]
        })
        .collect();
    let parts: serde_json::Map<String, serde_json::Value> = GripperPart::ALL
        .iter()
        .zip(parts_meta)
        .map(|(part, entries)| (part.name().to_string(), serde_json::Value::Array(entries)))
        .collect();
    let meta = serde_json::json!({
        "frame": {"origin": frame.origin, "cell": frame.cell, "width": frame.width, "height": frame.height},
        "theta_slices": thetas,
        "parts": parts,
        "feature_pair": {"face_a": pair.face_a, "face_b": pair.face_b},
        "notes": "cspace-gripper-<k>: cell p set iff some part cell q has an obstacle of that part at p + q - reference (outside the frame free); cspace-<k>: cells free in no configuration branch once the window border, kinematic and arm constraints are added",
    });
    let text = serde_json::to_string_pretty(&meta)
        .map_err(|e| CliError::Usage(format!("cannot format meta.json: {e}")))?;
    staged.add("meta.json", format!("{text}\n").as_bytes())?;
    let files = staged.len();
    staged.commit(crate::output::CSPACE_OUTPUTS)?;
    Ok(format!(
        "wrote {} files to {} ({} θ slices, {} × {} cells of {} m)",
        files,
        args.out.display(),
        n,
        frame.width,
        frame.height,
        frame.cell
    ))
}

/// The joint-space length of a segment: the Euclidean joint distance summed over consecutive
/// configurations (rad).
fn joint_length(configurations: &[[f64; 6]]) -> f64 {
    configurations
        .windows(2)
        .map(|w| handey_gross::joint_distance(&w[0], &w[1]))
        .sum()
}

/// A region as a binary PBM (P4): width × height bits, row j of the file = row j of the region,
/// set bits = cells in the region.
pub fn pbm(region: &Region) -> Vec<u8> {
    let (w, h) = (region.width() as usize, region.height() as usize);
    let stride = w.div_ceil(8);
    let mut out = format!("P4\n{w} {h}\n").into_bytes();
    let header = out.len();
    out.resize(header + stride * h, 0);
    for (j, a, b) in region.runs() {
        let row = header + j as usize * stride;
        for i in a.max(0) as usize..(b.max(0) as usize).min(w) {
            if let Some(byte) = out.get_mut(row + i / 8) {
                *byte |= 0x80 >> (i % 8);
            }
        }
    }
    out
}
