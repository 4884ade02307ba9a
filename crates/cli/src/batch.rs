//! `handey batch`: many scenes planned on all cores (rayon), one result folder per scene, a
//! JSON Lines summary, a progress bar, resumable.
//!
//! Layout of `--out DIR`: `DIR/<scene stem>/plan.json` (as `handey plan` writes it) and
//! `DIR/<scene stem>/result.json` (the scene's summary line, written last, atomically: a
//! scene is *complete* when its result.json parses, names the same inputs hash, and its
//! plan.json parses), and `DIR/summary.jsonl`, one line per scene in the order given. A rerun
//! skips complete scenes (`"resumed": true` in their line) and plans the others again, so an
//! interrupted batch loses at most the scenes in flight and never a finished result (every
//! file is written to a temporary and renamed into place). A scene that fails (bad input, an
//! internal error) is recorded with its message and the batch goes on; failed scenes are
//! retried on a rerun.
//!
//! The planning core ([`Settings`], [`Arms`], [`plan_scene`], [`outputs`]) is shared with the
//! Python package.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use clap::Args;
use handey_kinematics::{Robot, Table};
use handey_planner::{ArmInputs, PlanOptions, PlanOutcome, PlanReport, Planner, to_json};
use handey_scene::Scene;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::CliError;
use crate::output::Outputs;

/// What to plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The grasp and the complete pick-and-place motion (`handey plan`).
    #[default]
    Complete,
    /// The grasp, approach and departure only, with the robot (`handey plan --no-motion`).
    Grasp,
    /// The gripper alone: no kinematics, no arm collisions (`handey plan --gripper-only`).
    GripperOnly,
}

impl Mode {
    /// The mode's name as the summary writes it (`complete`, `grasp`, `gripper_only`).
    pub fn name(self) -> &'static str {
        match self {
            Mode::Complete => "complete",
            Mode::Grasp => "grasp",
            Mode::GripperOnly => "gripper_only",
        }
    }
}

/// How every scene is planned (the flags of `handey plan` that a batch shares).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Settings {
    /// What to plan.
    pub mode: Mode,
    /// Override the scenes' number of θ slices.
    pub slices: Option<u32>,
    /// Skip the arm-collision constraint.
    pub no_arm_collisions: bool,
    /// Seed of the gross-motion planner (default: the planner's).
    pub seed: Option<u64>,
    /// The orientation-range table (default: the cached default table of each robot and
    /// gripper, built on first use).
    pub table: Option<PathBuf>,
    /// Where default tables are cached (default: [`crate::tables::default_table_dir`]).
    pub table_dir: Option<PathBuf>,
}

impl Settings {
    /// The canonical text of these settings (part of the inputs hash).
    fn fingerprint(&self) -> String {
        format!(
            "handey {};mode={};slices={:?};no_arm_collisions={};seed={:?};table={:?}",
            env!("CARGO_PKG_VERSION"),
            self.mode.name(),
            self.slices,
            self.no_arm_collisions,
            self.seed,
            self.table
        )
    }
}

/// A robot and its orientation-range table, loaded once and shared.
#[derive(Debug)]
pub struct Arm {
    /// The robot.
    pub robot: Robot,
    /// Its table for the scene's gripper (`None` for an arm without a spherical wrist).
    pub table: Option<Table>,
}

/// The key of a loaded [`Arm`]: URDF, gripper fingerprint, table file, table folder.
type ArmKey = (PathBuf, String, Option<PathBuf>, Option<PathBuf>);

/// The robots and tables loaded so far, one per (URDF, gripper, table settings): scenes that
/// share them load them once. Safe to share between threads.
#[derive(Debug, Default)]
pub struct Arms {
    loaded: Mutex<BTreeMap<ArmKey, Arc<Arm>>>,
}

