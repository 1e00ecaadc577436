//! Convergence of the steady-rolling tangential BEM in the element size (issue 18): the
//! Hertzian lateral-creepage-plus-spin case of the issue (a = 8 mm, b = 4 mm, Fn = 82 kN,
//! G = 82 GPa, ν = 0.28, μ = 0.3, η = −6.25e-4, φ = 0.625 1/m) at da = a/8 … a/64 with
//! Richardson extrapolation, the small-creepage Kalker coefficients at coarse grids, and Carter's
//! 2-D solution at a/da = 4, 8, 16. Run with `cargo test -p railcosim-contact --release --test
//! convergence -- --nocapture` (about 5 s); the measured figures are in docs/contact-bem.md.

use railcosim_contact::bem::*;
use railcosim_contact::creep_coefficients::CreepCoefficients;
use railcosim_contact::hertz::{Hertz, KalkerCoefficients};
use railcosim_contact::influence::{Element, Kernel};
use railcosim_contact::normal::*;
use railcosim_contact::tangential::*;

/// Relative curvatures giving a = 8 mm, b = 4 mm at 82 kN (Hertz, G = 82 GPa, ν = 0.28).
const AC: f64 = 0.846_419_467_532_807_8;
const BC: f64 = 2.406_161_741_852_433_7;

fn settings(g: f64, nu: f64) -> BemSettings {
    BemSettings {
        shear_modulus: g,
        poisson: nu,
        normal_control: SolverControl {
            tol: 1e-9,
            max_iter: 3000,
        },
        tangential_control: SolverControl {
            tol: 1e-8,
            max_iter: 3000,
        },
        ..Default::default()
    }
}

/// Fy/(μ Fn) and Mz of the lateral + spin case at element size `da`.
fn lateral_spin(da: f64) -> (f64, f64) {
    let (g, nu, f, mu) = (82e9, 0.28, 82e3, 0.3);
    let h = Hertz::new(AC, BC, f, g, nu).unwrap();
    assert!((h.a - 8e-3).abs() < 1e-6 && (h.b - 4e-3).abs() < 1e-6);
    let grid = centred_grid(1.25 * h.a + da, 1.25 * h.b + da, da).unwrap();
    let gap = quadric_gap(AC, BC, grid);
    let mut b = BemContact::new(settings(g, nu)).unwrap();
    let cr = Creepage {
        xi: 0.0,
        eta: -6.25e-4,
        phi: 0.625,
    };
    let s = b.solve(&gap, NormalSpec::Force(f), cr, 30.0, mu).unwrap();
    assert_eq!(b.fallbacks, 0);
    (s.fy / (mu * s.fn_), s.mz)
}

/// Observed order and extrapolated limit from three grids halving the element size.
fn richardson(v: [f64; 3]) -> (f64, f64) {
    let (d1, d2) = (v[0] - v[1], v[1] - v[2]);
    let r = d1 / d2;
    let p = r.abs().log2();
    (p, v[2] - d2 / (r - 1.0))
}

#[test]
fn lateral_spin_converges_at_second_order() {
    // a/8, a/16, a/32, a/64 and the coupled grid 0.75 mm.
    let das = [1.0e-3, 0.5e-3, 0.25e-3, 0.125e-3];
    let v: Vec<(f64, f64)> = das.iter().map(|&d| lateral_spin(d)).collect();
    let c = lateral_spin(0.75e-3);
    for (d, (fy, mz)) in das.iter().zip(&v) {
        println!("da {:.3} mm: Fy/(mu Fn) {fy:+.5}, Mz {mz:+.4} N m", d * 1e3);
    }
    let (pf, lf) = richardson([v[1].0, v[2].0, v[3].0]);
    let (pm, lm) = richardson([v[1].1, v[2].1, v[3].1]);
    let ef = c.0 / lf - 1.0;
    let em = c.1 / lm - 1.0;
    println!("Richardson (a/16, a/32, a/64): Fy order {pf:.2}, limit {lf:+.5}; Mz order {pm:.2}, limit {lm:+.4} N m");
    println!(
        "0.75 mm: Fy {:+.5} ({:+.2} % of the limit; {:+.2} % of a/64), Mz {:+.4} ({:+.2} %; {:+.2} %)",
        c.0,
        100.0 * ef,
        100.0 * (c.0 / v[3].0 - 1.0),
        c.1,
        100.0 * em,
        100.0 * (c.1 / v[3].1 - 1.0)
    );
    assert!(pf > 1.5 && pm > 1.3, "observed orders {pf:.2} {pm:.2}");
    assert!(
        ef.abs() < 0.01 && em.abs() < 0.01,
        "0.75 mm against the limit: {ef:.4} {em:.4}"
    );
    // The acceptance: within 1.5 % (Fy) and 2 % (Mz) of the 0.125 mm value.
    assert!((c.0 / v[3].0 - 1.0).abs() < 0.015 && (c.1 / v[3].1 - 1.0).abs() < 0.02);
}

