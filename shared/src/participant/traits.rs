//! The three model traits behind the processes, and the error type of their methods.

use crate::protocol::*;
use crate::settle::{ContactOracle, SettleReport};
/// The error of a model behind a participant: any error type, its causes kept.
pub type ModelError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// The vehicle model behind the vehicle process.
pub trait VehicleModel {
    /// Number of wheels (contacts): 2 per wheelset.
    fn wheel_count(&self) -> usize;
    /// Forward speed v0, m/s.
    fn speed(&self) -> f64;
    /// Kinematics of every wheel at the current state.
    fn wheel_states(&self, out: &mut [WheelState]);
    /// Records step `n` (state at t_n and the contact results of step n), if it wants.
    fn record(&mut self, n: u64, contacts: &[ContactResult]);
    /// Integrates t_n -> t_{n+1} with the contact results of step n.
    fn advance(&mut self, n: u64, contacts: &[ContactResult]) -> Result<(), ModelError>;
    /// Finds the static equilibrium before the run with the results of the run's own contacts,
    /// asked through `oracle` as often as needed (the settle phase, [`crate::settle`]), and
    /// leaves the model there. `None`: this model needs no settling and starts as it is.
    fn settle(&mut self, _oracle: &mut dyn ContactOracle) -> Result<Option<SettleReport>, ModelError> {
        Ok(None)
    }
    /// Starts streaming the recorded rows to the run folder's part files (called once before
    /// the first step; `railcosim_shared::output::Table::stream_part`). Default: nothing.
    fn stream_parts(&mut self, _run_dir: &std::path::Path) -> Result<(), ModelError> {
        Ok(())
    }
    /// Writes the outputs into the run folder (also after a failure or a Stop: the histories
    /// up to there).
    fn finish(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError>;
}

/// The track model behind the track process.
pub trait TrackModel {
    /// Rail kinematics under every wheel, given the wheels' kinematics of step n (the track
    /// process does not see the wheels: it gets the vehicle's forward position from v0 t).
    fn rail_states(&self, out: &mut [RailState]);
    fn record(&mut self, n: u64, contacts: &[ContactResult]);
    fn advance(&mut self, n: u64, contacts: &[ContactResult]) -> Result<(), ModelError>;
    /// Takes the contact results of one exchange of the settle phase ([`crate::settle`]); the
    /// next exchange publishes [`TrackModel::rail_states`] again. The last exchange is the
    /// vehicle's undisturbed static equilibrium: a track whose displacements are measured from
    /// the loaded static position tares to those loads (the rigid and the flexible track do),
    /// not to those of step 0, which a disturbed start changes. Default: nothing, the track
    /// stays where it is.
    fn settle(&mut self, _contacts: &[ContactResult]) -> Result<(), ModelError> {
        Ok(())
    }
    /// As [`VehicleModel::stream_parts`].
    fn stream_parts(&mut self, _run_dir: &std::path::Path) -> Result<(), ModelError> {
        Ok(())
    }
    fn finish(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError>;
}

/// The contact model behind one contact process.
pub trait ContactModel {
    /// Solves the contact of wheel `contact` at step n.
    fn solve(
        &mut self,
        n: u64,
        contact: u8,
        wheel: &WheelState,
        rail: &RailState,
        speed: f64,
    ) -> Result<ContactResult, ModelError>;
    fn finish(&mut self, _run_dir: &std::path::Path) -> Result<(), ModelError> {
        Ok(())
    }
    /// Whether the distributions of step `n` (of `steps`) go to the recorder.
    fn wants_distributions(&self, _n: u64, _steps: u64) -> bool {
        false
    }
    /// Number of patches of the last solve whose distributions can be filled.
    fn patch_count(&self) -> usize {
        0
    }
    /// Fills the distributions of patch `patch` of the last solve; false if there is none.
    fn fill_distribution(&self, _patch: usize, _out: &mut Distribution) -> bool {
        false
    }
}
