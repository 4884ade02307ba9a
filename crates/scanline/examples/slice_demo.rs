//! Demo: a gripper-like shape among non-convex obstacles; one C-space slice written as a PBM.
//!
//! Usage: `cargo run --release -p handey-scanline --example slice_demo -- OUT.pbm [THETA_RAD] [CELLS]`
//!
//! The image is `CELLS × CELLS` (default 256) over a 1 m square; black pixels are forbidden
//! reference positions of the gripper at orientation THETA (default 0.6 rad), with the
//! obstacles themselves drawn black too. Row 0 of the image is the top (largest y).

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use handey_scanline::{Coverage, CspaceSlice, Frame, Polygon, Region, Shape, rasterize_many};

/// Non-convex obstacles: an L, a U with a slot, a star, a frame with a hole (metres).
fn obstacles() -> Vec<Polygon> {
    let star = Polygon::from_ring(
        (0..14)
            .map(|i| {
                let a = std::f64::consts::PI * f64::from(i) / 7.0;
                let r = if i % 2 == 0 { 0.11 } else { 0.05 };
                [0.72 + r * a.cos(), 0.70 + r * a.sin()]
            })
            .collect(),
    );
    vec![
        Polygon::from_ring(vec![
            [0.10, 0.10],
            [0.40, 0.10],
            [0.40, 0.16],
            [0.16, 0.16],
            [0.16, 0.42],
            [0.10, 0.42],
        ]),
        Polygon::from_ring(vec![
            [0.55, 0.10],
            [0.90, 0.10],
            [0.90, 0.40],
            [0.80, 0.40],
            [0.80, 0.18],
            [0.65, 0.18],
            [0.65, 0.40],
            [0.55, 0.40],
        ]),
        star,
        Polygon::new(vec![
            vec![[0.12, 0.58], [0.42, 0.62], [0.40, 0.90], [0.10, 0.86]],
            vec![[0.18, 0.66], [0.35, 0.68], [0.34, 0.83], [0.17, 0.80]],
        ]),
    ]
}

/// The gripper in its own frame, rotated by `theta`: two fingers and a palm (metres).
fn gripper(theta: f64) -> Vec<Polygon> {
    vec![
        Polygon::rect([-0.045, -0.03], [-0.03, 0.03]),
        Polygon::rect([0.03, -0.03], [0.045, 0.03]),
        Polygon::rect([-0.06, -0.06], [0.06, -0.03]),
    ]
    .into_iter()
    .map(|p| p.rotated(theta))
    .collect()
}

/// Binary PBM (P4), top row first.
fn pbm(region: &Region) -> Vec<u8> {
    let (w, h) = (region.width() as usize, region.height() as usize);
    let stride = w.div_ceil(8);
    let mut out = format!("P4\n{w} {h}\n").into_bytes();
    for j in (0..h).rev() {
        let mut row = vec![0u8; stride];
        for r in region.row(j as i32) {
            for i in r.start as usize..r.end as usize {
                row[i / 8] |= 0x80 >> (i % 8);
            }
        }
        out.extend_from_slice(&row);
    }
    out
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    drop(f);
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

fn run(out: &Path, theta: f64, cells: u32) -> Result<String, Box<dyn std::error::Error>> {
    let frame = Frame::new([0.0, 0.0], 1.0 / f64::from(cells), cells, cells)?;
    let obstacle_region = rasterize_many(&obstacles(), &frame, Coverage::Conservative)?;
    let mut slice = CspaceSlice::new(frame.width, frame.height);
    for part in gripper(theta) {
        let shape = Shape::from_polygon(&part, frame.cell, Coverage::Conservative)?;
        slice.add_obstacle(&obstacle_region, &shape);
    }
    let (forbidden, stats) = slice.finish_with_stats();
    let image = forbidden.union(&obstacle_region);
    write_atomic(out, &pbm(&image)).map_err(|e| {
        format!(
            "cannot write {}: {e} (does the directory exist and is it writable?)",
            out.display()
        )
    })?;
    let free = u64::from(cells) * u64::from(cells) - forbidden.area();
    Ok(format!(
        "wrote {}: {cells}x{cells} slice at theta = {theta} rad, {} forbidden / {free} free cells, {} run pairs, {} output runs",
        out.display(),
        forbidden.area(),
        stats.run_pairs,
        stats.output_runs
    ))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first() else {
        eprintln!("usage: slice_demo OUT.pbm [THETA_RAD] [CELLS]");
        return ExitCode::from(2);
    };
    let theta = match args.get(1).map(|s| s.parse::<f64>()) {
        None => 0.6,
        Some(Ok(t)) if t.is_finite() => t,
        Some(_) => {
            eprintln!(
                "slice_demo: THETA_RAD must be a finite number of radians, got {:?}",
                args[1]
            );
            return ExitCode::from(2);
        }
    };
    let cells = match args.get(2).map(|s| s.parse::<u32>()) {
        None => 256,
        Some(Ok(n)) if (8..=4096).contains(&n) => n,
        Some(_) => {
            eprintln!(
                "slice_demo: CELLS must be an integer in 8..=4096, got {:?}",
                args[2]
            );
            return ExitCode::from(2);
        }
    };
    match run(Path::new(out), theta, cells) {
        Ok(msg) => {
            println!("{msg}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("slice_demo: {e}");
            ExitCode::FAILURE
        }
    }
}
