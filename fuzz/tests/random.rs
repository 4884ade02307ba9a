//! The fuzz target bodies on seeded random inputs, for machines without cargo-fuzz.
//!
//! `HANDEY_FUZZ_SECS` (default 2) is the time budget per target; run for a minute each with
//! `HANDEY_FUZZ_SECS=60 cargo test --release --manifest-path fuzz/Cargo.toml`.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::time::{Duration, Instant};

/// xorshift64*: deterministic, seeded.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn bytes(&mut self, max: usize) -> Vec<u8> {
        let n = (self.next() % (max as u64 + 1)) as usize;
        (0..n).map(|_| self.next() as u8).collect()
    }
}

fn budget() -> Duration {
    let secs = std::env::var("HANDEY_FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(2.0);
    Duration::from_secs_f64(secs)
}

/// Runs `body` on random inputs (fresh bytes, or a seed input with random byte edits).
fn run(name: &str, seeds: &[&[u8]], max_len: usize, body: fn(&[u8])) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ name.len() as u64);
    let start = Instant::now();
    let mut n = 0u64;
    while start.elapsed() < budget() {
        let input = if !seeds.is_empty() && !rng.next().is_multiple_of(4) {
            let mut s = seeds[(rng.next() % seeds.len() as u64) as usize].to_vec();
            for _ in 0..=(rng.next() % 4) {
                if s.is_empty() {
                    break;
                }
                let i = (rng.next() % s.len() as u64) as usize;
                match rng.next() % 3 {
                    0 => s[i] = rng.next() as u8,
                    1 => {
                        s.remove(i);
                    }
                    _ => s.truncate(i),
                }
            }
            s
        } else {
            rng.bytes(max_len)
        };
        body(&input);
        n += 1;
    }
    eprintln!("{name}: {n} inputs");
    assert!(n > 0);
}

const SCENE: &[u8] = include_bytes!("../../fixtures/scenes/fig1-stability.ron");
const OBJ: &[u8] = include_bytes!("../../fixtures/meshes/l-block.obj");
const STL: &[u8] = include_bytes!("../../fixtures/meshes/v-block.stl");

#[test]
fn scene_from_str() {
    run("scene_from_str", &[SCENE], 2000, handey_fuzz::scene_from_str);
}

#[test]
fn mesh_file() {
    let obj: Vec<u8> = [&[0u8][..], OBJ].concat();
    let stl: Vec<u8> = [&[1u8][..], STL].concat();
    run("mesh_file", &[&obj, &stl], 600, handey_fuzz::mesh_file);
}

#[test]
fn rasterize() {
    run("rasterize", &[], 200, handey_fuzz::rasterize_target);
}

#[test]
fn cspace_slice() {
    run("cspace_slice", &[], 400, handey_fuzz::cspace_slice);
}

#[test]
fn plan_gripper_only() {
    run("plan_gripper_only", &[], 64, handey_fuzz::plan_gripper_only);
}

const GRIPPER: &[u8] = include_bytes!("../../fixtures/grippers/parallel-jaw.ron");
const PUMA: &[u8] = include_bytes!("../../fixtures/robots/puma560.urdf");
const IRB: &[u8] = include_bytes!("../../fixtures/robots/irb120.urdf");
const MESH_ARM: &[u8] = include_bytes!("../../fixtures/robots/mesh-arm/urdf/mesh_arm.urdf");

#[test]
fn gripper_from_str() {
    run(
        "gripper_from_str",
        &[GRIPPER],
        600,
        handey_fuzz::gripper_from_str,
    );
}

#[test]
fn urdf_from_str() {
    run(
        "urdf_from_str",
        &[PUMA, IRB, MESH_ARM],
        4000,
        handey_fuzz::urdf_from_str,
    );
}

/// The fuzz crate's copies of the table hashes agree with the kinematics crate's, so the
/// forged tables of modes 2 and 3 reach the layout checks.
#[test]
fn table_hashes_agree() {
    assert!(handey_fuzz::table_hashes_agree());
}

#[test]
fn table_file() {
    let (header, body) = handey_fuzz::table_reference_parts();
    let whole: Vec<u8> = [
        &[0u8][..],
        b"HANDEY-ORIENTATION-RANGE-TABLE\n",
        header.as_bytes(),
        b"\n%%BODY%%\n",
        &body,
    ]
    .concat();
    let as_body: Vec<u8> = [&[2u8][..], &body].concat();
    run(
        "table_file",
        &[&whole, &as_body, &[1, 0, 0, 7], &[3, 0, 0, 0, 0]],
        400,
        handey_fuzz::table_file,
    );
}
