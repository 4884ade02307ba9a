//! Outward-rounded interval arithmetic (`Interval`) and interval-valued forward derivatives
//! (`Dual`), the number types of the interval inverse kinematics in `reach.rs`.
//!
//! **Enclosure.** Every operation returns an interval that contains the exact real result for
//! every choice of real operands within the operand intervals, and also the result of the same
//! operation done in `f64` with round-to-nearest on operands within them: `+ − × ÷ sqrt` are
//! IEEE-754 correctly rounded, so moving the computed end points one ulp outwards
//! (`next_down`/`next_up`) encloses both; `sin cos atan2 acos` come from the platform's libm,
//! whose errors are below 1 ulp (glibc documents ≤ 1 ulp for these), and their end points are
//! moved out by [`TRANSCENDENTAL_PAD`] (about 10 ulps at 1), clamped to the functions' ranges.
//! A NaN end point (e.g. `∞ − ∞`) turns the result into the entire line, never into a wrong
//! bound. By induction over an expression, evaluating it with intervals encloses its values
//! over the operand box.
//!
//! **Circular results.** [`Interval::atan2`] returns an *unwrapped* arc: `[a, b]` with
//! `b − a ≤ 2π`, meaning the angles `a..=b` (a continuous branch of the angle over the box),
//! which may leave `(−π, π]`; callers compare angles modulo 2π.
//!
//! **Derivatives.** [`Dual`] carries a value interval and interval enclosures of the partial
//! derivatives with respect to `N` parameters, propagated by the chain rule with interval
//! arithmetic: over a parameter box `X` the derivative intervals enclose the gradient at every
//! point of `X` (where the function is differentiable on all of `X`; an operation whose
//! derivative is unbounded on the box, such as `sqrt` at 0 or `acos` at ±1, returns the entire
//! line as derivative, which keeps the enclosure valid). The mean-value form
//! `f(X) ⊆ f(c) + Σ_j G_j·(X_j − c_j)` then bounds `f` over the box to second order in its
//! width (see `reach.rs`).

use std::f64::consts::{PI, TAU};
use std::ops::{Add, Mul, Neg, Sub};

/// Absolute outward padding of `sin`, `cos`, `atan2` and `acos` results (≥ 10 ulps of values up
/// to 4, far above libm's ≤ 1 ulp error).
pub const TRANSCENDENTAL_PAD: f64 = 4e-15;

/// A closed interval `[lo, hi]` of reals, `lo ≤ hi` (possibly infinite ends), with outward
/// rounding (see the module docs). Never empty; NaN inputs give [`Interval::ENTIRE`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

#[inline]
fn down(x: f64) -> f64 {
    x.next_down()
}

#[inline]
fn up(x: f64) -> f64 {
    x.next_up()
}

