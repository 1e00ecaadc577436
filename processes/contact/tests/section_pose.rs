//! The wheel–rail contact places a flexible wheelset's wheel by its deformed rim section
//! (`WheelState.section_*`, module docs of `railcosim_contact::wheel_rail`):
//! - a rigid wheel's state with `nominal_contact` = `section_origin` and no section rotation
//!   gives bit for bit the result of one without the section fields;
//! - a section turned by θ about the rolling direction (the camber of a bent wheelset) about
//!   its nominal origin s0 and moved by u is the rigid wheel rolled by θ with its centre at
//!   o + R (s0 + u − R_θ s0): the same forces and contact angle (an independent construction:
//!   the rigid pose is the one the rigid contact geometry has always been tested with);
//! - a section deformation velocity u̇ is the same as a rigid velocity R u̇ of the wheel.

use railcosim_contact::model::ContactConfig;
use railcosim_shared::frames::{arr, axle_rotation, v3};
use railcosim_shared::{ContactModel, ContactResult, RailState, ScenarioDoc, WheelState};

const SPEED: f64 = 200.0 / 3.6;
const R0: f64 = 0.46;

fn model() -> Box<dyn ContactModel> {
    let doc = ScenarioDoc::parse("[contact]\nmodel = \"fastsim\"\n", "t.toml").expect("scenario");
    ContactConfig::from_doc(&doc).expect("contact config").build()
}

fn rigid(dz: f64) -> WheelState {
    let z = railcosim_contact::geometry::WheelsetGeometry::standard()
        .expect("standard geometry")
        .z_centred();
    WheelState {
        origin: [3.0, 1e-3, z - dz],
        angles: [0.0, 0.0, 0.0],
        velocity: [SPEED, 0.0, 0.0],
        spin_rate: SPEED / R0,
        section_origin: [0.0, 0.75, -R0],
        nominal_radius: R0,
        ..Default::default()
    }
}

fn solve(w: &WheelState) -> ContactResult {
    let rail = RailState {
        cant: 0.025,
        track_x: 3.0,
        ..Default::default()
    };
    model().solve(0, 0, w, &rail, SPEED).expect("solves")
}

fn close(a: &ContactResult, b: &ContactResult, tol: f64) {
    let scale = a.force[2].abs();
    for i in 0..3 {
        assert!(
            (a.force[i] - b.force[i]).abs() <= tol * scale,
            "force {i}: {} vs {}",
            a.force[i],
            b.force[i]
        );
    }
    assert_eq!(a.n_patches, b.n_patches);
    let (pa, pb) = (&a.patches[0], &b.patches[0]);
    assert!(
        (pa.contact_angle - pb.contact_angle).abs() < 1e-9,
        "{} vs {}",
        pa.contact_angle,
        pb.contact_angle
    );
    for i in 0..3 {
        assert!(
            (pa.point[i] - pb.point[i]).abs() < 1e-9,
            "point {i}: {:?} vs {:?}",
            pa.point,
            pb.point
        );
    }
}

#[test]
fn a_rigid_section_changes_nothing() {
    let w = rigid(40e-6);
    let with = WheelState {
        nominal_contact: w.section_origin,
        ..w
    };
    assert_eq!(solve(&w), solve(&with));
}

#[test]
fn a_turned_and_moved_section_is_the_rigid_wheel_rolled_about_it() {
    let base = rigid(40e-6);
    let s0 = v3(base.section_origin);
    let (theta, u) = (1.5e-3, nalgebra::Vector3::new(0.0, 0.3e-3, -10e-6));
    let deformed = WheelState {
        nominal_contact: base.section_origin,
        section_origin: arr(&(s0 + u)),
        section_rotation: [theta, 0.0, 0.0],
        ..base
    };
    // The rigid wheel rolled by θ (yaw 0: Rx(φ) Rx(θ) = Rx(φ + θ)) about s0 + u.
    let turn = axle_rotation(0.0, theta);
    let centre = v3(base.origin) + s0 + u - turn * s0;
    // The spin axis is the undeformed axle's: keep ω_w = R_A (0, χ̇, 0) for the rolled wheel.
    let spin = nalgebra::Vector3::new(0.0, base.spin_rate, 0.0);
    let rolled = WheelState {
        origin: arr(&centre),
        angles: [0.0, theta, 0.0],
        angular_velocity: arr(&(spin - turn * spin)),
        // The rolled wheel turns about its own centre: same material velocity at o' as the
        // deformed wheel (which turns about o): v + ω × (o' − o).
        velocity: arr(&(v3(base.velocity) + spin.cross(&(centre - v3(base.origin))))),
        ..base
    };
    let a = solve(&deformed);
    let b = solve(&rolled);
    assert!(a.force[2] > 10e3, "{}", a.force[2]);
    // The camber moves the contact: the result differs from the undeformed wheel's.
    let c = solve(&base);
    assert!((a.patches[0].point[1] - c.patches[0].point[1]).abs() > 1e-5);
    close(&a, &b, 1e-9);
}

#[test]
fn a_section_velocity_is_a_wheel_velocity() {
    let base = rigid(40e-6);
    let du = nalgebra::Vector3::new(0.0, 0.02, 0.0);
    let moving = WheelState {
        nominal_contact: base.section_origin,
        section_velocity: arr(&du),
        ..base
    };
    let shifted = WheelState {
        velocity: arr(&(v3(base.velocity) + du)),
        ..base
    };
    let (a, b) = (solve(&moving), solve(&shifted));
    // 20 mm/s lateral slip at 55.6 m/s: a lateral creepage of 3.6e-4.
    assert!((a.patches[0].creepage[1] - b.patches[0].creepage[1]).abs() < 1e-12);
    assert!(a.patches[0].creepage[1].abs() > 3e-4, "{}", a.patches[0].creepage[1]);
    close(&a, &b, 1e-9);
}
