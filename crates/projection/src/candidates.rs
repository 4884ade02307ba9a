//! Candidate grasp points and candidate approach/departure points (paper, step 3 and Figure 10),
//! exact for every reference point of a cell: a cell is a grasp candidate only when the
//! inscribed finger circle lies inside both grasp faces wherever in the cell the reference
//! point is, an approach/departure candidate only when the circumscribed circle misses both faces
//! and the finger obstacles wherever in the cell it is. Faces are tested as exact polygons (not
//! their rasters), so the regions do not depend on where the cell centres fall.

use glam::DVec2;
use handey_scanline::{CspaceSlice, Frame, Region, RegionBuilder, Shape};

/// The grasp features rasterised in the grasp plane (cell centres), with their intersection and
/// union: for figures and the projection's checks; the candidate regions use the polygons.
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

/// Whether `p` lies inside the face bounded by `rings` (its outer ring and holes; even-odd
/// rule; points on an edge may go either way).
pub fn point_in_ring<R: AsRef<[DVec2]>>(rings: &[R], p: DVec2) -> bool {
    let mut inside = false;
    for ring in rings {
        let ring = ring.as_ref();
        let n = ring.len();
        for k in 0..n {
            let a = ring[k];
            let b = ring[(k + 1) % n];
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > p.x {
                    inside = !inside;
                }
            }
        }
    }
    inside
}

/// Euclidean distance from point `p` to the segment `a b`.
fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * ab)).length()
}

/// Euclidean distance from point `p` to the closed box `[lo, hi]` (0 inside).
fn point_box_distance(p: DVec2, lo: DVec2, hi: DVec2) -> f64 {
    let d = (lo - p).max(p - hi).max(DVec2::ZERO);
    d.length()
}

/// Whether the segment `a b` meets the closed box `[lo, hi]` (Liang–Barsky clipping).
fn segment_meets_box(a: DVec2, b: DVec2, lo: DVec2, hi: DVec2) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x - lo.x),
        (d.x, hi.x - a.x),
        (-d.y, a.y - lo.y),
        (d.y, hi.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Exact distance between the segment `a b` and the closed box `[lo, hi]`: 0 when they meet,
/// else attained at an endpoint of the segment or a corner of the box (two disjoint convex
/// polygons are closest at a vertex of one of them).
pub fn segment_box_distance(a: DVec2, b: DVec2, lo: DVec2, hi: DVec2) -> f64 {
    if segment_meets_box(a, b, lo, hi) {
        return 0.0;
    }
    let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
    let from_corners = corners
        .iter()
        .map(|c| point_segment_distance(*c, a, b))
        .fold(f64::INFINITY, f64::min);
    point_box_distance(a, lo, hi)
        .min(point_box_distance(b, lo, hi))
        .min(from_corners)
}

// The reference of `FaceIndex` (all edges), for tests.
#[cfg(test)]
/// Distance from the box `[lo, hi]` to the boundary of the face bounded by `rings`.
fn boundary_distance(rings: &[Vec<DVec2>], lo: DVec2, hi: DVec2) -> f64 {
    rings
        .iter()
        .flat_map(|ring| {
            let n = ring.len();
            (0..n).map(move |k| segment_box_distance(ring[k], ring[(k + 1) % n], lo, hi))
        })
        .fold(f64::INFINITY, f64::min)
}

// The reference of `FaceIndex` (all edges), for tests.
#[cfg(test)]
/// Whether every point of the box lies at least `r` inside the face (`r > 0`): the box's
/// centre is inside and the box keeps `r` from every edge of every ring.
fn box_deep_inside(rings: &[Vec<DVec2>], lo: DVec2, hi: DVec2, r: f64) -> bool {
    point_in_ring(rings, 0.5 * (lo + hi)) && boundary_distance(rings, lo, hi) >= r
}

// The reference of `FaceIndex` (all edges), for tests.
#[cfg(test)]
/// Whether every point of the box lies farther than `r` from the face (inside included).
fn box_far_outside(rings: &[Vec<DVec2>], lo: DVec2, hi: DVec2, r: f64) -> bool {
    !point_in_ring(rings, 0.5 * (lo + hi)) && boundary_distance(rings, lo, hi) > r
}

/// A face's ring edges bucketed by the frame's cell rows, for the per-cell tests of the
/// candidate regions: the bucket of row `j` holds every edge whose y-range comes within
/// `reach` of the row (one row of slack each side), so a test at distance at most `reach` from
/// a box in row `j`, and the crossing-number test at a point of row `j`, see every edge that
/// can matter. The answers are those of the tests over all edges (`box_deep_inside`,
/// `box_far_outside`, kept as the tests' reference); only edges farther than `reach` are
/// skipped.
struct FaceIndex<'a> {
    rings: &'a [Vec<DVec2>],
    edges: Vec<[DVec2; 2]>,
    rows: Vec<Vec<u32>>,
    reach: f64,
}

