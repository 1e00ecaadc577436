//! One contract for every track model (the conformance-test pattern: each property written
//! once, generic over a [`Fixture`] that builds the model through the scenario reader as the
//! track process does, instantiated for every registered model by one line of
//! [`conformance!`]).
//!
//! The contract of [`TrackModel`] (see `railcosim_shared::participant`), for the coach's eight
//! wheels at v0 = 200 km/h, h = 1e-4 s:
//! - rail states are finite, carry the track's cant, and the section under each wheel moves
//!   along the track with the vehicle: `track_x` = x_ws + v0 t_n;
//! - loaded by the static wheel loads from the first step (the tare), the rails start where
//!   they are: the nominal position is the statically loaded one; as the wheels move on, a
//!   discretely supported track lets them wander by what its support's variation along the track
//!   gives ([`Fixture::static_wander`]; 0 for the rigid bodies that move with the wheels);
//! - an extra downward push on one wheel (an upward force on the wheel) moves its rail down or
//!   not at all, never up, and the rails under the other wheelsets at most by
//!   [`Fixture::NEIGHBOUR`] of it (a continuous rail carries it on);
//! - the left rail pushed at (Fy, Fz) and the right rail at (−Fy, Fz) respond as mirror images;
//! - the track is linear: twice the extra force, twice the response (to 1e-4 of the response:
//!   a rolled rigid track moves its rail heads laterally by b (1 − cos φ));
//! - it does not gain energy: after the push is taken away, the motion decays;
//! - its static position is that of the settle phase's last loads: a run that starts disturbed
//!   (pushed at step 0) returns there once the push is gone;
//!
//! The response to a push is the history with the push minus the history without it (for the
//! rigid bodies the latter is zero).
//! - the same inputs to a fresh model give the same states, bit for bit.

use railcosim_shared::{ContactResult, RailState, RunConfig, ScenarioDoc, TrackModel};
use railcosim_track::config::{MODELS, TrackConfig};

const SPEED: f64 = 200.0 / 3.6;
const LOAD: f64 = 56.0e3;

trait Fixture {
    const MODEL: &'static str;
    /// More keys of the `[track]` section.
    const KEYS: &'static str = "";
    /// How far the rails under the other wheelsets may follow a push, as a fraction of the
    /// pushed rail's largest motion.
    const NEIGHBOUR: f64 = 0.0;
    fn build() -> Box<dyn TrackModel> {
        let text = format!(
            "[run]\nstep = 1.0e-4\n\n[track]\nmodel = \"{}\"\n{}",
            Self::MODEL,
            Self::KEYS
        );
        let doc = ScenarioDoc::parse(&text, "conformance.toml").expect("scenario parses");
        let run = RunConfig::from_doc(&doc).expect("run config");
        TrackConfig::from_doc(&doc)
            .expect("track config")
            .build_for(&run, SPEED, &coach_wheelset_x())
            .expect("track builds")
    }
    /// Largest motion of the rails under the static loads alone as the wheels move on (m).
    fn static_wander() -> f64 {
        1e-12
    }
}

struct Fixed;
impl Fixture for Fixed {
    const MODEL: &'static str = "fixed";
}

struct Rigid;
impl Fixture for Rigid {
    const MODEL: &'static str = "rigid";
}

/// The flexible ring, coarse to keep the suite quick: 64 sleepers (the shortest ring that
/// holds the coach), modes to 1 kHz, a 20 mm section mesh.
struct Flexible;
impl Fixture for Flexible {
    const MODEL: &'static str = "flexible";
    const KEYS: &'static str = "sleepers = 64\nmax_freq = 1000.0\nmesh_size = 0.02\n";
    /// The nearest other wheelset is 2.56 m away: on a beam on an elastic foundation
    /// (β = 1.27 /m, [`railcosim_track::rigid`]) a static load lifts the rail there by
    /// e^{−βx} |cos βx + sin βx| = 4 % of its deflection under the load; twice that for the
    /// dynamics.
    const NEIGHBOUR: f64 = 0.1;
    /// Two effects move the rails under loads that only travel: the support varies along the
    /// bay (the rail deflects by |w(between) − w(above)| more between sleepers than above one,
    /// the ring's statics), and the tare is the static deflection while the steady deflection
    /// under a moving load differs from it by ≈ (v0 / c)² w — for a beam on an elastic
    /// foundation c = (4 k_f EI / m'²)^{1/4} (k_f: rail seat over the spacing, m': rail and
    /// sleepers per metre; 365 m/s here, (v0/c)² = 2.3 %). Twice both for the dynamics (the
    /// sleeper-passing frequency v0 / a = 93 Hz lies near the first resonance, 82 Hz).
    fn static_wander() -> f64 {
        use railcosim_track::flexible::At;
        let TrackConfig::Flexible(cfg) = config::<Self>() else {
            panic!("not the flexible track")
        };
        let ring = cfg.ring().expect("ring");
        let (a, b) = (
            ring.statics(LOAD, At::AboveSleeper),
            ring.statics(LOAD, At::BetweenSleepers),
        );
        let p = ring.params;
        let kf = 1.0 / (1.0 / p.pad_kz + 2.0 / p.ballast_k) / p.spacing;
        // EN 13674-1, 60E1: I_y = 3038.3 cm⁴, 60.21 kg/m; steel E = 210 GPa.
        let ei = 210e9 * 3038.3e-8;
        let m = 60.21 + 0.5 * p.sleeper_mass / p.spacing;
        let c = (4.0 * kf * ei / (m * m)).powf(0.25);
        2.0 * ((a.deflection - b.deflection).abs() + (SPEED / c).powi(2) * a.deflection)
    }
}

