//! Shared benchmark fixtures: a cluttered scene, a gripper-like shape, and the baselines (FFT,
//! pair-packed FFT, word-parallel bitmap).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use handey_scanline::{Coverage, Frame, Polygon, Region, Shape, rasterize_many};

mod pair_fft;
mod word_bitmap;

pub use pair_fft::PairFft;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
pub use word_bitmap::WordBitmap;

/// Side of the benchmark scene (metres).
pub const SIDE: f64 = 1.0;

/// Orientations timed per grid.
pub const THETAS: [f64; 4] = [0.0, 0.6, 1.3, 2.4];

/// A small deterministic xorshift generator.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed | 1)
    }
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next_f64()
    }
}

/// A cluttered scene of non-convex obstacles in the unit square: L-shapes, stars, and frames
/// with holes (fixed seed).
pub fn obstacle_polygons() -> Vec<Polygon> {
    let mut rng = Rng::new(0x5eed_1234);
    let mut out = Vec::new();
    for k in 0..18 {
        let c = [rng.range(0.05, 0.95), rng.range(0.05, 0.95)];
        let s = rng.range(0.04, 0.10);
        let th = rng.range(0.0, std::f64::consts::TAU);
        let p = match k % 3 {
            0 => Polygon::from_ring(vec![
                [0.0, 0.0],
                [2.0 * s, 0.0],
                [2.0 * s, 0.5 * s],
                [0.5 * s, 0.5 * s],
                [0.5 * s, 2.0 * s],
                [0.0, 2.0 * s],
            ]),
            1 => {
                let n = 7;
                Polygon::from_ring(
                    (0..2 * n)
                        .map(|i| {
                            let a = std::f64::consts::PI * i as f64 / n as f64;
                            let r = if i % 2 == 0 { s } else { 0.45 * s };
                            [r * a.cos(), r * a.sin()]
                        })
                        .collect(),
                )
            }
            _ => Polygon::new(vec![
                vec![[-s, -s], [s, -s], [s, s], [-s, s]],
                vec![
                    [-0.6 * s, -0.6 * s],
                    [0.6 * s, -0.6 * s],
                    [0.6 * s, 0.6 * s],
                    [-0.6 * s, 0.6 * s],
                ],
            ]),
        };
        out.push(p.rotated(th).translated(c));
    }
    out
}

/// The gripper in its own frame (metres, reference point at the origin): two fingers along
/// ±x and a palm behind them (towards -y), then rotated by `theta`.
pub fn gripper(theta: f64) -> Vec<Polygon> {
    let finger = |x0: f64, x1: f64| Polygon::rect([x0, -0.03], [x1, 0.03]);
    vec![
        finger(-0.045, -0.03),
        finger(0.03, 0.045),
        Polygon::rect([-0.06, -0.06], [0.06, -0.03]),
    ]
    .into_iter()
    .map(|p| p.rotated(theta))
    .collect()
}

/// One benchmark grid: frame, rasterised obstacles, gripper shapes at [`THETAS`].
pub struct Scene {
    pub n: u32,
    pub frame: Frame,
    pub obstacles: Region,
    pub shapes: Vec<(f64, Shape)>,
}

impl Scene {
    /// The largest [`reach`] of the scene's shapes (the baselines' kernel size).
    pub fn reach(&self) -> usize {
        self.shapes.iter().map(|x| reach(&x.1)).max().unwrap_or(0)
    }

    /// The longest run of the scene's shapes ([`max_run`]).
    pub fn max_run(&self) -> usize {
        self.shapes.iter().map(|x| max_run(&x.1)).max().unwrap_or(0)
    }
}

pub fn scene(n: u32) -> Scene {
    let cell = SIDE / f64::from(n);
    let frame = Frame::new([0.0, 0.0], cell, n, n).unwrap();
    let obstacles = rasterize_many(&obstacle_polygons(), &frame, Coverage::Conservative).unwrap();
    let shapes = THETAS
        .iter()
        .map(|&t| {
            (
                t,
                Shape::from_polygons(&gripper(t), cell, Coverage::Conservative).unwrap(),
            )
        })
        .collect();
    Scene {
        n,
        frame,
        obstacles,
        shapes,
    }
}

/// Smallest 2^a 3^b 5^c >= n.
pub fn smooth_at_least(n: usize) -> usize {
    let mut best = usize::MAX;
    let mut a = 1;
    while a < 2 * n {
        let mut b = a;
        while b < 2 * n {
            let mut c = b;
            while c < 2 * n {
                if c >= n && c < best {
                    best = c;
                }
                c *= 5;
            }
            b *= 3;
        }
        a *= 2;
    }
    best
}

