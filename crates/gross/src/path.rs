//! A joint-space path: configurations with the time-free parameter s ∈ [0, 1].

use serde::Serialize;

use crate::error::{GrossError, Result};
use crate::model::lerp;

/// A piecewise-linear joint-space path: configurations `q₀ … qₙ` (radians) and, for each, the
/// time-free parameter `sₖ` ∈ [0, 1], the cumulative Euclidean joint distance from `q₀`
/// divided by the total (`s₀ = 0`, `sₙ = 1`; a path of zero length has `sₖ = k / n`, and a
/// single configuration `s₀ = 0`). Serialises as `{configurations, s, length}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointPath {
    configurations: Vec<[f64; 6]>,
    s: Vec<f64>,
    length: f64,
}

/// Euclidean distance between two configurations, radians.
pub fn joint_distance(qa: &[f64; 6], qb: &[f64; 6]) -> f64 {
    (0..6).map(|i| (qb[i] - qa[i]).powi(2)).sum::<f64>().sqrt()
}

impl JointPath {
    /// A path through `configurations`, in order.
    ///
    /// # Errors
    /// [`GrossError::EmptyPath`] when `configurations` is empty.
    pub fn new(configurations: Vec<[f64; 6]>) -> Result<Self> {
        if configurations.is_empty() {
            return Err(GrossError::EmptyPath);
        }
        let mut cumulative = Vec::with_capacity(configurations.len());
        let mut total = 0.0;
        cumulative.push(0.0);
        for w in configurations.windows(2) {
            if let [a, b] = w {
                total += joint_distance(a, b);
            }
            cumulative.push(total);
        }
        let n = configurations.len() - 1;
        let s = if total > 0.0 {
            let mut s: Vec<f64> = cumulative.iter().map(|c| c / total).collect();
            if let Some(last) = s.last_mut() {
                *last = 1.0;
            }
            s
        } else if n == 0 {
            vec![0.0]
        } else {
            // usize → f64 is exact for any realistic count.
            #[allow(clippy::cast_precision_loss)]
            (0..=n).map(|k| k as f64 / n as f64).collect()
        };
        Ok(Self {
            configurations,
            s,
            length: total,
        })
    }

    /// The configurations, in order (never empty).
    pub fn configurations(&self) -> &[[f64; 6]] {
        &self.configurations
    }

    /// The parameter `s` of each configuration (non-decreasing, from 0 to 1).
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// The first configuration.
    pub fn start(&self) -> [f64; 6] {
        // Never empty (checked in `new`).
        self.configurations.first().copied().unwrap_or([0.0; 6])
    }

    /// The last configuration.
    pub fn goal(&self) -> [f64; 6] {
        self.configurations.last().copied().unwrap_or([0.0; 6])
    }

    /// Total Euclidean joint distance, radians.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Number of straight segments (configurations − 1).
    pub fn segment_count(&self) -> usize {
        self.configurations.len().saturating_sub(1)
    }

    /// The configuration at parameter `s` (clamped to [0, 1]), linear within a segment.
    pub fn at(&self, s: f64) -> [f64; 6] {
        let s = if s.is_nan() { 0.0 } else { s.clamp(0.0, 1.0) };
        for (k, w) in self.s.windows(2).enumerate() {
            if let ([s0, s1], Some(a), Some(b)) = (
                w,
                self.configurations.get(k),
                self.configurations.get(k + 1),
            ) && s <= *s1
            {
                let t = if s1 > s0 { (s - s0) / (s1 - s0) } else { 1.0 };
                return lerp(a, b, t);
            }
        }
        self.goal()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn parameter_is_cumulative_distance() {
        let p = JointPath::new(vec![
            [0.0; 6],
            [3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [3.0, 4.0, 0.0, 0.0, 0.0, 0.0],
        ])
        .unwrap();
        assert_eq!(p.s(), &[0.0, 3.0 / 7.0, 1.0]);
        assert!((p.length() - 7.0).abs() < 1e-12);
        assert_eq!(p.at(0.5)[0], 3.0);
        assert!((p.at(0.5)[1] - 0.5).abs() < 1e-12);
        assert_eq!(p.at(2.0), p.goal());
        assert_eq!(p.at(-1.0), p.start());
        assert_eq!(p.segment_count(), 2);
    }

    #[test]
    fn degenerate_paths() {
        assert!(matches!(JointPath::new(vec![]), Err(GrossError::EmptyPath)));
        assert_eq!(JointPath::new(vec![[1.0; 6]]).unwrap().s(), &[0.0]);
        assert_eq!(
            JointPath::new(vec![[1.0; 6], [1.0; 6]]).unwrap().s(),
            &[0.0, 1.0]
        );
    }
}
