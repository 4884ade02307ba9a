//! Grasp features: a face of the part against an opposite face, edge or vertex (the paper: "at
//! least one of the features should be an object face"), their grasp frames, and their ranking
//! (conventions in the crate docs, section "Grasp frames").

use glam::{DAffine3, DVec2, DVec3};

use crate::geom2;
use crate::gripper::Gripper;
use crate::polyhedron::Polyhedron;

/// Largest angle (radians) between one face's normal and the reversed normal of the other
/// for the two to count as opposite: 1 mrad (for exactly planar faces; see
/// [`MAX_PARALLEL_TOLERANCE_RAD`] for near-planar ones).
pub const NORMAL_TOLERANCE_RAD: f64 = 1e-3;

/// The angle (radians, about 3°) allowed between the normals of a pair of faces when either is
/// near-planar (its vertices deviate from its fitted plane by more than `1e-6 ×` its extent,
/// as faces of scanned or finely faceted meshes do): a scanned part's opposite sides are rarely
/// parallel to better than a degree or two. The closed fingers still touch the outermost vertex
/// of each face (see [`FeaturePair::distance`]), and every grasp is verified exactly.
pub const MAX_PARALLEL_TOLERANCE_RAD: f64 = 0.05;

/// Smallest overlap area (m²) for a feature pair: (10 µm)².
pub const MIN_OVERLAP_AREA: f64 = 1e-10;

/// The grasp frame of a feature pair: object ← grasp. Axes: see the [crate docs](crate#grasp-frames).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspFrame {
    /// object ← grasp.
    pub pose_object_grasp: DAffine3,
}

/// The gripper's pose in the grasp frame for the grasp-plane configuration `(x, y, θ)`:
/// reference point at `(x, y, 0)`, gripper x = grasp z (`n`), gripper -z =
/// `(cos θ, sin θ, 0)`, gripper y = z × x = `(-sin θ, cos θ, 0)`.
pub fn pose_grasp_gripper(x: f64, y: f64, theta: f64) -> DAffine3 {
    let (s, c) = theta.sin_cos();
    DAffine3::from_cols(
        DVec3::Z,
        DVec3::new(-s, c, 0.0),
        DVec3::new(-c, -s, 0.0),
        DVec3::new(x, y, 0.0),
    )
}

impl GraspFrame {
    /// `u` (grasp x axis) in the object frame.
    pub fn u(&self) -> DVec3 {
        self.pose_object_grasp.matrix3.x_axis
    }

    /// `v` (grasp y axis) in the object frame.
    pub fn v(&self) -> DVec3 {
        self.pose_object_grasp.matrix3.y_axis
    }

    /// `n` (grasp z axis, outward normal of `face_a`) in the object frame.
    pub fn n(&self) -> DVec3 {
        self.pose_object_grasp.matrix3.z_axis
    }

    /// The origin (projected centre of mass on the mid-plane) in the object frame.
    pub fn origin(&self) -> DVec3 {
        self.pose_object_grasp.translation
    }

    /// A point of the object frame in grasp coordinates `(u, v, n)`.
    pub fn to_grasp(&self, p_object: DVec3) -> DVec3 {
        self.pose_object_grasp.inverse().transform_point3(p_object)
    }

    /// object ← gripper for the grasp-plane configuration `(x, y, θ)`.
    pub fn pose_object_gripper(&self, x: f64, y: f64, theta: f64) -> DAffine3 {
        self.pose_object_grasp * pose_grasp_gripper(x, y, theta)
    }

    /// world ← gripper for `(x, y, θ)` when the part is at `pose_world_object`.
    pub fn pose_world_gripper(
        &self,
        pose_world_object: &DAffine3,
        x: f64,
        y: f64,
        theta: f64,
    ) -> DAffine3 {
        *pose_world_object * self.pose_object_gripper(x, y, theta)
    }
}

/// The second grasp feature of a pair, on the far side of `face_a` along `-normal` (the first
/// feature is always the face `face_a`, whose plane is the grasp plane).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Feature {
    /// A face (index) whose outward normal is opposite to `face_a`'s: a face-face pair.
    Face(usize),
    /// An edge of the part perpendicular to `normal`, as its end vertices (indices, lower
    /// first): a face-edge pair. It is the part's whole extreme set along `-normal`.
    Edge([usize; 2]),
    /// A vertex (index), the part's unique extreme point along `-normal`: a face-vertex pair.
    Vertex(usize),
}