impl Interval {
    /// The whole real line.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `[lo, hi]`; the entire line when an end is NaN or `lo > hi`.
    #[inline]
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval::ENTIRE
        }
    }

    /// The degenerate interval `[x, x]` (the entire line for NaN).
    #[inline]
    pub fn point(x: f64) -> Interval {
        Interval::new(x, x)
    }

    /// `[c − r, c + r]`, rounded outwards (`r ≥ 0`).
    #[inline]
    pub fn centred(c: f64, r: f64) -> Interval {
        Interval::new(down(c - r.abs()), up(c + r.abs()))
    }

    /// The lower end.
    #[inline]
    pub fn lo(self) -> f64 {
        self.lo
    }

    /// The upper end.
    #[inline]
    pub fn hi(self) -> f64 {
        self.hi
    }

    /// `hi − lo` (rounded up).
    #[inline]
    pub fn width(self) -> f64 {
        up(self.hi - self.lo)
    }

    /// The midpoint (any point of the interval for infinite ends).
    #[inline]
    pub fn mid(self) -> f64 {
        let m = 0.5 * self.lo + 0.5 * self.hi;
        if m.is_finite() {
            m.clamp(self.lo, self.hi)
        } else if self.lo.is_finite() {
            self.lo
        } else if self.hi.is_finite() {
            self.hi
        } else {
            0.0
        }
    }

    /// Whether both ends are finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// Whether `x` lies in the interval.
    #[inline]
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// The smallest interval holding both.
    #[inline]
    pub fn hull(self, o: Interval) -> Interval {
        Interval::new(self.lo.min(o.lo), self.hi.max(o.hi))
    }

    /// The intersection, `None` when disjoint.
    #[inline]
    pub fn intersect(self, o: Interval) -> Option<Interval> {
        let (lo, hi) = (self.lo.max(o.lo), self.hi.min(o.hi));
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// Grown by `r ≥ 0` on both sides (rounded outwards).
    #[inline]
    pub fn widen(self, r: f64) -> Interval {
        Interval::new(down(self.lo - r.abs()), up(self.hi + r.abs()))
    }

    /// `self + k` for a constant (rounded outwards).
    #[inline]
    pub fn add_f(self, k: f64) -> Interval {
        Interval::new(down(self.lo + k), up(self.hi + k))
    }

    /// `self · k` for a constant (rounded outwards).
    #[inline]
    pub fn mul_f(self, k: f64) -> Interval {
        let (a, b) = (self.lo * k, self.hi * k);
        if k >= 0.0 {
            Interval::new(down(a), up(b))
        } else {
            Interval::new(down(b), up(a))
        }
    }

    /// `x²` (tight: `[0, ·]` when the interval holds 0).
    #[inline]
    pub fn sqr(self) -> Interval {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo >= 0.0 {
            Interval::new(down(a), up(b))
        } else if self.hi <= 0.0 {
            Interval::new(down(b), up(a))
        } else {
            Interval::new(0.0, up(a.max(b)))
        }
    }

    /// `√x` over the non-negative part (negative values are ignored: callers test the sign
    /// first); `[0, 0]` when the interval lies below 0.
    #[inline]
    pub fn sqrt(self) -> Interval {
        let lo = self.lo.max(0.0);
        let hi = self.hi.max(0.0);
        Interval::new(down(lo.sqrt()).max(0.0), up(hi.sqrt()))
    }

    /// `1 / x`; the entire line when the interval holds 0.
    #[inline]
    pub fn recip(self) -> Interval {
        if self.lo > 0.0 || self.hi < 0.0 {
            Interval::new(down(1.0 / self.hi), up(1.0 / self.lo))
        } else {
            Interval::ENTIRE
        }
    }

    /// `cos x`.
    pub fn cos(self) -> Interval {
        if !self.is_finite() || self.width() >= TAU {
            return Interval::new(-1.0, 1.0);
        }
        cos_range(self.lo, self.hi, self.lo.cos(), self.hi.cos())
    }

    /// `sin x`.
    pub fn sin(self) -> Interval {
        self.sin_cos().0
    }

    /// `(sin x, cos x)` from one `sin_cos` per end point.
    pub fn sin_cos(self) -> (Interval, Interval) {
        if !self.is_finite() || self.width() >= TAU {
            let unit = Interval::new(-1.0, 1.0);
            return (unit, unit);
        }
        let (s0, c0) = self.lo.sin_cos();
        let (s1, c1) = self.hi.sin_cos();
        let h = std::f64::consts::FRAC_PI_2;
        // sin x = cos(x − π/2): the extremes' positions shifted (the slack of `cos_range`
        // covers the rounding of the shift).
        (
            cos_range(self.lo - h, self.hi - h, s0, s1),
            cos_range(self.lo, self.hi, c0, c1),
        )
    }

    /// `acos x` over the part of the interval within `[−1, 1]` (callers test the range
    /// first); `[0, π]` when nothing of it is.
    pub fn acos(self) -> Interval {
        let lo = self.lo.max(-1.0);
        let hi = self.hi.min(1.0);
        if lo > hi {
            return Interval::new(0.0, PI + TRANSCENDENTAL_PAD);
        }
        Interval::new(
            (hi.acos() - TRANSCENDENTAL_PAD).max(0.0),
            lo.acos() + TRANSCENDENTAL_PAD,
        )
    }

    /// The angle `atan2(y, x)` over the box `y × x`, as an unwrapped arc (see the module
    /// docs): a full turn when the box holds the origin or comes within `1e-10` of it.
    /// Otherwise the box lies in an open half-plane `x > 0`, `y > 0`, `x < 0` or `y < 0`;
    /// turned by a multiple of π/2 into `x > 0` (exact: swaps and negations), the angle
    /// increases with `y` and, for `y ≥ 0` (`y < 0`), decreases (increases) with `x`, so its
    /// extremes are at two known corners.
    pub fn atan2(y: Interval, x: Interval) -> Interval {
        use std::f64::consts::FRAC_PI_2;
        let full = Interval::new(-PI - TRANSCENDENTAL_PAD, PI + TRANSCENDENTAL_PAD);
        if !y.is_finite() || !x.is_finite() {
            return full;
        }
        let near = 1e-10;
        if y.lo <= near && y.hi >= -near && x.lo <= near && x.hi >= -near {
            return full;
        }
        let (yy, xx, turn) = if x.lo > near {
            (y, x, 0.0)
        } else if y.lo > near {
            (-x, y, FRAC_PI_2)
        } else if x.hi < -near {
            (-y, -x, PI)
        } else {
            (x, -y, -FRAC_PI_2)
        };
        let min = yy.lo.atan2(if yy.lo >= 0.0 { xx.hi } else { xx.lo });
        let max = yy.hi.atan2(if yy.hi >= 0.0 { xx.lo } else { xx.hi });
        let pad = 2.0 * TRANSCENDENTAL_PAD;
        Interval::new(turn + min - pad, turn + max + pad)
    }

    /// The range of `a·cos θ + b·sin θ` over θ in the interval (tight: `A·cos(θ − α)` with
    /// `A = hypot(a, b)`, `α = atan2(b, a)`, padded for the rounding of `A` and `α`).
    pub fn harmonic(a: f64, b: f64, theta: Interval) -> Interval {
        Interval::harmonic_at(&Harmonic::new(a, b), &Angle::of(theta))
    }

    /// [`Interval::harmonic`] with the coefficients and θ's end points prepared.
    pub(crate) fn harmonic_at(h: &Harmonic, t: &Angle) -> Interval {
        if h.amp == 0.0 {
            return Interval::point(0.0);
        }
        if t.full {
            return Interval::centred(0.0, h.amp);
        }
        // cos(θ − α) = cos θ cos α + sin θ sin α at the ends.
        let e0 = t.c0 * h.ca + t.s0 * h.sa;
        let e1 = t.c1 * h.ca + t.s1 * h.sa;
        cos_range(t.lo - h.alpha, t.hi - h.alpha, e0, e1)
            .mul_f(h.amp)
            .widen(h.amp * 4.0 * TRANSCENDENTAL_PAD)
    }

    /// The range of the θ-derivative `b·cos θ − a·sin θ = −A·sin(θ − α)`.
    pub(crate) fn harmonic_slope_at(h: &Harmonic, t: &Angle) -> Interval {
        if h.amp == 0.0 {
            return Interval::point(0.0);
        }
        if t.full {
            return Interval::centred(0.0, h.amp);
        }
        // sin(θ − α) = sin θ cos α − cos θ sin α = cos(θ − α − π/2).
        let e0 = t.s0 * h.ca - t.c0 * h.sa;
        let e1 = t.s1 * h.ca - t.c1 * h.sa;
        let q = h.alpha + std::f64::consts::FRAC_PI_2;
        cos_range(t.lo - q, t.hi - q, e0, e1)
            .mul_f(-h.amp)
            .widen(h.amp * 4.0 * TRANSCENDENTAL_PAD)
    }

    /// The range of `α·x + β/x` over the interval, for `x > 0` (the entire line when the
    /// interval reaches 0): the function is monotone or has its one extremum at
    /// `x* = √(β/α)` (when `α·β > 0`), so the range is spanned by the end points and `x*` if
    /// inside (its float value is within an ulp of the real one, where the function is flat:
    /// the padding covers the difference).
    pub fn lin_recip(self, alpha: f64, beta: f64) -> Interval {
        if self.lo <= 0.0 || !self.is_finite() {
            return Interval::ENTIRE;
        }
        let at = |x: f64| {
            let x = Interval::point(x);
            x.mul_f(alpha) + Interval::point(beta) / x
        };
        let mut out = at(self.lo).hull(at(self.hi));
        if alpha * beta > 0.0 {
            let star = (beta / alpha).sqrt();
            if self.contains(star) {
                out = out.hull(at(star).widen(1e-15 * (alpha.abs() * star + 1.0)));
            }
        }
        out
    }

    /// Whether every value of the interval has a representative `x + 2πk` within `[lower,
    /// upper]` by at least `margin`, none has, or neither can be said (see [`Tri`]). A
    /// range of at least 2π admits everything finite.
    pub fn within_limits(self, lower: f64, upper: f64, margin: f64) -> Tri {
        if !self.is_finite() {
            return Tri::Unsure;
        }
        if upper - lower >= TAU {
            return Tri::Sure;
        }
        let w = self.hi - self.lo;
        if w >= TAU - 2.0 * margin {
            return Tri::Unsure;
        }
        // Shift so that lo' ∈ [lower, lower + 2π) (the shift is a multiple of 2π, rounded:
        // the margin absorbs it).
        let k = ((self.lo - lower) / TAU).floor();
        let lo = self.lo - k * TAU;
        let hi = lo + w;
        if lo >= lower + margin && hi <= upper - margin {
            return Tri::Sure;
        }
        // Values lie in [lo, hi] ⊂ [lower, lower + 4π) (up to the rounding of the shift); the
        // admitted ones there are [lower, upper] and [lower + 2π, upper + 2π].
        let clear_first = lo > upper + margin;
        let clear_second = hi < lower + TAU - margin;
        if clear_first && clear_second {
            Tri::Never
        } else {
            Tri::Unsure
        }
    }
}

