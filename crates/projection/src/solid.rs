//! The geometric core: the projection of (closed solid ∩ slab) onto the grasp plane, caps included.
//!
//! The projection of a solid equals the projection of its boundary, and the boundary of
//! `solid ∩ slab` is `(∂solid ∩ slab) ∪ cap(z0) ∪ cap(z1)`. Each boundary triangle is clipped to the
//! slab (a convex polygon of at most 5 vertices) and rasterised conservatively (every touched cell,
//! zero-area pieces included); each cap is the even-odd region bounded by the mesh's cross-section
//! segments and is filled at cell centres. Together they mark exactly the touched cells: a cell the
//! cap touches either contains a piece of the cap's boundary (an edge of a clipped triangle, already
//! marked) or lies wholly inside the cap (its centre is inside).

use glam::{DVec2, DVec3};

use handey_scanline::{Frame, Region};

use crate::error::ProjectionError;
use crate::grid::{CellMask, Grid, fill_convex_touched, fill_even_odd_centres};

/// A slab `z0 ≤ z ≤ z1` along the grasp-plane normal `n`, in grasp coordinates (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slab {
    /// Lower bound along `n`.
    pub z0: f64,
    /// Upper bound along `n`; `z1 ≥ z0`.
    pub z1: f64,
}

impl Slab {
    /// A slab from its two bounds, in either order.
    pub fn new(a: f64, b: f64) -> Self {
        Self {
            z0: a.min(b),
            z1: a.max(b),
        }
    }

    /// Whether the closed interval `[zmin, zmax]` meets the slab.
    pub fn overlaps(&self, zmin: f64, zmax: f64) -> bool {
        zmax >= self.z0 && zmin <= self.z1
    }
}

/// Counters of the work done by a projection, for benchmarks and diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ProjectionStats {
    /// Solids whose z-range met a slab (each solid counted once per slab it met).
    pub solids_projected: usize,
    /// Solids skipped because their z-range missed a slab.
    pub solids_rejected: usize,
    /// Triangles examined (of solids that met the slab).
    pub triangles_tested: usize,
    /// Triangles that met the slab, clipped and rasterised.
    pub triangles_clipped: usize,
    /// Cross-section segments of the caps.
    pub cap_segments: usize,
    /// Convex polygons and cap regions rasterised.
    pub polygons_rasterised: usize,
}

impl ProjectionStats {
    /// Adds `other`'s counters to `self`.
    pub fn accumulate(&mut self, other: &ProjectionStats) {
        self.solids_projected += other.solids_projected;
        self.solids_rejected += other.solids_rejected;
        self.triangles_tested += other.triangles_tested;
        self.triangles_clipped += other.triangles_clipped;
        self.cap_segments += other.cap_segments;
        self.polygons_rasterised += other.polygons_rasterised;
    }
}

/// Accumulates the conservative projections of several solids ∩ one slab into one region.
///
/// ```
/// use glam::DVec3;
/// use handey_projection::{Slab, SlabProjector};
/// use handey_scanline::Frame;
/// // A tetrahedron whose apex pokes through the slab z ∈ [0, 0.1].
/// let v = [DVec3::new(0.0, 0.0, -0.2), DVec3::new(0.4, 0.0, -0.2), DVec3::new(0.0, 0.4, -0.2),
///          DVec3::new(0.1, 0.1, 0.2)];
/// let t = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
/// let frame = Frame::new([-0.5, -0.5], 0.05, 20, 20)?;
/// let mut projector = SlabProjector::new(&frame, Slab::new(0.0, 0.1));
/// projector.add_solid(&v, &t)?;
/// let (region, stats) = projector.finish();
/// assert!(region.contains(12, 12) && !region.contains(2, 2));
/// assert_eq!(stats.solids_projected, 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct SlabProjector {
    grid: Grid,
    slab: Slab,
    mask: CellMask,
    /// Cross-section segments of the lower and the upper cap (filled separately: each is its own
    /// even-odd region).
    segments: [Vec<[DVec2; 2]>; 2],
    crossings: Vec<(u32, f64)>,
    /// Per-row x-extents scratch of the convex fill.
    rows: Vec<(f64, f64)>,
    stats: ProjectionStats,
}

/// At most 5 points (a triangle clipped by two parallel planes).
#[derive(Clone, Copy)]
struct SmallPoly {
    pts: [DVec3; 5],
    n: usize,
}

