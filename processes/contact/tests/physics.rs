//! BEM contact against published and analytic results: Hertz (Johnson 1985 §4.2), Carter's
//! 2-D rolling solution (Carter 1926; Johnson 1985 §8.2), Kalker's linear creep coefficients
//! (Kalker 1967/1990 table), full sliding, the leading-edge adhesion of steady rolling, solver
//! and element agreement, and the bad-input contract. Run with `cargo test -p railcosim-contact
//! --release`; `-- --nocapture` prints the measured errors.

use railcosim_contact::bem::*;
use railcosim_contact::creep_coefficients::CreepCoefficients;
use railcosim_contact::fastsim::fastsim;
use railcosim_contact::grid::Grid;
use railcosim_contact::hertz::{Hertz, KalkerCoefficients};
use railcosim_contact::influence::{Element, Kernel};
use railcosim_contact::normal::*;
use railcosim_contact::tangential::*;

const G: f64 = 81e9;
const NU: f64 = 0.3;

fn settings(solver: Solver, element: Element) -> BemSettings {
    BemSettings {
        shear_modulus: G,
        poisson: NU,
        element,
        solver,
        normal_control: SolverControl {
            tol: 1e-9,
            max_iter: 3000,
        },
        tangential_control: SolverControl {
            tol: 1e-7,
            max_iter: 3000,
        },
        crop: true,
    }
}

/// Semi-axes from the pressure's second moments: for Hertz, ⟨x²⟩_p = a²/5.
fn moment_axes(s: &PatchSolution) -> (f64, f64) {
    let g = s.grid;
    let (mut w, mut xx, mut yy) = (0.0, 0.0, 0.0);
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let p = s.pressure[g.index(ix, iy)];
            let (x, y) = g.centre(ix, iy);
            w += p;
            xx += p * x * x;
            yy += p * y * y;
        }
    }
    ((5.0 * xx / w).sqrt(), (5.0 * yy / w).sqrt())
}

fn solve_quadric(
    ac: f64,
    bc: f64,
    f: f64,
    da: f64,
    margin: f64,
    solver: Solver,
    element: Element,
    creep: Creepage,
    mu: f64,
) -> (PatchSolution, Hertz) {
    let h = Hertz::new(ac, bc, f, G, NU).unwrap();
    let grid = centred_grid(margin * h.a, margin * h.b, da).unwrap();
    let gap = quadric_gap(ac, bc, grid);
    let mut b = BemContact::new(settings(solver, element)).unwrap();
    let s = b.solve(&gap, NormalSpec::Force(f), creep, 30.0, mu).unwrap();
    (s, h)
}

/// B/A giving the Hertz ratio a/b = r (bisection on the Hertz solution).
fn curvature_for_ratio(r: f64) -> f64 {
    let (mut lo, mut hi) = (1e-3f64, 1e3f64);
    for _ in 0..100 {
        let mid = (lo * hi).sqrt();
        let h = Hertz::new(1.0, mid, 1e4, G, NU).unwrap();
        // a/b grows with B/A.
        if h.a / h.b < r { lo = mid } else { hi = mid }
    }
    (lo * hi).sqrt()
}

#[test]
fn hertz_circular_and_elliptic_within_two_percent() {
    let f = 50e3;
    for r in [1.0, 0.2, 0.5, 2.0, 5.0] {
        let bc = curvature_for_ratio(r);
        let h = Hertz::new(1.0, bc, f, G, NU).unwrap();
        // 14 elements on the shorter semi-axis.
        let da = h.a.min(h.b) / 14.0;
        let (s, h) = solve_quadric(
            1.0,
            bc,
            f,
            da,
            1.15,
            Solver::Fast,
            Element::Constant,
            Creepage::default(),
            0.3,
        );
        let (a, b) = moment_axes(&s);
        let ea = (a - h.a) / h.a;
        let eb = (b - h.b) / h.b;
        let ep = (s.pmax - h.p0) / h.p0;
        let ed = (s.approach - h.approach) / h.approach;
        println!(
            "Hertz a/b = {:.2}: grid {}x{}, errors a {:+.3} %, b {:+.3} %, p0 {:+.3} %, approach {:+.3} %",
            h.a / h.b,
            s.grid.nx,
            s.grid.ny,
            100.0 * ea,
            100.0 * eb,
            100.0 * ep,
            100.0 * ed
        );
        assert!((h.a / h.b - r).abs() < 1e-3 * r);
        for (name, e) in [("a", ea), ("b", eb), ("p0", ep), ("approach", ed)] {
            assert!(e.abs() < 0.02, "a/b = {r}: {name} off by {:.3} %", 100.0 * e);
        }
        assert!((s.fn_ - f).abs() < 1e-6 * f);
    }
}

#[test]
fn hertz_convergence_order_in_da() {
    // Circular contact; approach error at a/da = 4, 8, 16.
    let f = 50e3;
    let h = Hertz::new(1.0, 1.0, f, G, NU).unwrap();
    let mut errs = Vec::new();
    for n in [4.0, 8.0, 16.0] {
        let (s, _) = solve_quadric(
            1.0,
            1.0,
            f,
            h.a / n,
            1.2,
            Solver::Fast,
            Element::Constant,
            Creepage::default(),
            0.3,
        );
        let (a, _) = moment_axes(&s);
        errs.push(
            ((s.approach - h.approach) / h.approach)
                .abs()
                .max(((a - h.a) / h.a).abs()),
        );
    }
    let o1 = (errs[0] / errs[1]).log2();
    let o2 = (errs[1] / errs[2]).log2();
    println!(
        "Hertz convergence: errors {:?}, observed orders {:.2}, {:.2}",
        errs, o1, o2
    );
    assert!(errs[2] < errs[1] && errs[1] < errs[0]);
    assert!(o2 > 1.0, "convergence order {o2:.2} below 1");
}

