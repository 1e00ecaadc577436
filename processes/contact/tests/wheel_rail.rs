//! The wheel–rail contact of one wheel from exchanged kinematics (S1002 on 60E1 1:40).

use railcosim_contact::geometry::WheelsetGeometry;
use railcosim_contact::wheel_rail::{CreepOverride, PatchModel, RigidSlip, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, ContactResult, RailState, WheelState};

fn geometry() -> WheelsetGeometry {
    WheelsetGeometry::standard().expect("standard layout")
}

fn solve(model: PatchModel, contact: u8, y: f64, dz: f64) -> ContactResult {
    solve_with(model, contact, y, dz, CreepOverride::default())
}

fn solve_with(model: PatchModel, contact: u8, y: f64, dz: f64, creep_override: CreepOverride) -> ContactResult {
    let geom = geometry();
    let z = geom.z_centred() + dz;
    // The plane's rigid slip: prescribed creepages then fix every element's rigid slip (with
    // the surfaces' the kinematic deviation from the plane is added to them).
    let mut c = WheelRailContact::new(
        WheelRailSettings {
            model,
            creep_override,
            rigid_slip: RigidSlip::Plane,
            ..Default::default()
        },
        geom,
    )
    .unwrap();
    let v = 55.6;
    let w = WheelState {
        origin: [3.0, y, z],
        velocity: [v, 0.0, 0.0],
        spin_rate: v / 0.46,
        nominal_radius: 0.46,
        ..Default::default()
    };
    c.solve(0, contact, &w, &RailState::at_rest(0.025), v).unwrap()
}

#[test]
fn lifted_wheel_carries_nothing() {
    let r = solve(PatchModel::Bem, 0, 0.0, 0.2e-3);
    assert_eq!(r.n_patches, 0);
    assert_eq!(r.force, [0.0; 3]);
}

#[test]
fn left_and_right_wheels_mirror() {
    for model in [PatchModel::Bem, PatchModel::Fastsim] {
        let l = solve(model, 0, 0.0, -40e-6);
        let r = solve(model, 1, 0.0, -40e-6);
        assert!(l.force[2] > 10e3, "{model:?}: {:?}", l.force);
        assert!((l.force[2] - r.force[2]).abs() < 1e-6 * l.force[2], "{model:?}");
        assert!(
            (l.force[1] + r.force[1]).abs() < 1e-6 * l.force[2],
            "{model:?}: lateral forces mirror"
        );
        assert!((l.force[0] - r.force[0]).abs() < 1e-6 * l.force[2], "{model:?}");
    }
}

#[test]
fn centred_contact_lies_on_the_tread_at_the_rail_inclination() {
    let r = solve(PatchModel::Bem, 0, 0.0, -40e-6);
    let angle = r.patches[0].contact_angle;
    // The rigid contact point of the centred wheelset touches where wheel and canted rail are
    // tangent (the rail is inclined 1:40, 25 mrad; S1002 touches near the taping line).
    let c = geometry().solve(0.0, 0.0).unwrap();
    let p = &c.points[0][0];
    let rigid = p.contact_angle;
    // Tangency, from the profiles alone: the wheel's slope at its contact point (the centred
    // wheelset does not roll) and the canted rail's slope at its own.
    use railcosim_contact::profile::Profile;
    let wheel_slope = Profile::s1002().eval(p.s).unwrap()[1];
    let rail_slope = Profile::rail_60e1().eval(p.u_rail).unwrap()[1];
    let (from_wheel, from_rail) = ((-wheel_slope).atan(), 0.025f64.atan() + rail_slope.atan());
    eprintln!(
        "centred: patch contact angle {angle:.5} rad, rigid contact point {rigid:.5} rad, wheel slope {from_wheel:.5}, rail slope {from_rail:.5} (s {:.2} mm, u {:.2} mm)",
        p.s * 1e3,
        p.u_rail * 1e3
    );
    assert!(
        (rigid - from_wheel).abs() < 2e-4,
        "{rigid} vs the wheel's slope {from_wheel}"
    );
    assert!(
        (rigid - from_rail).abs() < 2e-4,
        "{rigid} vs the rail's slope {from_rail}"
    );
    // The patch lies on one interpenetration region that holds both rigid contact points of
    // the centred wheel (0.024 and 0.062 rad, the two pressure maxima 10 mm apart): its normal
    // is the region's depth-weighted mean, between them and nearer the deeper one at the
    // taping line (measured 0.0350 rad).
    let second = c.points[0].iter().map(|q| q.contact_angle).fold(rigid, f64::max);
    assert!(
        rigid < angle && angle < 0.5 * (rigid + second),
        "contact angle {angle} rad between {rigid} and {second}"
    );
    assert!((angle - 0.0350).abs() < 1e-3, "contact angle {angle} rad");
    // Spin creepage of a coned contact: −sin(γ)/r0 of the rolling wheel.
    let phi = r.patches[0].creepage[2];
    assert!(
        (phi + angle.sin() / 0.46).abs() < 1e-3 * angle.sin() / 0.46,
        "spin {phi} 1/m"
    );
}

