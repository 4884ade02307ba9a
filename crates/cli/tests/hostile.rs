//! Hostile inputs, full disks and closed pipes. No panic (exit 101), no
//! hang, no stale or half-replaced output; special files refused; cache problems survived.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
#![cfg(unix)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_handey"))
}

fn root() -> PathBuf {
    common::root()
}

/// The small scene of `cli.rs` (a 5 cm cube moved 15 cm sideways) with the robot `urdf`.
fn scene_text(urdf: &Path) -> String {
    format!(
        r#"Scene(
    name: "hostile-test",
    part: (
        name: "cube",
        shape: Box(size: (0.05, 0.05, 0.05)),
        pickup: (translation: (0.5, 0.05, -0.375)),
        putdown: (translation: (0.5, -0.1, -0.375)),
    ),
    obstacles: [
        (name: "table", role: Table, shape: Box(size: (0.7, 0.9, 0.05)), pose: (translation: (0.55, 0.0, -0.425))),
    ],
    robot: (urdf: "{}", base: (translation: (0.0, 0.0, -0.6718))),
    gripper: File("{}"),
    resolution: (cell: 0.002, theta_slices: 16),
)"#,
        urdf.display(),
        root().join("fixtures/grippers/parallel-jaw.ron").display()
    )
}

fn scene(dir: &Path) -> PathBuf {
    let p = dir.join("s.ron");
    std::fs::write(&p, scene_text(&root().join("fixtures/robots/puma560.urdf"))).unwrap();
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `cmd`, killing it after 60 s (a hang fails the test instead of blocking it).
fn run(cmd: &mut Command) -> Output {
    let mut child = cmd.spawn().unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("the command hung: {cmd:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn output(cmd: &mut Command) -> Output {
    run(cmd.stdout(Stdio::piped()).stderr(Stdio::piped()))
}

fn mkfifo(path: &Path) {
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

fn dev_full() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap()
}

/// A pipe whose read end is closed: writing to it fails with EPIPE.
fn closed_pipe() -> Stdio {
    let mut reader = Command::new("true").stdin(Stdio::piped()).spawn().unwrap();
    let stdin = reader.stdin.take().unwrap();
    reader.wait().unwrap();
    Stdio::from(stdin)
}

fn plan_gripper_only(scene: &Path, out: &Path) -> Command {
    let mut c = bin();
    c.args(["plan", "--gripper-only"])
        .arg(scene)
        .arg("--out")
        .arg(out);
    c
}

/// A closed or full stdout/stderr gives exit codes and messages, never a panic.
#[test]
fn closed_or_full_streams_never_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let out = tmp.path().join("out");
    // --json into a full disk: the requested output is lost, exit 2 with a message.
    let o = run(plan_gripper_only(&s, &out)
        .arg("--json")
        .stdout(dev_full())
        .stderr(Stdio::piped()));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    assert!(e.contains("cannot write to standard output"), "{e}");
    // --json into a closed pipe (`| true`).
    let o = run(plan_gripper_only(&s, &out)
        .arg("--json")
        .stdout(closed_pipe())
        .stderr(Stdio::piped()));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("Broken pipe"), "{}", stderr(&o));
    // The summary alone is informational: the plan's exit code stands.
    let o = run(plan_gripper_only(&s, &out)
        .stdout(closed_pipe())
        .stderr(dev_full()));
    assert_eq!(o.status.code(), Some(0));
    // A bad input with stderr full is still exit 2.
    let o = run(plan_gripper_only(Path::new("/no/such/scene.ron"), &out)
        .stdout(Stdio::null())
        .stderr(dev_full()));
    assert_eq!(o.status.code(), Some(2));
    // cspace's summary into a closed pipe.
    let o = run(bin()
        .args(["cspace", "--gripper-only"])
        .arg(&s)
        .arg("--out")
        .arg(tmp.path().join("cspace"))
        .stdout(closed_pipe())
        .stderr(Stdio::piped()));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // `tables 2>&1 | true`.
    let mut c = bin();
    c.args(["tables", "--out"])
        .arg(tmp.path().join("t.table"))
        .args(common::SMALL_TABLE)
        .current_dir(root());
    let o = run(c.stdout(closed_pipe()).stderr(closed_pipe()));
    assert_eq!(o.status.code(), Some(0));
}