impl SmallPoly {
    fn push(&mut self, p: DVec3) {
        // A triangle clipped by one plane has ≤ 4 vertices, by two parallel planes ≤ 5.
        if let Some(slot) = self.pts.get_mut(self.n) {
            *slot = p;
            self.n += 1;
        }
    }
    fn as_slice(&self) -> &[DVec3] {
        &self.pts[..self.n]
    }
}

/// Clips `input` to the half-space `z ≥ z` (`keep_above`) or `z ≤ z` (closed), Sutherland–Hodgman.
fn clip_half(input: &[DVec3], z: f64, keep_above: bool) -> SmallPoly {
    let mut out = SmallPoly {
        pts: [DVec3::ZERO; 5],
        n: 0,
    };
    let inside = |p: DVec3| if keep_above { p.z >= z } else { p.z <= z };
    let n = input.len();
    for k in 0..n {
        let p = input[k];
        let q = input[(k + 1) % n];
        let (pi, qi) = (inside(p), inside(q));
        if pi {
            out.push(p);
        }
        if pi != qi {
            // p.z != q.z because exactly one of them is strictly outside.
            let t = (z - p.z) / (q.z - p.z);
            out.push(DVec3::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y), z));
        }
    }
    out
}

/// Lexicographic order on coordinates, so a shared edge is evaluated identically from both sides.
fn ordered(a: DVec3, b: DVec3) -> (DVec3, DVec3) {
    let key = |p: DVec3| (p.x, p.y, p.z);
    if key(a).partial_cmp(&key(b)) == Some(std::cmp::Ordering::Greater) {
        (b, a)
    } else {
        (a, b)
    }
}

impl SlabProjector {
    /// A projector for `slab` onto the grasp-plane grid `frame`, with nothing projected yet.
    pub fn new(frame: &Frame, slab: Slab) -> Self {
        Self::on_grid(Grid::from_frame(frame), slab)
    }

    /// A projector on an internal grid.
    pub(crate) fn on_grid(grid: Grid, slab: Slab) -> Self {
        Self {
            grid,
            slab,
            mask: CellMask::new(grid.nx, grid.ny),
            segments: [Vec::new(), Vec::new()],
            crossings: Vec::new(),
            rows: Vec::new(),
            stats: ProjectionStats::default(),
        }
    }

    /// The slab this projector clips to.
    pub fn slab(&self) -> Slab {
        self.slab
    }

    /// The work counters so far.
    pub fn stats(&self) -> ProjectionStats {
        self.stats
    }

    /// Consumes the projector, returning the mask and the counters.
    #[cfg(test)]
    pub(crate) fn finish_mask(self) -> (CellMask, ProjectionStats) {
        (self.mask, self.stats)
    }

    /// Consumes the projector, returning the obstacle region (in the frame given to
    /// [`SlabProjector::new`]) and the work counters.
    pub fn finish(self) -> (Region, ProjectionStats) {
        (self.mask.to_region(), self.stats)
    }

    /// Adds the projection of (closed solid ∩ slab): every cell that the projection touches.
    /// `vertices_grasp` are the solid's vertices in grasp coordinates, `triangles` index them;
    /// the mesh must be closed (every edge shared by an even number of triangles) for the caps
    /// to be right; orientation does not matter.
    ///
    /// # Errors
    /// [`ProjectionError::VertexIndex`] if a triangle indexes past `vertices_grasp`.
    pub fn add_solid(
        &mut self,
        vertices_grasp: &[DVec3],
        triangles: &[[u32; 3]],
    ) -> Result<(), ProjectionError> {
        self.add_solid_with_range(vertices_grasp, triangles, z_range(vertices_grasp))
    }

