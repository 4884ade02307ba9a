//! Integration tests of handey-projection on a Figure-6-like scene (tests/data/fig6-equivalent.ron)
//! and on the workspace's fixtures/scenes/fig6-sample.ron, and on parts from the mesh intake
//! (overlapping shells, a face with a hole).

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use glam::{DAffine3, DVec2, DVec3};
use handey_projection::{
    GraspPlaneProjection, PlacedSolid, Slab, part_polygon, part_slab, project, project_phase,
};
use handey_scanline::{Frame, Region};
use handey_scene::{GripperPart, Scene, pose_grasp_gripper};
use handey_world::affine_to_parry;
use parry3d_f64::math::Vector;
use parry3d_f64::query::{PointQuery, Ray, RayCast, intersection_test};
use parry3d_f64::shape::{Cuboid, TriMesh, TriMeshFlags};

fn scene(cell: f64) -> Scene {
    scene_at(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/fig6-equivalent.ron"
        ),
        cell,
    )
}

/// The workspace's Figure 6 sample problem.
fn fig6_sample(cell: f64) -> Scene {
    scene_at(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        ),
        cell,
    )
}

fn scene_at(path: &str, cell: f64) -> Scene {
    let mut scene = Scene::load(path).expect("fixture loads");
    scene.resolution.cell = cell;
    scene
}

/// An oriented parry trimesh (pseudo-normals, so point-inside tests work) of a polyhedron.
fn oriented(solid: &handey_scene::Polyhedron) -> TriMesh {
    let v = solid.vertices().iter().map(|p| vec(*p)).collect();
    let t = solid
        .triangles()
        .iter()
        .map(|t| t.map(|i| i as u32))
        .collect();
    TriMesh::with_flags(v, t, TriMeshFlags::ORIENTED).unwrap()
}

/// The scene's solids at one phase: (trimesh in its own frame, world ← solid).
fn solids_at(scene: &Scene, pose_world_part: DAffine3) -> Vec<(TriMesh, DAffine3)> {
    let mut v: Vec<(TriMesh, DAffine3)> = scene
        .obstacles
        .iter()
        .map(|o| (oriented(&o.solid), o.pose_world_object.to_affine()))
        .collect();
    v.push((oriented(&scene.part.solid), pose_world_part));
    v
}

fn vec(p: DVec3) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// Lower reference: cells whose centre segment along `n` through the slab hits a solid.
/// Upper reference: cells whose box `cell × slab` (in the grasp frame), grown by 0.1 µm so that
/// solids touching a slab plane exactly (the fixture's `block_left` touches the flange's slab) count
/// whichever way rounding goes, meets a solid.
fn references(
    solids: &[(TriMesh, DAffine3)],
    pose_world_grasp: DAffine3,
    frame: &Frame,
    slab: Slab,
) -> (Region, Region) {
    let (w, h) = (frame.width, frame.height);
    let mut lower = handey_scanline::RegionBuilder::new(w, h);
    let mut upper = handey_scanline::RegionBuilder::new(w, h);
    let n_world = pose_world_grasp.transform_vector3(DVec3::Z);
    let grow = 1e-7;
    let half = Vector::new(
        frame.cell / 2.0,
        frame.cell / 2.0,
        (slab.z1 - slab.z0) / 2.0,
    ) + Vector::splat(grow);
    let cuboid = Cuboid::new(half);
    for j in 0..i64::from(h) {
        for i in 0..i64::from(w) {
            let [x, y] = frame.cell_center(i, j);
            let start = pose_world_grasp.transform_point3(DVec3::new(x, y, slab.z0));
            let mid = DVec3::new(x, y, 0.5 * (slab.z0 + slab.z1));
            let box_pose = affine_to_parry(&(pose_world_grasp * DAffine3::from_translation(mid)));
            let mut hit_lower = false;
            let mut hit_upper = false;
            for (mesh, pose) in solids {
                let iso = affine_to_parry(pose);
                let ray = Ray::new(vec(start), vec(n_world));
                hit_lower |= mesh.contains_point(&iso, vec(start))
                    || mesh
                        .cast_ray(&iso, &ray, slab.z1 - slab.z0, false)
                        .is_some();
                hit_upper |= mesh.contains_point(&iso, vec(pose_world_grasp.transform_point3(mid)))
                    || intersection_test(&box_pose, &cuboid, &iso, mesh)
                        .unwrap()
                        .intersecting;
            }
            if hit_lower {
                lower.push_cell(i, j);
            }
            if hit_upper {
                upper.push_cell(i, j);
            }
        }
    }
    (lower.build(), upper.build())
}

