//! URDF loading as vendors publish it: meshes and packages, trees and tip links, limits, and the
//! OPW parameters derived from the URDF (fixtures: `fixtures/robots/mesh-arm/` and URDF text
//! generated here).

use std::path::{Path, PathBuf};

use glam::{DAffine3, DMat3, DQuat, DVec3};
use handey_kinematics::{
    Chain, KinematicsError, OpwSource, Robot, RobotSpec, ShapeGeometry, UrdfOptions, derive_opw,
    pose_difference,
};
use proptest::prelude::*;

fn robots_dir() -> PathBuf {
    PathBuf::from(format!(
        "{}/../../fixtures/robots",
        env!("CARGO_MANIFEST_DIR")
    ))
}

fn mesh_arm_urdf() -> PathBuf {
    robots_dir().join("mesh-arm/urdf/mesh_arm.urdf")
}

fn mesh_arm_text() -> String {
    std::fs::read_to_string(mesh_arm_urdf()).unwrap()
}

/// Options searching `folders` only (no ROS_PACKAGE_PATH).
fn searching(folders: &[PathBuf]) -> UrdfOptions {
    UrdfOptions {
        package_path: folders.to_vec(),
        ros_package_path: None,
        tip_link: None,
        lock: None,
    }
}

fn mesh_arm_with(options: &UrdfOptions) -> Result<Chain, KinematicsError> {
    Chain::from_urdf_file_with(mesh_arm_urdf(), options)
}

fn mesh_arm() -> Chain {
    mesh_arm_with(&searching(&[robots_dir()])).unwrap()
}

/// Loads URDF text as if it were the mesh arm's file (relative paths from its folder).
fn mesh_arm_variant(text: &str, options: &UrdfOptions) -> Result<Chain, KinematicsError> {
    let urdf = mesh_arm_urdf();
    Chain::from_urdf_str_with(text, "variant.urdf", urdf.parent(), options)
}

/// The shapes of link `i` that came from URDF link `name`.
fn shapes_of<'a>(chain: &'a Chain, i: usize, name: &str) -> Vec<&'a handey_kinematics::LinkShape> {
    chain.link_collision_shapes()[i]
        .iter()
        .filter(|s| s.urdf_link == name)
        .collect()
}

/// A binary STL of an axis-aligned box.
fn write_box_stl(path: &Path, lo: DVec3, hi: DVec3) {
    let v = |x: f64, y: f64, z: f64| stl_io::Vector::new([x as f32, y as f32, z as f32]);
    let c = [
        v(lo.x, lo.y, lo.z),
        v(hi.x, lo.y, lo.z),
        v(hi.x, hi.y, lo.z),
        v(lo.x, hi.y, lo.z),
        v(lo.x, lo.y, hi.z),
        v(hi.x, lo.y, hi.z),
        v(hi.x, hi.y, hi.z),
        v(lo.x, hi.y, hi.z),
    ];
    let quads = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    let mut triangles = Vec::new();
    for q in quads {
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            triangles.push(stl_io::Triangle {
                normal: stl_io::Vector::new([0.0, 0.0, 0.0]),
                vertices: t.map(|i| c[i]),
            });
        }
    }
    let mut file = std::fs::File::create(path).unwrap();
    stl_io::write_stl(&mut file, triangles.iter()).unwrap();
}

// Collision meshes: package://, file://, relative paths, scale, hulls, named errors.
mod meshes {
    use super::*;

    #[test]
    fn package_uris_resolve_through_an_explicit_search_path() {
        // fixtures/robots holds no folder named handey_mesh_arm: found by its package.xml.
        let chain = mesh_arm();
        let base = shapes_of(&chain, 0, "base_link");
        assert_eq!(base.len(), 1);
        let hull = base[0].mesh.as_ref().unwrap();
        assert!(
            hull.file.ends_with("mesh-arm/meshes/base.stl"),
            "{:?}",
            hull.file
        );
        let link4 = shapes_of(&chain, 4, "link_4");
        let hull4 = link4[0].mesh.as_ref().unwrap();
        assert!(hull4.file.ends_with("mesh-arm/meshes/link_4_ascii.stl"));
        assert_eq!((hull4.triangles, hull4.hull_vertices()), (12, 8));
    }

    #[test]
    fn package_uris_resolve_through_ros_package_path() {
        let options = UrdfOptions {
            package_path: vec![],
            ros_package_path: Some(format!("/nonexistent/handey::{}", robots_dir().display())),
            tip_link: None,
            lock: None,
        };
        let chain = mesh_arm_with(&options).unwrap();
        assert!(shapes_of(&chain, 0, "base_link")[0].mesh.is_some());
    }

    #[test]
    fn a_folder_named_after_the_package_is_a_package() {
        // A workspace `ws/handey_mesh_arm/` without package.xml.
        let dir = tempfile::tempdir().unwrap();
        let pkg = dir.path().join("ws/handey_mesh_arm");
        std::fs::create_dir_all(pkg.join("meshes")).unwrap();
        std::fs::create_dir_all(pkg.join("urdf")).unwrap();
        for f in ["base.stl", "link_1_mm.stl", "link_4_ascii.stl"] {
            std::fs::copy(
                robots_dir().join("mesh-arm/meshes").join(f),
                pkg.join("meshes").join(f),
            )
            .unwrap();
        }
        let urdf = pkg.join("urdf/mesh_arm.urdf");
        std::fs::write(&urdf, mesh_arm_text()).unwrap();
        let chain =
            Chain::from_urdf_file_with(&urdf, &searching(&[dir.path().join("ws")])).unwrap();
        let hull = shapes_of(&chain, 0, "base_link")[0].mesh.clone().unwrap();
        assert_eq!(hull.file, pkg.join("meshes/base.stl"));
        // The relative path of link_1 resolves against the copied URDF's folder.
        let hull1 = shapes_of(&chain, 1, "link_1")[0].mesh.clone().unwrap();
        assert_eq!(hull1.file, pkg.join("urdf/../meshes/link_1_mm.stl"));
    }