/// The range of `cos φ` over `φ ∈ [lo, hi]` (`hi − lo < 2π`) given (float) values at the
/// ends: their hull, with 1 where `2πk` and −1 where `π + 2πk` lies within (tested with a
/// slack, which only widens), padded by [`TRANSCENDENTAL_PAD`] and clamped to `[−1, 1]`.
fn cos_range(lo: f64, hi: f64, c_lo: f64, c_hi: f64) -> Interval {
    let mut a = c_lo.min(c_hi);
    let mut b = c_lo.max(c_hi);
    let k_max = ((lo - 1e-9) / TAU).ceil();
    if k_max * TAU <= hi + 1e-9 {
        b = 1.0;
    }
    let k_min = ((lo - PI - 1e-9) / TAU).ceil();
    if PI + k_min * TAU <= hi + 1e-9 {
        a = -1.0;
    }
    Interval::new(
        (a - TRANSCENDENTAL_PAD).max(-1.0),
        (b + TRANSCENDENTAL_PAD).min(1.0),
    )
}

/// The coefficients of `a·cos θ + b·sin θ = A·cos(θ − α)`, prepared once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Harmonic {
    amp: f64,
    alpha: f64,
    ca: f64,
    sa: f64,
}

impl Harmonic {
    /// The coefficients `a`, `b`.
    pub(crate) fn new(a: f64, b: f64) -> Harmonic {
        let alpha = b.atan2(a);
        let (sa, ca) = alpha.sin_cos();
        Harmonic {
            amp: a.hypot(b),
            alpha,
            ca,
            sa,
        }
    }
}

