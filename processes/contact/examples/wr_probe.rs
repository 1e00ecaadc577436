//! Prints the wheel–rail contact of a centred left wheel pressed into its rail, FASTSIM and BEM:
//! `cargo run --release -p railcosim-contact --example wr_probe`.
use railcosim_contact::geometry::WheelsetGeometry;
use railcosim_contact::wheel_rail::{PatchModel, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, RailState, WheelState};

fn main() {
    let Ok(geom) = WheelsetGeometry::standard() else {
        return;
    };
    for model in [PatchModel::Fastsim, PatchModel::Bem] {
        let Ok(mut c) = WheelRailContact::new(
            WheelRailSettings {
                model,
                ..Default::default()
            },
            geom.clone(),
        ) else {
            return;
        };
        for dz in [-20e-6, -84e-6] {
            let w = WheelState {
                origin: [0.0, 0.0, geom.z_centred() + dz],
                velocity: [55.6, 0.0, 0.0],
                spin_rate: 55.6 / 0.46,
                nominal_radius: 0.46,
                ..Default::default()
            };
            let t0 = std::time::Instant::now();
            match c.solve(0, 0, &w, &RailState::at_rest(0.025), 55.6) {
                Ok(r) => println!(
                    "{model:?} dz {:.0} µm: F = {:?} N, {} patches, pmax {:.0} MPa, {:?}",
                    dz * 1e6,
                    r.force.map(|f| f.round()),
                    r.n_patches,
                    r.patches[0].pmax_pa / 1e6,
                    t0.elapsed()
                ),
                Err(e) => println!("{model:?}: {e}"),
            }
        }
    }
}