    /// Run by `ros_package_path_is_read_from_the_environment` in a child process with
    /// `ROS_PACKAGE_PATH` set (so no test changes this process's environment).
    #[test]
    #[ignore = "run in a child process by ros_package_path_is_read_from_the_environment"]
    fn environment_child() {
        if std::env::var_os("HANDEY_URDF_ENV_CHILD").is_none() {
            return;
        }
        let chain = Chain::from_urdf_file(mesh_arm_urdf()).unwrap();
        assert!(shapes_of(&chain, 0, "base_link")[0].mesh.is_some());
        let robot = Robot::from_urdf_file(mesh_arm_urdf()).unwrap();
        assert_eq!(robot.chain().tip_link(), "tool0");
    }

    #[test]
    fn ros_package_path_is_read_from_the_environment() {
        let exe = std::env::current_exe().unwrap();
        let run = |value: &str| {
            std::process::Command::new(&exe)
                .args([
                    "urdf::meshes::environment_child",
                    "--exact",
                    "--ignored",
                    "--test-threads=1",
                ])
                .env("HANDEY_URDF_ENV_CHILD", "1")
                .env("ROS_PACKAGE_PATH", value)
                .output()
                .unwrap()
        };
        let ok = run(&format!("/nonexistent:{}", robots_dir().display()));
        let stdout = String::from_utf8_lossy(&ok.stdout);
        assert!(
            ok.status.success() && stdout.contains("1 passed"),
            "{stdout}{}",
            String::from_utf8_lossy(&ok.stderr)
        );
        // And it fails without the folder: the child really depends on the variable.
        let bad = run("/nonexistent");
        assert!(!bad.status.success());
        let output = format!(
            "{}{}",
            String::from_utf8_lossy(&bad.stdout),
            String::from_utf8_lossy(&bad.stderr)
        );
        assert!(output.contains("PackageNotFound"), "{output}");
    }

    #[test]
    fn file_uris_and_paths_relative_to_the_urdf() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("urdf/meshes")).unwrap();
        let abs = dir.path().join("abs_box.stl");
        write_box_stl(&abs, DVec3::new(-0.1, -0.1, 0.0), DVec3::new(0.1, 0.1, 0.3));
        write_box_stl(
            &dir.path().join("urdf/meshes/rel_box.stl"),
            DVec3::new(0.0, -0.05, -0.05),
            DVec3::new(0.4, 0.05, 0.05),
        );
        let text = mesh_arm_text()
            .replace(
                "package://handey_mesh_arm/meshes/base.stl",
                &format!("file://{}", abs.display()),
            )
            .replace(
                "package://handey_mesh_arm/meshes/link_4_ascii.stl",
                "meshes/rel_box.stl",
            )
            .replace("../meshes/link_1_mm.stl", "./meshes/rel_box.stl");
        let urdf = dir.path().join("urdf/arm.urdf");
        std::fs::write(&urdf, text).unwrap();
        // No package is needed any more: an empty search path.
        let chain = Chain::from_urdf_file_with(&urdf, &searching(&[])).unwrap();
        let base = shapes_of(&chain, 0, "base_link")[0];
        assert_eq!(base.mesh.as_ref().unwrap().file, abs);
        let ShapeGeometry::Box { half_extents } = base.geometry else {
            panic!("{:?}", base.geometry)
        };
        assert!((half_extents - DVec3::new(0.1, 0.1, 0.15)).length() < 1e-6);
        let link4 = shapes_of(&chain, 4, "link_4")[0];
        assert_eq!(
            link4.mesh.as_ref().unwrap().file,
            dir.path().join("urdf/meshes/rel_box.stl")
        );
        // The shape frame sits at the hull's box centre.
        assert!((link4.pose_link_shape.translation - DVec3::new(0.2, 0.0, 0.0)).length() < 1e-6);
    }

    #[test]
    fn mesh_scale_is_applied() {
        // link_1_mm.stl spans x, y in [-100, 100] and z in [-150, 100] (millimetres).
        let chain = mesh_arm();
        let s = shapes_of(&chain, 1, "link_1")[0];
        let ShapeGeometry::Box { half_extents } = s.geometry else {
            panic!("{:?}", s.geometry)
        };
        assert!(
            (half_extents - DVec3::new(0.1, 0.1, 0.125)).length() < 1e-6,
            "{half_extents}"
        );
        assert!((s.pose_link_shape.translation - DVec3::new(0.0, 0.0, -0.025)).length() < 1e-6);
        assert_eq!(s.mesh.as_ref().unwrap().scale, DVec3::splat(0.001));
        // The text without the scale gives a hull a thousand times larger.
        let unscaled = mesh_arm_text().replace(r#" scale="0.001 0.001 0.001""#, "");
        let chain = mesh_arm_variant(&unscaled, &searching(&[robots_dir()])).unwrap();
        let ShapeGeometry::Box { half_extents } = shapes_of(&chain, 1, "link_1")[0].geometry else {
            panic!()
        };
        assert!((half_extents - DVec3::new(100.0, 100.0, 125.0)).length() < 1e-3);
    }

    #[test]
    fn a_mesh_becomes_its_convex_hull_which_contains_it() {
        let chain = mesh_arm();
        let s = shapes_of(&chain, 0, "base_link")[0];
        let hull = s.mesh.as_ref().unwrap();
        // The L-shaped prism: 12 vertices, the two at the inner corner are not on the hull.
        assert_eq!(
            (hull.triangles, hull.mesh_vertices, hull.hull_vertices()),
            (20, 12, 10)
        );
        let mut file = std::fs::File::open(&hull.file).unwrap();
        let mesh = stl_io::read_stl(&mut file).unwrap();
        let pose = s.parry_pose_link_shape();
        for v in &mesh.vertices {
            let p = DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
            let d = s.shape.distance_to_point(&pose, p, true);
            assert!(d < 1e-9, "mesh vertex {p} is {d} m outside its hull");
        }
        // The hull fills the cut-away corner, so it is conservative there.
        let corner = DVec3::new(0.07, 0.07, 0.1);
        assert!(s.shape.contains_point(&pose, corner));
    }

    #[test]
    fn primitives_stay_exact() {
        let chain = mesh_arm();
        let link2 = shapes_of(&chain, 2, "link_2");
        assert_eq!(link2.len(), 1);
        assert!(link2[0].mesh.is_none());
        assert_eq!(
            link2[0].geometry,
            ShapeGeometry::Box {
                half_extents: DVec3::new(0.24, 0.06, 0.06)
            }
        );
        assert!(matches!(
            shapes_of(&chain, 5, "link_5")[0].geometry,
            ShapeGeometry::Sphere { radius } if radius == 0.05
        ));
    }

    #[test]
    fn a_missing_package_is_named_with_the_folders_searched() {
        let text = mesh_arm_text().replace("package://handey_mesh_arm/", "package://no_such_pkg/");
        let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(err, KinematicsError::PackageNotFound { ref package, ref link, .. }
                if package == "no_such_pkg" && link == "base_link"),
            "{message}"
        );
        assert!(message.contains("variant.urdf"), "{message}");
        assert!(
            message.contains(&robots_dir().display().to_string()),
            "{message}"
        );
        assert!(message.contains("ROS_PACKAGE_PATH") && message.contains("--package-path"));
    }

    #[test]
    fn a_dae_mesh_is_refused_naming_the_file() {
        let text = mesh_arm_text().replace("link_4_ascii.stl", "link_4.dae");
        let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(err, KinematicsError::MeshFormat { ref extension, ref link, .. }
                if extension == "dae" && link == "link_4"),
            "{message}"
        );
        assert!(message.contains("mesh-arm/meshes/link_4.dae"), "{message}");
        assert!(message.contains("STL"), "{message}");
    }

    #[test]
    fn a_missing_mesh_file_is_named() {
        let text = mesh_arm_text().replace("link_4_ascii.stl", "link_4_gone.stl");
        let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
        assert!(
            matches!(err, KinematicsError::MeshFile { ref mesh, .. } if mesh.ends_with("meshes/link_4_gone.stl")),
            "{err}"
        );
        assert!(err.to_string().contains("cannot read"), "{err}");
    }

    #[test]
    fn a_flat_mesh_and_other_uri_schemes_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let flat = dir.path().join("flat.stl");
        write_box_stl(&flat, DVec3::ZERO, DVec3::new(0.1, 0.1, 0.0));
        let text = mesh_arm_text().replace(
            "package://handey_mesh_arm/meshes/link_4_ascii.stl",
            &format!("file://{}", flat.display()),
        );
        let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
        assert!(
            err.to_string().contains("no convex hull with volume"),
            "{err}"
        );
        let text = mesh_arm_text().replace("package://handey_mesh_arm/", "https://example.com/");
        let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
        assert!(
            matches!(err, KinematicsError::MeshUri { .. }) && err.to_string().contains("https://"),
            "{err}"
        );
    }
}

