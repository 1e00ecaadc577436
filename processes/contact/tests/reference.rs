//! The contact reference of a patch (issue 15): `weighted`, `contact-point` and
//! `pressure-centre`, and the rigid slip on the plane or on the actual surfaces.

use railcosim_contact::geometry::{TrackLayout, WheelsetGeometry, WheelsetLayout};
use railcosim_contact::interpenetration::PatchOptions;
use railcosim_contact::profile::Profile;
use railcosim_contact::wheel_rail::{
    CreepOverride, PatchModel, Reference, RigidSlip, WheelRailContact, WheelRailSettings,
};
use railcosim_shared::{ContactModel, ContactResult, RailState, WheelState};

const V: f64 = 55.6;

/// One case: a geometry, the wheelset centred (rigid pose at y = 0, yaw 0) and lowered by dz,
/// rolling at V with the spin rate V / r0 (+ a slight overspeed for a longitudinal creepage).
struct Case {
    geom: WheelsetGeometry,
    dz: f64,
    yaw: f64,
}

impl Case {
    fn solve(&self, settings: WheelRailSettings) -> (ContactResult, WheelRailContact) {
        let pose = self.geom.solve(0.0, self.yaw).expect("rigid contact").pose;
        let mut c = WheelRailContact::new(settings, self.geom.clone()).unwrap();
        let r0 = self.geom.wheelset.nominal_radius;
        let w = WheelState {
            origin: [0.0, pose.y, pose.z + self.dz],
            angles: [self.yaw, pose.roll, 0.0],
            velocity: [V, 0.0, 0.0],
            spin_rate: 1.001 * V / r0,
            nominal_radius: r0,
            ..Default::default()
        };
        let rail = RailState::at_rest(self.geom.track.cant);
        let r = c.solve(0, 0, &w, &rail, V).unwrap();
        (r, c)
    }
}

fn settings(model: PatchModel, reference: Reference, rigid_slip: RigidSlip) -> WheelRailSettings {
    WheelRailSettings {
        model,
        reference,
        rigid_slip,
        ..Default::default()
    }
}

/// A hollow circular wheel tread (R_w = 0.2 m) on a circular rail head (R_r = 0.1 m), no
/// rail inclination: the gap of the two arcs is symmetric about their line of centres, a
/// Hertzian quadric (B = (1/R_r − 1/R_w)/2 = 2.5 1/m, A = 1/(2 r0)).
fn arcs() -> WheelsetGeometry {
    untilted(
        Profile::circular_wheel(0.2, 0.010, 0.0, -0.040, 0.040),
        Profile::circular_rail(0.1, 0.060),
    )
}

/// A wheelset of `wheel` on `rail` at standard gauge with no rail inclination.
fn untilted(wheel: Profile, rail: Profile) -> WheelsetGeometry {
    let track = TrackLayout {
        gauge: 1.435,
        cant: 0.0,
        gauge_depth: 0.014,
    };
    WheelsetGeometry::new(wheel, rail, track, WheelsetLayout::default()).unwrap()
}

