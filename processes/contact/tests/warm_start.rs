//! Warm starts of the BEM change the start of the iterations only: on a sequence of poses of a
//! hunting wheelset (S1002 on 60E1 1:40, the real-profile gap field, as a run calls the BEM
//! step by step), including a jump of the patch from the tread to the flange and back, the
//! warm solves (last solution, and the default linear extrapolation of the last two) agree with
//! a cold solve of every pose at tight tolerances within the solvers' tolerances, and the
//! extrapolation takes fewer iterations than the last solution alone.
use railcosim_contact::bem::{BemContact, BemSettings, PatchSolution};
use railcosim_contact::geometry::{Side, WheelsetGeometry};
use railcosim_contact::grid::GapField;
use railcosim_contact::interpenetration::{PatchOptions, wheelset_patches};
use railcosim_contact::normal::NormalSpec;
use railcosim_contact::tangential::Creepage;

const V: f64 = 200.0 / 3.6;
const MU: f64 = 0.3;

/// The gap field of the left wheel's deepest patch and its spin creepage, wheelset at lateral
/// shift y and yaw, pressed 49.5 µm below the rigid contact.
fn field(geom: &WheelsetGeometry, y: f64, yaw: f64) -> (GapField, f64) {
    let mut pose = geom.solve(y, yaw).expect("rigid pose").pose;
    pose.z -= 49.5e-6;
    let patches = wheelset_patches(geom, &pose, Side::Left, &PatchOptions::default()).expect("patches");
    let wp = geom.wheel_placement(&pose, Side::Left);
    let (_, f) = patches
        .into_iter()
        .min_by(|a, b| {
            let m = |g: &GapField| g.gap.iter().cloned().fold(f64::INFINITY, f64::min);
            m(&a.1).total_cmp(&m(&b.1))
        })
        .expect("a patch");
    let omega = wp.rot * nalgebra::Vector3::new(0.0, V / 0.46, 0.0);
    let phi = omega.dot(&f.frame.n) / V;
    (f, phi)
}

fn solve(b: &mut BemContact, f: &GapField, phi: f64) -> PatchSolution {
    let creep = Creepage {
        xi: 2e-4,
        eta: -3e-4,
        phi,
    };
    b.solve(f, NormalSpec::Approach(0.0), creep, V, MU).expect("BEM solve")
}

#[test]
fn warm_and_extrapolated_solves_agree_with_cold_solves_through_a_flange_jump() {
    let geom = WheelsetGeometry::standard().expect("standard geometry");
    // Hunting steps of 0.25 ms (y = 0.5 mm sin(2π 2.8 Hz t)), then a jump to 6 mm (flange
    // contact, contact angle ≈ 0.37 rad), steps there, and a jump back.
    let (h, w) = (2.5e-4, 2.0 * std::f64::consts::PI * 2.8);
    let mut poses: Vec<(f64, f64)> = (0..16)
        .map(|k| {
            let t = 40.0 * h + k as f64 * h;
            (0.5e-3 * (w * t).sin(), 0.5e-3 * w / V * (w * t).cos())
        })
        .collect();
    let jump = poses.len();
    poses.extend((0..6).map(|k| (6.0e-3 + 2e-6 * k as f64, 0.0)));
    let back = poses.len();
    poses.extend((0..4).map(|k| (0.1e-3 + 2e-6 * k as f64, 0.0)));
    let fields: Vec<_> = poses.iter().map(|&(y, yaw)| field(&geom, y, yaw)).collect();
    let angle = |f: &GapField| f.frame.n.y.abs().atan2(f.frame.n.z);
    assert!(
        angle(&fields[jump].0) > 0.3 && angle(&fields[jump - 1].0) < 0.1,
        "the sequence must jump from the tread to the flange: contact angles {} -> {} rad",
        angle(&fields[jump - 1].0),
        angle(&fields[jump].0)
    );

    let set = BemSettings::default();
    let mut tight = set;
    tight.normal_control.tol = 1e-10;
    tight.tangential_control.tol = 1e-9;
    tight.tangential_control.max_iter = 2000;
    let mut extrap = BemContact::new(set).expect("solver");
    let mut plain = BemContact::new(set).expect("solver");
    plain.set_extrapolation(false);
    let (mut it_extrap, mut it_plain) = (0usize, 0usize);
    let mut worst = [0.0f64; 5];
    for (k, (f, phi)) in fields.iter().enumerate() {
        let reference = solve(&mut BemContact::new(tight).expect("solver"), f, *phi);
        let e = solve(&mut extrap, f, *phi);
        let p = solve(&mut plain, f, *phi);
        // The steps after the first, away from the jumps, are where the extrapolation acts.
        if k > 1 && k != jump && k != jump + 1 && k != back && k != back + 1 {
            it_extrap += e.normal_iterations + e.tangential_iterations;
            it_plain += p.normal_iterations + p.tangential_iterations;
        }
        let ft = MU * reference.fn_;
        for (name, s) in [("extrapolated", &e), ("last solution", &p)] {
            let errs = [
                (s.fn_ - reference.fn_).abs() / reference.fn_,
                (s.fx - reference.fx).abs() / ft,
                (s.fy - reference.fy).abs() / ft,
                (s.mz - reference.mz).abs() / (ft * s.half_x.max(s.half_y)),
                (s.pmax - reference.pmax).abs() / reference.pmax,
            ];
            for (w, e) in worst.iter_mut().zip(errs) {
                *w = w.max(e);
            }
            // Normal tolerance 1e-6 (Σ|Δp|/Σp per iteration), tangential 1e-5 (friction-law
            // residual / μ pmax): the answers agree to a few times that.
            assert!(
                errs[0] < 2e-5 && errs[4] < 5e-5,
                "step {k}, {name}: Fn {} vs {}, pmax {} vs {}",
                s.fn_,
                reference.fn_,
                s.pmax,
                reference.pmax
            );
            assert!(
                errs[1] < 1e-4 && errs[2] < 1e-4 && errs[3] < 2e-4,
                "step {k}, {name}: Fx {} vs {}, Fy {} vs {}, Mz {} vs {} (errors {errs:?})",
                s.fx,
                reference.fx,
                s.fy,
                reference.fy,
                s.mz,
                reference.mz
            );
            assert!(
                s.n_contact.abs_diff(reference.n_contact) <= 1,
                "step {k}, {name}: {} elements in contact vs {}",
                s.n_contact,
                reference.n_contact
            );
        }
    }
    println!(
        "worst errors (Fn, Fx/μFn, Fy/μFn, Mz/(μFn a), pmax): {worst:?}; iterations (normal + tangential, smooth steps): extrapolated {it_extrap}, last solution {it_plain}"
    );
    assert_eq!(extrap.fallbacks + plain.fallbacks, 0, "no march fallback");
    assert!(
        it_extrap < it_plain,
        "the extrapolated start takes {it_extrap} iterations, the last solution {it_plain}"
    );
}
