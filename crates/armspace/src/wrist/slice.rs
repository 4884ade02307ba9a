//! The wrist disk of a reference cell swept over a θ slice, and the forbidden reference cells
//! it gives among the illegal wrist cells (a C-space obstacle on the extended frame).

use handey_scanline::{CspaceSlice, Frame, Polygon, Region, Shape};

use crate::error::{ArmspaceError, Result};

/// `Ok` for a finite increasing θ slice, else [`ArmspaceError::InvalidThetaSlice`].
pub(super) fn check_theta(index: usize, (theta0, theta1): (f64, f64)) -> Result<()> {
    if theta0.is_finite() && theta1.is_finite() && theta0 <= theta1 {
        Ok(())
    } else {
        Err(ArmspaceError::InvalidThetaSlice {
            index,
            theta0,
            theta1,
        })
    }
}

/// An octagon circumscribing the disk of radius `h/√2` (a reference cell's circumcircle)
/// around the wrist point `d0` (θ = 0, relative to the reference point).
pub(super) fn wrist_disk(d0: [f64; 2], h: f64) -> Polygon {
    let apothem = h * std::f64::consts::FRAC_1_SQRT_2 * (1.0 + 1e-9);
    let r = apothem / (std::f64::consts::PI / 8.0).cos();
    Polygon::from_ring(
        (0..8)
            .map(|i| {
                let a = (f64::from(i) + 0.5) * std::f64::consts::FRAC_PI_4;
                [d0[0] + r * a.cos(), d0[1] + r * a.sin()]
            })
            .collect(),
    )
}

/// The wrist disk swept over a θ slice, its offsets shifted by the extended frame's `margin`
/// (reference cell `p` of the grasp-plane frame reads the extended grid at `p + q + margin`).
/// `None` when a shape cell would fall outside the extended grid (it would count as free in
/// [`CspaceSlice`]): the whole slice is then forbidden. The margin covers the swept disk by
/// construction, so this does not happen in practice.
pub(super) fn slice_shape(
    disk: &Polygon,
    (theta0, theta1): (f64, f64),
    h: f64,
    margin: u32,
) -> Result<Option<Shape>> {
    let swept =
        Shape::swept(disk, theta0, theta1, h).map_err(|source| ArmspaceError::Scanline {
            during: "sweeping the wrist disk over a θ slice",
            source,
        })?;
    let m = margin as i32;
    let inside = swept
        .bbox()
        .is_none_or(|((x0, y0), (x1, y1))| x0.min(y0) >= -m && x1.max(y1) <= m);
    if !inside {
        return Ok(None);
    }
    let shifted: Vec<(i32, i32)> = swept.cells().map(|(dx, dy)| (dx + m, dy + m)).collect();
    Ok(Some(Shape::from_offsets(&shifted)))
}

/// Forbidden reference cells of `frame`: the C-space obstacle of the shifted swept `shape`
/// among the illegal wrist cells `bad` (on the extended frame).
pub(super) fn slice_forbidden(bad: &Region, shape: &Shape, frame: &Frame) -> Region {
    let mut slice = CspaceSlice::new(frame.width, frame.height);
    slice.add_obstacle(bad, shape);
    slice.finish()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use handey_scanline::RegionBuilder;

    /// The margin-shifted C-space slice read on the small grid equals the dense definition:
    /// reference cell `p` is forbidden iff some shape cell `q` has a bad wrist cell at
    /// `p + q + m` of the extended grid.
    #[test]
    fn shifted_slice_matches_dense_reference() {
        let (w, h, m) = (23u32, 17u32, 9i32);
        let (ew, eh) = (w + 2 * m as u32, h + 2 * m as u32);
        let mut b = RegionBuilder::new(ew, eh);
        let mut state = 7u64;
        for j in 0..eh {
            for i in 0..ew {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                if (state >> 60) < 3 {
                    b.push_cell(i64::from(i), i64::from(j));
                }
            }
        }
        let bad = b.build();
        let octagon = Polygon::rect([0.05, -0.004], [0.058, 0.004]);
        let swept = Shape::swept(&octagon, 0.3, 0.9, 0.01).unwrap();
        let shifted: Vec<(i32, i32)> = swept.cells().map(|(x, y)| (x + m, y + m)).collect();
        let mut slice = CspaceSlice::new(w, h);
        slice.add_obstacle(&bad, &Shape::from_offsets(&shifted));
        let got = slice.finish();
        for j in 0..h as i64 {
            for i in 0..w as i64 {
                let want = swept
                    .cells()
                    .any(|(dx, dy)| bad.contains(i + i64::from(dx + m), j + i64::from(dy + m)));
                assert_eq!(got.contains(i, j), want, "cell ({i}, {j})");
            }
        }
        assert!(got.area() > 0 && got.area() < u64::from(w * h));
    }
}
