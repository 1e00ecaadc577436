//! The `[vehicle]` scenario section: which vehicle model, and its parameters (SI).
//!
//! `model = "wickens"` (default, the single wheelset) or `model = "coach"` (Manchester benchmark
//! vehicle 1, see [`crate::coach`]). The layout keys (`speed`, the coach's `bogie_semi_spacing`
//! and `semi_wheelbase`, the null vehicle's `wheels`) are read by `railcosim_shared::layout`, as
//! the track reads them. Coach keys: `speed` (m/s, default 400 km/h), `initial_lateral`
//! (m, leading wheelset, default 3 mm), `wheelsets = "rigid" | "flexible"` (default rigid; flexible:
//! the built-in flexible wheelset's modes, [`crate::coach::flexible`]) with, for flexible ones
//! only, `wheelset_max_freq` (Hz, modes up to it, 50..3000, default 1500),
//! `wheelset_harmonics` (K, harmonics k = 0..=K, 1..12, default 6) and `wheelset_damping`
//! (modal damping ratio, 0..0.2, default 0.001), and optional overrides: `carbody_mass`, `bogie_mass`,
//! `wheelset_mass`, `bolster_mass`, `bolster_izz`, `primary_kx|ky|kz|cx|cy|cz`,
//! `secondary_kx|ky|kz|cy|cz`, `antiroll`, `wheel_half_spacing` (m, lateral position of the wheel
//! profile origins in frame A, 0.75), `friction_moment`, `friction_angle`,
//! `static_approach`, `contact_stiffness`, `liftoff_time`, `climb_height`, `derail_lateral`.

use railcosim_shared::{Range, RunConfig, ScenarioDoc, ScenarioError, VehicleModel};

use crate::coach::{Coach, CoachParams, Wheelsets};
use crate::error::VehicleError;
use crate::null::NullVehicle;
use crate::wickens::{Wickens, WickensParams};

pub const MODELS: &[&str] = railcosim_shared::layout::VEHICLE_MODELS;

#[derive(Debug, Clone, PartialEq)]
pub enum VehicleConfig {
    Wickens(WickensParams),
    Coach(CoachParams),
    /// No physics (coupling benchmarks): `wheels` fixed wheels at `speed`.
    Null {
        wheels: usize,
        speed: f64,
    },
}

/// The largest macro step with flexible wheelsets, s. Measured (`railcosim study kaiser2012
/// --quick --configs FR,FF`, `railcosim run hunting --set vehicle.wheelsets=flexible`): at 5e-4 s
/// every speed of 330–400 km/h derails within 0.8 s (a wheelset climbs the flange); at 2.5e-4 s
/// the flange impacts give lateral forces of 1.3–3.4 MN and 365 km/h derails after 2.4 s; at
/// 1e-4 s the coach hunts with 87–94 kN peak lateral forces on the leading wheelset (±11.6 mm at
/// 5.0 Hz, 1 s): the explicit coupling of the rim modes to the flange contact's stiffness needs
/// the small step.
pub const FLEXIBLE_MAX_STEP_S: f64 = 1e-4;

