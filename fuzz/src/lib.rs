//! Bodies of handey's fuzz targets, shared by the cargo-fuzz binaries (`fuzz_targets/*.rs`) and
//! the bounded random loop in `tests/random.rs` (for machines without cargo-fuzz).
//!
//! Every body takes arbitrary bytes, must never panic, and checks what it can against a simple
//! reference (the dense bitmaps of `handey_scanline::dense`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use handey_scanline::dense::Bitmap;
use handey_scanline::{
    Coverage, CspaceSlice, Frame, Polygon, Region, RegionBuilder, Shape, cspace_obstacle, rasterize,
};
use handey_scene::Scene;

/// A little reader over the fuzz input: every getter returns a default once the bytes run out.
struct Bytes<'a> {
    data: &'a [u8],
}

impl<'a> Bytes<'a> {
    fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((b, rest)) => {
                self.data = rest;
                *b
            }
            None => 0,
        }
    }
    fn u16(&mut self) -> u16 {
        u16::from(self.u8()) | (u16::from(self.u8()) << 8)
    }
    fn f64_raw(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.u8();
        }
        f64::from_le_bytes(b)
    }
    fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

/// The scene parser and validator on arbitrary text: never panics; a loaded scene has at least
/// one feature pair and a resolution within the documented limits.
pub fn scene_from_str(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scene) = Scene::from_str(text, Path::new("../fixtures/scenes/fuzz.ron")) {
        assert!(!scene.feature_pairs.is_empty());
        let r = scene.resolution;
        assert!((handey_scene::MIN_CELL..=handey_scene::MAX_CELL).contains(&r.cell));
        assert!((1..=handey_scene::MAX_THETA_SLICES).contains(&r.theta_slices));
    }
}

fn mesh_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("handey-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&d);
    d
}

/// The mesh loaders (OBJ through tobj, STL through stl_io, then welding, coplanar merging and
/// polyhedron validation) on arbitrary file bytes, through a scene whose part is
/// `File("part.obj")` or `File("part.stl")` (the first byte chooses). Never panics.
pub fn mesh_file(data: &[u8]) {
    let Some((&kind, bytes)) = data.split_first() else {
        return;
    };
    let ext = if kind & 1 == 0 { "obj" } else { "stl" };
    let dir = mesh_dir();
    let mesh = dir.join(format!("part.{ext}"));
    if std::fs::write(&mesh, bytes).is_err() {
        return;
    }
    let scene = format!(
        r#"Scene(
    name: "fuzz",
    part: (name: "part", shape: File("part.{ext}"), pickup: (translation: (0.5, 0.0, 0.0)), putdown: (translation: (0.5, 0.1, 0.0))),
    robot: (urdf: "part.{ext}"),
    gripper: Inline(Gripper(finger: (thickness: 0.008, width: 0.012, length: 0.03), body: (0.10, 0.04, 0.05),
        flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008)),
    resolution: (cell: 0.002, theta_slices: 16),
)"#
    );
    let _ = Scene::from_str(&scene, dir.join("scene.ron"));
}