impl Feature {
    /// The kind of pair this feature makes with a face: `"face-face"`, `"face-edge"` or
    /// `"face-vertex"`.
    pub fn pair_kind(&self) -> &'static str {
        match self {
            Feature::Face(_) => "face-face",
            Feature::Edge(_) => "face-edge",
            Feature::Vertex(_) => "face-vertex",
        }
    }

    /// Rank of the kind at equal score: face-face first, then face-edge, then face-vertex.
    fn kind_rank(&self) -> u8 {
        match self {
            Feature::Face(_) => 0,
            Feature::Edge(_) => 1,
            Feature::Vertex(_) => 2,
        }
    }
}

impl std::fmt::Display for Feature {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Feature::Face(i) => write!(f, "face {i}"),
            Feature::Edge([a, b]) => write!(f, "edge {a}-{b}"),
            Feature::Vertex(v) => write!(f, "vertex {v}"),
        }
    }
}

/// A face of the part and an opposite feature (face, edge or vertex) that a parallel-jaw
/// gripper can close on: the `+x` finger's pad on `face_a`, the `-x` finger's on `second`,
/// the gripper closing along `normal`.
#[derive(Debug, Clone, PartialEq)]
pub struct FeaturePair {
    /// The grasp face (for a face-face pair the lower index of the two); its outward normal is
    /// `normal`.
    pub face_a: usize,
    /// The second face of a face-face pair (its outward normal is, within tolerance,
    /// `-normal`); for a face-edge or face-vertex pair it equals `face_a` (the pair has one
    /// face; the other feature is `second`).
    pub face_b: usize,
    /// The second feature: `Face(face_b)` for a face-face pair, else the edge or vertex.
    pub second: Feature,
    /// Outward unit normal of `face_a`, object frame (= grasp z axis).
    pub normal: DVec3,
    /// Distance between the two faces along `normal` (m, positive): from the outermost vertex of
    /// `face_a` to the outermost vertex of `face_b` (the planes closed fingers touch; for exactly
    /// planar faces, the distance between the planes).
    pub distance: f64,
    /// The grasp frame.
    pub frame: GraspFrame,
    /// `face_a` projected into grasp-plane coordinates, counter-clockwise.
    pub polygon_a: Vec<DVec2>,
    /// `face_b` projected into grasp-plane coordinates, counter-clockwise; for a face-edge pair
    /// the edge's two projected end points, for a face-vertex pair the projected vertex.
    pub polygon_b: Vec<DVec2>,
    /// Every ring of `face_a` in grasp-plane coordinates: the outer ring (`polygon_a`) first,
    /// then the holes; the face is their even-odd region.
    pub rings_a: Vec<Vec<DVec2>>,
    /// Every ring of `face_b`, as `rings_a`; for a face-edge or face-vertex pair one ring,
    /// `polygon_b` (a segment or a point).
    pub rings_b: Vec<Vec<DVec2>>,
    /// The overlap of the two projections as disjoint convex counter-clockwise pieces
    /// (grasp-plane coordinates); their union is the intersection of the features. For a
    /// face-edge pair the pieces are segments (two points each) of the edge's projection inside
    /// `face_a`, for a face-vertex pair the projected vertex (one point) when inside `face_a`.
    pub overlap: Vec<Vec<DVec2>>,
    /// Total overlap area (m²; 0 for face-edge and face-vertex pairs).
    pub overlap_area: f64,
    /// The projected centre of mass in grasp-plane coordinates (always `(0, 0)` by the frame's
    /// construction; kept explicit).
    pub p_grasp_com: DVec2,
    /// Distance from `p_grasp_com` to the overlap region (0 when inside).
    pub com_offset: f64,
}

/// Why two faces are not a feature pair (no allocation on the enumeration's hot path).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reject {
    Indices(usize),
    NotOpposite { angle: f64, tolerance: f64 },
    Inward(f64),
    TooFar(f64),
    NoOverlap(f64),
}

impl Reject {
    fn message(self) -> String {
        match self {
            Reject::Indices(count) => {
                format!("need two different faces with indices below {count}")
            }
            Reject::NotOpposite { angle, tolerance } => format!(
                "their normals are not opposite (angle {angle:.4} rad from antiparallel, tolerance {tolerance} rad)"
            ),
            Reject::Inward(distance) => format!(
                "they face each other across a gap (distance {distance:e} m); fingers must close from outside the part"
            ),
            Reject::TooFar(distance) => format!("they are {distance} m apart"),
            Reject::NoOverlap(area) => format!(
                "their projections onto each other do not overlap (overlap {area:e} m², minimum {MIN_OVERLAP_AREA:e} m²)"
            ),
        }
    }
}

