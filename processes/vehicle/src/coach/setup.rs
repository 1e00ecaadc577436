//! Builds the coach from a scenario and runs it in one process with a given track and given
//! contact models, with the phases of the shared-memory run (`settle_in_process`, then
//! `step_in_process`): for benchmarks, examples and tests. (The vehicle crate knows no track or
//! contact model: the caller builds them, e.g. `railcosim_track::config::TrackConfig::build_for`
//! at [`crate::config::VehicleConfig::wheelset_offsets`].) Frames and units as in the parent module.

use std::path::Path;

use railcosim_shared::participant::step_in_process;
use railcosim_shared::{ContactModel, LocalOracle, RailState, RunConfig, ScenarioDoc, TrackModel};

use super::Coach;
use super::equilibrium::Settled;
use crate::config::VehicleConfig;
use crate::error::CoachRunError;

/// A coach run assembled in one process.
pub struct CoachRun {
    pub run: RunConfig,
    pub coach: Coach,
    pub track: Box<dyn TrackModel>,
    pub contacts: Vec<Box<dyn ContactModel>>,
    /// The static equilibrium found before the start.
    pub settled: Settled,
}

impl CoachRun {
    /// Reads `[run]` and `[vehicle]` (must be `model = "coach"`) from the scenario, takes the
    /// track (built for the coach's wheelsets) and the 8 contact models (contact id order), and
    /// settles the coach on the track as the settle phase of a run does.
    pub fn from_doc(
        doc: &ScenarioDoc,
        mut track: Box<dyn TrackModel>,
        mut contacts: Vec<Box<dyn ContactModel>>,
    ) -> Result<Self, CoachRunError> {
        let run = RunConfig::from_doc(doc)?;
        let vc = VehicleConfig::from_doc(doc)?;
        let VehicleConfig::Coach(p) = &vc else {
            return Err(CoachRunError::NotCoach);
        };
        if contacts.len() != 8 {
            return Err(CoachRunError::ContactCount(contacts.len()));
        }
        let cache = railcosim_shared::cache::cache_dir();
        let mut coach = Coach::build(p.clone(), run.step, run.output_every(), Some(&cache))?;
        let mut rails = vec![RailState::default(); 8];
        track.rail_states(&mut rails);
        let speed = coach.p.speed;
        let mut oracle = LocalOracle::new(&rails, &mut contacts, speed).with_track(&mut *track);
        let settled = coach.settle_with(&mut oracle)?;
        drop(oracle);
        if !settled.unseated.is_empty() {
            return Err(CoachRunError::Unseated {
                wheelsets: settled.unseated.clone(),
                initial_lateral: coach.p.initial_lateral,
            });
        }
        Ok(Self {
            run,
            coach,
            track,
            contacts,
            settled,
        })
    }

    /// Runs all steps of `[run]` (or until the first error, keeping the history).
    pub fn run(&mut self) -> Result<(), CoachRunError> {
        let steps = self.run.steps();
        Ok(step_in_process(
            &mut self.coach,
            &mut *self.track,
            &mut self.contacts,
            steps,
        )?)
    }

    /// Writes `parts/vehicle.csv` and `parts/track.csv` (if the track records) into the run folder.
    pub fn finish(&mut self, run_dir: &Path) -> Result<(), CoachRunError> {
        use railcosim_shared::VehicleModel;
        self.coach.finish(run_dir).map_err(CoachRunError::Output)?;
        self.track.finish(run_dir).map_err(CoachRunError::Output)?;
        for c in &mut self.contacts {
            c.finish(run_dir).map_err(CoachRunError::Output)?;
        }
        Ok(())
    }
}
