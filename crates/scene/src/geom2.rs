//! Small planar geometry helpers: polygon area, ear-clipping triangulation, convex clipping.

use glam::DVec2;

/// Twice the signed area of triangle `a b c` (positive when counter-clockwise).
pub(crate) fn cross3(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Signed area of a polygon (positive when counter-clockwise).
pub(crate) fn signed_area(poly: &[DVec2]) -> f64 {
    let n = poly.len();
    let mut s = 0.0;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        s += a.perp_dot(b);
    }
    0.5 * s
}

/// Whether `p` lies inside or on triangle `a b c` (counter-clockwise), with tolerance `eps`
/// on twice the signed areas.
fn in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2, eps: f64) -> bool {
    cross3(a, b, p) >= -eps && cross3(b, c, p) >= -eps && cross3(c, a, p) >= -eps
}

/// Ear-clipping triangulation of a simple counter-clockwise polygon; returns index triples into
/// `poly`, each counter-clockwise. Real ears are clipped first (so straight angles do not leave
/// T-junctions); a flat vertex is dropped without a triangle only when no ear is left.
/// Returns `None` when no ear can be found (self-intersecting or wrongly oriented polygon).
pub(crate) fn triangulate(poly: &[DVec2]) -> Option<Vec<[usize; 3]>> {
    let n = poly.len();
    if n < 3 {
        return None;
    }
    let scale = poly
        .iter()
        .fold(0.0_f64, |m, p| m.max(p.x.abs()).max(p.y.abs()))
        .max(f64::MIN_POSITIVE);
    // Tolerance on twice a triangle's area, relative to the polygon's size.
    let eps = 1e-12 * scale * scale;
    let mut idx: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n - 2);
    while idx.len() > 3 {
        let m = idx.len();
        let mut clipped = false;
        for k in 0..m {
            let ia = idx[(k + m - 1) % m];
            let ib = idx[k];
            let ic = idx[(k + 1) % m];
            let (a, b, c) = (poly[ia], poly[ib], poly[ic]);
            if cross3(a, b, c) <= eps {
                continue; // reflex or flat
            }
            // Inclusive test: a vertex on the ear's edge blocks it (no T-junctions).
            let blocked = idx.iter().any(|&j| {
                j != ia
                    && j != ib
                    && j != ic
                    && poly[j] != a
                    && poly[j] != b
                    && poly[j] != c
                    && in_triangle(poly[j], a, b, c, eps)
            });
            if !blocked {
                out.push([ia, ib, ic]);
                idx.remove(k);
                clipped = true;
                break;
            }
        }
        if clipped {
            continue;
        }
        // Last resort: drop a flat vertex (no triangle emitted).
        let flat = (0..m).find(|&k| {
            let a = poly[idx[(k + m - 1) % m]];
            let b = poly[idx[k]];
            let c = poly[idx[(k + 1) % m]];
            cross3(a, b, c).abs() <= eps && (b - a).dot(c - b) >= 0.0
        });
        match flat {
            Some(k) => {
                idx.remove(k);
            }
            None => return None,
        }
    }
    if idx.len() == 3 {
        let (a, b, c) = (poly[idx[0]], poly[idx[1]], poly[idx[2]]);
        let twice = cross3(a, b, c);
        if twice > eps {
            out.push([idx[0], idx[1], idx[2]]);
        } else if twice < -eps {
            return None;
        }
    }
    Some(out)
}

/// Clips the convex counter-clockwise polygon `subject` by the convex counter-clockwise polygon
/// `clip` (Sutherland–Hodgman). The result is convex and counter-clockwise (possibly empty).
pub(crate) fn clip_convex(subject: &[DVec2], clip: &[DVec2]) -> Vec<DVec2> {
    let mut out: Vec<DVec2> = subject.to_vec();
    let m = clip.len();
    for i in 0..m {
        if out.is_empty() {
            break;
        }
        let a = clip[i];
        let b = clip[(i + 1) % m];
        let input = std::mem::take(&mut out);
        let k = input.len();
        for j in 0..k {
            let p = input[j];
            let q = input[(j + 1) % k];
            let dp = cross3(a, b, p);
            let dq = cross3(a, b, q);
            if dp >= 0.0 {
                out.push(p);
            }
            if (dp >= 0.0) != (dq >= 0.0) {
                let t = dp / (dp - dq);
                out.push(p + (q - p) * t);
            }
        }
    }
    out
}

