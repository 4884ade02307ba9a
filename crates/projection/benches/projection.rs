//! Benchmark of the whole projection step (all four parts, pickup and putdown, candidates) for the
//! Figure 6 sample at 2 mm cells; the paper spent over 10 s here, the target is ≤ 1 ms.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::Path;

use divan::{Bencher, black_box};
use glam::DAffine3;
use handey_projection::{PlacedSolid, Slab, project, project_phase};
use handey_scene::Scene;

fn main() {
    divan::main();
}

/// fixtures/scenes/fig6-sample.ron if present, else this crate's equivalent; at 2 mm cells.
fn fig6() -> Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sample = root.join("../../fixtures/scenes/fig6-sample.ron");
    let path = if sample.is_file() {
        sample
    } else {
        root.join("tests/data/fig6-equivalent.ron")
    };
    let mut scene = Scene::load(&path).unwrap();
    scene.resolution.cell = 0.002;
    scene
}

/// Everything: window, 4 parts × 2 phases of obstacles, features and candidate regions.
#[divan::bench]
fn whole_projection_step(bencher: Bencher) {
    let scene = fig6();
    let pair = scene.best_feature_pair().unwrap().clone();
    bencher.bench(|| project(black_box(&scene), black_box(&pair)).unwrap());
}

/// Only the obstacle projections (4 parts × 2 phases), meshes prepared once.
#[divan::bench]
fn obstacles_only(bencher: Bencher) {
    let scene = fig6();
    let pair = scene.best_feature_pair().unwrap().clone();
    let p = project(&scene, &pair).unwrap();
    let tris = |s: &handey_scene::Polyhedron| -> Vec<[u32; 3]> {
        s.triangles().iter().map(|t| t.map(|i| i as u32)).collect()
    };
    let obstacle_tris: Vec<_> = scene.obstacles.iter().map(|o| tris(&o.solid)).collect();
    let part_tris = tris(&scene.part.solid);
    let phase_solids = |pose_world_part: DAffine3| -> Vec<PlacedSolid<'_>> {
        let mut v: Vec<PlacedSolid<'_>> = scene
            .obstacles
            .iter()
            .zip(&obstacle_tris)
            .map(|(o, t)| PlacedSolid {
                name: &o.name,
                vertices: o.solid.vertices(),
                triangles: t,
                pose_world_solid: o.pose_world_object.to_affine(),
            })
            .collect();
        v.push(PlacedSolid {
            name: "part",
            vertices: scene.part.solid.vertices(),
            triangles: &part_tris,
            pose_world_solid: pose_world_part,
        });
        v
    };
    let pickup = scene.part.pickup.to_affine();
    let putdown = scene.part.putdown.to_affine();
    let phases = [
        (
            phase_solids(pickup),
            (pickup * p.pose_object_grasp).inverse(),
        ),
        (
            phase_solids(putdown),
            (putdown * p.pose_object_grasp).inverse(),
        ),
    ];
    let slabs = p.slabs.map(|(a, b)| Slab::new(a, b));
    bencher.bench(|| {
        for (solids, pose_grasp_world) in &phases {
            black_box(project_phase(solids, pose_grasp_world, &slabs, &p.frame).unwrap());
        }
    });
}
