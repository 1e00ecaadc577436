//! The `[track]` scenario section: `model = "fixed"` (ideal fixed rails, default), `"rigid"`
//! (rigid rails on springs, see [`crate::rigid`]) or `"flexible"` (60E1 rails by 2.5-D FE on a
//! ring of sleepers, see [`crate::flexible`]).
//!
//! Rigid-track keys (SI): `cant` (slope, 1/40), `rail_half_spacing` (m, 0.75),
//! `static_wheel_load` (N; absent: tare at the first step), and the track data whose flexible
//! track it is the rigid equivalent of ([`crate::rigid`]): `pad_kz`, `pad_ky`, `pad_loss`,
//! `sleeper_mass`, `sleeper_spacing`, `ballast_k`, `ballast_loss` (ranges as the flexible
//! track's). With the defaults the body is [`crate::rigid::FLEXIBLE_DEFAULT`]; other data
//! compute the equivalent on a 32-sleeper ring (modes to 3 kHz, 20 mm mesh: within 1 % of the
//! 128-sleeper one; the rail modes are cached). The rail is the 60E1 section of the flexible
//! track, so the former keys `rail_e`, `rail_iy`, `rail_iz`, `rail_mass` are gone.
//!
//! Flexible-track keys (SI; defaults of [`crate::flexible::TrackParams`]): `sleepers` (16, 32,
//! 64 or 128; 128), `max_freq` (Hz, highest kept rail mode, 500 to 5000; 3000), `mesh_size` (m,
//! section mesh, 0.005 to 0.03; 0.010), `pad_kz`, `pad_ky`, `pad_kx` (N/m per rail seat, normal,
//! lateral, longitudinal, 1e6 to 1e10; 120e6, 40e6, 40e6), `pad_loss` (0 to 2; 0.2),
//! `seat_length` (m, 0.01 to half the spacing; 0.15), `ballast_k` (N/m per sleeper in each
//! direction, 1e6 to 1e10; 120e6), `ballast_loss` (0 to 5; 1.0), `sleeper_mass` (kg, 10 to 2000;
//! 300), `sleeper_spacing` (m, 0.3 to 1.2; 0.6), `rail_loss` (0 to 0.5; 0.01), `viscous_at` (Hz,
//! where loss factors become viscous dampers in time, 1 to 5000; 100), `cant` (0 to 0.1; 1/40),
//! `rail_half_spacing` (m, 0.5 to 1.0; 0.75).

use railcosim_shared::{Range, RunConfig, ScenarioDoc, ScenarioError, Section, TrackModel};

use crate::error::TrackError;
use crate::fixed::FixedRails;
use crate::flexible::{FlexibleConfig, FlexibleTrack, RigidEquivalent, TrackParams};
use crate::rigid::{FLEXIBLE_DEFAULT, RigidTrack, RigidTrackParams, TrackBody, TrackData};

pub const MODELS: &[&str] = &["fixed", "rigid", "flexible"];

#[derive(Debug, Clone, PartialEq)]
pub enum TrackConfig {
    Fixed {
        cant: f64,
    },
    Rigid {
        data: TrackData,
        rail_half_spacing: f64,
        cant: f64,
        static_wheel_load: Option<f64>,
    },
    Flexible(FlexibleConfig),
}

/// The sleeper counts of the flexible ring (Kaiser 2012 §2.2).
pub const FLEXIBLE_SLEEPERS: &[usize] = &[16, 32, 64, 128];

fn flexible_from(s: &Section<'_>) -> Result<FlexibleConfig, ScenarioError> {
    let d = TrackParams::default();
    let sleepers = s.usize("sleepers", d.sleepers, 16, 128)?;
    if !FLEXIBLE_SLEEPERS.contains(&sleepers) {
        return Err(s.error("sleepers", format!("{sleepers} is not one of 16, 32, 64, 128")));
    }
    let k = Range::Closed(1e6, 1e10);
    let spacing = s.f64("sleeper_spacing", d.spacing, Range::Closed(0.3, 1.2), "m")?;
    let track = TrackParams {
        sleepers,
        spacing,
        pad_kz: s.f64("pad_kz", d.pad_kz, k, "N/m")?,
        pad_ky: s.f64("pad_ky", d.pad_ky, k, "N/m")?,
        pad_kx: s.f64("pad_kx", d.pad_kx, k, "N/m")?,
        pad_loss: s.f64("pad_loss", d.pad_loss, Range::Closed(0.0, 2.0), "-")?,
        seat_length: s.f64("seat_length", d.seat_length, Range::Closed(0.01, 0.5 * spacing), "m")?,
        sleeper_mass: s.f64("sleeper_mass", d.sleeper_mass, Range::Closed(10.0, 2000.0), "kg")?,
        ballast_k: s.f64("ballast_k", d.ballast_k, k, "N/m")?,
        ballast_loss: s.f64("ballast_loss", d.ballast_loss, Range::Closed(0.0, 5.0), "-")?,
        rail_half_spacing: s.f64("rail_half_spacing", d.rail_half_spacing, Range::Closed(0.5, 1.0), "m")?,
        cant: s.f64("cant", d.cant, Range::Closed(0.0, 0.1), "- (slope)")?,
        rail_loss: s.f64("rail_loss", d.rail_loss, Range::Closed(0.0, 0.5), "-")?,
        viscous_at_hz: s.f64("viscous_at", d.viscous_at_hz, Range::Closed(1.0, 5000.0), "Hz")?,
        ..d
    };
    Ok(FlexibleConfig {
        track,
        max_freq: s.f64("max_freq", 3000.0, Range::Closed(500.0, 5000.0), "Hz")?,
        mesh_size: s.f64("mesh_size", 0.010, Range::Closed(0.005, 0.03), "m")?,
    })
}

