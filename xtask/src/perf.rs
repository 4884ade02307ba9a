//! `cargo xtask perf`: runs the report benches, writes `docs/perf/*.json`, the log-log plot
//! `docs/perf/scanline-vs-n.svg` and `docs/PERFORMANCE.md` from one run's figures.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use clap::Args;
use handey_cli::tables::{TablesArgs, build_tables};
use serde_json::{Value, json};

/// Options of `cargo xtask perf`.
#[derive(Args, Debug, Clone)]
pub struct PerfArgs {
    /// Skip the default-table build (about 10-20 s on two cores); its rows say "not run".
    #[arg(long)]
    pub no_table: bool,
    /// Largest scanline grid side (the report runs 128 .. this, doubling).
    #[arg(long, default_value_t = 2048)]
    pub max_grid: u32,
}

/// One divan result row.
#[derive(Debug, Clone)]
struct Entry {
    bench: String,
    path: String,
    fastest: f64,
    slowest: f64,
    median: f64,
    mean: f64,
    samples: u64,
    iters: u64,
}

/// A divan time like `6.276 ms` in seconds.
fn parse_time(value: &str, unit: &str) -> Option<f64> {
    let v: f64 = value.parse().ok()?;
    let scale = match unit {
        "ps" => 1e-12,
        "ns" => 1e-9,
        "µs" | "us" => 1e-6,
        "ms" => 1e-3,
        "s" => 1.0,
        _ => return None,
    };
    Some(v * scale)
}

/// Parses divan's tree output (`├─ name  fastest │ slowest │ median │ mean │ samples │ iters`,
/// groups nested by three characters per level) into rows with `/`-joined paths.
fn parse_divan(bench: &str, stdout: &str) -> Vec<Entry> {
    let mut out = Vec::new();
    let mut stack: Vec<String> = Vec::new();
    for line in stdout.lines() {
        let Some(start) = line.find(|c: char| !"│├╰─ ".contains(c)) else {
            continue;
        };
        let prefix_chars = line[..start].chars().count();
        if prefix_chars == 0 || !line.contains('│') {
            continue; // the header row (bench name, column titles) or other output
        }
        let depth = prefix_chars / 3;
        let cols: Vec<&str> = line[start..].split('│').map(str::trim).collect();
        let mut first = cols[0].split_whitespace();
        let Some(name) = first.next() else { continue };
        stack.truncate(depth.saturating_sub(1));
        stack.push(name.to_string());
        let (Some(v), Some(u)) = (first.next(), first.next()) else {
            continue; // a group row
        };
        let t = |s: &str| {
            let mut it = s.split_whitespace();
            parse_time(it.next().unwrap_or(""), it.next().unwrap_or(""))
        };
        let (Some(fastest), Some(slowest), Some(median), Some(mean)) = (
            parse_time(v, u),
            cols.get(1).and_then(|s| t(s)),
            cols.get(2).and_then(|s| t(s)),
            cols.get(3).and_then(|s| t(s)),
        ) else {
            continue;
        };
        out.push(Entry {
            bench: bench.to_string(),
            path: stack.join("/"),
            fastest,
            slowest,
            median,
            mean,
            samples: cols.get(4).and_then(|s| s.parse().ok()).unwrap_or(0),
            iters: cols.get(5).and_then(|s| s.parse().ok()).unwrap_or(0),
        });
    }
    out
}

