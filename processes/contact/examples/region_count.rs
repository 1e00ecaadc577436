//! Counts the interpenetration regions of the left wheel over a grid of poses (lateral shift,
//! yaw, lowering of the rigid-contact pose) and prints the poses with more than two:
//! `cargo run --release -p railcosim-contact --example region_count`.
use railcosim_contact::geometry::{Side, WheelsetGeometry};
use railcosim_contact::regions::regions;
use railcosim_contact::wheel_rail::{WheelRailContact, WheelRailSettings};
use railcosim_shared::{RailState, WheelState};

fn main() {
    let Ok(geom) = WheelsetGeometry::standard() else {
        return;
    };
    let Ok(c) = WheelRailContact::new(WheelRailSettings::default(), geom.clone()) else {
        return;
    };
    let mut hist = [0usize; 8];
    for iy in -100..=100 {
        let y = iy as f64 * 0.1e-3;
        for yaw in [-4e-3, -2e-3, 0.0, 2e-3, 4e-3] {
            let Ok(st) = geom.solve(y, yaw) else { continue };
            for dz in [-10e-6, -50e-6, -100e-6, -200e-6, -400e-6] {
                let w = WheelState::rolling([0.0, y, st.pose.z + dz], [yaw, st.pose.roll, 0.0], 0.0, 0.46);
                let mut wp = c.wheel_placement(Side::Left, &w);
                wp.centre.x = 0.0;
                let rp = c.rail_placement(Side::Left, &RailState::at_rest(0.025), 0.0);
                if let Ok(r) = regions(&geom.wheel, &wp, &geom.rail, &rp) {
                    let n = r.regions.len().min(7);
                    hist[n] += 1;
                    if n > 2 {
                        println!(
                            "y {:.1} mm yaw {:.0} mrad dz {:.0} µm: {n} regions",
                            y * 1e3,
                            yaw * 1e3,
                            dz * 1e6
                        );
                    }
                }
            }
        }
    }
    println!("poses by region count: {hist:?}");
}