/// The tolerance on antiparallel normals a face allows: [`NORMAL_TOLERANCE_RAD`] for an exactly
/// planar face, [`MAX_PARALLEL_TOLERANCE_RAD`] for a near-planar one.
fn face_parallel_tolerance(poly: &Polyhedron, face: usize) -> f64 {
    let Some(f) = poly.face(face) else {
        return NORMAL_TOLERANCE_RAD;
    };
    let (lo, hi) = crate::polyhedron::bounds(
        &f.outer()
            .iter()
            .filter_map(|&i| poly.vertices().get(i).copied())
            .collect::<Vec<_>>(),
    );
    let extent = (hi - lo).length();
    if f.plane().deviation > 1e-6 * extent {
        MAX_PARALLEL_TOLERANCE_RAD
    } else {
        NORMAL_TOLERANCE_RAD
    }
}

/// The smallest `n · p` over every vertex of face `face` (rings, outline and facets).
fn min_along(poly: &Polyhedron, face: usize, n: DVec3) -> f64 {
    let v = poly.vertices();
    let tris = poly.surface_triangles();
    poly.face(face).map_or(f64::INFINITY, |f| {
        let facets = f
            .facets()
            .iter()
            .filter_map(|&t| tris.get(t))
            .flatten()
            .chain(f.rings().iter().flatten());
        facets
            .filter_map(|&i| v.get(i))
            .map(|p| n.dot(*p))
            .fold(f64::INFINITY, f64::min)
    })
}

impl FeaturePair {
    /// Builds the pair of faces `a` and `b` (in either order; stored with `face_a < face_b`).
    ///
    /// # Errors
    /// A sentence saying why the faces are not a feature pair.
    pub fn from_faces(poly: &Polyhedron, a: usize, b: usize) -> Result<FeaturePair, String> {
        let tolerance =
            face_parallel_tolerance(poly, a.min(b)).max(face_parallel_tolerance(poly, a.max(b)));
        build_pair(poly, a, b, tolerance, f64::INFINITY).map_err(Reject::message)
    }
    /// Stability of a grasp at `p_grasp` (grasp-plane coordinates): minus the distance to the
    /// projected centre of mass (m). 0 is the best; larger distances mean larger gravity
    /// torque about the grasp axis, so a less stable grasp.
    pub fn stability(&self, p_grasp: DVec2) -> f64 {
        -(p_grasp - self.p_grasp_com).length()
    }

    /// Whether `p_grasp` lies in the overlap of the two features (boundary included, `1e-12`
    /// tolerance on twice the triangle areas; within `1e-12` m of a segment or point piece).
    pub fn overlap_contains(&self, p_grasp: DVec2) -> bool {
        self.overlap.iter().any(|piece| {
            if piece.len() < 3 {
                geom2::convex_distance(piece, p_grasp) <= 1e-12
            } else {
                geom2::convex_contains(piece, p_grasp, 1e-12)
            }
        })
    }

    /// `"face-face"`, `"face-edge"` or `"face-vertex"`.
    pub fn kind(&self) -> &'static str {
        self.second.pair_kind()
    }

    /// The pair in words: `faces 0-1`, `face 3 and edge 4-7`, `face 2 and vertex 5`.
    pub fn label(&self) -> String {
        match self.second {
            Feature::Face(b) => format!("faces {}-{b}", self.face_a),
            other => format!("face {} and {other}", self.face_a),
        }
    }

    /// Distance from `p_grasp` to the overlap region (0 inside).
    pub fn overlap_distance(&self, p_grasp: DVec2) -> f64 {
        self.overlap
            .iter()
            .map(|piece| geom2::convex_distance(piece, p_grasp))
            .fold(f64::INFINITY, f64::min)
    }

    /// The ranking key: larger overlap first, then smaller centre-of-mass offset, then the
    /// kind (face-face, face-edge, face-vertex), then the features.
    fn rank_key(&self) -> (i64, i64, u8, usize, Feature) {
        // `as` saturates; values are finite and small.
        (
            -((self.overlap_area / 1e-12).round() as i64),
            (self.com_offset / 1e-9).round() as i64,
            self.second.kind_rank(),
            self.face_a,
            self.second,
        )
    }
}