impl CoachParams {
    /// Reads the coach's `[vehicle]` keys; unknown keys are refused.
    pub fn from_doc(doc: &ScenarioDoc) -> Result<Self, ScenarioError> {
        let d = Self::default();
        let s = doc.section("vehicle");
        let _ = s.has("model");
        let wheelsets = s.choice("wheelsets", "rigid", &["rigid", "flexible"])?;
        let pos = Range::Positive;
        let nn = Range::NonNegative;
        let mut p = d.clone();
        let max_freq_hz = s.f64(
            "wheelset_max_freq",
            Wheelsets::MAX_FREQ_HZ,
            Range::Closed(50.0, 3000.0),
            "Hz",
        )?;
        let harmonics = s.usize("wheelset_harmonics", Wheelsets::HARMONICS, 1, 12)?;
        let damping = s.f64(
            "wheelset_damping",
            crate::wheelset::modal::DEFAULT_DAMPING,
            Range::Closed(0.0, 0.2),
            "",
        )?;
        p.wheelsets = if wheelsets == "flexible" {
            let run = doc.section("run");
            let step = run.f64("step", 1e-4, Range::Positive, "s")?;
            if step > FLEXIBLE_MAX_STEP_S {
                return Err(run.error(
                    "step",
                    format!(
                        "{step} s is too large for flexible wheelsets (vehicle.wheelsets = \"flexible\"): \
                         at most {FLEXIBLE_MAX_STEP_S} s (the rim modes coupled to the contact stiffness \
                         lose stability above; measured: 2.5e-4 s gives MN flange forces and derails the hunting coach)"
                    ),
                ));
            }
            Wheelsets::Flexible {
                max_freq_hz,
                harmonics,
                damping,
            }
        } else {
            for key in ["wheelset_max_freq", "wheelset_harmonics", "wheelset_damping"] {
                if s.has(key) {
                    return Err(s.error(
                        key,
                        "is a key of flexible wheelsets only: set vehicle.wheelsets = \"flexible\" or remove it",
                    ));
                }
            }
            Wheelsets::Rigid
        };
        // Speed and wheelset positions: the layout the track reads too.
        let layout = railcosim_shared::VehicleLayout::read(&s)?;
        p.speed = layout.speed;
        p.bogie_semi_spacing = layout.bogie_semi_spacing;
        p.semi_wheelbase = layout.semi_wheelbase;
        p.initial_lateral = s.f64("initial_lateral", d.initial_lateral, Range::Closed(-0.02, 0.02), "m")?;
        p.carbody.mass = s.f64("carbody_mass", d.carbody.mass, pos, "kg")?;
        p.bogie.mass = s.f64("bogie_mass", d.bogie.mass, pos, "kg")?;
        p.wheelset.mass = s.f64("wheelset_mass", d.wheelset.mass, pos, "kg")?;
        p.bolster_mass = s.f64("bolster_mass", d.bolster_mass, pos, "kg")?;
        p.bolster_izz = s.f64("bolster_izz", d.bolster_izz, pos, "kg m²")?;
        p.primary.kx = s.f64("primary_kx", d.primary.kx, nn, "N/m")?;
        p.primary.ky = s.f64("primary_ky", d.primary.ky, nn, "N/m")?;
        p.primary.kz = s.f64("primary_kz", d.primary.kz, pos, "N/m")?;
        p.primary.cx = s.f64("primary_cx", d.primary.cx, nn, "N s/m")?;
        p.primary.cy = s.f64("primary_cy", d.primary.cy, nn, "N s/m")?;
        p.primary.cz = s.f64("primary_cz", d.primary.cz, nn, "N s/m")?;
        p.secondary.kx = s.f64("secondary_kx", d.secondary.kx, nn, "N/m")?;
        p.secondary.ky = s.f64("secondary_ky", d.secondary.ky, nn, "N/m")?;
        p.secondary.kz = s.f64("secondary_kz", d.secondary.kz, pos, "N/m")?;
        p.secondary.cy = s.f64("secondary_cy", d.secondary.cy, nn, "N s/m")?;
        p.secondary.cz = s.f64("secondary_cz", d.secondary.cz, nn, "N s/m")?;
        p.antiroll = s.f64("antiroll", d.antiroll, nn, "N m/rad")?;
        p.wheel_half_spacing = s.f64("wheel_half_spacing", d.wheel_half_spacing, pos, "m")?;
        p.friction_moment = s.f64("friction_moment", d.friction_moment, nn, "N m")?;
        p.friction_angle = s.f64("friction_angle", d.friction_angle, pos, "rad")?;
        p.static_approach = s.opt_f64("static_approach", Range::Closed(0.0, 0.01), "m")?;
        p.contact_stiffness = s.f64("contact_stiffness", d.contact_stiffness, pos, "N/m")?;
        p.liftoff_time = s.f64("liftoff_time", d.liftoff_time, pos, "s")?;
        p.climb_height = s.f64("climb_height", d.climb_height, pos, "m")?;
        p.derail_lateral = s.f64("derail_lateral", d.derail_lateral, pos, "m")?;
        s.finish()?;
        Ok(p)
    }
}

impl VehicleConfig {
    pub fn from_doc(doc: &ScenarioDoc) -> Result<Self, ScenarioError> {
        let model = doc.section("vehicle").choice("model", "wickens", MODELS)?;
        match model.as_str() {
            "coach" => Ok(VehicleConfig::Coach(CoachParams::from_doc(doc)?)),
            "null" => {
                let s = doc.section("vehicle");
                let layout = railcosim_shared::VehicleLayout::read(&s)?;
                s.finish()?;
                Ok(VehicleConfig::Null {
                    wheels: layout.wheels,
                    speed: layout.speed,
                })
            }
            _ => Ok(VehicleConfig::Wickens(WickensParams::from_doc(doc)?)),
        }
    }

    /// Number of wheels, which is the number of contact processes.
    pub fn wheel_count(&self) -> usize {
        match self {
            VehicleConfig::Wickens(_) => 2,
            VehicleConfig::Coach(_) => 8,
            VehicleConfig::Null { wheels, .. } => *wheels,
        }
    }

    /// Forward speed, m/s.
    pub fn speed(&self) -> f64 {
        match self {
            VehicleConfig::Wickens(p) => p.speed,
            VehicleConfig::Coach(p) => p.speed,
            VehicleConfig::Null { speed, .. } => *speed,
        }
    }

    /// Static vertical wheel load of the vehicle, N (None for Wickens' unloaded wheelset).
    pub fn static_wheel_load(&self) -> Option<f64> {
        match self {
            VehicleConfig::Wickens(_) | VehicleConfig::Null { .. } => None,
            VehicleConfig::Coach(p) => Some(p.wheel_load()),
        }
    }

