//! The grasp-plane window: the scan-line frame in which all of a feature pair's regions live.

use glam::DVec2;
use handey_scanline::{Frame, MAX_SIDE};

use crate::error::ProjectionError;

/// How the window around the part is sized, in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowSpec {
    /// Cell side (the scene's resolution), metres.
    pub cell: f64,
    /// Distance from the reference point to the farthest point of the gripper's footprint.
    pub reach: f64,
    /// Extra margin beyond the reach for approach and departure points.
    pub margin: f64,
}

/// The frame around the rectangle `lo..hi` (the part's projection onto the grasp plane, grasp
/// coordinates), grown by `reach + margin` on every side, with `cell`-sized cells; width and
/// height are rounded up to whole cells.
///
/// Reference points worth considering lie on the features (grasp points) or a few finger circles
/// beyond them (approach and departure points), so within `margin` of the part; any gripper part
/// placed there stays within `reach` of its reference point. Everything the C-space of such a
/// placement can depend on therefore lies inside the window.
///
/// # Errors
/// [`ProjectionError::Window`] if the inputs are not finite, the cell is not positive or the
/// window would exceed the scan-line limits.
pub fn window_frame(lo: DVec2, hi: DVec2, spec: WindowSpec) -> Result<Frame, ProjectionError> {
    let grow = spec.reach + spec.margin;
    let ok = lo.is_finite() && hi.is_finite() && grow.is_finite() && grow >= 0.0;
    if !(ok && spec.cell.is_finite() && spec.cell > 0.0) || hi.x < lo.x || hi.y < lo.y {
        return Err(ProjectionError::Window {
            reason: format!(
                "part extent {lo:?}..{hi:?}, cell {} m, reach {} m, margin {} m must be finite, \
                 ordered and positive",
                spec.cell, spec.reach, spec.margin
            ),
        });
    }
    let origin = lo - DVec2::splat(grow);
    let size = (hi - lo + DVec2::splat(2.0 * grow)) / spec.cell;
    let cells = |s: f64| -> Result<u32, ProjectionError> {
        // A billionth of a cell of slack so that exact multiples do not round up through float noise.
        let n = (s - 1e-9).ceil().max(1.0);
        if n > f64::from(MAX_SIDE) {
            return Err(ProjectionError::Window {
                reason: format!(
                    "{n} cells of {} m on a side exceed the scan-line limit of {MAX_SIDE}; use a \
                     coarser resolution",
                    spec.cell
                ),
            });
        }
        // 1 <= n <= MAX_SIDE, so the cast is exact.
        Ok(n as u32)
    };
    let (width, height) = (cells(size.x)?, cells(size.y)?);
    Frame::new([origin.x, origin.y], spec.cell, width, height).map_err(|e| {
        ProjectionError::Window {
            reason: e.to_string(),
        }
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn window_grows_and_rounds_up() {
        let spec = WindowSpec {
            cell: 0.002,
            reach: 0.1,
            margin: 0.05,
        };
        let f = window_frame(DVec2::new(-0.03, -0.02), DVec2::new(0.03, 0.0201), spec).unwrap();
        assert!((f.origin[0] + 0.18).abs() < 1e-12 && (f.origin[1] + 0.17).abs() < 1e-12);
        assert_eq!(f.width, 180);
        assert_eq!(f.height, 171); // 0.3401 / 0.002 = 170.05 → 171
        assert!(window_frame(DVec2::ZERO, DVec2::ONE, WindowSpec { cell: 0.0, ..spec }).is_err());
        let tiny = WindowSpec { cell: 1e-9, ..spec };
        assert!(matches!(
            window_frame(DVec2::ZERO, DVec2::ONE, tiny),
            Err(ProjectionError::Window { .. })
        ));
    }
}