/// The pair of faces `a`, `b` with antiparallel tolerance `tolerance`, refused early (before any
/// geometry) when their distance exceeds `max_distance`.
fn build_pair(
    poly: &Polyhedron,
    a: usize,
    b: usize,
    tolerance: f64,
    max_distance: f64,
) -> Result<FeaturePair, Reject> {
    let (a, b) = (a.min(b), a.max(b));
    let count = poly.face_count();
    let (Some(fa), Some(fb)) = (poly.face(a), poly.face(b)) else {
        return Err(Reject::Indices(count));
    };
    if a == b {
        return Err(Reject::Indices(count));
    }
    let (na, nb) = (fa.normal(), fb.normal());
    if na.dot(nb) > -tolerance.cos() {
        return Err(Reject::NotOpposite {
            angle: (-na.dot(nb)).clamp(-1.0, 1.0).acos(),
            tolerance,
        });
    }
    let n = na;
    let off_a = fa.plane().support;
    let off_b = min_along(poly, b, n);
    let (distance, frame) = checked_frame(poly, n, off_a, off_b, max_distance)?;
    let to2 = projector(poly, &frame);
    // The overlap lies in both faces' boxes: when the boxes are apart, every triangle pair of
    // the clipping below is skipped and the overlap is empty; found without allocating (the
    // pair scan meets many such pairs on a part with many parallel faces).
    let tri_box = |f: &crate::polyhedron::Face| {
        f.triangles().iter().flatten().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), &i| {
                let p = to2(i);
                (lo.min(p), hi.max(p))
            },
        )
    };
    let ((alo, ahi), (blo, bhi)) = (tri_box(fa), tri_box(fb));
    if blo.x > ahi.x || blo.y > ahi.y || bhi.x < alo.x || bhi.y < alo.y {
        return Err(Reject::NoOverlap(0.0));
    }
    let rings_a: Vec<Vec<DVec2>> = fa
        .rings()
        .iter()
        .map(|r| r.iter().map(|&i| to2(i)).collect())
        .collect();
    let rings_b: Vec<Vec<DVec2>> = fb
        .rings()
        .iter()
        .map(|r| r.iter().rev().map(|&i| to2(i)).collect())
        .collect();
    let ta: Vec<[DVec2; 3]> = fa.triangles().iter().map(|t| t.map(&to2)).collect();
    let tb: Vec<[DVec2; 3]> = fb
        .triangles()
        .iter()
        .map(|t| {
            let q = t.map(&to2);
            [q[0], q[2], q[1]]
        })
        .collect();
    let bbox = |t: &[DVec2; 3]| (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
    let boxes_b: Vec<(DVec2, DVec2)> = tb.iter().map(bbox).collect();
    // Slivers below this area (round-off of edge-on clips) are dropped.
    let sliver = 1e-12 * fa.area().max(fb.area());
    let mut overlap = Vec::new();
    let mut overlap_area = 0.0;
    for x in &ta {
        let (xlo, xhi) = bbox(x);
        for (y, (ylo, yhi)) in tb.iter().zip(&boxes_b) {
            if ylo.x > xhi.x || ylo.y > xhi.y || yhi.x < xlo.x || yhi.y < xlo.y {
                continue;
            }
            let piece = geom2::dedup_ring(geom2::clip_convex(x, y), 1e-12);
            if piece.len() >= 3 {
                let area = geom2::signed_area(&piece);
                if area > sliver {
                    overlap_area += area;
                    overlap.push(piece);
                }
            }
        }
    }
    if overlap_area < MIN_OVERLAP_AREA {
        return Err(Reject::NoOverlap(overlap_area));
    }
    let p_grasp_com = DVec2::ZERO;
    let com_offset = overlap
        .iter()
        .map(|piece| geom2::convex_distance(piece, p_grasp_com))
        .fold(f64::INFINITY, f64::min);
    Ok(FeaturePair {
        face_a: a,
        face_b: b,
        second: Feature::Face(b),
        normal: n,
        distance,
        frame,
        polygon_a: rings_a.first().cloned().unwrap_or_default(),
        polygon_b: rings_b.first().cloned().unwrap_or_default(),
        rings_a,
        rings_b,
        overlap,
        overlap_area,
        p_grasp_com,
        com_offset,
    })
}