/// FFT convolution baseline: the obstacle indicator's 2-D transform is computed once and reused;
/// per slice the shape kernel is transformed, multiplied and transformed back (complex, padded
/// to an M × M grid with M >= N + shape reach, 5-smooth).
pub struct FftBaseline {
    n: usize,
    m: usize,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    obstacle_hat: Vec<Complex<f64>>,
    buf: Vec<Complex<f64>>,
    tmp: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

fn transpose(src: &[Complex<f64>], dst: &mut [Complex<f64>], m: usize) {
    const B: usize = 32;
    for ib in (0..m).step_by(B) {
        for jb in (0..m).step_by(B) {
            for i in ib..(ib + B).min(m) {
                for j in jb..(jb + B).min(m) {
                    dst[j * m + i] = src[i * m + j];
                }
            }
        }
    }
}

impl FftBaseline {
    /// `reach`: largest |dx| or |dy| of any shape offset to be used.
    pub fn new(obstacles: &Region, reach: usize) -> FftBaseline {
        let n = obstacles.width().max(obstacles.height()) as usize;
        let m = smooth_at_least(n + reach + 1);
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(m);
        let inv = planner.plan_fft_inverse(m);
        let scratch_len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        let mut b = FftBaseline {
            n,
            m,
            fwd,
            inv,
            obstacle_hat: vec![Complex::new(0.0, 0.0); m * m],
            buf: vec![Complex::new(0.0, 0.0); m * m],
            tmp: vec![Complex::new(0.0, 0.0); m * m],
            scratch: vec![Complex::new(0.0, 0.0); scratch_len],
        };
        for (j, s, e) in obstacles.runs() {
            for i in s..e {
                b.buf[j as usize * m + i as usize] = Complex::new(1.0, 0.0);
            }
        }
        b.forward();
        b.obstacle_hat.copy_from_slice(&b.buf);
        b
    }

    /// Padded transform size.
    pub fn size(&self) -> usize {
        self.m
    }

    /// 2-D forward transform of `buf` (result in transposed layout, left in `buf`).
    fn forward(&mut self) {
        self.fwd
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        transpose(&self.buf, &mut self.tmp, self.m);
        self.fwd
            .process_with_scratch(&mut self.tmp, &mut self.scratch);
        std::mem::swap(&mut self.buf, &mut self.tmp);
    }

    /// 2-D inverse transform of `buf` given in transposed layout (result in normal layout).
    fn inverse(&mut self) {
        self.inv
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        transpose(&self.buf, &mut self.tmp, self.m);
        self.inv
            .process_with_scratch(&mut self.tmp, &mut self.scratch);
        std::mem::swap(&mut self.buf, &mut self.tmp);
    }

    /// The C-space obstacle of `shape`: correlation of the obstacle indicator with the shape,
    /// thresholded at 1/2.
    pub fn slice(&mut self, shape: &Shape) -> Region {
        let m = self.m;
        self.buf.fill(Complex::new(0.0, 0.0));
        for (dx, dy) in shape.cells() {
            let (x, y) = (
                dx.rem_euclid(m as i32) as usize,
                dy.rem_euclid(m as i32) as usize,
            );
            self.buf[y * m + x] = Complex::new(1.0, 0.0);
        }
        self.forward();
        // Correlation: O_hat * conj(K_hat).
        for (b, o) in self.buf.iter_mut().zip(&self.obstacle_hat) {
            *b = *o * b.conj();
        }
        self.inverse();
        let thresh = 0.5 * (m * m) as f64;
        let mut out = handey_scanline::RegionBuilder::new(self.n as u32, self.n as u32);
        for j in 0..self.n {
            let row = &self.buf[j * m..j * m + self.n];
            let mut i = 0;
            while i < self.n {
                if row[i].re > thresh {
                    let s = i;
                    while i < self.n && row[i].re > thresh {
                        i += 1;
                    }
                    out.push(j as i64, s as i64, i as i64);
                } else {
                    i += 1;
                }
            }
        }
        out.build()
    }
}

/// Longest run of a shape.
pub fn max_run(shape: &Shape) -> usize {
    shape
        .rows()
        .flat_map(|r| r.1)
        .map(|r| r.len() as usize)
        .max()
        .unwrap_or(0)
}

/// Largest |offset| of a shape.
pub fn reach(shape: &Shape) -> usize {
    shape.bbox().map_or(0, |(lo, hi)| {
        lo.0.abs().max(lo.1.abs()).max(hi.0.abs()).max(hi.1.abs()) as usize
    })
}

/// A few hundred small convex triangles on a 250² grid, as projection produces per slab.
pub fn triangles(count: usize) -> (Frame, Vec<Polygon>) {
    let frame = Frame::new([0.0, 0.0], 0.004, 250, 250).unwrap();
    let mut rng = Rng::new(77);
    let tris = (0..count)
        .map(|_| {
            let c = [rng.range(0.0, 1.0), rng.range(0.0, 1.0)];
            Polygon::from_ring(
                (0..3)
                    .map(|_| [c[0] + rng.range(-0.03, 0.03), c[1] + rng.range(-0.03, 0.03)])
                    .collect(),
            )
        })
        .collect();
    (frame, tris)
}
