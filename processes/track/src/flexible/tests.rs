//! The flexible track against a beam on an elastic foundation, its symmetry and its
//! convergence (Kaiser 2012 §2.2 and Figure 6).

use super::equivalent::RigidEquivalent;
use super::*;
use crate::rail_modes::{ModesParams, RailModes, SectionModel};
use faer::c64;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// The tests' section mesh: 20 mm (its section properties are those of the outline; the
/// distortion modes are a little stiff, which the tests do not depend on).
const MESH: f64 = 0.020;

fn section() -> &'static SectionModel {
    static S: OnceLock<SectionModel> = OnceLock::new();
    S.get_or_init(|| {
        ModesParams {
            mesh_size: MESH,
            ..Default::default()
        }
        .section()
        .unwrap()
    })
}

fn track(sleepers: usize, max_freq: f64) -> RingTrack {
    static MODES: OnceLock<Mutex<HashMap<(usize, u64), RailModes>>> = OnceLock::new();
    let m = section();
    let p = ModesParams {
        mesh_size: MESH,
        sleepers,
        max_freq,
        ..Default::default()
    };
    let key = (sleepers, max_freq.to_bits());
    let modes = {
        let map = MODES.get_or_init(|| Mutex::new(HashMap::new()));
        let mut g = map.lock().unwrap();
        g.entry(key)
            .or_insert_with(|| RailModes::compute(m, &p).unwrap())
            .clone()
    };
    RingTrack::new(
        m,
        &modes,
        TrackParams {
            sleepers,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Bad track data and modes of another ring are refused, naming the field.
#[test]
fn bad_track_data_is_refused() {
    let m = section();
    let p = TrackParams {
        pad_loss: -1.0,
        sleepers: 16,
        ..Default::default()
    };
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("pad_loss"), "{e}");
    let modes = RailModes::compute(
        m,
        &ModesParams {
            mesh_size: MESH,
            sleepers: 16,
            max_freq: 300.0,
            ..Default::default()
        },
    )
    .unwrap();
    let e = RingTrack::new(
        m,
        &modes,
        TrackParams {
            sleepers: 32,
            ..Default::default()
        },
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("9.6") && e.contains("19.2"), "{e}");
}

/// Static deflection under a wheelset (both rails, 100 kN each, above a sleeper) against the
/// rail as a Winkler beam (own derivation, as in [`crate::rigid`]): the rail seat is the pad in
/// series with half the sleeper's ballast (the two rails share it), k_s = (1/k_p + 2/k_b)⁻¹,
/// smeared over the spacing, k_f = k_s / a, β = (k_f / 4EI)^{1/4}, w = P β / (2 k_f) (Hetényi).
/// Within 10 %: the discrete support, the rail's shear and the foot's flexibility are what
/// the beam leaves out.
#[test]
fn static_deflection_matches_beam_on_elastic_foundation() {
    let t = track(32, 3000.0);
    let p = t.params;
    let m = section();
    let ks = 1.0 / (1.0 / p.pad_kz + 2.0 / p.ballast_k);
    let kf = ks / p.spacing;
    let beta = (kf / (4.0 * m.material.e * m.props.iy)).powf(0.25);
    let load = 100e3;
    let w_beam = load * beta / (2.0 * kf);
    for at in [At::AboveSleeper, At::BetweenSleepers] {
        let s = t.statics(load, at);
        let e = s.deflection / w_beam - 1.0;
        assert!(
            e.abs() < 0.10,
            "{at:?}: {:.4} mm vs beam {:.4} mm ({e:+.3})",
            s.deflection * 1e3,
            w_beam * 1e3
        );
        assert!(s.sleeper_deflection > 0.0 && s.sleeper_deflection < s.deflection);
    }
}

/// A wheelset's vertical load is symmetric about the track centre plane: both rails deflect
/// alike and roll in opposite senses (each towards or away from the centre alike).
#[test]
fn symmetric_loads_give_symmetric_responses() {
    let t = track(16, 3000.0);
    let s = t.statics(100e3, At::BetweenSleepers);
    // The mesh is mirror-symmetric, so the two rails are mirror images to round-off.
    let [l, r] = s.left_right;
    assert!((l - r).abs() < 1e-9 * l.abs(), "{l} vs {r}");
    let [rl, rr] = s.roll_left_right;
    assert!((rl + rr).abs() < 1e-7 * rl.abs(), "{rl} vs {rr}");
    // The cant makes the vertical load roll the rails (the load passes beside the foot's
    // centre): a small but non-zero roll.
    assert!(rl.abs() > 1e-6 && rl.abs() < 1e-2, "{rl}");
}

fn mags(t: &RingTrack, loading: Loading, at: At, f: &[f64]) -> Vec<f64> {
    f.iter().map(|&fr| t.receptance(loading, at, fr).norm()).collect()
}

fn rms_log_diff(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    (a.iter().zip(b).map(|(x, y)| (x / y).ln().powi(2)).sum::<f64>() / n).sqrt()
}

/// Kaiser 2012 (Figure 6): the vertical receptance of 32 sleepers is close to that of 64 and 128;
/// the lateral one converges more slowly with the ring length. Measured here: up to the
/// rail-on-pad resonance (≈ 330 Hz) 32 sleepers agree with 64 and 128 within 1 %; above it waves
/// run round the ring with little decay (pad loss factor 0.2) and the rings' receptances ripple
/// apart by up to a factor 2 (docs/flexible-track.md) — unlike the paper's figure. The lateral
/// receptance ripples from 150 Hz on.
#[test]
fn vertical_frf_of_32_sleepers_is_close_to_64_and_128() {
    let f: Vec<f64> = (0..40).map(|i| 50.0 * 1.05f64.powi(i)).filter(|&x| x < 300.0).collect();
    let t32 = track(32, 3000.0);
    let t64 = track(64, 3000.0);
    let t128 = track(128, 3000.0);
    let t16 = track(16, 3000.0);
    for at in [At::AboveSleeper, At::BetweenSleepers] {
        let v32 = mags(&t32, Loading::Vertical, at, &f);
        let v64 = mags(&t64, Loading::Vertical, at, &f);
        let v128 = mags(&t128, Loading::Vertical, at, &f);
        let d64 = rms_log_diff(&v32, &v64);
        let d128 = rms_log_diff(&v32, &v128);
        assert!(d64 < 0.01 && d128 < 0.01, "{at:?}: 32 vs 64 {d64:.4}, vs 128 {d128:.4}");
        let v16 = mags(&t16, Loading::Vertical, at, &f);
        let l16 = mags(&t16, Loading::Lateral, at, &f);
        let l128 = mags(&t128, Loading::Lateral, at, &f);
        let dv = rms_log_diff(&v16, &v128);
        let dl = rms_log_diff(&l16, &l128);
        assert!(
            dl > dv,
            "{at:?}: lateral 16 vs 128 {dl:.3} should exceed vertical {dv:.3}"
        );
    }
}

/// Convergence in the modes and wavenumbers: keeping modes (and with them wavenumbers) to 4 kHz
/// instead of 3 kHz changes the receptances below 1.5 kHz by less than 5 % (rms of the log
/// ratio; single points at the anti-resonances move by up to 10 %).
#[test]
fn frf_converges_in_modes_and_wavenumbers() {
    let f: Vec<f64> = (0..30)
        .map(|i| 50.0 * 1.12f64.powi(i))
        .filter(|&x| x < 1500.0)
        .collect();
    let a = track(16, 3000.0);
    let b = track(16, 4000.0);
    for loading in [Loading::Vertical, Loading::Lateral] {
        for at in [At::AboveSleeper, At::BetweenSleepers] {
            let (x, y) = (mags(&a, loading, at, &f), mags(&b, loading, at, &f));
            let d = rms_log_diff(&x, &y);
            assert!(d < 0.05, "{loading:?} {at:?}: {d:.4}");
        }
    }
}

/// A free ring without damping keeps its energy: the trapezoidal rule conserves the quadratic
/// energy of an undamped linear system (to round-off) over 2000 steps after kicking a sleeper
/// mode and a rail wave.
#[test]
fn free_ring_without_damping_conserves_energy() {
    let t = track(16, 3000.0);
    let mut tt = TimeTrack::new(&t, 1e-4, false).unwrap();
    tt.kick_sleeper(3, 2, 0.01);
    tt.kick_sleeper(0, 1, 0.02);
    let e0 = tt.energy();
    assert!(e0 > 0.0);
    for _ in 0..2000 {
        tt.step(&[]);
    }
    let e1 = tt.energy();
    assert!((e1 / e0 - 1.0).abs() < 1e-9, "{e0} → {e1}");
    // With damping the same start loses energy.
    let mut td = TimeTrack::new(&t, 1e-4, true).unwrap();
    td.kick_sleeper(3, 2, 0.01);
    let d0 = td.energy();
    for _ in 0..200 {
        td.step(&[]);
    }
    assert!(td.energy() < 0.5 * d0);
}

/// A wheelset's load held at one place settles at the static deflection of the frequency-domain
/// solver (ω = 0): the integrator and the statics share only the block matrices.
#[test]
fn held_load_settles_at_the_static_deflection() {
    let t = track(16, 3000.0);
    let load = 100e3;
    let x = 0.5 * t.params.spacing;
    let s = t.statics(load, At::BetweenSleepers);
    let mut tt = TimeTrack::new(&t, 1e-4, true).unwrap();
    let loads = [
        WheelLoad {
            rail: 0,
            x,
            force: [0.0, -load],
        },
        WheelLoad {
            rail: 1,
            x,
            force: [0.0, -load],
        },
    ];
    for _ in 0..3000 {
        tt.step(&loads);
    }
    let (u, v) = tt.head(0, x);
    let (roll, _) = tt.roll(0, x);
    assert!(
        (roll / s.rail_roll - 1.0).abs() < 0.01,
        "roll {roll} vs {}",
        s.rail_roll
    );
    let e = -u[1] / s.deflection - 1.0;
    assert!(e.abs() < 0.01, "{} vs {} mm", -u[1] * 1e3, s.deflection * 1e3);
    assert!(v[1].abs() < 1e-3, "still moving: {} m/s", v[1]);
}

/// A wheelset's load moving at v = 30 m/s: under the wheel the rail deflects on average like the
/// static load (the mean of above and between sleepers, within 2 %: 30 m/s is far below the
/// track's critical speed) and oscillates at the sleeper-passing frequency v / a = 50 Hz, the
/// parametric excitation of the discrete support.
#[test]
fn moving_load_passes_the_sleepers_at_v_over_a() {
    let t = track(16, 3000.0);
    let load = 100e3;
    let v = 30.0;
    let h = 1e-4;
    let mut tt = TimeTrack::new(&t, h, true).unwrap();
    let mut w = vec![];
    for n in 0..4000 {
        let x = v * (n + 1) as f64 * h;
        let loads = [
            WheelLoad {
                rail: 0,
                x,
                force: [0.0, -load],
            },
            WheelLoad {
                rail: 1,
                x,
                force: [0.0, -load],
            },
        ];
        tt.step(&loads);
        if n >= 1000 {
            w.push(-tt.head(0, x).0[1]);
        }
    }
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    let s = 0.5 * (t.statics(load, At::AboveSleeper).deflection + t.statics(load, At::BetweenSleepers).deflection);
    assert!((mean / s - 1.0).abs() < 0.02, "{mean} vs {s}");
    // Dominant frequency of the fluctuation (DFT over 10..200 Hz in 1 Hz steps).
    let dt = h;
    let (mut best, mut fbest) = (0.0, 0.0);
    for fi in 10..200 {
        let f = fi as f64;
        let (mut re, mut im) = (0.0, 0.0);
        for (k, x) in w.iter().enumerate() {
            let ph = 2.0 * std::f64::consts::PI * f * k as f64 * dt;
            re += (x - mean) * ph.cos();
            im += (x - mean) * ph.sin();
        }
        let a = re.hypot(im);
        if a > best {
            best = a;
            fbest = f;
        }
    }
    let f_pass = v / t.params.spacing;
    assert!((fbest - f_pass).abs() <= 2.0, "dominant {fbest} Hz vs {f_pass} Hz");
}

/// The rigid-rails body (RR) is the flexible track's rigid equivalent: recomputed on a
/// 32-sleeper ring with the tests' 20 mm mesh, the figures pinned in `crate::rigid` (128
/// sleepers, 10 mm) agree within 1.5 % (the statics and the first resonances converge in the
/// ring length within 1 % below 300 Hz, `vertical_frf_of_32_sleepers_is_close_to_64_and_128`).
/// Independently: the vertical stiffness lies within 10 % of the Winkler beam's, and the roll
/// stiffness per rail (rails loaded in opposite senses: the sleeper rolls instead of bouncing)
/// lies between that of a sleeper held in roll and the vertical one — the ballast under the
/// 2.5 m sleeper resists roll with k_b L² / 12 against the rails' 2 b² (k_b / 2 per rail,
/// 0.93 of the bounce at b = 0.75 m).
#[test]
fn rigid_equivalent_of_the_ring_is_the_pinned_body() {
    let t = track(32, 3000.0);
    let e = RigidEquivalent::of(&t);
    let pinned = crate::rigid::FLEXIBLE_DEFAULT;
    for (name, a, b) in [
        ("vertical", e.vertical, pinned.vertical),
        ("lateral", e.lateral, pinned.lateral),
        ("roll", e.roll, pinned.roll),
    ] {
        for (what, x, y) in [
            ("stiffness", a.stiffness, b.stiffness),
            ("resonance", a.resonance_hz, b.resonance_hz),
            ("loss factor", a.loss_factor, b.loss_factor),
            ("mass", a.mass, b.mass),
            ("damping", a.damping, b.damping),
        ] {
            assert!((x / y - 1.0).abs() < 0.015, "{name} {what}: {x} vs pinned {y}");
        }
    }
    let d = crate::rigid::TrackData::default();
    let w = d.winkler(d.pad_kz, d.rail_iy);
    assert!((e.vertical.stiffness / w.stiffness - 1.0).abs() < 0.10);
    let p = t.params;
    let ratio = p.sleeper_size[0].powi(2) / 12.0 / (2.0 * p.rail_half_spacing.powi(2));
    assert!(ratio < 1.0 && e.roll.stiffness < e.vertical.stiffness);
    assert!(e.roll.stiffness > 0.8 * e.vertical.stiffness);
}

/// The one-product step (`TimeTrack::begin_step`, integrate.rs "One product per step") is the
/// two-product step of the equations (`begin_step_reference`) to round-off: two rings integrated
/// side by side for 400 steps under both rails' wheel loads moving at 55.6 m/s (vertical,
/// lateral and a moment, with a start correction every step as the model makes them), with and
/// without damping. A wrong D, γ or β would part them at the first step by O(1).
#[test]
fn one_product_step_is_the_two_product_step() {
    let t = track(16, 3000.0);
    for damped in [true, false] {
        let mut fast = TimeTrack::new(&t, 1e-4, damped).unwrap();
        let mut reference = TimeTrack::new(&t, 1e-4, damped).unwrap();
        for tt in [&mut fast, &mut reference] {
            tt.kick_sleeper(2, 2, 0.01);
        }
        let (mut tab, mut hs) = (vec![], vec![]);
        let (mut worst, mut largest) = (0.0f64, 0.0f64);
        for n in 0..400 {
            let x = 0.13 + 55.6 * n as f64 * 1e-4;
            let s = (n as f64 * 0.05).sin();
            let loads = [
                HeadLoad {
                    rail: 0,
                    x,
                    load: [1e3, 2e4 * s, -80e3, 500.0, 0.0, 0.0],
                },
                HeadLoad {
                    rail: 1,
                    x: x + 0.3,
                    load: [0.0, -1e4, -75e3 + 5e3 * s, -300.0, 20.0, 0.0],
                },
            ];
            for tt in [&mut fast, &mut reference] {
                tt.head_shapes(x, &mut tab, &mut hs);
                tt.correct_start(0, &hs, &[0.0, 100.0 * s, -200.0, 1.0, 0.0, 0.0]);
            }
            fast.begin_step();
            reference.begin_step_reference();
            fast.end_step(&loads);
            reference.end_step_reference(&loads);
            for (rail, xr) in [(0, x), (1, x + 0.3), (0, x + 2.1)] {
                let (pf, vf) = fast.pose(rail, xr);
                let (pr, vr) = reference.pose(rail, xr);
                for k in 0..6 {
                    worst = worst
                        .max((pf[k] - pr[k]).abs() / 1e-3)
                        .max((vf[k] - vr[k]).abs() / 1e-1);
                    largest = largest.max(pr[k].abs() / 1e-3);
                }
            }
        }
        let (ef, er) = (fast.energy(), reference.energy());
        assert!(largest > 0.1, "the loads did not move the rails: {largest} mm");
        assert!(worst < 1e-9, "damped {damped}: the steps part by {worst} (mm, 0.1 m/s)");
        assert!((ef / er - 1.0).abs() < 1e-9, "damped {damped}: energy {ef} vs {er}");
    }
}

/// The batched, fused sweeps ([`HeadSet`]: start corrections, free part and free poses; the
/// step's loads, its end and the poses) are the wheel-by-wheel functions to the bit: two rings integrated side by side for 200
/// steps under nine moving wheels (six on the left rail: two groups; three on the right: a
/// group with an unused lane), some wheels' start corrections zero.
#[test]
fn batched_passes_are_the_single_ones() {
    let t = track(16, 3000.0);
    let mut single = TimeTrack::new(&t, 1e-4, true).unwrap();
    let mut batched = TimeTrack::new(&t, 1e-4, true).unwrap();
    for tt in [&mut single, &mut batched] {
        tt.kick_sleeper(2, 2, 0.01);
    }
    let rails = [0, 1, 0, 1, 0, 0, 0, 0, 1];
    let nw = rails.len();
    let x_at = |i: usize, n: usize| 0.37 * i as f64 + 55.6 * n as f64 * 1e-4;
    let mut set = batched.head_set(&rails);
    assert_eq!(set.len(), nw);
    let mut tab = vec![];
    let mut hs: Vec<Vec<c64>> = vec![vec![]; nw];
    for i in 0..nw {
        single.head_shapes(x_at(i, 0), &mut tab, &mut hs[i]);
        batched.place(&mut set, i, x_at(i, 0));
    }
    let mut moved = 0.0f64;
    for n in 0..200 {
        let s = (n as f64 * 0.07).sin();
        let delta: Vec<[f64; 6]> = (0..nw)
            .map(|i| {
                if (i + n) % 3 == 0 {
                    [0.0; 6]
                } else {
                    [10.0 * s, 100.0 * s, -200.0 + i as f64, 1.0, -0.5 * s, 0.2]
                }
            })
            .collect();
        for (i, d) in delta.iter().enumerate() {
            if d.iter().any(|v| *v != 0.0) {
                single.correct_start(rails[i], &hs[i], d);
            }
        }
        single.begin_step();
        for i in 0..nw {
            single.head_shapes(x_at(i, n + 1), &mut tab, &mut hs[i]);
        }
        let x_next: Vec<f64> = (0..nw).map(|i| x_at(i, n + 1)).collect();
        let mut frees = vec![([0.0; 6], [0.0; 6]); nw];
        batched.begin_step_set(&mut set, &delta, &x_next, &mut frees);
        for i in 0..nw {
            assert_eq!(
                single.free_pose(rails[i], &hs[i]),
                frees[i],
                "step {n}, wheel {i}: free pose"
            );
        }
        let loads: Vec<[f64; 6]> = (0..nw)
            .map(|i| [1e3 * s, 2e4 * s + i as f64, -80e3, 500.0, 20.0 * s, -30.0])
            .collect();
        let at: Vec<(usize, &[c64], [f64; 6])> = (0..nw).map(|i| (rails[i], hs[i].as_slice(), loads[i])).collect();
        single.end_step_at(&at);
        let mut poses = vec![[0.0; 6]; nw];
        batched.end_step_set(&set, &loads, &mut poses);
        for i in 0..nw {
            let p = single.pose_at(rails[i], &hs[i]);
            assert_eq!(p, poses[i], "step {n}, wheel {i}: pose");
            moved = moved.max(p[2].abs());
        }
    }
    assert!(moved > 1e-4, "the loads did not move the rails: {moved} m");
    assert_eq!(single.energy(), batched.energy());
}

/// The packed real S⁻¹ (module docs of [`super::integrate`], "S⁻¹ real and half") is the
/// complex LU's S⁻¹ to round-off, and S times it is the identity, in every block of a 16- and
/// a 128-sleeper ring (the latter with the bench's block sizes, up to 32 unknowns).
#[test]
fn packed_inverse_is_the_lu_inverse() {
    for (sleepers, max_freq) in [(16, 3000.0), (128, 1000.0)] {
        let t = track(sleepers, max_freq);
        for damped in [true, false] {
            let tt = TimeTrack::new(&t, 1e-4, damped).unwrap();
            let (vs_lu, identity) = tt.packed_inverse_error();
            println!("{sleepers} sleepers, damped {damped}: vs LU {vs_lu:e}, S S⁻¹ − I {identity:e}");
            assert!(
                vs_lu < 1e-12,
                "{sleepers} sleepers: packed S⁻¹ off the LU's by {vs_lu:e}"
            );
            assert!(identity < 1e-10, "{sleepers} sleepers: S S⁻¹ − I = {identity:e}");
        }
    }
}