/// The grasp frame of a pair with normal `n` whose features' support planes are at `off_a`
/// (`face_a`) and `off_b` along `n` (see the crate docs, "Grasp frames").
/// The distance `off_a − off_b` between a pair's contact planes along `n` (positive, at most
/// `max_distance`) and the pair's grasp frame.
fn checked_frame(
    poly: &Polyhedron,
    n: DVec3,
    off_a: f64,
    off_b: f64,
    max_distance: f64,
) -> Result<(f64, GraspFrame), Reject> {
    let distance = off_a - off_b;
    if distance <= 0.0 {
        return Err(Reject::Inward(distance));
    }
    if distance > max_distance {
        return Err(Reject::TooFar(distance));
    }
    Ok((distance, grasp_frame(poly, n, off_a, off_b)))
}

fn grasp_frame(poly: &Polyhedron, n: DVec3, off_a: f64, off_b: f64) -> GraspFrame {
    let u = in_plane_u(n);
    let v = n.cross(u);
    let com = poly.centre_of_mass();
    let mid = 0.5 * (off_a + off_b);
    let origin = com - (n.dot(com) - mid) * n;
    GraspFrame {
        pose_object_grasp: DAffine3::from_cols(u, v, n, origin),
    }
}

/// Vertex index → grasp-plane coordinates `(u, v)` in `frame` (NaN for a bad index).
fn projector<'p>(poly: &'p Polyhedron, frame: &GraspFrame) -> impl Fn(usize) -> DVec2 + 'p {
    let (u, v, origin) = (frame.u(), frame.v(), frame.origin());
    let vertices = poly.vertices();
    move |i: usize| {
        let d = vertices.get(i).copied().unwrap_or(DVec3::NAN) - origin;
        DVec2::new(u.dot(d), v.dot(d))
    }
}

/// Tolerance (relative to the part's diameter) within which vertices count as the part's
/// extreme set along a direction, and lie on the line of an extreme edge: 10⁻⁹, round-off of
/// exactly modelled parts, far below the projection's 1 µm contact tolerance.
const EXTREME_TOLERANCE_REL: f64 = 1e-9;

/// Why a face has no edge or vertex pair (no allocation on the enumeration's hot path).
#[derive(Debug, Clone, Copy, PartialEq)]
enum PointReject {
    /// The part's extreme set along `-normal` is two-dimensional (a face: face-face pairs).
    Planar,
    /// Collinear extreme vertices not joined by edges of the mesh (separate contacts).
    Disconnected,
    /// No vertex.
    Empty,
}

/// The undirected edges of the part's surface triangles, as `(lower, higher)` vertex indices.
fn mesh_edges(poly: &Polyhedron) -> std::collections::HashSet<(usize, usize)> {
    let mut edges = std::collections::HashSet::new();
    for t in poly.surface_triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    edges
}

/// The part's extreme feature along `-n` (the vertices of smallest `n · p`, within `tol`): a
/// vertex when it is unique, an edge when the extreme vertices are collinear and joined by
/// mesh edges; with the extreme value `min n · p` and the feature's end points.
fn extreme_feature(
    vertices: &[DVec3],
    used: &[usize],
    edges: &std::collections::HashSet<(usize, usize)>,
    n: DVec3,
    tol: f64,
) -> Result<(Feature, f64, Vec<DVec3>), PointReject> {
    let m = used
        .iter()
        .filter_map(|&i| vertices.get(i))
        .map(|p| n.dot(*p))
        .fold(f64::INFINITY, f64::min);
    if !m.is_finite() {
        return Err(PointReject::Empty);
    }
    let set: Vec<usize> = used
        .iter()
        .copied()
        .filter(|&i| vertices.get(i).is_some_and(|p| n.dot(*p) <= m + tol))
        .collect();
    let point = |i: usize| vertices.get(i).copied().unwrap_or(DVec3::NAN);
    let (Some(&first), true) = (set.first(), set.len() > 1) else {
        return match set.first() {
            Some(&v) => Ok((Feature::Vertex(v), m, vec![point(v)])),
            None => Err(PointReject::Empty),
        };
    };
    let p0 = point(first);
    let far = set
        .iter()
        .copied()
        .max_by(|&x, &y| {
            (point(x) - p0)
                .length()
                .total_cmp(&(point(y) - p0).length())
        })
        .unwrap_or(first);
    let dir = (point(far) - p0).normalize_or_zero();
    if dir == DVec3::ZERO {
        return Err(PointReject::Disconnected);
    }
    let off_line = |i: usize| {
        let d = point(i) - p0;
        (d - dir * d.dot(dir)).length()
    };
    if set.iter().any(|&i| off_line(i) > tol) {
        return Err(PointReject::Planar);
    }
    let mut along: Vec<(f64, usize)> = set.iter().map(|&i| ((point(i) - p0).dot(dir), i)).collect();
    along.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let joined = along
        .windows(2)
        .all(|w| edges.contains(&(w[0].1.min(w[1].1), w[0].1.max(w[1].1))));
    let (Some(&(_, s)), Some(&(_, e))) = (along.first(), along.last()) else {
        return Err(PointReject::Empty);
    };
    if !joined {
        return Err(PointReject::Disconnected);
    }
    Ok((
        Feature::Edge([s.min(e), s.max(e)]),
        m,
        vec![point(s), point(e)],
    ))
}

