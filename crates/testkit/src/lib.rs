//! Test support shared by handey's integration tests (a dev-dependency only, never published):
//! loading an HTML page in headless Chromium and reading back the `<body>` tag after its
//! scripts ran, as the 3-D view's load tests do ([`headless_body_tag`], [`attribute`]), and
//! reading the geometry a `handey_render::View3d` page embeds ([`view3d_json`], [`floats`]).
//!
//! Chromium is found at `HANDEY_CHROMIUM`, else `/usr/bin/chromium`, else `chromium` on the
//! `PATH` ([`chromium`]); without it the tests fail and say how to install it (CI installs it
//! in `.ci/run`). The functions panic on failure: they are test assertions.
//!
//! ```
//! let tag = r#"<body data-render="ok" data-triangles="12">"#;
//! assert_eq!(handey_testkit::attribute(tag, "data-render"), Some("ok"));
//! assert_eq!(handey_testkit::attribute(tag, "data-filled"), None);
//! ```
// Test support: a failure is a failed test, so panicking with the reason is the point.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Chromium's executable: `HANDEY_CHROMIUM`, else /usr/bin/chromium, else `chromium` on PATH.
///
/// # Panics
/// When none is found, with the command that installs it.
pub fn chromium() -> PathBuf {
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

/// Loads the page file in headless Chromium (fresh profile, no network, virtual time budget
/// 5 s, killed after 60 s) and returns the `<body ...>` start tag of the DOM after the scripts
/// ran.
///
/// # Panics
/// When Chromium is missing, fails, times out or dumps no `<body>`.
pub fn headless_body_tag(page: &Path) -> String {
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

/// The value of attribute `name` in an HTML start tag, if present.
pub fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// The opening tag of the JSON a `View3d` page embeds.
const VIEW3D_DATA_OPEN: &str = r#"<script id="handey-view3d-data" type="application/json">"#;

/// The geometry embedded in a `handey_render::View3d` page, parsed.
///
/// # Panics
/// When the page has no data element or its JSON does not parse.
pub fn view3d_json(html: &str) -> serde_json::Value {
    let start = html.find(VIEW3D_DATA_OPEN).expect("data element") + VIEW3D_DATA_OPEN.len();
    let len = html[start..].find("</script>").expect("end of data");
    serde_json::from_str(&html[start..start + len]).expect("embedded JSON parses")
}

/// A JSON array of numbers as `f64`s.
///
/// # Panics
/// When `v` is not an array of numbers.
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
