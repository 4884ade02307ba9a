//! Orientation-range tables: building them with a progress bar (`handey tables`, `cargo xtask
//! tables`) and finding or building the default one for a scene.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use handey_kinematics::{Robot, Table, TableSettings};
use handey_scene::Gripper;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::CliError;

/// Options of `handey tables` / `cargo xtask tables`.
#[derive(Args, Debug, Clone)]
pub struct TablesArgs {
    /// The robot URDF (its OPW parameters `<name>.opw.ron` must sit beside it).
    #[arg(long, default_value = "fixtures/robots/puma560.urdf")]
    pub robot: PathBuf,
    /// The gripper RON file (handey_scene::Gripper).
    #[arg(long, default_value = "fixtures/grippers/parallel-jaw.ron")]
    pub gripper: PathBuf,
    /// Output table file (written atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Region box in the robot base frame: x0 y0 z0 x1 y1 z1 (metres).
    #[arg(long = "box", num_args = 6, allow_negative_numbers = true, value_names = ["X0", "Y0", "Z0", "X1", "Y1", "Z1"])]
    pub region_box: Option<Vec<f64>>,
    /// Region cell side, metres.
    #[arg(long)]
    pub region_cell: Option<f64>,
    /// Number of grasp-plane normals (Fibonacci sphere).
    #[arg(long)]
    pub normals: Option<u32>,
    /// Number of θ samples around the circle.
    #[arg(long)]
    pub theta_samples: Option<u32>,
    /// Minimum range width kept, radians.
    #[arg(long)]
    pub min_width: Option<f64>,
}

pub use handey_planner::tool_spec;

/// A progress bar on standard error (hidden when it is not a terminal).
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} {what} [{{bar:40}}] {{pos}}/{{len}} points, eta {{eta}}"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Builds a table with a progress bar and writes it atomically (`handey tables`).
///
/// # Errors
/// Bad robot, gripper or settings; IO.
pub fn build_tables(args: &TablesArgs) -> Result<(), CliError> {
    let robot = Robot::from_urdf_file(&args.robot)?;
    let gripper = Gripper::load(&args.gripper)?;
    let tool = tool_spec(&gripper, &args.gripper.display().to_string());
    let mut settings = TableSettings::default();
    if let Some(b) = &args.region_box
        && let [x0, y0, z0, x1, y1, z1] = b.as_slice()
    {
        settings.region_min = [*x0, *y0, *z0];
        settings.region_max = [*x1, *y1, *z1];
    }
    if let Some(v) = args.region_cell {
        settings.region_cell = v;
    }
    if let Some(v) = args.normals {
        settings.normals = v;
    }
    if let Some(v) = args.theta_samples {
        settings.theta_samples = v;
        if args.min_width.is_none() {
            settings.min_width = 2.0 * std::f64::consts::TAU / f64::from(v);
        }
    }
    if let Some(v) = args.min_width {
        settings.min_width = v;
    }
    settings.validate()?;
    let [nx, ny, nz] = settings.dims();
    eprintln!(
        "building {} for {} + {}: {nx}x{ny}x{nz} regions, {} normals, {} θ samples",
        args.out.display(),
        robot.name(),
        tool.name,
        settings.normals,
        settings.theta_samples
    );
    let start = Instant::now();
    let bar = progress_bar(settings.sample_point_count(), "table");
    let table = Table::build(&robot, &tool, &settings, |n| bar.inc(n))?;
    bar.finish_and_clear();
    table.save(&args.out)?;
    let size = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "wrote {} ({} ranges, {:.2} MB) in {:.1} s",
        args.out.display(),
        table.range_count(),
        size as f64 / 1e6,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The directory of cached default tables: `$HANDEY_TABLES`, else `$XDG_CACHE_HOME/handey`,
/// else `~/.cache/handey`, else `./.handey-cache`.
pub fn default_table_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("HANDEY_TABLES") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("handey");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache").join("handey");
    }
    PathBuf::from(".handey-cache")
}

/// Loads the default table of `robot` + `gripper` from `dir`, building it (with a progress
/// bar on standard error) when it is missing or was built for something else.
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
    let existed = path.exists();
    if existed {
        match Table::load(&path, robot, &tool, Some(&settings)) {
            Ok(t) => return Ok((t, path, false)),
            Err(e) => eprintln!("note: rebuilding {}: {e}", path.display()),
        }
    }
    eprintln!(
        "building the default orientation-range table for {} (first use; cached in {})",
        robot.name(),
        path.display()
    );
    let bar = progress_bar(settings.sample_point_count(), "table");
    let table = Table::build(robot, &tool, &settings, |n| bar.inc(n))?;
    bar.finish_and_clear();
    table.save(&path)?;
    Ok((table, path, true))
}