/// The part of segment `p q` inside the convex counter-clockwise polygon `poly` (boundary
/// included within `eps` on twice the triangle areas), as a parameter interval of the segment.
fn clip_segment(p: DVec2, q: DVec2, poly: &[DVec2], eps: f64) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let k = poly.len();
    for i in 0..k {
        let (a, b) = (poly[i], poly[(i + 1) % k]);
        // f(t) = cross(a, b, p + t (q - p)) ≥ -eps, linear in t.
        let f0 = geom2::cross3(a, b, p) + eps;
        let f1 = geom2::cross3(a, b, q) + eps;
        if f0 < 0.0 && f1 < 0.0 {
            return None;
        }
        if f0 < 0.0 {
            t0 = t0.max(f0 / (f0 - f1));
        } else if f1 < 0.0 {
            t1 = t1.min(f0 / (f0 - f1));
        }
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// The face-edge or face-vertex pair of face `a` with the part's extreme feature along `-n`.
fn build_point_pair(
    poly: &Polyhedron,
    a: usize,
    second: Feature,
    off_b: f64,
    points: &[DVec3],
    max_distance: f64,
) -> Result<FeaturePair, Reject> {
    let Some(fa) = poly.face(a) else {
        return Err(Reject::Indices(poly.face_count()));
    };
    let n = fa.normal();
    let off_a = fa.plane().support;
    let (distance, frame) = checked_frame(poly, n, off_a, off_b, max_distance)?;
    let to2 = projector(poly, &frame);
    let origin = frame.origin();
    let (u, v) = (frame.u(), frame.v());
    let flat = |p: DVec3| DVec2::new(u.dot(p - origin), v.dot(p - origin));
    let rings_a: Vec<Vec<DVec2>> = fa
        .rings()
        .iter()
        .map(|r| r.iter().map(|&i| to2(i)).collect())
        .collect();
    let polygon_b: Vec<DVec2> = points.iter().map(|p| flat(*p)).collect();
    let ta: Vec<[DVec2; 3]> = fa.triangles().iter().map(|t| t.map(&to2)).collect();
    let eps = 1e-12 * fa.area();
    let (p, q) = match polygon_b.as_slice() {
        [p] => (*p, *p),
        [p, q] => (*p, *q),
        _ => return Err(Reject::NoOverlap(0.0)),
    };
    // The feature's projection inside the face: the union of its clips by the face's triangles.
    let mut intervals: Vec<(f64, f64)> = ta
        .iter()
        .filter_map(|t| clip_segment(p, q, t, eps))
        .collect();
    intervals.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut merged: Vec<(f64, f64)> = Vec::new();
    for (t0, t1) in intervals {
        match merged.last_mut() {
            Some(last) if t0 <= last.1 => last.1 = last.1.max(t1),
            _ => merged.push((t0, t1)),
        }
    }
    let overlap: Vec<Vec<DVec2>> = merged
        .iter()
        .map(|&(t0, t1)| {
            if p == q {
                vec![p]
            } else {
                vec![p + (q - p) * t0, p + (q - p) * t1]
            }
        })
        .collect();
    if overlap.is_empty() {
        return Err(Reject::NoOverlap(0.0));
    }
    let p_grasp_com = DVec2::ZERO;
    let com_offset = overlap
        .iter()
        .map(|piece| geom2::convex_distance(piece, p_grasp_com))
        .fold(f64::INFINITY, f64::min);
    Ok(FeaturePair {
        face_a: a,
        face_b: a,
        second,
        normal: n,
        distance,
        frame,
        polygon_a: rings_a.first().cloned().unwrap_or_default(),
        polygon_b: polygon_b.clone(),
        rings_a,
        rings_b: vec![polygon_b],
        overlap,
        overlap_area: 0.0,
        p_grasp_com,
        com_offset,
    })
}

/// The face-edge and face-vertex pairs of `poly` at most `max_distance` apart, unsorted: every
/// face large enough for a pad circle of radius `pad_radius` (area at least `π r²`), that is in
/// no face-face pair (`paired`), against the part's extreme feature along its reversed normal
/// when that is an edge or a vertex.
fn point_pairs_within(
    poly: &Polyhedron,
    pad_radius: f64,
    max_distance: f64,
    paired: &std::collections::HashSet<usize>,
) -> Vec<FeaturePair> {
    let min_area = std::f64::consts::PI * pad_radius * pad_radius;
    let faces: Vec<usize> = (0..poly.face_count())
        .filter(|f| !paired.contains(f))
        .filter(|&f| poly.face(f).is_some_and(|x| x.area() >= min_area))
        .collect();
    if faces.is_empty() {
        return Vec::new();
    }
    let mut used: Vec<usize> = poly.surface_triangles().iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let edges = mesh_edges(poly);
    let tol = EXTREME_TOLERANCE_REL * poly.diameter();
    let mut pairs = Vec::new();
    for a in faces {
        let Some(n) = poly.face_normal(a) else {
            continue;
        };
        let Ok((second, off_b, points)) = extreme_feature(poly.vertices(), &used, &edges, n, tol)
        else {
            continue;
        };
        if let Ok(p) = build_point_pair(poly, a, second, off_b, &points, max_distance) {
            pairs.push(p);
        }
    }
    pairs
}

/// `u` for normal `n`: the object axis most perpendicular to `n` (ties within 1e-9 go to the
/// first of x, y, z), projected onto the plane and normalised.
fn in_plane_u(n: DVec3) -> DVec3 {
    let axes = [DVec3::X, DVec3::Y, DVec3::Z];
    let dots = axes.map(|e| n.dot(e).abs());
    let min = dots.iter().copied().fold(f64::INFINITY, f64::min);
    let k = dots.iter().position(|d| *d <= min + 1e-9).unwrap_or(0);
    let e = axes.get(k).copied().unwrap_or(DVec3::X);
    (e - n * n.dot(e)).normalize()
}

/// Cell size of the normal grid that prunes face pairs: no pair's tolerance exceeds it.
const NORMAL_CELL: f64 = MAX_PARALLEL_TOLERANCE_RAD;

/// Every feature pair of `poly` at most `max_distance` apart, unsorted. Candidate faces are
/// found through a grid on the normals (only faces whose normals lie within the tolerance of
/// the reversed normal are examined), and pairs too far apart are refused before any geometry.
fn pairs_within(poly: &Polyhedron, max_distance: f64) -> Vec<FeaturePair> {
    let count = poly.face_count();
    let tolerances: Vec<f64> = (0..count)
        .map(|f| face_parallel_tolerance(poly, f))
        .collect();
    let key = |n: DVec3| {
        [
            (n.x / NORMAL_CELL).floor() as i64,
            (n.y / NORMAL_CELL).floor() as i64,
            (n.z / NORMAL_CELL).floor() as i64,
        ]
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> =
        std::collections::HashMap::new();
    for (f, face) in poly.faces().iter().enumerate() {
        grid.entry(key(face.normal())).or_default().push(f);
    }
    let mut pairs = Vec::new();
    let mut candidates: Vec<usize> = Vec::new();
    for (a, face) in poly.faces().iter().enumerate() {
        let k = key(-face.normal());
        candidates.clear();
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        candidates.extend(list.iter().copied().filter(|&b| b > a));
                    }
                }
            }
        }
        candidates.sort_unstable();
        for &b in &candidates {
            let tolerance = tolerances[a].max(tolerances.get(b).copied().unwrap_or(0.0));
            if let Ok(p) = build_pair(poly, a, b, tolerance, max_distance) {
                pairs.push(p);
            }
        }
    }
    pairs
}

