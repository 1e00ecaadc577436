//! railcosim-track: integrates the track model and exchanges rail kinematics and contact
//! forces over the railcosim protocol.

use railcosim_shared::participant::{Context, run_track, version_requested};
use railcosim_shared::{RunConfig, VehicleLayout};
use railcosim_track::config::TrackConfig;

fn main() -> anyhow::Result<()> {
    if version_requested("railcosim-track", env!("CARGO_PKG_VERSION")) {
        return Ok(());
    }
    let ctx = Context::from_env()?;
    let doc = ctx.scenario()?;
    let run = RunConfig::from_doc(&doc)?;
    // One rail section per wheelset, where the vehicle's layout puts it.
    let layout = VehicleLayout::from_doc(&doc)?;
    if layout.wheels != ctx.contacts {
        anyhow::bail!(
            "the scenario's vehicle ({}) has {} wheels, the launcher started {} contacts",
            layout.model,
            layout.wheels,
            ctx.contacts
        );
    }
    let mut model = TrackConfig::from_doc(&doc)?.build_for(&run, layout.speed, &layout.wheelset_x)?;
    run_track(ctx, &mut *model)?;
    Ok(())
}
