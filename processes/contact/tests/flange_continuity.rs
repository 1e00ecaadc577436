//! The FASTSIM and BEM wheel–rail force is a continuous function of the wheelset pose through tread,
//! flange root and flange flank (S1002 on 60E1 1:40), incl. the rigid contact jump from the
//! flange root to the flank at y ≈ 6.26 mm, where the gap is nearly conformal over 6 mm and
//! the gap minimum jumps by 4 mm for a µm of shift.
//!
//! Sweep: the left wheel at the rigid-contact pose of each lateral shift y (roll and height of
//! `WheelsetGeometry::solve`) lowered by dz, y = 0 … 10 mm, yaw 0 and ±2 mrad, dz = −50, −100,
//! −200 µm. Coarsened for the test's run time: steps of 25 µm, refined to 1 µm in every coarse
//! step where the patch count or the contact angle changes (a region born, merged or gone, the
//! contact moving to the flange) and in the two coarse steps of the largest force change (a
//! full 1 µm sweep of all nine cases, 90 000 solves, gives the same largest changes to 0.1 kN). Measured (this model): the largest change of a force component
//! between neighbours is 9 / 14 / 22 kN per µm at the three heights, all at the rigid jump,
//! where the pose track itself turns (the wheelset climbs the flank at 2.7 µm per µm of shift,
//! and the BEM's normal force falls as fast there, ~12 kN/µm); the earlier model (a Hertz ellipse
//! at each gap minimum) jumped by 123 kN there. Bounds: 30 kN per µm, and no jump: around the
//! largest change, the change over a quarter of the step is at most 0.6 of it (a continuous
//! force changes by about a quarter, a jump by all of it).

use nalgebra::Vector3;
use railcosim_contact::geometry::WheelsetGeometry;
use railcosim_contact::wheel_rail::{PatchModel, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, RailState, WheelState};

/// Force and moment about the wheelset centre on the left wheel at shift y (m).
fn wrench(c: &mut WheelRailContact, geom: &WheelsetGeometry, y: f64, yaw: f64, dz: f64) -> [f64; 6] {
    sample(c, geom, y, yaw, dz).0
}

/// The wrench, the patch count and the first patch's contact angle.
fn sample(c: &mut WheelRailContact, geom: &WheelsetGeometry, y: f64, yaw: f64, dz: f64) -> ([f64; 6], u32, f64) {
    let st = geom.solve(y, yaw).expect("rigid contact pose");
    let w = WheelState::rolling([0.0, y, st.pose.z + dz], [yaw, st.pose.roll, 0.0], 55.6, 0.46);
    let rail = RailState::at_rest(0.025);
    let r = c.solve(0, 0, &w, &rail, 55.6).expect("contact");
    let f = Vector3::from(r.force);
    let m = Vector3::from(r.moment) + (Vector3::from(r.reference_point) - Vector3::from(w.origin)).cross(&f);
    ([f.x, f.y, f.z, m.x, m.y, m.z], r.n_patches, r.patches[0].contact_angle)
}

/// Largest change between neighbours: (force, N; moment, N m; y of the force's).
fn largest_change(ws: &[(f64, [f64; 6])]) -> (f64, f64, f64) {
    let mut worst = (0.0f64, 0.0f64, 0.0);
    for p in ws.windows(2) {
        let df = (0..3).map(|i| (p[1].1[i] - p[0].1[i]).abs()).fold(0.0, f64::max);
        let dm = (3..6).map(|i| (p[1].1[i] - p[0].1[i]).abs()).fold(0.0, f64::max);
        if df > worst.0 {
            worst.0 = df;
            worst.2 = p[0].0;
        }
        worst.1 = worst.1.max(dm);
    }
    worst
}