impl Arms {
    /// The robot and table of `scene` under `settings`, loaded (or the default table built)
    /// on first use.
    ///
    /// # Errors
    /// The robot's or the table's [`CliError`].
    pub fn get(&self, scene: &Scene, settings: &Settings) -> Result<Arc<Arm>, CliError> {
        let key = (
            scene.robot.urdf.clone(),
            scene.gripper.fingerprint(),
            settings.table.clone(),
            settings.table_dir.clone(),
        );
        // Held while loading: two scenes of the same robot never build its table twice.
        let mut loaded = self
            .loaded
            .lock()
            .map_err(|_| CliError::Internal("a thread panicked while loading a robot".into()))?;
        if let Some(arm) = loaded.get(&key) {
            return Ok(arm.clone());
        }
        let robot = Robot::from_urdf_file(&scene.robot.urdf)?;
        let source = scene.robot.urdf.display().to_string();
        let table = match &settings.table {
            Some(path) => {
                let tool = crate::tables::tool_spec(&scene.gripper, &source);
                Some(Table::load(path, &robot, &tool, None)?)
            }
            // No table for an arm without a spherical wrist (exact IK in the planner).
            None if robot.opw_parameters().is_none() => None,
            None => {
                let dir = settings
                    .table_dir
                    .clone()
                    .unwrap_or_else(crate::tables::default_table_dir);
                Some(crate::tables::default_table(&dir, &robot, &scene.gripper, &source)?.0)
            }
        };
        let arm = Arc::new(Arm { robot, table });
        loaded.insert(key, arm.clone());
        Ok(arm)
    }
}

/// A planned scene: the scene, its robot, the planner's outcome and the plan.json report.
#[derive(Debug)]
pub struct PlannedScene {
    /// The scene (with the settings' θ slices).
    pub scene: Scene,
    /// The robot and table, unless [`Mode::GripperOnly`].
    pub arm: Option<Arc<Arm>>,
    /// The planner's outcome (what the figures are drawn from).
    pub outcome: PlanOutcome,
    /// The report (plan.json).
    pub report: PlanReport,
    /// Loading the robot and table (ms; 0 once loaded).
    pub load_ms: f64,
    /// Planning (ms).
    pub plan_ms: f64,
    /// The planner's options (to evaluate what the figures draw beyond the plan).
    pub options: PlanOptions,
    /// Whether the arm-collision constraint was on.
    pub arm_collisions: bool,
}

impl PlannedScene {
    /// plan.json's text (pretty JSON, with a final newline), as `handey plan` writes it.
    ///
    /// # Errors
    /// [`CliError::Internal`] if the report cannot be formatted (a bug).
    pub fn plan_json(&self) -> Result<String, CliError> {
        to_json(&self.report)
            .map(|j| format!("{j}\n"))
            .map_err(|e| CliError::Internal(format!("cannot format plan.json: {e}")))
    }
}

/// Plans a loaded scene as `handey plan` does with the same flags. `label` names the scene in
/// planner errors (its file).
///
/// # Errors
/// [`CliError::Usage`] for a bad `slices`, the robot's or table's errors, planner errors.
pub fn plan_scene(
    mut scene: Scene,
    label: &Path,
    arms: &Arms,
    settings: &Settings,
) -> Result<PlannedScene, CliError> {
    if let Some(k) = settings.slices {
        if !(1..=handey_scene::MAX_THETA_SLICES).contains(&k) {
            return Err(CliError::Usage(format!(
                "--slices {k}: expected 1 ..= {}",
                handey_scene::MAX_THETA_SLICES
            )));
        }
        scene.resolution.theta_slices = k;
    }
    let t = Instant::now();
    let arm = match settings.mode {
        Mode::GripperOnly => None,
        Mode::Complete | Mode::Grasp => Some(arms.get(&scene, settings)?),
    };
    let load_ms = t.elapsed().as_secs_f64() * 1e3;
    let mut options = PlanOptions {
        complete_motion: settings.mode == Mode::Complete,
        ..PlanOptions::default()
    };
    if let Some(seed) = settings.seed {
        options.motion.gross.seed = seed;
    }
    let t = Instant::now();
    let inputs = arm.as_ref().map(|a| ArmInputs {
        robot: &a.robot,
        table: a.table.as_ref(),
        arm_collisions: !settings.no_arm_collisions,
    });
    let outcome = Planner::new(&scene, inputs, options)
        .plan()
        .map_err(CliError::planner(label))?;
    let report = PlanReport::new(&scene, &outcome);
    let plan_ms = t.elapsed().as_secs_f64() * 1e3;
    Ok(PlannedScene {
        scene,
        arm,
        outcome,
        report,
        load_ms,
        plan_ms,
        options,
        arm_collisions: !settings.no_arm_collisions,
    })
}

