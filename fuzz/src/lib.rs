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
        let rot = if b.u8().is_multiple_of(2) {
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
    if let Ok(outcome) = planner.plan()
        && let Some(planned) = &outcome.plan
    {
        assert!(
            planned.verification.passed,
            "plan found but not verified:\n{text}"
        );
    }
}

/// The repository's `fixtures/` folder (absolute, so the targets run from any folder).
fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

/// The gripper parser and validator on arbitrary text (`Gripper::from_str_at`, the reader of
/// `gripper: File(...)` and `--gripper`): never panics; a gripper it accepts passes its own
/// validation again and has finite, ordered part boxes at every opening, a finite tool
/// transform and a fingerprint.
pub fn gripper_from_str(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz-gripper.ron");
    let Ok(g) = handey_scene::Gripper::from_str_at(text, path) else {
        return;
    };
    assert!(g.validate(path).is_ok(), "accepted, then refused: {text}");
    for opening in [0.0, g.max_opening * 0.5, g.max_opening] {
        for part in [
            handey_scene::GripperPart::FingerPos,
            handey_scene::GripperPart::FingerNeg,
            handey_scene::GripperPart::Body,
            handey_scene::GripperPart::Flange,
        ] {
            let b = g.part_box(part, opening);
            let (lo, hi) = (b.min(), b.max());
            assert!(
                lo.is_finite() && hi.is_finite() && lo.cmple(hi).all(),
                "{part:?} at {opening}: {lo:?} .. {hi:?} for {text}"
            );
        }
    }
    assert!(g.inscribed_radius().is_finite() && g.circumscribed_radius().is_finite());
    assert!(g.pose_flange_gripper().is_finite());
    let _ = g.fits(g.max_opening * 0.5);
    assert!(!g.fingerprint().is_empty());
}

/// The URDF reader on arbitrary text (`Chain::from_urdf_str_with`, then `derive_opw` and
/// `Robot::new` on what it accepts, as `Robot::load` does; meshes resolve under
/// `fixtures/robots/`, `package://` through that folder, no `ROS_PACKAGE_PATH`): never panics;
/// an accepted chain has six joints with finite limits, lower below upper.
pub fn urdf_from_str(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let robots = fixtures().join("robots");
    let options = handey_kinematics::UrdfOptions {
        package_path: vec![robots.clone()],
        ros_package_path: None,
        tip_link: None,
    };
    let Ok(chain) =
        handey_kinematics::Chain::from_urdf_str_with(text, "fuzz.urdf", Some(&robots), &options)
    else {
        return;
    };
    let limits = chain.joint_limits();
    for i in 0..6 {
        let (lo, hi) = (limits.lower[i], limits.upper[i]);
        assert!(
            lo.is_finite() && hi.is_finite() && lo < hi,
            "joint {i}: [{lo}, {hi}]"
        );
    }
    let _ = chain.fk(&[0.0; 6]);
    let _ = chain.fk(&limits.upper);
    let Ok(derived) = handey_kinematics::derive_opw(&chain) else {
        return;
    };
    let Ok(robot) = handey_kinematics::Robot::new(chain, derived.parameters, "derived") else {
        return;
    };
    let pose = robot.chain().fk(&[0.1, -0.2, 0.3, 0.4, 0.5, 0.6]);
    let _ = robot.ik(&pose);
    let _ = handey_kinematics::TableRegion::of(&robot, &glam::DAffine3::IDENTITY);
}

/// What the table target loads against: the PUMA 560, a tool, and the bytes of a small table
/// built for them.
struct TableReference {
    robot: handey_kinematics::Robot,
    tool: handey_kinematics::ToolSpec,
    header: handey_kinematics::TableHeader,
    file: Vec<u8>,
}

