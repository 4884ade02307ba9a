//! `handey plan` writes plan.html, a 3-D view that draws in headless Chromium: every visible
//! triangle counted, the held part where the part goes, with the robot and gripper-only.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;
use common::handey;

use std::path::Path;

const SCENE: &str = "fixtures/scenes/fig6-sample.ron";

/// Runs `handey plan SCENE <extra> --out <out>`, expects a plan, returns plan.html.
fn plan_html(extra: &[&str], out: &Path) -> String {
    let o = handey()
        .arg("plan")
        .arg(SCENE)
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "a plan exists for {SCENE}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let page = out.join("plan.html");
    assert!(page.is_file(), "{} missing", page.display());
    std::fs::read_to_string(page).unwrap()
}

/// Triangles of the meshes in initially visible layers, counted from the embedded JSON: the
/// static ones, and the animated ones the first animation shows at its first keyframe.
fn visible_triangles(json: &serde_json::Value) -> usize {
    let layers = json["layers"].as_array().unwrap();
    let visible =
        |m: &serde_json::Value| layers[m["layer"].as_u64().unwrap() as usize]["visible"] == true;
    let triangles = |m: &serde_json::Value| {
        let t = m["triangles"].as_array().unwrap().len();
        assert_eq!(t % 3, 0);
        t / 3
    };
    let shown = |i: usize| {
        json["animations"][0]["poses"][0]
            .get(i)
            .is_some_and(|p| !p.is_null())
    };
    let fixed: usize = json["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| visible(m))
        .map(triangles)
        .sum();
    let animated: usize = json["animated"]
        .as_array()
        .map(|a| {
            a.iter()
                .enumerate()
                .filter(|(i, m)| visible(m) && shown(*i))
                .map(|(_, m)| triangles(m))
                .sum()
        })
        .unwrap_or(0);
    fixed + animated
}

fn mesh<'a>(json: &'a serde_json::Value, layer: &str, name: &str) -> &'a serde_json::Value {
    let l = json["layers"]
        .as_array()
        .unwrap()
        .iter()
        .position(|l| l["name"] == layer)
        .unwrap_or_else(|| panic!("no layer {layer}")) as u64;
    json["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["layer"] == l && m["name"] == name)
        .unwrap_or_else(|| panic!("no mesh {name} in {layer}"))
}

/// The page draws in Chromium: `data-render="ok"`, `data-triangles` = the visible layers'
/// triangles (> 0), some of them filled. Without Chromium the check is skipped loudly (and
/// fails when `HANDEY_REQUIRE_CHROMIUM=1`, as in CI).
fn assert_draws(test: &str, page: &Path, json: &serde_json::Value) {
    let Some(chromium) = handey_testkit::require_chromium_or_skip(test) else {
        return;
    };
    let body = handey_testkit::headless_body_tag_with(&chromium, page, "");
    assert_eq!(
        handey_testkit::attribute(&body, "data-render"),
        Some("ok"),
        "{body}"
    );
    let expected = visible_triangles(json);
    assert!(expected > 0);
    let drawn: usize = handey_testkit::attribute(&body, "data-triangles")
        .unwrap_or_else(|| panic!("no data-triangles: {body}"))
        .parse()
        .unwrap();
    assert_eq!(drawn, expected, "{body}");
    let filled: usize = handey_testkit::attribute(&body, "data-filled")
        .unwrap()
        .parse()
        .unwrap();
    assert!(filled > 0, "{body}");
}

#[test]
fn fig6_plan_html_shows_the_robot_and_draws_in_chromium() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("t.table");
    common::build_small_table(handey(), &table);
    let out = tmp.path().join("out");
    let table_arg = table.to_str().unwrap();
    let html = plan_html(&["--table", table_arg], &out);
    assert!(html.contains("handey — fig6-sample: plan found"));
    let json = handey_testkit::view3d_json(&html);
    let layers: Vec<&str> = json["layers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        layers,
        [
            "scene",
            "robot at start",
            "robot at approach point",
            "robot at grasp (pickup)",
            "robot at grasp (putdown)",
            "robot at departure point",
            "robot at final",
            "gripper path",
            "robot (timeline)"
        ]
    );
    // One polyline per segment of plan.json, in order and named after it.
    let plan: serde_json::Value = common::read_plan(&out.join("plan.json"));
    let segments: Vec<&str> = plan["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    let lines: Vec<&str> = json["polylines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(lines, segments);
    assert_eq!(segments.len(), 7);
    // The part carried to the putdown grasp is where the part is to go (both rounded to
    // 0.1 mm in the page).
    let held = handey_testkit::floats(
        &mesh(&json, "robot at grasp (putdown)", "l_block (held)")["vertices"],
    );
    let goal = handey_testkit::floats(&mesh(&json, "scene", "l_block at putdown")["vertices"]);
    assert_eq!(held.len(), goal.len());
    let worst = held
        .iter()
        .zip(&goal)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1.01e-4, "held part {worst} m off the putdown pose");
    // With the robot, Figure 14 shows the arm constraints where the planner evaluated them
    // (the gripper-free region outlined) and says so.
    let fig14 = std::fs::read_to_string(out.join("fig14-arm-constraints.svg")).unwrap();
    assert_eq!(fig14.matches("class=\"region-outline\"").count(), 4);
    assert!(fig14.contains("arm evaluated inside"));
    assert!(fig14.contains("--whole-window-constraints"));
    assert_draws(
        "fig6_plan_html_shows_the_robot_and_draws_in_chromium",
        &out.join("plan.html"),
        &json,
    );
    assert_timeline(
        "fig6_plan_html_shows_the_robot_and_draws_in_chromium",
        &out.join("plan.html"),
        &json,
        &segments,
    );
}