/// The figures and the 3-D view of a planned scene, by file name, as `handey plan` writes them
/// (`fig09-projections.svg` … `plan.svg`, `plan.html`).
///
/// # Errors
/// [`CliError::Figure`] or [`CliError::View`] when a figure cannot be drawn.
pub fn outputs(p: &PlannedScene) -> Result<Vec<(String, String)>, CliError> {
    let scene = &p.scene;
    let robot = p.arm.as_ref().map(|a| &a.robot);
    let mut files = figures_only(p)?;
    files.push((
        "plan.html".to_string(),
        crate::view::plan_view(scene, robot, &p.outcome)?,
    ));
    Ok(files)
}

/// The SVG figures of a planned scene by file name (those of [`outputs`] without plan.html).
///
/// # Errors
/// [`CliError::Figure`] when a figure cannot be drawn.
pub fn figures_only(p: &PlannedScene) -> Result<Vec<(String, String)>, CliError> {
    let scene = &p.scene;
    // Figure 14 draws the arm constraints where the planner evaluated them, as `handey plan`
    // does by default.
    let mut files = crate::figures(scene, &p.outcome, &[None, None]);
    if let Some(arm) = p
        .arm
        .as_ref()
        .filter(|a| crate::joint_figure::drawable_for(&a.robot))
        && let Some(svg) =
            crate::joint_figure::joint_figure_of(scene, &arm.robot, p.outcome.plan.as_ref())?
    {
        files.push(("fig15-joint-space.svg".to_string(), svg));
    }
    if let Some(svg) = crate::trajectory_figure::trajectory_figure(&scene.name, &p.outcome)? {
        files.push((crate::trajectory_figure::FIGURE.to_string(), svg));
    }
    Ok(files)
}

/// Options of `handey batch`.
#[derive(Args, Debug, Clone)]
pub struct BatchArgs {
    /// Scene files (RON).
    pub scenes: Vec<PathBuf>,
    /// A file listing scene files, one per line (blank lines and `#` comments skipped;
    /// relative paths are taken from the current directory, as the SCENES are).
    #[arg(long, value_name = "FILE")]
    pub list: Option<PathBuf>,
    /// Output directory: one folder per scene (`<scene stem>/plan.json`, `result.json`) and
    /// `summary.jsonl`.
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads [default: all cores, or $RAYON_NUM_THREADS].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Plan for the gripper alone: no robot kinematics, no arm collisions.
    #[arg(long)]
    pub gripper_only: bool,
    /// Plan the grasp, approach and departure only (no gross motions).
    #[arg(long)]
    pub no_motion: bool,
    /// Skip the arm-collision constraint.
    #[arg(long)]
    pub no_arm_collisions: bool,
    /// Override the scenes' number of θ slices.
    #[arg(long = "slices", value_name = "K")]
    pub slices: Option<u32>,
    /// Seed of the gross-motion planner.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The orientation-range table to use (default: the cached default table).
    #[arg(long)]
    pub table: Option<PathBuf>,
    /// Where default tables are cached (default: $HANDEY_TABLES, else ~/.cache/handey).
    #[arg(long)]
    pub table_dir: Option<PathBuf>,
    /// Plan every scene again, even those whose result is complete.
    #[arg(long)]
    pub force: bool,
}

impl BatchArgs {
    /// The planning settings of these flags.
    pub fn settings(&self) -> Settings {
        Settings {
            mode: if self.gripper_only {
                Mode::GripperOnly
            } else if self.no_motion {
                Mode::Grasp
            } else {
                Mode::Complete
            },
            slices: self.slices,
            no_arm_collisions: self.no_arm_collisions,
            seed: self.seed,
            table: self.table.clone(),
            table_dir: self.table_dir.clone(),
        }
    }
}

/// A scene's outcome in the batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// A plan was found (exit code 0 of `handey plan`).
    PlanFound,
    /// No plan exists (exit code 1).
    NoPlan,
    /// The scene failed: bad input (exit code 2) or an internal error (3).
    Error,
}