impl TrackConfig {
    pub fn from_doc(doc: &ScenarioDoc) -> Result<Self, ScenarioError> {
        let s = doc.section("track");
        let model = s.choice("model", "fixed", MODELS)?;
        let cfg = match model.as_str() {
            "flexible" => TrackConfig::Flexible(flexible_from(&s)?),
            "rigid" => {
                let d = TrackData::default();
                let pos = Range::Positive;
                let k = Range::Closed(1e6, 1e10);
                let data = TrackData {
                    pad_kz: s.f64("pad_kz", d.pad_kz, k, "N/m")?,
                    pad_ky: s.f64("pad_ky", d.pad_ky, k, "N/m")?,
                    pad_loss: s.f64("pad_loss", d.pad_loss, Range::Closed(0.0, 2.0), "-")?,
                    sleeper_mass: s.f64("sleeper_mass", d.sleeper_mass, Range::Closed(10.0, 2000.0), "kg")?,
                    sleeper_spacing: s.f64("sleeper_spacing", d.sleeper_spacing, Range::Closed(0.3, 1.2), "m")?,
                    ballast_k: s.f64("ballast_k", d.ballast_k, k, "N/m")?,
                    ballast_loss: s.f64("ballast_loss", d.ballast_loss, Range::Closed(0.0, 5.0), "-")?,
                    ..d
                };
                TrackConfig::Rigid {
                    data,
                    rail_half_spacing: s.f64("rail_half_spacing", 0.75, pos, "m")?,
                    cant: s.f64("cant", 1.0 / 40.0, Range::Closed(0.0, 0.1), "- (slope)")?,
                    static_wheel_load: s.opt_f64("static_wheel_load", Range::NonNegative, "N")?,
                }
            }
            _ => {
                let cant = s.f64("cant", 1.0 / 40.0, Range::Closed(0.0, 0.1), "- (slope)")?;
                TrackConfig::Fixed { cant }
            }
        };
        s.finish()?;
        Ok(cfg)
    }

    /// The scenario's track, built for the scenario's vehicle layout
    /// (`railcosim_shared::layout`), as the track process builds it.
    pub fn from_scenario(doc: &ScenarioDoc) -> Result<Box<dyn TrackModel>, TrackError> {
        let run = RunConfig::from_doc(doc)?;
        let layout = railcosim_shared::VehicleLayout::from_doc(doc)?;
        Self::from_doc(doc)?.build_for(&run, layout.speed, &layout.wheelset_x)
    }

    /// Builds the track for a single wheelset at the vehicle reference (Wickens).
    pub fn build(&self, run: &RunConfig, speed: f64) -> Result<Box<dyn TrackModel>, TrackError> {
        self.build_for(run, speed, &[0.0])
    }

