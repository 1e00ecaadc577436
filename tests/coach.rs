//! The coach across the process set: the shared-memory run reproduces the in-process run of
//! the same models bit for bit (the protocol adds nothing and loses nothing).

use railcosim_contact::model::ContactConfig;
use railcosim_shared::ScenarioDoc;
use railcosim_shared::output::Table;
use railcosim_tests::{run, scratch, timeseries};
use railcosim_vehicle::coach::setup::CoachRun;

#[test]
fn shared_memory_run_equals_in_process_run() {
    let dir = scratch("coach-ipc");
    let (out, summary) = run(&dir, &["hunting", "--set", "run.duration=0.2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = summary.unwrap();
    let loads = summary["results"]["static_wheel_load_n"].as_array().unwrap();
    assert_eq!(loads.len(), 8);
    let ipc = timeseries(&dir);

    let text = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    let doc = ScenarioDoc::parse(&text, "scenario.toml").unwrap();
    let contact = ContactConfig::from_doc(&doc).unwrap();
    let track = railcosim_track::config::TrackConfig::from_scenario(&doc).expect("track");
    let mut local = CoachRun::from_doc(&doc, track, (0..8).map(|_| contact.build()).collect()).unwrap();
    local.run().unwrap();
    let local_dir = scratch("coach-local");
    local.finish(&local_dir).unwrap();
    let local = Table::read_csv(&local_dir.join("parts").join("vehicle.csv")).unwrap();

    assert_eq!(ipc.rows.len(), local.rows.len());
    for name in ["ws1.y", "ws1.yaw", "bf1.y", "cb.y", "c0.fn", "c1.fy"] {
        let (a, b) = (ipc.series(name).unwrap(), local.series(name).unwrap());
        assert!(a.iter().any(|v| *v != 0.0), "{name} moves");
        assert_eq!(a, b, "{name} differs between the shared-memory and the in-process run");
    }
}

#[test]
fn one_wheel_swapped_to_the_fastsim_binary_starts_at_its_own_equilibrium() {
    // The alternative contact model as its own binary on the leading left wheel, the BEM on
    // the others (the swap example of the README). The settle phase runs with the processes of
    // the run, so the replaced wheel starts at rest too: before it, c0 started at 45.6 kN and
    // swung to 60.1 kN.
    let dir = scratch("coach-swap");
    let fastsim = railcosim_tests::bin_dir().join("railcosim-contact-fastsim");
    let replace = format!("contact.0={}", fastsim.display());
    let (out, summary) = run(
        &dir,
        &[
            "centred-200",
            "--set",
            "run.duration=0.1",
            "--set",
            "run.output_interval=0.001",
            "--replace",
            &replace,
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = summary.unwrap();
    let procs = summary["processes"].as_array().expect("processes");
    let c0 = procs.iter().find(|p| p["role"] == "contact.0").expect("contact.0");
    assert!(
        c0["command"]
            .as_str()
            .unwrap_or("")
            .contains("railcosim-contact-fastsim")
    );
    let t = timeseries(&dir);
    let (p0, p1) = (t.series("c0.pmax_mpa").unwrap(), t.series("c1.pmax_mpa").unwrap());
    let (a, b) = (*p0.last().unwrap(), *p1.last().unwrap());
    // Hertz on the centred patch vs the BEM's two-maxima patch (770 MPa).
    assert!(
        a > 300.0 && b > 700.0 && (a - b).abs() > 50.0,
        "FASTSIM {a} MPa vs BEM {b} MPa"
    );
    // Every wheel, the replaced one and the built-in ones, starts at its static load and stays
    // there: within 1 % of its median over the first 0.1 s, the first sample within 0.5 %.
    for wheel in ["c0", "c1", "c2", "c7"] {
        let f = t.series(&format!("{wheel}.fn")).unwrap();
        assert!(f.len() >= 90, "{} samples", f.len());
        let mut sorted = f.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        assert!((median - 56e3).abs() < 0.05 * 56e3, "{wheel}: median {median} N");
        let worst = f.iter().map(|v| (v - median).abs() / median).fold(0.0, f64::max);
        assert!(
            worst < 0.01,
            "{wheel}.fn strays {:.2} % from its median {median} N",
            100.0 * worst
        );
        let first = (f[0] - median).abs() / median;
        assert!(first < 0.005, "{wheel}.fn starts {:.2} % off its median", 100.0 * first);
    }
    // The summary says how the equilibrium was found.
    let settle = &summary["settle"];
    assert!(settle["exchanges"].as_u64().unwrap_or(0) > 0, "{settle}");
    let (res, tol) = (
        settle["residual_n"].as_f64().unwrap(),
        settle["tolerance_n"].as_f64().unwrap(),
    );
    assert!(res <= tol && tol > 0.0, "{settle}");
}

#[test]
fn flexible_wheelsets_centred_settle_and_widen_the_rim_rail_angle() {
    // RR and FR on rigid rails (Kaiser 2012 §2.1): the same coach, centred at 200 km/h, the
    // BEM contact; FR with the built-in flexible wheelset (modes to 1.5 kHz, k <= 6).
    let angles = |extra: &[&str], name: &str| {
        let dir = scratch(name);
        let mut args = vec!["centred-200", "--set", "run.duration=0.02"];
        args.extend_from_slice(extra);
        let (out, summary) = run(&dir, &args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let s = summary.expect("summary.json");
        let settle = &s["settle"];
        let (res, tol) = (
            settle["residual_n"].as_f64().unwrap(),
            settle["tolerance_n"].as_f64().unwrap(),
        );
        assert!(res <= tol && tol > 0.0, "{name}: {settle}");
        // Settled: every wheel starts at the static load Q = 56.0 kN and stays there (0.5 %).
        let t = timeseries(&dir);
        for i in 0..8 {
            let f = t.series(&format!("c{i}.fn")).unwrap();
            let worst = f.iter().map(|v| (v - f[0]).abs()).fold(0.0, f64::max);
            assert!((f[0] - 56.0e3).abs() < 0.01 * 56.0e3, "{name} c{i}: {} N", f[0]);
            assert!(worst < 0.005 * f[0], "{name} c{i}.fn strays {worst} N");
        }
        let a: Vec<f64> = s["results"]["rim_rail_angle_mrad"]
            .as_array()
            .expect("rim_rail_angle_mrad")
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(a.len(), 8);
        a
    };
    let rr = angles(&[], "coach-rr");
    let fr = angles(
        &["--set", "vehicle.wheelsets=flexible", "--set", "run.step=1e-4"],
        "coach-fr",
    );
    // RR: the rim stands upright on the 1:40 rail head, atan(1/40) = 24.995 mrad.
    for a in &rr {
        assert!((a - 24.995).abs() < 0.01, "RR rim-rail angle {a} mrad");
    }
    // FR: the static camber of the loaded wheelset (top outward) adds to it on every wheel.
    // Reference: the FE statics of the same wheelset and load, solved on the mesh directly
    // (not through the modes), for the same harmonics k <= 6; the modes to 1.5 kHz carry
    // most of it (measured 86 %, the rest lies in the truncated modes).
    let fe = railcosim_vehicle::wheelset::statics::builtin(railcosim_vehicle::wheelset::builtin::MESH_SIZE, 56.0e3, 6)
        .expect("FE statics");
    let camber = fe.camber_change_mrad[0];
    assert!(camber > 0.5, "FE camber {camber} mrad");
    for (i, (f, r)) in fr.iter().zip(&rr).enumerate() {
        assert!(f > r, "wheel {i}: FR {f} mrad not above RR {r} mrad");
        let d = f - r;
        assert!(
            d > 0.7 * camber && d < 1.05 * camber,
            "wheel {i}: FR − RR = {d} mrad against the FE's static camber {camber} mrad"
        );
    }
}