/// Human time: `39.0 µs`, `2.77 ms`, `1.20 s`.
fn fmt_s(s: f64) -> String {
    if s < 1e-6 {
        format!("{:.0} ns", s * 1e9)
    } else if s < 1e-3 {
        format!("{:.1} µs", s * 1e6)
    } else if s < 1.0 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

fn run_capture(cmd: &mut Command, what: &str) -> Result<String, String> {
    eprintln!("perf: {what}");
    let o = cmd
        .output()
        .map_err(|e| format!("cannot run {what}: {e}"))?;
    if !o.status.success() {
        return Err(format!(
            "{what} failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .rev()
                .take(15)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<Vec<_>>()
                .join("\n")
        ));
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

fn cmd_output(program: &str, args: &[&str]) -> String {
    Command::new(program)
        .args(args)
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default()
}

fn machine() -> Value {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name"))
        .map(|l| l.trim_start_matches([' ', '\t', ':']).to_string())
        .unwrap_or_else(|| "unknown".into());
    let mem_kb: u64 = std::fs::read_to_string("/proc/meminfo")
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|l| l.split_whitespace().next()?.parse().ok())
        .unwrap_or(0);
    json!({
        "nproc": std::thread::available_parallelism().map_or(0, |n| n.get()),
        "cpu": cpu,
        "memory_gib": (mem_kb as f64 / 1048576.0 * 10.0).round() / 10.0,
        "rustc": cmd_output("rustc", &["-V"]),
        "os": cmd_output("uname", &["-sr"]),
        "date_utc": cmd_output("date", &["-u", "+%Y-%m-%d %H:%M UTC"]),
        "git_commit": cmd_output("git", &["rev-parse", "--short", "HEAD"]),
        "git_dirty": Command::new("git")
            .args(["status", "--porcelain", "--untracked-files=no"])
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default()
            .lines()
            .filter_map(|l| l.get(3..))
            .filter(|p| !p.starts_with("docs/perf") && *p != "docs/PERFORMANCE.md")
            .collect::<Vec<_>>()
            .join(", "),
    })
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ")
}

/// The log-log plot of time per slice against N.
fn plot_svg(grids: &[Value]) -> String {
    let (w, h) = (720.0, 480.0);
    let (left, right, top, bottom) = (90.0, 200.0, 50.0, 70.0);
    let (pw, ph) = (w - left - right, h - top - bottom);
    let ns: Vec<f64> = grids.iter().filter_map(|g| g["n"].as_f64()).collect();
    let (xmin, xmax) = (
        ns.iter().copied().fold(f64::INFINITY, f64::min).log2(),
        ns.iter().copied().fold(f64::NEG_INFINITY, f64::max).log2(),
    );
    let series = [
        ("run_length_s", "run-length scan-line", "#1f77b4", ""),
        ("bitmap_word_s", "word-parallel bitmap", "#9467bd", "4 2"),
        ("fft_pair_f32_s", "pair-packed FFT, f32", "#ff7f0e", "6 3"),
        ("fft_s", "FFT baseline (rustfft)", "#d62728", "8 4"),
        ("dense_s", "dense array baseline", "#2ca02c", "2 4"),
    ];
    let values: Vec<f64> = grids
        .iter()
        .flat_map(|g| series.iter().filter_map(move |s| g[s.0].as_f64()))
        .filter(|v| *v > 0.0)
        .collect();
    let ymin = values
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .log10()
        .floor();
    let ymax = values
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
        .log10()
        .ceil();
    let (xspan, yspan) = ((xmax - xmin).max(1.0), (ymax - ymin).max(1.0));
    let px = |n: f64| left + (n.log2() - xmin) / xspan * pw;
    let py = |t: f64| top + ph - (t.log10() - ymin) / yspan * ph;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="28" text-anchor="middle" font-size="15">C-space slice: time per slice against grid side N (log-log)</text>"#,
        left + pw / 2.0
    );
    // Grid lines and ticks: decades on y (with 2 and 5 minor lines), every N on x.
    let label = |e: i32| match e {
        -9 => "1 ns".to_string(),
        -8 => "10 ns".into(),
        -7 => "100 ns".into(),
        -6 => "1 µs".into(),
        -5 => "10 µs".into(),
        -4 => "100 µs".into(),
        -3 => "1 ms".into(),
        -2 => "10 ms".into(),
        -1 => "100 ms".into(),
        0 => "1 s".into(),
        1 => "10 s".into(),
        e => format!("1e{e} s"),
    };
    let (e0, e1) = (ymin as i32, ymax as i32);
    for e in e0..=e1 {
        let v = 10f64.powi(e);
        let y = py(v);
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#bbb"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            left + pw,
            left - 8.0,
            y + 4.0,
            label(e)
        );
        if e < e1 {
            for m in [2.0, 5.0] {
                let y = py(v * m);
                let _ = writeln!(
                    s,
                    r##"<line x1="{left}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#eee"/>"##,
                    left + pw
                );
            }
        }
    }
    for &n in &ns {
        let x = px(n);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{n}</text>"##,
            top + ph,
            top + ph + 20.0
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">grid side N (N × N cells, 1 m square scene)</text>"#,
        left + pw / 2.0,
        h - 22.0
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(22 {:.1}) rotate(-90)" text-anchor="middle">time per slice (mean of 4 θ, one core)</text>"#,
        top + ph / 2.0
    );
    for (k, (key, name, colour, dash)) in series.iter().enumerate() {
        let pts: Vec<(f64, f64)> = grids
            .iter()
            .filter_map(|g| Some((px(g["n"].as_f64()?), py(g[*key].as_f64()?))))
            .collect();
        let path: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2.5" stroke-dasharray="{dash}"/>"#,
            path.join(" ")
        );
        for (x, y) in &pts {
            let _ = writeln!(
                s,
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="{colour}"/>"#
            );
        }
        let ly = top + 20.0 + 26.0 * k as f64;
        let lx = left + pw + 15.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="2.5" stroke-dasharray="{dash}"/><circle cx="{}" cy="{ly}" r="4" fill="{colour}"/><text x="{}" y="{}">{name}</text>"#,
            lx + 30.0,
            lx + 15.0,
            lx + 36.0,
            ly + 4.0
        );
    }
    if let Some(last) = grids.iter().rev().find(|g| g["dense_s"].as_f64().is_some()) {
        let n = last["n"].as_f64().unwrap_or(0.0);
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" font-size="12" fill="#2ca02c">dense: run up to {n}² only</text>"##,
            left + pw + 15.0,
            top + 20.0 + 26.0 * 3.0 + 4.0
        );
    }
    s.push_str("</svg>\n");
    s
}

/// Target rows: (area, what, measured seconds or bytes, limit, "≤"/"≥", display of measured).
struct Target {
    /// The part of the system measured (a crate or a stage).
    area: &'static str,
    what: String,
    measured: Option<f64>,
    limit: f64,
    at_least: bool,
    shown: String,
    /// The fastest sample (divan rows), shown beside the median and consulted when the
    /// median misses.
    fastest: Option<f64>,
}

impl Target {
    fn meets(&self, v: f64) -> bool {
        (self.at_least && v >= self.limit) || (!self.at_least && v <= self.limit)
    }

    fn status(&self) -> &'static str {
        match self.measured {
            None => "not measured",
            Some(v) if self.meets(v) => "**met**",
            Some(_) if self.fastest.is_some_and(|f| self.meets(f)) => {
                "**not met** at the median (the fastest sample meets it: load-sensitive)"
            }
            Some(_) => "**not met**",
        }
    }

    /// The measured figure for the table: the median, with the fastest sample beside it.
    fn shown(&self) -> String {
        match self.fastest {
            Some(f) if self.measured.is_some() => format!("{} (fastest {})", self.shown, fmt_s(f)),
            _ => self.shown.clone(),
        }
    }
}