// Every part's obstacles at both phases lie between the two parry references, on this crate's
// scene and on the workspace's fig6-sample.
#[test]
fn obstacles_lie_between_independent_references() {
    check_against_references(&scene(0.005));
}

#[test]
fn fig6_sample_obstacles_lie_between_independent_references() {
    check_against_references(&fig6_sample(0.004));
}

fn check_against_references(scene: &Scene) {
    let pair = scene.best_feature_pair().unwrap();
    let p = project(scene, pair).unwrap();
    for (name, pose_world_part, obstacles) in [
        ("pickup", scene.part.pickup.to_affine(), &p.pickup),
        ("putdown", scene.part.putdown.to_affine(), &p.putdown),
    ] {
        let solids = solids_at(scene, pose_world_part);
        let pose_world_grasp = pose_world_part * p.pose_object_grasp;
        for (k, part) in GripperPart::ALL.into_iter().enumerate() {
            let (z0, z1) = p.slabs[k];
            let (lower, upper) = references(&solids, pose_world_grasp, &p.frame, Slab::new(z0, z1));
            let got = obstacles.part(part);
            assert!(
                !lower.is_empty(),
                "{name} {part:?}: the fixture puts obstacles (the table at least) in every slab"
            );
            assert!(
                lower.difference(got).is_empty(),
                "{name} {part:?}: centre reference ⊄ projection"
            );
            let extra = got.difference(&upper);
            assert!(
                extra.is_empty(),
                "{name} {part:?}: projection ⊄ box reference at {:?}",
                extra.cells().take(10).collect::<Vec<_>>()
            );
        }
    }
}

// The fingers may touch the grasp faces: the part alone is no finger obstacle (the L faces are its
// extreme planes), but it is a body obstacle covering both features.
#[test]
fn part_alone_blocks_the_body_but_not_the_fingers() {
    let scene = scene(0.002);
    let pair = scene.best_feature_pair().unwrap();
    let p = project(&scene, pair).unwrap();
    let triangles: Vec<[u32; 3]> = scene
        .part
        .solid
        .triangles()
        .iter()
        .map(|t| t.map(|i| i as u32))
        .collect();
    let solid = PlacedSolid {
        name: "part",
        vertices: scene.part.solid.vertices(),
        triangles: &triangles,
        pose_world_solid: DAffine3::IDENTITY,
    };
    let slabs = p.slabs.map(|(a, b)| Slab::new(a, b));
    let (regions, _) =
        project_phase(&[solid], &p.pose_object_grasp.inverse(), &slabs, &p.frame).unwrap();
    assert!(regions[0].is_empty() && regions[1].is_empty());
    assert!(p.features.union.difference(&regions[2]).is_empty());
    assert!(p.features.union.difference(&regions[3]).is_empty());
    // Without the contact tolerance the faces themselves would be finger obstacles.
    let (z0, z1) = part_slab(&scene.gripper, GripperPart::FingerPos, pair.distance);
    let touching = [Slab::new(z0, z1); 4];
    let (regions, _) = project_phase(
        &[solid],
        &p.pose_object_grasp.inverse(),
        &touching,
        &p.frame,
    )
    .unwrap();
    assert!(p.features.face_a.difference(&regions[0]).is_empty());
}

// Pickup and putdown are projected separately in one shared window, and differ.
#[test]
fn phases_are_not_merged() {
    let scene = scene(0.002);
    let p = project(&scene, scene.best_feature_pair().unwrap()).unwrap();
    for k in 0..4 {
        assert!(p.pickup.per_part[k].width() == p.frame.width);
        assert!(p.putdown.per_part[k].height() == p.frame.height);
    }
    assert_ne!(p.pickup, p.putdown);
    assert_ne!(p.approach_candidates, p.departure_candidates);
}