/// The key figures of a plan (from its plan.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figures {
    /// The feature pair planned, `[face_a, face_b]`.
    pub feature_pair: Option<[usize; 2]>,
    /// The grasp point `[x, y, θ]` (m, m, rad).
    pub grasp: Option<[f64; 3]>,
    /// Configuration branches at pickup and putdown.
    pub branch: Option<[String; 2]>,
    /// Approach path length (m).
    pub approach_length_m: Option<f64>,
    /// Departure path length (m).
    pub departure_length_m: Option<f64>,
    /// Grasp clearance (m).
    pub grasp_clearance_m: Option<f64>,
    /// Number of motion segments.
    pub segments: usize,
    /// Duration of the timed execution (s).
    pub execution_s: Option<f64>,
    /// Feature pairs tried.
    pub pairs_tried: usize,
    /// Feature pairs rejected.
    pub rejected: usize,
}

impl Figures {
    fn of(r: &PlanReport) -> Figures {
        Figures {
            feature_pair: r.feature_pair.as_ref().map(|p| [p.face_a, p.face_b]),
            grasp: r.grasp.as_ref().map(|g| [g.x, g.y, g.theta]),
            branch: r
                .branch
                .as_ref()
                .map(|b| [b.pickup.clone(), b.putdown.clone()]),
            approach_length_m: r.approach_length_m,
            departure_length_m: r.departure_length_m,
            grasp_clearance_m: r.grasp_clearance_m,
            segments: r.segments.len(),
            execution_s: r.execution.as_ref().map(|e| e.duration),
            pairs_tried: r.counts.pairs_tried,
            rejected: r.rejected.len(),
        }
    }
}

/// Wall-clock times of one scene (ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimingMs {
    /// Hashing the inputs and loading the scene.
    pub load: f64,
    /// Loading the robot and table (0 once another scene loaded them).
    pub robot: f64,
    /// Planning.
    pub plan: f64,
    /// Everything for this scene, writing included.
    pub total: f64,
}

/// One line of summary.jsonl (and a scene's result.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryLine {
    /// The scene file as given.
    pub scene: String,
    /// Its result folder under the output directory.
    pub result: String,
    /// The outcome.
    pub status: Status,
    /// Whether a plan was found (null when the scene failed).
    pub feasible: Option<bool>,
    /// The exit code `handey plan` would give: 0 plan found, 1 no plan, 2 bad input, 3
    /// internal error.
    pub exit_code: u8,
    /// The error message (as `handey plan` prints it), when the scene failed.
    pub error: Option<String>,
    /// What was planned.
    pub mode: Mode,
    /// FNV-1a 64 (hex) over the settings and every input file (path and bytes).
    pub inputs_hash: Option<String>,
    /// The key figures, when planned.
    pub figures: Option<Figures>,
    /// Times (ms).
    pub timing_ms: TimingMs,
    /// This line was read back from an earlier run's complete result.
    #[serde(default)]
    pub resumed: bool,
}

/// What a batch did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BatchStats {
    /// Scenes in the batch.
    pub scenes: usize,
    /// Scenes skipped because their result was complete.
    pub resumed: usize,
    /// Scenes with a plan.
    pub plan_found: usize,
    /// Scenes without a plan.
    pub no_plan: usize,
    /// Scenes that failed.
    pub errors: usize,
}

/// FNV-1a 64.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// A length-prefixed field, so that concatenations cannot collide.
    fn field(&mut self, bytes: &[u8]) {
        self.write(&(bytes.len() as u64).to_le_bytes());
        self.write(bytes);
    }
}

/// The inputs hash of a scene file under `settings`: the settings, then each input file's
/// path and bytes ([`Scene::input_files`]).
///
/// # Errors
/// The scene file's parse error, or [`CliError::Io`] for an unreadable input.
pub fn inputs_hash(scene: &Path, settings: &Settings) -> Result<String, CliError> {
    let mut h = Fnv::new();
    h.field(settings.fingerprint().as_bytes());
    for file in Scene::input_files(scene)? {
        let bytes = std::fs::read(&file).map_err(|e| CliError::io("read", &file, e))?;
        h.field(file.to_string_lossy().as_bytes());
        h.field(&bytes);
    }
    Ok(format!("{:016x}", h.0))
}