    /// Longitudinal positions of the wheelsets relative to the vehicle reference (x = v0 t), m,
    /// one per wheelset from the front.
    pub fn wheelset_offsets(&self) -> Vec<f64> {
        match self {
            VehicleConfig::Wickens(_) => vec![0.0],
            VehicleConfig::Null { wheels, .. } => vec![0.0; wheels.div_ceil(2)],
            VehicleConfig::Coach(p) => crate::coach::dynamics::Geometry::new(p).wheelset_x.to_vec(),
        }
    }

    /// The model, flexible wheelsets' modes read from the mode cache
    /// (`railcosim_shared::cache::cache_dir()`) or computed and stored there.
    pub fn build(&self, run: &RunConfig) -> Result<Box<dyn VehicleModel>, VehicleError> {
        Ok(match self {
            VehicleConfig::Wickens(p) => Box::new(Wickens::new(*p, run.step, run.output_every())),
            VehicleConfig::Coach(p) => {
                let cache = railcosim_shared::cache::cache_dir();
                Box::new(Coach::build(p.clone(), run.step, run.output_every(), Some(&cache))?)
            }
            VehicleConfig::Null { wheels, speed } => Box::new(NullVehicle::new(*wheels, *speed, run.step)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(text: &str) -> ScenarioDoc {
        ScenarioDoc::parse(text, "t.toml").unwrap()
    }

    #[test]
    fn coach_is_selected_with_defaults_and_overrides() {
        let c =
            VehicleConfig::from_doc(&doc("[vehicle]\nmodel = \"coach\"\nspeed = 83.3\nprimary_kx = 2e7\n")).unwrap();
        let VehicleConfig::Coach(p) = &c else { panic!("{c:?}") };
        assert_eq!(p.speed, 83.3);
        assert_eq!(p.primary.kx, 2e7);
        assert_eq!(p.initial_lateral, 3e-3);
        assert_eq!(c.wheel_count(), 8);
        assert!((c.static_wheel_load().unwrap() - 56_017.55).abs() < 0.1);
        assert_eq!(c.wheelset_offsets(), vec![10.78, 8.22, -8.22, -10.78]);
        // The track process places its rails by the same layout.
        let layout = railcosim_shared::VehicleLayout::from_doc(&doc("[vehicle]\nmodel = \"coach\"\n")).unwrap();
        assert_eq!(c.wheelset_offsets(), layout.wheelset_x);
        assert_eq!(CoachParams::default().speed, layout.speed);
        // Wickens still works and is the default.
        assert_eq!(VehicleConfig::from_doc(&doc("")).unwrap().wheel_count(), 2);
    }

    #[test]
    fn flexible_wheelsets_bad_values_and_unknown_keys_are_refused() {
        let c = VehicleConfig::from_doc(&doc(
            "[vehicle]\nmodel = \"coach\"\nwheelsets = \"flexible\"\nwheelset_max_freq = 800\nwheelset_harmonics = 4\n",
        ))
        .unwrap();
        let VehicleConfig::Coach(p) = &c else { panic!("{c:?}") };
        assert_eq!(
            p.wheelsets,
            Wheelsets::Flexible {
                max_freq_hz: 800.0,
                harmonics: 4,
                damping: 0.001
            }
        );
        let e = VehicleConfig::from_doc(&doc("[vehicle]\nmodel = \"coach\"\nwheelsets = \"elastic\"\n")).unwrap_err();
        assert_eq!(e.key, "vehicle.wheelsets");
        let e = VehicleConfig::from_doc(&doc(
            "[vehicle]\nmodel = \"coach\"\nwheelsets = \"flexible\"\nwheelset_max_freq = 5000\n",
        ))
        .unwrap_err();
        assert_eq!(e.key, "vehicle.wheelset_max_freq");
        let e = VehicleConfig::from_doc(&doc(
            "[vehicle]\nmodel = \"coach\"\nwheelsets = \"flexible\"\nwheelset_harmonics = 0\n",
        ))
        .unwrap_err();
        assert_eq!(e.key, "vehicle.wheelset_harmonics");
        let e = VehicleConfig::from_doc(&doc("[vehicle]\nmodel = \"coach\"\nwheelset_harmonics = 4\n")).unwrap_err();
        assert_eq!(e.key, "vehicle.wheelset_harmonics");
        assert!(e.problem.contains("flexible"), "{e}");
        let e = VehicleConfig::from_doc(&doc("[vehicle]\nmodel = \"coach\"\ncarbody_mass = -1\n")).unwrap_err();
        assert_eq!(e.key, "vehicle.carbody_mass");
        let e = VehicleConfig::from_doc(&doc("[vehicle]\nmodel = \"coach\"\nspeed = -3\n")).unwrap_err();
        assert_eq!(e.key, "vehicle.speed");
        let e = VehicleConfig::from_doc(&doc("[vehicle]\nmodel = \"coach\"\nsped = 3\n")).unwrap_err();
        assert_eq!(e.key, "vehicle.sped");
    }
}
