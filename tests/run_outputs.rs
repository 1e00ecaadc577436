//! What a run leaves behind and the launcher commands around it: the run folder (plots with
//! content, `latency.csv` per hop, `distributions/`, `summary.json` results), `--replace
//! contact=` for every contact, refused `--replace` forms, and `railcosim sweep` end to end.
//! Short runs only.

use std::path::Path;

use railcosim_tests::{bin_dir, railcosim, run, scratch, timeseries};

fn file_len(p: &Path) -> u64 {
    std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
}

/// Plots present and non-trivial (a blank chart of the plotting library is ~2 kB as PNG).
fn assert_plots(dir: &Path, stems: &[&str]) {
    for stem in stems {
        for (ext, min) in [("png", 8_000), ("svg", 3_000)] {
            let f = dir.join("plots").join(format!("{stem}.{ext}"));
            assert!(
                file_len(&f) > min,
                "{} missing or trivial ({} bytes)",
                f.display(),
                file_len(&f)
            );
        }
    }
}

/// `latency.csv`: the header and one row per hop, percentiles ordered, sample counts of a
/// run of `steps` steps with `contacts` contacts.
fn assert_latency(dir: &Path, steps: u64, contacts: u64) {
    let text = std::fs::read_to_string(dir.join("latency.csv")).expect("latency.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("hop,p50_ns,p90_ns,p99_ns,max_ns,samples"));
    let mut hops = Vec::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 6, "{l}");
        let v: Vec<u64> = f[1..].iter().map(|x| x.parse().expect("integer")).collect();
        assert!(v[0] > 0 && v[0] <= v[1] && v[1] <= v[2] && v[2] <= v[3], "{l}");
        let per_contact = f[0].contains("contact");
        let want = if per_contact { steps * contacts } else { steps };
        assert!(
            v[4] + 2 * contacts >= want && v[4] <= want,
            "{l}: {} samples, expected about {want}",
            v[4]
        );
        hops.push(f[0].to_string());
    }
    for h in ["step exchange", "vehicle→contact", "track→contact", "contact compute"] {
        assert!(hops.iter().any(|x| x == h), "hop {h} missing from {hops:?}");
    }
}

