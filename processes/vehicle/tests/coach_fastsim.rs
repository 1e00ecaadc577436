//! The coach on rigid rails with the real wheel–rail contact (S1002 on 60E1 1:40, Hertz +
//! FASTSIM at the rigid contact points), in process: a disturbance decays below the
//! critical speed and grows into a flange limit cycle far above it. Short runs (2 s) to keep
//! CI fast; the 10 s runs and the speed sweep are in `railcosim sweep hunting`.

use railcosim_shared::ScenarioDoc;

mod common;
use railcosim_vehicle::coach::setup::CoachRun;

fn run(speed_m_s: f64, duration_s: f64) -> CoachRun {
    run_from(speed_m_s, duration_s, 3e-3)
}

fn run_from(speed_m_s: f64, duration_s: f64, y0: f64) -> CoachRun {
    let text = format!(
        "[run]\nduration = {duration_s}\nstep = 1e-4\noutput_interval = 1e-3\n\
         [vehicle]\nmodel = \"coach\"\nspeed = {speed_m_s}\ninitial_lateral = {y0}\n\
         [track]\nmodel = \"rigid\"\n[contact]\nmodel = \"fastsim\"\nmu = 0.3\n"
    );
    let doc = ScenarioDoc::parse(&text, "test").expect("scenario");
    let r = common::run_scenario(&doc);
    r
}

/// Limit-cycle frequency of ws1.y at 400 km/h (measured; 5.850 Hz before the rigid track became
/// the flexible track's rigid equivalent, issue 13).
const FREQ_400: f64 = 5.727;

fn series(r: &CoachRun, name: &str) -> Vec<f64> {
    r.coach.table.series(name).unwrap_or_else(|| panic!("no column {name}"))
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn below_the_critical_speed_a_3_mm_disturbance_decays() {
    // S1002 on 60E1 1:40 has a high equivalent conicity at small amplitudes (EN 15302:
    // tan γe = 0.36 at 1 mm, 0.18 at 3 mm; `railcosim conicity --amplitude A`), so the coach
    // keeps a small limit cycle (≈ 1.3 mm) already at 200 km/h; 150 km/h lies below.
    let r = run(150.0 / 3.6, 2.0);
    let y = series(&r, "ws1.y");
    let n = y.len();
    let (early, last) = (max_abs(&y[n / 4..n / 2]), max_abs(&y[3 * n / 4..]));
    eprintln!(
        "150 km/h: max |ws1.y| {:.3} mm (0.5–1 s), {:.3} mm (1.5–2 s)",
        early * 1e3,
        last * 1e3
    );
    assert!(last < 0.1e-3, "ws1.y still {last} m after 1.5 s");
    assert!(last < 0.5 * early, "not decaying: {early} then {last} m");
    assert!(max_abs(&series(&r, "ws4.y")) < 3e-3);
}

#[test]
fn far_above_the_critical_speed_the_leading_wheelset_hunts_into_the_flange() {
    // The README's 400 km/h limit cycle (h = 1e-4 s, max |ws1.y| over 1.5–2 s): 9.279 mm,
    // flange to flange, settled after 1 s, so 2 s suffice here. (7.520 mm before the rigid
    // track became the flexible track's rigid equivalent, issue 13: its lateral stiffness fell
    // from 45.8 to 13.8 MN/m per rail, so the flange pushes the rail out further; 7.564 mm
    // before the FASTSIM patches were taken from the interpenetration regions;
    // docs/flange-contact.md.)
    let r = run(400.0 / 3.6, 2.0);
    let y = series(&r, "ws1.y");
    let n = y.len();
    let (late, early) = (max_abs(&y[3 * n / 4..]), max_abs(&y[n / 2..3 * n / 4]));
    let sum = railcosim_vehicle::coach::summary::summarise(&r.coach.table, 1.0, 0.5e-3).unwrap();
    eprintln!(
        "400 km/h: max |ws1.y| {:.3} mm (1-1.5 s), {:.3} mm (1.5-2 s); summary: amplitude {:.3} mm, {:.3} Hz",
        early * 1e3,
        late * 1e3,
        sum.limit_cycle_amplitude_m * 1e3,
        sum.frequency_hz
    );
    assert!(
        (late - 9.279e-3).abs() < 0.005 * 9.279e-3,
        "limit cycle {late} m (README 9.279 mm)"
    );
    assert!((late - early).abs() < 0.01 * late, "not settled: {early} then {late} m");
    assert!(sum.hunting);
    // Frequency from the interpolated upward zero crossings of ws1.y over the last second
    // (the summary counts whole cycles in its window: ±1 cycle per window).
    let t = series(&r, "t");
    let up: Vec<f64> = (n / 2..n - 1)
        .filter(|&i| y[i] < 0.0 && y[i + 1] >= 0.0)
        .map(|i| t[i] + (t[i + 1] - t[i]) * y[i] / (y[i] - y[i + 1]))
        .collect();
    assert!(up.len() >= 4, "{} crossings", up.len());
    let freq = (up.len() - 1) as f64 / (up[up.len() - 1] - up[0]);
    eprintln!(
        "400 km/h: {freq:.4} Hz from {} crossings; summary {:.3} Hz",
        up.len(),
        sum.frequency_hz
    );
    assert!((freq - FREQ_400).abs() < 0.01 * FREQ_400, "{freq} Hz");
    assert!(
        (sum.frequency_hz - FREQ_400).abs() < 0.3,
        "summary {} Hz",
        sum.frequency_hz
    );
    let flange = (0..2).any(|i| series(&r, &format!("c{i}.contact_angle")).iter().any(|&g| g > 1.0));
    assert!(
        flange,
        "no flange contact (contact angle > 1 rad) on the leading wheelset"
    );
}

#[test]
fn mirrored_disturbances_give_mirrored_histories_on_the_real_profiles() {
    // S1002 and 60E1 are placed mirror-symmetrically for the right wheel: a disturbance to
    // the right must give the mirror image of one to the left, through flange contact.
    let (l, r) = (run_from(400.0 / 3.6, 0.4, 3e-3), run_from(400.0 / 3.6, 0.4, -3e-3));
    for (name, sign) in [
        ("ws1.y", -1.0),
        ("ws1.yaw", -1.0),
        ("ws1.roll", -1.0),
        ("ws1.z", 1.0),
        ("bf1.y", -1.0),
        ("cb.y", -1.0),
    ] {
        let (a, b) = (series(&l, name), series(&r, name));
        let scale = max_abs(&a).max(1e-9);
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - sign * y).abs())
            .fold(0.0f64, f64::max);
        // Mirrored to round-off, not bit for bit (the left and right placements round
        // differently); flange impacts amplify it, hence 1e-4 of the amplitude.
        assert!(worst < 1e-4 * scale, "{name}: mirror error {worst} of {scale}");
    }
    let (a, b) = (series(&l, "c0.fn"), series(&r, "c1.fn"));
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f64, f64::max);
    assert!(worst < 1e-3 * 56e3, "left wheel vs mirrored right wheel: {worst} N");
    let angle = max_abs(&series(&l, "c0.contact_angle")).max(max_abs(&series(&l, "c1.contact_angle")));
    eprintln!("largest contact angle of the leading wheelset: {angle:.3} rad");
    assert!(angle > 1.0, "no flange contact in the mirrored runs ({angle} rad)");
}