/// Every pair of opposite, overlapping, outward-facing faces of `poly`, ranked best first
/// (see the [crate docs](crate#stability)), regardless of any gripper.
pub fn opposite_face_pairs(poly: &Polyhedron) -> Vec<FeaturePair> {
    let mut pairs = pairs_within(poly, f64::INFINITY);
    pairs.sort_by_key(FeaturePair::rank_key);
    pairs
}

/// Every feature pair of `poly` (face-face, face-edge and face-vertex) at most
/// `max_distance` apart, unsorted; `pad_radius` is the finger pad's inscribed radius.
fn all_pairs_within(poly: &Polyhedron, pad_radius: f64, max_distance: f64) -> Vec<FeaturePair> {
    let mut pairs = pairs_within(poly, max_distance);
    let paired: std::collections::HashSet<usize> =
        pairs.iter().flat_map(|p| [p.face_a, p.face_b]).collect();
    pairs.extend(point_pairs_within(poly, pad_radius, max_distance, &paired));
    pairs
}

/// The smallest distance of a feature pair whatever the gripper's opening (infinite when there
/// is none): overlapping opposite faces, or a face large enough for `gripper`'s pad against an
/// opposite edge or vertex.
pub(crate) fn narrowest_pair_distance(poly: &Polyhedron, gripper: &Gripper) -> f64 {
    all_pairs_within(poly, gripper.inscribed_radius(), f64::INFINITY)
        .iter()
        .map(|p| p.distance)
        .fold(f64::INFINITY, f64::min)
}