/// `tables --out` never replaces a device, FIFO, symbolic link or folder; it is
/// refused before the build.
#[test]
fn tables_out_refuses_special_files() {
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("fifo");
    mkfifo(&fifo);
    let target = tmp.path().join("target.txt");
    std::fs::write(&target, "keep me").unwrap();
    let link = tmp.path().join("link.table");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let folder = tmp.path().join("folder");
    std::fs::create_dir(&folder).unwrap();
    for (out, kind) in [
        (Path::new("/dev/null"), "a device, FIFO or socket"),
        (fifo.as_path(), "a device, FIFO or socket"),
        (link.as_path(), "a symbolic link"),
        (folder.as_path(), "a folder"),
    ] {
        let start = Instant::now();
        let o = output(
            common::handey()
                .args(["tables", "--out"])
                .arg(out)
                .args(common::SMALL_TABLE),
        );
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}: {}",
            out.display(),
            stderr(&o)
        );
        assert!(stderr(&o).contains(kind), "{}", stderr(&o));
        assert!(start.elapsed() < Duration::from_secs(10));
    }
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
}

/// A FIFO or a device as scene, mesh or table is refused at once (it hung or ate
/// memory).
#[test]
fn fifo_and_device_inputs_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let fifo = tmp.path().join("fifo.ron");
    mkfifo(&fifo);
    for input in [fifo.as_path(), Path::new("/dev/zero")] {
        let o = output(&mut plan_gripper_only(input, &out));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    }
    let s = scene(tmp.path());
    for table in [fifo.as_path(), Path::new("/dev/zero")] {
        let o = output(
            bin()
                .arg("plan")
                .arg(&s)
                .arg("--table")
                .arg(table)
                .arg("--out")
                .arg(&out),
        );
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    }
    assert!(!out.exists());
}

/// A run removes the stale handey outputs of an earlier run in its folder (here the
/// joint-space figure a robot run wrote, which a gripper-only run does not), keeps the other
/// files, and leaves no temporaries.
#[test]
fn a_run_removes_stale_outputs_and_keeps_other_files() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    for f in ["fig15-joint-space.svg", "fig16-trajectory.svg", "notes.txt"] {
        std::fs::write(out.join(f), "old").unwrap();
    }
    std::fs::create_dir(out.join(".handey-staging-killed")).unwrap();
    let o = output(&mut plan_gripper_only(&s, &out));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(
        !names
            .iter()
            .any(|n| n.starts_with("fig15") || n.starts_with("fig16")),
        "{names:?}"
    );
    assert!(names.contains(&"notes.txt".to_string()), "{names:?}");
    assert!(names.contains(&"plan.json".to_string()), "{names:?}");
    assert!(
        names
            .iter()
            .all(|n| !n.starts_with(".handey-staging") && !n.ends_with(".tmp")),
        "{names:?}"
    );
}

/// An errored run replaces nothing (a rename failing after the first one replaced
/// plan.json and figures before).
#[test]
fn an_errored_run_replaces_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let out = tmp.path().join("out");
    std::fs::create_dir_all(out.join("fig12-grasp-approach-departure.svg")).unwrap();
    std::fs::write(out.join("fig12-grasp-approach-departure.svg/x"), "x").unwrap();
    std::fs::write(out.join("plan.json"), "old plan").unwrap();
    std::fs::write(out.join("plan.svg"), "old svg").unwrap();
    let o = output(&mut plan_gripper_only(&s, &out));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("it is a folder"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("plan.json")).unwrap(),
        "old plan"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("plan.svg")).unwrap(),
        "old svg"
    );
}

/// A second run into a folder another run holds fails fast with a clear message.
#[test]
fn a_concurrent_run_into_one_folder_fails_fast() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    // Another process holds the lock (flock(1) exec-ing sleep, as a running handey would).
    let mut holder = Command::new("flock")
        .arg("--no-fork")
        .arg(out.join(".handey.lock"))
        .args(["sleep", "60"])
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let start = Instant::now();
    let o = output(&mut plan_gripper_only(&s, &out));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("another handey run is writing into"),
        "{}",
        stderr(&o)
    );
    assert!(start.elapsed() < Duration::from_secs(5));
    holder.kill().unwrap();
    holder.wait().unwrap();
    let o = output(&mut plan_gripper_only(&s, &out));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// Control characters in a path are escaped in the one error line.
#[test]
fn control_characters_are_escaped_in_messages() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("evil\u{1b}]0;pwned\u{7}\nsecond.ron");
    let o = output(&mut plan_gripper_only(&bad, &tmp.path().join("out")));
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(!e.contains('\u{1b}') && !e.contains('\u{7}'), "{e:?}");
    assert!(e.contains("evil\\u{1b}]0;pwned\\u{7}\\nsecond.ron"), "{e}");
    // A scene name with a terminal escape (clear screen) is printed escaped in the summary.
    let text = scene_text(&root().join("fixtures/robots/puma560.urdf"))
        .replace("hostile-test", "evil\u{1b}[2Jname");
    let s = tmp.path().join("evil-name.ron");
    std::fs::write(&s, text).unwrap();
    let o = output(&mut plan_gripper_only(&s, &tmp.path().join("out")));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stdout.contains('\u{1b}'), "{stdout:?}");
}

