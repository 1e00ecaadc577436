//! Debug: the rigid contact points (gap minima over the wheel profile) of the left wheel on the
//! sweep pose of `flange_sweep`, with the vertical gap along the profile: `-- DZ_UM Y_MM YAW_MRAD`.
use railcosim_contact::geometry::{Side, WheelsetGeometry, contact_points_scanned, ridge_gap_between};
use railcosim_contact::wheel_rail::{WheelRailContact, WheelRailSettings};
use railcosim_shared::{RailState, WheelState};

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|s| s.parse().ok()).collect();
    let (dz, y, yaw) = (a[0] * 1e-6, a[1] * 1e-3, a[2] * 1e-3);
    let geom = WheelsetGeometry::standard().unwrap();
    let st = geom.solve(y, yaw).unwrap();
    let c = WheelRailContact::new(WheelRailSettings::default(), geom.clone()).unwrap();
    let w = WheelState::rolling([0.0, y, st.pose.z + dz], [yaw, st.pose.roll, 0.0], 0.0, 0.46);
    let mut wp = c.wheel_placement(Side::Left, &w);
    wp.centre.x = 0.0;
    let rp = c.rail_placement(Side::Left, &RailState::at_rest(0.025), 0.0);
    let pts = contact_points_scanned(&geom.wheel, &wp, &geom.rail, &rp, 0.1e-3, 0.5e-3);
    for p in &pts {
        println!(
            "s {:9.4} mm gap {:9.2} um angle {:.3}",
            p.s * 1e3,
            p.gap * 1e6,
            p.contact_angle
        );
    }
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            println!(
                "ridge {i}-{j}: {:.2} um",
                ridge_gap_between(&geom.wheel, &wp, &geom.rail, &rp, pts[i].s, pts[j].s) * 1e6
            );
        }
    }
    if a.len() > 3 {
        // the gap over s via a dense scan
        let dense = contact_points_scanned(&geom.wheel, &wp, &geom.rail, &rp, 1.0, 0.01e-3);
        for p in &dense {
            println!(
                "dense: s {:9.4} mm gap {:9.2} um angle {:.3}",
                p.s * 1e3,
                p.gap * 1e6,
                p.contact_angle
            );
        }
        let (s0, s1) = (a[3] * 1e-3, a[4] * 1e-3);
        for k in 0..=40 {
            let s = s0 + (s1 - s0) * k as f64 / 40.0;
            let g = ridge_gap_between(&geom.wheel, &wp, &geom.rail, &rp, s, s + 1e-9);
            println!("  s {:9.4} g {:9.2} um", s * 1e3, g * 1e6);
        }
    }
}
