//! Orientation-range tables: building them with a progress bar (`handey tables`, `cargo xtask
//! tables`) and finding or building the default one for a scene.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use handey_kinematics::{Robot, Table, TableRegion, TableSettings};
use handey_scene::Gripper;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::CliError;
use crate::output::warn;

/// Options of `handey tables` / `cargo xtask tables`.
///
/// The table covers the arm's whole reach, derived from the robot and the gripper (the
/// distance r of the gripper's reference point from the joint-1 axis up to the stretched
/// arm plus the tool, its height z within the shoulder height ± the same): it serves any
/// placement of the robot and any scene. For each (r, z) cell, normal and θ bin it stores the
/// IK branches that reach every pose of the entry and those that reach none; the planner
/// decides the rest itself with interval IK, so a coarser table plans the same grasps, only
/// more slowly.
#[derive(Args, Debug, Clone)]
pub struct TablesArgs {
    /// The robot URDF (its OPW parameters `<name>.opw.ron` may sit beside it).
    #[arg(long, default_value = "fixtures/robots/puma560.urdf")]
    pub robot: PathBuf,
    /// The gripper RON file (handey_scene::Gripper), or a scene file whose gripper to use.
    #[arg(long, default_value = "fixtures/grippers/parallel-jaw.ron")]
    pub gripper: PathBuf,
    /// Output table file (written atomically) [default: the cached default table the planner
    /// loads, in $HANDEY_TABLES, else $XDG_CACHE_HOME/handey, else ~/.cache/handey].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Side of the (r, z) cells, metres.
    #[arg(long, default_value_t = TableSettings::default().cell)]
    pub cell: f64,
    /// Number of grasp-plane normals (a Fibonacci lattice on the sphere).
    #[arg(long, default_value_t = TableSettings::default().normals)]
    pub normals: u32,
    /// Number of θ bins around the circle.
    #[arg(long, default_value_t = TableSettings::default().theta_bins)]
    pub theta_bins: u32,
    /// Levels of subdivision of an entry the interval IK leaves unsure (each halves r, z and θ).
    #[arg(long, default_value_t = TableSettings::default().refine)]
    pub refine: u32,
    /// Where the URDF's packages are and where its chain ends.
    #[command(flatten)]
    pub robot_source: crate::robot_args::RobotArgs,
}

impl TablesArgs {
    /// The default robot and gripper (paths relative to the repository root) with the default
    /// settings, written to `out` (`None`: the default cache file).
    pub fn defaults(out: Option<PathBuf>) -> TablesArgs {
        let s = TableSettings::default();
        TablesArgs {
            robot: PathBuf::from("fixtures/robots/puma560.urdf"),
            gripper: PathBuf::from("fixtures/grippers/parallel-jaw.ron"),
            out,
            cell: s.cell,
            normals: s.normals,
            theta_bins: s.theta_bins,
            refine: s.refine,
            robot_source: crate::robot_args::RobotArgs::default(),
        }
    }

    /// The table settings of these options.
    pub fn settings(&self) -> TableSettings {
        TableSettings {
            cell: self.cell,
            normals: self.normals,
            theta_bins: self.theta_bins,
            refine: self.refine,
        }
    }
}

pub use handey_planner::tool_spec;

/// A progress bar on standard error (hidden when it is not a terminal).
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} {what} [{{bar:40}}] {{pos}}/{{len}} entries, eta {{eta}}"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The message line describing a table build.
fn describe(
    robot: &Robot,
    tool_name: &str,
    settings: &TableSettings,
    region: &TableRegion,
) -> String {
    let [nr, nz] = settings.dims(region);
    format!(
        "{} + {tool_name}: the reach r ≤ {:.3} m, z ∈ [{:.3}, {:.3}] m (base frame) in {nr} x {nz} cells of {} m, {} normals, {} θ bins, {} refinement level(s)",
        crate::escape(robot.name()),
        region.r_max,
        region.z_min,
        region.z_max,
        settings.cell,
        settings.normals,
        settings.theta_bins,
        settings.refine
    )
}