/// A URDF copy of the PUMA with joint 2's limits replaced.
fn puma_with_joint2_limits(dir: &Path, lower: &str, upper: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("fixtures/robots/puma560.urdf")).unwrap();
    let old = r#"<limit lower="-0.7853981633974483" upper="3.9269908169872414""#;
    assert!(text.contains(old));
    let text = text.replace(old, &format!(r#"<limit lower="{lower}" upper="{upper}""#));
    let p = dir.join("puma-limits.urdf");
    std::fs::write(&p, text).unwrap();
    p
}

/// Joint limits of ±1e300 panicked ("capacity overflow", exit 101), ±100 rad ran
/// for minutes at gigabytes; both are refused on load with exit 2 naming the joint.
#[test]
fn absurd_joint_limits_are_refused_naming_the_joint() {
    let tmp = tempfile::tempdir().unwrap();
    for (lo, hi) in [("-1e300", "1e300"), ("-100", "100")] {
        let urdf = puma_with_joint2_limits(tmp.path(), lo, hi);
        let s = tmp.path().join("s.ron");
        std::fs::write(&s, scene_text(&urdf)).unwrap();
        let start = Instant::now();
        let o = output(
            bin()
                .arg("plan")
                .arg(&s)
                .arg("--no-arm-collisions")
                .arg("--out")
                .arg(tmp.path().join("out")),
        );
        let ms = start.elapsed().as_secs_f64() * 1e3;
        eprintln!("limits {lo}/{hi}: exit {:?} in {ms:.0} ms", o.status.code());
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("joint2") || e.contains("joint_2"), "{e}");
        assert!(e.contains("within ±4π rad"), "{e}");
        assert!(e.len() < 600, "{e}");
        assert!(ms < 10_000.0);
    }
}

/// A revolute joint without `<limit>` is refused with exit 2 naming it (it was
/// frozen at 0: exit 1 after a table build).
#[test]
fn a_revolute_joint_without_limit_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("fixtures/robots/puma560.urdf")).unwrap();
    let line = r#"<limit lower="-0.7853981633974483" upper="3.9269908169872414" effort="100" velocity="1.0"/>"#;
    assert!(text.contains(line));
    let urdf = tmp.path().join("no-limit.urdf");
    std::fs::write(&urdf, text.replace(line, "")).unwrap();
    let s = tmp.path().join("s.ron");
    std::fs::write(&s, scene_text(&urdf)).unwrap();
    let o = output(
        bin()
            .arg("plan")
            .arg(&s)
            .env("HANDEY_TABLES", tmp.path().join("cache"))
            .arg("--out")
            .arg(tmp.path().join("out")),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("joint2"), "{}", stderr(&o));
    assert!(!tmp.path().join("cache").exists(), "a table was built");
}

/// `HANDEY_TABLES=""` is unset (it made the current folder the cache), long robot
/// names get a bounded file name, stale hidden temporaries of killed builds are removed.
#[test]
fn cache_names_and_leftovers() {
    let tmp = tempfile::tempdir().unwrap();
    let home = tmp.path().join("home");
    let cwd = tmp.path().join("cwd");
    std::fs::create_dir_all(&cwd).unwrap();
    let urdf = root().join("fixtures/robots/puma560.urdf");
    let gripper = root().join("fixtures/grippers/parallel-jaw.ron");
    let o = output(
        bin()
            .current_dir(&cwd)
            .env("HANDEY_TABLES", "")
            .env_remove("XDG_CACHE_HOME")
            .env("HOME", &home)
            .arg("tables")
            .arg("--robot")
            .arg(&urdf)
            .arg("--gripper")
            .arg(&gripper)
            .args(common::SMALL_TABLE),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_dir(&cwd).unwrap().count(),
        0,
        "wrote into the current folder"
    );
    let cache = home.join(".cache/handey");
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);

    // A 300-character robot name, and a temporary left by a killed build (no such process).
    let text = std::fs::read_to_string(&urdf).unwrap();
    let long = "r".repeat(300);
    let text = text.replace(
        r#"<robot name="puma560">"#,
        &format!(r#"<robot name="{long}">"#),
    );
    let long_urdf = tmp.path().join("long.urdf");
    std::fs::write(&long_urdf, text).unwrap();
    let stale = cache.join(".puma560-gripper-80e7abba-v2-0.table.999999999.tmp");
    std::fs::write(&stale, "half a table").unwrap();
    let o = output(
        bin()
            .current_dir(&cwd)
            .env("HANDEY_TABLES", &cache)
            .arg("tables")
            .arg("--robot")
            .arg(&long_urdf)
            .arg("--gripper")
            .arg(&gripper)
            .args(common::SMALL_TABLE),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stale.exists(), "the stale temporary was not removed");
    let names: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(names.iter().all(|n| n.len() < 120), "{names:?}");
}

