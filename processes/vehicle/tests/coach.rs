//! Physics tests of the coach on rigid rails with the stand-in contact (in process, no IPC).

mod common;

use common::{rig, tail_amplitude};
use railcosim_shared::{ContactModel, ContactResult, RailState, VehicleModel, WheelState};
use railcosim_vehicle::coach::dynamics::{BF, BL, CB, energy};
use railcosim_vehicle::coach::{Coach, CoachParams};

const H: f64 = 1e-4;

fn params(speed: f64, y0: f64) -> CoachParams {
    CoachParams {
        speed,
        initial_lateral: y0,
        ..Default::default()
    }
}

#[test]
fn static_equilibrium_each_wheel_carries_an_eighth_of_the_weight() {
    let p = params(200.0 / 3.6, 0.0);
    // Independent sum of all bodies' masses: carbody, 2 bolsters, 2 bogie frames, 4 wheelsets.
    let total = 32_000.0 + 2.0 * 600.0 + 2.0 * 2_615.0 + 4.0 * 1_813.0;
    let q = total * 9.81 / 8.0;
    assert!((p.wheel_load() - q).abs() < 1e-9 * q);
    let mut r = rig(p, H, 10);
    r.run(0.3, H).unwrap();
    for i in 0..8 {
        let fz = r.series(&format!("c{i}.fz"));
        for (k, f) in fz.iter().enumerate() {
            assert!((f - q).abs() < 0.005 * q, "wheel {i}, row {k}: {f} N vs {q} N");
        }
    }
    // Free rolling: no longitudinal creep force, no longitudinal motion.
    for i in 0..8 {
        let fx = r.series(&format!("c{i}.fx"));
        assert!(fx.iter().all(|f| f.abs() < 1.0), "wheel {i}: {:?}", &fx[..3]);
    }
    assert!(r.series("ws1.x").iter().all(|x| x.abs() < 1e-7));
    assert_eq!(r.coach.rejected_linearisations, 0);
    // The track stays at its loaded position, the carbody where it was.
    assert!(r.track.state.iter().all(|s| s[1].abs() < 1e-6), "{:?}", r.track.state);
    assert!(r.series("cb.z").iter().all(|z| z.abs() < 1e-5));
}

#[test]
fn free_coach_without_disturbance_stays_centred() {
    // Well above the critical speed: any asymmetry of the numerics would grow.
    let mut r = rig(params(400.0 / 3.6, 0.0), H, 10);
    r.run(1.0, H).unwrap();
    let y = r.series("ws1.y");
    let worst = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!("centred at 400 km/h: max |ws1.y| = {worst:e} m");
    assert!(worst < 1e-6, "max |ws1.y| = {worst} m");
}

#[test]
fn undamped_suspension_keeps_its_energy() {
    // Wheelsets held on rigid supports, damping and friction removed: a free vibration of
    // carbody, bolsters and bogie frames conserves E = T + V (linear springs, preloads balance
    // gravity). Tolerance: 1e-5 of the initial energy over 1 s (RK4 at h = 1e-4 s).
    let mut p = params(50.0, 0.0).undamped();
    p.hold_wheelsets = true;
    let mut c = Coach::new(p.clone(), H, 100);
    let q = &mut c.state.q;
    q[CB] = 5e-3;
    q[CB + 1] = -3e-3;
    q[CB + 2] = 2e-3;
    q[CB + 4] = 1e-3;
    q[BL] = 2e-3;
    q[BF + 1] = 2e-3;
    q[BF + 3] = 1e-3;
    q[BF + 6 + 5] = -1e-3;
    q[BF + 6 + 2] = 1e-3;
    let e0 = energy(&c.p, &c.geo, &c.state);
    assert!(e0 > 10.0, "{e0}");
    let none = vec![ContactResult::default(); 8];
    let mut worst = 0.0f64;
    let (mut y_min, mut t_max) = (f64::INFINITY, 0.0f64);
    for n in 0..10_000 {
        c.advance(n, &none).unwrap();
        let e = energy(&c.p, &c.geo, &c.state);
        worst = worst.max((e - e0).abs() / e0);
        y_min = y_min.min(c.state.q[CB]);
        t_max = t_max.max(0.5 * p.carbody.mass * c.state.v[CB].powi(2));
    }
    eprintln!(
        "energy: E0 = {e0:.3} J, max relative error over 1 s {worst:.2e}; carbody y down to {y_min:.2e} m, lateral kinetic energy up to {t_max:.3} J"
    );
    assert!(worst < 1e-5, "relative energy error {worst}");
    // The bodies really moved: the carbody swung through the centre (from +5 mm) and a large
    // part of the energy was kinetic on the way.
    assert!(y_min < -1e-3, "carbody lateral displacement never below {y_min} m");
    // Measured: down to −3.2 mm, 6.4 J of 169 J in the carbody's lateral motion alone.
    assert!(
        t_max > 0.02 * e0,
        "carbody lateral kinetic energy only {t_max} J of {e0} J"
    );
    // With the damping back, the same vibration loses energy.
    let mut p2 = params(50.0, 0.0);
    p2.hold_wheelsets = true;
    let mut d = Coach::new(p2, H, 100);
    d.state.q = c.state.q;
    d.state.v = c.state.v;
    let e1 = energy(&d.p, &d.geo, &d.state);
    for n in 0..5_000 {
        d.advance(n, &none).unwrap();
    }
    assert!(energy(&d.p, &d.geo, &d.state) < 0.5 * e1);
}

