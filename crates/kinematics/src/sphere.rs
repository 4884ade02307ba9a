//! Grasp-plane normals spread evenly on the sphere (a Fibonacci lattice), each with its fixed
//! in-plane reference axis, and a bucket grid for nearest-normal lookup.

use glam::DVec3;

/// Reference axis rule: `r(n)` is the normalised projection of the base frame's z axis onto
/// the plane normal to `n`; when `n` is within about 8° of ±z (|n·z| > 0.99), the projection of
/// the base x axis is used instead.
pub fn reference_axis(n: DVec3) -> DVec3 {
    let helper = if n.z.abs() > 0.99 { DVec3::X } else { DVec3::Z };
    (helper - helper.dot(n) * n).normalize()
}

/// `count` unit vectors spread evenly over the sphere: the Fibonacci lattice
/// `z_k = 1 − (2k + 1)/count`, `φ_k = k · π(3 − √5)`.
pub fn fibonacci_normals(count: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|k| {
            let z = 1.0 - (2.0 * k as f64 + 1.0) / count as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (s, c) = (k as f64 * golden).sin_cos();
            DVec3::new(r * c, r * s, z)
        })
        .collect()
}

/// Nearest-normal lookup over a (z, φ) bucket grid: each bucket lists every normal that can be
/// nearest to some direction in the bucket.
#[derive(Clone, Debug)]
pub struct NormalIndex {
    normals: Vec<DVec3>,
    z_bins: usize,
    phi_bins: usize,
    /// Start of each bucket's candidates in `candidates` (len = buckets + 1).
    starts: Vec<u32>,
    candidates: Vec<u32>,
}

impl NormalIndex {
    /// Builds the index over `normals` (unit vectors, not empty).
    pub fn new(normals: Vec<DVec3>) -> Self {
        let covering = covering_estimate(&normals);
        Self::with_covering(normals, covering)
    }

    /// Builds the index with a known [`covering_estimate`] of `normals` (skips the estimate,
    /// the costly part).
    ///
    /// A bucket's candidates are the normals within its radius plus the padded covering radius
    /// of its centre. Two shortcuts give the same lists as testing every normal against every
    /// bucket (what a table load paid, 0.7 ms for 256 normals): the buckets of one z band are
    /// the band's first bucket turned about z, so they share its radius; and a normal within
    /// angle ρ of the centre has its polar angle within ρ of the centre's, so only the normals
    /// in that band of heights (a binary search in the normals sorted by z) are tested.
    pub fn with_covering(normals: Vec<DVec3>, covering: f64) -> Self {
        let count = normals.len().max(1);
        let z_bins = ((count as f64).sqrt().ceil() as usize).max(2);
        let phi_bins = 2 * z_bins;
        // A direction's nearest normal is within bucket radius + covering radius of the bucket
        // centre; the estimate is padded.
        let covering = covering * 1.5 + 1e-6;
        // Non-finite normals never pass the test below; left out, the heights sort totally.
        let mut by_z: Vec<(f64, u32)> = normals
            .iter()
            .enumerate()
            .filter(|(_, n)| n.is_finite())
            .map(|(k, n)| (n.z, k as u32))
            .collect();
        by_z.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut starts = Vec::with_capacity(z_bins * phi_bins + 1);
        let mut candidates = Vec::new();
        starts.push(0);
        for iz in 0..z_bins {
            let (_, radius) = bucket_centre_radius(iz, 0, z_bins, phi_bins);
            let reach = (radius + covering).min(std::f64::consts::PI);
            let cos_reach = reach.cos();
            for ip in 0..phi_bins {
                let centre = bucket_centre(iz, ip, z_bins, phi_bins);
                let polar = centre.z.clamp(-1.0, 1.0).acos();
                // Heights of the polar band (padded for rounding).
                let z_lo = (polar + reach).min(std::f64::consts::PI).cos() - 1e-9;
                let z_hi = (polar - reach).max(0.0).cos() + 1e-9;
                let lo = by_z.partition_point(|p| p.0 < z_lo);
                let hi = by_z.partition_point(|p| p.0 <= z_hi).max(lo);
                let first = candidates.len();
                for &(_, k) in by_z.get(lo..hi).unwrap_or(&[]) {
                    if normals
                        .get(k as usize)
                        .is_some_and(|n| n.dot(centre) >= cos_reach)
                    {
                        candidates.push(k);
                    }
                }
                if let Some(bucket) = candidates.get_mut(first..) {
                    bucket.sort_unstable();
                }
                starts.push(candidates.len() as u32);
            }
        }
        Self {
            normals,
            z_bins,
            phi_bins,
            starts,
            candidates,
        }
    }