/// Polygon rasterisation on arbitrary rings and frames. Raw `f64` inputs must give `Ok` or
/// `Err`, never a panic; inputs on a lattice of 1/16 cell (exact in binary) must equal the dense
/// per-cell reference for both coverages, and the conservative region must contain the
/// cell-centre one.
pub fn rasterize_target(data: &[u8]) {
    let mut b = Bytes { data };
    let mode = b.u8();
    let width = u32::from(b.u8() % 64) + 1;
    let height = u32::from(b.u8() % 64) + 1;
    if mode & 1 == 0 {
        // Raw floats anywhere: only "no panic, result on the frame's grid".
        let origin = [b.f64_raw(), b.f64_raw()];
        let cell = b.f64_raw();
        let mut rings = Vec::new();
        while !b.is_empty() && rings.len() < 4 {
            let n = usize::from(b.u8() % 12);
            rings.push((0..n).map(|_| [b.f64_raw(), b.f64_raw()]).collect());
        }
        let Ok(frame) = Frame::new(origin, cell, width, height) else {
            return;
        };
        let poly = Polygon::new(rings);
        for coverage in [Coverage::CellCentre, Coverage::Conservative] {
            if let Ok(r) = rasterize(&poly, &frame, coverage) {
                assert_eq!((r.width(), r.height()), (width, height));
            }
        }
        return;
    }
    let q = |v: u8| (f64::from(v) - 64.0) / 16.0;
    let cell = [1.0, 0.5, 0.25, 2.0][usize::from(mode >> 1) % 4];
    let origin = [q(b.u8()) * cell, q(b.u8()) * cell];
    let mut rings = Vec::new();
    while !b.is_empty() && rings.len() < 3 {
        let n = usize::from(b.u8() % 10);
        rings.push(
            (0..n)
                .map(|_| [q(b.u8()) * cell * 4.0, q(b.u8()) * cell * 4.0])
                .collect(),
        );
    }
    let frame = Frame::new(origin, cell, width, height).unwrap();
    let poly = Polygon::new(rings);
    let mut got = Vec::new();
    for coverage in [Coverage::CellCentre, Coverage::Conservative] {
        let r = rasterize(&poly, &frame, coverage).unwrap();
        let reference = Bitmap::rasterize(std::slice::from_ref(&poly), &frame, coverage).unwrap();
        // On this dyadic lattice every crossing is exact: both coverages must equal the
        // reference cell for cell, boundary ties (an edge exactly through a corner or along a
        // side) included.
        assert_eq!(
            Bitmap::from_region(&r),
            reference,
            "{coverage:?} of {poly:?} on {frame:?}"
        );
        got.push(r);
    }
    assert!(got[0].difference(&got[1]).is_empty());
}

fn region_from(b: &mut Bytes<'_>, width: u32, height: u32, runs: usize) -> Region {
    let mut rb = RegionBuilder::new(width, height);
    for _ in 0..runs {
        let j = i64::from(b.u8()) % (i64::from(height) + 2) - 1;
        let s = i64::from(b.u8()) % (i64::from(width) + 4) - 2;
        let len = i64::from(b.u8() % 32);
        rb.push(j, s, s + len);
    }
    rb.build()
}

/// The C-space obstacle of an arbitrary shape among arbitrary obstacles: [`cspace_obstacle`] and
/// a [`CspaceSlice`] accumulating the same pair twice (plus a region) must equal the dense
/// brute force `p set iff some shape cell q has an obstacle at p + q`.
pub fn cspace_slice(data: &[u8]) {
    let mut b = Bytes { data };
    let width = u32::from(b.u16() % 300) + 1;
    let height = u32::from(b.u8() % 80) + 1;
    let nruns = usize::from(b.u8() % 64);
    let obstacles = region_from(&mut b, width, height, nruns);
    let ncells = usize::from(b.u8() % 48);
    let cells: Vec<(i32, i32)> = (0..ncells)
        .map(|_| {
            let dx = i32::from(b.u8() as i8);
            let dy = i32::from(b.u8() as i8) / 2;
            (dx, dy)
        })
        .collect();
    let shape = Shape::from_offsets(&cells);
    let (got, _) = cspace_obstacle(&obstacles, &shape);
    let reference = Bitmap::from_region(&obstacles).cspace(&shape);
    assert_eq!(Bitmap::from_region(&got), reference, "cspace_obstacle");

    let extra = region_from(&mut b, width, height, 4);
    let mut slice = CspaceSlice::new(width, height);
    slice.add_obstacle(&obstacles, &shape);
    slice.add_region(&extra);
    slice.add_obstacle(&obstacles, &shape);
    let acc = slice.finish();
    let expected = reference.union(&Bitmap::from_region(&extra));
    assert_eq!(Bitmap::from_region(&acc), expected, "CspaceSlice");
}