/// An angle interval with the sines and cosines of its ends, prepared once for many
/// [`Harmonic`]s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Angle {
    lo: f64,
    hi: f64,
    s0: f64,
    c0: f64,
    s1: f64,
    c1: f64,
    /// A full turn or more (or not finite).
    full: bool,
}

impl Angle {
    /// The prepared angle interval.
    pub(crate) fn of(x: Interval) -> Angle {
        let (s0, c0) = x.lo.sin_cos();
        let (s1, c1) = x.hi.sin_cos();
        Angle {
            lo: x.lo,
            hi: x.hi,
            s0,
            c0,
            s1,
            c1,
            full: !x.is_finite() || x.width() >= TAU,
        }
    }
}

/// A three-valued answer: holds for every element of a set, for none, or cannot be said.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Tri {
    /// Holds everywhere on the set.
    Sure,
    /// Holds nowhere on the set.
    Never,
    /// Neither proven.
    Unsure,
}

impl Tri {
    /// Conjunction: sure when both are, never when one is.
    #[inline]
    pub fn and(self, o: Tri) -> Tri {
        match (self, o) {
            (Tri::Never, _) | (_, Tri::Never) => Tri::Never,
            (Tri::Sure, Tri::Sure) => Tri::Sure,
            _ => Tri::Unsure,
        }
    }

    /// Disjunction: sure when one is, never when both are.
    #[inline]
    pub fn or(self, o: Tri) -> Tri {
        match (self, o) {
            (Tri::Sure, _) | (_, Tri::Sure) => Tri::Sure,
            (Tri::Never, Tri::Never) => Tri::Never,
            _ => Tri::Unsure,
        }
    }
}

/// Whether every value of `x` is below 0 (`Some(true)`) or every value is above 0
/// (`Some(false)`); `None` when the interval holds 0 (or is not finite).
#[inline]
pub(crate) fn strictly_negative(x: Interval) -> Option<bool> {
    if x.hi() < 0.0 {
        Some(true)
    } else if x.lo() > 0.0 {
        Some(false)
    } else {
        None
    }
}

