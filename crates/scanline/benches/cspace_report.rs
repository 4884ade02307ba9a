//! Side-by-side report: run-length C-space slice vs the previous per-pair merge, the dense
//! reference and the FFT baseline, as a markdown table (times by repeated runs with
//! `std::time::Instant`, best of ten batches, same slices, same run), then the θ-count scaling
//! of a whole stack of slices. With `HANDEY_PERF_JSON=<file>` the figures are also written there
//! as JSON (for `cargo xtask perf`).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use handey_scanline::dense::Bitmap;
use handey_scanline::{Coverage, Shape, cspace_obstacle, cspace_obstacle_per_pair, rasterize_many};

/// Time per call of `f`: the best of ten batch means (one batch for a zero budget), the batches together lasting at least
/// `budget` (at least `min_reps` calls in all). The best batch is the least disturbed by other
/// processes on a shared machine.
fn time<T>(budget: Duration, min_reps: u32, mut f: impl FnMut() -> T) -> Duration {
    black_box(f()); // warm-up
    // A zero budget (the slow dense loop) runs `min_reps` calls once.
    let batches = if budget.is_zero() { 1 } else { 10 };
    let batch_budget = budget / batches;
    let batch_reps = min_reps.div_ceil(batches).max(1);
    let mut best = Duration::MAX;
    for _ in 0..batches {
        let start = Instant::now();
        let mut reps = 0u32;
        while reps < batch_reps || start.elapsed() < batch_budget {
            black_box(f());
            reps += 1;
        }
        best = best.min(start.elapsed() / reps);
    }
    best
}

fn fmt(d: Duration) -> String {
    let us = d.as_secs_f64() * 1e6;
    if us < 1000.0 {
        format!("{us:.1} µs")
    } else {
        format!("{:.2} ms", us / 1000.0)
    }
}