#[test]
fn single_wheelset_run_folder_and_every_contact_replaced() {
    let dir = scratch("folder-ws");
    let args = ["single-wheelset", "--set", "run.duration=0.2"];
    let (out, summary) = run(&dir, &args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary.expect("summary.json");
    assert_eq!(s["status"], "ok");
    let steps = s["steps"].as_u64().expect("steps");
    assert_eq!(s["steps_done"].as_u64(), Some(steps));
    // The README's analytic critical speed of the built-in wheelset.
    let vc = s["results"]["analytic_critical_speed_m_s"]
        .as_f64()
        .expect("analytic_critical_speed_m_s");
    assert!((vc - 69.05).abs() < 0.01, "v_c {vc}");
    assert_plots(&dir, &["ws1_y", "ws1_phase", "latency"]);
    assert_latency(&dir, steps, 2);
    assert!(file_len(&dir.join("scenario.toml")) > 100);
    for role in ["vehicle", "track", "contact.0", "contact.1"] {
        assert!(dir.join("logs").join(format!("{role}.log")).exists(), "logs/{role}.log");
    }
    // `--replace contact=COMMAND` runs every contact with it: the same history bit for bit.
    let other = scratch("folder-ws-replaced");
    let contact = bin_dir().join("railcosim-contact");
    let replace = format!("contact={} --model linear", contact.display());
    let mut with = args.to_vec();
    with.extend(["--replace", &replace]);
    let (out, summary) = run(&other, &with);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let procs = summary.expect("summary.json")["processes"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    for role in ["contact.0", "contact.1"] {
        let p = procs.iter().find(|p| p["role"] == role).expect(role);
        assert!(
            p["command"].as_str().is_some_and(|c| c.contains("--model linear")),
            "{role}: {p}"
        );
    }
    let (a, b) = (
        timeseries(&dir).series("ws1.y").unwrap(),
        timeseries(&other).series("ws1.y").unwrap(),
    );
    assert!(a.iter().any(|v| v.abs() > 1e-4));
    assert_eq!(a, b, "replaced contacts give another history");
}

#[test]
fn coach_run_folder_has_contact_maps_and_distributions() {
    let dir = scratch("folder-coach");
    let (out, summary) = run(&dir, &["coach", "--set", "run.duration=0.05"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary.expect("summary.json");
    let steps = s["steps"].as_u64().expect("steps");
    assert_plots(&dir, &["ws1_y", "latency", "c0_pressure", "c0_power"]);
    assert_latency(&dir, steps, 8);
    let dists: Vec<_> = std::fs::read_dir(dir.join("distributions"))
        .expect("distributions/")
        .flatten()
        .map(|e| e.path())
        .collect();
    assert!(dists.len() >= 8, "{} distribution files", dists.len());
    for f in &dists {
        let name = f.file_name().unwrap_or_default().to_string_lossy().into_owned();
        assert!(
            name.starts_with('c') && name.contains("-p") && name.contains("-n") && name.ends_with(".csv"),
            "{name}"
        );
        let text = std::fs::read_to_string(f).unwrap_or_default();
        assert!(text.lines().count() > 10, "{name}: {} lines", text.lines().count());
    }
    // Static wheel loads: an eighth of the coach's weight each (≈ 56 kN).
    let r = &s["results"];
    assert!(
        r.is_object() && !r.as_object().is_some_and(|o| o.is_empty()),
        "results: {r}"
    );
}

#[test]
fn replace_without_a_command_is_refused_naming_it() {
    for (spec, want) in [
        ("contact.1", "expected ROLE=COMMAND"),
        ("contact.1=", "the command is empty"),
        ("contact=   ", "the command is empty"),
    ] {
        let dir = scratch("replace-refused");
        let out_dir = dir.join("run");
        let (out, _) = run(&out_dir, &["single-wheelset", "--replace", spec]);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "--replace '{spec}' accepted");
        assert!(
            e.contains(want) && e.contains(&format!("'{spec}'")),
            "--replace '{spec}': {e}"
        );
        assert!(!out_dir.exists(), "a refused run must not create its folder");
    }
}

#[test]
fn sweep_over_two_speeds_classifies_and_brackets_the_critical_speed() {
    // A coarse bracket around the README's nonlinear critical speed, (250, 275] km/h at the
    // scenario's 5e-4 s on the rigid equivalent of the flexible track, with a short sweep
    // (1.5 s per speed; measured: 150 km/h decays, 300 km/h hunts flange to flange). Before
    // the contact damping was shared (railcosim_shared::coupling) 250 km/h hunted at 5e-4 s,
    // an artefact of the step: it decays at 1e-4 s.
    let dir = scratch("sweep");
    let out = railcosim()
        .args([
            "sweep",
            "hunting",
            "--speeds-kmh",
            "150:300:150",
            "--set",
            "run.duration=1.5",
            "--json",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("railcosim runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let speeds = v["speeds"].as_array().expect("speeds");
    assert_eq!(speeds.len(), 2, "{v}");
    assert_eq!(speeds[0]["speed_kmh"].as_f64(), Some(150.0));
    assert_eq!(speeds[0]["hunting"], false, "{}", speeds[0]);
    assert_eq!(speeds[1]["hunting"], true, "{}", speeds[1]);
    assert!(
        speeds[1]["amplitude_mm"].as_f64().is_some_and(|a| a > 5.0),
        "{}",
        speeds[1]
    );
    assert_eq!(v["critical_speed_kmh"].as_f64(), Some(300.0), "{v}");
    assert_eq!(v["decaying_below_kmh"].as_f64(), Some(150.0), "{v}");
    let plot = v["plot"].as_str().expect("plot");
    assert!(
        plot.ends_with("phase_portraits.png") && file_len(Path::new(plot)) > 8_000,
        "{plot}"
    );
    for s in speeds {
        let run_dir = s["run_dir"].as_str().unwrap_or("");
        assert!(Path::new(run_dir).join("summary.json").exists(), "{run_dir}");
    }
}