/// The scenes of a batch: the SCENES, then the lines of `--list`.
///
/// # Errors
/// [`CliError::Usage`] when there is none, [`CliError::Io`] for an unreadable list.
pub fn scene_list(args: &BatchArgs) -> Result<Vec<PathBuf>, CliError> {
    let mut scenes = args.scenes.clone();
    if let Some(list) = &args.list {
        let text = std::fs::read_to_string(list).map_err(|e| CliError::io("read", list, e))?;
        for line in text.lines() {
            let line = line.trim();
            if !line.is_empty() && !line.starts_with('#') {
                scenes.push(PathBuf::from(line));
            }
        }
    }
    if scenes.is_empty() {
        return Err(CliError::Usage(
            "no scenes: give scene files, or --list FILE with one scene file per line".into(),
        ));
    }
    Ok(scenes)
}

/// Result folder names: each scene's file stem, `-2`, `-3`, … appended to a repeated stem.
fn result_names(scenes: &[PathBuf]) -> Vec<String> {
    let mut used: BTreeMap<String, usize> = BTreeMap::new();
    let mut names = Vec::with_capacity(scenes.len());
    for s in scenes {
        let stem = s
            .file_stem()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && n != "." && n != "..")
            .unwrap_or_else(|| "scene".to_string());
        let mut name = stem.clone();
        let mut k = 1;
        while used.contains_key(&name) {
            k += 1;
            name = format!("{stem}-{k}");
        }
        used.insert(name.clone(), 1);
        names.push(name);
    }
    names
}

/// The earlier result of a scene when it is complete and made from the same inputs.
fn complete_result(dir: &Path, hash: &str) -> Option<SummaryLine> {
    let text = std::fs::read_to_string(dir.join("result.json")).ok()?;
    let line: SummaryLine = serde_json::from_str(&text).ok()?;
    if line.status == Status::Error || line.inputs_hash.as_deref() != Some(hash) {
        return None;
    }
    let plan = std::fs::read(dir.join("plan.json")).ok()?;
    let plan: serde_json::Value = serde_json::from_slice(&plan).ok()?;
    (plan.get("feasible").and_then(serde_json::Value::as_bool) == line.feasible).then_some(line)
}

/// Plans one scene of the batch and writes its result folder; never fails (a failure is the
/// line's error).
fn run_one(
    scene: &Path,
    name: &str,
    out: &Path,
    arms: &Arms,
    settings: &Settings,
    force: bool,
) -> SummaryLine {
    let t = Instant::now();
    let dir = out.join(name);
    let mut line = SummaryLine {
        scene: scene.display().to_string(),
        result: name.to_string(),
        status: Status::Error,
        feasible: None,
        exit_code: 2,
        error: None,
        mode: settings.mode,
        inputs_hash: None,
        figures: None,
        timing_ms: TimingMs {
            load: 0.0,
            robot: 0.0,
            plan: 0.0,
            total: 0.0,
        },
        resumed: false,
    };
    let result = (|| -> Result<(), CliError> {
        let hash = inputs_hash(scene, settings)?;
        line.inputs_hash = Some(hash.clone());
        if !force && let Some(mut done) = complete_result(&dir, &hash) {
            done.resumed = true;
            // The scene as given this time (the folder's result may come from another path).
            done.scene = line.scene.clone();
            line = done;
            return Ok(());
        }
        let loaded = Scene::load(scene)?;
        line.timing_ms.load = t.elapsed().as_secs_f64() * 1e3;
        let planned = plan_scene(loaded, scene, arms, settings)?;
        line.timing_ms.robot = planned.load_ms;
        line.timing_ms.plan = planned.plan_ms;
        let feasible = planned.report.feasible;
        line.status = if feasible {
            Status::PlanFound
        } else {
            Status::NoPlan
        };
        line.feasible = Some(feasible);
        line.exit_code = if feasible { 0 } else { 1 };
        line.figures = Some(Figures::of(&planned.report));
        let mut plan = Outputs::default();
        plan.add("plan.json", planned.plan_json()?);
        // A stale result.json must not vouch for the new plan.json while it is renamed.
        match std::fs::remove_file(dir.join("result.json")) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(CliError::io("remove", &dir.join("result.json"), e));
            }
            _ => {}
        }
        plan.write_all(&dir)?;
        line.timing_ms.total = t.elapsed().as_secs_f64() * 1e3;
        write_result(&dir, &line)
    })();
    if let Err(e) = result {
        line.status = Status::Error;
        line.feasible = None;
        line.figures = None;
        line.exit_code = e.exit_code();
        line.error = Some(crate::error_chain(&e));
        line.timing_ms.total = t.elapsed().as_secs_f64() * 1e3;
        // Best effort: the error is in the summary whatever happens here.
        let _ = write_result(&dir, &line);
    }
    line
}

