//! One contract for every vehicle model (the conformance-test pattern: each property written
//! once, generic over a [`Fixture`] that builds the model through the scenario reader as the
//! vehicle process does, instantiated for every registered model by one line of
//! [`conformance!`]).
//!
//! The contract of [`VehicleModel`] (see `railcosim_shared::participant`):
//! - as many wheels as the configuration says (two per wheelset), a positive speed, finite
//!   wheel states; contact id 2 (ws − 1) + side: even ids are left wheels (profile origin at
//!   +y in frame A), odd ids right, no wheelset ahead of the one before it; a rolling wheel
//!   spins at v0 / r0;
//! - the model is symmetric about the track's x–z plane: started at −y0 instead of +y0 and
//!   given the mirrored contact forces, every left wheel moves as the mirror image of the right
//!   wheel of the other run;
//! - a contact result acts on its own wheel: a longitudinal force on a left wheel yaws its
//!   wheelset clockwise (seen from above), on a right wheel counter-clockwise, and moves that
//!   wheelset more than any other;
//! - the same inputs to a fresh model give the same states, bit for bit.
//!
//! Forces in the tests: each wheel carries the vehicle's static wheel load and a lateral
//! restoring force −k y of its wheelset (a stand-in for the wheel–rail contact, the same for
//! every model), given as held forces (a zero linearisation).

use railcosim_shared::frames::v3;
use railcosim_shared::{ContactResult, MAX_PATCHES, Patch, RunConfig, ScenarioDoc, VehicleModel, WheelState};
use railcosim_vehicle::config::{MODELS, VehicleConfig};

trait Fixture {
    const MODEL: &'static str;
    /// Whether the model moves at all (the null vehicle does not).
    const DYNAMIC: bool;
    /// Further `[vehicle]` keys of this variant of the model.
    const KEYS: &'static str = "";
    fn config(y0: f64) -> (VehicleConfig, RunConfig) {
        let lateral = if Self::DYNAMIC {
            format!("initial_lateral = {y0:e}\n")
        } else {
            String::new()
        };
        let text = format!(
            "[run]\nstep = 1.0e-4\n\n[vehicle]\nmodel = \"{}\"\n{lateral}{}",
            Self::MODEL,
            Self::KEYS
        );
        let doc = ScenarioDoc::parse(&text, "conformance.toml").expect("scenario parses");
        (
            VehicleConfig::from_doc(&doc).expect("vehicle config"),
            RunConfig::from_doc(&doc).expect("run config"),
        )
    }
    fn build(y0: f64) -> Box<dyn VehicleModel> {
        let (c, run) = Self::config(y0);
        c.build(&run).expect("the model builds")
    }
}

struct Wickens;
impl Fixture for Wickens {
    const MODEL: &'static str = "wickens";
    const DYNAMIC: bool = true;
}

struct Coach;
impl Fixture for Coach {
    const MODEL: &'static str = "coach";
    const DYNAMIC: bool = true;
}

/// The coach with flexible wheelsets (modes to 1 kHz, k <= 4, to keep the test short).
struct FlexibleCoach;
impl Fixture for FlexibleCoach {
    const MODEL: &'static str = "coach";
    const DYNAMIC: bool = true;
    const KEYS: &'static str = "wheelsets = \"flexible\"\nwheelset_max_freq = 1000\nwheelset_harmonics = 4\n";
}

struct Null;
impl Fixture for Null {
    const MODEL: &'static str = "null";
    const DYNAMIC: bool = false;
}

/// Held contact forces on every wheel: the static load, −k y of the wheelset laterally, and
/// `extra` = (contact, Fx) longitudinally.
fn contacts(wheels: &[WheelState], load: f64, extra: Option<(usize, f64)>) -> Vec<ContactResult> {
    wheels
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            let o = v3(w.origin);
            let point = [o.x, o.y + side * 0.75, o.z - w.nominal_radius];
            let mut force = [0.0, -2.0e6 * o.y, load];
            if let Some((k, fx)) = extra
                && k == i
            {
                force[0] += fx;
            }
            let mut patches = [Patch::default(); MAX_PATCHES];
            patches[0] = Patch {
                point,
                normal: [0.0, 0.0, 1.0],
                normal_force: load,
                ..Default::default()
            };
            ContactResult {
                contact: i as u32,
                n_patches: 1,
                force,
                reference_point: point,
                patches,
                has_linearisation: 1,
                ..Default::default()
            }
        })
        .collect()
}

/// The wheel states before each of `steps` steps.
fn history<F: Fixture>(y0: f64, steps: u64, extra: Option<(usize, f64)>) -> Vec<Vec<WheelState>> {
    let (config, _) = F::config(y0);
    let load = config.static_wheel_load().unwrap_or(0.0);
    let mut m = F::build(y0);
    let mut wheels = vec![WheelState::default(); m.wheel_count()];
    let mut out = Vec::new();
    for n in 0..steps {
        m.wheel_states(&mut wheels);
        out.push(wheels.clone());
        let c = contacts(&wheels, load, extra);
        m.record(n, &c);
        m.advance(n, &c)
            .unwrap_or_else(|e| panic!("{}: step {n}: {e}", F::MODEL));
    }
    out
}

fn numbers(w: &WheelState) -> Vec<f64> {
    let mut v: Vec<f64> = w
        .origin
        .iter()
        .chain(&w.angles)
        .chain(&w.velocity)
        .chain(&w.angular_velocity)
        .chain(&w.section_origin)
        .copied()
        .collect();
    v.extend([w.spin_angle, w.spin_rate, w.nominal_radius]);
    v
}