/// The timeline's slider moves the robot through every segment of the plan, in order: at the
/// middle of each segment's keyframes the page shows that segment's label, the gripper has
/// moved since the previous one, and the part is held exactly from lift-off to set-down (it
/// moves with the gripper) and rests at pickup before and at putdown after.
fn assert_timeline(test: &str, page: &Path, json: &serde_json::Value, segments: &[&str]) {
    let anim = &json["animations"][0];
    assert_eq!(anim["name"], "complete motion");
    let times = handey_testkit::floats(&anim["times"]);
    let labels: Vec<&str> = anim["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    let mut order: Vec<&str> = labels.clone();
    order.dedup();
    assert_eq!(
        order, segments,
        "one run of keyframes per segment, in order"
    );
    let Some(chromium) = handey_testkit::require_chromium_or_skip(test) else {
        return;
    };
    let names: Vec<&str> = json["animated"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    let body_i = names
        .iter()
        .position(|n| *n == "gripper body and flange")
        .unwrap();
    let part_i = names.iter().position(|n| *n == "l_block").unwrap();
    let mut previous: Option<Vec<f64>> = None;
    for seg in segments {
        let ks: Vec<usize> = (0..labels.len()).filter(|&k| labels[k] == *seg).collect();
        let k = ks[ks.len() / 2];
        let t = times[k];
        let body = handey_testkit::headless_body_tag_with(&chromium, page, &format!("#t={t}"));
        assert_eq!(
            handey_testkit::attribute(&body, "data-render"),
            Some("ok"),
            "{body}"
        );
        assert_eq!(
            handey_testkit::attribute(&body, "data-keyframe-label"),
            Some(*seg),
            "{body}"
        );
        let state = handey_testkit::attribute_json(&body, "data-animated");
        assert_eq!(state[body_i]["shown"], true, "{seg}");
        let gripper = handey_testkit::floats(&state[body_i]["position"]);
        if let Some(p) = &previous {
            let moved = p
                .iter()
                .zip(&gripper)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(moved > 1e-4, "{seg}: the gripper did not move ({moved} m)");
        }
        previous = Some(gripper.clone());
        let part = handey_testkit::floats(&state[part_i]["position"]);
        let held = matches!(*seg, "lift_off" | "transit" | "set_down");
        let at_pickup = handey_testkit::floats(&anim["poses"][0][part_i])[..3].to_vec();
        let last = labels.len() - 1;
        let at_putdown = handey_testkit::floats(&anim["poses"][last][part_i])[..3].to_vec();
        let near = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-4);
        let before_lift_off =
            segments.iter().position(|s| s == seg) < segments.iter().position(|s| *s == "lift_off");
        if held {
            assert!(
                !near(&part, &at_pickup),
                "{seg}: the part is not held: {part:?}"
            );
        } else if before_lift_off {
            assert!(near(&part, &at_pickup), "{seg}: the part left pickup early");
        } else {
            assert!(
                near(&part, &at_putdown),
                "{seg}: the part is not at putdown"
            );
        }
    }
}

#[test]
fn gripper_only_plan_html_draws_in_chromium() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let html = plan_html(&["--gripper-only"], &out);
    let json = handey_testkit::view3d_json(&html);
    let layers: Vec<&str> = json["layers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        layers,
        [
            "scene",
            "gripper at grasp (pickup)",
            "gripper at grasp (putdown)",
            "gripper path"
        ]
    );
    assert_draws(
        "gripper_only_plan_html_draws_in_chromium",
        &out.join("plan.html"),
        &json,
    );
}
