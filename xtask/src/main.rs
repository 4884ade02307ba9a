//! `cargo xtask`: project automation. `cargo xtask tables` builds an orientation-range table
//! (the same command as `handey tables`, sharing its code in `handey_cli::tables`); `cargo
//! xtask perf` runs the report benches and regenerates `docs/PERFORMANCE.md` and `docs/perf/`.

mod perf;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use handey_cli::tables::{TablesArgs, build_tables};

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
    /// Run the report benches (scanline report, projection, kinematics, armspace, planner,
    /// gross; one core each), build the default table, and write docs/PERFORMANCE.md,
    /// docs/perf/*.json and docs/perf/scanline-vs-n.svg from that one run.
    Perf(perf::PerfArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Tables(args) => build_tables(args).map_err(|e| e.to_string()),
        Command::Perf(args) => perf::perf(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