    /// [`SlabProjector::add_solid`] with the vertices' precomputed `(min z, max z)`.
    pub(crate) fn add_solid_with_range(
        &mut self,
        vertices_grasp: &[DVec3],
        triangles: &[[u32; 3]],
        z_range: (f64, f64),
    ) -> Result<(), ProjectionError> {
        let slab = self.slab;
        let (zmin, zmax) = z_range;
        if !slab.overlaps(zmin, zmax) {
            self.stats.solids_rejected += 1;
            return Ok(());
        }
        self.stats.solids_projected += 1;
        // Cap planes perturbed symbolically into the slab: the lower cap is the cross-section at
        // z0 + ε (a vertex at z0 counts as below), the upper one at z1 − ε (a vertex at z1 counts as
        // above). A cap exists only if the solid straddles its perturbed plane.
        let lower_cap = zmin <= slab.z0 && zmax > slab.z0;
        let upper_cap = zmin < slab.z1 && zmax >= slab.z1;
        for s in &mut self.segments {
            s.clear();
        }
        let grid = self.grid;
        for (t, tri) in triangles.iter().enumerate() {
            let v = |k: usize| -> Result<DVec3, ProjectionError> {
                let index = tri[k];
                vertices_grasp
                    .get(index as usize)
                    .copied()
                    .ok_or(ProjectionError::VertexIndex {
                        triangle: t,
                        index,
                        vertex_count: vertices_grasp.len(),
                    })
            };
            let (a, b, c) = (v(0)?, v(1)?, v(2)?);
            self.stats.triangles_tested += 1;
            let tzmin = a.z.min(b.z).min(c.z);
            let tzmax = a.z.max(b.z).max(c.z);
            if lower_cap {
                cap_segment(&mut self.segments[0], grid, [a, b, c], slab.z0, |z| {
                    z > slab.z0
                });
            }
            if upper_cap {
                cap_segment(&mut self.segments[1], grid, [a, b, c], slab.z1, |z| {
                    z >= slab.z1
                });
            }
            if !slab.overlaps(tzmin, tzmax) {
                continue;
            }
            self.stats.triangles_clipped += 1;
            self.stats.polygons_rasterised += 1;
            let mut pts2 = [DVec2::ZERO; 5];
            let n = if tzmin >= slab.z0 && tzmax <= slab.z1 {
                for (dst, p) in pts2.iter_mut().zip([a, b, c]) {
                    *dst = grid.to_grid(p.truncate());
                }
                3
            } else {
                let lo = clip_half(&[a, b, c], slab.z0, true);
                let both = clip_half(lo.as_slice(), slab.z1, false);
                for (dst, p) in pts2.iter_mut().zip(both.as_slice()) {
                    *dst = grid.to_grid(p.truncate());
                }
                both.n
            };
            fill_convex_touched(&mut self.mask, &pts2[..n], &mut self.rows);
        }
        for segments in &self.segments {
            if !segments.is_empty() {
                self.stats.cap_segments += segments.len();
                self.stats.polygons_rasterised += 1;
                fill_even_odd_centres(&mut self.mask, segments, &mut self.crossings);
            }
        }
        Ok(())
    }
}

/// Appends the segment in which triangle `tri` crosses the plane `z = c` (grid units), with
/// `above` the perturbed side test; nothing if the triangle does not straddle the plane.
#[inline]
fn cap_segment(
    out: &mut Vec<[DVec2; 2]>,
    grid: Grid,
    tri: [DVec3; 3],
    c: f64,
    above: impl Fn(f64) -> bool,
) {
    let s = [above(tri[0].z), above(tri[1].z), above(tri[2].z)];
    if s[0] == s[1] && s[1] == s[2] {
        return;
    }
    let mut ends = [DVec2::ZERO; 2];
    let mut n = 0;
    for k in 0..3 {
        let l = (k + 1) % 3;
        if s[k] != s[l] {
            let (p, q) = ordered(tri[k], tri[l]);
            // p.z != q.z: exactly one endpoint is above the perturbed plane.
            let t = (c - p.z) / (q.z - p.z);
            let x = DVec2::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y));
            if let Some(e) = ends.get_mut(n) {
                *e = grid.to_grid(x);
            }
            n += 1;
        }
    }
    // A straddling triangle has exactly two crossing edges.
    out.push(ends);
}

/// The conservative projection of (closed solid ∩ `slab`) onto the grasp plane as a region of
/// `frame`: every cell the projection touches. `vertices_grasp` are in grasp coordinates (the slab
/// is along their z axis, the grasp-plane normal `n`).
///
/// # Errors
/// [`ProjectionError::VertexIndex`] if a triangle indexes past `vertices_grasp`.
pub fn project_solid(
    vertices_grasp: &[DVec3],
    triangles: &[[u32; 3]],
    slab: Slab,
    frame: &Frame,
) -> Result<Region, ProjectionError> {
    let mut projector = SlabProjector::new(frame, slab);
    projector.add_solid(vertices_grasp, triangles)?;
    Ok(projector.finish().0)
}