/// Distance from `p` to a face's boundary (reference: every edge of every ring).
fn ring_distance(rings: &[Vec<DVec2>], p: DVec2) -> f64 {
    let mut d = f64::INFINITY;
    for ring in rings {
        let n = ring.len();
        for k in 0..n {
            let (a, b) = (ring[k], ring[(k + 1) % n]);
            let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            d = d.min((p - (a + t * (b - a))).length());
        }
    }
    d
}

/// Every point of a 7 × 7 lattice over the cell (corners included) passes `test`.
fn all_samples(frame: &Frame, i: i64, j: i64, test: impl Fn(DVec2) -> bool) -> bool {
    let h = frame.cell;
    let lo = DVec2::new(
        frame.origin[0] + i as f64 * h,
        frame.origin[1] + j as f64 * h,
    );
    (0..=6).all(|a| (0..=6).all(|b| test(lo + DVec2::new(f64::from(a), f64::from(b)) * h / 6.0)))
}

// Candidate regions against sampled exact references: every point of a claimed cell passes the
// circle test (0 unsound cells), and few cells whose samples all pass are left out.
#[test]
fn candidates_hold_for_every_point_of_their_cells() {
    let scene = scene(0.004);
    let pair = scene.best_feature_pair().unwrap();
    let p: GraspPlaneProjection = project(&scene, pair).unwrap();
    let frame = p.frame;
    let h = frame.cell;
    let r_in = scene.gripper.inscribed_radius();
    let r_circ = scene.gripper.circumscribed_radius();
    assert!(!p.grasp_candidates.is_empty());
    assert!(!p.approach_candidates.is_empty());
    let faces = [&pair.rings_a, &pair.rings_b];
    let grasp_ok = |q: DVec2| {
        faces
            .iter()
            .all(|f| handey_projection::point_in_ring(f, q) && ring_distance(f, q) >= r_in)
    };
    let cell_square_distance = |q: DVec2, i: i32, jj: i32| {
        let lo = DVec2::new(
            frame.origin[0] + f64::from(i) * h,
            frame.origin[1] + f64::from(jj) * h,
        );
        (lo - q)
            .max(q - lo - DVec2::splat(h))
            .max(DVec2::ZERO)
            .length()
    };
    let clear_ok = |obstacles: &Region, q: DVec2| {
        let faces_clear = faces
            .iter()
            .all(|f| !handey_projection::point_in_ring(f, q) && ring_distance(f, q) > r_circ);
        faces_clear
            && obstacles
                .runs()
                .all(|(jj, a, b)| (a..b).all(|i| cell_square_distance(q, i, jj) > r_circ))
    };
    let (mut missed, mut total) = (0usize, 0usize);
    for j in 0..i64::from(frame.height) {
        for i in 0..i64::from(frame.width) {
            let g = all_samples(&frame, i, j, grasp_ok);
            if p.grasp_candidates.contains(i, j) {
                assert!(g, "grasp cell {i},{j}: a point of it fails");
            }
            total += usize::from(g);
            missed += usize::from(g && !p.grasp_candidates.contains(i, j));
        }
    }
    assert_eq!(
        missed, 0,
        "grasp cells all of whose samples pass must be candidates ({total})"
    );
    for (region, obstacles) in [
        (&p.approach_candidates, p.pickup.fingers()),
        (&p.departure_candidates, p.putdown.fingers()),
    ] {
        let test = |q: DVec2| clear_ok(&obstacles, q);
        // Cells near the faces and obstacles decide the region; far ones are trivially clear.
        for j in (0..i64::from(frame.height)).step_by(2) {
            for i in (0..i64::from(frame.width)).step_by(2) {
                if region.contains(i, j) {
                    assert!(all_samples(&frame, i, j, test), "approach cell {i},{j}");
                }
            }
        }
        assert!(region.area() > 100);
    }
}

/// Distance from `p` to the segment `a b` (a point when `a == b`; reference).
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let l2 = (b - a).length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(b - a) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * (b - a))).length()
}