/// The candidate feature pairs of `poly` that fit `gripper` ([`Gripper::fits`]), ranked best
/// first (see the [crate docs](crate#stability)): face-face pairs, then face-edge and
/// face-vertex pairs (the part's extreme edge or vertex opposite a face that is in no
/// face-face pair and whose area is at least that of the pad's inscribed circle). Pairs wider
/// than the gripper's opening are refused before their overlap is computed.
pub fn enumerate_feature_pairs(poly: &Polyhedron, gripper: &Gripper) -> Vec<FeaturePair> {
    let max_distance = gripper.max_opening - 2.0 * gripper.clearance;
    let mut pairs: Vec<FeaturePair> =
        all_pairs_within(poly, gripper.inscribed_radius(), max_distance)
            .into_iter()
            .filter(|p| gripper.fits(p.distance))
            .collect();
    pairs.sort_by_key(FeaturePair::rank_key);
    pairs
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;
    use std::path::Path;

    #[test]
    fn gripper_pose_axes() {
        let t = pose_grasp_gripper(0.01, 0.02, FRAC_PI_2);
        // -z of the gripper along v (θ = 90°).
        assert!((t.transform_vector3(DVec3::NEG_Z) - DVec3::Y).length() < 1e-12);
        assert!((t.transform_vector3(DVec3::X) - DVec3::Z).length() < 1e-12);
        assert!((t.transform_point3(DVec3::ZERO) - DVec3::new(0.01, 0.02, 0.0)).length() < 1e-12);
        // Right-handed rotation.
        assert!((t.matrix3.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn cube_pairs_and_frame() {
        let c = Polyhedron::cuboid([0.03, 0.04, 0.05], Path::new("t"), "c").unwrap();
        let pairs = opposite_face_pairs(&c);
        assert_eq!(pairs.len(), 3);
        // Largest overlap: the ±z pair (0.03 × 0.04), then ±y (0.03 × 0.05)... ranked by area.
        let areas: Vec<f64> = pairs.iter().map(|p| p.overlap_area).collect();
        assert!((areas[0] - 0.04 * 0.05).abs() < 1e-15);
        assert!((areas[1] - 0.03 * 0.05).abs() < 1e-15);
        assert!((areas[2] - 0.03 * 0.04).abs() < 1e-15);
        let p = &pairs[0];
        assert_eq!((p.face_a, p.face_b), (0, 1));
        assert_eq!(p.normal, DVec3::NEG_X);
        assert!((p.distance - 0.03).abs() < 1e-15);
        // n = -x: y and z tie; y wins.
        assert!((p.frame.u() - DVec3::Y).length() < 1e-15);
        assert!((p.frame.v() - DVec3::NEG_X.cross(DVec3::Y)).length() < 1e-15);
        assert_eq!(p.com_offset, 0.0);
        assert!(p.overlap_contains(DVec2::new(0.019, 0.024)));
        assert!(!p.overlap_contains(DVec2::new(0.021, 0.0)));
    }
}