/// Builds a table with a progress bar and writes it atomically (`handey tables`).
///
/// # Errors
/// Bad robot, gripper or settings; IO.
pub fn build_tables(args: &TablesArgs) -> Result<(), CliError> {
    if let Some(out) = &args.out {
        check_out_file(out)?;
    }
    let robot = args.robot_source.load(&args.robot)?;
    let gripper = load_gripper(&args.gripper)?;
    let tool = tool_spec(&gripper, &args.gripper.display().to_string());
    let settings = args.settings();
    let region = TableRegion::of(&robot, &tool.pose_flange_gripper)?;
    settings.validate(&region)?;
    let out = match &args.out {
        Some(p) => p.clone(),
        None => {
            handey_kinematics::default_table_path(&default_table_dir(), &robot, &tool, &settings)
        }
    };
    warn(format_args!(
        "building {}: {}",
        show(&out),
        describe(&robot, &tool.name, &settings, &region)
    ));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        remove_stale_temporaries(dir);
    }
    let start = Instant::now();
    let bar = progress_bar(settings.entry_count(&region), "table");
    let table = Table::build(&robot, &tool, &settings, |n| bar.inc(n))?;
    bar.finish_and_clear();
    table.save(&out)?;
    let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    let [sure, never, unsure] = table.header().counts;
    let all = (sure + never + unsure).max(1) as f64;
    warn(format_args!(
        "wrote {} ({:.2} MB; entry × branch: {:.1} % sure, {:.1} % never, {:.1} % unsure) in {:.1} s",
        show(&out),
        size as f64 / 1e6,
        100.0 * sure as f64 / all,
        100.0 * never as f64 / all,
        100.0 * unsure as f64 / all,
        start.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn show(path: &Path) -> String {
    crate::escape(&path.display().to_string())
}

/// `tables --out` writes a regular file or a new path, never through a device, FIFO, symbolic
/// link or folder (as root, `--out /dev/null` replaced `/dev/null`): checked before building.
fn check_out_file(out: &Path) -> Result<(), CliError> {
    let kind = match std::fs::symlink_metadata(out) {
        Err(_) => return Ok(()),
        Ok(m) if m.is_file() => return Ok(()),
        Ok(m) if m.is_dir() => "a folder",
        Ok(m) if m.file_type().is_symlink() => "a symbolic link",
        Ok(_) => "a device, FIFO or socket",
    };
    Err(CliError::Usage(format!(
        "--out {}: it is {kind}; give the path of a regular file or a new path",
        show(out)
    )))
}

/// The gripper of `path`: a gripper file, or else a scene file's gripper (the rebuild hint of
/// a table names the scene when the scene holds the gripper).
fn load_gripper(path: &Path) -> Result<Gripper, CliError> {
    match Gripper::load(path) {
        Ok(g) => Ok(g),
        Err(e @ handey_scene::SceneError::Parse { .. }) => match handey_scene::Scene::load(path) {
            Ok(scene) => Ok(scene.gripper),
            Err(_) => Err(e.into()),
        },
        Err(e) => Err(e.into()),
    }
}

/// The directory of cached default tables: `$HANDEY_TABLES`, else `$XDG_CACHE_HOME/handey`,
/// else `~/.cache/handey`, else `./.handey-cache`.
///
/// An empty variable counts as unset (`HANDEY_TABLES=""` made the current folder the cache).
pub fn default_table_dir() -> PathBuf {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    if let Some(d) = var("HANDEY_TABLES") {
        return PathBuf::from(d);
    }
    if let Some(d) = var("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("handey");
    }
    if let Some(h) = var("HOME") {
        return PathBuf::from(h).join(".cache").join("handey");
    }
    PathBuf::from(".handey-cache")
}

/// Age after which a hidden table temporary is stale whatever its process.
const STALE_TEMPORARY_SECS: u64 = 3600;

/// Removes the hidden temporaries (`.<name>.table.<pid>.tmp`) that killed builds left in the
/// cache `dir`: those of a process that no longer runs (where `/proc` tells), or older than an
/// hour.
fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let proc_known = Path::new("/proc/self").exists();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(stem) = name
            .strip_prefix('.')
            .and_then(|n| n.strip_suffix(".tmp"))
            .filter(|n| n.contains(".table."))
        else {
            continue;
        };
        if !e.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        let pid = stem.rsplit('.').next().and_then(|p| p.parse::<u32>().ok());
        let dead = match pid {
            Some(p) if p == std::process::id() => false,
            Some(p) => proc_known && !Path::new(&format!("/proc/{p}")).exists(),
            None => false,
        };
        let old = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age.as_secs() > STALE_TEMPORARY_SECS);
        if dead || old {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Loads the default table of `robot` + `gripper` from `dir`, building it (with a progress
/// bar on standard error) when it is missing or was built for something else (the message
/// says what differed).
///
/// # Errors
/// IO or kinematics errors.
pub fn default_table(
    dir: &Path,
    robot: &Robot,
    gripper: &Gripper,
    source: &str,
) -> Result<(Table, PathBuf, bool), CliError> {
    let tool = tool_spec(gripper, source);
    let settings = TableSettings::default();
    let path = handey_kinematics::default_table_path(dir, robot, &tool, &settings);
    if path.exists() {
        match Table::load(&path, robot, &tool, Some(&settings)) {
            Ok(t) => return Ok((t, path, false)),
            Err(e) => warn(format_args!(
                "note: rebuilding {}: {}",
                show(&path),
                crate::escape(&crate::error_chain(&e))
            )),
        }
    }
    remove_stale_temporaries(dir);
    let region = TableRegion::of(robot, &tool.pose_flange_gripper)?;
    warn(format_args!(
        "building the default orientation-range table (first use; cached in {}): {}",
        show(&path),
        describe(robot, &tool.name, &settings, &region)
    ));
    let bar = progress_bar(settings.entry_count(&region), "table");
    let table = Table::build(robot, &tool, &settings, |n| bar.inc(n))?;
    bar.finish_and_clear();
    // An unusable cache (read-only, full, a file where the folder goes, a folder where the
    // file goes) must not throw the built table away: plan with it and say so.
    if let Err(e) = table.save(&path) {
        warn(format_args!(
            "warning: the table was built but cannot be cached, so the next run builds it again: {}",
            crate::escape(&crate::error_chain(&e))
        ));
    }
    Ok((table, path, true))
}
