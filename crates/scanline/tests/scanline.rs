//! Integration tests: every run-length operation against its dense-bitmap reference
//! (proptest), plus edge cases (empty, border, full slices, degenerate and non-finite input).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use handey_scanline::dense::{self, Bitmap};
use handey_scanline::{
    Coverage, CspaceSlice, Frame, Polygon, Region, RegionBuilder, ScanlineError, Shape,
    StackSearch, components, cspace_obstacle, dilate_disk, erode_disk, flood_fill, rasterize,
    rasterize_many,
};
use proptest::prelude::*;

/// The benchmark fixtures and baselines (checked in `baselines` below).
#[path = "../benches/common/mod.rs"]
mod common;

fn config() -> ProptestConfig {
    ProptestConfig::with_cases(64)
}

/// A random frame: origin in [-1, 1]², cell 0.05..0.3 m, 1..28 cells per side.
fn frame_strategy() -> impl Strategy<Value = Frame> {
    (-1.0..1.0f64, -1.0..1.0f64, 0.05..0.3f64, 1u32..28, 1u32..28)
        .prop_map(|(x, y, h, w, hh)| Frame::new([x, y], h, w, hh).unwrap())
}

/// A star-shaped (generally non-convex) ring around `c`.
fn star_ring(c: [f64; 2], n: usize, radii: &[f64], angles: &[f64]) -> Vec<[f64; 2]> {
    let mut a: Vec<f64> = angles[..n].to_vec();
    a.sort_by(f64::total_cmp);
    (0..n)
        .map(|k| [c[0] + radii[k] * a[k].cos(), c[1] + radii[k] * a[k].sin()])
        .collect()
}

/// Random polygons around the unit square: an outer star ring, optional hole rings (smaller
/// stars, possibly crossing the outer ring: even-odd handles it), sometimes a second outer
/// ring, a self-intersecting ring, a segment or a point.
fn polygon_strategy() -> impl Strategy<Value = Polygon> {
    let ring = (
        (-1.5..2.5f64, -1.5..2.5f64),
        3usize..10,
        prop::collection::vec(0.05..2.0f64, 10),
        prop::collection::vec(0.0..std::f64::consts::TAU, 10),
    );
    (
        ring.clone(),
        prop::collection::vec(ring, 0..3),
        0u8..6,
        prop::collection::vec(-1.5..2.5f64, 4),
    )
        .prop_map(|((c, n, r, a), extra, kind, free)| {
            let mut rings = vec![star_ring([c.0, c.1], n, &r, &a)];
            for (k, (c2, n2, r2, a2)) in extra.into_iter().enumerate() {
                let scale = if k == 0 { 0.4 } else { 1.0 };
                let r2: Vec<f64> = r2.iter().map(|v| v * scale).collect();
                let centre = if k == 0 { [c.0, c.1] } else { [c2.0, c2.1] };
                rings.push(star_ring(centre, n2, &r2, &a2));
            }
            match kind {
                0 => rings.push(vec![[free[0], free[1]], [free[2], free[3]]]),
                1 => rings.push(vec![[free[0], free[1]]]),
                2 => rings.push(vec![
                    [free[0], free[1]],
                    [free[2], free[3]],
                    [free[0], free[3]],
                    [free[2], free[1]],
                ]),
                _ => {}
            }
            Polygon::new(rings)
        })
}

/// A random region from random runs.
fn region_strategy(w: u32, h: u32) -> impl Strategy<Value = Region> {
    prop::collection::vec((0..h as i64, -3..w as i64 + 3, 0i64..12), 0..60).prop_map(move |runs| {
        let mut b = RegionBuilder::new(w, h);
        for (j, s, len) in runs {
            b.push(j, s, s + len);
        }
        b.build()
    })
}