/// Removes consecutive points closer than `tol` (also the last against the first).
pub(crate) fn dedup_ring(mut ring: Vec<DVec2>, tol: f64) -> Vec<DVec2> {
    ring.dedup_by(|a, b| (*a - *b).length() < tol);
    while ring.len() > 1 {
        match (ring.first(), ring.last()) {
            (Some(f), Some(l)) if (*f - *l).length() < tol => {
                ring.pop();
            }
            _ => break,
        }
    }
    ring
}

/// Whether segments `p1 p2` and `q1 q2` intersect (including touching).
pub(crate) fn segments_intersect(p1: DVec2, p2: DVec2, q1: DVec2, q2: DVec2) -> bool {
    let d1 = cross3(q1, q2, p1);
    let d2 = cross3(q1, q2, p2);
    let d3 = cross3(p1, p2, q1);
    let d4 = cross3(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |a: DVec2, b: DVec2, p: DVec2, d: f64| {
        d == 0.0
            && p.x >= a.x.min(b.x)
            && p.x <= a.x.max(b.x)
            && p.y >= a.y.min(b.y)
            && p.y <= a.y.max(b.y)
    };
    on(q1, q2, p1, d1) || on(q1, q2, p2, d2) || on(p1, p2, q1, d3) || on(p1, p2, q2, d4)
}

/// Whether a closed polygon is simple: no two non-adjacent edges touch, no repeated vertex.
pub(crate) fn is_simple(poly: &[DVec2]) -> bool {
    let n = poly.len();
    if n < 3 {
        return false;
    }
    for i in 0..n {
        for j in (i + 1)..n {
            if poly[i] == poly[j] {
                return false;
            }
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                continue;
            }
            if segments_intersect(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]) {
                return false;
            }
        }
    }
    true
}

/// Whether `p` lies inside or on the convex counter-clockwise polygon `poly`.
pub(crate) fn convex_contains(poly: &[DVec2], p: DVec2, eps: f64) -> bool {
    let n = poly.len();
    n >= 3 && (0..n).all(|i| cross3(poly[i], poly[(i + 1) % n], p) >= -eps)
}

/// Distance from `p` to segment `a b`.
pub(crate) fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).length()
}

/// Distance from `p` to the convex polygon `poly` (0 inside).
pub(crate) fn convex_distance(poly: &[DVec2], p: DVec2) -> f64 {
    if convex_contains(poly, p, 0.0) {
        return 0.0;
    }
    let n = poly.len();
    (0..n)
        .map(|i| point_segment_distance(p, poly[i], poly[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn triangulates_t_profile_with_exact_area() {
        let t = [
            v(-0.01, 0.0),
            v(0.01, 0.0),
            v(0.01, 0.04),
            v(0.03, 0.04),
            v(0.03, 0.055),
            v(-0.03, 0.055),
            v(-0.03, 0.04),
            v(-0.01, 0.04),
        ];
        let tris = triangulate(&t).unwrap();
        let area: f64 = tris
            .iter()
            .map(|&[a, b, c]| 0.5 * cross3(t[a], t[b], t[c]))
            .sum();
        assert!((area - signed_area(&t)).abs() < 1e-15);
        assert!(tris.iter().all(|&[a, b, c]| cross3(t[a], t[b], t[c]) > 0.0));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

        /// Random star-shaped polygons: the ear-clipping triangles are counter-clockwise, stay
        /// inside, and their areas add up to the shoelace area.
        #[test]
        fn triangulation_area_matches_shoelace(
            radii in proptest::collection::vec(0.2f64..1.0, 3..24),
        ) {
            let n = radii.len();
            let poly: Vec<DVec2> = radii
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    DVec2::new(r * a.cos(), r * a.sin())
                })
                .collect();
            let tris = triangulate(&poly).unwrap();
            let sum: f64 = tris.iter().map(|&[a, b, c]| 0.5 * cross3(poly[a], poly[b], poly[c])).sum();
            proptest::prop_assert!((sum - signed_area(&poly)).abs() < 1e-12);
            proptest::prop_assert!(tris.iter().all(|&[a, b, c]| cross3(poly[a], poly[b], poly[c]) > 0.0));
        }
    }

    #[test]
    fn clip_squares() {
        let a = [v(0.0, 0.0), v(2.0, 0.0), v(2.0, 2.0), v(0.0, 2.0)];
        let b = [v(1.0, 1.0), v(3.0, 1.0), v(3.0, 3.0), v(1.0, 3.0)];
        let c = clip_convex(&a, &b);
        assert!((signed_area(&c) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bow_tie_is_not_simple() {
        let p = [v(0.0, 0.0), v(1.0, 1.0), v(1.0, 0.0), v(0.0, 1.0)];
        assert!(!is_simple(&p));
        let q = [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)];
        assert!(is_simple(&q));
    }
}