impl<'a> FaceIndex<'a> {
    fn new(rings: &'a [Vec<DVec2>], frame: &Frame, reach: f64) -> Self {
        let height = frame.height as usize;
        let mut edges = Vec::new();
        let mut rows: Vec<Vec<u32>> = vec![Vec::new(); height];
        let row = |y: f64| ((y - frame.origin[1]) / frame.cell).floor();
        for ring in rings {
            let n = ring.len();
            for k in 0..n {
                let (a, b) = (ring[k], ring[(k + 1) % n]);
                let index = u32::try_from(edges.len()).unwrap_or(u32::MAX);
                edges.push([a, b]);
                let lo = row(a.y.min(b.y) - reach) - 1.0;
                let hi = row(a.y.max(b.y) + reach) + 1.0;
                if !(lo.is_finite() && hi.is_finite()) {
                    // Non-finite coordinates: the edge goes to every row (tests stay exact).
                    rows.iter_mut().for_each(|r| r.push(index));
                    continue;
                }
                let j0 = lo.clamp(0.0, height as f64) as usize;
                let j1 = (hi + 1.0).clamp(0.0, height as f64) as usize;
                for r in rows.get_mut(j0..j1).into_iter().flatten() {
                    r.push(index);
                }
            }
        }
        FaceIndex {
            rings,
            edges,
            rows,
            reach,
        }
    }

    fn row_edges(&self, j: i64) -> impl Iterator<Item = &[DVec2; 2]> {
        usize::try_from(j)
            .ok()
            .and_then(|j| self.rows.get(j))
            .into_iter()
            .flatten()
            .filter_map(|&e| self.edges.get(e as usize))
    }

