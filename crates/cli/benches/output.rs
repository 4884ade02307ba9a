//! The ways of making `handey plan`'s outputs durable, side by side: the files of a full fig6
//! plan (sizes as written: ten files, 2.2 MB) committed into a folder on the
//! disk that holds the target folder (not tmpfs), each scheme in the same run.
//!
//! `commit`: the files staged at once, then committed. `commit_while_drawing`: as `handey plan`
//! stages them, each after its figure is drawn (a fixed 2 ms of CPU per file stands in for
//! the drawing), so a scheme that syncs in the background overlaps the disk with the drawing.
//!
//! `cargo bench -p handey --bench output`
#![allow(clippy::expect_used)]

use handey_cli::output::{OutputDir, Outputs, PLAN_OUTPUTS, Staged, SyncScheme};

fn main() {
    divan::main();
}

/// The files of a full fig6 plan: names and sizes (bytes) as `handey plan` writes them.
const FILES: &[(&str, usize)] = &[
    ("fig09-projections.svg", 82736),
    ("fig10-candidates.svg", 46733),
    ("fig11-cspace-slices.svg", 233099),
    ("fig12-grasp-approach-departure.svg", 67570),
    ("fig14-arm-constraints.svg", 204628),
    ("fig15-joint-space.svg", 54452),
    ("fig16-trajectory.svg", 246607),
    ("plan.html", 276865),
    ("plan.json", 929401),
    ("plan.svg", 26631),
];

const SCHEMES: [SyncScheme; 5] = [
    SyncScheme::Sequential,
    SyncScheme::Parallel,
    SyncScheme::Pipelined,
    SyncScheme::FileSystem,
    SyncScheme::NoSync,
];

fn outputs() -> Outputs {
    let mut o = Outputs::default();
    for (i, (name, size)) in FILES.iter().enumerate() {
        o.add(*name, vec![b'a' + (i % 26) as u8; *size]);
    }
    o
}

#[divan::bench(args = SCHEMES, sample_count = 20)]
fn commit(bencher: divan::Bencher, scheme: SyncScheme) {
    let base = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let dir = tempfile::tempdir_in(base).expect("a temporary folder under the target folder");
    let out = OutputDir::lock(dir.path()).expect("lock");
    let files = outputs();
    bencher.bench_local(|| {
        files
            .commit_with(&out, PLAN_OUTPUTS, scheme)
            .expect("commit");
    });
}

/// Busy CPU for `ms` milliseconds (a figure being drawn).
fn draw_for(ms: f64) {
    let t = std::time::Instant::now();
    let mut x = 0u64;
    while t.elapsed().as_secs_f64() * 1e3 < ms {
        x = divan::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
    }
}

#[divan::bench(args = SCHEMES, sample_count = 20)]
fn commit_while_drawing(bencher: divan::Bencher, scheme: SyncScheme) {
    let base = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let dir = tempfile::tempdir_in(base).expect("a temporary folder under the target folder");
    let out = OutputDir::lock(dir.path()).expect("lock");
    let files: Vec<(&str, Vec<u8>)> = FILES
        .iter()
        .enumerate()
        .map(|(i, (name, size))| (*name, vec![b'a' + (i % 26) as u8; *size]))
        .collect();
    bencher.bench_local(|| {
        let mut staged = Staged::with_scheme(&out, scheme).expect("staging folder");
        for (name, bytes) in &files {
            draw_for(2.0);
            staged.add(*name, bytes).expect("stage");
        }
        staged.commit(PLAN_OUTPUTS).expect("commit");
    });
}