fn table_reference() -> &'static TableReference {
    static REFERENCE: std::sync::OnceLock<TableReference> = std::sync::OnceLock::new();
    REFERENCE.get_or_init(|| {
        let robot =
            handey_kinematics::Robot::from_urdf_file(fixtures().join("robots/puma560.urdf"))
                .unwrap();
        let tool = handey_kinematics::ToolSpec {
            name: "fuzz-gripper".into(),
            fingerprint: "0123456789abcdef".into(),
            source: "fuzz".into(),
            pose_flange_gripper: glam::DAffine3::from_translation(glam::DVec3::new(
                0.0, 0.0, 0.08,
            )),
        };
        let settings = handey_kinematics::TableSettings {
            cell: 0.5,
            normals: 6,
            theta_bins: 8,
            refine: 0,
        };
        let table = handey_kinematics::Table::build(&robot, &tool, &settings, |_| {}).unwrap();
        let path = mesh_dir().join("reference.table");
        table.save(&path).unwrap();
        let file = std::fs::read(&path).unwrap();
        // The header as saved (the built table's own has no body hash yet).
        let rest = &file[TABLE_MAGIC.len()..];
        let sep = rest
            .windows(TABLE_BODY_SEPARATOR.len())
            .position(|w| w == TABLE_BODY_SEPARATOR)
            .unwrap();
        let header = ron::from_str(std::str::from_utf8(&rest[..sep]).unwrap()).unwrap();
        TableReference {
            robot,
            tool,
            header,
            file,
        }
    })
}

const TABLE_MAGIC: &[u8] = b"HANDEY-ORIENTATION-RANGE-TABLE\n";
const TABLE_BODY_SEPARATOR: &[u8] = b"\n%%BODY%%\n";

