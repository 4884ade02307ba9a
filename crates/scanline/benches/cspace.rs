//! Divan benchmarks: run-length C-space slice vs dense reference, word-parallel bitmap, FFT and
//! pair-packed FFT baselines, rasterisation.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use handey_scanline::dense::Bitmap;
use handey_scanline::{Coverage, CspaceSlice, cspace_obstacle, rasterize_many};

fn main() {
    divan::main();
}

/// One C-space slice per iteration, cycling through the orientations.
#[divan::bench(args = [128, 256, 512, 1024, 2048])]
fn cspace_run_length(bencher: divan::Bencher, n: u32) {
    let s = common::scene(n);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % s.shapes.len();
        cspace_obstacle(&s.obstacles, &s.shapes[k].1)
    });
}

/// The previous per-pair merge, for comparison.
#[divan::bench(args = [128, 256, 512, 1024, 2048])]
fn cspace_per_pair(bencher: divan::Bencher, n: u32) {
    let s = common::scene(n);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % s.shapes.len();
        handey_scanline::cspace_obstacle_per_pair(&s.obstacles, &s.shapes[k].1)
    });
}

/// The same, into a reused slice with the three gripper parts added separately.
#[divan::bench(args = [256, 1024])]
fn cspace_slice_parts(bencher: divan::Bencher, n: u32) {
    let s = common::scene(n);
    let cell = s.frame.cell;
    let parts: Vec<_> = common::gripper(0.6)
        .iter()
        .map(|p| handey_scanline::Shape::from_polygon(p, cell, Coverage::Conservative).unwrap())
        .collect();
    let mut slice = CspaceSlice::new(n, n);
    bencher.bench_local(|| {
        slice.clear();
        for p in &parts {
            slice.add_obstacle(&s.obstacles, p);
        }
        slice.to_region()
    });
}

#[divan::bench(args = [128, 256], sample_count = 5, sample_size = 1)]
fn cspace_dense(bencher: divan::Bencher, n: u32) {
    let s = common::scene(n);
    let o = Bitmap::from_region(&s.obstacles);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % s.shapes.len();
        o.cspace(&s.shapes[k].1)
    });
}

#[divan::bench(args = [128, 256, 512, 1024], sample_count = 10, sample_size = 1)]
fn cspace_fft(bencher: divan::Bencher, n: u32) {
    let s = common::scene(n);
    let reach = s.reach();
    let mut fft = common::FftBaseline::new(&s.obstacles, reach);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % s.shapes.len();
        fft.slice(&s.shapes[k].1)
    });
}

/// Run-length with the obstacle chains rebuilt per slice (first use of an obstacle region).
#[divan::bench(args = [128, 256, 512, 1024, 2048])]
fn cspace_run_length_chains_rebuilt(bencher: divan::Bencher, n: u32) {
    let s = common::scene(n);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % s.shapes.len();
        handey_scanline::cspace_obstacle_uncached(&s.obstacles, &s.shapes[k].1)
    });
}

/// Word-parallel bitmap (output left as bit rows).
#[divan::bench(args = [128, 256, 512, 1024, 2048])]
fn cspace_bitmap_word(bencher: divan::Bencher, n: u32) {
    let s = common::scene(n);
    let reach = s.reach();
    let max_run = s.max_run();
    let b = common::WordBitmap::new(&s.obstacles, reach, max_run);
    let mut bits = Vec::new();
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % s.shapes.len();
        b.slice_into(&s.shapes[k].1, &mut bits);
        bits.len()
    });
}

/// Pair-packed FFT: one iteration is one pair of slices (two orientations).
#[divan::bench(types = [f64, f32], args = [128, 256, 512, 1024], sample_count = 10, sample_size = 1)]
fn cspace_fft_pair<T: rustfft::FftNum + rustfft::num_traits::Float>(
    bencher: divan::Bencher,
    n: u32,
) {
    let s = common::scene(n);
    let reach = s.reach();
    let mut fft = common::PairFft::<T>::new(&s.obstacles, reach);
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 2) % s.shapes.len();
        fft.pair(&s.shapes[k].1, &s.shapes[k + 1].1)
    });
}

/// 300 small triangles on a 250² grid in one pass (projection's use).
#[divan::bench(args = ["centre", "conservative"])]
fn rasterize_300_triangles(bencher: divan::Bencher, coverage: &str) {
    let coverage = if coverage == "centre" {
        Coverage::CellCentre
    } else {
        Coverage::Conservative
    };
    let (frame, tris) = common::triangles(300);
    bencher.bench_local(|| rasterize_many(&tris, &frame, coverage).unwrap());
}