/// An unusable cache (a file where the cache folder goes) does not throw the built
/// table away: the run plans with it and warns that it could not be cached.
#[test]
fn an_unusable_cache_still_plans_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let not_a_folder = tmp.path().join("cache-is-a-file");
    std::fs::write(&not_a_folder, "x").unwrap();
    let o = output(
        bin()
            .env("HANDEY_TABLES", &not_a_folder)
            .arg("plan")
            .arg(&s)
            .arg("--no-motion")
            .arg("--out")
            .arg(tmp.path().join("out")),
    );
    let e = stderr(&o);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{e}");
    assert!(e.contains("cannot be cached"), "{e}");
    assert!(tmp.path().join("out/plan.json").is_file());
}

/// The "rebuild it with `handey tables ...`" hint is a command that works, also when
/// the gripper is in the scene (it passed the scene file as `--gripper`, which failed).
#[test]
fn the_rebuild_hint_is_a_working_command() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("small.table");
    common::build_small_table(common::handey(), &table);
    // The scene's own gripper (inline, narrower fingers) is not the table's.
    let text = scene_text(&root().join("fixtures/robots/puma560.urdf")).replace(
        &format!(
            "File(\"{}\")",
            root().join("fixtures/grippers/parallel-jaw.ron").display()
        ),
        "Inline(Gripper(finger: (thickness: 0.008, width: 0.012, length: 0.03), body: (0.12, 0.04, 0.05), \
         flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008))",
    );
    let s = tmp.path().join("inline.ron");
    std::fs::write(&s, text).unwrap();
    let plan = |table: &Path| {
        output(
            bin()
                .arg("plan")
                .arg(&s)
                .arg("--no-motion")
                .arg("--table")
                .arg(table)
                .arg("--out")
                .arg(tmp.path().join("out")),
        )
    };
    let o = plan(&table);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    let hint = e
        .split("rebuild it with `")
        .nth(1)
        .and_then(|rest| rest.split('`').next())
        .unwrap_or_else(|| panic!("no rebuild hint: {e}"));
    let words: Vec<&str> = hint.split_whitespace().collect();
    assert_eq!(words[0], "handey", "{hint}");
    let o = output(common::handey().args(&words[1..]));
    assert_eq!(o.status.code(), Some(0), "{hint}: {}", stderr(&o));
    let o = plan(&table);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
}

/// `handey cspace` held its whole dump in memory (21 GB at the finest accepted
/// settings). It now streams the slices; a dump larger than its limit (or the free disk) is
/// refused before any slice is built, with the figure and what to change, and creates
/// nothing. A 1.3 m plate at 0.1 mm cells and 4096 slices (2.4·10^8 cells, about 500 GB of
/// images) is refused within seconds.
#[test]
fn a_cspace_dump_too_large_is_refused_with_the_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("fixtures/bad/huge-grid.ron"))
        .unwrap()
        .replace("Box(size: (2.0, 2.0, 0.05))", "Box(size: (1.3, 1.3, 0.05))")
        .replace(
            "../robots/",
            &format!("{}/", root().join("fixtures/robots").display()),
        )
        .replace(
            "../grippers/",
            &format!("{}/", root().join("fixtures/grippers").display()),
        );
    let s = tmp.path().join("plate.ron");
    std::fs::write(&s, text).unwrap();
    let out = tmp.path().join("dump");
    let start = Instant::now();
    let o = output(
        bin()
            .args(["cspace", "--gripper-only"])
            .arg(&s)
            .arg("--out")
            .arg(&out),
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("handey cspace would write 32777 files of about")
            && e.contains("more than the limit of handey cspace (17179869184 bytes)")
            && e.contains("--phase pickup")
            && e.contains("--slices K"),
        "{e}"
    );
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    assert!(!out.exists(), "a refused dump creates nothing");
    // Into an existing folder: its files are kept, no staging folder is left.
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("meta.json"), "old").unwrap();
    let o = output(
        bin()
            .args(["cspace", "--gripper-only"])
            .arg(&s)
            .arg("--out")
            .arg(&out),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("meta.json")).unwrap(),
        "old"
    );
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, [".handey.lock", "meta.json"]);
}