fn config<F: Fixture>() -> TrackConfig {
    let text = format!("[track]\nmodel = \"{}\"\n{}", F::MODEL, F::KEYS);
    let doc = ScenarioDoc::parse(&text, "conformance.toml").expect("scenario parses");
    TrackConfig::from_doc(&doc).expect("track config")
}

const H: f64 = 1.0e-4;

/// The contact results of step n: every wheel carries its static load at its rail's top,
/// plus `extra` = (wheel, Fy, Fz) on one wheel (forces on the wheel, inertial, N).
fn contacts(rails: &[RailState], extra: Option<(usize, f64, f64)>) -> Vec<ContactResult> {
    (0..8)
        .map(|i| {
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            let r = &rails[i];
            let mut force = [0.0, 0.0, LOAD];
            if let Some((w, fy, fz)) = extra
                && w == i
            {
                force[1] += fy;
                force[2] += fz;
            }
            let mut patches = [railcosim_shared::Patch::default(); railcosim_shared::MAX_PATCHES];
            patches[0].normal = [0.0, 0.0, 1.0];
            patches[0].normal_force = force[2];
            ContactResult {
                contact: i as u32,
                n_patches: 1,
                patches,
                // A linearisation of zero: the forces are held whatever the rails do, so that
                // the track is seen alone (without it the track couples to a Hertzian contact
                // whose wheel it reconstructs from the change of the normal force).
                has_linearisation: 1,
                force,
                // At the rail's top where the rail state puts it (a contact's reference point
                // moves with the rail it is on): the loads carry no load-times-displacement
                // moment of their own.
                reference_point: [
                    r.track_x + r.displacement[0],
                    side * 0.75 + r.displacement[1],
                    r.displacement[2],
                ],
                ..Default::default()
            }
        })
        .collect()
}

/// Runs `steps` steps with the extra force during steps [on, off) (on >= 1: step 0 is the
/// tare, whose loads are the static ones); returns the rail states before every step.
fn history<F: Fixture>(steps: u64, extra: Option<(usize, f64, f64)>, on: u64, off: u64) -> Vec<Vec<RailState>> {
    let mut m = F::build();
    let mut rails = vec![RailState::default(); 8];
    let mut out = Vec::new();
    for n in 0..steps {
        m.rail_states(&mut rails);
        out.push(rails.clone());
        let e = if (on..off).contains(&n) { extra } else { None };
        let c = contacts(&rails, e);
        m.record(n, &c);
        m.advance(n, &c).unwrap_or_else(|e| panic!("{}: {e}", F::MODEL));
    }
    out
}

fn finite_and_moving_along<F: Fixture>() {
    let h = history::<F>(200, None, 0, 0);
    for (n, rails) in h.iter().enumerate() {
        for (i, r) in rails.iter().enumerate() {
            let numbers = r
                .displacement
                .iter()
                .chain(&r.rotation)
                .chain(&r.velocity)
                .chain(&r.angular_velocity);
            assert!(
                numbers.clone().all(|x| x.is_finite()),
                "{}: step {n} wheel {i}: {r:?}",
                F::MODEL
            );
            let x = coach_wheelset_x()[i / 2] + SPEED * n as f64 * H;
            assert!(
                (r.track_x - x).abs() < 1e-9,
                "{}: track_x {} at step {n}, wheel {i}",
                F::MODEL,
                r.track_x
            );
            assert_eq!(r.cant, 1.0 / 40.0, "{}", F::MODEL);
        }
    }
}

