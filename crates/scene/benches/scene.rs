//! Benchmarks: loading the fixture scenes and enumerating feature pairs.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::{Path, PathBuf};

use handey_scene::{Gripper, Polyhedron, Scene, enumerate_feature_pairs};

fn main() {
    divan::main();
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

/// Parse and validate every fixture scene (meshes, gripper file and feature pairs included).
#[divan::bench(args = ["fig1-stability", "fig4-departure", "fig6-sample"])]
fn load_scene(name: &str) -> Scene {
    Scene::load(fixtures().join("scenes").join(format!("{name}.ron"))).unwrap()
}

/// Feature-pair enumeration on a non-convex 40-sided comb prism (20 teeth).
#[divan::bench]
fn enumerate_comb(bencher: divan::Bencher) {
    let mut profile = Vec::new();
    for i in 0..20 {
        let x = f64::from(i) * 0.004;
        profile.push([x, 0.02]);
        profile.push([x + 0.002, 0.02]);
    }
    // Teeth: up at even corners, then the base back along the bottom.
    let mut pts = Vec::new();
    for (k, p) in profile.iter().enumerate() {
        let z = if (k / 2) % 2 == 0 { 0.03 } else { 0.02 };
        pts.push([p[0], z]);
    }
    let last = pts.last().unwrap()[0];
    pts.push([last, 0.0]);
    pts.push([0.0, 0.0]);
    let comb = Polyhedron::prism(&pts, 0.03, Path::new("bench"), "comb").unwrap();
    let gripper = Gripper::load(&fixtures().join("grippers/parallel-jaw.ron")).unwrap();
    bencher.bench(|| enumerate_feature_pairs(divan::black_box(&comb), &gripper));
}