    /// Whether `p`, a point of row `j`, lies inside the face (as [`point_in_ring`] over all
    /// edges).
    fn inside(&self, j: i64, p: DVec2) -> bool {
        let mut inside = false;
        for [a, b] in self.row_edges(j) {
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > p.x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Whether some edge comes within `r ≤ reach` of the box `[lo, hi]` of row `j`: closer
    /// than `r` (`strict`) or at most `r`.
    fn near(&self, j: i64, lo: DVec2, hi: DVec2, r: f64, strict: bool) -> bool {
        debug_assert!(r <= self.reach);
        self.row_edges(j).any(|[a, b]| {
            // The edge's box farther than r from the cell: the edge is too.
            let elo = a.min(*b);
            let ehi = a.max(*b);
            let gap = (elo - hi).max(lo - ehi).max(DVec2::ZERO).length();
            if gap > r {
                return false;
            }
            let d = segment_box_distance(*a, *b, lo, hi);
            if strict { d < r } else { d <= r }
        })
    }

    /// Whether every point of the box `[lo, hi]` of row `j` lies at least `r ≤ reach` inside
    /// the face.
    fn deep_inside(&self, j: i64, lo: DVec2, hi: DVec2, r: f64) -> bool {
        self.inside(j, 0.5 * (lo + hi)) && !self.near(j, lo, hi, r, true)
    }

    /// Whether every point of the box `[lo, hi]` of row `j` lies farther than `r ≤ reach`
    /// from the face.
    fn far_outside(&self, j: i64, lo: DVec2, hi: DVec2, r: f64) -> bool {
        !self.inside(j, 0.5 * (lo + hi)) && !self.near(j, lo, hi, r, false)
    }

    fn is_empty(&self) -> bool {
        self.rings.is_empty()
    }
}

/// The cell `(i, j)` of `frame` as a box in grasp-plane metres.
fn cell_box(frame: &Frame, i: i64, j: i64) -> (DVec2, DVec2) {
    let lo = DVec2::new(
        frame.origin[0] + i as f64 * frame.cell,
        frame.origin[1] + j as f64 * frame.cell,
    );
    (lo, lo + DVec2::splat(frame.cell))
}

/// The cells of `frame` whose boxes meet the bounding box `[lo, hi]` (clamped to the frame),
/// as index ranges `(i0..i1, j0..j1)`.
fn cells_over(frame: &Frame, lo: DVec2, hi: DVec2) -> (i64, i64, i64, i64) {
    let h = frame.cell;
    let clamp_x = |v: f64| v.clamp(0.0, f64::from(frame.width)) as i64;
    let clamp_y = |v: f64| v.clamp(0.0, f64::from(frame.height)) as i64;
    let i0 = clamp_x(((lo.x - frame.origin[0]) / h).floor());
    let i1 = clamp_x(((hi.x - frame.origin[0]) / h).ceil());
    let j0 = clamp_y(((lo.y - frame.origin[1]) / h).floor());
    let j1 = clamp_y(((hi.y - frame.origin[1]) / h).ceil());
    (i0, i1, j0, j1)
}

fn bbox(rings: &[&[Vec<DVec2>]]) -> (DVec2, DVec2) {
    rings
        .iter()
        .flat_map(|f| f.iter())
        .flat_map(|r| r.iter())
        .fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
}

/// Candidate grasp points: cells every point of which has its inscribed finger circle (radius
/// `inscribed_radius`, metres) inside both faces (each given by its rings, outer first, in
/// grasp-plane coordinates); the circle inside both faces is inside their overlap. Obstacles
/// are left to the C-space.
pub fn grasp_candidates(
    frame: &Frame,
    face_a: &[Vec<DVec2>],
    face_b: &[Vec<DVec2>],
    inscribed_radius: f64,
) -> Region {
    let mut out = RegionBuilder::new(frame.width, frame.height);
    if face_a.is_empty() || face_b.is_empty() {
        return out.build();
    }
    // Only cells inside both faces' boxes shrunk by the radius can qualify.
    let (la, ha) = bbox(&[face_a]);
    let (lb, hb) = bbox(&[face_b]);
    let lo = la.max(lb) + DVec2::splat(inscribed_radius);
    let hi = ha.min(hb) - DVec2::splat(inscribed_radius);
    if lo.x > hi.x || lo.y > hi.y {
        return out.build();
    }
    let (i0, i1, j0, j1) = cells_over(frame, lo, hi);
    let (ia, ib) = (
        FaceIndex::new(face_a, frame, inscribed_radius),
        FaceIndex::new(face_b, frame, inscribed_radius),
    );
    for j in j0..j1 {
        for i in i0..i1 {
            let (blo, bhi) = cell_box(frame, i, j);
            if ia.deep_inside(j, blo, bhi, inscribed_radius)
                && ib.deep_inside(j, blo, bhi, inscribed_radius)
            {
                out.push_cell(i, j);
            }
        }
    }
    out.build()
}

/// Whether `rings` describe an edge or a vertex rather than a face: one ring of two points (a
/// segment, the projection of a face-edge pair's edge) or one point (a face-vertex pair's
/// vertex). See `handey_scene::FeaturePair::rings_b`.
pub fn is_point_feature<R: AsRef<[DVec2]>>(rings: &[R]) -> bool {
    matches!(rings, [r] if r.as_ref().len() < 3)
}

/// The segment `(p, q)` of a point feature (`p == q` for a vertex), `None` for a face.
pub fn point_feature_segment<R: AsRef<[DVec2]>>(rings: &[R]) -> Option<(DVec2, DVec2)> {
    match rings {
        [r] => match r.as_ref() {
            [p] => Some((*p, *p)),
            [p, q] => Some((*p, *q)),
            _ => None,
        },
        _ => None,
    }
}

/// The cells whose closed boxes meet the segment `p q` (a point when `p == q`): an edge's or a
/// vertex's projection as a region, for figures.
pub fn segment_cells(frame: &Frame, p: DVec2, q: DVec2) -> Region {
    let mut out = RegionBuilder::new(frame.width, frame.height);
    let (i0, i1, j0, j1) = cells_over(frame, p.min(q), p.max(q));
    for j in j0..j1 {
        for i in i0..i1 {
            let (blo, bhi) = cell_box(frame, i, j);
            if segment_box_distance(p, q, blo, bhi) == 0.0 {
                out.push_cell(i, j);
            }
        }
    }
    out.build()
}

/// Candidate grasp points of a face-edge or face-vertex pair: cells every point of which has
/// its inscribed finger circle (radius `inscribed_radius`) inside the face `face_a` (rings, as
/// in [`grasp_candidates`]) and meeting the feature, the segment `p q` (`p == q` for a vertex;
/// grasp-plane coordinates). The circle then covers a piece of the edge (or the vertex) that
/// lies inside the face's contact patch: the two fingers press against each other through
/// both contacts. Exact: the face test as in [`grasp_candidates`]; the distance from a point of
/// the cell to the segment is largest at a corner of the cell (a convex function on a box).
pub fn grasp_candidates_touching(
    frame: &Frame,
    face_a: &[Vec<DVec2>],
    p: DVec2,
    q: DVec2,
    inscribed_radius: f64,
) -> Region {
    let r = inscribed_radius;
    let mut out = RegionBuilder::new(frame.width, frame.height);
    if face_a.is_empty() {
        return out.build();
    }
    let (la, ha) = bbox(&[face_a]);
    let lo = (la + DVec2::splat(r)).max(p.min(q) - DVec2::splat(r));
    let hi = (ha - DVec2::splat(r)).min(p.max(q) + DVec2::splat(r));
    if lo.x > hi.x || lo.y > hi.y {
        return out.build();
    }
    let (i0, i1, j0, j1) = cells_over(frame, lo, hi);
    let ia = FaceIndex::new(face_a, frame, r);
    for j in j0..j1 {
        for i in i0..i1 {
            let (blo, bhi) = cell_box(frame, i, j);
            let corners = [blo, DVec2::new(bhi.x, blo.y), bhi, DVec2::new(blo.x, bhi.y)];
            let touching = corners
                .iter()
                .all(|c| point_segment_distance(*c, p, q) <= r);
            if touching && ia.deep_inside(j, blo, bhi, r) {
                out.push_cell(i, j);
            }
        }
    }
    out.build()
}

/// Candidate approach (pickup) or departure (putdown) points: cells every point of which has
/// its circumscribed finger circle (radius `circumscribed_radius`, metres) clear of both faces
/// (rings, as in [`grasp_candidates`]) and of the finger obstacles of that phase (`finger_obstacles`: cells the solids in
/// the fingers' slabs touch; a cell is kept only when every point of it is farther than the
/// radius from every point of every obstacle cell).
pub fn approach_candidates(
    frame: &Frame,
    face_a: &[Vec<DVec2>],
    face_b: &[Vec<DVec2>],
    finger_obstacles: &Region,
    circumscribed_radius: f64,
) -> Region {
    let (w, h) = (frame.width, frame.height);
    let r = circumscribed_radius;
    // Cells near the faces: tested exactly; every other cell is clear of them.
    let (lo, hi) = bbox(&[face_a, face_b]);
    let mut near_faces = RegionBuilder::new(w, h);
    if lo.x <= hi.x {
        let grow = DVec2::splat(r + frame.cell);
        let (i0, i1, j0, j1) = cells_over(frame, lo - grow, hi + grow);
        let faces = [
            FaceIndex::new(face_a, frame, r),
            FaceIndex::new(face_b, frame, r),
        ];
        for j in j0..j1 {
            for i in i0..i1 {
                let (blo, bhi) = cell_box(frame, i, j);
                let clear = faces
                    .iter()
                    .all(|f| f.is_empty() || f.far_outside(j, blo, bhi, r));
                if !clear {
                    near_faces.push_cell(i, j);
                }
            }
        }
    }
    // Cells of the finger obstacles dilated by the offsets whose squares come within `r`.
    let reach = (r / frame.cell).ceil() as i32 + 1;
    let mut offsets = Vec::new();
    for dj in -reach..=reach {
        for di in -reach..=reach {
            let gap = |d: i32| f64::from((d.abs() - 1).max(0)) * frame.cell;
            if gap(di).hypot(gap(dj)) <= r {
                offsets.push((di, dj));
            }
        }
    }
    let mut slice = CspaceSlice::new(w, h);
    slice.add_obstacle(finger_obstacles, &Shape::from_offsets(&offsets));
    let blocked = slice.finish().union(&near_faces.build());
    blocked.complement()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Vec<DVec2>> {
        vec![vec![
            DVec2::new(x0, y0),
            DVec2::new(x1, y0),
            DVec2::new(x1, y1),
            DVec2::new(x0, y1),
        ]]
    }

    /// Dense reference: sample the cell at a 9 × 9 lattice (corners included) and test the
    /// circle condition at every sample exactly (point-to-polygon distances).
    fn sampled(frame: &Frame, i: i64, j: i64, test: impl Fn(DVec2) -> bool) -> bool {
        let (lo, hi) = cell_box(frame, i, j);
        (0..=8).all(|a| {
            (0..=8).all(|b| {
                let p = lo + (hi - lo) * DVec2::new(f64::from(a), f64::from(b)) / 8.0;
                test(p)
            })
        })
    }

    fn ring_distance(rings: &[Vec<DVec2>], p: DVec2) -> f64 {
        rings
            .iter()
            .flat_map(|ring| {
                (0..ring.len())
                    .map(move |k| point_segment_distance(p, ring[k], ring[(k + 1) % ring.len()]))
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn grasp_candidates_hold_for_every_point_of_the_cell() {
        let frame = Frame::new([-0.02, -0.02], 0.002, 20, 20).unwrap();
        let a = square(-0.011, -0.0093, 0.0127, 0.0104);
        let b = square(-0.007, -0.013, 0.015, 0.0091);
        let r = 0.0031;
        let g = grasp_candidates(&frame, &a, &b, r);
        assert!(g.area() > 10);
        let deep = |p: DVec2| {
            [&a, &b]
                .iter()
                .all(|f| point_in_ring(f, p) && ring_distance(f, p) >= r - 1e-12)
        };
        for j in 0..20 {
            for i in 0..20 {
                if g.contains(i, j) {
                    assert!(sampled(&frame, i, j, deep), "cell {i},{j} claimed");
                } else {
                    // Not claimed: some point of the cell fails (the test is exact).
                    let (lo, hi) = cell_box(&frame, i, j);
                    let all = box_deep_inside(&a, lo, hi, r) && box_deep_inside(&b, lo, hi, r);
                    assert!(!all);
                }
            }
        }
    }

    #[test]
    fn approach_candidates_clear_faces_and_obstacles_for_every_point() {
        let frame = Frame::new([-0.04, -0.04], 0.002, 40, 40).unwrap();
        let a = square(-0.01, -0.01, 0.01, 0.01);
        let b = square(-0.012, -0.008, 0.009, 0.011);
        let obstacle = Region::rect(40, 40, 33, 5, 35, 9);
        let r = 0.0052;
        let c = approach_candidates(&frame, &a, &b, &obstacle, r);
        let clear = |p: DVec2| {
            let faces = [&a, &b]
                .iter()
                .all(|f| !point_in_ring(f, p) && ring_distance(f, p) > r);
            let obstacles = obstacle.runs().all(|(j, i0, i1)| {
                (i0..i1).all(|i| {
                    let (lo, hi) = cell_box(&frame, i64::from(i), i64::from(j));
                    point_box_distance(p, lo, hi) > r
                })
            });
            faces && obstacles
        };
        let mut kept = 0;
        for j in 0..40 {
            for i in 0..40 {
                if c.contains(i, j) {
                    kept += 1;
                    assert!(sampled(&frame, i, j, clear), "cell {i},{j} claimed");
                }
            }
        }
        assert!(kept > 800, "{kept}");
        // Next to the faces (2 mm beyond the radius at the cell's far side) cells are kept.
        assert!(c.contains(0, 0));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// The row-bucketed face tests equal the tests over every edge, cell by cell, on
        /// random star-shaped faces (with a hole half the time), radii and frames.
        #[test]
        fn face_index_matches_all_edges(
            radii in proptest::collection::vec(0.2f64..1.0, 3..40),
            hole in proptest::bool::ANY,
            r in 0.0f64..0.4,
            cell in 0.03f64..0.3,
            ox in -1.5f64..-1.0,
        ) {
            let n = radii.len();
            let ring: Vec<DVec2> = radii
                .iter()
                .enumerate()
                .map(|(k, rad)| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    DVec2::new(a.cos(), a.sin()) * *rad
                })
                .collect();
            let mut rings = vec![ring];
            if hole {
                rings.push(vec![
                    DVec2::new(-0.1, -0.1),
                    DVec2::new(-0.1, 0.1),
                    DVec2::new(0.1, 0.1),
                    DVec2::new(0.1, -0.1),
                ]);
            }
            let cells = (3.0 / cell).ceil() as u32;
            let frame = Frame::new([ox, -1.4], cell, cells, cells).unwrap();
            let index = FaceIndex::new(&rings, &frame, r);
            for j in 0..i64::from(cells) {
                for i in 0..i64::from(cells) {
                    let (lo, hi) = cell_box(&frame, i, j);
                    proptest::prop_assert_eq!(
                        index.deep_inside(j, lo, hi, r),
                        box_deep_inside(&rings, lo, hi, r)
                    );
                    proptest::prop_assert_eq!(
                        index.far_outside(j, lo, hi, r),
                        box_far_outside(&rings, lo, hi, r)
                    );
                }
            }
        }
    }

    #[test]
    fn segment_box_distance_matches_sampling() {
        let (lo, hi) = (DVec2::new(0.0, 0.0), DVec2::new(1.0, 1.0));
        let mut state = 3u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 1.5
        };
        for _ in 0..500 {
            let (a, b) = (DVec2::new(rnd(), rnd()), DVec2::new(rnd(), rnd()));
            let d = segment_box_distance(a, b, lo, hi);
            // Dense reference: many points along the segment.
            let reference = (0..=2000)
                .map(|k| point_box_distance(a + (b - a) * (f64::from(k) / 2000.0), lo, hi))
                .fold(f64::INFINITY, f64::min);
            assert!(d <= reference + 1e-12, "{a} {b}: {d} > {reference}");
            assert!(reference - d < 2e-3 * (b - a).length() + 1e-12, "{a} {b}");
        }
    }
}
