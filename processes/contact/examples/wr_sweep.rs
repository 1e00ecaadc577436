//! Sweeps the lateral shift of a wheelset held at a fixed height, roll and yaw and prints the
//! normal force of both wheels with FASTSIM and BEM, to check that the contact force is a
//! continuous function of the pose: `cargo run --release -p railcosim-contact --example
//! wr_sweep -- [DZ_UM] [Y_FROM_MM] [Y_TO_MM] [STEP_MM] [ROLL_MRAD] [YAW_MRAD] [LOAD_KN]`.
//! With LOAD_KN > 0 the height is found at each shift so that FASTSIM carries that total
//! vertical load on both wheels (the wheelset's quasi-static height), DZ_UM is ignored.
use railcosim_contact::geometry::WheelsetGeometry;
use railcosim_contact::wheel_rail::{PatchModel, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, RailState, WheelState};

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|s| s.parse().ok()).collect();
    let arg = |i: usize, d: f64| a.get(i).copied().unwrap_or(d);
    let (dz, y0, y1, dy, roll, yaw) = (
        arg(0, -84.0) * 1e-6,
        arg(1, -3.0) * 1e-3,
        arg(2, 8.0) * 1e-3,
        arg(3, 0.1) * 1e-3,
        arg(4, 0.0) * 1e-3,
        arg(5, 0.0) * 1e-3,
    );
    let load = arg(6, 0.0) * 1e3;
    let Ok(geom) = WheelsetGeometry::standard() else {
        return;
    };
    let mut models: Vec<WheelRailContact> = [PatchModel::Fastsim, PatchModel::Bem]
        .into_iter()
        .filter_map(|model| {
            WheelRailContact::new(
                WheelRailSettings {
                    model,
                    ..Default::default()
                },
                geom.clone(),
            )
            .ok()
        })
        .collect();
    println!("  y_mm  dz_um | FASTSIM left: Fz kN, angle, n | right | BEM left | right");
    let mut y = y0;
    while y <= y1 + 1e-12 {
        let state = |dz: f64| WheelState::rolling([0.0, y, geom.z_centred() + dz], [yaw, roll, 0.0], 55.6, 0.46);
        let rail = RailState::at_rest(0.025);
        let mut dz = dz;
        if load > 0.0 {
            let (mut lo, mut hi) = (-1e-3, 30e-3);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let w = state(mid);
                let fz: f64 = (0..2u8)
                    .map(|c| models[0].solve(0, c, &w, &rail, 55.6).map_or(0.0, |r| r.force[2]))
                    .sum();
                if fz > load {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            dz = 0.5 * (lo + hi);
        }
        let w = state(dz);
        let mut line = format!("{:6.2} {:8.1}", y * 1e3, dz * 1e6);
        for m in models.iter_mut() {
            for c in 0..2u8 {
                match m.solve(0, c, &w, &rail, 55.6) {
                    Ok(r) => {
                        let fz: f64 = r.force[2];
                        line += &format!(
                            " | {:8.2} {:5.3} {:1}",
                            fz / 1e3,
                            r.patches[0].contact_angle,
                            r.n_patches
                        )
                    }
                    Err(e) => line += &format!(" | err {e}"),
                }
            }
        }
        println!("{line}");
        y += dy;
    }
}
