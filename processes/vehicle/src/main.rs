//! railcosim-vehicle: integrates the vehicle model and exchanges wheel kinematics and contact
//! forces over the railcosim protocol.
//!
//! The static equilibrium is found in the protocol's settle phase, with the run's own contact
//! and track processes (`railcosim_shared::settle`, [`railcosim_vehicle::coach::Coach::settle_with`]).

use railcosim_shared::RunConfig;
use railcosim_shared::participant::{Context, run_vehicle, version_requested};
use railcosim_vehicle::config::VehicleConfig;

fn main() -> anyhow::Result<()> {
    if version_requested("railcosim-vehicle", env!("CARGO_PKG_VERSION")) {
        return Ok(());
    }
    let ctx = Context::from_env()?;
    let doc = ctx.scenario()?;
    let run = RunConfig::from_doc(&doc)?;
    let mut model = VehicleConfig::from_doc(&doc)?.build(&run)?;
    run_vehicle(ctx, &mut *model)?;
    Ok(())
}
