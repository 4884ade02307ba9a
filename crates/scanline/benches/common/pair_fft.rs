//! The FFT baseline at its strongest: two slices per complex transform (pair-packed), pruned
//! row passes, plans and the obstacle transform reused, in `f64` or `f32`.

use std::sync::Arc;

use handey_scanline::{Region, RegionBuilder, Shape};
use rustfft::num_complex::Complex;
use rustfft::num_traits::{Float, Zero};
use rustfft::{Fft, FftNum, FftPlanner};

/// `dst[j·m + i] = src[i·m + j]` for the rows `i` in `rows` and every `j < m` (tiles of 32).
fn transpose_rows<T: Copy>(src: &[T], dst: &mut [T], m: usize, rows: &[usize]) {
    const B: usize = 32;
    for jb in (0..m).step_by(B) {
        for &i in rows {
            for j in jb..(jb + B).min(m) {
                dst[j * m + i] = src[i * m + j];
            }
        }
    }
}

/// Pair-packed FFT correlation: the kernels `k₁(−x)` and `k₂(−x)` of two shapes go into the
/// real and the imaginary part of one complex image, so one forward and one inverse 2-D
/// transform give both convolutions with the (real) obstacle indicator, the first in the real
/// part and the second in the imaginary part of the result (the real-input saving of a
/// real-to-complex transform, taken on two slices at once). Per pair: row transforms only of
/// the kernel's non-zero rows, all `M` column transforms, product, all `M` inverse column
/// transforms, inverse row transforms only of the `N` rows kept. `M ≥ N + reach + 1`,
/// 5-smooth; plans, buffers and the obstacle transform are built once.
pub struct PairFft<T: FftNum> {
    /// Grid width and height.
    w: usize,
    h: usize,
    m: usize,
    fwd: Arc<dyn Fft<T>>,
    inv: Arc<dyn Fft<T>>,
    /// Obstacle transform, transposed layout (`[kx][ky]`).
    obstacle_hat: Vec<Complex<T>>,
    /// Kernel rows (`[y][x]`, only the rows in `rows` non-zero).
    kernel: Vec<Complex<T>>,
    /// Transposed work image (`[x or kx][y or ky]`).
    work: Vec<Complex<T>>,
    /// The `h` kept rows of the result (`[y][kx]`, then `[y][x]`).
    out: Vec<Complex<T>>,
    scratch: Vec<Complex<T>>,
    rows: Vec<usize>,
}

impl<T: FftNum + Float> PairFft<T> {
    /// `reach`: largest |dx| or |dy| of any shape offset to be used.
    pub fn new(obstacles: &Region, reach: usize) -> PairFft<T> {
        let (w, h) = (obstacles.width() as usize, obstacles.height() as usize);
        let m = super::smooth_at_least(w.max(h) + reach + 1);
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(m);
        let inv = planner.plan_fft_inverse(m);
        let scratch_len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        let zero = Complex::zero();
        let mut b = PairFft {
            w,
            h,
            m,
            fwd,
            inv,
            obstacle_hat: vec![zero; m * m],
            kernel: vec![zero; m * m],
            work: vec![zero; m * m],
            out: vec![zero; h * m],
            scratch: vec![zero; scratch_len],
            rows: Vec::new(),
        };
        let one = Complex::new(T::one(), T::zero());
        for (j, s, e) in obstacles.runs() {
            for i in s..e {
                b.kernel[j as usize * m + i as usize] = one;
            }
        }
        b.rows = (0..m).collect();
        b.forward();
        b.obstacle_hat.copy_from_slice(&b.work);
        b.kernel.fill(zero);
        b.rows.clear();
        b
    }

    /// Padded transform size.
    pub fn size(&self) -> usize {
        self.m
    }

    /// 2-D transform of `kernel` (rows `rows` non-zero) into `work`, transposed layout.
    fn forward(&mut self) {
        let m = self.m;
        for &y in &self.rows {
            self.fwd
                .process_with_scratch(&mut self.kernel[y * m..(y + 1) * m], &mut self.scratch);
        }
        self.work.fill(Complex::zero());
        transpose_rows(&self.kernel, &mut self.work, m, &self.rows);
        self.fwd
            .process_with_scratch(&mut self.work, &mut self.scratch);
    }

    /// The C-space obstacles of `a` and of `b` (see [`super::FftBaseline::slice`]), from one
    /// complex transform pair (grid of the obstacle region).
    pub fn pair(&mut self, a: &Shape, b: &Shape) -> (Region, Region) {
        let (m, w, h) = (self.m, self.w, self.h);
        let zero = Complex::zero();
        // Clear the previous kernel rows, then write k₁(−x) + i k₂(−x).
        for &y in &self.rows {
            self.kernel[y * m..(y + 1) * m].fill(zero);
        }
        self.rows.clear();
        for (shape, v) in [
            (a, Complex::new(T::one(), T::zero())),
            (b, Complex::new(T::zero(), T::one())),
        ] {
            for (dx, dy) in shape.cells() {
                let (x, y) = (
                    (-dx).rem_euclid(m as i32) as usize,
                    (-dy).rem_euclid(m as i32) as usize,
                );
                self.kernel[y * m + x] = self.kernel[y * m + x] + v;
                self.rows.push(y);
            }
        }
        self.rows.sort_unstable();
        self.rows.dedup();
        self.forward();
        for (w, o) in self.work.iter_mut().zip(&self.obstacle_hat) {
            *w = *w * *o;
        }
        // Inverse along ky (all kx), then only the y < h rows along kx.
        self.inv
            .process_with_scratch(&mut self.work, &mut self.scratch);
        for kx in 0..m {
            let col = &self.work[kx * m..kx * m + h];
            for (y, v) in col.iter().enumerate() {
                self.out[y * m + kx] = *v;
            }
        }
        self.inv
            .process_with_scratch(&mut self.out, &mut self.scratch);
        let thresh = T::from_f64(0.5 * (m * m) as f64).unwrap_or_else(T::max_value);
        let mut ra = RegionBuilder::new(w as u32, h as u32);
        let mut rb = RegionBuilder::new(w as u32, h as u32);
        for y in 0..h {
            let row = &self.out[y * m..y * m + w];
            push_runs(&mut ra, y, row.iter().map(|v| v.re > thresh));
            push_runs(&mut rb, y, row.iter().map(|v| v.im > thresh));
        }
        (ra.build(), rb.build())
    }
}

/// Pushes the runs of `true` cells of row `y`.
fn push_runs(b: &mut RegionBuilder, y: usize, cells: impl Iterator<Item = bool>) {
    let mut start = None;
    let mut len = 0;
    for (i, c) in cells.enumerate() {
        match (c, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                b.push(y as i64, s as i64, i as i64);
                start = None;
            }
            _ => {}
        }
        len = i + 1;
    }
    if let Some(s) = start {
        b.push(y as i64, s as i64, len as i64);
    }
}