#[test]
fn normal_force_follows_hertz_on_an_elliptic_patch() {
    // Wheelset 1.5 mm to the right: the left wheel has one tread patch of nearly constant
    // curvature. Hertz: F ∝ δ^{3/2}; the BEM's exponent between two approaches within 2 %.
    // The approach is measured from the rigid geometry: the left wheel's smallest gap at
    // the same pose (no roll), not from the solver.
    use railcosim_contact::geometry::{Side, WheelsetPose};
    let g = geometry();
    let pose = WheelsetPose {
        y: -1.5e-3,
        z: g.z_centred(),
        roll: 0.0,
        yaw: 0.0,
    };
    let gap0 = g
        .contact_points(&pose, Side::Left)
        .iter()
        .map(|p| p.gap)
        .fold(f64::INFINITY, f64::min);
    assert!(gap0.is_finite() && gap0 > 0.0, "gap {gap0}");
    let (d1, d2) = (40e-6, 80e-6);
    let a = solve(PatchModel::Bem, 0, -1.5e-3, -gap0 - d1);
    let b = solve(PatchModel::Bem, 0, -1.5e-3, -gap0 - d2);
    assert!(
        a.n_patches == 1 && b.n_patches == 1,
        "{} / {} patches",
        a.n_patches,
        b.n_patches
    );
    let (a, b) = (a.force[2], b.force[2]);
    let exponent = (b / a).ln() / (d2 / d1).ln();
    eprintln!("elliptic patch: gap {gap0:.3e} m; F {a:.0} N at {d1} m, {b:.0} N at {d2} m, exponent {exponent:.4}");
    assert!((exponent - 1.5).abs() < 0.02 * 1.5, "F ∝ δ^{exponent}");
}

#[test]
fn fastsim_and_bem_agree_where_the_patch_is_nearly_elliptic() {
    // Wheelset 1.5 mm to the right: the left wheel has one tread patch of nearly constant
    // curvature, where Hertz' ellipse is a good model of the gap.
    let b = solve(PatchModel::Bem, 0, -1.5e-3, -84e-6);
    let f = solve(PatchModel::Fastsim, 0, -1.5e-3, -84e-6);
    let rel = (f.force[2] - b.force[2]).abs() / b.force[2];
    eprintln!("elliptic: FASTSIM/BEM normal force {}", f.force[2] / b.force[2]);
    // Measured 1.035: Hertz on the ellipse of the interpenetration region (lateral curvature
    // from the region's width, longitudinal a secant of the exact gap) against the BEM on the
    // exact gap (0.977 with secant curvatures at the gap minimum, before the regions).
    assert!(rel < 0.045, "normal forces {} vs {} N", f.force[2], b.force[2]);
    // The centred S1002 / 60E1 1:40 contact is not elliptic (two pressure maxima 10 mm
    // apart): one Hertz ellipse over the whole interpenetration region carries about what the
    // BEM does. Measured 0.982 (0.820 when FASTSIM took the ellipse at the deepest gap
    // minimum); pinned so that a change of either model's normal problem shows.
    let b = solve(PatchModel::Bem, 0, 0.0, -20e-6);
    let f = solve(PatchModel::Fastsim, 0, 0.0, -20e-6);
    let ratio = f.force[2] / b.force[2];
    eprintln!("centred: FASTSIM/BEM normal force {ratio}");
    assert!(
        (ratio - 0.982).abs() < 0.02,
        "normal forces {} vs {} N (ratio {ratio})",
        f.force[2],
        b.force[2]
    );
}

#[test]
fn fastsim_normal_force_is_continuous_in_the_lateral_shift() {
    // Through the two-point region near the centre, where a "deepest minimum first" rule
    // jumps by tens of percent when two minima of different curvature swap order.
    let mut last: Option<f64> = None;
    for k in 0..=40 {
        let y = -1e-3 + k as f64 * 0.05e-3;
        let f = solve(PatchModel::Fastsim, 0, y, -84e-6).force[2];
        if let Some(prev) = last {
            assert!(
                (f - prev).abs() < 0.05 * prev,
                "left wheel Fz jumps from {prev:.0} N to {f:.0} N at y = {:.2} mm",
                y * 1e3
            );
        }
        last = Some(f);
    }
}

