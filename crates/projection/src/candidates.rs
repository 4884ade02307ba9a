//! Candidate grasp points and candidate approach/departure points (paper, step 3 and Figure 10).

use handey_scanline::{Region, dilate_disk, erode_disk};

/// The grasp features rasterised in the grasp plane (cell centres), with their intersection and
/// union.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FeatureRegions {
    /// Projection of the pair's first face (`face_a`, at `n = +d/2`).
    pub face_a: Region,
    /// Projection of the pair's second face (`face_b`, at `n = -d/2`).
    pub face_b: Region,
    /// `face_a ∩ face_b`: where a finger pad touches both features.
    pub overlap: Region,
    /// `face_a ∪ face_b`.
    pub union: Region,
}

impl FeatureRegions {
    /// The feature regions from the two faces' rasterisations (same frame).
    pub fn new(face_a: Region, face_b: Region) -> Self {
        let overlap = face_a.intersection(&face_b);
        let union = face_a.union(&face_b);
        Self {
            face_a,
            face_b,
            overlap,
            union,
        }
    }
}

/// Candidate grasp points: reference points whose inscribed finger circle (radius
/// `inscribed_radius_cells`) lies inside the overlap of both features. Erosion of the overlap;
/// cells outside the grid count as outside. Obstacles are left to the C-space.
pub fn grasp_candidates(features: &FeatureRegions, inscribed_radius_cells: f64) -> Region {
    erode_disk(&features.overlap, inscribed_radius_cells)
}

/// Candidate approach (pickup) or departure (putdown) points: reference points whose circumscribed
/// finger circle (radius `circumscribed_radius_cells`) misses the union of the features and the
/// finger obstacles of that phase: `¬dilate(features ∪ finger_obstacles, r)`.
pub fn approach_candidates(
    features: &FeatureRegions,
    finger_obstacles: &Region,
    circumscribed_radius_cells: f64,
) -> Region {
    dilate_disk(
        &features.union.union(finger_obstacles),
        circumscribed_radius_cells,
    )
    .complement()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn candidates_on_two_offset_squares() {
        // face_a: cells 5..15 × 5..15; face_b: 8..18 × 5..15 → overlap 8..15 × 5..15 (7 × 10).
        let a = Region::rect(30, 30, 5, 5, 15, 15);
        let b = Region::rect(30, 30, 8, 5, 18, 15);
        let f = FeatureRegions::new(a, b);
        assert_eq!(f.overlap, Region::rect(30, 30, 8, 5, 15, 15));
        assert_eq!(f.union, Region::rect(30, 30, 5, 5, 18, 15));
        // Radius 2 cells: the overlap shrinks by 2 on every side.
        assert_eq!(
            grasp_candidates(&f, 2.0),
            Region::rect(30, 30, 10, 7, 13, 13)
        );
        let obstacle = Region::rect(30, 30, 25, 25, 26, 26);
        let free = approach_candidates(&f, &obstacle, 2.0);
        // Brute force: a cell is free iff no feature or obstacle cell lies within 2 cells.
        for j in 0..30i64 {
            for i in 0..30i64 {
                let mut hit = false;
                for dj in -2i64..=2 {
                    for di in -2i64..=2 {
                        if di * di + dj * dj <= 4
                            && (f.union.contains(i + di, j + dj)
                                || obstacle.contains(i + di, j + dj))
                        {
                            hit = true;
                        }
                    }
                }
                assert_eq!(free.contains(i, j), !hit, "cell {i},{j}");
            }
        }
    }
}
