//! Load + plan against the part's triangle count: a scanned 5 × 7.5 × 5 cm box (`k × k` quads
//! per side, every vertex moved by up to ±0.1 mm, as `handey-scene`'s intake bench) of about
//! 1k, 5k and 20k triangles, written as an OBJ file and planned in the Figure 6 scene (its
//! obstacles, the PUMA 560 and its orientation-range table, no complete motion: `handey plan
//! --no-motion`). Each sample loads the scene (mesh intake, planar patches, feature pairs) and
//! plans. `RAYON_NUM_THREADS=1 cargo bench -p handey-planner --bench scale`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::sync::OnceLock;

use handey_kinematics::{Robot, Table, TableSettings};
use handey_planner::{ArmInputs, PlanOptions, Planner, tool_spec};
use handey_scene::Scene;

fn main() {
    divan::main();
}

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The scanned box's OBJ text with `k × k` quads per side (12·k² triangles).
fn scanned_box_obj(k: usize) -> String {
    let size = [0.05, 0.075, 0.05];
    let mut state = 7u64;
    let mut noise = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let mut index = std::collections::BTreeMap::new();
    let mut vertices = String::new();
    let mut faces = String::new();
    let mut count = 0usize;
    for (axis, u, v) in [(0usize, 1usize, 2usize), (1, 2, 0), (2, 0, 1)] {
        for side in [0usize, k] {
            for i in 0..k {
                for j in 0..k {
                    let mut quad = [(0, 0), (1, 0), (1, 1), (0, 1)].map(|(di, dj)| {
                        let mut p = [0usize; 3];
                        p[axis] = side;
                        p[u] = i + di;
                        p[v] = j + dj;
                        *index.entry(p).or_insert_with(|| {
                            let q: Vec<f64> = (0..3)
                                .map(|c| (p[c] as f64 / k as f64 - 0.5) * size[c] + noise() * 1e-4)
                                .collect();
                            vertices.push_str(&format!("v {} {} {}\n", q[0], q[1], q[2]));
                            count += 1;
                            count
                        })
                    });
                    if side == 0 {
                        quad.reverse();
                    }
                    faces.push_str(&format!("f {} {} {}\n", quad[0], quad[1], quad[2]));
                    faces.push_str(&format!("f {} {} {}\n", quad[0], quad[2], quad[3]));
                }
            }
        }
    }
    vertices + &faces
}

/// The Figure 6 scene with the scanned box of about `triangles` triangles as the part, written
/// to a folder of the target directory; returns the scene file.
fn scene_file(triangles: usize) -> PathBuf {
    let k = ((triangles as f64 / 12.0).sqrt().round() as usize).max(1);
    let dir = root().join(format!("target/handey-bench-scale/{triangles}"));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = dir.join("box.obj");
    std::fs::write(&mesh, scanned_box_obj(k)).unwrap();
    let fixtures = root().join("fixtures");
    let text = std::fs::read_to_string(fixtures.join("scenes/fig6-sample.ron"))
        .unwrap()
        .replace("\"../", &format!("\"{}/", fixtures.display()))
        .replace(
            &format!("File(\"{}/meshes/l-block.obj\")", fixtures.display()),
            &format!("File(\"{}\")", mesh.display()),
        )
        .replace("(0.42, 0.15, -0.4)", "(0.42, 0.15, -0.375)")
        .replace("(0.52, -0.12, -0.4)", "(0.52, -0.12, -0.375)");
    let path = dir.join("scene.ron");
    std::fs::write(&path, text).unwrap();
    path
}

struct Arm {
    robot: Robot,
    table: Table,
}

fn arm(scene: &Scene) -> &'static Arm {
    static A: OnceLock<Arm> = OnceLock::new();
    A.get_or_init(|| {
        let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
        let tool = tool_spec(&scene.gripper, "fig6-sample");
        let settings = TableSettings::default();
        let dir = root().join("target/handey-bench-tables");
        let path = handey_kinematics::default_table_path(&dir, &robot, &tool, &settings);
        let table = Table::load_or_build(&path, &robot, &tool, &settings, |_| {}).unwrap();
        Arm { robot, table }
    })
}

/// Load the scene and plan the grasp with the robot (no complete motion).
#[divan::bench(sample_count = 5, args = [1_000, 5_000, 20_000])]
fn load_and_plan_scanned_box(bencher: divan::Bencher, triangles: usize) {
    let path = scene_file(triangles);
    let a = arm(&Scene::load(&path).unwrap());
    let options = PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    };
    bencher.bench(|| {
        let scene = Scene::load(&path).unwrap();
        let inputs = ArmInputs {
            robot: &a.robot,
            table: Some(&a.table),
            arm_collisions: true,
        };
        let outcome = Planner::new(&scene, Some(inputs), options).plan().unwrap();
        assert!(outcome.plan.is_some());
        outcome.pairs.len()
    });
}

/// Load the scene only (mesh intake, planar patches, feature pairs).
#[divan::bench(sample_count = 5, args = [1_000, 5_000, 20_000])]
fn load_scanned_box(bencher: divan::Bencher, triangles: usize) {
    let path = scene_file(triangles);
    bencher.bench(|| Scene::load(&path).unwrap().feature_pairs.len());
}