// Face-edge (fig2's wedge) and face-vertex (the tetrahedron) pairs: every point of a claimed
// grasp cell has its inscribed circle inside the face and meeting the edge or vertex, every
// cell all of whose samples pass is claimed (the faces are convex: the sampled lattice, corners
// included, decides), and every point of a claimed approach cell keeps the circumscribed
// circle clear of the face and of the edge or vertex.
#[test]
fn point_feature_candidates_hold_for_every_point_of_their_cells() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/scenes/");
    let mut seen = 0;
    for name in ["fig2-kinematics.ron", "tetrahedron-vertex.ron"] {
        let scene = scene_at(&format!("{root}{name}"), 0.002);
        let r_in = scene.gripper.inscribed_radius();
        let r_circ = scene.gripper.circumscribed_radius();
        for pair in scene
            .feature_pairs
            .iter()
            .filter(|p| p.kind() != "face-face")
        {
            let p = project(&scene, pair).unwrap();
            let frame = p.frame;
            let b = &pair.polygon_b;
            let (s0, s1) = (b[0], b[b.len() - 1]);
            let face = &pair.rings_a;
            let grasp_ok = |q: DVec2| {
                handey_projection::point_in_ring(face, q)
                    && ring_distance(face, q) >= r_in
                    && segment_distance(q, s0, s1) <= r_in
            };
            let clear_ok = |q: DVec2| {
                !handey_projection::point_in_ring(face, q)
                    && ring_distance(face, q) > r_circ
                    && segment_distance(q, s0, s1) > r_circ
            };
            let (mut total, mut missed) = (0usize, 0usize);
            for j in 0..i64::from(frame.height) {
                for i in 0..i64::from(frame.width) {
                    let g = all_samples(&frame, i, j, grasp_ok);
                    if p.grasp_candidates.contains(i, j) {
                        assert!(g, "{name} {}: grasp cell {i},{j}", pair.label());
                    }
                    total += usize::from(g);
                    missed += usize::from(g && !p.grasp_candidates.contains(i, j));
                    if p.approach_candidates.contains(i, j) && (i + j) % 3 == 0 {
                        assert!(
                            all_samples(&frame, i, j, clear_ok),
                            "{name}: approach cell {i},{j}"
                        );
                    }
                }
            }
            assert_eq!(missed, 0, "{name} {}: {total} cells pass", pair.label());
            // The edge's or vertex's cells are the second feature's region.
            assert!(!p.features.face_b.is_empty());
            seen += usize::from(total > 0);
        }
    }
    // The wedge's slope (its ridge and front edge project onto their faces' boundaries: no
    // cell) and the tetrahedron's four faces.
    assert_eq!(seen, 5);
}

// part_polygon and part_slab agree with the scene's gripper boxes placed by pose_grasp_gripper.
#[test]
fn footprints_and_slabs_match_the_gripper_boxes() {
    let scene = scene(0.002);
    let g = &scene.gripper;
    let d = 0.04;
    let pose = pose_grasp_gripper(0.0, 0.0, 0.0);
    for part in GripperPart::ALL {
        let b = g.part_box(part, g.approach_opening(d));
        let (lo, hi) = (b.min(), b.max());
        let corners: Vec<DVec3> = (0..8)
            .map(|k| {
                let c = DVec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                );
                pose.transform_point3(c)
            })
            .collect();
        let min = corners.iter().fold(DVec3::INFINITY, |a, c| a.min(*c));
        let max = corners.iter().fold(DVec3::NEG_INFINITY, |a, c| a.max(*c));
        let (plo, phi) = part_polygon(g, part).bbox().unwrap();
        assert!(
            (min.x - plo[0]).abs() < 1e-12 && (max.x - phi[0]).abs() < 1e-12,
            "{part:?} x"
        );
        assert!(
            (min.y - plo[1]).abs() < 1e-12 && (max.y - phi[1]).abs() < 1e-12,
            "{part:?} y"
        );
        let (z0, z1) = part_slab(g, part, d);
        assert!(
            z0 <= min.z + 1e-12 && max.z <= z1 + 1e-12,
            "{part:?} box inside its slab"
        );
        assert!(
            (max.z - z1).abs() < 1e-12 || (min.z - z0).abs() < 1e-12,
            "{part:?} slab tight"
        );
        if matches!(part, GripperPart::FingerPos | GripperPart::FingerNeg) {
            // The closed finger (opening d) is inside the slab too.
            let closed = g.part_box(part, d);
            let zs = [
                pose.transform_point3(closed.min()).z,
                pose.transform_point3(closed.max()).z,
            ];
            assert!(
                zs.iter().all(|z| *z >= z0 - 1e-12 && *z <= z1 + 1e-12),
                "{part:?} closed"
            );
        }
    }
}