/// Runs everything and writes the files.
///
/// # Errors
/// A bench that fails to build or run, or IO.
pub fn perf(args: &PerfArgs) -> Result<(), String> {
    let started = Instant::now();
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let perf_dir = root.join("docs/perf");
    std::fs::create_dir_all(&perf_dir)
        .map_err(|e| format!("create {}: {e}", perf_dir.display()))?;
    let load_start = load_average();
    let machine = machine();

    // 1. Scanline report (its own harness: best of ten batches, same slices for all methods).
    let scan_json_path = perf_dir.join("scanline.json");
    let scan_md = run_capture(
        Command::new("cargo")
            .current_dir(&root)
            .args([
                "bench",
                "-p",
                "handey-scanline",
                "--bench",
                "cspace_report",
                "--",
            ])
            .arg(args.max_grid.to_string())
            .env("HANDEY_PERF_JSON", &scan_json_path)
            .env("RAYON_NUM_THREADS", "1"),
        "cargo bench -p handey-scanline --bench cspace_report",
    )?;
    let scan: Value = serde_json::from_str(
        &std::fs::read_to_string(&scan_json_path)
            .map_err(|e| format!("read {}: {e}", scan_json_path.display()))?,
    )
    .map_err(|e| format!("parse {}: {e}", scan_json_path.display()))?;
    let agree_all = !scan_md.contains("| NO |");

    // 2. The divan benches, one core each.
    let mut entries = Vec::new();
    let mut planner_counts = String::new();
    let mut samplers = String::new();
    for (pkg, bench) in [
        ("handey-projection", "projection"),
        ("handey-kinematics", "kinematics"),
        ("handey-armspace", "armspace"),
        ("handey-planner", "planner"),
        ("handey-planner", "execution"),
        ("handey-planner", "samplers"),
        ("handey-gross", "gross"),
    ] {
        let out = run_capture(
            Command::new("cargo")
                .current_dir(&root)
                .args(["bench", "-p", pkg, "--bench", bench])
                .env("RAYON_NUM_THREADS", "1"),
            &format!("cargo bench -p {pkg} --bench {bench}"),
        )?;
        if bench == "samplers" {
            samplers = samplers_section(&out);
        }
        if bench == "planner"
            && let Some(l) = out.lines().find(|l| l.starts_with("fig6-sample"))
        {
            planner_counts = l.to_string();
        }
        entries.extend(parse_divan(bench, &out));
    }
    let divan_json: Vec<Value> = entries
        .iter()
        .map(|e| {
            json!({"bench": e.bench, "name": e.path, "fastest_s": e.fastest, "slowest_s": e.slowest,
                   "median_s": e.median, "mean_s": e.mean, "samples": e.samples, "iters": e.iters})
        })
        .collect();
    let find = |bench: &str, path: &str| {
        entries
            .iter()
            .find(|e| e.bench == bench && e.path == path)
            .cloned()
    };
    let median = |bench: &str, path: &str| find(bench, path).map(|e| e.median);
    let fastest = |bench: &str, path: &str| find(bench, path).map(|e| e.fastest);
    let complete = entries
        .iter()
        .find(|e| e.bench == "planner" && e.path.split('/').next() == Some("complete_plan"))
        .cloned();

    // 3. The default table, in process, on all cores.
    let table = if args.no_table {
        None
    } else {
        let tmp = std::env::temp_dir().join(format!("handey-perf-{}.table", std::process::id()));
        eprintln!("perf: default table build (handey tables, all cores)");
        let t = Instant::now();
        build_tables(&TablesArgs {
            robot: root.join("fixtures/robots/puma560.urdf"),
            gripper: root.join("fixtures/grippers/parallel-jaw.ron"),
            ..TablesArgs::defaults(Some(tmp.clone()))
        })
        .map_err(|e| format!("table build: {e}"))?;
        let secs = t.elapsed().as_secs_f64();
        let bytes = std::fs::metadata(&tmp).map(|m| m.len()).unwrap_or(0);
        let _ = std::fs::remove_file(&tmp);
        Some((secs, bytes))
    };

    let wall = started.elapsed().as_secs_f64();
    let load_end = load_average();
    let grids: Vec<Value> = scan["grids"].as_array().cloned().unwrap_or_default();
    let grid = |n: u64| grids.iter().find(|g| g["n"].as_u64() == Some(n));
    let g_f = |n: u64, k: &str| grid(n).and_then(|g| g[k].as_f64());

    // Targets by area.
    let ratio = |n: u64, k: &str| Some(g_f(n, k)? / g_f(n, "run_length_s")?);
    let targets = vec![
        Target {
            area: "scanline",
            what: "C-space slice at 256² ≤ 30 µs (one core)".into(),
            measured: g_f(256, "run_length_s"),
            limit: 30e-6,
            fastest: None,
            at_least: false,
            shown: g_f(256, "run_length_s").map_or("—".into(), fmt_s),
        },
        Target {
            area: "scanline",
            what: "≥ 10× faster than the FFT baseline (f64, complex) at 256²".into(),
            measured: ratio(256, "fft_s"),
            limit: 10.0,
            fastest: None,
            at_least: true,
            shown: ratio(256, "fft_s").map_or("—".into(), |r| format!("{r:.1}×")),
        },
        Target {
            area: "scanline",
            what: "faster than the pair-packed FFT (f64) at 256² (ratio as measured)".into(),
            measured: ratio(256, "fft_pair_f64_s"),
            limit: 1.0,
            fastest: None,
            at_least: true,
            shown: ratio(256, "fft_pair_f64_s").map_or("—".into(), |r| format!("{r:.1}×")),
        },
        Target {
            area: "scanline",
            what: "faster than the pair-packed FFT (f32) at 256² (ratio as measured)".into(),
            measured: ratio(256, "fft_pair_f32_s"),
            limit: 1.0,
            fastest: None,
            at_least: true,
            shown: ratio(256, "fft_pair_f32_s").map_or("—".into(), |r| format!("{r:.1}×")),
        },
        Target {
            area: "scanline",
            what: "faster than the word-parallel bitmap at 256² (ratio as measured)".into(),
            measured: ratio(256, "bitmap_word_s"),
            limit: 1.0,
            fastest: None,
            at_least: true,
            shown: ratio(256, "bitmap_word_s").map_or("—".into(), |r| format!("{r:.1}×")),
        },
        Target {
            area: "scanline",
            what: "≥ 100× faster than the dense reference at 256²".into(),
            measured: ratio(256, "dense_s"),
            limit: 100.0,
            fastest: None,
            at_least: true,
            shown: ratio(256, "dense_s").map_or("—".into(), |r| format!("{r:.0}×")),
        },
        Target {
            area: "scanline",
            what: "C-space slice at 1024² ≤ 1 ms".into(),
            measured: g_f(1024, "run_length_s"),
            limit: 1e-3,
            fastest: None,
            at_least: false,
            shown: g_f(1024, "run_length_s").map_or("—".into(), fmt_s),
        },
        Target {
            area: "projection",
            what: "whole projection step, fig6-sample at 2 mm ≤ 1 ms".into(),
            measured: median("projection", "whole_projection_step"),
            limit: 1e-3,
            fastest: fastest("projection", "whole_projection_step"),
            at_least: false,
            shown: median("projection", "whole_projection_step").map_or("—".into(), fmt_s),
        },
        Target {
            area: "kinematics",
            what: "IK, all branches, one pose ≤ 5 µs".into(),
            measured: median("kinematics", "ik_all_branches"),
            limit: 5e-6,
            fastest: fastest("kinematics", "ik_all_branches"),
            at_least: false,
            shown: median("kinematics", "ik_all_branches").map_or("—".into(), fmt_s),
        },
        Target {
            area: "kinematics",
            what: "table query ≤ 1 µs".into(),
            measured: median("kinematics", "table_query"),
            limit: 1e-6,
            fastest: fastest("kinematics", "table_query"),
            at_least: false,
            shown: median("kinematics", "table_query").map_or("—".into(), fmt_s),
        },
        Target {
            area: "kinematics",
            what: "default-settings table load (PUMA, 1 MB) ≤ 3 ms".into(),
            measured: median("kinematics", "table_load"),
            limit: 3e-3,
            fastest: fastest("kinematics", "table_load"),
            at_least: false,
            shown: median("kinematics", "table_load").map_or("—".into(), fmt_s),
        },
        Target {
            area: "kinematics",
            what: "default table build ≤ 60 s on this machine".into(),
            measured: table.map(|t| t.0),
            limit: 60.0,
            fastest: None,
            at_least: false,
            shown: table.map_or("not run (--no-table)".into(), |t| format!("{:.1} s", t.0)),
        },
        Target {
            area: "kinematics",
            what: "default table file ≤ 20 MB".into(),
            measured: table.map(|t| t.1 as f64),
            limit: 20e6,
            fastest: None,
            at_least: false,
            shown: table.map_or("not run (--no-table)".into(), |t| {
                format!("{:.2} MB", t.1 as f64 / 1e6)
            }),
        },
        Target {
            area: "armspace",
            what: "arm constraint, one phase of fig6-sample, 64 slices ≤ 50 ms".into(),
            measured: median("armspace", "fig6_pickup_64_slices"),
            limit: 50e-3,
            fastest: fastest("armspace", "fig6_pickup_64_slices"),
            at_least: false,
            shown: median("armspace", "fig6_pickup_64_slices").map_or("—".into(), fmt_s),
        },
        Target {
            area: "planner",
            what: "fig6-sample end to end, table loaded, 2 mm, 64 slices ≤ 10 ms".into(),
            measured: median("planner", "plan_end_to_end"),
            limit: 10e-3,
            fastest: fastest("planner", "plan_end_to_end"),
            at_least: false,
            shown: median("planner", "plan_end_to_end").map_or("—".into(), fmt_s),
        },
        Target {
            area: "planner",
            what: "one-regrasp plan of regrasp-turn-over, complete motion ≤ 1 s".into(),
            measured: median("planner", "regrasp_turn_over"),
            limit: 1.0,
            fastest: fastest("planner", "regrasp_turn_over"),
            at_least: false,
            shown: median("planner", "regrasp_turn_over").map_or("—".into(), fmt_s),
        },
        Target {
            area: "planner",
            what: "full C-space (all slices, both phases, arm collisions) ≤ 20 ms".into(),
            measured: median("planner", "full_cspace/true"),
            limit: 20e-3,
            fastest: fastest("planner", "full_cspace/true"),
            at_least: false,
            shown: median("planner", "full_cspace/true").map_or("—".into(), fmt_s),
        },
        Target {
            area: "gross motion",
            what: "complete pick-and-place, fig6-sample (all five segments, with lift-off and set-down) ≤ 20 ms".into(),
            measured: complete.as_ref().map(|e| e.median),
            limit: 20e-3,
            fastest: complete.as_ref().map(|e| e.fastest),
            at_least: false,
            shown: complete
                .as_ref()
                .map_or("no `complete_plan` bench entry yet".into(), |e| {
                    fmt_s(e.median)
                }),
        },
        Target {
            area: "execution",
            what: "time parameterisation of fig6-sample's complete plan (7 segments) ≤ 5 ms".into(),
            measured: median("execution", "fig6_parameterize_7_segments"),
            limit: 5e-3,
            fastest: fastest("execution", "fig6_parameterize_7_segments"),
            at_least: false,
            shown: median("execution", "fig6_parameterize_7_segments").map_or("—".into(), fmt_s),
        },
    ];
    let targets_json: Vec<Value> = targets
        .iter()
        .map(|t| {
            json!({"area": t.area, "target": t.what, "measured": t.measured, "limit": t.limit,
                   "fastest": t.fastest, "status": t.status().replace('*', "")})
        })
        .collect();

    // Files.
    let write = |name: &str, text: String| -> Result<(), String> {
        let p = perf_dir.join(name);
        std::fs::write(&p, text).map_err(|e| format!("write {}: {e}", p.display()))
    };
    let pretty = |v: &Value| serde_json::to_string_pretty(v).unwrap_or_default() + "\n";
    let mut machine_run = machine.clone();
    machine_run["load_average_start"] = json!(load_start);
    machine_run["load_average_end"] = json!(load_end);
    machine_run["perf_wall_s"] = json!((wall * 10.0).round() / 10.0);
    write("machine.json", pretty(&machine_run))?;
    write("benches.json", pretty(&json!(divan_json)))?;
    write(
        "table.json",
        pretty(&json!(table.map(|t| json!({"build_wall_s": t.0, "file_bytes": t.1,
            "settings": "default: 6 x 8 x 5 cells of 0.1 m, 512 normals, 128 θ samples, all cores"})))),
    )?;
    write("targets.json", pretty(&json!(targets_json)))?;
    write("scanline-vs-n.svg", plot_svg(&grids))?;
    let mut md = report_md(
        &machine_run,
        &scan,
        &entries,
        complete.as_ref(),
        table,
        &targets,
        &planner_counts,
        agree_all,
    );
    md.push_str(&samplers);
    let md_path = root.join("docs/PERFORMANCE.md");
    std::fs::write(&md_path, md).map_err(|e| format!("write {}: {e}", md_path.display()))?;
    eprintln!(
        "perf: wrote docs/PERFORMANCE.md and docs/perf/ in {:.0} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The section of `cargo bench -p handey-planner --bench samplers`: the table it prints
/// before divan's (per scene the planner's and the sampler's interleaved medians and their
/// ratio) with the load averages around it.
fn samplers_section(out: &str) -> String {
    let mut s = String::from(
        "\n## The grasp planner against the samplers\n\n\
         `cargo bench -p handey-planner --bench samplers`: per fixture scene the grasp plan \
         (`--no-motion`) beside the first-hit sampler (same exact checks, same grid and θ \
         slices), per infeasible scene (`fixtures/scenes/infeasible/`) the planner's \"no plan\" \
         beside the exhaustive sampler; interleaved medians from one run, ratio sampler / \
         planner (> 1: the planner is faster).\n\n",
    );
    for line in out.lines() {
        if line.starts_with('|') {
            s.push_str(line);
            s.push('\n');
        } else if line.starts_with("load average") {
            // A paragraph of its own: a table needs a blank line on either side.
            if !s.ends_with("\n\n") {
                s.push('\n');
            }
            s.push_str(&format!("{line}\n\n"));
        }
    }
    s
}

/// Row helper: `| label | fastest | median |` from a divan entry.
fn row(entries: &[Entry], bench: &str, path: &str, label: &str) -> String {
    match entries.iter().find(|e| e.bench == bench && e.path == path) {
        Some(e) => format!("| {label} | {} | {} |\n", fmt_s(e.fastest), fmt_s(e.median)),
        None => format!("| {label} | — | — (bench `{bench}` / `{path}` missing) |\n"),
    }
}

/// Where the dense baseline stops and what its last run cost.
fn dense_note(scan: &Value) -> String {
    let last = scan["grids"]
        .as_array()
        .and_then(|g| g.iter().rfind(|g| g["dense_s"].as_f64().is_some()));
    match last {
        Some(g) => format!(
            "The dense loop runs only up to {n}² ({} per slice there; its cost grows about 16× per \
             doubling of N, so 1024² would take seconds per slice and 2048² over a minute).",
            fmt_s(g["dense_s"].as_f64().unwrap_or(f64::NAN)),
            n = g["n"]
        ),
        None => "The dense loop was not run.".into(),
    }
}

#[allow(clippy::too_many_arguments)]
fn report_md(
    machine: &Value,
    scan: &Value,
    entries: &[Entry],
    complete: Option<&Entry>,
    table: Option<(f64, u64)>,
    targets: &[Target],
    planner_counts: &str,
    agree_all: bool,
) -> String {
    let m = |k: &str| {
        machine[k]
            .as_str()
            .map_or(machine[k].to_string(), str::to_string)
    };
    let get = |bench: &str, path: &str| entries.iter().find(|e| e.bench == bench && e.path == path);
    let med = |bench: &str, path: &str| get(bench, path).map(|e| e.median);
    let mut s = String::new();
    let _ = writeln!(s, "# Performance\n");
    let _ = writeln!(
        s,
        "Generated by **`cargo xtask perf`**: one command that builds and runs every report bench \
         below, builds the default table, and writes this page, `docs/perf/*.json` and the plot \
         from that single run ({:.1} min wall here, bench builds included, xtask's own build not). Do not edit by hand: change \
         `xtask/src/perf.rs` and re-run; `cargo xtask perf --no-table` skips the table build, \
         `--max-grid 1024` the largest scanline grid.\n",
        machine["perf_wall_s"].as_f64().unwrap_or(0.0) / 60.0
    );
    let _ = writeln!(
        s,
        "**Machine:** {} logical CPUs ({}), {} GiB, {}, {}. Run {} at commit `{}`{}. Load average \
         {} at the start, {} at the end (the machine is shared: absolute times are pessimistic; \
         every ratio below is measured side by side in the same run). Benches run single-threaded \
         (`RAYON_NUM_THREADS=1`, the targets' \"one core\"); only the table build uses all cores.\n",
        m("nproc"),
        m("cpu"),
        m("memory_gib"),
        m("rustc"),
        m("os"),
        m("date_utc"),
        m("git_commit"),
        match machine["git_dirty"].as_str() {
            Some(d) if !d.is_empty() => format!(" (working tree with uncommitted changes in: {d})"),
            _ => " (clean working tree)".to_string(),
        },
        m("load_average_start"),
        m("load_average_end"),
    );
    let _ = writeln!(s, "## Targets at a glance\n");
    let _ = writeln!(
        s,
        "| area | target | measured (median unless said) | status |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for t in targets {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            t.area,
            t.what,
            t.shown(),
            t.status()
        );
    }

    // Scanline.
    let _ = writeln!(
        s,
        "\n## 1. C-space slices: run-length scan-line vs word-parallel bitmap, FFT and dense array\n"
    );
    let _ = writeln!(
        s,
        "`cargo bench -p handey-scanline --bench cspace_report` (its own harness: best of ten batch \
         means, the same slices for every method, each run-length result checked equal to the \
         bitmap, FFT, pair-packed FFT and dense results in the same run: {}). Scene: 1 m², 18 \
         non-convex obstacles rasterised conservatively; shape: two fingers and a palm at θ = 0, \
         0.6, 1.3, 2.4 rad; mean per slice. Ratios are baseline time / run-length time. The \
         run-length slice reuses the obstacle region's chains (built on its first use, as the FFT \
         reuses the obstacle transform); \"chains rebuilt\" is its first-use time. {}\n",
        if agree_all {
            "all agree"
        } else {
            "**SOME DISAGREE**"
        },
        dense_note(scan)
    );
    let _ = writeln!(s, "![time per slice against N](perf/scanline-vs-n.svg)\n");
    let _ = writeln!(
        s,
        "| grid | run-length | chains rebuilt | bitmap (word) | FFT pair f32 | FFT pair f64 | FFT | dense | bitmap / RL | FFT pair f32 / RL | FFT pair f64 / RL | FFT / RL | dense / RL | previous per-pair merge |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for g in scan["grids"].as_array().into_iter().flatten() {
        let v = |k: &str| g[k].as_f64().unwrap_or(f64::NAN);
        let rl = v("run_length_s");
        let d = g["dense_s"].as_f64();
        let r = |x: f64| format!("{:.1}×", x / rl);
        let _ = writeln!(
            s,
            "| {}² | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            g["n"],
            fmt_s(rl),
            fmt_s(v("run_length_chains_rebuilt_s")),
            fmt_s(v("bitmap_word_s")),
            fmt_s(v("fft_pair_f32_s")),
            fmt_s(v("fft_pair_f64_s")),
            fmt_s(v("fft_s")),
            d.map_or("not run".into(), fmt_s),
            r(v("bitmap_word_s")),
            r(v("fft_pair_f32_s")),
            r(v("fft_pair_f64_s")),
            r(v("fft_s")),
            d.map_or("—".into(), |d| format!("{:.0}×", d / rl)),
            fmt_s(v("per_pair_merge_s")),
        );
    }
    let _ = writeln!(
        s,
        "\n**θ-count scaling** (whole stack of K slices of the same scene at {}², shapes at θ = 2πk/K; \
         the planner builds slices lazily, so this is the cost of a *full* C-space):\n",
        scan["theta_scaling_grid"]
    );
    let _ = writeln!(
        s,
        "| K slices | run-length total | per slice | FFT total | FFT / RL |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for t in scan["theta_scaling"].as_array().into_iter().flatten() {
        let k = t["slices"].as_f64().unwrap_or(1.0);
        let rl = t["run_length_total_s"].as_f64().unwrap_or(f64::NAN);
        let f = t["fft_total_s"].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "| {k} | {} | {} | {} | {:.0}× |",
            fmt_s(rl),
            fmt_s(rl / k),
            fmt_s(f),
            f / rl
        );
    }
    let r = &scan["rasterize_300_triangles_250_s"];
    let _ = writeln!(
        s,
        "\n`rasterize_many`, 300 small triangles on 250²: {} by cell centres, {} conservative.",
        fmt_s(r["cell_centre"].as_f64().unwrap_or(f64::NAN)),
        fmt_s(r["conservative"].as_f64().unwrap_or(f64::NAN))
    );

    // Projection, kinematics.
    let _ = writeln!(s, "\n## 2. Projection, IK and table query\n");
    let _ = writeln!(
        s,
        "`cargo bench -p handey-projection --bench projection`, `cargo bench -p handey-kinematics \
         --bench kinematics`, default table by `handey tables` (= `cargo xtask tables`) in process.\n"
    );
    let _ = writeln!(s, "| what | fastest | median |\n|---|---|---|");
    s += &row(
        entries,
        "projection",
        "whole_projection_step",
        "projection step, fig6-sample 2 mm (window, 4 parts × 2 phases, features, candidate regions)",
    );
    s += &row(
        entries,
        "projection",
        "obstacles_only",
        "projection, obstacles only",
    );
    s += &row(
        entries,
        "kinematics",
        "ik_all_branches",
        "IK, all 8 branches, one pose",
    );
    s += &row(
        entries,
        "kinematics",
        "feasible_branches",
        "fast feasibility mask (table building)",
    );
    s += &row(
        entries,
        "kinematics",
        "table_query",
        "table query (512 normals)",
    );
    s += &row(
        entries,
        "kinematics",
        "table_load",
        "table load, default settings (read, checks, hash, decode, index)",
    );
    s += &row(entries, "kinematics", "fk_flange", "FK, flange");
    s += &row(entries, "kinematics", "link_poses", "FK, all link poses");
    match table {
        Some((secs, bytes)) => {
            let _ = writeln!(
                s,
                "| default table build (6 × 8 × 5 cells of 0.1 m, 512 normals, 128 θ; all {} cores) | {:.1} s wall | file {:.2} MB |",
                m("nproc"),
                secs,
                bytes as f64 / 1e6
            );
        }
        None => s += "| default table build | not run (`--no-table`) | |\n",
    }

    // Armspace, planner.
    let _ = writeln!(s, "\n## 3. Arm constraint\n");
    let _ = writeln!(
        s,
        "`cargo bench -p handey-armspace --bench armspace`, fig6-sample pickup, 2 mm cells.\n"
    );
    let _ = writeln!(s, "| what | fastest | median |\n|---|---|---|");
    s += &row(
        entries,
        "armspace",
        "fig6_pickup_64_slices",
        "eager arm constraint, 64 slices, whole window",
    );
    s += &row(
        entries,
        "armspace",
        "fig6_pickup_lazy_3_slices_4_arms",
        "lazy wrist plane, the planner's use (3 slices × 4 arm branches)",
    );
    s += &row(
        entries,
        "armspace",
        "fig6_pickup_lazy_3_slices_1_arm",
        "lazy, 3 slices × 1 arm branch",
    );

    let _ = writeln!(s, "\n## 4. Planner end to end vs the sampling baseline\n");
    let _ = writeln!(
        s,
        "`cargo bench -p handey-planner --bench planner`: fig6-sample, 2 mm cells, 64 θ slices, PUMA 560 \
         with its default table loaded.{}\n",
        if planner_counts.is_empty() {
            String::new()
        } else {
            format!(" What each finds: {planner_counts}.")
        }
    );
    let _ = writeln!(s, "| what | fastest | median |\n|---|---|---|");
    s += &row(
        entries,
        "planner",
        "plan_gripper_only",
        "plan, gripper only",
    );
    s += &row(
        entries,
        "planner",
        "plan_without_arm_collisions",
        "plan, robot + table, no arm-collision constraint",
    );
    s += &row(
        entries,
        "planner",
        "plan_end_to_end",
        "plan, robot + table + arm collisions (the README's main job)",
    );
    s += &row(
        entries,
        "planner",
        "full_cspace_gripper_only",
        "full C-space, gripper only (64 slices × 2 phases)",
    );
    s += &row(
        entries,
        "planner",
        "full_cspace/false",
        "full C-space, gripper + table",
    );
    s += &row(
        entries,
        "planner",
        "full_cspace/true",
        "full C-space, with arm collisions",
    );
    s += &row(
        entries,
        "planner",
        "sampling_baseline_same_grid",
        "sampling baseline on the same grid (IK + parry at both ends, straight approach/departure)",
    );
    s += &row(
        entries,
        "planner",
        "first_hit_sampler_same_grid",
        "the same sampler stopping at its first feasible grasp",
    );
    s += &row(
        entries,
        "planner",
        "regrasp_turn_over",
        "one-regrasp plan of regrasp-turn-over, complete motion of both legs (target ≤ 1 s)",
    );
    if let (Some(p), Some(b), Some(q)) = (
        med("planner", "plan_end_to_end"),
        med("planner", "sampling_baseline_same_grid"),
        med("planner", "plan_without_arm_collisions"),
    ) {
        let _ = writeln!(
            s,
            "\nPlanner vs sampling baseline, same run: {:.1}× with arm collisions ({} vs {}), {:.1}× without \
             ({}). The baseline checks no arm link and only a straight approach; every planner result is \
             verified exactly.",
            b / p,
            fmt_s(p),
            fmt_s(b),
            b / q,
            fmt_s(q)
        );
    }

    if let (Some(p), Some(f)) = (
        med("planner", "plan_end_to_end"),
        med("planner", "first_hit_sampler_same_grid"),
    ) {
        let _ = writeln!(
            s,
            "\nPlanner vs the first-hit sampler, same run: the sampler takes {:.2}× the planner's time \
             ({} vs {}; above 1 the planner is faster).",
            f / p,
            fmt_s(f),
            fmt_s(p)
        );
    }

    let _ = writeln!(s, "\n## 5. Complete pick-and-place and gross motion\n");
    let _ = writeln!(s, "| what | fastest | median |\n|---|---|---|");
    match complete {
        Some(e) => {
            let _ = writeln!(
                s,
                "| complete pick-and-place, fig6-sample (the five segments plus lift-off and set-down, each checked; target ≤ 20 ms) | {} | {} |",
                fmt_s(e.fastest),
                fmt_s(e.median)
            );
        }
        None => {
            s += "| complete pick-and-place, fig6-sample (the five segments plus lift-off and set-down, each checked; target ≤ 20 ms) | — | no `complete_plan` entry in `crates/planner/benches/planner.rs` yet; `cargo xtask perf` picks it up when it exists |\n";
        }
    }
    s += &row(
        entries,
        "gross",
        "configuration_check",
        "gross: one configuration check (links, gripper, held part)",
    );
    s += &row(
        entries,
        "gross",
        "straight_motion_check_free_half",
        "gross: straight joint motion check",
    );
    s += &row(
        entries,
        "gross",
        "plan_around_wall/false",
        "gross: RRT-Connect around a wall, empty arm",
    );
    s += &row(
        entries,
        "gross",
        "plan_around_wall/true",
        "gross: RRT-Connect around a wall, holding the part",
    );
    let _ = writeln!(s, "\n## How these were measured\n");
    s += "- **Same run, side by side.** Every ratio on this page compares figures of this one run; \
          the scanline report times all methods on the same slices back to back and checks their \
          results equal.\n\
          - **Statistics.** Divan benches (projection, kinematics, armspace, planner, gross): median \
          and fastest of their samples (sample counts in `docs/perf/benches.json`); targets are judged \
          on the median, the fastest is shown because the machine is shared. The scanline report: \
          best of ten batch means (≥ 200 ms of batches per method and slice; the dense loop once).\n\
          - **Baselines.** FFT: padded complex 2-D transform (rustfft), obstacle transform reused \
          across θ, per slice one kernel transform, product and inverse. Pair-packed FFT (f64 and \
          f32): two slices' kernels in the real and imaginary parts of one complex transform (the \
          real-input saving, on two slices at once), row passes only over the kernel's non-zero \
          rows and the kept output rows, plans and obstacle transform reused; its time is half a \
          pair's. Word-parallel bitmap: 64 cells per `u64`, every shape run OR-ed in as two \
          shifted rows of a doubling table of the obstacle rows (built once), output left as bit \
          rows. Dense array: for every cell, \
          every shape cell tested (the obvious quadruple loop). Per-pair merge: the previous \
          run-length merge, one bit-row write per run pair (the current one merges chains of runs). \
          Sampling baseline (planner): every grid cell × slice centre tested with IK and exact \
          parry collision at both ends plus a straight 5 cm approach and departure.\n\
          - **Not re-measured here:** the table's miss share (`cargo run --release -p \
          handey-kinematics --example miss_share -- 0.1`), the armspace miss share (its tests), \
          fuzzing throughput (`fuzz/README.md`).\n";
    let _ = writeln!(
        s,
        "\nRaw figures: `docs/perf/machine.json`, `scanline.json`, `benches.json` (every divan row: \
         fastest, slowest, median, mean, samples), `table.json`, `targets.json`."
    );
    s
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn samplers_section_keeps_the_table_and_the_load() {
        let out = "load average before: 1.0 0.5 0.2\n| scene | planner (ms) |\n|---|---|\n\
                   | fig6-sample | 3.2 |\nload average after: 1.1 0.6 0.3\nTimer precision: 20 ns\n";
        let s = samplers_section(out);
        assert!(s.contains("| fig6-sample | 3.2 |\n"), "{s}");
        assert!(
            s.contains("load average before: 1.0") && s.contains("after: 1.1"),
            "{s}"
        );
        assert!(!s.contains("Timer precision"), "{s}");
    }

    #[test]
    fn parses_divan_trees() {
        let text = "Timer precision: 17 ns\n\
planner                         fastest       │ slowest       │ median        │ mean          │ samples │ iters\n\
├─ full_cspace                                │               │               │               │         │\n\
│  ├─ false                     8.196 ms      │ 8.769 ms      │ 8.415 ms      │ 8.447 ms      │ 10      │ 10\n\
│  ╰─ true                      17.77 ms      │ 19.12 ms      │ 17.95 ms      │ 18.07 ms      │ 10      │ 10\n\
├─ plan_gripper_only            368.5 µs      │ 619.1 µs      │ 385.2 µs      │ 407.1 µs      │ 20      │ 20\n\
╰─ table_query                  193.8 ns      │ 4.463 µs      │ 339.8 ns      │ 430 ns        │ 100     │ 1600\n";
        let e = parse_divan("planner", text);
        assert_eq!(e.len(), 4);
        assert_eq!(e[0].path, "full_cspace/false");
        assert!((e[0].median - 8.415e-3).abs() < 1e-12);
        assert_eq!(e[1].path, "full_cspace/true");
        assert_eq!(e[2].path, "plan_gripper_only");
        assert!((e[2].fastest - 368.5e-6).abs() < 1e-12);
        assert_eq!((e[3].samples, e[3].iters), (100, 1600));
        assert!((e[3].mean - 430e-9).abs() < 1e-15);
    }

    #[test]
    fn target_status_uses_the_median_and_shows_the_fastest() {
        let t = |median: f64, fastest: Option<f64>| Target {
            area: "planner",
            what: "x".into(),
            measured: Some(median),
            limit: 20e-3,
            at_least: false,
            shown: fmt_s(median),
            fastest,
        };
        assert_eq!(t(18e-3, Some(17e-3)).status(), "**met**");
        assert!(
            t(27e-3, Some(19e-3))
                .status()
                .starts_with("**not met** at the median")
        );
        assert_eq!(t(27e-3, Some(22e-3)).status(), "**not met**");
        assert_eq!(t(27e-3, Some(22e-3)).shown(), "27.00 ms (fastest 22.00 ms)");
        let ratio = Target {
            at_least: true,
            limit: 10.0,
            fastest: None,
            ..t(24.0, None)
        };
        assert_eq!(ratio.status(), "**met**");
    }

    #[test]
    fn plot_has_five_series_and_log_ticks() {
        let grids = vec![
            json!({"n": 128, "run_length_s": 1.6e-5, "bitmap_word_s": 2.0e-5,
                   "fft_pair_f32_s": 8.0e-5, "fft_s": 1.9e-4, "dense_s": 1.4e-3}),
            json!({"n": 256, "run_length_s": 3.9e-5, "bitmap_word_s": 1.2e-4,
                   "fft_pair_f32_s": 3.0e-4, "fft_s": 9.4e-4, "dense_s": 1.7e-2}),
            json!({"n": 512, "run_length_s": 8.4e-5, "bitmap_word_s": 4.6e-4,
                   "fft_pair_f32_s": 1.5e-3, "fft_s": 4.8e-3, "dense_s": null}),
        ];
        let svg = plot_svg(&grids);
        assert_eq!(svg.matches("<polyline").count(), 5);
        assert!(svg.contains(">10 µs<") && svg.contains(">100 ms<"));
        assert!(svg.contains("dense: run up to 256² only"));
    }
}