/// Kalker's C11, C22, C23 (Fy from φ), C32 (Mz from η), C33 with `n` elements on the
/// shorter semi-axis of a Hertz ellipse a/b (ν = 0.25), referred to the ellipse.
fn kalker(bc: f64, n: f64) -> ([f64; 5], Hertz) {
    let (g, nu, f) = (81e9, 0.25, 50e3);
    let h = Hertz::new(1.0, bc, f, g, nu).unwrap();
    let da = h.a.min(h.b) / n;
    let grid = centred_grid(1.15 * h.a, 1.15 * h.b, da).unwrap();
    let gap = quadric_gap(1.0, bc, grid);
    let mut b = BemContact::new(settings(g, nu)).unwrap();
    let c = (h.a * h.b).sqrt();
    let k = CreepCoefficients::measure(&mut b, &gap, NormalSpec::Force(f), c, 30.0, 0.3).unwrap();
    assert_eq!(k.n_slip, 0);
    ([k.c11, k.c22, k.c23, k.c32, k.c33], h)
}

#[test]
fn kalker_coefficients_at_coarse_grids() {
    // Circle and a/b = 2 with 4, 8 and 16 elements on the shorter semi-axis, against the
    // table (three digits) and against each other.
    for bc in [1.0, 4.0] {
        let mut rows = Vec::new();
        for n in [4.0, 8.0, 16.0] {
            let (cf, h) = kalker(bc, n);
            let k = KalkerCoefficients::new(h.a, h.b, 0.25);
            let t = [k.c11, k.c22, k.c23, k.c23, k.c33];
            let e: Vec<f64> = (0..5).map(|j| cf[j] / t[j] - 1.0).collect();
            println!(
                "a/b = {:.2}, {n} elements: C11 {:.3} C22 {:.3} C23 {:.3} C32 {:.3} C33 {:.3}; \
                 {:+.2} {:+.2} {:+.2} {:+.2} {:+.2} % of the table",
                h.a / h.b,
                cf[0],
                cf[1],
                cf[2],
                cf[3],
                cf[4],
                100.0 * e[0],
                100.0 * e[1],
                100.0 * e[2],
                100.0 * e[3],
                100.0 * e[4]
            );
            rows.push(e);
        }
        // 8 elements: C11, C22, C23 within 2.5 % of the table, the moments (C32, C33; the
        // spin moment converges more slowly) within 6 %; 16 elements: all five within 2 %.
        let tol8 = [0.025, 0.025, 0.025, 0.06, 0.06];
        assert!((0..5).all(|j| rows[1][j].abs() < tol8[j]), "{:?}", rows[1]);
        assert!(rows[2].iter().all(|e| e.abs() < 0.02), "{:?}", rows[2]);
    }
}

/// Carter's Fx/(μ N) on the centre strip of a long line contact (a ≈ 4.6 mm) at `da`,
/// relative error at ξ/ξc = 0.3, 0.6.
fn carter(da: f64) -> [f64; 2] {
    let (g, nu, mu) = (81e9, 0.3, 0.3);
    let (ac, r) = (1.0, 0.5);
    let grid = centred_grid(10.0e-3, 24.0e-3, da).unwrap();
    let mut gap = quadric_gap(ac, 0.0, grid);
    gap.gap.iter_mut().for_each(|v| *v -= ac * 9.0e-3f64.powi(2));
    let k = Kernel::new(&grid, Element::Constant, g, nu);
    let mut p = Vec::new();
    NormalFft::new(&k)
        .solve(
            grid.element_area(),
            &gap.gap,
            NormalSpec::Approach(0.0),
            SolverControl {
                tol: 1e-9,
                max_iter: 2000,
            },
            &mut p,
        )
        .unwrap();
    let iy = grid.ny / 2;
    let n_line: f64 = (0..grid.nx).map(|ix| p[grid.index(ix, iy)] * da).sum();
    let a2d = (4.0 * n_line * r / (std::f64::consts::PI * g / (1.0 - nu))).sqrt();
    let xic = mu * a2d / r;
    let mut tf = TangFft::new(&k);
    let mut out = [0.0; 2];
    for (j, frac) in [0.3, 0.6].into_iter().enumerate() {
        let roll = Rolling {
            creep: Creepage {
                xi: frac * xic,
                ..Default::default()
            },
            speed: 30.0,
            mu,
            slip_offset: None,
        };
        let ctl = SolverControl {
            tol: 1e-7,
            max_iter: 3000,
        };
        let s = tf.solve(&k, &p, &roll, ctl, None).unwrap();
        let fx: f64 = (0..grid.nx).map(|ix| s.tx[grid.index(ix, iy)] * da).sum();
        out[j] = -fx / (mu * n_line) / (1.0 - (1.0 - frac) * (1.0 - frac)) - 1.0;
    }
    println!(
        "Carter da {:.3} mm (a/da {:.1}): {:+.2} %, {:+.2} % at xi/xic = 0.3, 0.6",
        da * 1e3,
        a2d / da,
        100.0 * out[0],
        100.0 * out[1]
    );
    out
}

#[test]
fn carter_at_a_over_da_4_8_16() {
    let e: Vec<[f64; 2]> = [1.15e-3, 0.575e-3, 0.2875e-3].iter().map(|&d| carter(d)).collect();
    for v in &e {
        assert!(v.iter().all(|x| x.abs() < 0.006), "{v:?}");
    }
    // Converged: the three grids agree within 0.3 % (the remaining offset is the 3-D strip).
    for j in 0..2 {
        let (lo, hi) = e
            .iter()
            .map(|v| v[j])
            .fold((1.0f64, -1.0f64), |(a, b), x| (a.min(x), b.max(x)));
        assert!(hi - lo < 0.003, "spread {:.4}", hi - lo);
    }
}