fn the_static_load_keeps_the_rails_in_place<F: Fixture>() {
    let h = history::<F>(500, None, 0, 0);
    let bound = F::static_wander();
    for (n, rails) in h.iter().enumerate() {
        for r in rails {
            let d = r.displacement[1].abs().max(r.displacement[2].abs());
            let limit = if n == 0 { 1e-12 } else { bound };
            assert!(
                d <= limit,
                "{}: moved {d} m at step {n} under the static load alone (limit {limit} m)",
                F::MODEL
            );
        }
    }
}

/// The response to a push: the history with it minus the history under the static loads.
fn response<F: Fixture>(steps: u64, extra: (usize, f64, f64), on: u64, off: u64) -> Vec<Vec<RailState>> {
    let base = history::<F>(steps, None, 0, 0);
    let mut h = history::<F>(steps, Some(extra), on, off);
    for (a, b) in h.iter_mut().zip(&base) {
        for (r, r0) in a.iter_mut().zip(b) {
            for k in 0..3 {
                r.displacement[k] -= r0.displacement[k];
                r.rotation[k] -= r0.rotation[k];
                r.velocity[k] -= r0.velocity[k];
                r.angular_velocity[k] -= r0.angular_velocity[k];
            }
        }
    }
    h
}

/// Largest |z| and the last z of rail `i` over the history.
fn peak(h: &[Vec<RailState>], i: usize, k: usize) -> (f64, f64) {
    let max = h.iter().fold(0.0f64, |m, r| m.max(r[i].displacement[k].abs()));
    (max, h.last().map_or(0.0, |r| r[i].displacement[k]))
}

fn a_push_moves_its_rail_down_and_no_other<F: Fixture>() {
    let h = response::<F>(400, (0, 0.0, 20e3), 1, 400);
    let (pushed, _) = peak(&h, 0, 2);
    for rails in &h {
        assert!(
            rails[0].displacement[2] <= 1e-12,
            "{}: rail pushed down moved up",
            F::MODEL
        );
        for r in &rails[2..] {
            assert!(
                r.displacement[2].abs() <= F::NEIGHBOUR * pushed + 1e-12,
                "{}: another wheelset's rail moved {} m (the pushed one {pushed} m)",
                F::MODEL,
                r.displacement[2]
            );
        }
    }
}

fn left_and_right_mirror<F: Fixture>() {
    let l = history::<F>(300, Some((0, 8e3, 20e3)), 1, 150);
    let r = history::<F>(300, Some((1, -8e3, 20e3)), 1, 150);
    let scale = peak(&l, 0, 2).0.max(peak(&l, 0, 1).0).max(1e-12);
    // The head's roll: z / b for a rigid body; the flexible rail's head rolls on its own.
    let roll = l.iter().fold(0.0f64, |m, r| m.max(r[0].rotation[0].abs()));
    let roll_scale = (scale / 0.75).max(10.0 * roll);
    for (a, b) in l.iter().zip(&r) {
        for (i, j) in [(0usize, 1usize), (1, 0)] {
            let (p, q) = (&a[i], &b[j]);
            let pairs = [
                (p.displacement[1], -q.displacement[1]),
                (p.displacement[2], q.displacement[2]),
                (p.rotation[0], -q.rotation[0]),
            ];
            for (k, (x, y)) in pairs.iter().enumerate() {
                let tol = if k == 2 {
                    1e-9 * roll_scale + 1e-15
                } else {
                    1e-9 * scale + 1e-15
                };
                assert!(
                    (x - y).abs() <= tol,
                    "{}: rail {i} vs mirrored {j}, item {k}: {x} vs {y}",
                    F::MODEL
                );
            }
        }
    }
}

fn linear<F: Fixture>() {
    let once = response::<F>(300, (2, 5e3, 10e3), 1, 150);
    let twice = response::<F>(300, (2, 10e3, 20e3), 1, 150);
    let scale = peak(&twice, 2, 2).0.max(peak(&twice, 2, 1).0).max(1e-15);
    for (a, b) in once.iter().zip(&twice) {
        for k in 0..3 {
            let (x, y) = (a[2].displacement[k], b[2].displacement[k]);
            assert!(
                (2.0 * x - y).abs() <= 1e-4 * scale + 1e-15,
                "{}: {x} twice is not {y}",
                F::MODEL
            );
        }
    }
}

fn gains_no_energy<F: Fixture>() {
    // A push of 5 ms, then 0.3 s free: the last 30 ms move less than the first after release.
    let h = response::<F>(3050, (0, 5e3, 20e3), 1, 50);
    let window = |a: usize, b: usize| {
        h[a..b].iter().fold(0.0f64, |m, r| {
            m.max(r[0].displacement[2].abs()).max(r[0].displacement[1].abs())
        })
    };
    let early = window(50, 350);
    let late = window(2750, 3050);
    assert!(
        late <= early,
        "{}: free motion grew from {early} m to {late} m",
        F::MODEL
    );
    if early > 0.0 {
        assert!(
            late < 0.5 * early,
            "{}: free motion barely decays: {early} m → {late} m",
            F::MODEL
        );
    }
}