/// The table body hash (as `crates/kinematics/src/table.rs` computes it: FNV-1a over
/// little-endian 8-byte words, the tail zero-padded, xor the length), so that a forged body
/// gets past the hash check to the layout checks.
pub fn table_body_hash(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for c in bytes.chunks(8) {
        let mut w = [0u8; 8];
        w[..c.len()].copy_from_slice(c);
        hash ^= u64::from_le_bytes(w);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash ^ bytes.len() as u64
}

/// The table header's identity hash (as `table.rs` computes it) for other settings, so that
/// forged settings get past the identity check to the settings and layout checks.
pub fn table_identity_hash(
    header: &handey_kinematics::TableHeader,
    robot: &handey_kinematics::Robot,
    tool: &handey_kinematics::ToolSpec,
    settings: &handey_kinematics::TableSettings,
) -> String {
    let t = tool.pose_flange_gripper;
    let text = format!(
        "v{}|{:016x}|{}|{:?}|{:?}|{:?}|{:?}|{}",
        handey_kinematics::TABLE_FORMAT_VERSION,
        robot.fingerprint(),
        tool.fingerprint,
        t.matrix3.to_cols_array(),
        t.translation.to_array(),
        settings,
        header.region,
        header.reference_axis_rule
    );
    format!("{:016x}", handey_kinematics::fnv1a(text.as_bytes()))
}

/// A table file from a header and a body, the body hash set.
fn table_file_bytes(header: &handey_kinematics::TableHeader, body: &[u8]) -> Vec<u8> {
    let mut header = header.clone();
    header.body_hash = format!("{:016x}", table_body_hash(body));
    let text = ron::to_string(&header).unwrap();
    [TABLE_MAGIC, text.as_bytes(), TABLE_BODY_SEPARATOR, body].concat()
}

/// The reference table's header and body as they are in its file.
pub fn table_reference_parts() -> (String, Vec<u8>) {
    let file = &table_reference().file;
    let rest = &file[TABLE_MAGIC.len()..];
    let sep = rest
        .windows(TABLE_BODY_SEPARATOR.len())
        .position(|w| w == TABLE_BODY_SEPARATOR)
        .unwrap();
    (
        String::from_utf8(rest[..sep].to_vec()).unwrap(),
        rest[sep + TABLE_BODY_SEPARATOR.len()..].to_vec(),
    )
}

/// Checks that this crate's copies of the table hashes still agree with `table.rs` (the
/// reference table's own header): a forged table must be refused for its layout, not its
/// hashes.
pub fn table_hashes_agree() -> bool {
    let r = table_reference();
    let (_, body) = table_reference_parts();
    r.header.body_hash == format!("{:016x}", table_body_hash(&body))
        && r.header.hash == table_identity_hash(&r.header, &r.robot, &r.tool, &r.header.settings)
}

/// The table-file loader (`Table::load` against the PUMA 560 and a fixed tool) on files made
/// from the bytes; the first byte chooses:
/// - 0: the bytes as the whole file;
/// - 1: the reference table with bytes xor-ed in at chosen offsets (header or body);
/// - 2: the reference header, the bytes as the body, the body hash fixed;
/// - 3: settings from the bytes (identity hash fixed) and a body built from the bytes with a
///   consistent layout (per entry, runs over the θ bins with arbitrary sure/never masks).
///
/// Never panics; a table it accepts answers queries over the reach without panicking.
pub fn table_file(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let r = table_reference();
    let bytes = match mode % 4 {
        0 => rest.to_vec(),
        1 => {
            let mut file = r.file.clone();
            let mut b = Bytes { data: rest };
            while !b.is_empty() {
                let at = usize::from(b.u16()) % file.len();
                file[at] ^= b.u8();
            }
            file
        }
        2 => table_file_bytes(&r.header, rest),
        _ => {
            let mut b = Bytes { data: rest };
            let cells = [0.5, 0.3, 2.0, 0.005, 0.0049, 1e-300, f64::NAN, 0.75];
            let settings = handey_kinematics::TableSettings {
                cell: cells[usize::from(b.u8() % 8)],
                normals: u32::from(b.u8() % 16),
                theta_bins: [8, 4, 3, 16, 1025, 0, 12, 1][usize::from(b.u8() % 8)],
                refine: u32::from(b.u8() % 6),
            };
            let mut header = r.header.clone();
            header.hash = table_identity_hash(&header, &r.robot, &r.tool, &settings);
            header.settings = settings.clone();
            let region = header.region;
            let [nr, nz] = settings.dims(&region);
            let entries = nr.saturating_mul(nz).saturating_mul(settings.normals as usize);
            let bins = settings.theta_bins;
            let mut body = Vec::new();
            if entries <= 4096 && bins > 0 {
                let mut starts = vec![0u32];
                let mut runs = Vec::new();
                for _ in 0..entries {
                    let mut left = bins;
                    while left > 0 {
                        let len = (u32::from(b.u8()) % left.min(8)) + 1;
                        let len = if b.is_empty() { left } else { len };
                        let sure = u32::from(b.u8());
                        let never = u32::from(b.u8());
                        runs.push(sure | (never << 8) | ((len - 1) << 16));
                        left -= len;
                    }
                    starts.push(runs.len() as u32);
                }
                let words = [starts.len() as u32, runs.len() as u32]
                    .into_iter()
                    .chain(starts)
                    .chain(runs);
                for w in words {
                    body.extend_from_slice(&w.to_le_bytes());
                }
            } else {
                body = b.data.to_vec();
            }
            table_file_bytes(&header, &body)
        }
    };
    let path = mesh_dir().join("fuzz.table");
    if std::fs::write(&path, &bytes).is_err() {
        return;
    }
    let Ok(table) = handey_kinematics::Table::load(&path, &r.robot, &r.tool, None) else {
        return;
    };
    // Queries over the reach: grasp planes through points at a few radii and heights, turned
    // about a few axes.
    for (k, (radius, z)) in [(0.4, 0.2), (0.7, -0.1), (0.2, 0.9), (1.5, 0.0)]
        .into_iter()
        .enumerate()
    {
        let axis = glam::DVec3::new(1.0, k as f64, 0.5).normalize();
        let rot = glam::DMat3::from_axis_angle(axis, 0.7 * k as f64);
        let frame = glam::DAffine3::from_mat3_translation(rot, glam::DVec3::new(radius, 0.1, z));
        let plane =
            handey_kinematics::GraspPlaneReach::new(&r.robot, frame, &r.tool.pose_flange_gripper);
        let _ = table.reach(&plane, [-0.02, 0.02], [-0.01, 0.01], [0.0, 0.5]);
        let _ = table.reach(&plane, [0.0, 0.0], [0.0, 0.0], [-7.0, 7.0]);
    }
}