/// A closed prism over the counter-clockwise polygon `profile` (star-shaped from `kernel`),
/// extruded over `w ∈ [-depth/2, depth/2]`, with the profile's `(a, b)` and the extrusion `w` mapped
/// to grasp coordinates `(u, v, n) = (w, a, b)`.
fn prism_grasp(profile: &[[f64; 2]], kernel: [f64; 2], depth: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let n = profile.len() as u32;
    let at = |p: [f64; 2], w: f64| DVec3::new(w, p[0], p[1]);
    let mut v: Vec<DVec3> = profile.iter().map(|p| at(*p, -depth / 2.0)).collect();
    v.extend(profile.iter().map(|p| at(*p, depth / 2.0)));
    v.push(at(kernel, -depth / 2.0));
    v.push(at(kernel, depth / 2.0));
    let mut t = Vec::new();
    for k in 0..n {
        let l = (k + 1) % n;
        t.extend([
            [k, l, n + l],
            [k, n + l, n + k],
            [2 * n, l, k],
            [2 * n + 1, n + k, n + l],
        ]);
    }
    (v, t)
}

// A T-shaped part grasped on its stem: the fingers' obstacle is exactly the bar's protrusion
// beyond the faces, the body's the whole T (compared with scanline's own conservative rasteriser).
#[test]
fn t_part_protrusions_block_the_fingers() {
    let (v, t) = prism_grasp(
        &[
            [-0.03, -0.01],
            [0.0, -0.01],
            [0.0, -0.03],
            [0.01, -0.03],
            [0.01, 0.03],
            [0.0, 0.03],
            [0.0, 0.01],
            [-0.03, 0.01],
        ],
        [0.005, 0.0],
        0.04,
    );
    let scene = scene(0.002);
    let g = &scene.gripper;
    let d = 0.02;
    let frame = handey_projection::window_frame(
        glam::DVec2::new(-0.02, -0.03),
        glam::DVec2::new(0.02, 0.01),
        handey_projection::WindowSpec {
            cell: 0.0023,
            reach: 0.01,
            margin: 0.0,
        },
    )
    .unwrap();
    let slab = |part| {
        let (z0, z1) = part_slab(g, part, d);
        match part {
            GripperPart::FingerPos => Slab::new(z0 + 1e-6, z1),
            GripperPart::FingerNeg => Slab::new(z0, z1 - 1e-6),
            _ => Slab::new(z0, z1),
        }
    };
    let conservative = |lo: [f64; 2], hi: [f64; 2]| {
        handey_scanline::rasterize(
            &handey_scanline::Polygon::rect(lo, hi),
            &frame,
            handey_scanline::Coverage::Conservative,
        )
        .unwrap()
    };
    let bar = conservative([-0.02, 0.0], [0.02, 0.01]);
    let whole = conservative([-0.02, -0.03], [0.02, 0.01]);
    for part in [GripperPart::FingerPos, GripperPart::FingerNeg] {
        let got = handey_projection::project_solid(&v, &t, slab(part), &frame).unwrap();
        assert_eq!(got, bar, "{part:?}");
    }
    let got = handey_projection::project_solid(&v, &t, slab(GripperPart::Body), &frame).unwrap();
    assert_eq!(got, whole);
}