    /// Builds the track for wheelsets at the given longitudinal offsets from the vehicle
    /// reference x = v0 t (m, one per wheelset, from the front; two wheels each). The flexible
    /// track computes its rail modes here (or reads them from the cache,
    /// `railcosim_shared::cache::cache_dir()`).
    pub fn build_for(
        &self,
        run: &RunConfig,
        speed: f64,
        wheelset_x: &[f64],
    ) -> Result<Box<dyn TrackModel>, TrackError> {
        Ok(match self {
            TrackConfig::Fixed { cant } => {
                let mut f = FixedRails::new(speed, *cant, run.step);
                for (i, x) in f.wheel_x.iter_mut().enumerate() {
                    *x = wheelset_x.get(i / 2).copied().unwrap_or(0.0);
                }
                Box::new(f)
            }
            TrackConfig::Rigid {
                data,
                rail_half_spacing,
                cant,
                static_wheel_load,
            } => {
                let mut p = RigidTrackParams::new(data, speed, wheelset_x.to_vec());
                p.body = if *data == TrackData::default() {
                    TrackBody::from_equivalent(&FLEXIBLE_DEFAULT, *rail_half_spacing)
                } else {
                    // The rigid equivalent of these data's flexible track (module docs).
                    let flex = FlexibleConfig {
                        track: TrackParams {
                            sleepers: 32,
                            spacing: data.sleeper_spacing,
                            pad_kz: data.pad_kz,
                            pad_ky: data.pad_ky,
                            pad_loss: data.pad_loss,
                            sleeper_mass: data.sleeper_mass,
                            ballast_k: data.ballast_k,
                            ballast_loss: data.ballast_loss,
                            rail_half_spacing: *rail_half_spacing,
                            cant: *cant,
                            ..TrackParams::default()
                        },
                        max_freq: 3000.0,
                        mesh_size: 0.02,
                    };
                    let ring = flex.ring()?;
                    TrackBody::from_equivalent(&RigidEquivalent::of(&ring), *rail_half_spacing)
                };
                p.rail_half_spacing = *rail_half_spacing;
                p.cant = *cant;
                p.static_wheel_load = *static_wheel_load;
                Box::new(RigidTrack::new(p, run.step, run.output_every()))
            }
            TrackConfig::Flexible(cfg) => Box::new(FlexibleTrack::new(
                cfg.ring()?,
                speed,
                wheelset_x,
                run.step,
                run.output_every(),
            )?),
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
    fn rigid_track_builds_one_body_per_wheelset() {
        let c = TrackConfig::from_doc(&doc("[track]\nmodel = \"rigid\"\npad_kz = 1.5e8\n")).unwrap();
        let TrackConfig::Rigid { data, cant, .. } = &c else {
            panic!("{c:?}")
        };
        assert_eq!(data.pad_kz, 1.5e8);
        assert_eq!(*cant, 1.0 / 40.0);
        let c = TrackConfig::from_doc(&doc("[track]\nmodel = \"rigid\"\n")).unwrap();
        let e = TrackConfig::from_doc(&doc("[track]\nmodel = \"rigid\"\nrail_iy = 3e-5\n")).unwrap_err();
        assert_eq!(e.key, "track.rail_iy");
        let run = RunConfig::from_doc(&doc("")).unwrap();
        let coach = railcosim_shared::VehicleLayout::from_doc(&doc("[vehicle]\nmodel = \"coach\"\n")).unwrap();
        let t = c.build_for(&run, 50.0, &coach.wheelset_x).unwrap();
        let mut rails = vec![railcosim_shared::RailState::default(); 8];
        t.rail_states(&mut rails);
        assert_eq!(rails[6].track_x, -10.78);
        assert_eq!(rails[7].displacement, [0.0; 3]);
        let e = TrackConfig::from_doc(&doc("[track]\nmodel = \"rigid\"\nballast_k = 0\n")).unwrap_err();
        assert_eq!(e.key, "track.ballast_k");
        let e = TrackConfig::from_doc(&doc("[track]\nmodel = \"rigid\"\nbalast_k = 1\n")).unwrap_err();
        assert_eq!(e.key, "track.balast_k");
        // The fixed rails are kept.
        assert!(matches!(
            TrackConfig::from_doc(&doc("")).unwrap(),
            TrackConfig::Fixed { .. }
        ));
    }
}

#[cfg(test)]
mod flexible_keys {
    use super::*;

    fn doc(text: &str) -> ScenarioDoc {
        ScenarioDoc::parse(text, "t.toml").unwrap()
    }

    /// Every flexible key is read with its range; a key of another model or a typo is refused,
    /// naming it.
    #[test]
    fn flexible_keys_are_read_and_validated() {
        let c = TrackConfig::from_doc(&doc(
            "[track]\nmodel = \"flexible\"\nsleepers = 32\nmax_freq = 1500.0\npad_kz = 2.0e8\nballast_loss = 0.5\n",
        ))
        .unwrap();
        let TrackConfig::Flexible(f) = &c else { panic!("{c:?}") };
        assert_eq!(f.track.sleepers, 32);
        assert_eq!(f.max_freq, 1500.0);
        assert_eq!(f.track.pad_kz, 2.0e8);
        assert_eq!(f.track.ballast_loss, 0.5);
        assert_eq!(f.track.pad_ky, 40e6);
        for (text, key) in [
            ("sleepers = 48", "track.sleepers"),
            ("sleepers = 256", "track.sleepers"),
            ("max_freq = 100.0", "track.max_freq"),
            ("pad_kz = 0.0", "track.pad_kz"),
            ("pad_loss = -0.1", "track.pad_loss"),
            ("ballast_k = 1e12", "track.ballast_k"),
            ("mesh_size = 0.1", "track.mesh_size"),
            ("seat_length = 0.4", "track.seat_length"),
            ("rail_iy = 3e-5", "track.rail_iy"),
            ("static_wheel_load = 5e4", "track.static_wheel_load"),
            ("balast_k = 1e8", "track.balast_k"),
        ] {
            let e = TrackConfig::from_doc(&doc(&format!("[track]\nmodel = \"flexible\"\n{text}\n"))).unwrap_err();
            assert_eq!(e.key, key, "{text}: {e}");
        }
    }
}