// Trees: fixed side links folded, the tip link, branches with actuated joints ignored.
mod tree {
    use super::*;

    #[test]
    fn the_default_tip_is_tool0_after_the_fixed_tail() {
        let chain = mesh_arm();
        assert_eq!(chain.tip_link(), "tool0");
        assert_eq!(chain.link_names()[0], "base_link");
        assert_eq!(chain.link_names()[6], "link_6");
        assert_eq!(
            chain.joint_names(),
            &[
                "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"
            ]
            .map(String::from)
        );
        // tool0: z out of the flange (along +x of link_6 at the zero pose).
        let flange = chain.fk(&[0.0; 6]);
        assert!((flange.matrix3.z_axis - DVec3::X).length() < 1e-12);
        assert!(
            (flange.translation - DVec3::new(0.05 + 0.40 + 0.38 + 0.07, 0.0, 0.39)).length()
                < 1e-12
        );
    }

    #[test]
    fn fixed_side_links_are_folded_into_the_link_they_hang_from() {
        let chain = mesh_arm();
        let q = [0.3, -0.7, 0.4, 1.1, -0.6, 2.0];
        let poses = chain.link_poses(&q);
        // base: a plate 1 cm below base_link, on link 0.
        let plate = shapes_of(&chain, 0, "base");
        assert_eq!(plate.len(), 1);
        assert!(
            (plate[0].pose_link_shape.translation - DVec3::new(0.0, 0.0, -0.01)).length() < 1e-12
        );
        // camera_link on link 3 at (0.1, 0, 0.1), its box 2 cm above that.
        let camera = shapes_of(&chain, 3, "camera_link");
        assert_eq!(camera.len(), 1);
        assert!(
            (camera[0].pose_link_shape.translation - DVec3::new(0.1, 0.0, 0.12)).length() < 1e-12
        );
        // gripper_base on link 6, through flange and tool0: its box 3 cm along tool0's z.
        let gripper = shapes_of(&chain, 6, "gripper_base");
        assert_eq!(gripper.len(), 1);
        let world = poses[6] * gripper[0].pose_link_shape;
        let expected = chain.fk(&q) * DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.03));
        let (dp, da) = pose_difference(&world, &expected);
        assert!(dp < 1e-12 && da < 1e-12, "{dp} {da}");
        // Nothing of the fingers anywhere.
        for shapes in chain.link_collision_shapes() {
            assert!(shapes.iter().all(|s| !s.urdf_link.starts_with("finger")));
        }
    }

    #[test]
    fn a_gripper_branch_with_prismatic_joints_is_ignored_and_reported() {
        let chain = mesh_arm();
        assert_eq!(
            chain.ignored_links(),
            ["finger_left", "finger_left_pad", "finger_right"]
        );
        let branches = chain.ignored_branches();
        assert_eq!(branches.len(), 2);
        assert_eq!(
            (
                branches[0].joint.as_str(),
                branches[0].kind,
                branches[0].parent.as_str()
            ),
            ("finger_left_joint", "prismatic", "gripper_base")
        );
        let note = chain.ignored_note().unwrap();
        assert!(note.contains("ignored 3 links"), "{note}");
        assert!(note.contains("finger_left, finger_left_pad (from prismatic joint 'finger_left_joint' on 'gripper_base')"), "{note}");
        // A chain without side branches has no note.
        let puma =
            Chain::from_urdf_file_with(robots_dir().join("puma560.urdf"), &searching(&[])).unwrap();
        assert!(puma.ignored_note().is_none());
    }

    #[test]
    fn the_tip_link_can_be_named() {
        let named = |tip: &str| {
            let mut options = searching(&[robots_dir()]);
            options.tip_link = Some(tip.to_string());
            mesh_arm_with(&options)
        };
        let tool0 = mesh_arm();
        let q = [0.2, -0.4, 0.9, -1.0, 0.7, 0.3];
        for tip in ["flange", "link_6"] {
            let chain = named(tip).unwrap();
            assert_eq!(chain.tip_link(), tip);
            // flange and link_6 coincide; tool0 is turned by pi/2 about y from them.
            let expected = tool0.fk(&q) * DAffine3::from_rotation_y(-std::f64::consts::FRAC_PI_2);
            let (dp, da) = pose_difference(&chain.fk(&q), &expected);
            assert!(dp < 1e-12 && da < 1e-12, "{tip}: {dp} {da}");
            // tool0 is now a fixed side link of link 6 (it has no shapes; the gripper's are
            // still folded in).
            assert_eq!(shapes_of(&chain, 6, "gripper_base").len(), 1);
        }
        let gripper = named("gripper_base").unwrap();
        let (dp, _) = pose_difference(&gripper.fk(&q), &tool0.fk(&q));
        assert!(dp < 1e-12);
        let err = named("finger_left_pad").unwrap_err();
        assert!(
            err.to_string().contains("joint 'finger_left_joint'")
                && err.to_string().contains("prismatic"),
            "{err}"
        );
        let err = named("no_such_link").unwrap_err();
        assert!(matches!(err, KinematicsError::TipLink { .. }), "{err}");
        assert!(err.to_string().contains("camera_link"), "{err}");
        // A tip before joint 6: the count error names the five joints.
        let err = named("link_5").unwrap_err();
        assert!(
            err.to_string()
                .contains("has 5 actuated joints (joint_1, joint_2, joint_3, joint_4, joint_5)"),
            "{err}"
        );
    }

    /// Two six-joint arms on one base; `first` is the arm whose joints come first in the file.
    fn two_arms(first: &str, second: &str) -> String {
        let arm = |p: &str| {
            let mut s = String::new();
            let mut parent = "base".to_string();
            for i in 1..=6 {
                let axis = if i % 2 == 1 { "0 0 1" } else { "0 1 0" };
                s.push_str(&format!(
                    r#"<link name="{p}{i}"/><joint name="{p}j{i}" type="revolute"><parent link="{parent}"/><child link="{p}{i}"/><origin xyz="0 0 0.1"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
                ));
                parent = format!("{p}{i}");
            }
            s
        };
        format!(
            r#"<robot name="two"><link name="base"/>{}{}</robot>"#,
            arm(first),
            arm(second)
        )
    }

    #[test]
    fn ties_between_equally_long_chains_go_to_the_first_in_the_file() {
        for (first, second) in [("a", "b"), ("b", "a")] {
            let chain = Chain::from_urdf_str_with(
                &two_arms(first, second),
                "two.urdf",
                None,
                &searching(&[]),
            )
            .unwrap();
            assert_eq!(chain.tip_link(), format!("{first}6"));
            assert_eq!(chain.ignored_links().len(), 6);
            assert_eq!(chain.ignored_branches()[0].joint, format!("{second}j1"));
        }
    }

    #[test]
    fn the_fixed_tail_stops_where_fixed_joints_branch() {
        // Without tool0, link_6 -> flange -> tool0 is followed to its end...
        let text = mesh_arm_text()
            .replace(r#"link name="tool0""#, r#"link name="tool_frame""#)
            .replace(r#"<child link="tool0"/>"#, r#"<child link="tool_frame"/>"#)
            .replace(
                r#"<parent link="tool0"/>"#,
                r#"<parent link="tool_frame"/>"#,
            );
        let chain = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap();
        assert_eq!(chain.tip_link(), "gripper_base");
        // ...and stops at flange when a second fixed joint leaves it.
        let text = text.replace(
            "</robot>",
            r#"<link name="marker"/><joint name="flange-marker" type="fixed"><parent link="flange"/><child link="marker"/></joint></robot>"#,
        );
        let chain = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap();
        assert_eq!(chain.tip_link(), "flange");
    }

    /// Limits of ±1e300 rad once panicked downstream ("capacity overflow"), ±100 rad ran
    /// for minutes; both are refused on load, naming the joint, with a short number.
    #[test]
    fn absurd_revolute_limits_are_refused_naming_the_joint() {
        for (lo, hi, shown) in [
            ("-1e300", "1e300", "-1e300/1e300"),
            ("-100", "100", "-100/100"),
            ("-2.1", "12.6", "-2.1/12.6"),
        ] {
            let text = mesh_arm_text().replace(
                r#"<limit lower="-2.1" upper="2.7" effort="0" velocity="3.0"/>"#,
                &format!(r#"<limit lower="{lo}" upper="{hi}" effort="0" velocity="3.0"/>"#),
            );
            let t = std::time::Instant::now();
            let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
            eprintln!(
                "limits {lo}/{hi} refused in {:.2} ms",
                t.elapsed().as_secs_f64() * 1e3
            );
            let m = err.to_string();
            assert!(m.contains("joint_3") && m.contains(shown), "{m}");
            assert!(m.contains("within ±4π rad"), "{m}");
            assert!(m.len() < 400, "{m}");
        }
        // ±2π (UR-style) is accepted.
        let text = mesh_arm_text().replace(
            r#"<limit lower="-2.1" upper="2.7" effort="0" velocity="3.0"/>"#,
            r#"<limit lower="-6.2832" upper="6.2832" effort="0" velocity="3.0"/>"#,
        );
        mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap();
    }

    /// A FIFO as the URDF once hung, /dev/zero ate memory; both are refused at once, and
    /// a file over the cap is refused from its size.
    #[cfg(unix)]
    #[test]
    fn special_and_oversized_urdf_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("arm.urdf");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        let (tx, rx) = std::sync::mpsc::channel();
        let f = fifo.clone();
        std::thread::spawn(move || {
            let _ = tx.send(
                Chain::from_urdf_file(&f)
                    .map(|_| ())
                    .map_err(|e| e.to_string()),
            );
        });
        let m = rx
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("reading a FIFO URDF hung")
            .unwrap_err();
        assert!(m.contains("named pipe (FIFO)"), "{m}");
        let m = Chain::from_urdf_file("/dev/zero").unwrap_err().to_string();
        assert!(m.contains("/dev/zero") && m.contains("is a device"), "{m}");
        let big = dir.path().join("big.urdf");
        std::fs::File::create(&big)
            .unwrap()
            .set_len(handey_kinematics::MAX_URDF_FILE_BYTES + 1)
            .unwrap();
        let m = Chain::from_urdf_file(&big).unwrap_err().to_string();
        assert!(m.contains("over the limit of 33554432 bytes"), "{m}");
    }

    #[test]
    fn a_revolute_joint_without_limit_is_refused_naming_it() {
        let text = mesh_arm_text().replace(
            r#"<limit lower="-2.1" upper="2.7" effort="0" velocity="3.0"/>"#,
            "",
        );
        let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
        assert!(
            matches!(err, KinematicsError::MissingLimit { ref joint, .. } if joint == "joint_3"),
            "{err}"
        );
        assert!(err.to_string().contains("no <limit>"), "{err}");
        // A continuous joint needs none.
        let text = text.replacen(
            r#"<joint name="joint_3" type="revolute">"#,
            r#"<joint name="joint_3" type="continuous">"#,
            1,
        );
        let chain = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap();
        assert_eq!(chain.motion_limits().velocity[2], None);
        assert_eq!(chain.joint_limits().lower[2], -std::f64::consts::PI);
    }

    #[test]
    fn velocity_and_effort_limits_are_recorded() {
        let chain = mesh_arm();
        let limits = chain.motion_limits();
        assert_eq!(
            limits.velocity,
            [
                Some(3.0),
                Some(2.5),
                Some(3.0),
                Some(4.0),
                Some(4.0),
                Some(6.0)
            ]
        );
        // ROS-Industrial writes effort="0": no usable limit.
        assert_eq!(limits.effort, [None; 6]);
        let puma =
            Chain::from_urdf_file_with(robots_dir().join("puma560.urdf"), &searching(&[])).unwrap();
        assert_eq!(puma.motion_limits().effort, [Some(100.0); 6]);
    }

    #[test]
    fn links_with_two_parents_are_refused() {
        let text = mesh_arm_text().replace(
            "</robot>",
            r#"<joint name="second_parent" type="fixed"><parent link="link_2"/><child link="camera_link"/></joint></robot>"#,
        );
        let err = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap_err();
        assert!(
            err.to_string()
                .contains("'camera_link' is the child of two joints"),
            "{err}"
        );
    }
}

// OPW parameters derived from the URDF.
mod opw {
    use super::*;

    fn spec(urdf: PathBuf, opw: OpwSource) -> RobotSpec {
        RobotSpec {
            urdf,
            options: searching(&[robots_dir()]),
            opw,
        }
    }

    fn random_q(seed: u64) -> impl Iterator<Item = [f64; 6]> {
        let mut s = seed;
        std::iter::repeat_with(move || {
            std::array::from_fn(|_| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                ((s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * std::f64::consts::PI
            })
        })
    }

    #[test]
    fn the_mesh_arm_gives_the_vendor_style_parameters() {
        let robot = Robot::load(&spec(mesh_arm_urdf(), OpwSource::Auto)).unwrap();
        assert!(
            robot
                .model_source()
                .starts_with("OPW parameters derived from"),
            "{}",
            robot.model_source()
        );
        let p = robot.opw_parameters().unwrap();
        let lengths = [p.a1, p.a2, p.b, p.c1, p.c2, p.c3, p.c4];
        assert_eq!(lengths, [0.05, -0.04, 0.0, 0.35, 0.40, 0.38, 0.07]);
        assert_eq!(
            p.offsets,
            [0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(p.sign_corrections, [-1, 1, 1, -1, 1, -1]);
        for q in random_q(7).take(200) {
            let (dp, da) = pose_difference(&robot.fk(&q), &robot.fk_model(&q).unwrap());
            assert!(dp < 1e-12 && da < 1e-12);
        }
    }

    #[test]
    fn the_puma_and_irb120_fixtures_derive_fk_equivalent_parameters() {
        for name in ["puma560.urdf", "irb120.urdf"] {
            let urdf = robots_dir().join(name);
            let from_file = Robot::load(&spec(urdf.clone(), OpwSource::Auto)).unwrap();
            assert!(from_file.model_source().ends_with(".opw.ron"));
            let derived = Robot::load(&spec(urdf, OpwSource::Derived)).unwrap();
            assert!(derived.model_source().contains("derived"));
            for q in random_q(11).take(500) {
                let file_fk = from_file.fk_model(&q).unwrap();
                let (dp, da) = pose_difference(&derived.fk_model(&q).unwrap(), &file_fk);
                assert!(dp < 1e-9 && da < 1e-9, "{name} at {q:?}: {dp} {da}");
            }
            // Here the derivation gives the published sets exactly.
            assert_eq!(
                derived.opw_parameters(),
                from_file.opw_parameters(),
                "{name}"
            );
        }
    }

    #[test]
    fn a_parameter_file_is_still_checked() {
        let dir = tempfile::tempdir().unwrap();
        let opw = dir.path().join("wrong.opw.ron");
        let text = std::fs::read_to_string(robots_dir().join("puma560.opw.ron"))
            .unwrap()
            .replace("c3: 0.4318", "c3: 0.4300");
        std::fs::write(&opw, text).unwrap();
        let err = Robot::load(&spec(
            robots_dir().join("puma560.urdf"),
            OpwSource::File(opw),
        ))
        .unwrap_err();
        assert!(matches!(err, KinematicsError::OpwMismatch { .. }), "{err}");
        let err = Robot::load(&spec(
            robots_dir().join("puma560.urdf"),
            OpwSource::File(dir.path().join("missing.opw.ron")),
        ))
        .unwrap_err();
        assert!(matches!(err, KinematicsError::Io { .. }), "{err}");
    }

    /// A UR5-like arm (lengths made up): joints 2, 3, 4 parallel, the wrist offset.
    const UR_LIKE: &str = r#"<robot name="ur_like">
      <link name="base_link"/><link name="shoulder"/><link name="upper_arm"/><link name="forearm"/>
      <link name="wrist_1"/><link name="wrist_2"/><link name="wrist_3"/><link name="tool0"/>
      <joint name="pan" type="revolute"><parent link="base_link"/><child link="shoulder"/>
        <origin xyz="0 0 0.09"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="150" velocity="3.14"/></joint>
      <joint name="lift" type="revolute"><parent link="shoulder"/><child link="upper_arm"/>
        <origin xyz="0 0.13 0"/><axis xyz="0 1 0"/><limit lower="-6.28" upper="6.28" effort="150" velocity="3.14"/></joint>
      <joint name="elbow" type="revolute"><parent link="upper_arm"/><child link="forearm"/>
        <origin xyz="0.42 -0.12 0"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="150" velocity="3.14"/></joint>
      <joint name="wrist_1_joint" type="revolute"><parent link="forearm"/><child link="wrist_1"/>
        <origin xyz="0.39 0 0"/><axis xyz="0 1 0"/><limit lower="-6.28" upper="6.28" effort="28" velocity="3.14"/></joint>
      <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1"/><child link="wrist_2"/>
        <origin xyz="0 0.11 0"/><axis xyz="0 0 -1"/><limit lower="-6.28" upper="6.28" effort="28" velocity="3.14"/></joint>
      <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2"/><child link="wrist_3"/>
        <origin xyz="0 0 -0.095"/><axis xyz="0 1 0"/><limit lower="-6.28" upper="6.28" effort="28" velocity="3.14"/></joint>
      <joint name="tool" type="fixed"><parent link="wrist_3"/><child link="tool0"/>
        <origin xyz="0 0.08 0" rpy="-1.5707963267948966 0 0"/></joint>
    </robot>"#;

    fn write_urdf(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_ur5_like_arm_is_not_opw_and_loads_as_a_ur() {
        let dir = tempfile::tempdir().unwrap();
        let urdf = write_urdf(dir.path(), "ur_like.urdf", UR_LIKE);
        // An OPW parameter file asked for: the structure is checked first, and it is not OPW.
        std::fs::write(dir.path().join("ur_like.opw.ron"), "not even RON").unwrap();
        let err = Robot::load(&spec(
            urdf.clone(),
            OpwSource::File(dir.path().join("ur_like.opw.ron")),
        ))
        .unwrap_err();
        let message = err.to_string();
        assert!(matches!(err, KinematicsError::NotOpw { .. }), "{message}");
        assert!(
            message.contains("joints 4-6 axes do not meet in a point: 0.095 m apart"),
            "{message}"
        );
        assert!(
            message.contains("joint 4 axis is not perpendicular to joint 3: 1.571 rad off"),
            "{message}"
        );
        assert!(message.contains("ur_like.urdf"), "{message}");
        // Without one (the file beside it is not even read), it is driven as a UR arm.
        let robot = Robot::load(&spec(urdf, OpwSource::Auto)).unwrap();
        assert_eq!(robot.family(), handey_kinematics::ArmFamily::Ur);
        assert!(robot.opw_parameters().is_none() && robot.wrist_to_flange().is_none());
        assert!(robot.model_source().contains("UR model derived from"));
        for q in random_q(3).take(200) {
            let q = robot.joint_limits().wrap_into(&q).unwrap();
            let pose = robot.fk(&q);
            let sols = robot.ik(&pose);
            assert!(
                sols.iter().any(|s| s.branch == robot.branch_of(&q)),
                "{q:?}: the source's branch {} is missing",
                robot.branch_name(robot.branch_of(&q))
            );
            for s in &sols {
                let (dp, da) = pose_difference(&robot.fk(&s.q), &pose);
                assert!(dp < 1e-9 && da < 1e-9, "{q:?} -> {:?}: {dp} {da}", s.q);
                assert!(robot.joint_limits().contains(&s.q));
            }
            let mask = sols.iter().fold(0u8, |m, s| m | (1 << s.branch.index()));
            assert_eq!(robot.feasible_branches(&pose), mask);
        }
    }

    #[test]
    fn an_arm_that_is_neither_opw_nor_ur_names_both_reasons() {
        // The UR-like arm with its forearm axis tilted 0.2 rad: no model fits.
        let text = UR_LIKE.replacen(
            r#"<origin xyz="0.42 -0.12 0"/>"#,
            r#"<origin xyz="0.42 -0.12 0" rpy="0.2 0 0"/>"#,
            1,
        );
        assert_ne!(text, UR_LIKE);
        let dir = tempfile::tempdir().unwrap();
        let urdf = write_urdf(dir.path(), "bent.urdf", &text);
        let err = Robot::load(&spec(urdf, OpwSource::Auto)).unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(err, KinematicsError::NoArmModel { .. }),
            "{message}"
        );
        assert!(message.contains("bent.urdf"), "{message}");
        assert!(message.contains("spherical wrist (OPW)"), "{message}");
        assert!(message.contains("not a Universal Robots arm"), "{message}");
    }

    #[test]
    fn a_tilted_joint_is_refused_with_its_angle() {
        // Joint 2 of the mesh arm turned 0.31 rad about x: no longer perpendicular to joint 1.
        let text = mesh_arm_text().replacen(
            r#"<origin xyz="0.05 0 0" rpy="0 0 0"/>"#,
            r#"<origin xyz="0.05 0 0" rpy="0.31 0 0"/>"#,
            1,
        );
        let chain = mesh_arm_variant(&text, &searching(&[robots_dir()])).unwrap();
        let err = derive_opw(&chain).unwrap_err();
        assert!(
            err.to_string()
                .contains("joint 2 axis is not perpendicular to joint 1: 0.310 rad off"),
            "{err}"
        );
    }

    #[test]
    fn a_seven_joint_arm_gets_the_count_error() {
        let mut text = String::from(r#"<robot name="seven"><link name="l0"/>"#);
        for i in 1..=7 {
            let axis = if i % 2 == 1 { "0 0 1" } else { "0 1 0" };
            text.push_str(&format!(
                r#"<link name="l{i}"/><joint name="j{i}" type="revolute"><parent link="l{}"/><child link="l{i}"/><origin xyz="0 0 0.2"/><axis xyz="{axis}"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>"#,
                i - 1
            ));
        }
        text.push_str("</robot>");
        let dir = tempfile::tempdir().unwrap();
        let urdf = write_urdf(dir.path(), "seven.urdf", &text);
        // The chain alone names its seven joints and says how to drive it.
        let err = Chain::from_urdf_file_with(&urdf, &searching(&[])).unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(err, KinematicsError::SevenJoints { .. }),
            "{message}"
        );
        assert!(
            message.contains("7 actuated joints (j1, j2, j3, j4, j5, j6, j7)"),
            "{message}"
        );
        assert!(
            message.contains("'j7', limits [-2.0000, 2.0000]"),
            "{message}"
        );
        // The robot holds j7 mid-range: its alternating axes are a Panda's structure (with zero
        // offsets, an S-R-S arm), checked by FK on load.
        let robot = Robot::load(&spec(urdf, OpwSource::Auto)).unwrap();
        assert_eq!(robot.family(), handey_kinematics::ArmFamily::Panda);
        assert_eq!(robot.panda_arm().unwrap().1, 0.0);
        // With every axis parallel it is no Panda.
        let text = text.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 1"/>"#);
        let urdf = write_urdf(dir.path(), "parallel.urdf", &text);
        let err = Robot::load(&spec(urdf, OpwSource::Auto)).unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(err, KinematicsError::SevenJointModel { .. }),
            "{message}"
        );
        assert!(
            message.contains("must be a Franka Emika Panda"),
            "{message}"
        );
        assert!(message.contains("parallel.urdf"), "{message}");
    }

    #[test]
    fn base_and_tip_transforms_are_derived_but_refused_by_the_robot() {
        // The mesh arm mounted on a wall (base frame turned 90 degrees about y, shifted), with
        // the tip at link_6 (x along joint 6, not z).
        let text = mesh_arm_text().replacen(
            r#"<origin xyz="0 0 0.35" rpy="0 0 0"/>"#,
            r#"<origin xyz="0.1 0.2 0.35" rpy="0 1.5707963267948966 0"/>"#,
            1,
        );
        let mut options = searching(&[robots_dir()]);
        options.tip_link = Some("link_6".into());
        let chain = mesh_arm_variant(&text, &options).unwrap();
        let d = derive_opw(&chain).unwrap();
        assert!(d.needs_frames());
        assert!(
            d.residual.0 < 1e-12 && d.residual.1 < 1e-12,
            "{:?}",
            d.residual
        );
        for q in random_q(3).take(200) {
            let (dp, da) = pose_difference(&d.fk(&q), &chain.fk(&q));
            assert!(dp < 1e-12 && da < 1e-12);
        }
        // The lengths are the arm's; only the frames moved.
        let p = d.parameters;
        assert_eq!(
            [p.a1, p.a2, p.c2, p.c3, p.c4],
            [0.05, -0.04, 0.40, 0.38, 0.07]
        );
        // Robot::load refuses it, saying which transforms and by how much. (The URDF goes into
        // the fixture's urdf/ folder's place: a temporary copy of the package.)
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("meshes")).unwrap();
        std::fs::create_dir_all(dir.path().join("urdf")).unwrap();
        std::fs::copy(
            robots_dir().join("mesh-arm/meshes/link_1_mm.stl"),
            dir.path().join("meshes/link_1_mm.stl"),
        )
        .unwrap();
        let urdf_in = write_urdf(&dir.path().join("urdf"), "wall.urdf", &text);
        let err = Robot::load(&RobotSpec {
            urdf: urdf_in,
            options,
            opw: OpwSource::Auto,
        })
        .unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(err, KinematicsError::OpwFrames { .. }),
            "{message}"
        );
        assert!(
            message.contains(
                "joint 1's axis (joint_1) is tilted 1.571 rad from the base frame's z axis"
            ),
            "{message}"
        );
        assert!(
            message.contains("the tip link 'link_6' has its z axis 1.571 rad off joint 6's axis"),
            "{message}"
        );
    }

    /// Rotation matrix → URDF rpy (R = Rz(yaw)·Ry(pitch)·Rx(roll)).
    fn rpy(r: DMat3) -> [f64; 3] {
        let (r00, r10, r20) = (r.x_axis.x, r.x_axis.y, r.x_axis.z);
        let (r21, r22) = (r.y_axis.z, r.z_axis.z);
        let cp = r00.hypot(r10);
        let pitch = (-r20).atan2(cp);
        if cp < 1e-9 {
            [(-r.z_axis.y).atan2(r.y_axis.y), pitch, 0.0]
        } else {
            [r21.atan2(r22), pitch, r10.atan2(r00)]
        }
    }

    fn origin(pose: &DAffine3) -> (String, f64) {
        let [roll, pitch, yaw] = rpy(pose.matrix3);
        let back = DMat3::from_euler(glam::EulerRot::ZYX, yaw, pitch, roll);
        let err = (back - pose.matrix3)
            .abs()
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, b| a.max(*b));
        let t = pose.translation;
        (
            format!(
                r#"<origin xyz="{} {} {}" rpy="{roll} {pitch} {yaw}"/>"#,
                t.x, t.y, t.z
            ),
            err,
        )
    }

    /// A generated OPW arm: lengths, joint conventions, link frames and fixed transforms.
    #[derive(Clone, Debug)]
    struct Arm {
        lengths: [f64; 7],
        signs: [f64; 6],
        offsets: [f64; 6],
        /// Link i's frame turned by this rotation (index 0 unused) and moved along its axis.
        link_rotations: [DQuat; 7],
        link_shifts: [f64; 7],
        /// URDF base ← model base, model flange ← URDF tip.
        base: DAffine3,
        tip: DAffine3,
        /// A fixed joint splitting the origin of joint `.0` (1..=6) at `.1`.
        split: (usize, DAffine3),
    }

    /// The URDF of `arm`, and the largest rpy round-trip error of its origins.
    fn urdf_of(arm: &Arm) -> (String, f64) {
        let [a1, a2, b, c1, c2, c3, c4] = arm.lengths;
        let axes = [DVec3::Z, DVec3::Y, DVec3::Y, DVec3::Z, DVec3::Y, DVec3::Z];
        let steps = [
            DVec3::new(0.0, 0.0, c1),
            DVec3::new(a1, b, 0.0),
            DVec3::new(0.0, 0.0, c2),
            DVec3::new(a2, 0.0, 0.0),
            DVec3::new(0.0, 0.0, c3),
            DVec3::new(0.0, 0.0, c4),
        ];
        let g = |i: usize| -> DAffine3 {
            if i == 0 {
                arm.base.inverse()
            } else {
                DAffine3::from_translation(arm.link_shifts[i] * axes[i - 1])
                    * DAffine3::from_quat(arm.link_rotations[i])
            }
        };
        let mut worst = 0.0f64;
        let mut text = String::from(r#"<robot name="generated"><link name="l0"/>"#);
        let limit = r#"<limit lower="-6.283185307179586" upper="6.283185307179586" effort="1" velocity="1"/>"#;
        for i in 1..=6 {
            let m = axes[i - 1];
            let o = g(i - 1).inverse()
                * DAffine3::from_translation(steps[i - 1])
                * DAffine3::from_axis_angle(m, -arm.offsets[i - 1])
                * g(i);
            let axis = arm.link_rotations[i].inverse() * (arm.signs[i - 1] * m);
            let mut parent = format!("l{}", i - 1);
            let mut joint_origin = o;
            if arm.split.0 == i {
                let (xml, e) = origin(&arm.split.1);
                worst = worst.max(e);
                text.push_str(&format!(
                    r#"<link name="mid"/><joint name="fixed_mid" type="fixed"><parent link="{parent}"/><child link="mid"/>{xml}</joint>"#
                ));
                parent = "mid".into();
                joint_origin = arm.split.1.inverse() * o;
            }
            let (xml, e) = origin(&joint_origin);
            worst = worst.max(e);
            text.push_str(&format!(
                r#"<link name="l{i}"/><joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>{xml}<axis xyz="{} {} {}"/>{limit}</joint>"#,
                axis.x, axis.y, axis.z
            ));
        }
        let (xml, e) = origin(&(g(6).inverse() * arm.tip));
        worst = worst.max(e);
        text.push_str(&format!(
            r#"<link name="tip"/><joint name="to_tip" type="fixed"><parent link="l6"/><child link="tip"/>{xml}</joint></robot>"#
        ));
        (text, worst)
    }

    fn quat() -> impl Strategy<Value = DQuat> {
        prop::array::uniform3(-std::f64::consts::PI..std::f64::consts::PI)
            .prop_map(|[a, b, c]| DQuat::from_euler(glam::EulerRot::ZYX, a, b, c))
    }

    fn rigid(reach: f64) -> impl Strategy<Value = DAffine3> {
        (quat(), prop::array::uniform3(-reach..reach))
            .prop_map(|(r, t)| DAffine3::from_rotation_translation(r, DVec3::from_array(t)))
    }

    /// Arms whose base and tip transforms the OPW model absorbs (base: a turn about z and a
    /// height; tip: a turn about z and a distance along z), or arbitrary ones.
    fn arm(absorbable: bool) -> impl Strategy<Value = Arm> {
        let lengths = (
            0.0..0.3f64,
            -0.2..0.2f64,
            -0.2..0.2f64,
            0.1..0.8f64,
            0.2..0.9f64,
            0.2..0.9f64,
            0.03..0.2f64,
        )
            .prop_map(|(a1, a2, b, c1, c2, c3, c4)| [a1, a2, b, c1, c2, c3, c4]);
        let signs = prop::array::uniform6(prop::bool::ANY)
            .prop_map(|s| s.map(|b| if b { 1.0 } else { -1.0 }));
        let offsets = prop::array::uniform6(-std::f64::consts::PI..std::f64::consts::PI);
        let frames = (
            prop::array::uniform7(quat()),
            prop::array::uniform7(-0.3..0.3f64),
        );
        let fixed = if absorbable {
            (
                (-3.0..3.0f64, -0.5..0.5f64).prop_map(|(g, h)| {
                    DAffine3::from_translation(DVec3::new(0.0, 0.0, h))
                        * DAffine3::from_rotation_z(g)
                }),
                (-3.0..3.0f64, -0.02..0.1f64).prop_map(|(e, d)| {
                    DAffine3::from_translation(DVec3::new(0.0, 0.0, d))
                        * DAffine3::from_rotation_z(e)
                }),
            )
                .boxed()
        } else {
            (rigid(0.5), rigid(0.1)).boxed()
        };
        let split = (1..=6usize, rigid(0.2));
        (lengths, signs, offsets, frames, fixed, split).prop_map(
            |(lengths, signs, offsets, (link_rotations, link_shifts), (base, tip), split)| Arm {
                lengths,
                signs,
                offsets,
                link_rotations,
                link_shifts,
                base,
                tip,
                split,
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// URDFs generated from random OPW arms (random lengths, joint signs, zero offsets, link
        /// frames, a fixed joint inside the chain, base and tip transforms the model absorbs):
        /// the derived parameters pass Robot::new's FK check, reproduce the URDF's FK at random
        /// configurations and drive the IK.
        #[test]
        fn derived_parameters_reproduce_random_opw_urdfs(
            arm in arm(true),
            qs in prop::collection::vec(prop::array::uniform6(-3.1f64..3.1), 8),
        ) {
            let (text, rpy_error) = urdf_of(&arm);
            prop_assume!(rpy_error < 1e-13);
            let chain = Chain::from_urdf_str_with(&text, "generated.urdf", None, &searching(&[])).unwrap();
            let derived = derive_opw(&chain).unwrap();
            prop_assert!(!derived.needs_frames(), "{arm:?}");
            let robot = Robot::new(chain, derived.parameters, "derived").unwrap();
            for q in &qs {
                let urdf_fk = robot.fk(q);
                let (dp, da) = pose_difference(&urdf_fk, &robot.fk_model(q).unwrap());
                prop_assert!(dp <= 1e-9 && da <= 1e-9, "{q:?}: {dp} {da}");
                // The IK finds the pose again.
                let solutions = robot.ik(&urdf_fk);
                prop_assert!(
                    solutions.iter().any(|s| {
                        let (dp, da) = pose_difference(&robot.fk(&s.q), &urdf_fk);
                        dp <= 1e-9 && da <= 1e-9
                    }),
                    "no IK solution for {q:?} of {:?}", robot.opw_parameters()
                );
            }
        }

        /// Arbitrary base and tip transforms: the derivation finds them, and model FK with them
        /// equals the URDF's.
        #[test]
        fn derived_frames_reproduce_arbitrary_base_and_tip_transforms(
            arm in arm(false),
            qs in prop::collection::vec(prop::array::uniform6(-3.1f64..3.1), 8),
        ) {
            let (text, rpy_error) = urdf_of(&arm);
            prop_assume!(rpy_error < 1e-13);
            let chain = Chain::from_urdf_str_with(&text, "generated.urdf", None, &searching(&[])).unwrap();
            let derived = derive_opw(&chain).unwrap();
            prop_assert!(derived.needs_frames());
            prop_assert!(derived.residual.0 <= 1e-9 && derived.residual.1 <= 1e-9, "{:?}", derived.residual);
            for q in &qs {
                let (dp, da) = pose_difference(&derived.fk(q), &chain.fk(q));
                prop_assert!(dp <= 1e-9 && da <= 1e-9, "{q:?}: {dp} {da}");
            }
        }
    }
}
