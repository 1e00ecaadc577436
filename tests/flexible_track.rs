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