/// Random moving shapes: rotated rectangles, non-convex star polygons, or scattered offsets.
fn shape_strategy() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (
            0.05..1.2f64,
            0.05..0.6f64,
            -0.5..0.5f64,
            -0.5..0.5f64,
            0.0..std::f64::consts::TAU,
            any::<bool>()
        )
            .prop_map(|(w, h, cx, cy, th, cons)| {
                let p = Polygon::rect([cx - w / 2.0, cy - h / 2.0], [cx + w / 2.0, cy + h / 2.0])
                    .rotated(th);
                let cov = if cons {
                    Coverage::Conservative
                } else {
                    Coverage::CellCentre
                };
                Shape::from_polygon(&p, 0.1, cov).unwrap()
            }),
        (
            3usize..10,
            prop::collection::vec(0.05..0.8f64, 10),
            prop::collection::vec(0.0..std::f64::consts::TAU, 10)
        )
            .prop_map(|(n, r, a)| Shape::from_polygon(
                &Polygon::from_ring(star_ring([0.0, 0.0], n, &r, &a)),
                0.1,
                Coverage::Conservative
            )
            .unwrap()),
        prop::collection::vec((-6i32..6, -6i32..6), 0..20).prop_map(|c| Shape::from_offsets(&c)),
    ]
}

fn sized_pair() -> impl Strategy<Value = (Region, Region)> {
    (1u32..30, 1u32..30).prop_flat_map(|(w, h)| (region_strategy(w, h), region_strategy(w, h)))
}

mod rasterisation {
    //! Polygons (non-convex, holes, several rings, degenerate) against per-cell tests.
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn matches_dense(polys in prop::collection::vec(polygon_strategy(), 1..3), frame in frame_strategy()) {
            for cov in [Coverage::CellCentre, Coverage::Conservative] {
                let fast = rasterize_many(&polys, &frame, cov).unwrap();
                let slow = Bitmap::rasterize(&polys, &frame, cov).unwrap();
                prop_assert_eq!(&Bitmap::from_region(&fast), &slow, "coverage {:?}", cov);
                prop_assert_eq!(fast, slow.to_region());
            }
            let one = rasterize(&polys[0], &frame, Coverage::CellCentre).unwrap();
            prop_assert_eq!(Bitmap::from_region(&one), Bitmap::rasterize(&polys[..1], &frame, Coverage::CellCentre).unwrap());
        }

        #[test]
        fn conservative_contains_centre(poly in polygon_strategy(), frame in frame_strategy()) {
            let c = rasterize(&poly, &frame, Coverage::CellCentre).unwrap();
            let k = rasterize(&poly, &frame, Coverage::Conservative).unwrap();
            prop_assert!(c.difference(&k).is_empty());
        }

