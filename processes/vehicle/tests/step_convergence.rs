//! The macro step by convergence (issue 11, item 6): the built-in `hunting` scenario's
//! `run.step` h keeps the coach's 400 km/h limit cycle — the amplitude (half the peak-to-peak
//! range) and the zero-crossing frequency of `ws1.y` for t > 2 s of a 4 s run — within 1 % of
//! those at h/2, in process with the scenario's own contact (FASTSIM on the geometry tables).
//! About 20 s in release on 2 idle cores. The measured table of h against the limit cycle (the
//! shared-memory runs, `railcosim run hunting --set run.duration=4 --set run.step=H`) is in
//! docs/step-convergence.md; there h = 6e-4 s is the first step that leaves the 1 %.

use railcosim_shared::ScenarioDoc;

mod common;

const HUNTING: &str = include_str!("../../../launch/scenarios/hunting.toml");

/// (amplitude m, zero-crossing frequency Hz) of ws1.y for t > 2 s of a 4 s run at step h.
fn limit_cycle(h: f64) -> (f64, f64) {
    let mut doc = ScenarioDoc::parse(HUNTING, "hunting.toml").expect("scenario");
    doc.set("run.duration=4.0").expect("duration");
    doc.set(&format!("run.step={h:e}")).expect("step");
    let r = common::run_scenario(&doc);
    let t = r.coach.table.series("t").expect("t");
    let y = r.coach.table.series("ws1.y").expect("ws1.y");
    let from = t.iter().position(|&x| x > 2.0).expect("t > 2 s");
    let (t, y) = (&t[from..], &y[from..]);
    let max = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = y.iter().cloned().fold(f64::INFINITY, f64::min);
    let up: Vec<f64> = (0..y.len() - 1)
        .filter(|&i| y[i] < 0.0 && y[i + 1] >= 0.0)
        .map(|i| t[i] + (t[i + 1] - t[i]) * y[i] / (y[i] - y[i + 1]))
        .collect();
    assert!(up.len() >= 8, "{} upward zero crossings", up.len());
    (0.5 * (max - min), (up.len() - 1) as f64 / (up[up.len() - 1] - up[0]))
}

#[test]
fn the_hunting_step_keeps_the_400_kmh_limit_cycle_within_1_percent_of_half_the_step() {
    let doc = ScenarioDoc::parse(HUNTING, "hunting.toml").expect("scenario");
    let h = doc
        .section("run")
        .f64("step", 0.0, railcosim_shared::Range::Positive, "s")
        .expect("step");
    let (a1, f1) = limit_cycle(h);
    let (a2, f2) = limit_cycle(h / 2.0);
    eprintln!(
        "h = {h:e} s: {:.4} mm, {:.4} Hz; h/2: {:.4} mm, {:.4} Hz",
        a1 * 1e3,
        f1,
        a2 * 1e3,
        f2
    );
    // Flange to flange (the cycle the criterion is about), then within 1 %.
    assert!(a2 > 7e-3, "no flange-to-flange limit cycle: {a2} m");
    assert!((a1 - a2).abs() < 0.01 * a2, "amplitude {a1} m at h, {a2} m at h/2");
    assert!((f1 - f2).abs() < 0.01 * f2, "frequency {f1} Hz at h, {f2} Hz at h/2");
}