    /// The normals.
    pub fn normals(&self) -> &[DVec3] {
        &self.normals
    }

    /// Index of the normal nearest to the unit vector `n` (largest dot product).
    pub fn nearest(&self, n: DVec3) -> usize {
        let bucket = bucket_of(n, self.z_bins, self.phi_bins);
        let (lo, hi) = match (self.starts.get(bucket), self.starts.get(bucket + 1)) {
            (Some(&lo), Some(&hi)) => (lo as usize, hi as usize),
            _ => (0, 0),
        };
        let mut best = usize::MAX;
        let mut best_dot = f64::NEG_INFINITY;
        for &k in self.candidates.get(lo..hi).unwrap_or(&[]) {
            let k = k as usize;
            if let Some(m) = self.normals.get(k) {
                let d = m.dot(n);
                if d > best_dot || (d == best_dot && k < best) {
                    best_dot = d;
                    best = k;
                }
            }
        }
        if best == usize::MAX {
            nearest_brute(&self.normals, n).0
        } else {
            best
        }
    }
}

/// The covering radius of `normals`: the largest angle from any direction to its nearest
/// normal, estimated on a Fibonacci lattice 16 times as fine (an estimate, not a bound: users
/// that need a bound measure the actual angle, see the tables).
pub fn covering_estimate(normals: &[DVec3]) -> f64 {
    let probes = fibonacci_normals(16 * normals.len() + 64);
    probes
        .iter()
        .map(|p| nearest_brute(normals, *p).1)
        .fold(0.0, f64::max)
}

/// Index and angle of the nearest normal, by brute force (the reference).
pub fn nearest_brute(normals: &[DVec3], n: DVec3) -> (usize, f64) {
    let mut best = 0;
    let mut best_dot = f64::NEG_INFINITY;
    for (k, m) in normals.iter().enumerate() {
        let d = m.dot(n);
        if d > best_dot {
            best_dot = d;
            best = k;
        }
    }
    (best, best_dot.clamp(-1.0, 1.0).acos())
}

fn bucket_of(n: DVec3, z_bins: usize, phi_bins: usize) -> usize {
    let z = n.z.clamp(-1.0, 1.0);
    let iz = (((1.0 - z) * 0.5 * z_bins as f64) as usize).min(z_bins - 1);
    let phi = n.y.atan2(n.x).rem_euclid(std::f64::consts::TAU);
    let ip = ((phi / std::f64::consts::TAU * phi_bins as f64) as usize).min(phi_bins - 1);
    iz * phi_bins + ip
}

/// Height of the bucket edge `t` (in bucket units) of a grid of `z_bins` bands.
fn z_at(t: f64, z_bins: usize) -> f64 {
    1.0 - 2.0 * t / z_bins as f64
}

/// Azimuth of the bucket edge `t` (in bucket units) of a grid of `phi_bins` sectors.
fn phi_at(t: f64, phi_bins: usize) -> f64 {
    t / phi_bins as f64 * std::f64::consts::TAU
}

