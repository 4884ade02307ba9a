//! The `handey` command line as a library: `plan` (plan.json with the complete motion, the
//! SVG figures of the paper's Figures 9–14, the joint-space Figure 15 and the 3-D `plan.html`),
//! `batch` (many scenes on all cores, resumable, with a JSONL summary), `cspace` (the C-space
//! stages as PBM files), `tables` (orientation-range tables), `export`
//! (a plan's timed trajectory as ROS JointTrajectory JSON or CSV). `cargo
//! xtask tables` reuses [`tables::build_tables`]. Every output is staged in memory and written
//! atomically ([`output::Outputs`]).
//!
//! Exit codes of the binary: 0 a plan was found (or the command succeeded), 1 no plan exists,
//! 2 bad input (the message names the file and what to fix), 3 an internal error (a bug).
//!
//! ```
//! use handey_cli::commands::pbm;
//! use handey_scanline::Region;
//! let bytes = pbm(&Region::rect(10, 2, 0, 0, 1, 1));
//! assert_eq!(&bytes[..8], b"P4\n10 2\n");
//! assert_eq!(bytes[8], 0x80);
//! ```

pub mod batch;
pub mod commands;
mod error;
pub mod explain;
pub mod export;
mod figures;
mod joint_figure;
pub mod output;
pub mod regrasp;
pub mod robot_args;
mod stopwatch;
mod style;
pub mod tables;
mod trajectory_figure;
mod view;

pub use error::CliError;
pub use figures::figures;

/// `text` with its control characters escaped (`\u{1b}` for ESC, `\n` for a newline), so
/// that names and paths from files cannot change the terminal or split a message line.
pub fn escape(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().collect()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// An error and its chain of sources on one line (`a: b: c`), as the binary prints it.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let text = s.to_string();
        // Transparent wrappers repeat their source's message: print it once.
        if !out.ends_with(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        source = s.source();
    }
    out
}
