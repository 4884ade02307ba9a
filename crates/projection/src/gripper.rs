//! The gripper parts' in-plane footprints and the slabs they sweep along the grasp-plane normal.

use handey_scanline::Polygon;
use handey_scene::{Gripper, GripperPart};

/// The footprint of `part` in the grasp plane at θ = 0, in metres relative to the gripper's
/// reference point: at θ = 0 the direction from the reference point towards the flange is `+u`.
///
/// Fingers: `[-l/2, l/2] × [-width/2, width/2]` (length `l` along the gripper's approach axis).
/// Body: `[l/2, l/2 + body.z] × [-body.y/2, body.y/2]`. Flange: `[l/2 + body.z, l/2 + body.z +
/// flange.z] × [-flange.y/2, flange.y/2]`. Both fingers have the same footprint; they differ in
/// their slab ([`part_slab`]). The planner rotates and sweeps these with
/// `handey_scanline::Shape::swept`.
///
/// ```
/// use handey_projection::part_polygon;
/// use handey_scene::{Finger, Gripper, GripperPart};
/// let g = Gripper { finger: Finger { thickness: 0.008, width: 0.02, length: 0.04 },
///     body: [0.10, 0.04, 0.05], flange: [0.06, 0.06, 0.015], max_opening: 0.085, clearance: 0.008 };
/// let (lo, hi) = part_polygon(&g, GripperPart::Body).bbox().unwrap();
/// assert!((lo[0] - 0.02).abs() < 1e-12 && (hi[0] - 0.07).abs() < 1e-12);
/// assert!((lo[1] + 0.02).abs() < 1e-12 && (hi[1] - 0.02).abs() < 1e-12);
/// ```
pub fn part_polygon(gripper: &Gripper, part: GripperPart) -> Polygon {
    let half_l = 0.5 * gripper.finger.length;
    let body_end = half_l + gripper.body[2];
    match part {
        GripperPart::FingerPos | GripperPart::FingerNeg => {
            let half_w = 0.5 * gripper.finger.width;
            Polygon::rect([-half_l, -half_w], [half_l, half_w])
        }
        GripperPart::Body => {
            let half_w = 0.5 * gripper.body[1];
            Polygon::rect([half_l, -half_w], [body_end, half_w])
        }
        GripperPart::Flange => {
            let half_w = 0.5 * gripper.flange[1];
            Polygon::rect([body_end, -half_w], [body_end + gripper.flange[2], half_w])
        }
    }
}

/// The slab `(z0, z1)`, `z0 < z1`, that `part` sweeps along the grasp-plane normal `n` (grasp
/// coordinates, metres) for a feature pair `feature_distance` apart (face_a at `+d/2`, face_b at
/// `-d/2`).
///
/// The gripper's `x` axis is `n`, so the `+x` finger is on face_a's side. A finger's slab runs from
/// the face outwards by the opening clearance plus the finger thickness: `[d/2, d/2 + c + t]`
/// for [`GripperPart::FingerPos`], `[-(d/2 + c + t), -d/2]` for [`GripperPart::FingerNeg`]. It
/// covers both the open finger (approach and departure, inner face at `d/2 + c`) and the closed one
/// (at the grasp, touching the face), so one C-space serves the whole Cartesian motion. Body and
/// flange are centred: `[-x/2, x/2]` with `x` their size along the closing axis.
pub fn part_slab(gripper: &Gripper, part: GripperPart, feature_distance: f64) -> (f64, f64) {
    let half_d = 0.5 * feature_distance;
    let reach = half_d + gripper.clearance + gripper.finger.thickness;
    match part {
        GripperPart::FingerPos => (half_d, reach),
        GripperPart::FingerNeg => (-reach, -half_d),
        GripperPart::Body => (-0.5 * gripper.body[0], 0.5 * gripper.body[0]),
        GripperPart::Flange => (-0.5 * gripper.flange[0], 0.5 * gripper.flange[0]),
    }
}

/// Index of `part` in [`GripperPart::ALL`] order (`FingerPos`, `FingerNeg`, `Body`, `Flange`).
pub(crate) fn part_index(part: GripperPart) -> usize {
    match part {
        GripperPart::FingerPos => 0,
        GripperPart::FingerNeg => 1,
        GripperPart::Body => 2,
        GripperPart::Flange => 3,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use handey_scene::Finger;

    fn gripper() -> Gripper {
        Gripper {
            finger: Finger {
                thickness: 0.008,
                width: 0.02,
                length: 0.04,
            },
            body: [0.10, 0.04, 0.05],
            flange: [0.06, 0.06, 0.015],
            max_opening: 0.085,
            clearance: 0.008,
        }
    }

    #[test]
    fn slabs_follow_the_conventions() {
        let g = gripper();
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert!(close(
            part_slab(&g, GripperPart::FingerPos, 0.05),
            (0.025, 0.041)
        ));
        assert!(close(
            part_slab(&g, GripperPart::FingerNeg, 0.05),
            (-0.041, -0.025)
        ));
        assert!(close(part_slab(&g, GripperPart::Body, 0.05), (-0.05, 0.05)));
        assert!(close(
            part_slab(&g, GripperPart::Flange, 0.05),
            (-0.03, 0.03)
        ));
    }

    #[test]
    fn footprints_tile_along_the_flange_direction() {
        let g = gripper();
        let bb = |p| part_polygon(&g, p).bbox().unwrap();
        assert_eq!(bb(GripperPart::FingerPos), ([-0.02, -0.01], [0.02, 0.01]));
        assert_eq!(bb(GripperPart::FingerNeg), bb(GripperPart::FingerPos));
        let (lo, hi) = bb(GripperPart::Flange);
        assert!((lo[0] - 0.07).abs() < 1e-12 && (hi[0] - 0.085).abs() < 1e-12);
        assert!((lo[1] + 0.03).abs() < 1e-12 && (hi[1] - 0.03).abs() < 1e-12);
        for p in GripperPart::ALL {
            assert_eq!(GripperPart::ALL[part_index(p)], p);
        }
    }
}