#[test]
fn the_three_references_coincide_on_a_symmetric_hertzian_patch() {
    let case = Case {
        geom: arcs(),
        dz: -40e-6,
        yaw: 1e-3,
    };
    for model in [PatchModel::Bem, PatchModel::Fastsim] {
        let runs: Vec<(ContactResult, WheelRailContact)> =
            [Reference::Weighted, Reference::ContactPoint, Reference::PressureCentre]
                .into_iter()
                .map(|r| case.solve(settings(model, r, RigidSlip::Plane)))
                .collect();
        let (w, wc) = &runs[0];
        let (wf, wa, _) = wc.patch_reference(0).unwrap();
        assert_eq!(w.n_patches, 1);
        let mu_fn = 0.3 * w.patches[0].normal_force;
        for (r, c) in &runs[1..] {
            let (f, a, solves) = c.patch_reference(0).unwrap();
            // The contact point is the deepest of the 0.1 mm slices: within half a slice of
            // the symmetric centre; its normal within that arc of the 0.1 m rail head.
            let d = (f.origin - wf.origin).norm();
            assert!(d < 0.06e-3, "{model:?}: reference points {:.4} mm apart", d * 1e3);
            assert!((a - wa).abs() < 0.6e-3, "{model:?}: contact angles {a} vs {wa}");
            assert!(solves <= 4, "{model:?}: the pressure centre took {solves} solves");
            let p = &r.patches[0];
            let q = &w.patches[0];
            assert!(
                (p.normal_force - q.normal_force).abs() < 2e-3 * q.normal_force,
                "{model:?}: Fn {} vs {}",
                p.normal_force,
                q.normal_force
            );
            for (x, y, what) in [(p.fx, q.fx, "Fx"), (p.fy, q.fy, "Fy")] {
                assert!((x - y).abs() < 0.01 * mu_fn, "{model:?}: {what} {x} vs {y} N");
            }
        }
    }
}

/// A conical wheel 1:20 on a circular rail head: the patch is narrow across the rail for a
/// small rail radius.
fn cone_on(rail_radius: f64) -> WheelsetGeometry {
    untilted(
        Profile::conical_wheel(0.05, -0.040, 0.040),
        Profile::circular_rail(rail_radius, 0.080),
    )
}

#[test]
fn on_a_narrow_cone_patch_with_prescribed_spin_both_slips_agree() {
    // On a cone the rolling radius varies linearly across the patch, which is exactly the
    // plane's spin lever: the surface rigid slip differs from the plane's only by the
    // patch's curvature (h ~ B y²), negligible on a narrow patch. Spin prescribed (φ = 2 1/m,
    // η = 1e-3) so that Fy and Mz are large.
    let case = Case {
        geom: cone_on(0.02),
        dz: -30e-6,
        yaw: 0.0,
    };
    let over = CreepOverride {
        xi: Some(0.0),
        eta: Some(1e-3),
        phi: Some(2.0),
    };
    let run = |case: &Case, slip| {
        case.solve(WheelRailSettings {
            creep_override: over,
            patch: PatchOptions {
                da: 0.1e-3,
                ..PatchOptions::default()
            },
            ..settings(PatchModel::Bem, Reference::Weighted, slip)
        })
        .0
    };
    let (plane, surface) = (run(&case, RigidSlip::Plane), run(&case, RigidSlip::Surface));
    let (p, s) = (&plane.patches[0], &surface.patches[0]);
    eprintln!(
        "narrow cone patch: half axes {:.2} x {:.2} mm; Fy {:.1} / {:.1} N, Mz {:.4} / {:.4} N m",
        p.half_length_m * 1e3,
        p.half_width_m * 1e3,
        p.fy,
        s.fy,
        p.mz,
        s.mz
    );
    assert!(p.half_width_m < 0.4 * p.half_length_m, "the patch is not narrow");
    assert!(
        p.fy.abs() > 0.05 * 0.3 * p.normal_force,
        "Fy too small to compare: {}",
        p.fy
    );
    assert!(
        (p.fy - s.fy).abs() < 0.02 * p.fy.abs(),
        "Fy plane {} vs surface {}",
        p.fy,
        s.fy
    );
    assert!(
        (p.mz - s.mz).abs() < 0.02 * p.mz.abs(),
        "Mz plane {} vs surface {}",
        p.mz,
        s.mz
    );
    // A wide patch on the same cone (rail head R = 0.15 m): the surfaces' curvature across it
    // now shows (the rolling radius varies as y² there, which the plane's linear spin lever
    // does not carry).
    let wide = Case {
        geom: cone_on(0.15),
        dz: -30e-6,
        yaw: 0.0,
    };
    let (plane, surface) = (run(&wide, RigidSlip::Plane), run(&wide, RigidSlip::Surface));
    let (p, s) = (&plane.patches[0], &surface.patches[0]);
    eprintln!(
        "wide cone patch: half axes {:.2} x {:.2} mm; Fx {:.1} / {:.1} N, Fy {:.1} / {:.1} N, Mz {:.4} / {:.4} N m",
        p.half_length_m * 1e3,
        p.half_width_m * 1e3,
        p.fx,
        s.fx,
        p.fy,
        s.fy,
        p.mz,
        s.mz
    );
    // Estimate: the mid-surface lies h = −y²/(4R) below the plane (half the rail's drop), so
    // the rolling velocity ω × n h changes ξ by −y²/(4 R r0) (a point farther from the axle
    // moves backwards); over the ellipse <y²> = b²/4 and Kalker's linear theory gives
    // ΔFx = −G a b C11 Δξ ≈ +G a b C11 b²/(16 R r0) ≈ 9 N (C11 ≈ 4.1). The
    // non-uniform creepage is not weighted as its mean; a bracket of 0.3–3 × checks the order
    // and the sign of the surfaces' term (measured 20.7 N).
    let (a, b) = (p.half_length_m, p.half_width_m);
    let estimate = 81e9 * a * b * 4.1 * b * b / (16.0 * 0.15 * 0.46);
    let d = s.fx - p.fx;
    assert!(
        d > 0.3 * estimate && d < 3.0 * estimate,
        "surface minus plane Fx {d:.1} N, estimate {estimate:.1} N"
    );
}