/// The whole gripper-only planner on small random scenes built from the bytes (a box, wedge or
/// prism part with random poses, up to three box obstacles near it, a table, a coarse
/// resolution): never panics, and a plan it reports as found passed its verification.
pub fn plan_gripper_only(data: &[u8]) {
    let mut b = Bytes { data };
    let size = |b: &mut Bytes<'_>| 0.01 + f64::from(b.u8()) / 255.0 * 0.07;
    let coord = |b: &mut Bytes<'_>, span: f64| (f64::from(b.u8()) / 255.0 - 0.5) * span;
    let angle = |b: &mut Bytes<'_>| f64::from(b.u8()) / 255.0 * std::f64::consts::TAU;
    let shape = match b.u8() % 3 {
        0 => format!(
            "Box(size: ({}, {}, {}))",
            size(&mut b),
            size(&mut b),
            size(&mut b)
        ),
        1 => format!(
            "Wedge(size: ({}, {}, {}))",
            size(&mut b),
            size(&mut b),
            size(&mut b)
        ),
        _ => {
            let (w, h, t) = (size(&mut b), size(&mut b), size(&mut b) * 0.5);
            format!(
                "Prism(profile: [({}, 0.0), ({}, 0.0), ({}, {t}), ({}, {t}), ({}, {h}), ({}, {h})], depth: {})",
                -w / 2.0,
                w / 2.0,
                w / 2.0,
                t / 2.0,
                t / 2.0,
                -w / 2.0,
                size(&mut b)
            )
        }
    };
    let pose = |b: &mut Bytes<'_>| {
        let rot = if b.u8() % 2 == 0 {
            "Rpy(0.0, 0.0, 0.0)".to_string()
        } else {
            format!("Rpy({}, {}, {})", angle(b), angle(b), angle(b))
        };
        format!(
            "(translation: ({}, {}, {}), rotation: {rot})",
            0.5 + coord(b, 0.3),
            coord(b, 0.6),
            -0.35 + coord(b, 0.1)
        )
    };
    let pickup = pose(&mut b);
    let putdown = pose(&mut b);
    let mut obstacles = String::from(
        "(name: \"table\", role: Table, shape: Box(size: (0.7, 0.9, 0.05)), pose: (translation: (0.55, 0.0, -0.425))),",
    );
    for k in 0..(b.u8() % 4) {
        let (x, y, z) = (size(&mut b), size(&mut b), size(&mut b));
        let p = pose(&mut b);
        obstacles.push_str(&format!(
            "(name: \"o{k}\", shape: Box(size: ({x}, {y}, {z})), pose: {p}),"
        ));
    }
    let cell = [0.002, 0.003, 0.004, 0.005][usize::from(b.u8() % 4)];
    let slices = [4, 8, 16, 24][usize::from(b.u8() % 4)];
    let text = format!(
        r#"Scene(
    name: "fuzz",
    part: (name: "part", shape: {shape}, pickup: {pickup}, putdown: {putdown}),
    obstacles: [{obstacles}],
    robot: (urdf: "../robots/puma560.urdf"),
    gripper: Inline(Gripper(finger: (thickness: 0.008, width: 0.012, length: 0.03), body: (0.10, 0.04, 0.05),
        flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008)),
    resolution: (cell: {cell}, theta_slices: {slices}),
)"#
    );
    let Ok(scene) = Scene::from_str(&text, Path::new("../fixtures/scenes/fuzz.ron")) else {
        return;
    };
    let planner =
        handey_planner::Planner::new(&scene, None, handey_planner::PlanOptions::default());
    if let Ok(outcome) = planner.plan() {
        let r = &outcome.report;
        if r.feasible {
            assert!(
                r.verification.as_ref().is_some_and(|v| v.passed),
                "plan found but not verified:\n{text}"
            );
        }
    }
}