#[test]
fn bilinear_and_constant_elements_converge_to_the_same_answer() {
    let f = 50e3;
    let h = Hertz::new(1.0, 1.0, f, G, NU).unwrap();
    let mut diffs = Vec::new();
    for n in [5.0, 10.0, 20.0] {
        let (sc, _) = solve_quadric(
            1.0,
            1.0,
            f,
            h.a / n,
            1.2,
            Solver::Fast,
            Element::Constant,
            Creepage::default(),
            0.3,
        );
        let (sb, _) = solve_quadric(
            1.0,
            1.0,
            f,
            h.a / n,
            1.2,
            Solver::Fast,
            Element::Bilinear,
            Creepage::default(),
            0.3,
        );
        let d = (sc.approach - sb.approach).abs() / h.approach;
        println!(
            "a/da = {n}: approach constant {:+.3} %, bilinear {:+.3} % from Hertz; difference {:.3} %",
            100.0 * (sc.approach / h.approach - 1.0),
            100.0 * (sb.approach / h.approach - 1.0),
            100.0 * d
        );
        diffs.push(d);
    }
    assert!(diffs[2] < diffs[1] && diffs[1] < diffs[0], "{diffs:?}");
    assert!(diffs[2] < 0.01, "{diffs:?}");
}

#[test]
fn gauss_seidel_and_fast_solvers_agree() {
    let f = 40e3;
    let cr = Creepage {
        xi: 4e-4,
        eta: -3e-4,
        phi: 0.2,
    };
    let (a, _) = solve_quadric(1.0, 0.6, f, 0.9e-3, 1.2, Solver::Gs, Element::Constant, cr, 0.3);
    let (b, _) = solve_quadric(1.0, 0.6, f, 0.9e-3, 1.2, Solver::Fast, Element::Constant, cr, 0.3);
    let pmax = a.pmax;
    let dp = a
        .pressure
        .iter()
        .zip(&b.pressure)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / pmax;
    let dt =
        a.tx.iter()
            .zip(&b.tx)
            .chain(a.ty.iter().zip(&b.ty))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            / (0.3 * pmax);
    println!(
        "GS vs fast: max |Δp|/pmax {dp:.2e}, max |Δτ|/(μ pmax) {dt:.2e}, Fx {} vs {}, Fy {} vs {}",
        a.fx, b.fx, a.fy, b.fy
    );
    assert!(dp < 1e-5 && dt < 1e-4, "{dp:e} {dt:e}");
    assert!((a.approach - b.approach).abs() < 1e-6 * a.approach);
    assert_eq!(a.state, b.state);
}

#[test]
fn full_sliding_and_zero_creepage() {
    let f = 40e3;
    let mu = 0.3;
    let (s, _) = solve_quadric(
        1.0,
        0.6,
        f,
        0.9e-3,
        1.2,
        Solver::Fast,
        Element::Constant,
        Creepage {
            xi: 0.05,
            eta: 0.02,
            phi: 0.0,
        },
        mu,
    );
    let ft = s.fx.hypot(s.fy);
    println!(
        "full sliding: |F|/(mu Fn) = {:.6}, slip {} of {}",
        ft / (mu * s.fn_),
        s.n_slip,
        s.n_contact
    );
    assert_eq!(s.n_slip, s.n_contact);
    assert!((ft / (mu * s.fn_) - 1.0).abs() < 1e-4);
    // Force opposes the creepage.
    assert!((s.fy / s.fx - 0.4).abs() < 1e-3 && s.fx < 0.0);
    let (z, _) = solve_quadric(
        1.0,
        0.6,
        f,
        0.9e-3,
        1.2,
        Solver::Fast,
        Element::Constant,
        Creepage::default(),
        mu,
    );
    assert!(z.fx.abs() < 1e-9 * f && z.fy.abs() < 1e-9 * f && z.mz.abs() < 1e-9 * f && z.power == 0.0);
}