/// A box `[lo, hi]` as 12 triangles, counter-clockwise from outside.
fn box_soup(lo: DVec3, hi: DVec3, base: usize) -> (Vec<DVec3>, Vec<Vec<usize>>) {
    let v: Vec<DVec3> = (0..8)
        .map(|i| {
            DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let mut f = Vec::new();
    for q in [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ] {
        f.push(vec![base + q[0], base + q[1], base + q[2]]);
        f.push(vec![base + q[0], base + q[2], base + q[3]]);
    }
    (v, f)
}

/// A part given as two overlapping closed boxes (as a convex decomposition writes it): where a
/// slab cuts through both, the region they share is an obstacle. Projected as one triangle soup
/// with even-odd caps it would be missed; projected shell by shell it is not.
#[test]
fn overlapping_shells_project_as_their_union() {
    let (mut v, mut f) = box_soup(DVec3::ZERO, DVec3::new(0.04, 0.066, 0.02), 0);
    let (v2, f2) = box_soup(DVec3::new(0.02, 0.0, 0.0), DVec3::new(0.06, 0.066, 0.02), 8);
    v.extend(v2);
    f.extend(f2);
    let (solid, _) = handey_scene::intake_mesh(
        &v,
        &f,
        &handey_scene::MeshIntake::default(),
        std::path::Path::new("two.obj"),
        "part",
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(solid.shells().len(), 2);
    let mut scene = fig6_sample(0.002);
    scene.part.solid = solid;
    // The ±y pair, 6.6 cm apart: the 6 cm flange slab cuts the part at y = 0.3 and 6.3 cm.
    let pair = handey_scene::enumerate_feature_pairs(&scene.part.solid, &scene.gripper)
        .into_iter()
        .find(|p| p.normal.y.abs() > 0.99)
        .unwrap();
    let p = project(&scene, &pair).unwrap();
    let flange = p.pickup.part(GripperPart::Flange);
    let frame = p.frame;
    // Every cell whose centre lies inside the part's footprint (x ∈ [0, 6], z ∈ [0, 2] cm),
    // one cell in from its border, is an obstacle of the flange.
    let (mut inside, mut missed) = (0, 0);
    for j in 0..frame.height as i64 {
        for i in 0..frame.width as i64 {
            let c = [
                frame.origin[0] + (i as f64 + 0.5) * frame.cell,
                frame.origin[1] + (j as f64 + 0.5) * frame.cell,
            ];
            let q = pair
                .frame
                .pose_object_grasp
                .transform_point3(DVec3::new(c[0], c[1], 0.0));
            let m = frame.cell;
            if q.x > m && q.x < 0.06 - m && q.z > m && q.z < 0.02 - m {
                inside += 1;
                if !flange.contains(i, j) {
                    missed += 1;
                }
            }
        }
    }
    assert!(inside > 100, "{inside}");
    assert_eq!(missed, 0, "{missed} of {inside} footprint cells missed");
}

/// A face with a hole (a plate with a square hole through it): its feature region, and so the
/// grasp candidates, exclude the hole.
#[test]
fn feature_regions_exclude_holes() {
    let (a, b, h) = (0.03, 0.01, 0.01);
    let mut v = Vec::new();
    for z in [0.0, h] {
        for (x, y) in [
            (-a, -a),
            (a, -a),
            (a, a),
            (-a, a),
            (-b, -b),
            (b, -b),
            (b, b),
            (-b, b),
        ] {
            v.push(DVec3::new(x, y, z));
        }
    }
    let mut f = Vec::new();
    for s in 0..4 {
        let t = (s + 1) % 4;
        f.push(vec![8 + s, 8 + t, 12 + t, 12 + s]);
        f.push(vec![s, 4 + s, 4 + t, t]);
        f.push(vec![s, t, 8 + t, 8 + s]);
        f.push(vec![4 + s, 12 + s, 12 + t, 4 + t]);
    }
    let (solid, _) = handey_scene::intake_mesh(
        &v,
        &f,
        &handey_scene::MeshIntake::default(),
        std::path::Path::new("plate.obj"),
        "part",
        &mut |_| {},
    )
    .unwrap();
    let mut scene = fig6_sample(0.002);
    scene.part.solid = solid;
    let pair = handey_scene::enumerate_feature_pairs(&scene.part.solid, &scene.gripper)
        .into_iter()
        .find(|p| p.normal.z.abs() > 0.99)
        .unwrap();
    assert_eq!(pair.rings_a.len(), 2);
    assert!((pair.overlap_area - (4.0 * a * a - 4.0 * b * b)).abs() < 1e-12);
    let p = project(&scene, &pair).unwrap();
    let cell_of = |x: f64, y: f64| {
        let g = pair.frame.to_grasp(DVec3::new(x, y, 0.5 * h));
        (
            ((g.x - p.frame.origin[0]) / p.frame.cell).floor() as i64,
            ((g.y - p.frame.origin[1]) / p.frame.cell).floor() as i64,
        )
    };
    let (hi, hj) = cell_of(0.0, 0.0);
    let (si, sj) = cell_of(0.02, 0.0);
    assert!(!p.features.face_a.contains(hi, hj) && !p.features.face_b.contains(hi, hj));
    assert!(p.features.face_a.contains(si, sj) && p.features.face_b.contains(si, sj));
    assert!(!p.grasp_candidates.contains(hi, hj));
}