fn main() {
    // `cargo bench` passes `--bench`; an optional number caps the largest grid.
    let max_n: u32 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(2048);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "Load average at start: {} (on {} CPUs)\n",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" "),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!(
        "| grid | θ (rad) | shape cells | obstacle runs | run pairs | intervals | output runs | run-length | ns / pair | per-pair merge | dense | FFT (M²) | dense / RL | FFT / RL | agree |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut summary = Vec::new();
    for n in [128u32, 256, 512, 1024, 2048] {
        if n > max_n {
            continue;
        }
        let s = common::scene(n);
        let reach = s
            .shapes
            .iter()
            .map(|x| common::reach(&x.1))
            .max()
            .unwrap_or(0);
        let mut fft = common::FftBaseline::new(&s.obstacles, reach);
        let dense_o = Bitmap::from_region(&s.obstacles);
        let (mut sum_rl, mut sum_fft, mut sum_dense, mut dense_count) = (0.0, 0.0, 0.0, 0);
        let mut sum_pp = 0.0;
        for (theta, shape) in &s.shapes {
            let (region, stats) = cspace_obstacle(&s.obstacles, shape);
            let t_rl = time(Duration::from_millis(200), 20, || {
                cspace_obstacle(&s.obstacles, shape)
            });
            // The previous merge (every run pair OR-ed into the bit rows), same slice.
            let pp_region = cspace_obstacle_per_pair(&s.obstacles, shape).0;
            let t_pp = time(Duration::from_millis(100), 5, || {
                cspace_obstacle_per_pair(&s.obstacles, shape)
            });
            sum_pp += t_pp.as_secs_f64();
            let fft_region = fft.slice(shape);
            let t_fft = time(Duration::from_millis(300), 3, || fft.slice(shape));
            // The dense quadruple loop is only run where it takes seconds at most.
            let dense = (n <= 512).then(|| {
                let d = dense_o.cspace(shape);
                let t = time(Duration::ZERO, 1, || dense_o.cspace(shape));
                (d, t)
            });
            let agree = fft_region == region
                && pp_region == region
                && dense
                    .as_ref()
                    .is_none_or(|(d, _)| *d == Bitmap::from_region(&region));
            let ns_pair = t_rl.as_secs_f64() * 1e9 / stats.run_pairs.max(1) as f64;
            let (dense_s, ratio_d) = match &dense {
                Some((_, t)) => {
                    sum_dense += t.as_secs_f64();
                    dense_count += 1;
                    (
                        fmt(*t),
                        format!("{:.0}×", t.as_secs_f64() / t_rl.as_secs_f64()),
                    )
                }
                None => ("—".to_string(), "—".to_string()),
            };
            sum_rl += t_rl.as_secs_f64();
            sum_fft += t_fft.as_secs_f64();
            println!(
                "| {n}² | {theta:.1} | {} | {} | {} | {} | {} | {} | {ns_pair:.2} | {} | {dense_s} | {} ({}²) | {ratio_d} | {:.0}× | {} |",
                shape.area(),
                s.obstacles.run_count(),
                stats.run_pairs,
                stats.intervals,
                stats.output_runs,
                fmt(t_rl),
                fmt(t_pp),
                fmt(t_fft),
                fft.size(),
                t_fft.as_secs_f64() / t_rl.as_secs_f64(),
                if agree { "yes" } else { "NO" },
            );
        }
        let k = s.shapes.len() as f64;
        summary.push((
            n,
            sum_rl / k,
            sum_pp / k,
            sum_fft / k,
            (dense_count > 0).then(|| sum_dense / f64::from(dense_count)),
        ));
    }
    println!();
    println!("Mean per slice over the orientations:");
    println!();
    println!("| grid | run-length | per-pair merge | FFT | dense | FFT / RL | dense / RL |");
    println!("|---|---|---|---|---|---|---|");
    let summary_json = summary.clone();
    for (n, rl, pp, f, d) in summary {
        let d_s = d.map_or("—".into(), |d| fmt(Duration::from_secs_f64(d)));
        let d_r = d.map_or("—".into(), |d| format!("{:.0}×", d / rl));
        println!(
            "| {n}² | {} | {} | {} | {d_s} | {:.0}× | {d_r} |",
            fmt(Duration::from_secs_f64(rl)),
            fmt(Duration::from_secs_f64(pp)),
            fmt(Duration::from_secs_f64(f)),
            f / rl
        );
    }
    println!();
    let (frame, tris) = common::triangles(300);
    let mut raster = Vec::new();
    for cov in [Coverage::CellCentre, Coverage::Conservative] {
        let t = time(Duration::from_millis(200), 20, || {
            rasterize_many(&tris, &frame, cov).unwrap()
        });
        println!("rasterize_many: 300 triangles on 250², {cov:?}: {}", fmt(t));
        raster.push(t.as_secs_f64());
    }

    // θ-count scaling: the whole stack of K slices (shapes at θ = 2πk/K, conservative) for the
    // fixed scene at 512² (or the largest grid run), run-length and FFT.
    let n_theta = max_n.min(512);
    let s = common::scene(n_theta);
    println!();
    println!("θ-count scaling at {n_theta}² (all K slices, shapes built outside the timing):");
    println!();
    println!("| K slices | run-length total | per slice | FFT total | FFT / RL |");
    println!("|---|---|---|---|---|");
    let mut scaling = Vec::new();
    for k in [16u32, 32, 64, 128, 256] {
        let shapes: Vec<_> = (0..k)
            .map(|i| {
                let th = std::f64::consts::TAU * f64::from(i) / f64::from(k);
                Shape::from_polygons(&common::gripper(th), s.frame.cell, Coverage::Conservative)
                    .unwrap()
            })
            .collect();
        let reach = shapes.iter().map(common::reach).max().unwrap_or(0);
        let mut fft = common::FftBaseline::new(&s.obstacles, reach);
        let t_rl = time(Duration::from_millis(300), 3, || {
            shapes
                .iter()
                .map(|sh| cspace_obstacle(&s.obstacles, sh).0.area())
                .sum::<u64>()
        });
        let t_fft = time(Duration::ZERO, 1, || {
            shapes.iter().map(|sh| fft.slice(sh).area()).sum::<u64>()
        });
        println!(
            "| {k} | {} | {} | {} | {:.0}× |",
            fmt(t_rl),
            fmt(t_rl / k),
            fmt(t_fft),
            t_fft.as_secs_f64() / t_rl.as_secs_f64()
        );
        scaling.push((k, t_rl.as_secs_f64(), t_fft.as_secs_f64()));
    }

    // Machine-readable copy for `cargo xtask perf`.
    if let Some(path) = std::env::var_os("HANDEY_PERF_JSON") {
        let num = |v: f64| format!("{v:e}");
        let grids: Vec<String> = summary_json
            .iter()
            .map(|(n, rl, pp, f, d)| {
                format!(
                    "    {{\"n\": {n}, \"run_length_s\": {}, \"per_pair_merge_s\": {}, \"fft_s\": {}, \"dense_s\": {}}}",
                    num(*rl),
                    num(*pp),
                    num(*f),
                    d.map_or("null".to_string(), num)
                )
            })
            .collect();
        let theta: Vec<String> = scaling
            .iter()
            .map(|(k, rl, f)| {
                format!(
                    "    {{\"slices\": {k}, \"run_length_total_s\": {}, \"fft_total_s\": {}}}",
                    num(*rl),
                    num(*f)
                )
            })
            .collect();
        let json = format!(
            "{{\n  \"what\": \"mean time per C-space slice over 4 orientations, best of 10 batches; dense only up to 512²\",\n  \"grids\": [\n{}\n  ],\n  \"theta_scaling_grid\": {n_theta},\n  \"theta_scaling\": [\n{}\n  ],\n  \"rasterize_300_triangles_250_s\": {{\"cell_centre\": {}, \"conservative\": {}}}\n}}\n",
            grids.join(",\n"),
            theta.join(",\n"),
            num(raster[0]),
            num(raster[1])
        );
        std::fs::write(&path, json).unwrap();
    }
}
