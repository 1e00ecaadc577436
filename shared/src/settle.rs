//! The settle phase: the static equilibrium of the vehicle on the track, found before the run
//! with the processes that will run it (docs/architecture.md, "The settle phase").
//!
//! Contract. The vehicle model owns the algorithm ([`crate::VehicleModel::settle`]): it
//! proposes the kinematics of every wheel and asks a [`ContactOracle`] for the contact results
//! there, as often as it needs. Over the protocol, one call of [`ContactOracle::evaluate`] is one
//! exchange: the vehicle publishes `WheelStates` with step `SETTLE_STEP_BASE + k`, the track
//! answers with its `RailStates` of the same step (its static position: displacements are
//! measured from the loaded static position, see [`crate::TrackModel::settle`]), every contact
//! solves its wheel and publishes its `ContactResult`. In one process, [`LocalOracle`] calls the
//! contact models directly on fixed rail states. Either way the contacts are the run's own
//! models, so a replaced contact process starts at its own equilibrium. The last exchange is the
//! vehicle's undisturbed static equilibrium (a vehicle that starts disturbed evaluates it once
//! more at the end): the track tares its static position to those loads.
//!
//! The vehicle reports the outcome as a [`SettleReport`] (`StatusKind::Settled`), which the
//! launcher writes to `summary.json`.

use crate::participant::{ContactModel, ModelError, TrackModel};
use crate::protocol::{ContactResult, RailState, WheelState};

/// Why an evaluation of the contact forces failed.
#[derive(Debug, thiserror::Error)]
pub enum OracleError {
    /// A contact model refused the proposed state.
    #[error("contact of wheel {wheel}")]
    Contact {
        wheel: usize,
        #[source]
        source: ModelError,
    },
    /// The track model refused the results of an exchange.
    #[error("track")]
    Track(#[source] ModelError),
    /// More exchanges than the launcher allows (`Control::steps` of Settle).
    #[error("more than {0} settle exchanges")]
    Exhausted(u64),
    /// The exchange over the protocol failed (a process died, another version, a stop); the
    /// participant SDK reports the cause itself.
    #[error("the settle exchange over the protocol failed")]
    Aborted,
}

/// Contact results at proposed wheel states.
pub trait ContactOracle {
    /// Number of wheels (contacts).
    fn wheel_count(&self) -> usize;
    /// Fills `results[i]` with contact i's result at `wheels[i]` (all wheels at once: one
    /// exchange with every contact). The rails are the track's, at its static position.
    fn evaluate(&mut self, wheels: &[WheelState], results: &mut [ContactResult]) -> Result<(), OracleError>;
    /// Evaluations so far.
    fn exchanges(&self) -> u64;
}

/// Outcome of a settle solve, as reported to the launcher.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SettleReport {
    /// Newton iterations of the vehicle's solve (all stages).
    pub iterations: u64,
    /// Contact evaluations (exchanges over the protocol).
    pub exchanges: u64,
    /// Largest remaining force residual, N.
    pub residual_n: f64,
    /// The tolerance it was solved to, N.
    pub tolerance_n: f64,
}

impl SettleReport {
    /// The JSON object carried by the Settled status (fits its 240 bytes).
    pub fn to_status_text(&self) -> String {
        format!(
            "{{\"iterations\":{},\"exchanges\":{},\"residual_n\":{:.6e},\"tolerance_n\":{:.6e}}}",
            self.iterations, self.exchanges, self.residual_n, self.tolerance_n
        )
    }

    /// Parses [`SettleReport::to_status_text`]; `None` for `{}` (no settling needed) or text
    /// that is not a report.
    pub fn from_status_text(text: &str) -> Option<Self> {
        let field = |name: &str| -> Option<f64> {
            let key = format!("\"{name}\":");
            let start = text.find(&key)? + key.len();
            let rest = &text[start..];
            let end = rest.find([',', '}']).unwrap_or(rest.len());
            rest[..end].trim().parse().ok()
        };
        Some(Self {
            iterations: field("iterations")? as u64,
            exchanges: field("exchanges")? as u64,
            residual_n: field("residual_n")?,
            tolerance_n: field("tolerance_n")?,
        })
    }
}

/// The contact models (and optionally the track model) of this process: the settle phase
/// without IPC (tests, [`crate::participant::run_in_process`]). Without a track the rails stay
/// as given; with one, each exchange takes the track's rail states and hands it the results,
/// as the track process does over the protocol.
pub struct LocalOracle<'a> {
    rails: Vec<RailState>,
    contacts: &'a mut [Box<dyn ContactModel>],
    track: Option<&'a mut dyn TrackModel>,
    speed: f64,
    exchanges: u64,
}

impl<'a> LocalOracle<'a> {
    pub fn new(rails: &[RailState], contacts: &'a mut [Box<dyn ContactModel>], speed: f64) -> Self {
        Self {
            rails: rails.to_vec(),
            contacts,
            track: None,
            speed,
            exchanges: 0,
        }
    }

    /// Lets `track` publish the rails of every exchange and take its results.
    pub fn with_track(mut self, track: &'a mut dyn TrackModel) -> Self {
        self.track = Some(track);
        self
    }
}

impl ContactOracle for LocalOracle<'_> {
    fn wheel_count(&self) -> usize {
        self.contacts.len().min(self.rails.len())
    }

    fn evaluate(&mut self, wheels: &[WheelState], results: &mut [ContactResult]) -> Result<(), OracleError> {
        let step = crate::protocol::SETTLE_STEP_BASE + self.exchanges;
        self.exchanges += 1;
        if let Some(track) = self.track.as_deref_mut() {
            track.rail_states(&mut self.rails);
        }
        let n = self
            .contacts
            .len()
            .min(self.rails.len())
            .min(wheels.len())
            .min(results.len());
        for (i, model) in self.contacts.iter_mut().enumerate().take(n) {
            let mut r = model
                .solve(step, i as u8, &wheels[i], &self.rails[i], self.speed)
                .map_err(|source| OracleError::Contact { wheel: i, source })?;
            r.contact = i as u32;
            results[i] = r;
        }
        if let Some(track) = self.track.as_deref_mut() {
            track.settle(&results[..n]).map_err(OracleError::Track)?;
        }
        Ok(())
    }

    fn exchanges(&self) -> u64 {
        self.exchanges
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_round_trips_through_the_status_text() {
        let r = SettleReport {
            iterations: 7,
            exchanges: 23,
            residual_n: 0.0123,
            tolerance_n: 0.448,
        };
        let text = r.to_status_text();
        assert!(text.len() < 240, "{text}");
        let back = SettleReport::from_status_text(&text).expect("parses");
        assert_eq!(back.iterations, 7);
        assert_eq!(back.exchanges, 23);
        assert!((back.residual_n - 0.0123).abs() < 1e-9);
        assert!((back.tolerance_n - 0.448).abs() < 1e-9);
        assert_eq!(SettleReport::from_status_text("{}"), None);
    }
}
