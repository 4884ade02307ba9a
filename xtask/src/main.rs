//! `cargo xtask`: project automation; `cargo xtask tables` builds an orientation-range table.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use handey_kinematics::{Robot, Table, TableSettings, ToolSpec};
use indicatif::{ProgressBar, ProgressStyle};

/// Project automation for handey.
#[derive(Parser)]
#[command(name = "cargo xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build a kinematics orientation-range table for a robot and a gripper.
    ///
    /// For every cell of the region box (robot base frame) and every tabulated grasp-plane
    /// normal, stores the θ ranges (gripper rotation about the normal) with an IK solution
    /// within the joint limits, per configuration branch. Runs in parallel; Ctrl-C leaves no
    /// partial file (the table is written to a temporary file and renamed).
    Tables(TablesArgs),
}

#[derive(Args)]
struct TablesArgs {
    /// The robot URDF (its OPW parameters `<name>.opw.ron` must sit beside it).
    #[arg(long, default_value = "fixtures/robots/puma560.urdf")]
    robot: PathBuf,
    /// The gripper RON file (handey_scene::Gripper).
    #[arg(long, default_value = "fixtures/grippers/parallel-jaw.ron")]
    gripper: PathBuf,
    /// Output table file.
    #[arg(long)]
    out: PathBuf,
    /// Region box in the robot base frame: x0 y0 z0 x1 y1 z1 (metres).
    #[arg(long = "box", num_args = 6, allow_negative_numbers = true, value_names = ["X0", "Y0", "Z0", "X1", "Y1", "Z1"])]
    region_box: Option<Vec<f64>>,
    /// Region cell side, metres.
    #[arg(long)]
    region_cell: Option<f64>,
    /// Number of grasp-plane normals (Fibonacci sphere).
    #[arg(long)]
    normals: Option<u32>,
    /// Number of θ samples around the circle.
    #[arg(long)]
    theta_samples: Option<u32>,
    /// Minimum range width kept, radians.
    #[arg(long)]
    min_width: Option<f64>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Tables(args) => tables(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// The tool description of a gripper file.
fn tool_spec(path: &Path) -> Result<ToolSpec, String> {
    let gripper = handey_scene::Gripper::load(path).map_err(|e| e.to_string())?;
    Ok(ToolSpec {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "gripper".into()),
        fingerprint: gripper.fingerprint(),
        source: path.display().to_string(),
        pose_flange_gripper: gripper.pose_flange_gripper(),
    })
}

fn tables(args: &TablesArgs) -> Result<(), String> {
    let robot = Robot::from_urdf_file(&args.robot).map_err(|e| e.to_string())?;
    let tool = tool_spec(&args.gripper)?;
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
    settings.validate().map_err(|e| e.to_string())?;
    let [nx, ny, nz] = settings.dims();
    eprintln!(
        "building {} for {} + {}: {nx}x{ny}x{nz} regions, {} normals, {} θ samples",
        args.out.display(),
        robot.name(),
        tool.name,
        settings.normals,
        settings.theta_samples
    );
    let bar = ProgressBar::new(settings.sample_point_count());
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} points, eta {eta}")
            .map_err(|e| e.to_string())?
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let table =
        Table::build(&robot, &tool, &settings, |n| bar.inc(n)).map_err(|e| e.to_string())?;
    bar.finish();
    table.save(&args.out).map_err(|e| e.to_string())?;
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