#[test]
fn prescribed_creepages_replace_the_kinematic_ones_independently() {
    for model in [PatchModel::Bem, PatchModel::Fastsim] {
        let free = solve(model, 0, 0.0, -40e-6);
        // The centred left wheel 40 µm into the rail with creepages prescribed by `ov`.
        let with = |ov: CreepOverride| solve_with(model, 0, 0.0, -40e-6, ov);
        let k = free.patches[0].creepage;
        // ξ prescribed: η and φ stay those of the motion; the creep force follows ξ.
        let r = with(CreepOverride {
            xi: Some(1e-3),
            ..Default::default()
        });
        let c = r.patches[0].creepage;
        assert_eq!(c[0], 1e-3, "{model:?}");
        assert!(
            (c[1] - k[1]).abs() < 1e-12 && (c[2] - k[2]).abs() < 1e-12,
            "{model:?}: {c:?} vs {k:?}"
        );
        assert!(
            r.patches[0].fx < -1e3 && r.patches[0].fx < free.patches[0].fx - 1e3,
            "{model:?}"
        );
        // φ alone.
        let r = with(CreepOverride {
            phi: Some(0.0),
            ..Default::default()
        });
        let c = r.patches[0].creepage;
        assert!(
            c[2] == 0.0 && (c[0] - k[0]).abs() < 1e-9 && (c[1] - k[1]).abs() < 1e-12,
            "{model:?}"
        );
        // All three prescribed zero: no creep force.
        let r = with(CreepOverride {
            xi: Some(0.0),
            eta: Some(0.0),
            phi: Some(0.0),
        });
        for p in &r.patches[..r.n_patches as usize] {
            assert!(
                p.fx.abs() < 1e-6 * p.normal_force && p.fy.abs() < 1e-6 * p.normal_force,
                "{model:?}"
            );
        }
    }
}

/// The left wheel on the rigid-contact pose of lateral shift y and yaw (height and roll from
/// the rigid geometry), lowered by dz: the contact force (inertial).
fn flange_force(model: PatchModel, y: f64, yaw: f64, dz: f64) -> [f64; 3] {
    let geom = geometry();
    let pose = geom.solve(y, yaw).expect("rigid contact").pose;
    let mut c = WheelRailContact::new(
        WheelRailSettings {
            model,
            ..Default::default()
        },
        geom,
    )
    .unwrap();
    let v = 55.6;
    let w = WheelState::rolling([0.0, y, pose.z + dz], [yaw, pose.roll, 0.0], v, 0.46);
    let rail = RailState::at_rest(0.025);
    c.solve(0, 0, &w, &rail, v).unwrap().force
}

#[test]
fn fastsim_and_bem_agree_at_the_flange() {
    // Issue 17: FASTSIM and BEM within 20 % at the same flange contact. Poses on the flange
    // root (y = 6.0 mm, one region from the tread to the root, 27 mm wide, contact angle
    // 0.37 rad) and on the flange flank (6.6 and 7.0 mm, 1.07–1.15 rad, a/b ≈ 24), yaw 0 and
    // 4.5 mrad (the hunting's yaw at flange contact), lowered 200 and 400 µm (up to ~570 kN).
    // Measured |F| FASTSIM/BEM 0.91–1.18 over the sweep of docs/flange-contact.md; with the
    // former ellipse (lateral curvature from the region's width, curvature ratio capped at 40)
    // 0.60–1.30: 0.60 on the flank at yaw 0.
    for (y, yaw, dz) in [
        (6.0e-3, 0.0, -400e-6),
        (6.0e-3, 4.5e-3, -400e-6),
        (6.6e-3, 0.0, -400e-6),
        (6.6e-3, 0.0, -200e-6),
        (7.0e-3, 4.5e-3, -200e-6),
    ] {
        let norm = |f: [f64; 3]| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        let fb = flange_force(PatchModel::Bem, y, yaw, dz);
        let ff = flange_force(PatchModel::Fastsim, y, yaw, dz);
        let ratio = norm(ff) / norm(fb);
        eprintln!(
            "y {:.1} mm yaw {:.1} mrad dz {:.0} µm: |F| FASTSIM {:.1} kN, BEM {:.1} kN, ratio {ratio:.3}",
            y * 1e3,
            yaw * 1e3,
            dz * 1e6,
            norm(ff) / 1e3,
            norm(fb) / 1e3
        );
        assert!(
            (ratio - 1.0).abs() <= 0.2,
            "y = {:.1} mm, yaw {:.1} mrad, dz {:.0} µm: FASTSIM {ff:?} N vs BEM {fb:?} N (ratio {ratio:.3})",
            y * 1e3,
            yaw * 1e3,
            dz * 1e6
        );
        // The lateral components too (the flange force's share across the rail).
        assert!(
            (ff[1] / fb[1] - 1.0).abs() <= 0.2,
            "lateral force FASTSIM {:.0} N vs BEM {:.0} N",
            ff[1],
            fb[1]
        );
    }
}