impl Add for Interval {
    type Output = Interval;
    #[inline]
    fn add(self, o: Interval) -> Interval {
        Interval::new(down(self.lo + o.lo), up(self.hi + o.hi))
    }
}

impl Sub for Interval {
    type Output = Interval;
    #[inline]
    fn sub(self, o: Interval) -> Interval {
        Interval::new(down(self.lo - o.hi), up(self.hi - o.lo))
    }
}

impl Neg for Interval {
    type Output = Interval;
    #[inline]
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Mul for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, o: Interval) -> Interval {
        let (a, b, c, d) = (
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        );
        if a.is_nan() || b.is_nan() || c.is_nan() || d.is_nan() {
            // 0 · ∞: only reachable with infinite ends.
            return Interval::ENTIRE;
        }
        Interval::new(down(a.min(b).min(c.min(d))), up(a.max(b).max(c.max(d))))
    }
}

impl Interval {
    /// The largest absolute value.
    #[inline]
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
}

impl std::ops::Div for Interval {
    type Output = Interval;
    #[inline]
    fn div(self, o: Interval) -> Interval {
        if o.lo > 0.0 || o.hi < 0.0 {
            let p = [
                self.lo / o.lo,
                self.lo / o.hi,
                self.hi / o.lo,
                self.hi / o.hi,
            ];
            if p.iter().any(|v| v.is_nan()) {
                return Interval::ENTIRE;
            }
            let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Interval::new(down(lo), up(hi))
        } else {
            Interval::ENTIRE
        }
    }
}

/// The number interface of the generic interval IK: [`Interval`] (plain interval arithmetic)
/// and [`Dual`] (with derivative enclosures).
pub(crate) trait Scalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// A constant.
    fn constant(x: f64) -> Self;
    /// The value enclosure.
    fn value(self) -> Interval;
    /// `self + k`.
    fn add_f(self, k: f64) -> Self;
    /// `self · k`.
    fn mul_f(self, k: f64) -> Self;
    /// `x²`.
    fn sqr(self) -> Self;
    /// `√x` (over the non-negative part).
    fn sqrt(self) -> Self;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `acos x` (over the part within `[−1, 1]`).
    fn acos(self) -> Self;
    /// `atan2(y, x)` as an unwrapped arc.
    fn atan2(y: Self, x: Self) -> Self;
    /// The value grown by `r` (derivatives unchanged): covers a rounding difference of at
    /// most `r` between this evaluation and another of the same quantity.
    fn widen(self, r: f64) -> Self;
    /// `a·cos x + b·sin x` of `x = self`, with the coefficients and `x`'s value interval
    /// prepared (tight for intervals, see [`Interval::harmonic`]).
    fn harmonic(self, h: &Harmonic, at: &Angle) -> Self;
    /// `α·x + β/x` for `x > 0` (tight for intervals, see [`Interval::lin_recip`]).
    fn lin_recip(self, alpha: f64, beta: f64) -> Self;
    /// Any angle: a full turn, with unbounded derivatives (for a quantity the closed form
    /// takes from elsewhere, where no derivative is known).
    fn full_turn() -> Self;
}

impl Scalar for Interval {
    #[inline]
    fn constant(x: f64) -> Self {
        Interval::point(x)
    }
    #[inline]
    fn value(self) -> Interval {
        self
    }
    #[inline]
    fn add_f(self, k: f64) -> Self {
        Interval::add_f(self, k)
    }
    #[inline]
    fn mul_f(self, k: f64) -> Self {
        Interval::mul_f(self, k)
    }
    #[inline]
    fn sqr(self) -> Self {
        Interval::sqr(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        Interval::sqrt(self)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        Interval::sin_cos(self)
    }
    #[inline]
    fn acos(self) -> Self {
        Interval::acos(self)
    }
    #[inline]
    fn atan2(y: Self, x: Self) -> Self {
        Interval::atan2(y, x)
    }
    #[inline]
    fn widen(self, r: f64) -> Self {
        Interval::widen(self, r)
    }
    #[inline]
    fn harmonic(self, h: &Harmonic, at: &Angle) -> Self {
        Interval::harmonic_at(h, at)
    }
    #[inline]
    fn lin_recip(self, alpha: f64, beta: f64) -> Self {
        Interval::lin_recip(self, alpha, beta)
    }
    #[inline]
    fn full_turn() -> Self {
        Interval::new(-PI - TRANSCENDENTAL_PAD, PI + TRANSCENDENTAL_PAD)
    }
}

/// A value interval with interval enclosures of its partial derivatives with respect to `N`
/// parameters (forward mode; see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual<const N: usize> {
    /// The value enclosure.
    pub(crate) v: Interval,
    /// The derivative enclosures.
    pub(crate) d: [Interval; N],
}