#[test]
fn weighted_reference_is_independent_of_the_grid_offset() {
    // The centred S1002 / 60E1 1:40 patch (two pressure maxima, 2b ≈ 15 mm), BEM, grid moved by
    // half an element along x and y: every force within 0.5 % (Fx, Fy, Mz of the kinematic
    // creepages, relative to μ Fn where they are small).
    let case = Case {
        geom: WheelsetGeometry::standard().unwrap(),
        dz: -50e-6,
        yaw: 1e-3,
    };
    let run = |offset: f64| {
        case.solve(WheelRailSettings {
            patch: PatchOptions {
                grid_offset: (offset, offset),
                ..PatchOptions::default()
            },
            ..settings(PatchModel::Bem, Reference::Weighted, RigidSlip::Plane)
        })
        .0
    };
    let da = PatchOptions::default().da;
    let (a, b) = (run(0.0), run(0.5 * da));
    let sum = |r: &ContactResult, f: fn(&railcosim_shared::Patch) -> f64| {
        r.patches[..r.n_patches as usize].iter().map(f).sum::<f64>()
    };
    let fn_a = sum(&a, |p| p.normal_force);
    let fn_b = sum(&b, |p| p.normal_force);
    eprintln!("grid offset da/2: Fn {fn_a:.1} / {fn_b:.1} N");
    assert!((fn_a - fn_b).abs() < 5e-3 * fn_a, "Fn {fn_a} vs {fn_b}");
    for (name, f) in [
        ("Fx", (|p| p.fx) as fn(&railcosim_shared::Patch) -> f64),
        ("Fy", |p| p.fy),
    ] {
        let (x, y) = (sum(&a, f), sum(&b, f));
        let scale = x.abs().max(0.3 * fn_a * 0.1);
        eprintln!("grid offset da/2: {name} {x:.1} / {y:.1} N");
        assert!((x - y).abs() < 5e-3 * scale, "{name} {x} vs {y} N");
    }
    let (ma, mb) = (a.moment, b.moment);
    let dm = ((ma[0] - mb[0]).powi(2) + (ma[1] - mb[1]).powi(2) + (ma[2] - mb[2]).powi(2)).sqrt();
    let m = (ma[0].powi(2) + ma[1].powi(2) + ma[2].powi(2)).sqrt();
    // The moment (spin moment and the levers about the pressure centroid, which moves with
    // the grid) is the spin's, a second moment of the tractions: measured 0.9 %.
    eprintln!("grid offset da/2: moment change {:.2} %", 100.0 * dm / m);
    assert!(dm < 0.02 * m, "moment {ma:?} vs {mb:?}");
}
