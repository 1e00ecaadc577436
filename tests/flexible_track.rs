//! The coach on the flexible track (RF) across the process set: the settle phase seats the
//! vehicle against the rails in place, the track tares itself at step 0 to its static
//! deflection under those loads (`railcosim_track::flexible::model`), so the run starts at rest
//! at the static wheel loads and stays there while the wheels pass the sleepers.

use railcosim_tests::{run, scratch, timeseries};

/// `railcosim run centred-200 --set track.model=flexible`, coarse to keep it quick: 64 sleepers
/// (the shortest ring that holds the coach), modes to 1 kHz, a 20 mm section mesh, 50 ms.
#[test]
fn rf_centred_running_settles_at_the_static_wheel_load() {
    let dir = scratch("rf-centred");
    let (out, summary) = run(
        &dir,
        &[
            "centred-200",
            "--set",
            "track.model=flexible",
            "--set",
            "track.sleepers=64",
            "--set",
            "track.max_freq=1000",
            "--set",
            "track.mesh_size=0.02",
            "--set",
            "run.duration=0.05",
            "--set",
            "run.output_interval=0.001",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = summary.expect("summary.json");
    let settle = &summary["settle"];
    let (res, tol) = (
        settle["residual_n"].as_f64().unwrap(),
        settle["tolerance_n"].as_f64().unwrap(),
    );
    assert!(res <= tol && tol > 0.0, "{settle}");
    let loads = summary["results"]["static_wheel_load_n"]
        .as_array()
        .expect("static loads");
    let t = timeseries(&dir);
    for (i, q) in loads.iter().enumerate() {
        let q = q.as_f64().unwrap();
        // The coach's static wheel load (symmetric car body: all eight alike).
        assert!((q - 56.0e3).abs() < 0.01 * 56.0e3, "c{i}: static load {q} N");
        let f = t.series(&format!("c{i}.fn")).unwrap();
        assert!(f.len() >= 45, "{} samples", f.len());
        // At rest at step 0: the track's deflection is the static one under these very loads.
        assert!(
            (f[0] - q).abs() < 1e-3 * q,
            "c{i}.fn starts at {} N, static {q} N",
            f[0]
        );
        // Starting to move from the static (not the moving) deflection and passing the
        // sleepers at v0 / a = 93 Hz: small swings (measured ±1.05 %), within 2 %.
        let worst = f.iter().map(|v| (v - q).abs() / q).fold(0.0, f64::max);
        assert!(worst < 0.02, "c{i}.fn strays {:.2} % from {q} N", 100.0 * worst);
        // Settled: the last 20 ms within 0.2 % of the static load on average.
        let tail = &f[f.len() - 20..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        assert!((mean / q - 1.0).abs() < 2e-3, "c{i}.fn ends at {mean} N, static {q} N");
        // The rails stay near their loaded position: the published displacement (from the
        // static deflection, 0.57 mm under 56 kN) stays below 5 % of it.
        let z = t.series(&format!("rail{i}.z")).unwrap();
        let zmax = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(zmax < 0.05 * 0.57e-3, "rail{i}.z reaches {zmax} m");
    }
}

/// FF (flexible wheelsets on the flexible track) with the BEM at 1e-4 s: the rim section and
/// the rail head are both light, and with each side integrating against the whole contact
/// damping their lateral velocities alternated every step — a 5 kHz chatter of the lateral
/// creep force of ±2.06 kN (full settings; `railcosim_shared::coupling`, "The damping of the
/// relative motion"). The step-to-step part of every wheel's lateral force, the rms of its
/// second difference over 4 (an alternation ±a gives a), must stay below 0.1 % of the wheel's
/// normal force (measured with the shared damping: 0.1 N at full settings). Coarse: 64 sleepers
/// and a 20 mm section mesh, but the rail modes to the full 3 kHz (with modes to 1 or 2 kHz the
/// rail head is too heavy to chatter: 2.12 kN with 3 kHz, 54 N with 2 kHz, both σ = 1).
#[test]
fn ff_lateral_creep_forces_do_not_alternate_step_to_step() {
    let dir = scratch("ff-centred");
    let (out, _) = run(
        &dir,
        &[
            "centred-200",
            "--set",
            "vehicle.wheelsets=flexible",
            "--set",
            "track.model=flexible",
            "--set",
            "run.step=1e-4",
            "--set",
            "track.sleepers=64",
            "--set",
            "track.mesh_size=0.02",
            "--set",
            "run.duration=0.03",
            "--set",
            "run.output_interval=1e-4",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let t = timeseries(&dir);
    for i in 0..8 {
        let fy = t.series(&format!("c{i}.fy")).unwrap();
        let fn_ = t.series(&format!("c{i}.fn")).unwrap();
        assert!(fy.len() >= 250, "{} samples", fy.len());
        let tail = &fy[fy.len() / 2..];
        let d2: Vec<f64> = tail.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
        let alternation = (d2.iter().map(|d| d * d).sum::<f64>() / d2.len() as f64).sqrt() / 4.0;
        let size = fn_[fn_.len() - 1].abs();
        assert!(
            alternation < 1e-3 * size,
            "c{i}.fy alternates by {alternation:.1} N step to step (Fn {size:.0} N)"
        );
    }
}
