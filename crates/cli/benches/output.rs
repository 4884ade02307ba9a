//! The ways of making `handey plan`'s outputs durable, side by side: the files of a full fig6
//! plan (sizes as written: ten files, 2.2 MB) committed into a folder on the
//! disk that holds the target folder (not tmpfs), each scheme in the same run.
//!
//! `cargo bench -p handey --bench output`
#![allow(clippy::expect_used)]

use handey_cli::output::{OutputDir, Outputs, PLAN_OUTPUTS, SyncScheme};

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

fn outputs() -> Outputs {
    let mut o = Outputs::default();
    for (i, (name, size)) in FILES.iter().enumerate() {
        o.add(*name, vec![b'a' + (i % 26) as u8; *size]);
    }
    o
}

#[divan::bench(args = [SyncScheme::Sequential, SyncScheme::Parallel, SyncScheme::FileSystem, SyncScheme::NoSync], sample_count = 20)]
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
