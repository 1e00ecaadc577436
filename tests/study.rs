//! `railcosim study kaiser2012` end to end on one configuration with the coarsest settings
//! (RR: a centred run, two hunting speeds and one bisection step): the report is one file with
//! its figures embedded and the paper table, `results.json` has the documented shape, and the
//! hunting figures are the coach's (a limit cycle at 400 km/h, the critical speed below it,
//! bracketed by two runs), and the contact geometry of Figure 8 is on the rail head.

use railcosim_tests::{railcosim, scratch};

/// The coarsest RR study in `dir`, `duration` s per hunting run, with `flag` (`--force` or
/// `--resume`).
fn coarse_rr(dir: &std::path::Path, duration: &str, flag: &str) -> std::process::Output {
    railcosim()
        .args([
            "study",
            "kaiser2012",
            "--quick",
            "--configs",
            "RR",
            "--duration",
            duration,
            "--centred-duration",
            "0.02",
            "--speeds-kmh",
            "330:400:70",
            "--resolution-kmh",
            "100",
            "--bisect-from-kmh",
            "150",
            flag,
            "--out",
        ])
        .arg(dir)
        .output()
        .expect("railcosim runs")
}

#[test]
fn a_coarse_rr_study_writes_report_and_results() {
    let dir = scratch("study-rr");
    let out = coarse_rr(&dir, "1", "--force");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("critical speed"), "{stderr}");
    let html = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
    assert!(html.contains("Paper vs railcosim"));
    assert!(html.matches("data:image/png;base64,").count() >= 3, "figures embedded");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).expect("results.json")).unwrap();
    let rr = &r["configurations"]["RR"];
    let centred = &rr["centred"];
    assert!(centred["pmax_mpa"].as_f64().unwrap() > 300.0, "{centred}");
    assert!(!centred["power_density_maxima_w_mm2"].as_array().unwrap().is_empty());
    let hunting = &rr["hunting"];
    let speeds = hunting["speeds"].as_array().unwrap();
    let at = |v: f64| speeds.iter().find(|s| s["kmh"].as_f64() == Some(v)).unwrap();
    // At 400 km/h the coach hunts flange to flange: past the flange clearance (about 7 mm)
    // by the lateral deflection of the rigid-rails body under the flange force (9.28 mm,
    // pinned by the in-process test coach_fastsim over longer runs).
    assert_eq!(at(400.0)["hunting"], true);
    let a = at(400.0)["amplitude_mm"].as_f64().unwrap();
    assert!(a > 6.5 && a < 11.0, "amplitude {a} mm");
    // The bisection from 150 km/h: its first step, 240 km/h, decays (the coach hunts from
    // about 260 km/h), so the bracket's lower end is that run and 150 km/h is never run.
    let b = hunting["critical_speed_kmh"].as_array().unwrap();
    let (lo, hi) = (b[0].as_f64().unwrap(), b[1].as_f64().unwrap());
    assert!(lo >= 150.0 && lo < hi && hi <= 400.0, "{b:?}");
    assert_eq!(at(lo)["hunting"], false, "the lower end is a decaying run");
    assert_eq!(at(hi)["hunting"], true, "the upper end is a hunting run");
    assert!(
        speeds.iter().all(|s| s["kmh"].as_f64() != Some(150.0)),
        "150 km/h is not run"
    );
    // Figure 8: the leading left wheel's patch at the end of centred running lies on the
    // rail head, near its centre line, and the rigid wheelset's rim turns with the wheelset.
    let g = &centred["geometry"];
    let p = g["contact_position_mm"].as_f64().unwrap();
    assert!(p.abs() < 15.0, "{g}");
    let [from, to] = [
        g["patch_extent_mm"][0].as_f64().unwrap(),
        g["patch_extent_mm"][1].as_f64().unwrap(),
    ];
    assert!(from < p && p < to && to - from < 40.0, "{g}");
    assert_eq!(g["rim_roll_mrad"], g["ws_roll_mrad"]);
    assert!(html.contains("Figure 8"));
    // The reasons the figures differ quote RR's critical speed as this study measured it.
    let rr_critical = format!("critical speed in this study is ({lo:.0}, {hi:.0}] km/h");
    assert!(html.contains(&rr_critical), "the report does not say {rr_critical:?}");
    assert_eq!(r["paper"]["rim_rail_angle_mrad"]["RR"], 25.0);
    assert_eq!(r["runs_reused"], 0);

    // --resume in the same folder: every run is finished and of the same scenario, so all are
    // read back, none run again, and the results are the same.
    let again = |duration: &str| coarse_rr(&dir, duration, "--resume");
    let out = again("1");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).expect("results.json")).unwrap()
    };
    let r2 = read();
    let runs = 1 + speeds.len() as u64;
    assert_eq!(r2["runs_reused"].as_u64(), Some(runs), "{}", r2["runs_reused"]);
    assert_eq!(r2["configurations"]["RR"]["hunting"], rr["hunting"]);
    let (w1, w2) = (
        r["runs_wall_time_s"].as_f64().unwrap(),
        r2["runs_wall_time_s"].as_f64().unwrap(),
    );
    assert!(
        w1 > 0.0 && (w1 - w2).abs() < 1e-3 * w1,
        "runs' wall time {w1} s, read back {w2} s"
    );
    // The resumed study's report gives the runs' wall time, the study's, beside its own.
    let html = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
    let runs_wall = format!("the {runs} read back from earlier sittings included: {w2:.0} s");
    assert!(html.contains(&runs_wall), "the report does not say {runs_wall:?}");
    // Packed (each hunting run's scenario, summary and phase portrait) and resumed in the
    // archive, as on another machine: the hunting runs are read back with the same results and
    // portraits, and the centred run, not packed, runs again.
    let archive = scratch("study-rr-packed");
    let pack = |from: &std::path::Path, to: &std::path::Path| {
        railcosim()
            .args(["study", "pack"])
            .arg(from)
            .arg("--to")
            .arg(to)
            .output()
            .expect("railcosim runs")
    };
    let out = pack(&dir, &archive);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{e}");
    assert!(
        e.contains(&format!("packed {} finished hunting runs", speeds.len())),
        "{e}"
    );
    assert!(e.contains("not packed: RR/centred"), "{e}");
    for s in speeds {
        let run = archive.join(format!("RR/hunting-{:.0}kmh", s["kmh"].as_f64().unwrap()));
        assert!(run.join("portrait.csv").is_file() && !run.join("timeseries.csv").exists());
    }
    let out = coarse_rr(&archive, "1", "--resume");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r4: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(archive.join("results.json")).expect("results.json")).unwrap();
    assert_eq!(r4["runs_reused"].as_u64(), Some(speeds.len() as u64));
    let h4 = &r4["configurations"]["RR"]["hunting"];
    assert_eq!(h4["critical_speed_kmh"], hunting["critical_speed_kmh"]);
    for (a, b) in h4["speeds"].as_array().unwrap().iter().zip(speeds) {
        for key in ["kmh", "hunting", "amplitude_mm", "frequency_hz", "max_lateral_force_kn"] {
            assert_eq!(a[key], b[key], "{key}");
        }
    }
    let png = |d: &std::path::Path| {
        std::fs::metadata(d.join("phase_portraits.png"))
            .expect("portraits")
            .len() as f64
    };
    let (full, packed) = (png(&dir), png(&archive));
    assert!(
        (packed / full - 1.0).abs() < 0.1,
        "phase portraits {full} B, from the pack {packed} B"
    );
    // A folder with a run's full output is not packed over, nor the study's own folder.
    let out = pack(&archive, &dir);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && e.contains("holds more than a packed run"),
        "{e}"
    );
    assert!(dir.join("RR/hunting-400kmh/timeseries.csv").is_file());
    let out = pack(&dir, &dir);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("own folder"));

    // A finished run of another scenario is not taken for this one: with 1.5 s per hunting
    // run the hunting runs run again, and only the (unchanged) centred run is read back.
    let out = again("1.5");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r3 = read();
    assert_eq!(r3["runs_reused"].as_u64(), Some(1), "{}", r3["runs_reused"]);
    assert_eq!(r3["settings"]["hunting_duration_s"].as_f64(), Some(1.5));

    // A study already running in the folder (its lock held) refuses a second one.
    use std::os::fd::AsRawFd;
    let lock = std::fs::File::open(dir.join("study.lock")).expect("study.lock");
    // SAFETY: flock on a file this test owns.
    assert_eq!(
        unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) },
        0
    );
    let out = again("1.5");
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("another study is running"), "{e}");
    // --resume needs its folder.
    let out = railcosim()
        .args(["study", "kaiser2012", "--resume"])
        .output()
        .expect("railcosim runs");
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--out"));
}

#[test]
fn an_unknown_configuration_is_refused_before_anything_runs() {
    let dir = scratch("study-bad");
    let out = railcosim()
        .args(["study", "kaiser2012", "--configs", "RR,XF", "--force", "--out"])
        .arg(&dir)
        .output()
        .expect("railcosim runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("--configs") && stderr.contains("XF"), "{stderr}");
    assert!(!dir.join("RR").exists(), "nothing ran");
}