fn a_disturbed_start_returns_to_the_settled_position<F: Fixture>() {
    // The settle phase ends at the static loads (an earlier exchange at other loads does not
    // count); the run starts disturbed: wheel 0 pushed by (5, 20) kN for the first 5 ms, step 0
    // included. Once that has died out the rails are where the static loads alone keep them:
    // over the last 30 ms of 0.3 s the mean displacement differs from the undisturbed run's by
    // less than a tenth of the push's largest effect. A track that took the disturbed step 0 as
    // its static position would sit displaced by the push's static deflection.
    let (steps, off) = (3050usize, 50u64);
    let base = history::<F>(steps as u64, None, 0, 0);
    let mut m = F::build();
    let mut rails = vec![RailState::default(); 8];
    m.rail_states(&mut rails);
    m.settle(&contacts(&rails, Some((0, -3e3, 10e3))))
        .expect("settle exchange");
    m.settle(&contacts(&rails, None)).expect("settle exchange");
    let mut h = Vec::new();
    for n in 0..steps as u64 {
        m.rail_states(&mut rails);
        h.push(rails.clone());
        let c = contacts(&rails, if n < off { Some((0, 5e3, 20e3)) } else { None });
        m.record(n, &c);
        m.advance(n, &c).unwrap_or_else(|e| panic!("{}: {e}", F::MODEL));
    }
    let effect = |k: usize| {
        h.iter().zip(&base).fold(0.0f64, |a, (r, b)| {
            a.max((r[0].displacement[k] - b[0].displacement[k]).abs())
        })
    };
    let window = steps - 300..steps;
    for k in [1, 2] {
        let mean = |x: &[Vec<RailState>]| x[window.clone()].iter().map(|r| r[0].displacement[k]).sum::<f64>() / 300.0;
        let (offset, largest) = ((mean(&h) - mean(&base)).abs(), effect(k));
        assert!(
            offset <= 0.1 * largest + 1e-12,
            "{}: displacement {k} sits {offset} m from the settled position after the start's push (largest effect {largest} m)",
            F::MODEL
        );
    }
}

fn deterministic<F: Fixture>() {
    let a = history::<F>(200, Some((3, -4e3, 15e3)), 20, 120);
    let b = history::<F>(200, Some((3, -4e3, 15e3)), 20, 120);
    assert!(a == b, "{}: two fresh models differ", F::MODEL);
}

macro_rules! conformance {
    ($name:ident, $fixture:ty) => {
        mod $name {
            #[test]
            fn finite_and_moving_along() {
                super::finite_and_moving_along::<$fixture>();
            }
            #[test]
            fn the_static_load_keeps_the_rails_in_place() {
                super::the_static_load_keeps_the_rails_in_place::<$fixture>();
            }
            #[test]
            fn a_push_moves_its_rail_down_and_no_other() {
                super::a_push_moves_its_rail_down_and_no_other::<$fixture>();
            }
            #[test]
            fn left_and_right_mirror() {
                super::left_and_right_mirror::<$fixture>();
            }
            #[test]
            fn linear() {
                super::linear::<$fixture>();
            }
            #[test]
            fn gains_no_energy() {
                super::gains_no_energy::<$fixture>();
            }
            #[test]
            fn a_disturbed_start_returns_to_the_settled_position() {
                super::a_disturbed_start_returns_to_the_settled_position::<$fixture>();
            }
            #[test]
            fn deterministic() {
                super::deterministic::<$fixture>();
            }
        }
    };
}

conformance!(fixed, super::Fixed);
conformance!(rigid, super::Rigid);
conformance!(flexible, super::Flexible);

/// Every track model the process can build has its line above.
#[test]
fn every_registered_model_is_held_to_the_contract() {
    let covered = [Fixed::MODEL, Rigid::MODEL, Flexible::MODEL];
    for m in MODELS {
        let doc = ScenarioDoc::parse(&format!("[track]\nmodel = \"{m}\"\n"), "t.toml").unwrap();
        if TrackConfig::from_doc(&doc).is_ok() {
            assert!(covered.contains(m), "track model {m} has no conformance line");
        }
    }
}

/// The coach's wheelset offsets, from the layout the track process reads.
fn coach_wheelset_x() -> Vec<f64> {
    let doc = railcosim_shared::ScenarioDoc::parse("[vehicle]\nmodel = \"coach\"\n", "coach.toml").expect("toml");
    railcosim_shared::VehicleLayout::from_doc(&doc)
        .expect("layout")
        .wheelset_x
}