#[test]
fn linear_creep_coefficients_against_kalker() {
    // Circular contact, ν = 0.3: small creepages give forces linear in the creepages.
    let f = 50e3;
    let h = Hertz::new(1.0, 1.0, f, G, NU).unwrap();
    let da = h.a / 12.0;
    let k = KalkerCoefficients::new(h.a, h.b, NU);
    let gab = G * h.a * h.b;
    let mut c = [0.0; 3];
    for (j, cr) in [
        Creepage {
            xi: 1e-5,
            ..Default::default()
        },
        Creepage {
            eta: 1e-5,
            ..Default::default()
        },
        Creepage {
            phi: 1e-3,
            ..Default::default()
        },
    ]
    .into_iter()
    .enumerate()
    {
        let (s1, _) = solve_quadric(1.0, 1.0, f, da, 1.2, Solver::Fast, Element::Constant, cr, 0.3);
        let cr2 = Creepage {
            xi: 2.0 * cr.xi,
            eta: 2.0 * cr.eta,
            phi: 2.0 * cr.phi,
        };
        let (s2, _) = solve_quadric(1.0, 1.0, f, da, 1.2, Solver::Fast, Element::Constant, cr2, 0.3);
        let (f1, f2) = if j == 0 { (s1.fx, s2.fx) } else { (s1.fy, s2.fy) };
        assert!((f2 / f1 - 2.0).abs() < 0.02, "not linear: {f1} {f2}");
        c[j] = match j {
            0 => -f1 / (gab * cr.xi),
            1 => -f1 / (gab * cr.eta),
            _ => -f1 / (G * (h.a * h.b).powf(1.5) * cr.phi),
        };
    }
    println!(
        "linear creep, circle, nu = 0.3: BEM C11 {:.3} (Kalker {:.3}, {:+.1} %), C22 {:.3} (Kalker {:.3}, {:+.1} %), C23 {:.3} (Kalker {:.3}, {:+.1} %)",
        c[0],
        k.c11,
        100.0 * (c[0] / k.c11 - 1.0),
        c[1],
        k.c22,
        100.0 * (c[1] / k.c22 - 1.0),
        c[2],
        k.c23,
        100.0 * (c[2] / k.c23 - 1.0)
    );
    // Measured (a/da = 12): −0.6, +0.3, +0.1 % (the former scheme: +2.8, +4.1, +1.8 %).
    assert!((c[0] / k.c11 - 1.0).abs() < 0.015);
    assert!((c[1] / k.c22 - 1.0).abs() < 0.015);
    assert!((c[2] / k.c23 - 1.0).abs() < 0.015);
}

