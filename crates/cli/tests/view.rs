//! `handey plan` writes plan.html, a 3-D view that draws in headless Chromium: every visible
//! triangle counted, the held part where the part goes, with the robot and gripper-only.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn handey() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_handey"));
    c.current_dir(root());
    c
}

const SCENE: &str = "fixtures/scenes/fig6-sample.ron";

/// A small table (well under a second) with the default robot and gripper, which
/// fig6-sample.ron uses (as in tests/determinism.rs).
fn build_table(out: &Path) {
    let o = handey()
        .args(["tables", "--out"])
        .arg(out)
        .args(["--box", "0.35", "-0.25", "0.2", "0.65", "0.2", "0.45"])
        .args([
            "--region-cell",
            "0.1",
            "--normals",
            "96",
            "--theta-samples",
            "32",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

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

const DATA_OPEN: &str = r#"<script id="handey-view3d-data" type="application/json">"#;

fn embedded_json(html: &str) -> serde_json::Value {
    let start = html.find(DATA_OPEN).expect("data element") + DATA_OPEN.len();
    let len = html[start..].find("</script>").expect("end of data");
    serde_json::from_str(&html[start..start + len]).expect("embedded JSON parses")
}

/// Triangles of the meshes in initially visible layers, counted from the embedded JSON.
fn visible_triangles(json: &serde_json::Value) -> usize {
    let layers = json["layers"].as_array().unwrap();
    json["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| layers[m["layer"].as_u64().unwrap() as usize]["visible"] == true)
        .map(|m| {
            let t = m["triangles"].as_array().unwrap().len();
            assert_eq!(t % 3, 0);
            t / 3
        })
        .sum()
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

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `HANDEY_CHROMIUM`, else /usr/bin/chromium, else `chromium` on PATH (as crates/render/tests).
fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("HANDEY_CHROMIUM") {
        return PathBuf::from(p);
    }
    let default = Path::new("/usr/bin/chromium");
    if default.exists() {
        return default.to_path_buf();
    }
    if let Some(path) = std::env::var_os("PATH") {
        for dir in std::env::split_paths(&path) {
            let c = dir.join("chromium");
            if c.is_file() {
                return c;
            }
        }
    }
    panic!(
        "no Chromium for the headless load test: install chromium \
         (apt-get install -y chromium) or set HANDEY_CHROMIUM"
    );
}

/// Loads the page file in headless Chromium (fresh profile, no network, killed after 60 s)
/// and returns the `<body ...>` start tag of the DOM after the scripts ran.
fn headless_body_tag(page: &Path) -> String {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("profile");
    let stdout = dir.path().join("dom.html");
    let stderr = dir.path().join("stderr.txt");
    let mut child = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--virtual-time-budget=5000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("file://{}", page.canonicalize().unwrap().display()))
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .expect("start chromium");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "chromium did not finish within 60 s; stderr:\n{}",
                std::fs::read_to_string(&stderr).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let dom = std::fs::read_to_string(&stdout).unwrap();
    let err = std::fs::read_to_string(&stderr).unwrap_or_default();
    assert!(
        status.success(),
        "chromium failed ({status}); stderr:\n{err}"
    );
    let at = dom
        .find("<body")
        .unwrap_or_else(|| panic!("no <body> in the dumped DOM; stderr:\n{err}"));
    let end = dom[at..].find('>').unwrap();
    dom[at..=at + end].to_string()
}

fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// The page draws in Chromium: `data-render="ok"`, `data-triangles` = the visible layers'
/// triangles (> 0), some of them filled.
fn assert_draws(page: &Path, json: &serde_json::Value) {
    let body = headless_body_tag(page);
    assert_eq!(attribute(&body, "data-render"), Some("ok"), "{body}");
    let expected = visible_triangles(json);
    assert!(expected > 0);
    let drawn: usize = attribute(&body, "data-triangles")
        .unwrap_or_else(|| panic!("no data-triangles: {body}"))
        .parse()
        .unwrap();
    assert_eq!(drawn, expected, "{body}");
    let filled: usize = attribute(&body, "data-filled").unwrap().parse().unwrap();
    assert!(filled > 0, "{body}");
}

#[test]
fn fig6_plan_html_shows_the_robot_and_draws_in_chromium() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("t.table");
    build_table(&table);
    let out = tmp.path().join("out");
    let table_arg = table.to_str().unwrap();
    let html = plan_html(&["--table", table_arg], &out);
    assert!(html.contains("handey — fig6-sample: plan found"));
    let json = embedded_json(&html);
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
            "gripper path"
        ]
    );
    // One polyline per segment of plan.json, in order and named after it.
    let plan: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("plan.json")).unwrap()).unwrap();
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
    let held = floats(&mesh(&json, "robot at grasp (putdown)", "l_block (held)")["vertices"]);
    let goal = floats(&mesh(&json, "scene", "l_block at putdown")["vertices"]);
    assert_eq!(held.len(), goal.len());
    let worst = held
        .iter()
        .zip(&goal)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1.01e-4, "held part {worst} m off the putdown pose");
    assert_draws(&out.join("plan.html"), &json);
}

#[test]
fn gripper_only_plan_html_draws_in_chromium() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let html = plan_html(&["--gripper-only"], &out);
    let json = embedded_json(&html);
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
    assert_draws(&out.join("plan.html"), &json);
}