#[test]
fn mirrored_disturbances_give_mirrored_histories() {
    let mut left = rig(params(120.0, 3e-3), H, 10);
    let mut right = rig(params(120.0, -3e-3), H, 10);
    left.run(1.0, H).unwrap();
    right.run(1.0, H).unwrap();
    for (name, sign) in [
        ("ws1.y", -1.0),
        ("ws1.yaw", -1.0),
        ("ws1.roll", -1.0),
        ("ws1.z", 1.0),
        ("ws3.y", -1.0),
        ("bf1.y", -1.0),
        ("bf2.yaw", -1.0),
        ("cb.y", -1.0),
        ("cb.roll", -1.0),
        ("bl1.yaw", -1.0),
    ] {
        let a = left.series(name);
        let b = right.series(name);
        let scale = a.iter().fold(1e-9f64, |m, v| m.max(v.abs()));
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(
                (x - sign * y).abs() < 1e-6 * scale.max(1e-3),
                "{name} row {k}: {x} vs {y}"
            );
        }
    }
    // Left wheel of one run = right wheel of the mirrored run.
    let a = left.series("c0.fn");
    let b = right.series("c1.fn");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-3 * 56e3, "{x} vs {y}");
    }
    // The disturbance did excite flange contact in 1 s at this speed.
    assert!(
        left.series("c0.n_patches").iter().any(|&n| n == 2.0) || left.series("c1.n_patches").iter().any(|&n| n == 2.0)
    );
}

#[test]
fn below_critical_speed_a_disturbance_decays() {
    let mut r = rig(params(60.0, 3e-3), H, 10);
    r.run(3.0, H).unwrap();
    let y = r.series("ws1.y");
    let a = tail_amplitude(&y, 0.15);
    eprintln!("60 m/s: amplitude after 3 s {:.2e} m", a);
    assert!(a < 0.1e-3, "amplitude after 3 s: {a} m");
}