#[test]
fn adhesion_at_leading_edge_slip_at_trailing_edge() {
    let f = 50e3;
    let (s, h) = solve_quadric(
        1.0,
        1.0,
        f,
        0.6e-3,
        1.2,
        Solver::Fast,
        Element::Constant,
        Creepage {
            xi: 5e-4,
            ..Default::default()
        },
        0.3,
    );
    let g = s.grid;
    let iy = g.ny / 2;
    let row: Vec<(usize, ElementState)> = (0..g.nx)
        .map(|ix| (ix, s.state[g.index(ix, iy)]))
        .filter(|(_, st)| *st != ElementState::Exterior)
        .collect();
    let lead = row.last().unwrap().1;
    let trail = row.first().unwrap().1;
    let mean_x = |want: ElementState| {
        let v: Vec<f64> = (0..g.len())
            .filter(|&i| s.state[i] == want)
            .map(|i| g.centre(i % g.nx, i / g.nx).0)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (xa, xs) = (mean_x(ElementState::Adhesion), mean_x(ElementState::Slip));
    println!(
        "centre row: leading {:?}, trailing {:?}; mean x adhesion {:.2} mm, slip {:.2} mm (a = {:.2} mm)",
        lead,
        trail,
        xa * 1e3,
        xs * 1e3,
        h.a * 1e3
    );
    assert_eq!(lead, ElementState::Adhesion);
    assert_eq!(trail, ElementState::Slip);
    assert!(xa > 0.0 && xs < xa);
    // Traction magnitude grows from the leading edge backwards in adhesion.
    let t: Vec<f64> = row.iter().map(|&(ix, _)| s.tx[g.index(ix, iy)].abs()).collect();
    assert!(t[t.len() - 1] < t[t.len() / 2]);
}

/// Centre-strip Fx/(mu N) of a long contact (gap A x² only, 24 mm long, rigid overlap ±9 mm
/// across) at the given ξ/ξc, with ξc = mu a/R from the strip's own 2-D Hertz half-width
/// a² = 4NR/(πE*), R = 1/(2A).
fn carter_ratios(da: f64, fracs: &[f64]) -> (Vec<f64>, f64) {
    carter_ratios_len(da, 24.0e-3, fracs)
}

fn carter_ratios_len(da: f64, hy: f64, fracs: &[f64]) -> (Vec<f64>, f64) {
    let ac = 1.0;
    let r = 0.5 / ac;
    let mu = 0.3;
    let hx = 10.0e-3;
    let grid = centred_grid(hx, hy, da).unwrap();
    let mut gap = quadric_gap(ac, 0.0, grid);
    let delta = ac * 9.0e-3f64.powi(2);
    gap.gap.iter_mut().for_each(|g| *g -= delta);
    let k = Kernel::new(&grid, Element::Constant, G, NU);
    let mut nf = NormalFft::new(&k);
    let mut p = Vec::new();
    nf.solve(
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
    let mut tf = TangFft::new(&k);
    let estar = G / (1.0 - NU);
    let iy = grid.ny / 2;
    let n_line: f64 = (0..grid.nx).map(|ix| p[grid.index(ix, iy)] * da).sum();
    let a2d = (4.0 * n_line * r / (std::f64::consts::PI * estar)).sqrt();
    let xic = mu * a2d / r;
    // Half-width from the pressure's second moment along x (⟨x²⟩ = a²/4 for p ∝ √(1 − x²/a²)).
    let (mut w0, mut w2) = (0.0, 0.0);
    for ix in 0..grid.nx {
        let x = grid.centre(ix, iy).0;
        w0 += p[grid.index(ix, iy)];
        w2 += p[grid.index(ix, iy)] * x * x;
    }
    println!(
        "da {:.2} mm: a from 2-D Hertz {:.3} mm, from the pressure moment {:.3} mm; row 1/4: N ratio {:.4}",
        da * 1e3,
        a2d * 1e3,
        (4.0 * w2 / w0).sqrt() * 1e3,
        (0..grid.nx).map(|ix| p[grid.index(ix, grid.ny / 4)]).sum::<f64>() * da / n_line
    );
    let mut out = Vec::new();
    for &frac in fracs {
        let roll = Rolling {
            creep: Creepage {
                xi: frac * xic,
                ..Default::default()
            },
            speed: 30.0,
            mu,
            slip_offset: None,
        };
        let s = tf
            .solve(
                &k,
                &p,
                &roll,
                SolverControl {
                    tol: 1e-6,
                    max_iter: 6000,
                },
                None,
            )
            .unwrap();
        let fx_line: f64 = (0..grid.nx).map(|ix| s.tx[grid.index(ix, iy)] * da).sum();
        out.push(-fx_line / (mu * n_line));
    }
    (out, a2d)
}

#[test]
fn carter_two_dimensional_rolling() {
    // Carter (1926): Fx/(mu N) = 1 − (1 − |ξ|/ξc)², on the centre strip of a 48 mm long line
    // contact with a = 4.6 mm, da = 0.35 mm (a/da = 13). Measured: −0.38, −0.36, −0.30,
    // −0.13 % at ξ/ξc = 0.2, 0.4, 0.6, 0.9; the same within ±0.15 % from da = 0.15 to 0.9 mm
    // and for any position of the edges on the grid (the former scheme: +2.1..2.5 % here,
    // −0.3..+3.5 % depending on where the edge fell), so the remaining −0.3 % is the 3-D strip
    // against the 2-D theory, not the discretisation. `carter_strip_length_study` (ignored)
    // varies da and the strip length.
    let fracs = [0.2, 0.4, 0.6, 0.9];
    let (r1, a1) = carter_ratios(0.35e-3, &fracs);
    let mut worst: f64 = 0.0;
    for (j, &frac) in fracs.iter().enumerate() {
        let carter = 1.0 - (1.0 - frac).powi(2);
        let e1 = r1[j] / carter - 1.0;
        println!(
            "Carter xi/xic = {frac}: Carter {carter:.4}, BEM {:.4}, error {:+.2} %, a = {:.2} mm",
            r1[j],
            100.0 * e1,
            a1 * 1e3
        );
        worst = worst.max(e1.abs());
    }
    assert!(worst < 0.005, "Carter error {:.2} %", 100.0 * worst);
}

#[test]
fn frictional_power_balances_creep_work() {
    // Steady state: the dissipated power equals the work rate of the creep forces,
    // −V (Fx ξ + Fy η + Mz φ), up to the numerical dissipation of the one-sided
    // previous-particle difference, O(da); the gap must shrink with da. Measured: 2.4 % at
    // 0.8 mm, 1.1 % at 0.4 mm (the former scheme, rigid slip at the element centre and no
    // leading-edge term: 25 % and 14 %).
    let f = 50e3;
    let cr = Creepage {
        xi: 3e-4,
        eta: 2e-4,
        phi: 0.3,
    };
    let mut errs = Vec::new();
    for da in [0.8e-3, 0.4e-3] {
        let (s, _) = solve_quadric(1.0, 0.7, f, da, 1.2, Solver::Fast, Element::Constant, cr, 0.3);
        let work = -30.0 * (s.fx * cr.xi + s.fy * cr.eta + s.mz * cr.phi);
        println!(
            "da {:.2} mm: power {:.3} W, creep work {:.3} W",
            da * 1e3,
            s.power,
            work
        );
        assert!(s.power > 0.0 && s.power < work);
        errs.push(1.0 - s.power / work);
    }
    assert!(errs[0] < 0.05 && errs[1] < 0.7 * errs[0], "{errs:?}");
}

/// FASTSIM's longitudinal creep-force curve against the published saturation law of Vermeulen
/// & Johnson (1964, J. Appl. Mech. 31) as written by Shen, Hedrick & Elkins (1983, VSD 12
/// suppl.): F/(μN) = u − u²/3 + u³/27 for u < 3 and 1 beyond, u = G a b C11 |ξ| / (μ N) — and
/// against the BEM (Kalker's exact theory, itself checked against Carter and Kalker's table
/// above). FASTSIM's flexibility L1 is defined from C11, so its initial slope is not a test;
/// the curve's shape and the limit of full sliding are.
#[test]
fn fastsim_creep_force_curve_against_vermeulen_johnson_and_the_bem() {
    let (f, mu) = (50e3, 0.3);
    let h = Hertz::new(1.0, 0.5, f, G, NU).unwrap();
    let k = KalkerCoefficients::new(h.a, h.b, NU);
    let xi_of = |u: f64| u * mu * f / (G * h.a * h.b * k.c11);
    let vj = |u: f64| {
        if u < 3.0 {
            u - u * u / 3.0 + u * u * u / 27.0
        } else {
            1.0
        }
    };
    let mut worst: f64 = 0.0;
    for u in [0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0] {
        let cr = Creepage {
            xi: xi_of(u),
            ..Default::default()
        };
        let fs = fastsim(&h, G, NU, cr, 30.0, mu, 100, 100).unwrap();
        let r = -fs.fx / (mu * f);
        eprintln!("u = {u}: FASTSIM F/(mu N) {r:.4}, Vermeulen-Johnson {:.4}", vj(u));
        worst = worst.max((r - vj(u)).abs());
        // Full sliding beyond u = 3 in both.
        if u >= 4.0 {
            assert!((r - 1.0).abs() < 2e-3, "u = {u}: {r}");
        }
    }
    eprintln!("FASTSIM vs Vermeulen-Johnson: largest difference {worst:.4} of mu N");
    // Measured: 0.0064 μN at most (u = 2).
    assert!(worst < 0.01, "FASTSIM departs from Vermeulen-Johnson by {worst} mu N");
    // Against the BEM at u = 1 (the curve's knee, ξ = 1e-3 order).
    let cr = Creepage {
        xi: xi_of(1.0),
        ..Default::default()
    };
    let fs = fastsim(&h, G, NU, cr, 30.0, mu, 60, 60).unwrap();
    let (s, _) = solve_quadric(
        1.0,
        0.5,
        f,
        h.a.min(h.b) / 10.0,
        1.2,
        Solver::Fast,
        Element::Constant,
        cr,
        mu,
    );
    eprintln!(
        "u = 1: FASTSIM Fx {:.0} N, BEM Fx {:.0} N, ratio {:.4}",
        fs.fx,
        s.fx,
        fs.fx / s.fx
    );
    // FASTSIM carries a few per cent less than the exact theory at the knee: measured 0.981
    // against the second-order BEM (0.961 against the BEM before its first-order term in the
    // element size was removed, which overestimated Fx by about 2 % at this grid).
    assert!((fs.fx / s.fx - 0.98).abs() < 0.015, "FASTSIM / BEM {}", fs.fx / s.fx);
}

#[test]
fn bad_input_is_reported() {
    assert!(matches!(centred_grid(1e-3, 1e-3, 0.0), Err(ContactError::BadInput(_))));
    assert!(matches!(
        centred_grid(1e-3, 1e-3, -1e-4),
        Err(ContactError::BadInput(_))
    ));
    let mut s = settings(Solver::Fast, Element::Constant);
    s.shear_modulus = 0.0;
    assert!(BemContact::new(s).is_err());
    let mut s = settings(Solver::Fast, Element::Constant);
    s.poisson = 0.5;
    assert!(BemContact::new(s).is_err());
    s.poisson = -0.1;
    assert!(BemContact::new(s).is_err());
    let grid = centred_grid(8e-3, 8e-3, 1e-3).unwrap();
    let gap = quadric_gap(1.0, 1.0, grid);
    let mut b = BemContact::new(settings(Solver::Fast, Element::Constant)).unwrap();
    assert!(matches!(
        b.solve(&gap, NormalSpec::Force(0.0), Creepage::default(), 30.0, 0.3),
        Err(ContactError::BadInput(_))
    ));
    assert!(matches!(
        b.solve(&gap, NormalSpec::Force(-5.0), Creepage::default(), 30.0, 0.3),
        Err(ContactError::BadInput(_))
    ));
    assert!(matches!(
        b.solve(&gap, NormalSpec::Force(1e4), Creepage::default(), 30.0, -0.1),
        Err(ContactError::BadInput(_))
    ));
    // Separation under a prescribed approach: zero force, not an error.
    let s = b
        .solve(
            &gap,
            NormalSpec::Approach(-1e-5),
            Creepage {
                xi: 1e-3,
                ..Default::default()
            },
            30.0,
            0.3,
        )
        .unwrap();
    assert_eq!(s.fn_, 0.0);
    assert_eq!(s.fx, 0.0);
    assert_eq!(s.n_contact, 0);
    // Grid too small: 100 kN on a circle of R 0.5 m gives a ≈ 7 mm > 4 mm grid half-width.
    let small = centred_grid(4e-3, 4e-3, 1e-3).unwrap();
    let gap = quadric_gap(1.0, 1.0, small);
    let e = b
        .solve(&gap, NormalSpec::Force(1e5), Creepage::default(), 30.0, 0.3)
        .unwrap_err();
    println!("{e}");
    assert!(matches!(e, ContactError::GridTooSmall { .. }));
    // Not converging: the residual and the iteration count are reported.
    let mut s = settings(Solver::Fast, Element::Constant);
    s.normal_control.max_iter = 2;
    let mut b = BemContact::new(s).unwrap();
    let gap = quadric_gap(1.0, 1.0, grid);
    match b.solve(&gap, NormalSpec::Force(1e4), Creepage::default(), 30.0, 0.3) {
        Err(ContactError::NotConverged {
            iterations, residual, ..
        }) => assert!(iterations == 2 && residual > 0.0),
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn kernel_is_symmetric_and_positive() {
    let grid = Grid {
        nx: 6,
        ny: 5,
        dx: 1e-3,
        dy: 0.8e-3,
        x0: 0.0,
        y0: 0.0,
    };
    for e in [Element::Constant, Element::Bilinear] {
        let k = Kernel::new(&grid, e, G, NU);
        for oy in -4..=4isize {
            for ox in -5..=5isize {
                let a = k.at(ox, oy);
                let b = k.at(-ox, -oy);
                assert!((k.zz[a] - k.zz[b]).abs() < 1e-12 * k.zz[a]);
                assert!(k.zz[a] > 0.0 && k.xx[a] > 0.0 && k.yy[a] > 0.0);
                // xy odd in each offset separately.
                assert!((k.xy[a] + k.xy[k.at(-ox, oy)]).abs() < 1e-9 * k.xx[a]);
            }
        }
    }
}

#[test]
fn warm_start_follows_a_moving_and_resizing_grid() {
    // The geometry's patch grid moves with the contact point and changes size; the warm start
    // is carried over by position. Same physical problem on a shifted, larger grid: the warm
    // solve needs few iterations and equals the cold one.
    let f = 50e3;
    let cr = Creepage {
        xi: 2e-4,
        eta: 0.0,
        phi: 0.1,
    };
    let h = Hertz::new(1.0, 0.6, f, G, NU).unwrap();
    let da = 0.8e-3;
    let g1 = centred_grid(1.2 * h.a, 1.2 * h.b, da).unwrap();
    let g2 = Grid {
        nx: g1.nx + 3,
        ny: g1.ny + 2,
        x0: g1.x0 - 2.0 * da,
        y0: g1.y0 - da,
        ..g1
    };
    let mut b = BemContact::new(settings(Solver::Fast, Element::Constant)).unwrap();
    let s1 = b
        .solve(&quadric_gap(1.0, 0.6, g1), NormalSpec::Force(f), cr, 30.0, 0.3)
        .unwrap();
    let s2 = b
        .solve(&quadric_gap(1.0, 0.6, g2), NormalSpec::Force(f), cr, 30.0, 0.3)
        .unwrap();
    let mut c = BemContact::new(settings(Solver::Fast, Element::Constant)).unwrap();
    let s3 = c
        .solve(&quadric_gap(1.0, 0.6, g2), NormalSpec::Force(f), cr, 30.0, 0.3)
        .unwrap();
    println!(
        "moved grid: cold iterations {} + {}, warm {} + {}",
        s3.normal_iterations, s3.tangential_iterations, s2.normal_iterations, s2.tangential_iterations
    );
    assert!(s2.normal_iterations + s2.tangential_iterations < (s3.normal_iterations + s3.tangential_iterations) / 2);
    assert!((s2.fx - s3.fx).abs() < 1e-4 * s3.fx.abs() && (s2.fy - s3.fy).abs() < 1e-4 * s3.fx.abs());
    assert!((s1.fx - s3.fx).abs() < 1e-4 * s3.fx.abs());
}

#[test]
#[ignore]
fn carter_strip_length_study() {
    let fracs = [0.2, 0.4, 0.6, 0.9];
    let cases: Vec<(f64, f64)> = match std::env::var("CARTER_DA_MM") {
        Ok(v) => vec![(v.parse::<f64>().unwrap_or(0.7) * 1e-3, 24.0e-3)],
        Err(_) => vec![(0.7e-3, 24.0e-3), (0.7e-3, 48.0e-3), (0.7e-3, 96.0e-3)],
    };
    for (da, hy) in cases {
        let (r, a) = carter_ratios_len(da, hy, &fracs);
        let e: Vec<String> = fracs
            .iter()
            .zip(&r)
            .map(|(f, v)| format!("{:+.2} %", 100.0 * (v / (1.0 - (1.0 - f).powi(2)) - 1.0)))
            .collect();
        println!(
            "da {:.1} mm, strip ±{:.0} mm, a {:.2} mm: errors {:?}",
            da * 1e3,
            hy * 1e3,
            a * 1e3,
            e
        );
    }
}

/// Kalker's linear-theory coefficients C11, C22, C23, C33 measured with the BEM: semi-axis
/// ratio a/b (Hertz), ν = 0.25 (a column of Kalker's table, no interpolation in ν), `n`
/// elements on the shorter semi-axis, creepages small enough for full adhesion.
fn bem_kalker(a_over_b: f64, n: f64) -> ([f64; 4], Hertz) {
    let nu = 0.25;
    let f = 50e3;
    let bc = curvature_for_ratio(a_over_b);
    let h = Hertz::new(1.0, bc, f, G, nu).unwrap();
    let da = h.a.min(h.b) / n;
    let grid = centred_grid(1.15 * h.a, 1.15 * h.b, da).unwrap();
    let gap = quadric_gap(1.0, bc, grid);
    let mut b = BemContact::new(BemSettings {
        poisson: nu,
        ..settings(Solver::Fast, Element::Constant)
    })
    .unwrap();
    let c = (h.a * h.b).sqrt();
    // ξ = η = 1e-6 and φ c = 1e-6: far from saturation (ξc ≈ μ a / R ≈ 4e-3).
    let k = CreepCoefficients::measure(&mut b, &gap, NormalSpec::Force(f), c, 30.0, 0.3).unwrap();
    assert_eq!(k.n_slip, 0, "not in full adhesion");
    // Referred to the Hertz ellipse itself (πab): the leading-edge term of the rolling scheme
    // makes the forces independent of how the element edges fall on the ellipse (the former
    // first-order scheme tracked the staircase area and was referred to it instead).
    ([k.c11, k.c22, k.c23, k.c33], h)
}

#[test]
fn kalker_table_against_the_bem() {
    // The BEM's linear creep coefficients (12 elements on the shorter semi-axis, referred to
    // the Hertz ellipse) against the table entries for ν = 0.25 in five rows of both blocks:
    // a transcription error of more than a few per cent in any of these 20 entries fails here,
    // whatever source the table was copied from (one public copy has C23 = 1.15 instead of
    // 1.25 at a/b = 0.8, ν = 0.25: 8 %). Measured: C11 within 0.94 %, C22 0.89 %, C23 0.30 %,
    // C33 1.56 % (the former first-order scheme, referred to the staircase area: C33 +7.8 % at
    // a/b = 2).
    let names = ["C11", "C22", "C23", "C33"];
    for r in [1.0, 0.5, 0.2, 0.8, 2.0] {
        let (c, h) = bem_kalker(r, 12.0);
        let k = KalkerCoefficients::new(h.a, h.b, 0.25);
        let table = [k.c11, k.c22, k.c23, k.c33];
        let e: Vec<f64> = (0..4).map(|j| c[j] / table[j] - 1.0).collect();
        println!(
            "Kalker a/b = {:.2}, nu = 0.25: BEM C11 {:.3} C22 {:.3} C23 {:.3} C33 {:.3}; table {:.3} {:.3} {:.3} {:.3}; \
             {:+.2} {:+.2} {:+.2} {:+.2} %",
            h.a / h.b,
            c[0],
            c[1],
            c[2],
            c[3],
            table[0],
            table[1],
            table[2],
            table[3],
            100.0 * e[0],
            100.0 * e[1],
            100.0 * e[2],
            100.0 * e[3]
        );
        let tol = [0.015, 0.015, 0.01, 0.025];
        for j in 0..4 {
            assert!(
                e[j].abs() < tol[j],
                "a/b = {r}: {} off by {:.2} %",
                names[j],
                100.0 * e[j]
            );
        }
    }
}

/// Solving on the window that can be in contact (crop) gives the solution of the whole
/// potential area: prescribed approach (window from the rigid overlap), and prescribed force
/// with a warm start whose load jumps (the window from the previous approach is too small and
/// must be enlarged).
#[test]
fn cropped_window_gives_the_same_solution() {
    let cr = Creepage {
        xi: 1e-4,
        eta: -5e-5,
        phi: 0.1,
    };
    let da = 0.8e-3;
    let h = Hertz::new(1.0, 0.3, 80e3, G, NU).unwrap();
    let grid = centred_grid(2.0 * h.a, 2.0 * h.b, da).unwrap();
    let gap = quadric_gap(1.0, 0.3, grid);
    let uncropped = BemSettings {
        crop: false,
        ..settings(Solver::Fast, Element::Constant)
    };
    let cmp = |a: &PatchSolution, b: &PatchSolution| {
        let dp = a
            .pressure
            .iter()
            .zip(&b.pressure)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            / b.pmax;
        let dt =
            a.tx.iter()
                .zip(&b.tx)
                .chain(a.ty.iter().zip(&b.ty))
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
                / (0.3 * b.pmax);
        assert!(dp < 1e-7 && dt < 1e-5, "{dp:e} {dt:e}");
        assert_eq!(a.state, b.state);
        assert!((a.fn_ - b.fn_).abs() < 1e-7 * b.fn_);
    };
    // Prescribed approach.
    let d = 0.8 * h.approach;
    let mut c = BemContact::new(settings(Solver::Fast, Element::Constant)).unwrap();
    let a = c.solve(&gap, NormalSpec::Approach(d), cr, 30.0, 0.3).unwrap();
    let b = BemContact::new(uncropped)
        .unwrap()
        .solve(&gap, NormalSpec::Approach(d), cr, 30.0, 0.3)
        .unwrap();
    assert!(
        10 * a.solved_grid.len() < 7 * grid.len(),
        "{:?} of {:?}",
        a.solved_grid,
        grid
    );
    cmp(&a, &b);
    // Prescribed force, warm: 20 kN then 80 kN.
    let mut c = BemContact::new(settings(Solver::Fast, Element::Constant)).unwrap();
    c.solve(&gap, NormalSpec::Force(20e3), cr, 30.0, 0.3).unwrap();
    let a = c.solve(&gap, NormalSpec::Force(80e3), cr, 30.0, 0.3).unwrap();
    let b = BemContact::new(uncropped)
        .unwrap()
        .solve(&gap, NormalSpec::Force(80e3), cr, 30.0, 0.3)
        .unwrap();
    assert!(a.solved_grid.len() < grid.len(), "{:?}", a.solved_grid);
    cmp(&a, &b);
}

/// The fast tangential solver converges by itself (no fallback, residual of the friction law
/// below the tolerance) for small creepages, where the relaxed sweeps alone took hundreds of
/// sweeps (and the march), and agrees with the Gauss–Seidel baseline.
#[test]
fn fast_tangential_converges_for_small_creepage() {
    for (ac, bc, da) in [(1.0, 0.6, 0.6e-3), (1.0, 5.0, 0.5e-3), (1.0869565, 0.1036, 0.75e-3)] {
        let f = 56e3;
        let h = Hertz::new(ac, bc, f, G, NU).unwrap();
        let grid = centred_grid(1.2 * h.a, 1.2 * h.b, da).unwrap();
        let gap = quadric_gap(ac, bc, grid);
        let k = Kernel::new(&grid, Element::Constant, G, NU);
        let mut nf = NormalFft::new(&k);
        let mut p = Vec::new();
        let ctl = SolverControl {
            tol: 1e-10,
            max_iter: 2000,
        };
        let ns = nf
            .solve(grid.element_area(), &gap.gap, NormalSpec::Force(f), ctl, &mut p)
            .unwrap();
        for xi in [1e-5, 1e-4, 1e-3] {
            let roll = Rolling {
                creep: Creepage { xi, eta: 0.0, phi: 0.0 },
                speed: 30.0,
                mu: 0.3,
                slip_offset: None,
            };
            let tctl = SolverControl {
                tol: 1e-7,
                max_iter: 3000,
            };
            let mut tf = TangFft::new(&k);
            let t0 = std::time::Instant::now();
            let fast = tf.solve(&k, &ns.pressure, &roll, tctl, None);
            let dt = t0.elapsed();
            // Reference: the Gauss–Seidel baseline converged far below the fast solver's tolerance.
            let gctl = SolverControl {
                tol: 1e-10,
                max_iter: 20000,
            };
            let gs = TangGs::new(&k).solve(&k, &ns.pressure, &roll, gctl, None).unwrap();
            match fast {
                Ok(fast) => {
                    let d = fast
                        .tx
                        .iter()
                        .zip(&gs.tx)
                        .chain(fast.ty.iter().zip(&gs.ty))
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                        / (0.3 * ns.pressure.iter().cloned().fold(0.0, f64::max));
                    println!(
                        "A {ac} B {bc} {}x{} xi {xi:e}: fast {} it res {:.1e} ({dt:?}), GS {} it; |Δτ|/(μ pmax) {d:.1e}, Fx {} vs {}",
                        grid.nx, grid.ny, fast.iterations, fast.residual, gs.iterations, fast.fx, gs.fx
                    );
                    assert!(fast.residual < tctl.tol);
                    assert!(fast.iterations < 100, "{} iterations", fast.iterations);
                    assert!(d < 1e-5, "{d:e}");
                    assert!(((fast.fx - gs.fx) / gs.fx).abs() < 1e-5);
                }
                Err(e) => panic!("A {ac} B {bc} xi {xi:e}: {e}"),
            }
        }
    }
}

/// The case that needed the pseudo-time march before: a long patch (a/b = 5) on a fine grid
/// at ξ = 1e-5 converges with the fast solver alone.
#[test]
fn fast_tangential_long_patch_small_creepage_without_fallback() {
    let bc = curvature_for_ratio(5.0);
    let f = 40e3;
    let h = Hertz::new(1.0, bc, f, G, NU).unwrap();
    let da = h.b / 16.0;
    let grid = centred_grid(1.15 * h.a, 1.15 * h.b, da).unwrap();
    let gap = quadric_gap(1.0, bc, grid);
    let mut b = BemContact::new(settings(Solver::Fast, Element::Constant)).unwrap();
    let cr = Creepage {
        xi: 1e-5,
        eta: 0.0,
        phi: 0.0,
    };
    let t0 = std::time::Instant::now();
    let s = b.solve(&gap, NormalSpec::Force(f), cr, 30.0, 0.3).unwrap();
    println!(
        "a/b 5, {} x {}, xi 1e-5: {} tangential iterations, {:?}, fallbacks {}",
        grid.nx,
        grid.ny,
        s.tangential_iterations,
        t0.elapsed(),
        b.fallbacks
    );
    assert_eq!(b.fallbacks, 0);
    // Linear theory: Fx = −G a b C11 ξ (Kalker); the BEM is within a few per cent of it.
    let c = KalkerCoefficients::new(h.a, h.b, NU);
    let lin = -G * h.a * h.b * c.c11 * cr.xi;
    assert!(((s.fx - lin) / lin).abs() < 0.06, "{} vs {lin}", s.fx);
}

/// The fallback march's budget: run out within the accepted residual, its state is kept and
/// says so (`residual` above the tolerance); above it, or asked for the tolerance itself,
/// `NotConverged`. A kept state's force error is of the order of its residual (the largest
/// traction change of the last pseudo-time step over μ pmax). Measured on this patch, cold
/// start: 800 sweeps 2.2e-2 / force error 2.5e-2, 1600 sweeps 7.9e-5 / 7.2e-5, 3200 sweeps
/// 9.6e-8 / below 1e-15.
#[test]
fn a_march_out_of_budget_is_kept_only_within_the_accepted_residual() {
    let grid = centred_grid(6.0e-3, 6.0e-3, 0.5e-3).unwrap();
    let mut gap = quadric_gap(1.0, 1.0, grid);
    let delta = 4.5e-3f64.powi(2);
    gap.gap.iter_mut().for_each(|g| *g -= delta);
    let k = Kernel::new(&grid, Element::Constant, G, NU);
    let mut p = Vec::new();
    let ctl = |tol: f64, max_iter: usize| SolverControl { tol, max_iter };
    NormalFft::new(&k)
        .solve(
            grid.element_area(),
            &gap.gap,
            NormalSpec::Approach(0.0),
            ctl(1e-9, 2000),
            &mut p,
        )
        .unwrap();
    let roll = Rolling {
        creep: Creepage {
            xi: 1e-3,
            eta: -5e-4,
            phi: 0.3,
        },
        speed: 30.0,
        mu: 0.3,
        slip_offset: None,
    };
    let exact = TangMarch.solve(&k, &p, &roll, ctl(1e-9, 100_000), None).unwrap();
    let ft = exact.fx.hypot(exact.fy);
    // A budget too small for 1e-7: refused at the tolerance, kept at an acceptance of 1e-3.
    let short = ctl(1e-7, 1600);
    let refused = TangMarch.solve(&k, &p, &roll, short, None);
    assert!(matches!(refused, Err(ContactError::NotConverged { .. })), "{refused:?}");
    let kept = TangMarch.solve_accepting(&k, &p, &roll, short, None, 1e-3).unwrap();
    let r = kept.residual;
    assert!((1e-7..1e-3).contains(&r), "residual {r}");
    let err = (kept.fx - exact.fx).hypot(kept.fy - exact.fy) / ft;
    println!("kept after 1600 sweeps: residual {r:.2e}, force error {err:.2e} of |Ft|");
    assert!(err < 10.0 * r, "kept force off by {err} at residual {r}");
    assert!(matches!(
        TangMarch.solve_accepting(&k, &p, &roll, short, None, 0.5 * r),
        Err(ContactError::NotConverged { .. })
    ));
}