        #[test]
        fn shape_from_polygon_matches_dense(poly in polygon_strategy()) {
            // Reference cell (R, R) of a frame whose cell (R, R) is centred on the origin.
            let (h, r) = (0.25, 20i64);
            let poly = poly.translated([-0.5, -0.5]);
            let frame = Frame::new([-(r as f64 + 0.5) * h, -(r as f64 + 0.5) * h], h, 2 * r as u32 + 1, 2 * r as u32 + 1).unwrap();
            for cov in [Coverage::CellCentre, Coverage::Conservative] {
                let s = Shape::from_polygon(&poly, h, cov).unwrap();
                let placed = s.to_region(frame.width, frame.height, (r, r));
                let slow = Bitmap::rasterize(std::slice::from_ref(&poly), &frame, cov).unwrap();
                prop_assert_eq!(Bitmap::from_region(&placed), slow, "coverage {:?}", cov);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Convex polygons (the per-row hull path of conservative coverage): random triangles
        /// (also degenerate), rotated rectangles, regular polygons, against the per-cell test.
        #[test]
        fn convex_conservative_matches_dense(
            kind in 0usize..3,
            pts in prop::collection::vec((-1.5..1.5f64, -1.5..1.5f64), 3),
            (cx, cy, r, n, th) in (-1.0..1.0f64, -1.0..1.0f64, 0.0..1.2f64, 1usize..9, 0.0..std::f64::consts::TAU),
            frame in frame_strategy(),
        ) {
            let poly = match kind {
                0 => Polygon::from_ring(pts.iter().map(|&(x, y)| [x, y]).collect()),
                1 => Polygon::rect([cx - r, cy - r / 3.0], [cx + r, cy + r / 3.0]).rotated(th),
                _ => Polygon::from_ring(
                    (0..n)
                        .map(|k| {
                            let a = th + std::f64::consts::TAU * k as f64 / n as f64;
                            [cx + r * a.cos(), cy + r * a.sin()]
                        })
                        .collect(),
                ),
            };
            let fast = rasterize(&poly, &frame, Coverage::Conservative).unwrap();
            let slow = Bitmap::rasterize(std::slice::from_ref(&poly), &frame, Coverage::Conservative).unwrap();
            prop_assert_eq!(Bitmap::from_region(&fast), slow);
        }
    }

    /// Rings with vertices on grid lines (multiples of the cell size from the origin) or on the
    /// quarter-cell lattice, and edges through grid corners (`corner ± s·(a, b)·h/4`, slopes
    /// like 7/3 whose rounded value misses the corner), on a dyadic grid: every coordinate,
    /// product and grid line is then an exact float, so the closed-square rule is decided
    /// exactly by both the rasteriser and the reference.
    fn grid_line_case() -> impl Strategy<Value = (Polygon, Frame)> {
        let vertex = ((-6i32..26, 0i32..4), (-6i32..26, 0i32..4));
        let ring = (
            0usize..3,
            prop::collection::vec(vertex, 1..8),
            (
                (0i32..20, 0i32..20),
                (-7i32..8, -7i32..8),
                (1i32..24, 1i32..24),
            ),
        );
        (
            0usize..4,
            (-8i32..8, -8i32..8),
            (1u32..20, 1u32..20),
            prop::collection::vec(ring, 1..3),
        )
            .prop_map(|(hk, (ox, oy), (w, hh), rings)| {
                let h = [1.0, 0.5, 0.25, 2.0][hk];
                let origin = [f64::from(ox) * h / 4.0, f64::from(oy) * h / 4.0];
                let frame = Frame::new(origin, h, w, hh).unwrap();
                // A grid line plus `quarter` quarter cells.
                let at = |o: f64, (k, quarter): (i32, i32)| {
                    o + f64::from(k) * h + f64::from(quarter) * h / 4.0
                };
                let rings = rings
                    .into_iter()
                    .map(|(kind, vs, ((ci, cj), (a, b), (s, t)))| {
                        let mut ring: Vec<[f64; 2]> = vs
                            .into_iter()
                            .map(|(x, y)| [at(origin[0], x), at(origin[1], y)])
                            .collect();
                        if kind > 0 {
                            let c = [at(origin[0], (ci, 0)), at(origin[1], (cj, 0))];
                            let (a, b) = if (a, b) == (0, 0) { (7, 3) } else { (a, b) };
                            let d = [f64::from(a) * h / 4.0, f64::from(b) * h / 4.0];
                            let p = [c[0] - f64::from(s) * d[0], c[1] - f64::from(s) * d[1]];
                            let q = [c[0] + f64::from(t) * d[0], c[1] + f64::from(t) * d[1]];
                            // kind 1: the segment alone; kind 2: a triangle with that edge.
                            ring.truncate(kind - 1);
                            ring.splice(0..0, [p, q]);
                        }
                        ring
                    })
                    .collect();
                (Polygon::new(rings), frame)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Vertices and edges on grid lines: edges through cell corners, along cell sides,
        /// vertices on corners. Both the general path (several rings, non-convex) and the convex
        /// path (first ring alone) must equal the closed-square reference exactly.
        #[test]
        fn grid_line_ties_match_dense((poly, frame) in grid_line_case()) {
            let first = Polygon::from_ring(poly.rings[0].clone());
            for p in [&poly, &first] {
                let fast = rasterize(p, &frame, Coverage::Conservative).unwrap();
                let slow = Bitmap::rasterize(std::slice::from_ref(p), &frame, Coverage::Conservative).unwrap();
                prop_assert_eq!(Bitmap::from_region(&fast), slow, "{:?} on {:?}", p, frame);
                let centre = rasterize(p, &frame, Coverage::CellCentre).unwrap();
                let slow = Bitmap::rasterize(std::slice::from_ref(p), &frame, Coverage::CellCentre).unwrap();
                prop_assert_eq!(Bitmap::from_region(&centre), slow);
            }
        }
    }

    /// Regression (found by the `rasterize` fuzz target): the edge (2.625, 7.0625)–(-3.9375,
    /// 1.125) passes exactly through the corner (0, 4.6875) of a 0.25 m grid at origin (-0.75,
    /// 1.9375), i.e. the corner between cells i = 2, 3 and j = 10, 11. The closed squares of
    /// (3, 10) and (2, 11) touch the edge only at that corner; conservative coverage keeps
    /// them (the rounded slope used to put the crossing a hair off the corner and drop one).
    #[test]
    fn edge_through_a_cell_corner_keeps_both_touching_cells() {
        let frame = Frame::new([-0.75, 1.9375], 0.25, 24, 24).unwrap();
        let (a, b) = ([2.625, 7.0625], [-3.9375, 1.125]);
        for poly in [
            Polygon::from_ring(vec![a, b]),
            Polygon::from_ring(vec![a, b, [2.625, 1.125]]),
            Polygon::from_ring(vec![a, [-3.9375, 7.0625], b]),
        ] {
            let r = rasterize(&poly, &frame, Coverage::Conservative).unwrap();
            for (i, j) in [(2, 10), (3, 10), (2, 11), (3, 11)] {
                assert!(r.contains(i, j), "cell ({i}, {j}) of {poly:?}");
            }
            let slow =
                Bitmap::rasterize(std::slice::from_ref(&poly), &frame, Coverage::Conservative)
                    .unwrap();
            assert_eq!(Bitmap::from_region(&r), slow, "{poly:?}");
        }
    }

    #[test]
    fn non_finite_coordinates_are_clear_errors() {
        let frame = Frame::new([0.0, 0.0], 0.1, 10, 10).unwrap();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let p = Polygon::new(vec![
                vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
                vec![[0.2, 0.2], [bad, 0.3], [0.3, 0.3]],
            ]);
            for cov in [Coverage::CellCentre, Coverage::Conservative] {
                let e = rasterize(&p, &frame, cov).unwrap_err();
                assert!(
                    matches!(
                        e,
                        ScanlineError::NonFiniteVertex {
                            ring: 1,
                            vertex: 1,
                            ..
                        }
                    ),
                    "{e}"
                );
                assert!(e.to_string().contains("not finite"));
            }
            assert!(Shape::from_polygon(&p, 0.1, Coverage::CellCentre).is_err());
            assert!(Shape::swept(&p, 0.0, 1.0, 0.1).is_err());
            assert!(Bitmap::rasterize(&[p], &frame, Coverage::CellCentre).is_err());
        }
    }

    #[test]
    fn zero_area_polygons() {
        let frame = Frame::new([0.0, 0.0], 1.0, 6, 6).unwrap();
        // A vertical face projects to a segment: no centres, but the touched cells.
        let seg = Polygon::from_ring(vec![[1.5, 0.5], [1.5, 3.5]]);
        assert!(
            rasterize(&seg, &frame, Coverage::CellCentre)
                .unwrap()
                .is_empty()
        );
        assert_eq!(
            rasterize(&seg, &frame, Coverage::Conservative).unwrap(),
            Region::rect(6, 6, 1, 0, 2, 4)
        );
        // A segment lying on a grid line takes both sides.
        let on_line = Polygon::from_ring(vec![[2.0, 0.5], [2.0, 1.5]]);
        assert_eq!(
            rasterize(&on_line, &frame, Coverage::Conservative).unwrap(),
            Region::rect(6, 6, 1, 0, 3, 2)
        );
        // Repeated vertices and a bow-tie do not panic.
        let tie = Polygon::from_ring(vec![
            [0.0, 0.0],
            [4.0, 4.0],
            [4.0, 4.0],
            [4.0, 0.0],
            [0.0, 4.0],
        ]);
        let r = rasterize(&tie, &frame, Coverage::CellCentre).unwrap();
        assert_eq!(
            Bitmap::from_region(&r),
            Bitmap::rasterize(&[tie], &frame, Coverage::CellCentre).unwrap()
        );
    }

    #[test]
    fn touching_the_border() {
        let frame = Frame::new([0.0, 0.0], 1.0, 5, 5).unwrap();
        let p = Polygon::rect([-3.0, 2.0], [9.0, 3.0]);
        let r = rasterize(&p, &frame, Coverage::CellCentre).unwrap();
        assert_eq!(r, Region::rect(5, 5, 0, 2, 5, 3));
        let k = rasterize(&p, &frame, Coverage::Conservative).unwrap();
        assert_eq!(k, Region::rect(5, 5, 0, 1, 5, 4));
    }
}

mod booleans {
    //! Union, intersection, difference, complement, translation, area, membership, equality.
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn match_dense((a, b) in sized_pair(), di in -8i64..8, dj in -8i64..8) {
            let (da, db) = (Bitmap::from_region(&a), Bitmap::from_region(&b));
            prop_assert_eq!(Bitmap::from_region(&a.union(&b)), da.union(&db));
            prop_assert_eq!(Bitmap::from_region(&a.intersection(&b)), da.intersection(&db));
            prop_assert_eq!(Bitmap::from_region(&a.difference(&b)), da.difference(&db));
            prop_assert_eq!(Bitmap::from_region(&a.complement()), da.complement());
            prop_assert_eq!(Bitmap::from_region(&a.translate(di, dj)), da.translate(di, dj));
            prop_assert_eq!(a.area(), da.area());
            prop_assert_eq!(a.is_empty(), da.area() == 0);
            prop_assert_eq!(a.is_full(), da.area() == u64::from(a.width()) * u64::from(a.height()));
            prop_assert_eq!(a == b, da == db);
            prop_assert_eq!(&da.to_region(), &a);
            let mut u = a.clone();
            u.union_with(&b);
            prop_assert_eq!(&u, &a.union(&b));
            let mut d = a.clone();
            d.subtract(&b);
            prop_assert_eq!(&d, &a.difference(&b));
            let cells: u64 = a.runs().map(|(_, s, e)| (e - s) as u64).sum();
            prop_assert_eq!(cells, a.area());
            for (i, j) in a.cells() {
                prop_assert!(da.get(i64::from(i), i64::from(j)));
            }
            for j in -1..=a.height() as i64 {
                for i in -1..=a.width() as i64 {
                    prop_assert_eq!(a.contains(i, j), da.get(i, j));
                }
            }
        }
    }

    #[test]
    fn empty_regions() {
        let e = Region::empty(7, 3);
        let f = Region::full(7, 3);
        assert_eq!(e.union(&e), e);
        assert_eq!(e.complement(), f);
        assert_eq!(f.difference(&f), e);
        assert_eq!(e.translate(3, 1), e);
        assert_eq!(e.runs().count(), 0);
        assert!(cspace_obstacle(&e, &Shape::disk(2.0)).0.is_empty());
        assert!(dilate_disk(&e, 3.0).is_empty());
        assert_eq!(components(&e).count(), 0);
        assert!(flood_fill(&e, &f).is_empty());
    }
}

mod cspace {
    //! The C-space obstacle from run pairs against the quadruple loop.
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn matches_dense((o, _) in sized_pair(), s in shape_strategy()) {
            let (fast, stats) = cspace_obstacle(&o, &s);
            let slow = Bitmap::from_region(&o).cspace(&s);
            prop_assert_eq!(Bitmap::from_region(&fast), slow);
            prop_assert_eq!(stats.output_runs, fast.run_count() as u64);
        }