fn sweep(model: PatchModel, heights: &[f64]) {
    let geom = WheelsetGeometry::standard().expect("standard layout");
    let mut c = WheelRailContact::new(
        WheelRailSettings {
            model,
            ..Default::default()
        },
        geom.clone(),
    )
    .expect("model");
    let step = 1e-6;
    for &dz in heights {
        for yaw in [0.0, 2e-3, -2e-3] {
            let coarse_step = 25.0 * step;
            let coarse: Vec<(f64, ([f64; 6], u32, f64))> = (0..=400)
                .map(|k| {
                    let y = k as f64 * coarse_step;
                    (y, sample(&mut c, &geom, y, yaw, dz))
                })
                .collect();
            let mut refine: Vec<usize> = (0..400)
                .filter(|&k| {
                    let (a, b) = (&coarse[k].1, &coarse[k + 1].1);
                    a.1 != b.1 || (a.2 - b.2).abs() > 0.02
                })
                .collect();
            let mut by_change: Vec<(f64, usize)> = (0..400)
                .map(|k| {
                    let d = (0..3)
                        .map(|i| (coarse[k + 1].1.0[i] - coarse[k].1.0[i]).abs())
                        .fold(0.0, f64::max);
                    (d, k)
                })
                .collect();
            by_change.sort_by(|a, b| b.0.total_cmp(&a.0));
            refine.extend(by_change.iter().take(2).map(|p| p.1));
            refine.sort_unstable();
            refine.dedup();
            // The largest change per µm over the refined coarse steps.
            let (mut df, mut dm, mut at) = (0.0f64, 0.0f64, 0.0);
            for &k in &refine {
                let fine: Vec<(f64, [f64; 6])> = (0..=25)
                    .map(|j| {
                        let y = coarse[k].0 + j as f64 * step;
                        (y, wrench(&mut c, &geom, y, yaw, dz))
                    })
                    .collect();
                let (f, m, y) = largest_change(&fine);
                if f > df {
                    (df, at) = (f, y);
                }
                dm = dm.max(m);
            }
            // Elsewhere 25 µm may change by up to 25 times the bound per µm.
            for k in (0..400).filter(|k| !refine.contains(k)) {
                let d = (0..3)
                    .map(|i| (coarse[k + 1].1.0[i] - coarse[k].1.0[i]).abs())
                    .fold(0.0, f64::max);
                assert!(
                    d < 25.0 * 30e3,
                    "coarse step at y = {:.3} mm changes by {:.1} kN",
                    coarse[k].0 * 1e3,
                    d / 1e3
                );
            }
            let label = format!("{model:?}, dz {:.0} µm, yaw {:.0} mrad", dz * 1e6, yaw * 1e3);
            // The sweep passes flange contact: the flank carries a force.
            let flank = coarse.last().map_or(0.0, |s| s.1.0[1].abs());
            assert!(flank > 1e3, "{label}: lateral force at 10 mm {flank} N");
            assert!(
                df < 30e3,
                "{label}: force changes by {:.1} kN in 1 µm at y = {:.3} mm",
                df / 1e3,
                at * 1e3
            );
            // A moment about the wheelset centre: lever ~0.75 m.
            assert!(dm < 30e3, "{label}: moment changes by {:.1} kN m in 1 µm", dm / 1e3);
            // No jump at the largest change: a quarter step changes the force by well under the step.
            let quarter: Vec<(f64, [f64; 6])> = (0..=4)
                .map(|k| {
                    let y = at + k as f64 * 0.25 * step;
                    (y, wrench(&mut c, &geom, y, yaw, dz))
                })
                .collect();
            let (dq, _, _) = largest_change(&quarter);
            assert!(
                dq <= 0.6 * df + 50.0,
                "{label}: {:.2} kN of the {:.2} kN change at y = {:.4} mm happen in 0.25 µm (a jump)",
                dq / 1e3,
                df / 1e3,
                at * 1e3
            );
            eprintln!(
                "{label}: largest change {:.2} kN/µm at y = {:.3} mm, quarter step {:.2} kN; moment {:.2} kN m/µm",
                df / 1e3,
                at * 1e3,
                dq / 1e3,
                dm / 1e3
            );
        }
    }
}

#[test]
fn fastsim_force_is_continuous_from_tread_to_flange_flank() {
    sweep(PatchModel::Fastsim, &[-50e-6, -100e-6, -200e-6]);
}

/// The BEM at one height (run time): its patch frame is the region's (centroid, mean normal),
/// so the force no longer turns with the jumping gap minimum. Measured: 12.3 / 12.1 / 11.4 kN per
/// µm (yaw 0, +2, −2 mrad), at the rigid contact jump; before, the frame at the gap minimum
/// turned the force by 30° there (fz 160 → 82 kN, fy −113 → −173 kN in 1 µm at dz −200 µm).
#[test]
fn bem_force_is_continuous_from_tread_to_flange_flank() {
    sweep(PatchModel::Bem, &[-100e-6]);
}