fn layout_and_finite_states<F: Fixture>() {
    let (config, _) = F::config(1e-3);
    let m = F::build(1e-3);
    assert_eq!(m.wheel_count(), config.wheel_count(), "{}", F::MODEL);
    assert!(m.wheel_count() % 2 == 0 && m.wheel_count() >= 2, "{}", F::MODEL);
    assert!(m.speed() > 0.0, "{}: speed {}", F::MODEL, m.speed());
    let h = history::<F>(1e-3, 50, None);
    for wheels in &h {
        for (i, w) in wheels.iter().enumerate() {
            assert!(
                numbers(w).iter().all(|x| x.is_finite()),
                "{} wheel {i}: {w:?}",
                F::MODEL
            );
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            assert!(
                side * w.section_origin[1] > 0.5,
                "{} wheel {i} on the wrong side: {w:?}",
                F::MODEL
            );
            if F::DYNAMIC {
                let rolling = m.speed() / w.nominal_radius;
                assert!(
                    (w.spin_rate - rolling).abs() < 0.02 * rolling,
                    "{} wheel {i}: spin {}",
                    F::MODEL,
                    w.spin_rate
                );
            }
        }
        for ws in 1..wheels.len() / 2 {
            assert!(
                wheels[2 * ws].origin[0] <= wheels[2 * ws - 2].origin[0],
                "{}: wheelset {} ahead of {}",
                F::MODEL,
                ws + 1,
                ws
            );
        }
    }
}

fn left_and_right_mirror<F: Fixture>() {
    let a = history::<F>(2e-3, 300, None);
    let b = history::<F>(-2e-3, 300, None);
    let scale = a.iter().flatten().fold(1e-6f64, |m, w| m.max(w.origin[1].abs()));
    for (n, (wa, wb)) in a.iter().zip(&b).enumerate() {
        for i in 0..wa.len() {
            let (p, q) = (&wa[i], &wb[i ^ 1]);
            let pairs = [
                (p.origin[0], q.origin[0]),
                (p.origin[1], -q.origin[1]),
                (p.origin[2], q.origin[2]),
                (p.angles[0], -q.angles[0]),
                (p.angles[1], -q.angles[1]),
                (p.velocity[1], -q.velocity[1]),
                (p.section_origin[1], -q.section_origin[1]),
                (p.spin_rate, q.spin_rate),
            ];
            for (k, (x, y)) in pairs.iter().enumerate() {
                let tol = 1e-9 * scale.max(x.abs()) + 1e-15;
                assert!(
                    (x - y).abs() <= tol,
                    "{} step {n}, wheel {i} vs {}: item {k}: {x} vs {y}",
                    F::MODEL,
                    i ^ 1
                );
            }
        }
    }
}

fn a_force_acts_on_its_own_wheel<F: Fixture>() {
    if !F::DYNAMIC {
        return;
    }
    let steps = 100;
    let base = history::<F>(0.0, steps, None);
    let last = |h: &Vec<Vec<WheelState>>, i: usize| h[h.len() - 1][i];
    let wheels = base[0].len();
    for k in [0usize, 1, wheels - 1] {
        let pushed = history::<F>(0.0, steps, Some((k, 5e3)));
        let yaw_change = |i: usize| last(&pushed, i).angles[0] - last(&base, i).angles[0];
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        // Mz = −y Fx = −s b Fx: clockwise (negative yaw) for a left wheel.
        assert!(
            side * yaw_change(k) < 0.0,
            "{}: Fx on contact {k} yawed its wheelset by {}",
            F::MODEL,
            yaw_change(k)
        );
        for ws in 0..wheels / 2 {
            if ws != k / 2 {
                assert!(
                    yaw_change(2 * ws).abs() < yaw_change(k).abs(),
                    "{}: Fx on contact {k} yawed wheelset {} more than its own",
                    F::MODEL,
                    ws + 1
                );
            }
        }
    }
}

fn deterministic<F: Fixture>() {
    let a = history::<F>(1.5e-3, 200, Some((1, 2e3)));
    let b = history::<F>(1.5e-3, 200, Some((1, 2e3)));
    assert!(a == b, "{}: two fresh models differ", F::MODEL);
}

macro_rules! conformance {
    ($name:ident, $fixture:ty) => {
        mod $name {
            #[test]
            fn layout_and_finite_states() {
                super::layout_and_finite_states::<$fixture>();
            }
            #[test]
            fn left_and_right_mirror() {
                super::left_and_right_mirror::<$fixture>();
            }
            #[test]
            fn a_force_acts_on_its_own_wheel() {
                super::a_force_acts_on_its_own_wheel::<$fixture>();
            }
            #[test]
            fn deterministic() {
                super::deterministic::<$fixture>();
            }
        }
    };
}

conformance!(wickens, super::Wickens);
conformance!(coach, super::Coach);
conformance!(flexible_coach, super::FlexibleCoach);
conformance!(null, super::Null);

/// Every vehicle model the process can build has its line above.
#[test]
fn every_registered_model_is_held_to_the_contract() {
    let covered = [Wickens::MODEL, Coach::MODEL, Null::MODEL];
    for m in MODELS {
        let doc = ScenarioDoc::parse(&format!("[vehicle]\nmodel = \"{m}\"\n"), "t.toml").unwrap();
        if VehicleConfig::from_doc(&doc).is_ok() {
            assert!(covered.contains(m), "vehicle model {m} has no conformance line");
        }
    }
}