        #[test]
        fn slice_accumulates((o1, o2) in sized_pair(), s1 in shape_strategy(), s2 in shape_strategy()) {
            let mut slice = CspaceSlice::new(o1.width(), o1.height());
            slice.add_obstacle(&o1, &s1);
            slice.add_obstacle(&o2, &s2);
            let full = slice.is_full();
            let got = slice.finish();
            let want = Bitmap::from_region(&o1).cspace(&s1).union(&Bitmap::from_region(&o2).cspace(&s2));
            prop_assert_eq!(Bitmap::from_region(&got), want);
            prop_assert_eq!(full, got.is_full());
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Chained merge on long, slanted, branching chains (rasterised polygons on both sides,
        /// cell-centre rows touching only diagonally), against the dense loop and the per-pair
        /// merge; obstacle and slice sizes may differ.
        #[test]
        fn chains_match_dense_and_per_pair(
            polys in prop::collection::vec(polygon_strategy(), 1..4),
            frame in frame_strategy(),
            noise in region_strategy(28, 28),
            s in shape_strategy(),
            extra in prop::collection::vec((-6i32..6, -6i32..6), 0..6),
            (sw, sh) in (1u32..30, 1u32..30),
        ) {
            // Random runs add diagonal contacts and branches to the rasterised chains.
            let o = rasterize_many(&polys, &frame, Coverage::CellCentre).unwrap();
            let o = o.union(&noise.resized(o.width(), o.height()));
            // Scattered extra cells give one-row chains and diagonal contacts in the shape.
            let mut cells: Vec<(i32, i32)> = s.cells().collect();
            cells.extend(extra);
            let s = Shape::from_offsets(&cells);
            let (fast, stats) = cspace_obstacle(&o, &s);
            prop_assert_eq!(Bitmap::from_region(&fast), Bitmap::from_region(&o).cspace(&s));
            prop_assert_eq!(&fast, &handey_scanline::cspace_obstacle_per_pair(&o, &s).0);
            prop_assert!(stats.intervals <= stats.run_pairs);
            // A slice of another size reads the obstacle at its own indices.
            let mut slice = CspaceSlice::new(sw, sh);
            slice.add_obstacle(&o, &s);
            let got = slice.finish();
            // Dense on a grid holding both (padding is free), cropped to the slice.
            let (bw, bh) = (o.width().max(sw), o.height().max(sh));
            let want = Bitmap::from_region(&o.resized(bw, bh)).cspace(&s).to_region().resized(sw, sh);
            prop_assert_eq!(got, want);
        }
    }

    /// A tall ragged shape: 16..48 rows of one or two runs with random ends (long chains).
    pub(super) fn tall_shape_strategy() -> impl Strategy<Value = Shape> {
        (
            -20i32..0,
            prop::collection::vec((-3i32..4, 1i32..9, 0i32..3), 16..48),
        )
            .prop_map(|(y0, rows)| {
                let mut cells = Vec::new();
                let mut x = 0;
                for (k, (dx, len, gap)) in rows.into_iter().enumerate() {
                    x += dx;
                    let y = y0 + k as i32;
                    cells.extend((x..x + len).map(|c| (c, y)));
                    if gap > 0 {
                        cells.extend((x + len + gap..x + 2 * len + gap).map(|c| (c, y)));
                    }
                }
                Shape::from_offsets(&cells)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// Tall grids and tall shapes: chains long enough for every block lane and for the
        /// long-chain loop, against the dense loop.
        #[test]
        fn long_chains_match_dense(
            o in (1u32..40, 20u32..90).prop_flat_map(|(w, h)| {
                prop::collection::vec((0..h as i64, -3..w as i64 + 3, 0i64..14, 1i64..40, -2i64..3), 1..8)
                    .prop_map(move |bands| {
                        // Slanted bands of ragged runs over many rows.
                        let mut b = RegionBuilder::new(w, h);
                        for (j0, x0, len, rows, slope) in bands {
                            for r in 0..rows {
                                let x = x0 + r * slope / 2;
                                b.push(j0 + r, x, x + len + (r * 7) % 5);
                            }
                        }
                        b.build()
                    })
            }),
            s in tall_shape_strategy(),
        ) {
            let (fast, _) = cspace_obstacle(&o, &s);
            prop_assert_eq!(Bitmap::from_region(&fast), Bitmap::from_region(&o).cspace(&s));
        }
    }

    #[test]
    fn shape_larger_than_frame() {
        let o = Region::rect(6, 6, 5, 5, 6, 6);
        let bar = Shape::from_polygon(
            &Polygon::rect([-5.0, -0.05], [5.0, 0.05]),
            0.1,
            Coverage::CellCentre,
        )
        .unwrap();
        let (c, _) = cspace_obstacle(&o, &bar);
        assert_eq!(c, Region::rect(6, 6, 0, 5, 6, 6));
        assert_eq!(
            Bitmap::from_region(&c),
            Bitmap::from_region(&o).cspace(&bar)
        );
    }

    #[test]
    fn full_slice_is_reported_at_once() {
        let o = Region::rect(8, 8, 0, 0, 8, 1).union(&Region::rect(8, 8, 0, 7, 8, 8));
        let tall = Shape::from_offsets(&(-8..=8).map(|y| (0, y)).collect::<Vec<_>>());
        let mut s = CspaceSlice::new(8, 8);
        s.add_obstacle(&o, &tall);
        assert!(s.is_full());
        let before = s.stats().run_pairs;
        s.add_obstacle(&o, &tall);
        assert_eq!(s.stats().run_pairs, before);
        assert_eq!(s.stats().adds_skipped_full, 1);
        // Rows already full are skipped in a later addition.
        let mut s = CspaceSlice::new(8, 8);
        s.add_obstacle(&Region::rect(8, 8, 0, 2, 8, 3), &Shape::disk(0.0));
        s.add_obstacle(&o, &Shape::from_offsets(&[(0, -2), (0, 5)]));
        // Output row 2 is already full: skipped.
        assert_eq!(s.stats().rows_skipped_full, 1);
        let (r, stats) = s.finish_with_stats();
        assert_eq!(stats.output_runs, r.run_count() as u64);
    }
}

mod baselines {
    //! The benchmark baselines (pair-packed FFT in f64 and f32, word-parallel bitmap, the plain
    //! FFT) against the dense loop: they compute the same C-space slice.
    use super::*;

    fn check_all(o: &Region, shapes: &[&Shape]) -> Result<(), TestCaseError> {
        let dense = Bitmap::from_region(o);
        let want: Vec<Bitmap> = shapes.iter().map(|s| dense.cspace(s)).collect();
        let reach = shapes.iter().map(|s| common::reach(s)).max().unwrap_or(0);
        let max_run = shapes.iter().map(|s| common::max_run(s)).max().unwrap_or(0);
        let mut p64 = common::PairFft::<f64>::new(o, reach);
        let mut p32 = common::PairFft::<f32>::new(o, reach);
        let bm = common::WordBitmap::new(o, reach, max_run);
        let mut bits = Vec::new();
        for (k, s) in shapes.iter().enumerate() {
            // Paired with the next shape (itself when alone).
            let (i, s2) = ((k + 1) % shapes.len(), shapes[(k + 1) % shapes.len()]);
            for (a, b) in [p64.pair(s, s2), p32.pair(s, s2)] {
                prop_assert_eq!(Bitmap::from_region(&a), want[k].clone());
                prop_assert_eq!(Bitmap::from_region(&b), want[i].clone());
            }
            bm.slice_into(s, &mut bits);
            prop_assert_eq!(bits.len(), bm.words() * o.height() as usize);
            prop_assert_eq!(Bitmap::from_region(&bm.to_region(&bits)), want[k].clone());
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        #[test]
        fn baselines_match_dense(
            (o, _) in sized_pair(),
            s1 in shape_strategy(),
            s2 in shape_strategy(),
            tall in cspace::tall_shape_strategy(),
        ) {
            check_all(&o, &[&s1, &s2, &tall])?;
        }
    }

    /// The benchmark scene at 256² (f32 rounding at a realistic transform size, runs longer
    /// than a word, every bitmap level).
    #[test]
    fn baselines_match_dense_on_the_bench_scene() {
        let s = common::scene(256);
        let shapes: Vec<&Shape> = s.shapes.iter().map(|x| &x.1).collect();
        assert!(shapes.iter().any(|sh| common::max_run(sh) > 16));
        check_all(&s.obstacles, &shapes).unwrap();
        for sh in &shapes {
            // The run-length slice agrees too (it is checked against the dense loop above).
            let mut fft = common::FftBaseline::new(&s.obstacles, common::reach(sh));
            assert_eq!(fft.slice(sh), cspace_obstacle(&s.obstacles, sh).0);
        }
    }
}

mod swept {
    //! The swept θ-range shape contains every rasterisation at densely sampled θ.
    use super::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        #[test]
        fn contains_samples(
            w in 0.05..0.8f64, h in 0.02..0.3f64, cx in -0.6..0.6f64, cy in -0.6..0.6f64,
            star in prop::option::of((3usize..9, prop::collection::vec(0.05..0.6f64, 9), prop::collection::vec(0.0..std::f64::consts::TAU, 9))),
            t0 in -3.0..3.0f64, dt in 0.0..0.6f64,
        ) {
            let poly = match star {
                Some((n, r, a)) => Polygon::from_ring(star_ring([cx, cy], n, &r, &a)),
                None => Polygon::rect([cx - w / 2.0, cy - h / 2.0], [cx + w / 2.0, cy + h / 2.0]),
            };
            let cell = 0.05;
            let swept = Shape::swept(&poly, t0, t0 + dt, cell).unwrap();
            for k in 0..=40 {
                let th = t0 + dt * f64::from(k) / 40.0;
                let at = Shape::from_polygon(&poly.rotated(th), cell, Coverage::Conservative).unwrap();
                prop_assert!(swept.contains_shape(&at), "theta {}", th);
            }
        }
    }
}

mod morphology {
    //! Disk dilation and erosion against brute force.
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn matches_dense((a, _) in sized_pair(), r in -0.5..4.5f64) {
            let d = Bitmap::from_region(&a);
            prop_assert_eq!(Bitmap::from_region(&dilate_disk(&a, r)), d.dilate_disk(r));
            prop_assert_eq!(Bitmap::from_region(&erode_disk(&a, r)), d.erode_disk(r));
            let s = Shape::disk(r);
            let mut cells: Vec<(i64, i64)> = s.cells().map(|(x, y)| (i64::from(x), i64::from(y))).collect();
            cells.sort_by_key(|c| (c.1, c.0));
            prop_assert_eq!(cells, dense::disk_offsets(r));
        }
    }
}

mod connectivity {
    //! Components, flood fill and the lazy (x, y, θ) stack search against BFS on cells.
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn components_and_flood((a, seeds) in sized_pair()) {
            let d = Bitmap::from_region(&a);
            let l = components(&a);
            prop_assert_eq!(l.count(), d.component_count());
            prop_assert_eq!(l.sizes().iter().sum::<u64>(), a.area());
            let mut union = Region::empty(a.width(), a.height());
            for k in 0..l.count() {
                let c = l.component(k);
                prop_assert_eq!(components(&c).count(), 1);
                prop_assert!(union.intersection(&c).is_empty());
                union.union_with(&c);
            }
            prop_assert_eq!(&union, &a);
            let f = flood_fill(&a, &seeds);
            prop_assert_eq!(Bitmap::from_region(&f), d.flood_fill(&Bitmap::from_region(&seeds)));
        }

        #[test]
        fn stack_search_matches_dense(
            (w, h) in (1u32..14, 1u32..14),
            n in 1usize..6,
            wrap in any::<bool>(),
            seed in any::<u64>(),
            goal_pick in any::<u32>(),
        ) {
            // Deterministic pseudo-random slices from `seed`.
            let mut x = seed | 1;
            let mut rnd = move || { x ^= x << 13; x ^= x >> 7; x ^= x << 17; x };
            let slices: Vec<Region> = (0..n).map(|_| {
                let mut b = RegionBuilder::new(w, h);
                for j in 0..h as i64 { for i in 0..w as i64 { if rnd() % 100 < 62 { b.push_cell(i, j); } } }
                b.build()
            }).collect();
            let seeds = Region::rect(w, h, 0, 0, 2, 2);
            let mut loaded = vec![0u32; n];
            let mut search = StackSearch::new(n, wrap);
            search.add_seeds(0, &seeds);
            let none = search.run(|k| { loaded[k] += 1; Ok::<_, ()>(slices[k].clone()) }, |_, _, _, _| None).unwrap();
            prop_assert!(none.is_none());
            prop_assert!(loaded.iter().all(|&c| c <= 1));
            let dense_slices: Vec<Bitmap> = slices.iter().map(Bitmap::from_region).collect();
            let dseeds: Vec<(usize, i64, i64)> = seeds.cells().map(|(i, j)| (0, i64::from(i), i64::from(j))).collect();
            let want = dense::stack_reach(&dense_slices, &dseeds, wrap);
            for k in 0..n {
                let got = if search.slice(k).is_some() { Bitmap::from_region(&search.reached(k)) } else { Bitmap::new(w, h) };
                prop_assert_eq!(&got, &want[k], "slice {}", k);
            }
            // Goal search: pick a reached cell; the path must be valid.
            let reached: Vec<(usize, i32, i32)> = (0..n).flat_map(|k| search.reached(k).cells().map(move |(i, j)| (k, i, j)).collect::<Vec<_>>()).collect();
            if reached.is_empty() { return Ok(()); }
            let target = reached[goal_pick as usize % reached.len()];
            let mut s2 = StackSearch::new(n, wrap);
            s2.add_seeds(0, &seeds);
            let hit = s2.run(|k| Ok::<_, ()>(slices[k].clone()), |k, j, s, e| (k == target.0 && j == target.2 && (s..e).contains(&target.1)).then_some(target.1)).unwrap().unwrap();
            prop_assert_eq!((hit.slice, hit.i, hit.j), target);
            let path = s2.path_to(hit.slice, hit.i, hit.j).unwrap();
            prop_assert!(seeds.contains(i64::from(path[0].i), i64::from(path[0].j)) && path[0].slice == 0);
            prop_assert_eq!(*path.last().unwrap(), hit);
            for st in &path {
                prop_assert!(slices[st.slice].contains(i64::from(st.i), i64::from(st.j)));
            }
            for p in path.windows(2) {
                let d = (p[0].i - p[1].i).abs() + (p[0].j - p[1].j).abs();
                let dk = p[0].slice.abs_diff(p[1].slice);
                let neighbours = dk == 1 || (wrap && n > 1 && dk == n - 1);
                prop_assert!((dk == 0 && d == 1) || (neighbours && d == 0), "step {:?}", p);
            }
        }
    }
}