/// The streamed dump: every file of both phases is written, the files of an
/// earlier dump with more slices are removed, and a run that fails half-way (a folder where
/// a slice's image goes) replaces nothing.
#[test]
fn a_streamed_cspace_dump_is_all_or_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(tmp.path());
    let out = tmp.path().join("dump");
    let dump = |slices: &str| {
        output(
            bin()
                .args(["cspace", "--gripper-only", "--slices", slices])
                .arg(&s)
                .arg("--out")
                .arg(&out),
        )
    };
    let o = dump("6");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    // meta + 4 × 6 footprints + 2 × (4 obstacles + 2 × 6 slices)
    assert!(stdout.contains("wrote 57 files"), "{stdout}");
    assert!(out.join("putdown/cspace-5.pbm").is_file());
    let o = dump("4");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.join("putdown/cspace-3.pbm").is_file());
    assert!(
        !out.join("putdown/cspace-5.pbm").exists(),
        "stale slice kept"
    );
    let before = std::fs::read(out.join("meta.json")).unwrap();
    std::fs::remove_file(out.join("putdown/cspace-2.pbm")).unwrap();
    std::fs::create_dir(out.join("putdown/cspace-2.pbm")).unwrap();
    let o = dump("6");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("it is a folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("meta.json")).unwrap(), before);
    assert!(!out.join("putdown/cspace-5.pbm").exists());
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with(".handey-staging-"), "{name}");
    }
}

/// A part overlapping an obstacle where it rests got exit 1 with misleading
/// reasons; now exit 2 and one line naming the phase, the part and the obstacle.
#[test]
fn a_part_overlapping_an_obstacle_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let text = scene_text(&root().join("fixtures/robots/puma560.urdf")).replace(
        "    ],\n    robot",
        "        (name: \"crate\", shape: Box(size: (0.04, 0.04, 0.04)), pose: (translation: (0.5, -0.06, -0.38))),\n    ],\n    robot",
    );
    let s = tmp.path().join("overlap.ron");
    std::fs::write(&s, text).unwrap();
    let out = tmp.path().join("out");
    let o = output(&mut plan_gripper_only(&s, &out));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("at putdown the part 'cube' overlaps the obstacle 'crate' (by 5.000 mm)")
            && e.contains("move the part's putdown pose or the obstacle"),
        "{e}"
    );
    assert!(!out.exists());
    // The same crate beside the part (touching it) plans.
    let text = std::fs::read_to_string(&s)
        .unwrap()
        .replace("(0.5, -0.06, -0.38)", "(0.5, -0.055, -0.38)");
    std::fs::write(&s, text).unwrap();
    let o = output(&mut plan_gripper_only(&s, &out));
    assert_ne!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// Control characters in object names reach the SVG figures and the HTML page as
/// visible escapes: every SVG parses as XML 1.0, no output has a raw control character.
#[test]
fn control_characters_in_names_keep_svg_and_html_well_formed() {
    let tmp = tempfile::tempdir().unwrap();
    let text = scene_text(&root().join("fixtures/robots/puma560.urdf"))
        .replace("hostile-test", "evil\u{1b}]0;pwned\u{7}<scene>&")
        .replace("name: \"cube\"", "name: \"cube\u{1b}[2J\u{0}\u{9b}\"")
        .replace("name: \"table\"", "name: \"table\u{8}\u{7f}\"");
    let s = tmp.path().join("names.ron");
    std::fs::write(&s, text).unwrap();
    let out = tmp.path().join("out");
    let o = output(&mut plan_gripper_only(&s, &out));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut checked = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.ends_with(".svg") || name.ends_with(".html")) {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let raw: Vec<char> = text
            .chars()
            .filter(|c| c.is_control() && !matches!(c, '\t' | '\n' | '\r'))
            .collect();
        assert!(raw.is_empty(), "{name}: raw {raw:?}");
        if name.ends_with(".svg") {
            for event in xml::reader::EventReader::from_str(&text) {
                if let Err(e) = event {
                    panic!("{name} is not well-formed XML: {e}");
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 3, "{checked} outputs checked");
    let svg = std::fs::read_to_string(out.join("plan.svg")).unwrap();
    assert!(svg.contains("\\u{1b}"), "the names are shown escaped");
    let html = std::fs::read_to_string(out.join("plan.html")).unwrap();
    assert!(
        html.contains("evil\\u{1b}]0;pwned\\u{7}&lt;scene&gt;&amp;"),
        "the title is escaped"
    );
}
