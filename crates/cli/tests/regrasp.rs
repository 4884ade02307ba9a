//! `handey plan --regrasp`: a scene no single grasp solves plans with one regrasp, each leg
//! written as a plan of its own and checked against the plan.json schema; without the flag
//! the same scene is "no plan" (exit 1).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use common::{build_small_table, handey};

#[test]
fn the_turn_over_block_plans_with_one_regrasp() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("small.table");
    build_small_table(handey(), &table);
    let run = |out: &std::path::Path, extra: &[&str]| {
        handey()
            .args([
                "plan",
                "fixtures/scenes/regrasp-turn-over.ron",
                "--no-motion",
                "--table",
            ])
            .arg(&table)
            .arg("--out")
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    // Without regrasping: no single grasp works, and the summary says one regrasp would do.
    let o = run(&tmp.path().join("direct"), &[]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("hint: one regrasp would do at the grasp level")
            && stdout.contains("run with --regrasp"),
        "{stdout}"
    );
    // With it: one regrasp, two legs, each a verified plan of its own.
    let out = tmp.path().join("regrasp");
    let o = run(&out, &["--regrasp"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("plan found with 1 regrasp"), "{stdout}");
    // plan.json: the single-grasp attempt, with the chain in its `regrasp` section.
    let plan = common::read_plan(&out.join("plan.json"));
    assert_eq!(plan["feasible"], false);
    let chain = &plan["regrasp"];
    assert_eq!(chain["feasible"], true);
    assert_eq!(chain["regrasps"], 1);
    let legs = chain["legs"].as_array().unwrap();
    assert_eq!(legs.len(), 2);
    // The legs meet: the first ends where the second starts.
    assert_eq!(legs[0]["to"], legs[1]["from"]);
    // The first leg holds the x faces (free at pickup), the second the y faces.
    assert_eq!(legs[0]["feature_pair"]["face_a"], 0);
    assert_eq!(legs[0]["feature_pair"]["face_b"], 1);
    assert_eq!(legs[1]["feature_pair"]["face_a"], 2);
    assert_eq!(legs[1]["feature_pair"]["face_b"], 3);
    // The top-level 3-D view shows the chain: the part at the intermediate placement too.
    let html = std::fs::read_to_string(out.join("plan.html")).unwrap();
    assert!(html.contains("plan with 1 regrasp"), "not a chain view");
    assert!(html.contains("block at intermediate placement 1"));
    for (k, leg) in legs.iter().enumerate() {
        assert_eq!(leg["verified"], true);
        let v = common::read_plan(&out.join(format!("leg-{}", k + 1)).join("plan.json"));
        assert_eq!(v["feasible"], true);
    }
}
