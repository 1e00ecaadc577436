//! A failed, interrupted or orphaned run keeps what it computed: the parts streamed while the
//! run went are joined into `timeseries.csv` up to the last row every part holds, and those
//! rows are bit for bit the rows of an uninterrupted run of the same scenario; `railcosim join`
//! rebuilds a run whose launcher was killed. Also: a non-empty `--out` is refused unless
//! `--force`, and a run whose participant fails at the start leaves no iceoryx2 node or
//! service behind.
//!
//! No sleep synchronises here: the tests wait for rows to appear in the part files, with
//! bounds derived from the scenario's `run.ready_timeout` and `run.stall_timeout` (a run that
//! makes no progress for `stall_timeout` is ended by its launcher anyway).

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use railcosim_shared::{RunConfig, ScenarioDoc};
use railcosim_tests::{processes_of_run, railcosim, run, scratch};

unsafe extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}

const SIGINT: i32 = 2;
const SIGKILL: i32 = 9;
const SIGTERM: i32 = 15;

fn signal(pid: u32, sig: i32) {
    // SAFETY: sending a signal to a pid we started or found; at worst it no longer exists.
    unsafe { libc_kill(pid as i32, sig) };
}

/// Starts `railcosim run SCENARIO --out DIR` with `sets` (stderr captured).
fn start(dir: &Path, scenario: &str, sets: &[&str]) -> Child {
    let mut c = railcosim();
    c.args(["run", scenario]);
    for s in sets {
        c.args(["--set", s]);
    }
    c.arg("--out")
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("launcher starts")
}

/// Complete data rows of a part file (a line cut by the writer's flush is not counted).
fn part_rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.matches('\n').count().saturating_sub(1)
}

