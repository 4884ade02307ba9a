//! Side-by-side report: run-length C-space slice vs the previous per-pair merge, the dense
//! reference, the word-parallel bitmap, the FFT baseline and the pair-packed FFT (f64, f32), as
//! a markdown table (times by repeated runs with
//! `std::time::Instant`, best of ten batches, same slices, same run), then the θ-count scaling
//! of a whole stack of slices. With `HANDEY_PERF_JSON=<file>` the figures are also written there
//! as JSON (for `cargo xtask perf`).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use handey_scanline::dense::Bitmap;
use handey_scanline::{
    Coverage, Shape, cspace_obstacle, cspace_obstacle_per_pair, cspace_obstacle_uncached,
    rasterize_many,
};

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

/// Sums over the orientations of one grid.
#[derive(Default)]
struct Sums {
    rl: f64,
    cold: f64,
    pp: f64,
    bitmap: f64,
    p64: f64,
    p32: f64,
    fft: f64,
    dense: f64,
    dense_count: u32,
}

/// Mean seconds per slice of one grid (`dense` where run).
struct Summary {
    n: u32,
    rl: f64,
    cold: f64,
    pp: f64,
    bitmap: f64,
    p64: f64,
    p32: f64,
    fft: f64,
    dense: Option<f64>,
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
        "| grid | θ (rad) | shape cells | obstacle runs | run pairs | intervals | output runs | run-length | ns / pair | RL, chains rebuilt | per-pair merge | bitmap (word) | FFT pair f32 | FFT pair f64 | FFT (M²) | dense | agree |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut summary = Vec::new();
    for n in [128u32, 256, 512, 1024, 2048] {
        if n > max_n {
            continue;
        }
        let s = common::scene(n);
        let reach = s.reach();
        let max_run = s.max_run();
        let mut fft = common::FftBaseline::new(&s.obstacles, reach);
        let mut p64 = common::PairFft::<f64>::new(&s.obstacles, reach);
        let mut p32 = common::PairFft::<f32>::new(&s.obstacles, reach);
        let bitmap = common::WordBitmap::new(&s.obstacles, reach, max_run);
        let mut bits = Vec::new();
        let dense_o = Bitmap::from_region(&s.obstacles);
        let mut sum = Sums::default();
        let rl_regions: Vec<_> = s
            .shapes
            .iter()
            .map(|(_, sh)| cspace_obstacle(&s.obstacles, sh).0)
            .collect();
        for (k, (theta, shape)) in s.shapes.iter().enumerate() {
            let (region, stats) = cspace_obstacle(&s.obstacles, shape);
            let t_rl = time(Duration::from_millis(200), 20, || {
                cspace_obstacle(&s.obstacles, shape)
            });
            let cold_region = cspace_obstacle_uncached(&s.obstacles, shape).0;
            let t_cold = time(Duration::from_millis(100), 10, || {
                cspace_obstacle_uncached(&s.obstacles, shape)
            });
            // The previous merge (every run pair OR-ed into the bit rows), same slice.
            let pp_region = cspace_obstacle_per_pair(&s.obstacles, shape).0;
            let t_pp = time(Duration::from_millis(100), 5, || {
                cspace_obstacle_per_pair(&s.obstacles, shape)
            });
            bitmap.slice_into(shape, &mut bits);
            let bm_region = bitmap.to_region(&bits);
            let t_bm = time(Duration::from_millis(100), 5, || {
                bitmap.slice_into(shape, &mut bits);
                bits.len()
            });
            // Pair-packed: this slice with the next orientation's, half the pair's time each.
            let k2 = (k + 1) % s.shapes.len();
            let other = &s.shapes[k2].1;
            let pair_ok = |(a, b): (handey_scanline::Region, handey_scanline::Region)| {
                a == region && b == rl_regions[k2]
            };
            let p64_ok = pair_ok(p64.pair(shape, other));
            let t_p64 = time(Duration::from_millis(200), 3, || p64.pair(shape, other)) / 2;
            let p32_ok = pair_ok(p32.pair(shape, other));
            let t_p32 = time(Duration::from_millis(200), 3, || p32.pair(shape, other)) / 2;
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
                && cold_region == region
                && bm_region == region
                && p64_ok
                && p32_ok
                && dense
                    .as_ref()
                    .is_none_or(|(d, _)| *d == Bitmap::from_region(&region));
            let ns_pair = t_rl.as_secs_f64() * 1e9 / stats.run_pairs.max(1) as f64;
            let dense_s = match &dense {
                Some((_, t)) => {
                    sum.dense += t.as_secs_f64();
                    sum.dense_count += 1;
                    fmt(*t)
                }
                None => "—".to_string(),
            };
            sum.rl += t_rl.as_secs_f64();
            sum.cold += t_cold.as_secs_f64();
            sum.pp += t_pp.as_secs_f64();
            sum.bitmap += t_bm.as_secs_f64();
            sum.p64 += t_p64.as_secs_f64();
            sum.p32 += t_p32.as_secs_f64();
            sum.fft += t_fft.as_secs_f64();
            println!(
                "| {n}² | {theta:.1} | {} | {} | {} | {} | {} | {} | {ns_pair:.2} | {} | {} | {} | {} | {} | {} ({}²) | {dense_s} | {} |",
                shape.area(),
                s.obstacles.run_count(),
                stats.run_pairs,
                stats.intervals,
                stats.output_runs,
                fmt(t_rl),
                fmt(t_cold),
                fmt(t_pp),
                fmt(t_bm),
                fmt(t_p32),
                fmt(t_p64),
                fmt(t_fft),
                fft.size(),
                if agree { "yes" } else { "NO" },
            );
        }
        let k = s.shapes.len() as f64;
        summary.push(Summary {
            n,
            rl: sum.rl / k,
            cold: sum.cold / k,
            pp: sum.pp / k,
            bitmap: sum.bitmap / k,
            p64: sum.p64 / k,
            p32: sum.p32 / k,
            fft: sum.fft / k,
            dense: (sum.dense_count > 0).then(|| sum.dense / f64::from(sum.dense_count)),
        });
    }
    println!();
    println!(
        "Mean per slice over the orientations (ratios: baseline time / run-length time, same run):"
    );
    println!();
    println!(
        "| grid | run-length | RL, chains rebuilt | per-pair merge | bitmap (word) | FFT pair f32 | FFT pair f64 | FFT | dense | bitmap / RL | FFT pair f32 / RL | FFT pair f64 / RL | FFT / RL | dense / RL |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let f = |v: f64| fmt(Duration::from_secs_f64(v));
    for g in &summary {
        let r = |v: f64| format!("{:.1}×", v / g.rl);
        println!(
            "| {}² | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            g.n,
            f(g.rl),
            f(g.cold),
            f(g.pp),
            f(g.bitmap),
            f(g.p32),
            f(g.p64),
            f(g.fft),
            g.dense.map_or("—".into(), f),
            r(g.bitmap),
            r(g.p32),
            r(g.p64),
            r(g.fft),
            g.dense.map_or("—".into(), |d| format!("{:.0}×", d / g.rl)),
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
        let grids: Vec<String> = summary
            .iter()
            .map(|g| {
                format!(
                    "    {{\"n\": {}, \"run_length_s\": {}, \"run_length_chains_rebuilt_s\": {}, \"per_pair_merge_s\": {}, \"bitmap_word_s\": {}, \"fft_pair_f32_s\": {}, \"fft_pair_f64_s\": {}, \"fft_s\": {}, \"dense_s\": {}}}",
                    g.n,
                    num(g.rl),
                    num(g.cold),
                    num(g.pp),
                    num(g.bitmap),
                    num(g.p32),
                    num(g.p64),
                    num(g.fft),
                    g.dense.map_or("null".to_string(), num)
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
            "{{\n  \"what\": \"mean time per C-space slice over 4 orientations, best of 10 batches; dense only up to 512²; pair-packed FFT: half a pair's time; bitmap: output left as bit rows\",\n  \"grids\": [\n{}\n  ],\n  \"theta_scaling_grid\": {n_theta},\n  \"theta_scaling\": [\n{}\n  ],\n  \"rasterize_300_triangles_250_s\": {{\"cell_centre\": {}, \"conservative\": {}}}\n}}\n",
            grids.join(",\n"),
            theta.join(",\n"),
            num(raster[0]),
            num(raster[1])
        );
        std::fs::write(&path, json).unwrap();
    }
}
