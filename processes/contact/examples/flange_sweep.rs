//! Sweeps the lateral shift of a wheelset through tread, flange root and flange flank on the
//! rigid-contact pose (roll and height of `WheelsetGeometry::solve`) lowered by DZ_UM, and prints
//! the left wheel's force with FASTSIM and BEM and the largest change between neighbours:
//! `cargo run --release -p railcosim-contact --example flange_sweep -- [DZ_UM] [Y_FROM_MM]
//! [Y_TO_MM] [STEP_UM] [YAW_MRAD] [BEM 0/1] [PRINT_EVERY]`; the environment variable `DA` (m)
//! sets the BEM element size (default 0.75e-3).
use railcosim_contact::geometry::WheelsetGeometry;
use railcosim_contact::wheel_rail::{PatchModel, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, RailState, WheelState};

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|s| s.parse().ok()).collect();
    let arg = |i: usize, d: f64| a.get(i).copied().unwrap_or(d);
    let (dz, y0, y1, dy, yaw) = (
        arg(0, -100.0) * 1e-6,
        arg(1, 0.0) * 1e-3,
        arg(2, 10.0) * 1e-3,
        arg(3, 10.0) * 1e-6,
        arg(4, 0.0) * 1e-3,
    );
    let with_bem = arg(5, 1.0) > 0.5;
    let every = arg(6, 1.0).max(1.0) as usize;
    // Print also every line whose change from the previous exceeds this, kN.
    let show = arg(7, 1e9) * 1e3;
    let Ok(geom) = WheelsetGeometry::standard() else {
        return;
    };
    let mut models: Vec<WheelRailContact> = [PatchModel::Fastsim, PatchModel::Bem]
        .into_iter()
        .take(if with_bem { 2 } else { 1 })
        .filter_map(|model| {
            WheelRailContact::new(
                WheelRailSettings {
                    model,
                    patch: railcosim_contact::interpenetration::PatchOptions {
                        da: std::env::var("DA").ok().and_then(|v| v.parse().ok()).unwrap_or(0.75e-3),
                        ..Default::default()
                    },
                    ..Default::default()
                },
                geom.clone(),
            )
            .ok()
        })
        .collect();
    let rail = RailState::at_rest(0.025);
    let n = ((y1 - y0) / dy).round() as usize;
    let mut prev: Vec<Option<[f64; 3]>> = vec![None; models.len()];
    let mut worst = vec![(0.0f64, 0.0f64); models.len()];
    for k in 0..=n {
        let y = y0 + k as f64 * dy;
        let Ok(st) = geom.solve(y, yaw) else {
            println!("{:8.3} rigid solve failed", y * 1e3);
            continue;
        };
        let p = st.pose;
        let w = WheelState::rolling([0.0, y, p.z + dz], [yaw, p.roll, 0.0], 55.6, 0.46);
        let mut line = format!("{:8.3}", y * 1e3);
        let mut big = false;
        for (m, model) in models.iter_mut().enumerate() {
            match model.solve(0, 0, &w, &rail, 55.6) {
                Ok(r) => {
                    if let Some(q) = prev[m] {
                        let d = (0..3).map(|i| (r.force[i] - q[i]).abs()).fold(0.0, f64::max);
                        big |= d > show;
                        if d > worst[m].0 {
                            worst[m] = (d, y);
                        }
                    }
                    prev[m] = Some(r.force);
                    line += &format!(
                        " | {:8.2} {:8.2} {:5.3} {}",
                        r.force[2] / 1e3,
                        r.force[1] / 1e3,
                        r.patches[0].contact_angle,
                        r.n_patches
                    );
                    for i in 0..r.n_patches as usize {
                        line += &format!(
                            " [{:.3} {:.1}]",
                            r.patches[i].contact_angle,
                            r.patches[i].normal_force / 1e3
                        );
                    }
                }
                Err(e) => line += &format!(" | err {e}"),
            }
        }
        if k % every == 0 || big {
            println!("{line}");
        }
    }
    for (m, (d, y)) in worst.iter().enumerate() {
        println!(
            "model {m}: largest change between neighbours {:.2} kN at y = {:.3} mm",
            d / 1e3,
            y * 1e3
        );
    }
}