/// Waits until `parts/vehicle.csv` of the run in `dir` holds `rows` rows. The run may take
/// `run.ready_timeout` to start and must then add rows at least every 2 `run.stall_timeout`.
fn wait_for_rows(dir: &Path, rows: usize) -> RunConfig {
    let t0 = Instant::now();
    let scenario = dir.join("scenario.toml");
    let cfg = loop {
        if let Some(cfg) = std::fs::read_to_string(&scenario)
            .ok()
            .and_then(|t| ScenarioDoc::parse(&t, "scenario.toml").ok())
            .and_then(|d| RunConfig::from_doc(&d).ok())
        {
            break cfg;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "no scenario.toml in {}",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let stall = Duration::from_secs_f64(2.0 * cfg.stall_timeout);
    let start_limit = Duration::from_secs_f64(cfg.ready_timeout) + stall;
    let part = dir.join("parts").join("vehicle.csv");
    let (mut seen, mut last_progress) = (0, Instant::now());
    loop {
        let n = part_rows(&part);
        if n >= rows {
            return cfg;
        }
        if n > seen {
            seen = n;
            last_progress = Instant::now();
        }
        if seen == 0 {
            assert!(
                t0.elapsed() < start_limit,
                "no rows in {} within {start_limit:?}",
                part.display()
            );
        } else {
            assert!(
                last_progress.elapsed() < stall,
                "{} stopped growing at {seen} rows for {stall:?}",
                part.display()
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary.json"))
        .expect("summary.json parses")
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(str::to_string)
        .collect()
}

/// Last `t` of a timeseries.csv.
fn last_time(path: &Path) -> f64 {
    let l = lines(path);
    assert!(l.len() >= 2, "{} has no rows", path.display());
    l.last()
        .and_then(|r| r.split(',').next())
        .and_then(|t| t.parse().ok())
        .expect("t")
}

/// The rows of `partial` (its header and every row) are, byte for byte, the first rows of an
/// uninterrupted run of the same scenario that runs a little past its end.
fn assert_rows_of_uninterrupted_run(partial: &Path, scenario: &str, sets: &[&str], tag: &str) {
    let t_end = last_time(partial);
    let reference = scratch(tag);
    let mut args = vec![scenario.to_string()];
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    args.push("--set".into());
    args.push(format!("run.duration={}", t_end + 0.01));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (out, _) = run(&reference, &args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let got = lines(partial);
    let want = lines(&reference.join("timeseries.csv"));
    assert!(
        want.len() > got.len(),
        "the reference run is longer ({} lines)",
        want.len()
    );
    for (k, (a, b)) in got.iter().zip(&want).enumerate() {
        assert_eq!(
            a,
            b,
            "line {} of {} differs from the uninterrupted run",
            k + 1,
            partial.display()
        );
    }
}

/// Parts and timeseries.csv of a run that did not end well, checked against the failing step.
fn assert_ends_near(dir: &Path, step_s: f64, failing_step: u64) {
    let t_end = last_time(&dir.join("timeseries.csv"));
    let t_fail = failing_step as f64 * step_s;
    assert!(
        (t_end - t_fail).abs() <= 0.05,
        "timeseries.csv ends at t = {t_end} s, the failing step is at {t_fail} s"
    );
    let s = summary(dir);
    // (serde_json's default float parsing is not round-trip exact: compare to 1e-12 s)
    let last = s["last_time_s"].as_f64().expect("last_time_s");
    assert!((last - t_end).abs() < 1e-12, "last_time_s {last} against {t_end}");
    assert!(
        dir.join("parts").join("vehicle.csv").exists(),
        "the parts stay for railcosim join"
    );
    assert!(
        processes_of_run(dir).is_empty(),
        "processes left: {:?}",
        processes_of_run(dir)
    );
}

#[test]
fn a_killed_contact_keeps_the_history_up_to_its_step() {
    let dir = scratch("partial-kill");
    let sets = ["run.duration=100"];
    let launcher = start(&dir, "single-wheelset", &sets);
    let cfg = wait_for_rows(&dir, 1000);
    let (pid, _) = processes_of_run(&dir)
        .into_iter()
        .find(|(_, r)| r == "contact.1")
        .expect("contact.1 runs");
    signal(pid, SIGKILL);
    let out = launcher.wait_with_output().expect("launcher ends");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("contact.1") && stderr.contains("SIGKILL"), "{stderr}");
    let s = summary(&dir);
    assert_eq!(s["status"], "failed", "{s}");
    let failing = s["processes"]
        .as_array()
        .and_then(|p| p.iter().find(|p| p["role"] == "contact.1"))
        .and_then(|p| p["last_step"].as_u64())
        .expect("contact.1's last step");
    assert_ends_near(&dir, cfg.step, failing);
    // steps_done and the contact's last reported step are both lower bounds of the real
    // progress (the reports come at intervals): within 0.05 s simulated of each other.
    let slack = (0.05 / cfg.step).round() as u64;
    assert!(
        s["steps_done"]
            .as_u64()
            .is_some_and(|d| d + slack >= failing && d <= failing + slack),
        "{s}"
    );
    assert!(
        dir.join("plots").join("ws1_y.png").exists(),
        "the plots of what was kept"
    );
    assert_rows_of_uninterrupted_run(&dir.join("timeseries.csv"), "single-wheelset", &[], "partial-kill-ref");
}

/// SIGINT (Ctrl-C) or SIGTERM to the launcher: the participants are stopped in order, and the
/// run is `interrupted` with everything up to there.
fn interrupt(tag: &str, scenario: &str, sets: &[&str], rows: usize, sig: i32) {
    let dir = scratch(tag);
    let launcher = start(&dir, scenario, sets);
    let cfg = wait_for_rows(&dir, rows);
    signal(launcher.id(), sig);
    let out = launcher.wait_with_output().expect("launcher ends");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
    assert!(stderr.contains(&format!("interrupted by {name}")), "{stderr}");
    let s = summary(&dir);
    assert_eq!(s["status"], "interrupted", "{s}");
    let steps_done = s["steps_done"].as_u64().expect("steps_done");
    assert_ends_near(&dir, cfg.step, steps_done);
    // Every participant was stopped, none killed: each wrote its latency histograms.
    for p in s["processes"].as_array().expect("processes") {
        assert_ne!(p["exit"], "killed by the launcher", "{p}");
    }
    assert!(s["latency"].as_object().is_some_and(|l| !l.is_empty()), "{s}");
    let base: Vec<&str> = sets
        .iter()
        .copied()
        .filter(|s| !s.starts_with("run.duration"))
        .collect();
    assert_rows_of_uninterrupted_run(&dir.join("timeseries.csv"), scenario, &base, &format!("{tag}-ref"));
}

/// The coach of the example (vehicle and track parts, 10 processes) by Ctrl-C.
#[test]
fn sigint_keeps_the_coachs_history_joined_from_both_parts() {
    interrupt("partial-int", "hunting", &["run.duration=5"], 60, SIGINT);
}

#[test]
fn sigterm_keeps_the_history() {
    interrupt("partial-term", "single-wheelset", &["run.duration=100"], 1000, SIGTERM);
}

/// A launcher killed outright takes its children with it (PR_SET_PDEATHSIG) before they can
/// flush; `railcosim join` rebuilds from what reached the parts, and a part's truncated last
/// line is dropped, not parsed.
#[test]
fn join_rebuilds_a_run_whose_launcher_was_killed() {
    let dir = scratch("partial-join");
    let mut launcher = start(&dir, "single-wheelset", &["run.duration=100"]);
    let cfg = wait_for_rows(&dir, 1000);
    signal(launcher.id(), SIGKILL);
    launcher.wait().expect("reap the launcher");
    // The children die with the launcher; wait for them (bounded) before reading the parts.
    let t0 = Instant::now();
    while !processes_of_run(&dir).is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs_f64(2.0 * cfg.stall_timeout),
            "children outlived the launcher"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        summary(&dir)["status"],
        "running",
        "a killed launcher wrote no final summary"
    );
    assert!(!dir.join("timeseries.csv").exists());
    let join = |dir: &PathBuf| {
        let out = railcosim().arg("join").arg(dir).output().expect("railcosim join");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let said = join(&dir);
    assert!(
        said.contains("missing") && said.contains("latency"),
        "says what is missing: {said}"
    );
    let s = summary(&dir);
    assert_eq!(s["status"], "incomplete", "{s}");
    let ts = dir.join("timeseries.csv");
    assert!(part_rows(&ts) >= 1000);
    let last = s["last_time_s"].as_f64().expect("last_time_s");
    assert!((last - last_time(&ts)).abs() < 1e-12, "last_time_s {last}");
    assert!(s["results"]["analytic_critical_speed_m_s"].is_number(), "{s}");
    assert!(dir.join("plots").join("ws1_y.png").exists());
    assert_rows_of_uninterrupted_run(&ts, "single-wheelset", &[], "partial-join-ref");

    // A last line cut in the middle (a kill while writing) is dropped.
    let joined = std::fs::read(&ts).expect("timeseries.csv");
    let part = dir.join("parts").join("vehicle.csv");
    let mut text = std::fs::read_to_string(&part).expect("part");
    text.push_str("99.0,4.99,0.00");
    std::fs::write(&part, text).expect("truncate");
    let said = join(&dir);
    assert!(said.contains("truncated"), "{said}");
    assert_eq!(std::fs::read(&ts).expect("timeseries.csv"), joined);
}

#[test]
fn a_non_empty_out_folder_is_refused_unless_forced() {
    let dir = scratch("partial-out");
    let notes = dir.join("notes.txt");
    std::fs::write(&notes, "my notes").expect("user's file");
    let (out, _) = run(&dir, &["single-wheelset", "--set", "run.duration=0.01"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains(&dir.display().to_string()) && e.contains("not empty") && e.contains("--force"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&notes).expect("untouched"), "my notes");
    assert_eq!(
        std::fs::read_dir(&dir).expect("dir").count(),
        1,
        "nothing written beside it"
    );
    let (out, s) = run(&dir, &["single-wheelset", "--set", "run.duration=0.01", "--force"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(s.expect("summary")["status"], "ok");
    assert!(!notes.exists(), "--force empties the folder first");
    // A folder that cannot be created is refused before any process starts.
    let file = dir.join("a-file");
    std::fs::write(&file, "x").expect("file");
    let (out, _) = run(&file.join("run"), &["single-wheelset", "--set", "run.duration=0.01"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("a-file") && e.contains("cannot create the run folder"),
        "{e}"
    );
    // A run whose time histories cannot fit on the file system (10⁷ s) is refused up front.
    let huge = dir.join("huge");
    let (out, _) = run(&huge, &["single-wheelset", "--set", "run.duration=1e7"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("MB free") && e.contains("needs about"), "{e}");
    assert!(!huge.exists(), "a refused run creates no folder");
}

/// iceoryx2 0.10 names a node's directory by a u128 whose bits 64..96 are the creating pid.
fn node_pid(id: &str) -> Option<u32> {
    id.parse::<u128>().ok().map(|v| (v >> 64) as u32)
}

/// A participant that exits before the first step: the others are stopped while they start,
/// and no node directory of any process of the run and no service of the run stays.
#[test]
fn a_failed_start_leaves_no_iceoryx2_node_or_service() {
    use iceoryx2::prelude::*;
    let dir = scratch("partial-failed-start");
    let mut c = railcosim();
    c.args(["run", "coach", "--replace", "contact.0=/bin/false", "--json", "--out"])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let child = c.spawn().expect("launcher starts");
    let launcher_pid = child.id();
    let out = child.wait_with_output().expect("launcher ends");
    assert!(!out.status.success());
    let s = summary(&dir);
    assert_eq!(s["status"], "failed");
    let mut pids: Vec<u32> = s["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .filter_map(|p| p["pid"].as_u64().map(|p| p as u32))
        .collect();
    assert_eq!(pids.len(), 10, "every process was started");
    pids.push(launcher_pid);
    let config = Config::global_config();
    let node_dir = PathBuf::from(config.global.node_dir().to_string());
    let service_dir = PathBuf::from(config.global.service_dir().to_string());
    let nodes: Vec<String> = std::fs::read_dir(&node_dir)
        .map(|d| {
            d.flatten()
                .filter_map(|e| e.file_name().to_str().map(str::to_string))
                .filter(|n| {
                    let id = n.strip_prefix("iox2_").and_then(|n| n.split('.').next()).unwrap_or(n);
                    node_pid(id).is_some_and(|p| pids.contains(&p))
                })
                .collect()
        })
        .unwrap_or_default();
    assert!(
        nodes.is_empty(),
        "node entries of the run left in {}: {nodes:?}",
        node_dir.display()
    );
    let run_id = s["run_id"].as_str().expect("run id");
    let services: Vec<PathBuf> = std::fs::read_dir(&service_dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.path())
                .filter(|p| std::fs::read_to_string(p).is_ok_and(|t| t.contains(run_id)))
                .collect()
        })
        .unwrap_or_default();
    assert!(services.is_empty(), "services of the run left: {services:?}");
}

/// A sweep stopped by Ctrl-C keeps its finished runs and names the missing speeds;
/// `--resume` runs only those.
#[test]
fn an_interrupted_sweep_keeps_its_runs_and_resumes() {
    let dir = scratch("partial-sweep");
    let root = dir.join("sweep");
    let args = [
        "single-wheelset",
        "--speeds-kmh",
        "200:220:10",
        "--set",
        // Long enough that the 210 km/h run is still going when the interrupt comes (a 3 s
        // run could end first: the step exchange polls with yields, about 1 s per 3 s).
        "run.duration=10",
    ];
    let sweep = railcosim()
        .arg("sweep")
        .args(args)
        .arg("--out")
        .arg(&root)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sweep starts");
    wait_for_rows(&root.join("210kmh"), 100);
    signal(sweep.id(), SIGINT);
    let out = sweep.wait_with_output().expect("sweep ends");
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("missing speeds (km/h): 210, 220") && e.contains("--resume"),
        "{e}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("sweep.json")).expect("sweep.json")).unwrap();
    assert_eq!(report["missing_speeds_kmh"], serde_json::json!([210.0, 220.0]));
    let first = std::fs::read(root.join("200kmh").join("timeseries.csv")).expect("the finished run stays");
    assert_eq!(summary(&root.join("210kmh"))["status"], "interrupted");

    let out = railcosim()
        .arg("sweep")
        .args(args)
        .arg("--resume")
        .arg(&root)
        .output()
        .expect("resume");
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{e}");
    assert!(e.contains("reused 1 finished run"), "{e}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("sweep.json")).expect("sweep.json")).unwrap();
    assert_eq!(report["missing_speeds_kmh"], serde_json::json!([]));
    assert_eq!(report["speeds"].as_array().map(Vec::len), Some(3));
    assert_eq!(
        std::fs::read(root.join("200kmh").join("timeseries.csv")).unwrap(),
        first
    );
    for v in ["210kmh", "220kmh"] {
        assert_eq!(summary(&root.join(v))["status"], "ok");
    }
}

/// A write error during the run ends the run like any other failure, naming the file and the
/// role, and keeps what was written. The vehicle runs under a file-size limit of 1 MiB
/// (`ulimit -f 2048`, with SIGXFSZ ignored so that the write fails with EFBIG instead of
/// killing the process): its part, one row per step, reaches the limit after about 5000 steps.
#[test]
fn a_write_error_during_the_run_ends_it_naming_the_file() {
    let dir = scratch("write-error");
    let vehicle = railcosim_tests::bin_dir().join("railcosim-vehicle");
    let replace = format!(
        "vehicle=sh -c \"trap '' XFSZ; ulimit -f 2048; exec {}\"",
        vehicle.display()
    );
    let (out, s) = run(
        &dir,
        &[
            "single-wheelset",
            "--set",
            "run.duration=20",
            "--set",
            "run.output_interval=2e-4",
            "--replace",
            &replace,
        ],
    );
    assert!(!out.status.success(), "a run whose part cannot be written must fail");
    let s = s.expect("summary.json");
    assert_eq!(s["status"], "failed", "{s}");
    let error = s["error"].as_str().unwrap_or("");
    assert!(
        error.contains("role vehicle") && error.contains("vehicle.csv") && error.contains("File too large"),
        "{error}"
    );
    let done = s["steps_done"].as_u64().unwrap_or(u64::MAX);
    assert!((1000..100_000).contains(&done), "steps done: {done}");
    // The rows written before the error are kept and joined (the cut last line dropped).
    let rows = std::fs::read_to_string(dir.join("timeseries.csv")).map_or(0, |t| t.lines().count());
    assert!(rows > 1000, "{rows} rows of timeseries.csv kept");
}