#[test]
fn far_above_critical_speed_a_flange_limit_cycle_converges_in_h() {
    let run = |h: f64| {
        let mut r = rig(params(120.0, 3e-3), h, (1e-3 / h).round() as u64);
        r.run(3.0, h).unwrap();
        r
    };
    let a = run(H);
    let y = a.series("ws1.y");
    let amp = tail_amplitude(&y, 1.0 / 3.0);
    let earlier = {
        let n = y.len();
        tail_amplitude(&y[..2 * n / 3], 0.5)
    };
    eprintln!(
        "limit cycle at 120 m/s: {:.4} mm (2-3 s), {:.4} mm (1-2 s)",
        amp * 1e3,
        earlier * 1e3
    );
    assert!(amp > 5e-3, "limit-cycle amplitude {amp} m");
    assert!(
        (amp - earlier).abs() < 0.01 * amp,
        "not a limit cycle: {earlier} then {amp}"
    );
    // Flange contact (contact angle of the flange, 70°) in the limit cycle.
    let n = y.len();
    let flange = (0..2).any(|i| {
        a.series(&format!("c{i}.contact_angle"))[2 * n / 3..]
            .iter()
            .any(|&g| g > 1.0)
    }) || (0..2).any(|i| {
        a.series(&format!("c{i}.n_patches"))[2 * n / 3..]
            .iter()
            .any(|&p| p == 2.0)
    });
    assert!(flange, "no flange contact in the limit cycle");
    // The run summary agrees: hunting at ≈ 6 Hz with this amplitude, flange contact, static loads Q.
    let sum = railcosim_vehicle::coach::summary::summarise(&a.coach.table, 1.0, 0.5e-3).unwrap();
    assert!(sum.hunting && (sum.limit_cycle_amplitude_m - amp).abs() < 1e-4 * amp);
    assert!((5.0..7.0).contains(&sum.frequency_hz), "{}", sum.frequency_hz);
    assert!(sum.wheels.iter().any(|w| w.two_patch_fraction > 0.0));
    let q = a.coach.wheel_load();
    assert!(sum.wheels.iter().all(|w| (w.static_load_n - q).abs() < 0.02 * q));
    // With the default soft secondary yaw stiffness (2 kx b² = 320 kN m/rad) the bogie's yaw
    // moment stays below the 10 kN m friction level: the bolster sticks to the carbody.
    let mf_max = |r: &common::Rig| {
        r.series("bl1.friction_moment")
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let stick = mf_max(&a);
    assert!(stick < 10e3, "{stick}");
    // A lower friction level is reached and never exceeded: the bolster slides.
    let mut low = params(120.0, 3e-3);
    low.friction_moment = 500.0;
    let mut l = rig(low, H, 10);
    l.run(1.5, H).unwrap();
    let slide = mf_max(&l);
    let beta = |r: &common::Rig| r.series("bl1.yaw").iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!(
        "bolster 1: M0 = 10 kN m: max |M_f| {stick:.0} N m, |yaw| {:.2e} rad; M0 = 500 N m: max |M_f| {slide:.1} N m, |yaw| {:.2e} rad",
        beta(&a),
        beta(&l)
    );
    assert!(slide <= 500.0 * (1.0 + 1e-9) && slide > 495.0, "{slide}");
    assert!(beta(&l) > 10.0 * 500.0 / 1e7, "sliding beyond the pre-sliding angle");
    let b = run(H / 2.0);
    let amp2 = tail_amplitude(&b.series("ws1.y"), 1.0 / 3.0);
    eprintln!(
        "limit cycle at 120 m/s: h = {H} s: {:.4} mm, h/2: {:.4} mm, difference {:.3} %",
        amp * 1e3,
        amp2 * 1e3,
        100.0 * (amp - amp2).abs() / amp2
    );
    // Converging in h: against h/4, within 1 % at h and closer at h/2. Measured (the contact
    // damping shared by vehicle and track with σ = 2, railcosim_shared::coupling): 10.566,
    // 10.625, 10.635 mm at h, h/2, h/4 (0.65 % and 0.10 % off h/4); with σ = 1: 10.590,
    // 10.621, 10.640 mm (0.47 %, 0.17 %).
    let c = run(H / 4.0);
    let amp4 = tail_amplitude(&c.series("ws1.y"), 1.0 / 3.0);
    eprintln!("h/4: {:.4} mm", amp4 * 1e3);
    assert!((amp - amp4).abs() < 0.01 * amp4, "h: {amp} m, h/4: {amp4} m");
    assert!(
        (amp2 - amp4).abs() < (amp - amp4).abs(),
        "h: {amp} m, h/2: {amp2} m, h/4: {amp4} m"
    );
}

/// A contact that never touches: the wheels fall and lift off.
struct NoContact;

impl ContactModel for NoContact {
    fn solve(
        &mut self,
        _n: u64,
        c: u8,
        _w: &WheelState,
        _r: &RailState,
        _v: f64,
    ) -> Result<ContactResult, railcosim_shared::ModelError> {
        Ok(ContactResult {
            contact: c as u32,
            ..Default::default()
        })
    }
}

#[test]
fn lift_off_stops_the_run_naming_time_and_wheel() {
    let mut r = rig(params(50.0, 0.0), H, 10);
    let mut none: Vec<Box<dyn ContactModel>> = (0..8).map(|_| Box::new(NoContact) as Box<dyn ContactModel>).collect();
    let e = railcosim_shared::participant::step_in_process(&mut r.coach, &mut r.track, &mut none, 2000).unwrap_err();
    let e = railcosim_shared::error_chain(&e);
    assert!(
        e.contains("lift-off") && e.contains("contact 0") && e.contains("t = 0.05"),
        "{e}"
    );
    // The history up to the failure is kept.
    assert!(r.coach.table.rows.len() > 40);
}

#[test]
fn without_a_settle_solve_the_first_step_corrects_the_approach() {
    // Distributed runs whose contact processes cannot be called before the start: the datum
    // starts from the Hertz estimate and is corrected with the step-0 linearisation.
    use railcosim_track::rigid::{RigidTrack, RigidTrackParams, TrackData};
    let p = params(200.0 / 3.6, 0.0);
    let q = p.wheel_load();
    let mut coach = Coach::new(p, H, 10);
    // The track is told the static wheel load (the launcher sets track.static_wheel_load);
    // a tare to the estimate's loads would leave the difference to a slow settling.
    let mut tp = RigidTrackParams::new(&TrackData::default(), coach.p.speed, coach.geo.wheelset_x.to_vec());
    tp.static_wheel_load = Some(q);
    let mut track = RigidTrack::new(tp, H, 10);
    let mut contacts = common::contacts(Default::default());
    railcosim_shared::participant::step_in_process(&mut coach, &mut track, &mut contacts, 3000).unwrap();
    assert!(coach.settled);
    let fz = coach.table.series("c0.fz").unwrap();
    assert!(
        (fz[0] - q).abs() > 0.01 * q,
        "the estimate is off by a few per cent: {}",
        fz[0]
    );
    for f in &fz[1..] {
        assert!((f - q).abs() < 0.005 * q, "{f} vs {q}");
    }
}

/// The stand-in without its linearisation: what a contact model without derivatives sends.
struct Plain(railcosim_contact::standin::StandinContact);

impl ContactModel for Plain {
    fn solve(
        &mut self,
        _n: u64,
        c: u8,
        w: &WheelState,
        r: &RailState,
        v: f64,
    ) -> Result<ContactResult, railcosim_shared::ModelError> {
        let mut res = self.0.evaluate(c, w, r, v);
        res.has_linearisation = 0;
        res.stiffness = [[0.0; 6]; 6];
        res.damping = [[0.0; 6]; 6];
        Ok(res)
    }
}

#[test]
fn results_without_linearisation_use_the_hertzian_fallback() {
    let mut a = rig(params(120.0, 3e-3), H, 10);
    let mut b = rig(params(120.0, 3e-3), H, 10);
    b.contacts = (0..8)
        .map(|_| Box::new(Plain(Default::default())) as Box<dyn ContactModel>)
        .collect();
    a.run(2.0, H).unwrap();
    b.run(2.0, H).unwrap();
    let (ya, yb) = (a.series("ws1.y"), b.series("ws1.y"));
    let (aa, ab) = (tail_amplitude(&ya, 0.25), tail_amplitude(&yb, 0.25));
    eprintln!(
        "fallback: amplitude {:.4} mm vs linearised {:.4} mm",
        ab * 1e3,
        aa * 1e3
    );
    assert!((aa - ab).abs() < 0.05 * aa, "{ab} vs {aa}");
}

#[test]
fn divergence_is_reported_with_time_wheelset_and_cause() {
    use railcosim_vehicle::coach::dynamics::WS;
    let mut r = rig(params(50.0, 0.0), H, 10);
    r.coach.state.q[WS + 6 + 2] = 0.02;
    let e = railcosim_shared::error_chain(&r.run(0.001, H).unwrap_err());
    assert!(
        e.contains("wheelset 2") && e.contains("flange climb") && e.contains("t = 0.0001"),
        "{e}"
    );
    let mut r = rig(params(50.0, 0.0), H, 10);
    r.coach.state.v[WS + 6 * 3 + 1] = f64::NAN;
    let e = railcosim_shared::error_chain(&r.run(0.001, H).unwrap_err());
    assert!(
        e.contains("not finite") && e.contains("ws4.y rate, 1 of 86") && e.contains("t = 0.000000"),
        "{e}"
    );
}

#[test]
fn a_scenario_builds_settles_runs_and_writes_the_coach_in_process() {
    use railcosim_shared::ScenarioDoc;
    use railcosim_vehicle::coach::setup::CoachRun;
    let doc = ScenarioDoc::parse(
        "[run]\nduration = 0.05\nstep = 1e-4\noutput_interval = 1e-3\n[vehicle]\nmodel = \"coach\"\nspeed = 55.5\n[track]\nmodel = \"rigid\"\n",
        "t.toml",
    )
    .unwrap();
    let mut r = CoachRun::from_doc(
        &doc,
        railcosim_track::config::TrackConfig::from_scenario(&doc).unwrap(),
        common::contacts(Default::default()),
    )
    .unwrap();
    assert_eq!(r.settled.wheel_loads.len(), 8);
    r.run().unwrap();
    let dir = std::env::temp_dir().join(format!("railcosim-coach-test-{}", std::process::id()));
    r.finish(&dir).unwrap();
    let t = railcosim_shared::output::Table::read_csv(&dir.join("parts/vehicle.csv")).unwrap();
    assert_eq!(t.rows.len(), 50);
    for c in [
        "t",
        "cb.yaw",
        "bl2.yaw",
        "bf1.pitch",
        "ws4.spin_rate",
        "ws1.y_dot",
        "c7.pmax_mpa",
        "c0.max_power_density_w_mm2",
    ] {
        assert!(t.column(c).is_some(), "{c}");
    }
    assert!(dir.join("parts/track.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn explicit_coupling_is_stable_without_track_damping() {
    // The stiff wheel–rail normal contact coupled explicitly with an undamped track: the partner
    // reconstruction keeps the wheel/track bounce (≈ 200 Hz) bounded at h = 1e-4 s.
    use railcosim_vehicle::coach::dynamics::WS;
    let mut r = rig(params(200.0 / 3.6, 0.0), H, 1);
    for b in [&mut r.track.p.body] {
        b.c_y = 0.0;
        b.c_z = 0.0;
        b.c_roll = 0.0;
    }
    r.coach.state.v[WS + 2] = 1e-3;
    r.run(1.0, H).unwrap();
    let z = r.series("ws1.z");
    let n = z.len();
    let first = tail_amplitude(&z[..n / 10], 1.0);
    let last = tail_amplitude(&z[9 * n / 10..], 1.0);
    eprintln!("undamped track: ws1.z bounce {first:.3e} m in the first 0.1 s, {last:.3e} m in the last");
    // Bounded and decaying (measured: 2.5e-6 m -> 5.5e-7 m); an unstable coupling grows.
    assert!(last < 0.5 * first, "{first} -> {last}");
}

#[test]
fn free_wheelsets_on_frictionless_contact_keep_the_total_energy() {
    // All 43 DOF free, exact wheelset rotations with spin, damping and friction removed, no creep
    // (μ = 0, f11 = f22 = 0: no sliding work), rails fixed: E = T + V_springs + V_gravity +
    // Σ (2/5) Fn δ (Hertz) stays constant up to the explicit, linearised contact coupling, whose
    // error converges with h. Tolerance: 5e-3 of the vibration's energy over 1 s at h = 1e-4 s.
    let (vib, drift) = frictionless_energy_drift(H);
    let (_, drift2) = frictionless_energy_drift(H / 2.0);
    eprintln!(
        "free wheelsets, frictionless: vibration energy {vib:.3} J, max |ΔE| over 1 s {drift:.3e} J at h, {drift2:.3e} J at h/2 ({:.2e} of it)",
        drift / vib
    );
    assert!(drift < 5e-3 * vib, "{drift} J of {vib} J");
    assert!(
        drift2 < 0.7 * drift,
        "no convergence: {drift} J at h, {drift2} J at h/2"
    );
}

/// Vibration energy and the largest energy error over 1 s of the frictionless free coach.
fn frictionless_energy_drift(h: f64) -> (f64, f64) {
    use railcosim_contact::standin::StandinContact;
    use railcosim_shared::TrackModel;
    use railcosim_track::fixed::FixedRails;
    use railcosim_vehicle::coach::dynamics::{WS, total_energy};
    let frictionless = StandinContact {
        mu: 0.0,
        f11: 0.0,
        f22: 0.0,
        ..Default::default()
    };
    let c_h = frictionless.hertz_constant();
    let speed = 200.0 / 3.6;
    let wheelset_x = Coach::new(params(speed, 0.0), h, 1).geo.wheelset_x;
    let make_track = |x0: f64| {
        let mut t = FixedRails::new(speed, 1.0 / 40.0, h);
        for (i, x) in t.wheel_x.iter_mut().enumerate().take(8) {
            *x = wheelset_x[i / 2] + x0;
        }
        t
    };
    let energy = |c: &Coach| {
        let mut w = vec![WheelState::default(); 8];
        c.wheel_states(&mut w);
        let mut rails = vec![RailState::default(); 8];
        make_track(speed * c.time()).rail_states(&mut rails);
        let contact: f64 = (0..8)
            .map(|i| {
                let r = frictionless.evaluate(i as u8, &w[i], &rails[i], speed);
                r.patches[..r.n_patches as usize]
                    .iter()
                    .map(|pa| 0.4 * pa.normal_force * (pa.normal_force / c_h).powf(2.0 / 3.0))
                    .sum::<f64>()
            })
            .sum();
        total_energy(&c.p, &c.geo, &c.state) + contact
    };
    let mut track = make_track(0.0);
    let mut contacts = common::contacts(frictionless);
    let mut rails = vec![RailState::default(); 8];
    track.rail_states(&mut rails);
    // Equilibrium energy (centred), then the disturbance: ws1 seated at 2 mm off centre, the
    // carbody displaced, wheelset 3 yawing.
    let mut centred = Coach::new(params(speed, 0.0).undamped(), h, 1);
    centred.settle(&rails, &mut contacts).unwrap();
    let e_eq = energy(&centred);
    let mut coach = Coach::new(params(speed, 2e-3).undamped(), h, 1);
    coach.settle(&rails, &mut contacts).unwrap();
    coach.state.q[0] = 4e-3;
    coach.state.q[2] = 2e-3;
    coach.state.v[WS + 12 + 4] = 0.02;
    let e0 = energy(&coach);
    let mut worst = 0.0f64;
    let mut wheels = vec![WheelState::default(); 8];
    let mut results = vec![ContactResult::default(); 8];
    let steps = (1.0 / h).round() as u64;
    for n in 0..steps {
        coach.wheel_states(&mut wheels);
        track.rail_states(&mut rails);
        for i in 0..8 {
            results[i] = contacts[i].solve(n, i as u8, &wheels[i], &rails[i], speed).unwrap();
        }
        coach.advance(n, &results).unwrap();
        track.advance(n, &results).unwrap();
        if n % 10 == 9 {
            worst = worst.max((energy(&coach) - e0).abs());
        }
    }
    // The wheelsets did move (not a trivially resting system).
    assert!(coach.state.q[WS + 1].abs() > 1e-5 || coach.state.v[WS + 1].abs() > 1e-4);
    (e0 - e_eq, worst)
}

#[test]
fn a_disturbance_beyond_the_flange_clearance_is_refused_before_the_run() {
    use railcosim_shared::ScenarioDoc;
    use railcosim_vehicle::coach::setup::CoachRun;
    let doc = ScenarioDoc::parse(
        "[vehicle]\nmodel = \"coach\"\ninitial_lateral = 0.009\n[track]\nmodel = \"rigid\"\n",
        "t.toml",
    )
    .unwrap();
    let e = CoachRun::from_doc(
        &doc,
        railcosim_track::config::TrackConfig::from_scenario(&doc).unwrap(),
        common::contacts(Default::default()),
    )
    .err()
    .expect("refused")
    .to_string();
    assert!(e.contains("wheelset(s) [1]") && e.contains("initial_lateral"), "{e}");
}

#[path = "common/eigen.rs"]
mod eigen;

/// Growth rate of ws1.y in the time domain from the peak amplitude of two windows, 1/s.
fn time_domain_growth(speed: f64, y0: f64) -> f64 {
    let (mut coach, mut track, mut contacts) = common::fixed_rig(params(speed, y0), H);
    railcosim_shared::participant::step_in_process(&mut coach, &mut track, &mut contacts, 25_000).unwrap();
    let y = coach.table.series("ws1.y").unwrap();
    // Windows [1.0, 1.5) s and [2.0, 2.5) s (after the initial transient), 1 s apart.
    let a1 = tail_amplitude(&y[10_000..15_000], 1.0);
    let a2 = tail_amplitude(&y[20_000..25_000], 1.0);
    (a2 / a1).ln() / 1.0
}

#[test]
fn hunting_growth_rates_match_the_linear_stability_analysis() {
    // On fixed rails with the stand-in: the least stable eigenvalue of the bogie hunting mode
    // (≈ 5.3–5.8 Hz) changes sign between 290 and 340 km/h (linear critical speed 313 km/h,
    // `examples/coach_eigen.rs`); the time-domain growth of a 1 µm disturbance agrees with it.
    let (lo, hi) = (290.0 / 3.6, 340.0 / 3.6);
    let (re_lo, f_lo) = eigen::least_stable(lo);
    let (re_hi, f_hi) = eigen::least_stable(hi);
    // 1 µm: the motion stays linear (creep far from saturation, no flange) over 2.5 s.
    let g_lo = time_domain_growth(lo, 1e-6);
    let g_hi = time_domain_growth(hi, 1e-6);
    eprintln!(
        "eigen: {re_lo:+.3} 1/s ({f_lo:.2} Hz) at 290 km/h, {re_hi:+.3} 1/s ({f_hi:.2} Hz) at 340 km/h; time domain: {g_lo:+.3}, {g_hi:+.3} 1/s"
    );
    assert!(re_lo < -0.5 && re_hi > 0.5, "{re_lo} {re_hi}");
    assert!((4.0..7.0).contains(&f_lo) && (4.0..7.0).contains(&f_hi));
    assert!((g_lo - re_lo).abs() < 0.1 * re_lo.abs(), "290 km/h: {g_lo} vs {re_lo}");
    assert!((g_hi - re_hi).abs() < 0.1 * re_hi.abs(), "340 km/h: {g_hi} vs {re_hi}");
}

#[test]
fn co_simulated_growth_rates_on_rigid_rails_match_the_coupled_eigenvalues() {
    // The same check through the explicit co-simulation coupling (stiff contact, partner
    // reconstruction, the rigid track as a separate model): RR eigenvalues (linear critical
    // speed 299.7 km/h) against the time-domain growth of a 1 µm disturbance.
    let growth = |speed: f64| {
        let mut r = rig(params(speed, 1e-6), H, 1);
        r.run(2.5, H).unwrap();
        let y = r.series("ws1.y");
        ((tail_amplitude(&y[20_000..25_000], 1.0)) / tail_amplitude(&y[10_000..15_000], 1.0)).ln()
    };
    for kmh in [280.0, 340.0] {
        let (re, f) = eigen::least_stable_on(kmh / 3.6, true);
        let g = growth(kmh / 3.6);
        eprintln!("RR {kmh} km/h: eigen {re:+.3} 1/s at {f:.2} Hz, co-simulation {g:+.3} 1/s");
        assert!((g - re).abs() < 0.1 * re.abs(), "{kmh} km/h: {g} vs {re}");
    }
}

#[test]
fn published_wheel_states_are_the_exact_poses() {
    use railcosim_shared::frames::{axle_rotation, v3};
    use railcosim_vehicle::coach::dynamics::WS;
    let mut c = Coach::new(params(50.0, 0.0), H, 1);
    let i = WS + 6;
    c.state.q[i] = 2e-3;
    c.state.q[i + 1] = 1e-3;
    c.state.q[i + 2] = -1e-4;
    c.state.q[i + 3] = 2e-3;
    c.state.q[i + 4] = 0.01;
    c.state.v[i + 1] = 0.05;
    c.state.v[i + 3] = 0.1;
    c.state.v[i + 4] = 0.3;
    let mut w = vec![WheelState::default(); 8];
    c.wheel_states(&mut w);
    let (l, r) = (&w[2], &w[3]);
    let o = [8.22 + 2e-3, 1e-3, 0.46 + c.datum - 1e-4];
    for k in 0..3 {
        assert!((l.origin[k] - o[k]).abs() < 1e-12 && (r.origin[k] - o[k]).abs() < 1e-12);
    }
    assert_eq!(l.angles, [0.01, 2e-3, 0.0]);
    assert_eq!(l.velocity, [50.0, 0.05, 0.0]);
    // ω_A = ψ̇ e_z + φ̇ Rz(ψ) e_x.
    let wa = [0.1 * 0.01f64.cos(), 0.1 * 0.01f64.sin(), 0.3];
    for k in 0..3 {
        assert!((l.angular_velocity[k] - wa[k]).abs() < 1e-15);
    }
    assert!((l.spin_rate - 50.0 / 0.46).abs() < 1e-12);
    assert_eq!(l.section_origin, [0.0, 0.75, -0.46]);
    assert_eq!(r.section_origin, [0.0, -0.75, -0.46]);
    // The left tape circle point in the inertial frame: o + R_A (0, 0.75, −0.46).
    let p = v3(l.origin) + axle_rotation(0.01, 2e-3) * v3(l.section_origin);
    assert!((p.z - (0.46 + c.datum - 1e-4 + 0.75 * 2e-3f64.sin() - 0.46 * 2e-3f64.cos())).abs() < 1e-12);
}