impl<const N: usize> Dual<N> {
    /// Parameter `j` ranging over `x` (derivative 1 along `j`, 0 along the others).
    pub(crate) fn param(x: Interval, j: usize) -> Self {
        let mut d = [Interval::point(0.0); N];
        if let Some(slot) = d.get_mut(j) {
            *slot = Interval::point(1.0);
        }
        Dual { v: x, d }
    }

    /// A quantity over `x` that does not depend on the parameters (derivatives 0).
    pub(crate) fn fixed(x: Interval) -> Self {
        Dual {
            v: x,
            d: [Interval::point(0.0); N],
        }
    }

    /// `f(self)` with derivative `f'(self.v) · self'`, given enclosures of `f` and `f'` over
    /// `self.v`.
    #[inline]
    fn chain(self, v: Interval, slope: Interval) -> Self {
        Dual {
            v,
            d: self.d.map(|d| d * slope),
        }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = *a + b;
        }
        Dual { v: self.v + o.v, d }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = *a - b;
        }
        Dual { v: self.v - o.v, d }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            d: self.d.map(|d| -d),
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(o.d) {
            *a = *a * o.v + self.v * b;
        }
        Dual { v: self.v * o.v, d }
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline]
    fn constant(x: f64) -> Self {
        Dual {
            v: Interval::point(x),
            d: [Interval::point(0.0); N],
        }
    }
    #[inline]
    fn value(self) -> Interval {
        self.v
    }
    #[inline]
    fn add_f(self, k: f64) -> Self {
        Dual {
            v: self.v.add_f(k),
            d: self.d,
        }
    }
    #[inline]
    fn mul_f(self, k: f64) -> Self {
        Dual {
            v: self.v.mul_f(k),
            d: self.d.map(|d| d.mul_f(k)),
        }
    }
    #[inline]
    fn sqr(self) -> Self {
        self.chain(self.v.sqr(), self.v.mul_f(2.0))
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        // d√x = dx / (2√x); unbounded where x reaches 0.
        let slope = if self.v.lo() > 0.0 {
            s.mul_f(2.0).recip()
        } else {
            Interval::ENTIRE
        };
        self.chain(s, slope)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline]
    fn acos(self) -> Self {
        // d acos x = −dx / √(1 − x²); unbounded where x reaches ±1.
        let slope = if self.v.lo() > -1.0 && self.v.hi() < 1.0 {
            let one_minus = Interval::point(1.0) - self.v.sqr();
            -(one_minus.sqrt().recip())
        } else {
            Interval::ENTIRE
        };
        self.chain(self.v.acos(), slope)
    }
    #[inline]
    fn atan2(y: Self, x: Self) -> Self {
        // d atan2(y, x) = (x dy − y dx) / (x² + y²).
        let v = Interval::atan2(y.v, x.v);
        let r2 = x.v.sqr() + y.v.sqr();
        let inv = r2.recip();
        let mut d = [Interval::point(0.0); N];
        for (slot, (dy, dx)) in d.iter_mut().zip(y.d.into_iter().zip(x.d)) {
            *slot = (x.v * dy - y.v * dx) * inv;
        }
        Dual { v, d }
    }
    #[inline]
    fn widen(self, r: f64) -> Self {
        Dual {
            v: self.v.widen(r),
            d: self.d,
        }
    }
    #[inline]
    fn harmonic(self, h: &Harmonic, at: &Angle) -> Self {
        // d/dx (a cos x + b sin x) = b cos x − a sin x.
        self.chain(
            Interval::harmonic_at(h, at),
            Interval::harmonic_slope_at(h, at),
        )
    }
    #[inline]
    fn lin_recip(self, alpha: f64, beta: f64) -> Self {
        // d/dx (αx + β/x) = α − β/x².
        let r = self.v.recip();
        let slope = Interval::point(alpha) - r.sqr().mul_f(beta);
        self.chain(self.v.lin_recip(alpha, beta), slope)
    }
    #[inline]
    fn full_turn() -> Self {
        Dual {
            v: <Interval as Scalar>::full_turn(),
            d: [Interval::ENTIRE; N],
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    /// Deterministic uniform numbers in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
        fn interval(&mut self, scale: f64) -> Interval {
            let a = (self.next() - 0.5) * 2.0 * scale;
            let w = self.next().powi(3) * scale;
            Interval::new(a, a + w)
        }
        fn inside(&mut self, x: Interval) -> f64 {
            let t = match (self.next() * 8.0) as u32 {
                0 => 0.0,
                1 => 1.0,
                _ => self.next(),
            };
            (x.lo() + t * (x.hi() - x.lo())).clamp(x.lo(), x.hi())
        }
    }

    /// Dense sampling: every sampled result of every operation lies in its interval.
    #[test]
    fn operations_enclose_dense_samples() {
        let mut rng = Rng(42);
        for case in 0..4000 {
            let scale = [0.01, 1.0, 4.0, 30.0][case % 4];
            let (a, b) = (rng.interval(scale), rng.interval(scale));
            let ops: [(&str, Interval); 10] = [
                ("add", a + b),
                ("sub", a - b),
                ("mul", a * b),
                ("div", a / b),
                ("sqr", a.sqr()),
                ("sqrt", a.sqrt()),
                ("sin", a.sin()),
                ("cos", a.cos()),
                ("acos", a.acos()),
                ("atan2", Interval::atan2(a, b)),
            ];
            for _ in 0..64 {
                let (x, y) = (rng.inside(a), rng.inside(b));
                let values = [
                    x + y,
                    x - y,
                    x * y,
                    x / y,
                    x * x,
                    x.max(0.0).sqrt(),
                    x.sin(),
                    x.cos(),
                    x.clamp(-1.0, 1.0).acos(),
                    // atan2(a, b): a is the y coordinate.
                    x.atan2(y),
                ];
                for ((name, iv), v) in ops.iter().zip(values) {
                    if *name == "div" && b.contains(0.0) {
                        continue;
                    }
                    if *name == "atan2" {
                        // Modulo 2π.
                        let k = ((iv.lo() - v) / TAU).ceil();
                        let vv = v + k * TAU;
                        assert!(
                            iv.contains(vv) || iv.width() >= TAU,
                            "atan2({a:?}, {b:?}) = {iv:?} misses {v} at ({x}, {y})"
                        );
                        continue;
                    }
                    assert!(
                        iv.contains(v),
                        "{name}({a:?}, {b:?}) = {iv:?} misses {v} at ({x}, {y})"
                    );
                }
            }
        }
    }

    #[test]
    fn trigonometric_extremes_are_included() {
        let c = Interval::new(-0.1, 0.1).cos();
        assert_eq!(c.hi(), 1.0);
        assert!(c.lo() < 0.1f64.cos() && c.lo() > 0.99);
        let s = Interval::new(1.5, 1.7).sin();
        assert_eq!(s.hi(), 1.0);
        let c = Interval::new(3.0, 3.3).cos();
        assert_eq!(c.lo(), -1.0);
        assert_eq!(Interval::new(0.0, 7.0).sin(), Interval::new(-1.0, 1.0));
        // A box straddling the negative x axis: an arc around π, unwrapped.
        let a = Interval::atan2(Interval::new(-0.1, 0.1), Interval::new(-1.0, -0.9));
        assert!(a.lo() < PI && a.hi() > PI && a.width() < 0.3, "{a:?}");
        let full = Interval::atan2(Interval::new(-0.1, 0.1), Interval::new(-0.1, 0.1));
        assert!(full.width() >= TAU);
    }

    #[test]
    fn harmonic_is_tight_and_encloses() {
        let mut rng = Rng(7);
        for _ in 0..2000 {
            let (a, b) = ((rng.next() - 0.5) * 3.0, (rng.next() - 0.5) * 3.0);
            let t = rng.interval(4.0);
            let h = Interval::harmonic(a, b, t);
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for i in 0..=400 {
                let th = t.lo() + (t.hi() - t.lo()) * f64::from(i) / 400.0;
                let v = a * th.cos() + b * th.sin();
                assert!(h.contains(v), "{a} {b} {t:?} {h:?} {v}");
                lo = lo.min(v);
                hi = hi.max(v);
            }
            // Tight: within the sampling error of the dense extremes.
            let slack = (a.hypot(b)) * (t.width() / 400.0).powi(2) + 1e-12;
            assert!(h.lo() >= lo - slack - 1e-9 && h.hi() <= hi + slack + 1e-9);
        }
    }

    #[test]
    fn within_limits_is_three_valued_and_wraps() {
        let (lo, hi) = (-1.0, 2.0);
        assert_eq!(
            Interval::new(0.0, 1.0).within_limits(lo, hi, 1e-9),
            Tri::Sure
        );
        assert_eq!(
            Interval::new(TAU, TAU + 1.0).within_limits(lo, hi, 1e-9),
            Tri::Sure
        );
        assert_eq!(
            Interval::new(2.5, 4.0).within_limits(lo, hi, 1e-9),
            Tri::Never
        );
        assert_eq!(
            Interval::new(-3.5, -2.5).within_limits(lo, hi, 1e-9),
            Tri::Never
        );
        assert_eq!(
            Interval::new(1.5, 2.5).within_limits(lo, hi, 1e-9),
            Tri::Unsure
        );
        // [4.9, 5.5] reaches −1 + 2π = 5.283: partly admitted.
        assert_eq!(
            Interval::new(4.9, 5.5).within_limits(lo, hi, 1e-9),
            Tri::Unsure
        );
        assert_eq!(
            Interval::new(0.0, 100.0).within_limits(-4.0, 4.0, 1e-9),
            Tri::Sure
        );
        // Dense check against the point rule.
        let mut rng = Rng(3);
        for _ in 0..3000 {
            let l = (rng.next() - 0.5) * 8.0;
            let u = l + rng.next() * 7.0;
            let iv = rng.interval(6.0);
            let t = iv.within_limits(l, u, 1e-9);
            for _ in 0..50 {
                let x = rng.inside(iv);
                let admitted = u - l >= TAU || l + (x - l).rem_euclid(TAU) <= u;
                match t {
                    Tri::Sure => assert!(admitted, "{iv:?} in [{l}, {u}] at {x}"),
                    Tri::Never => assert!(!admitted, "{iv:?} not in [{l}, {u}] at {x}"),
                    Tri::Unsure => {}
                }
            }
        }
    }

    /// Dual derivatives enclose finite differences of the value, and the mean-value form
    /// encloses the function.
    #[test]
    fn dual_derivatives_enclose_the_gradient() {
        let mut rng = Rng(11);
        let f = |x: Dual<2>, y: Dual<2>| -> Dual<2> {
            let r = (x.sqr() + y.sqr()).add_f(0.3).sqrt();
            let a = Scalar::atan2(y, x.add_f(2.0));
            (r * a.sin_cos().0 + x.mul_f(0.2).acos()).sin_cos().1
        };
        let g = |x: f64, y: f64| -> f64 {
            let r = (x * x + y * y + 0.3).sqrt();
            let a = y.atan2(x + 2.0);
            (r * a.sin() + (0.2 * x).acos()).cos()
        };
        for _ in 0..500 {
            let cx = (rng.next() - 0.5) * 2.0;
            let cy = (rng.next() - 0.5) * 2.0;
            let r = rng.next() * 0.05;
            let (xi, yi) = (Interval::centred(cx, r), Interval::centred(cy, r));
            let d = f(Dual::param(xi, 0), Dual::param(yi, 1));
            let at_c = f(
                Dual::param(Interval::point(cx), 0),
                Dual::param(Interval::point(cy), 1),
            )
            .v;
            let mv = at_c + d.d[0] * Interval::centred(0.0, r) + d.d[1] * Interval::centred(0.0, r);
            for _ in 0..40 {
                let (x, y) = (rng.inside(xi), rng.inside(yi));
                let v = g(x, y);
                assert!(d.v.contains(v) && mv.contains(v), "{v} {d:?} {mv:?}");
                let h = 1e-6;
                let gx = (g(x + h, y) - g(x - h, y)) / (2.0 * h);
                let gy = (g(x, y + h) - g(x, y - h)) / (2.0 * h);
                if (x - xi.lo()).abs() > h && (xi.hi() - x).abs() > h {
                    assert!(d.d[0].widen(1e-6).contains(gx), "{gx} {:?}", d.d[0]);
                }
                if (y - yi.lo()).abs() > h && (yi.hi() - y).abs() > h {
                    assert!(d.d[1].widen(1e-6).contains(gy), "{gy} {:?}", d.d[1]);
                }
            }
        }
    }
}