/// The unit vector at height `z` and azimuth `phi`.
fn dir(z: f64, phi: f64) -> DVec3 {
    let r = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A bucket's centre direction.
fn bucket_centre(iz: usize, ip: usize, z_bins: usize, phi_bins: usize) -> DVec3 {
    let (z0, z1) = (z_at(iz as f64, z_bins), z_at(iz as f64 + 1.0, z_bins));
    let (p0, p1) = (
        phi_at(ip as f64, phi_bins),
        phi_at(ip as f64 + 1.0, phi_bins),
    );
    dir(0.5 * (z0 + z1), 0.5 * (p0 + p1)).normalize()
}

/// A bucket's centre direction and an upper bound of the angle to any direction in it.
fn bucket_centre_radius(iz: usize, ip: usize, z_bins: usize, phi_bins: usize) -> (DVec3, f64) {
    let (z0, z1) = (z_at(iz as f64, z_bins), z_at(iz as f64 + 1.0, z_bins));
    let (p0, p1) = (
        phi_at(ip as f64, phi_bins),
        phi_at(ip as f64 + 1.0, phi_bins),
    );
    let centre = bucket_centre(iz, ip, z_bins, phi_bins);
    // Sample the bucket's boundary densely; add a margin for the arcs between samples.
    let mut radius: f64 = 0.0;
    let steps = 16;
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        for d in [
            dir(z0, p0 + t * (p1 - p0)),
            dir(z1, p0 + t * (p1 - p0)),
            dir(z0 + t * (z1 - z0), p0),
            dir(z0 + t * (z1 - z0), p1),
        ] {
            radius = radius.max(d.dot(centre).clamp(-1.0, 1.0).acos());
        }
    }
    (centre, radius * 1.05 + 1e-6)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn reference_axis_is_unit_and_in_plane() {
        for n in fibonacci_normals(200) {
            let r = reference_axis(n);
            assert!((r.length() - 1.0).abs() < 1e-12);
            assert!(r.dot(n).abs() < 1e-12);
        }
    }

    /// The bucket lists of the shortcuts equal those of testing every normal against every
    /// bucket with the bucket's own radius (the index as it was built before).
    #[test]
    fn bucket_lists_equal_the_exhaustive_ones() {
        for count in [1usize, 7, 50, 256, 512, 1000] {
            let normals = fibonacci_normals(count);
            let covering = covering_estimate(&normals);
            let index = NormalIndex::with_covering(normals.clone(), covering);
            let padded = covering * 1.5 + 1e-6;
            let mut want = Vec::new();
            let mut bounds = vec![0u32];
            for iz in 0..index.z_bins {
                for ip in 0..index.phi_bins {
                    let (centre, radius) =
                        bucket_centre_radius(iz, ip, index.z_bins, index.phi_bins);
                    let cos_reach = (radius + padded).min(std::f64::consts::PI).cos();
                    for (k, n) in normals.iter().enumerate() {
                        if n.dot(centre) >= cos_reach {
                            want.push(k as u32);
                        }
                    }
                    bounds.push(want.len() as u32);
                }
            }
            assert_eq!(index.starts, bounds, "{count}");
            assert_eq!(index.candidates, want, "{count}");
        }
    }

    #[test]
    fn nearest_equals_brute_force() {
        let mut state = 12345u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for count in [7usize, 50, 512] {
            let normals = fibonacci_normals(count);
            let index = NormalIndex::new(normals.clone());
            for _ in 0..2000 {
                let v = DVec3::new(next(), next(), next());
                if v.length() < 1e-3 {
                    continue;
                }
                let n = v.normalize();
                let k = index.nearest(n);
                let (kb, _) = nearest_brute(&normals, n);
                assert!(
                    (normals[k].dot(n) - normals[kb].dot(n)).abs() < 1e-15,
                    "{count} {n}"
                );
            }
            // Exactly at the poles and on bucket seams.
            for n in [DVec3::Z, -DVec3::Z, DVec3::X, -DVec3::X, DVec3::Y] {
                let k = index.nearest(n);
                let (kb, _) = nearest_brute(&normals, n);
                assert!((normals[k].dot(n) - normals[kb].dot(n)).abs() < 1e-15);
            }
        }
    }
}