/// The `(min z, max z)` of `vertices`, `(inf, -inf)` if empty.
pub(crate) fn z_range(vertices: &[DVec3]) -> (f64, f64) {
    vertices
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v.z), hi.max(v.z))
        })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    /// An axis-aligned box as a closed, outward-oriented triangle mesh.
    pub(crate) fn cuboid(lo: DVec3, hi: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let v = (0..8)
            .map(|k| {
                DVec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        (v, t)
    }

    fn grid10() -> Grid {
        Grid {
            x0: 0.0,
            y0: 0.0,
            cell: 0.1,
            nx: 10,
            ny: 10,
        }
    }

    fn project(v: &[DVec3], t: &[[u32; 3]], slab: Slab) -> CellMask {
        let mut p = SlabProjector::on_grid(grid10(), slab);
        p.add_solid(v, t).unwrap();
        p.finish_mask().0
    }

    fn expect_rect(m: &CellMask, i0: usize, i1: usize, j0: usize, j1: usize) {
        for j in 0..m.ny() {
            for i in 0..m.nx() {
                let inside = (i0..=i1).contains(&i) && (j0..=j1).contains(&j);
                assert_eq!(m.get(i, j), inside, "cell ({i}, {j})");
            }
        }
    }

    #[test]
    fn box_containing_the_slab_projects_its_cap() {
        let (v, t) = cuboid(DVec3::new(0.23, 0.31, -1.0), DVec3::new(0.67, 0.55, 1.0));
        let m = project(&v, &t, Slab::new(-0.1, 0.2));
        // Touched cells: x in [0.23, 0.67] → 2..=6, y in [0.31, 0.55] → 3..=5.
        expect_rect(&m, 2, 6, 3, 5);
    }

    #[test]
    fn slab_missing_the_solid_is_empty() {
        let (v, t) = cuboid(DVec3::new(0.23, 0.31, -1.0), DVec3::new(0.67, 0.55, 1.0));
        let mut p = SlabProjector::on_grid(grid10(), Slab::new(1.01, 1.5));
        p.add_solid(&v, &t).unwrap();
        assert_eq!(p.stats().solids_rejected, 1);
        assert_eq!(p.finish_mask().0.count(), 0);
        assert_eq!(project(&v, &t, Slab::new(-3.0, -1.0001)).count(), 0);
    }

    #[test]
    fn face_exactly_on_the_slab_boundary_projects_the_face() {
        // The box's top face lies exactly on the slab's lower plane: solid ∩ slab is that face.
        let (v, t) = cuboid(DVec3::new(0.23, 0.31, -1.0), DVec3::new(0.67, 0.55, 0.25));
        expect_rect(&project(&v, &t, Slab::new(0.25, 0.5)), 2, 6, 3, 5);
        // And exactly on the upper plane.
        let (v, t) = cuboid(DVec3::new(0.23, 0.31, 0.5), DVec3::new(0.67, 0.55, 0.9));
        expect_rect(&project(&v, &t, Slab::new(0.25, 0.5)), 2, 6, 3, 5);
    }

    #[test]
    fn vertical_face_on_the_slab_boundary() {
        // A box standing on its side: its face x = 0.45 is perpendicular to the grasp plane and its
        // vertex z-coordinates coincide with both slab planes.
        let (v, t) = cuboid(DVec3::new(0.15, 0.15, 0.1), DVec3::new(0.45, 0.85, 0.4));
        expect_rect(&project(&v, &t, Slab::new(0.1, 0.4)), 1, 4, 1, 8);
        expect_rect(&project(&v, &t, Slab::new(0.4, 0.7)), 1, 4, 1, 8);
        assert_eq!(project(&v, &t, Slab::new(0.41, 0.7)).count(), 0);
    }

    #[test]
    fn bad_vertex_index_is_an_error() {
        let (v, mut t) = cuboid(DVec3::ZERO, DVec3::ONE);
        t[3][1] = 99;
        let mut p = SlabProjector::on_grid(grid10(), Slab::new(0.0, 0.5));
        let e = p.add_solid(&v, &t).unwrap_err();
        assert!(matches!(
            e,
            ProjectionError::VertexIndex {
                triangle: 3,
                index: 99,
                ..
            }
        ));
    }
}