fn write_result(dir: &Path, line: &SummaryLine) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(line)
        .map_err(|e| CliError::Internal(format!("cannot format result.json: {e}")))?;
    let mut o = Outputs::default();
    o.add("result.json", format!("{text}\n"));
    o.write_all(dir)
}

/// `handey batch`: plans every scene, writes the result folders and summary.jsonl, prints a
/// one-line tally. Returns the tally; scenes that failed are in it, not errors.
///
/// # Errors
/// A bad scene list or `--jobs`, or an unwritable output directory.
pub fn batch(args: &BatchArgs) -> Result<BatchStats, CliError> {
    let scenes = scene_list(args)?;
    let names = result_names(&scenes);
    let settings = args.settings();
    std::fs::create_dir_all(&args.out).map_err(|e| CliError::io("create", &args.out, e))?;
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.jobs {
        if n == 0 {
            return Err(CliError::Usage("--jobs 0: give at least 1".into()));
        }
        pool = pool.num_threads(n);
    }
    let pool = pool
        .build()
        .map_err(|e| CliError::Internal(format!("cannot start the worker threads: {e}")))?;
    let bar = progress_bar(scenes.len() as u64);
    let arms = Arms::default();
    let t = Instant::now();
    let lines: Vec<SummaryLine> = pool.install(|| {
        scenes
            .par_iter()
            .zip(names.par_iter())
            .map(|(scene, name)| {
                let line = run_one(scene, name, &args.out, &arms, &settings, args.force);
                if let Some(e) = &line.error {
                    // A hidden bar (stderr not a terminal) prints nothing: say it plainly.
                    if bar.is_hidden() {
                        eprintln!("error: {e}");
                    } else {
                        bar.println(format!("error: {e}"));
                    }
                }
                bar.inc(1);
                line
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut summary = String::new();
    let mut stats = BatchStats {
        scenes: lines.len(),
        ..BatchStats::default()
    };
    for line in &lines {
        let text = serde_json::to_string(line)
            .map_err(|e| CliError::Internal(format!("cannot format summary.jsonl: {e}")))?;
        summary.push_str(&text);
        summary.push('\n');
        stats.resumed += usize::from(line.resumed);
        match line.status {
            Status::PlanFound => stats.plan_found += 1,
            Status::NoPlan => stats.no_plan += 1,
            Status::Error => stats.errors += 1,
        }
    }
    let mut o = Outputs::default();
    o.add("summary.jsonl", summary);
    o.write_all(&args.out)?;
    println!(
        "{} scenes in {:.2} s: {} plan found, {} no plan, {} failed ({} resumed); summary in {}",
        stats.scenes,
        t.elapsed().as_secs_f64(),
        stats.plan_found,
        stats.no_plan,
        stats.errors,
        stats.resumed,
        args.out.join("summary.jsonl").display()
    );
    Ok(stats)
}

fn progress_bar(len: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} batch [{bar:40}] {pos}/{len} scenes, eta {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn repeated_stems_get_numbered_folders() {
        let scenes: Vec<PathBuf> = ["a/x.ron", "b/x.ron", "y.ron", "c/x.ron"]
            .iter()
            .map(PathBuf::from)
            .collect();
        assert_eq!(result_names(&scenes), ["x", "x-2", "y", "x-3"]);
    }

    #[test]
    fn fnv_matches_the_reference_values() {
        let mut h = Fnv::new();
        h.write(b"a");
        assert_eq!(h.0, 0xaf63_dc4c_8601_ec8c);
    }
}
