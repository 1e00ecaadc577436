//! Physics tests of the axisymmetric harmonic model against analytic solutions and exact
//! integrals (references named at each test).

use nalgebra::DMatrix;

use super::assembly::{Csr, Harmonic, MassProperties, dot, ring_nodes};
use super::builtin;
use super::element;
use super::mesh::Mesh;
use super::model::ModeSet;
use super::modes;
use super::section::{Region, Section};

fn body(h: f64, regions: Vec<Vec<[f64; 2]>>) -> Section {
    Section::steel(h, regions)
}

fn rect(r0: f64, r1: f64, y0: f64, y1: f64) -> Vec<[f64; 2]> {
    vec![[r0, y0], [r1, y0], [r1, y1], [r0, y1]]
}

fn dense(a: &Csr) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(a.n, a.n);
    for i in 0..a.n {
        for p in a.start[i]..a.start[i + 1] {
            m[(i, a.col[p])] += a.val[p];
        }
    }
    m
}

/// All ω² of K x = ω² M x (dense, ascending), without any rigid-mode removal.
fn dense_eigenvalues(h: &Harmonic) -> Vec<f64> {
    let k = dense(&h.stiffness);
    let m = dense(&h.mass);
    let l = m.cholesky().expect("M positive definite").l();
    let li = l.clone().try_inverse().expect("L invertible");
    let c = &li * k * li.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let mut e: Vec<f64> = c.symmetric_eigen().eigenvalues.iter().copied().collect();
    e.sort_by(f64::total_cmp);
    e
}

fn hz(om2: f64) -> f64 {
    om2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// The rigid-body fields of k = 0 and 1 strain nothing: K v = 0 to rounding.
#[test]
fn rigid_fields_have_no_strain_energy() {
    let s = body(0.02, vec![rect(0.0, 0.05, -0.1, 0.1), rect(0.05, 0.2, -0.02, 0.02)]);
    let mesh = Mesh::new(&s).expect("mesh");
    for k in [0, 1] {
        let h = Harmonic::assemble(&mesh, &s, &[], k, &[]);
        let kmax = h.stiffness.val.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for v in h.rigid(&mesh) {
            let kv = h.stiffness.mul(&v);
            let vmax = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let r = kv.iter().fold(0.0_f64, |m, x| m.max(x.abs())) / (kmax * vmax);
            assert!(r < 1e-12, "k = {k}: |K v| / (|K| |v|) = {r:e}");
        }
    }
}

/// Without removal the spectra have exactly two zero eigenvalues for k = 0 and for k = 1 (each
/// of the k = 1 pair counted twice: six rigid modes) and none for k >= 2; the Lanczos solver
/// with exact removal returns the dense non-zero eigenvalues, none missing.
#[test]
fn exactly_six_rigid_modes_and_lanczos_matches_dense() {
    // A shaft with a disc: bending, torsion and disc modes in every harmonic.
    let s = body(
        0.025,
        vec![rect(0.0, 0.04, -0.15, 0.15), rect(0.04, 0.15, -0.015, 0.015)],
    );
    let mesh = Mesh::new(&s).expect("mesh");
    let mut zero_total = 0;
    for k in 0..=3 {
        let h = Harmonic::assemble(&mesh, &s, &[], k, &[]);
        let all = dense_eigenvalues(&h);
        let first_elastic = all.iter().copied().find(|&v| hz(v) > 10.0).expect("elastic modes");
        let zeros = all.iter().filter(|&&v| v.abs() < 1e-8 * first_elastic).count();
        assert_eq!(
            zeros,
            [2, 2, 0, 0][k],
            "k = {k}: {zeros} zero eigenvalues, first {:?}",
            &all[..4]
        );
        zero_total += zeros * if k == 0 { 1 } else { 2 };
        let fmax = 8000.0;
        let lanczos = modes::solve(&h, &mesh, (2.0 * std::f64::consts::PI * fmax).powi(2)).expect("solve");
        let reference: Vec<f64> = all.iter().copied().skip(zeros).filter(|&v| hz(v) <= fmax).collect();
        assert!(!reference.is_empty());
        assert_eq!(lanczos.omega2.len(), reference.len(), "k = {k}: modes below {fmax} Hz");
        for (a, b) in lanczos.omega2.iter().zip(&reference) {
            assert!(
                (hz(*a) / hz(*b) - 1.0).abs() < 1e-7,
                "k = {k}: {} vs {} Hz",
                hz(*a),
                hz(*b)
            );
        }
    }
    assert_eq!(zero_total, 6);
}

/// The other class of each harmonic (sin for u_r, u_y; cos for u_φ) assembled on its own has
/// the same frequencies: for k >= 1 every frequency is double (Kaiser 2012 eqs. 8–9).
#[test]
fn k_ge_1_frequencies_are_double() {
    let s = body(
        0.025,
        vec![rect(0.0, 0.04, -0.15, 0.15), rect(0.04, 0.15, -0.015, 0.015)],
    );
    let mesh = Mesh::new(&s).expect("mesh");
    for k in 1..=3 {
        let cos = Harmonic::assemble(&mesh, &s, &[], k, &[]);
        let mut sin = cos.clone();
        // Assemble the sin class: strains with k → −k, the axis condition U_φ = +U_r for k = 1.
        let mut tk = Vec::new();
        let mut tm = Vec::new();
        let mut dofs = cos.dofs.clone();
        for m in dofs.map.iter_mut() {
            if k == 1 && m[1].is_some() && m[0].map(|a| a.0) == m[1].map(|a| a.0) {
                m[1] = m[0];
            }
        }
        for e in &mesh.elements {
            let xy: [[f64; 2]; 6] = std::array::from_fn(|a| mesh.nodes[e[a]]);
            let (ke, me) = element::matrices_of_class(&xy, k, true, &s.material);
            for i in 0..18 {
                let Some((gi, ci)) = dofs.map[e[i / 3]][i % 3] else {
                    continue;
                };
                for j in 0..18 {
                    let Some((gj, cj)) = dofs.map[e[j / 3]][j % 3] else {
                        continue;
                    };
                    tk.push((gi, gj, ci * cj * ke[i][j]));
                    tm.push((gi, gj, ci * cj * me[i][j]));
                }
            }
        }
        sin.stiffness = csr(dofs.n, tk);
        sin.mass = csr(dofs.n, tm);
        let (a, b) = (dense_eigenvalues(&cos), dense_eigenvalues(&sin));
        let scale = a[a.len() - 1];
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9 * scale, "k = {k}: {x} vs {y}");
        }
    }
}

fn csr(n: usize, t: Vec<(usize, usize, f64)>) -> Csr {
    // Through a harmonic's public constructor path: dense → triplets.
    let mut m = DMatrix::<f64>::zeros(n, n);
    for (i, j, v) in t {
        m[(i, j)] += v;
    }
    let mut start = vec![0];
    let mut col = Vec::new();
    let mut val = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if m[(i, j)] != 0.0 {
                col.push(j);
                val.push(m[(i, j)]);
            }
        }
        start.push(col.len());
    }
    Csr { n, start, col, val }
}

/// ∫∫ r^p y^q dA over a polygon, exactly (Green: ∮ r^(p+1) y^q / (p+1) dy, Gauss–Legendre exact
/// on each straight edge).
fn polygon_moment(poly: &[[f64; 2]], p: i32, q: i32) -> f64 {
    let g = [
        (-(0.6_f64).sqrt(), 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        ((0.6_f64).sqrt(), 5.0 / 9.0),
    ];
    let n = poly.len();
    let mut s = 0.0;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        for &(x, w) in &g {
            let t = 0.5 * (x + 1.0);
            let (r, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            s += 0.5 * w * r.powi(p + 1) * y.powi(q) / (p + 1) as f64 * (b[1] - a[1]);
        }
    }
    s
}

/// Mass, centre and inertias from the FE mass matrices equal the exact volume integrals of the
/// polygons: m = 2πρ∫r dA, S_y = 2πρ∫ry dA, I_yy = 2πρ∫r³ dA, I_xx(0) = πρ∫r³ dA + 2πρ∫ry² dA.
#[test]
fn mass_and_inertias_equal_the_polygon_integrals() {
    let mut s = builtin::section(0.03);
    s.rings.clear();
    // An off-centre extra ring region, so that the centre of mass is not at y = 0.
    s.regions.push(Region {
        points: rect(0.09, 0.12, 0.1, 0.2),
    });
    s.validate("test").expect("valid");
    let mesh = Mesh::new(&s).expect("mesh");
    let h0 = Harmonic::assemble(&mesh, &s, &[], 0, &[]);
    let h1 = Harmonic::assemble(&mesh, &s, &[], 1, &[]);
    let fe = MassProperties::from_harmonics(&mesh, &h0, &h1);
    let rho = s.material.density;
    let pi = std::f64::consts::PI;
    let sum = |p, q| s.regions.iter().map(|r| polygon_moment(&r.points, p, q)).sum::<f64>();
    let m = 2.0 * pi * rho * sum(1, 0);
    let sy = 2.0 * pi * rho * sum(1, 1);
    let iyy = 2.0 * pi * rho * sum(3, 0);
    let ixx = pi * rho * sum(3, 0) + 2.0 * pi * rho * sum(1, 2) - sy * sy / m;
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(fe.mass, m) < 1e-10, "mass {} vs {m}", fe.mass);
    assert!(
        (fe.y_centre - sy / m).abs() < 1e-10,
        "centre {} vs {}",
        fe.y_centre,
        sy / m
    );
    assert!(rel(fe.inertia[1], iyy) < 1e-10, "Iyy {} vs {iyy}", fe.inertia[1]);
    assert!(rel(fe.inertia[0], ixx) < 1e-10, "Ixx {} vs {ixx}", fe.inertia[0]);
    assert!(fe.y_centre > 1e-3);
}

/// The built-in wheelset has the benchmark's mass and inertias (Iwnicki 1998, Manchester
/// benchmark: 1813 kg, I_xx = I_zz = 1120 kg m², I_yy = 112 kg m²), rings included.
#[test]
fn builtin_has_the_benchmark_mass_and_inertias() {
    let s = builtin::section(builtin::MESH_SIZE);
    let mesh = Mesh::new(&s).expect("mesh");
    let rings = ring_nodes(&mesh, &s);
    assert!(rings.len() >= 10, "axlebox rings on {} nodes", rings.len());
    let h0 = Harmonic::assemble(&mesh, &s, &rings, 0, &[]);
    let h1 = Harmonic::assemble(&mesh, &s, &rings, 1, &[]);
    let p = MassProperties::from_harmonics(&mesh, &h0, &h1);
    assert!((p.mass / 1813.0 - 1.0).abs() < 0.02, "mass {}", p.mass);
    assert!((p.inertia[0] / 1120.0 - 1.0).abs() < 0.05, "Ixx {}", p.inertia[0]);
    assert!((p.inertia[1] / 112.0 - 1.0).abs() < 0.05, "Iyy {}", p.inertia[1]);
    assert!(p.y_centre.abs() < 1e-9);
    let ring_mass: f64 = rings.iter().map(|r| r.1).sum();
    assert!((ring_mass - 480.0).abs() < 1e-9);
    let _ = dot;
}

/// Free–free circular shaft: torsion (k = 0) f_n = n/(2L) √(G/ρ), exact in 3D elasticity;
/// bending (k = 1) against Euler–Bernoulli, (β_n L) = 4.7300, 7.8532 (e.g. Blevins, Formulas for
/// natural frequency, table 8-1), with the Timoshenko corrections below 0.3 % for L/D = 40.
#[test]
fn slender_shaft_torsion_and_bending() {
    let (radius, len) = (0.025, 2.0);
    let s = body(0.0125, vec![rect(0.0, radius, -len / 2.0, len / 2.0)]);
    let set = ModeSet::compute(&s, 1, 2000.0).expect("modes");
    let m = &s.material;
    let g = m.youngs_modulus / (2.0 * (1.0 + m.poisson));
    let ct = (g / m.density).sqrt();
    let torsion: Vec<f64> = set
        .modes
        .iter()
        .filter(|md| md.k == 0 && md.energy[1] > 0.99)
        .map(|md| md.frequency_hz)
        .collect();
    for (n, f) in torsion.iter().enumerate().take(2) {
        let exact = (n + 1) as f64 * ct / (2.0 * len);
        assert!((f / exact - 1.0).abs() < 1e-3, "torsion {n}: {f} vs {exact} Hz");
    }
    let area = std::f64::consts::PI * radius * radius;
    let inertia = std::f64::consts::PI * radius.powi(4) / 4.0;
    let bending: Vec<f64> = set
        .modes
        .iter()
        .filter(|md| md.k == 1)
        .map(|md| md.frequency_hz)
        .collect();
    for (bl, f) in [4.7300, 7.8532].iter().zip(&bending) {
        let exact = bl * bl / (2.0 * std::f64::consts::PI)
            * (m.youngs_modulus * inertia / (m.density * area * len.powi(4))).sqrt();
        let rel = f / exact - 1.0;
        assert!(
            rel < 0.0 && rel > -0.005,
            "bending: {f} vs Euler–Bernoulli {exact} Hz ({rel:+.4})"
        );
    }
}

/// Thin ring, in-plane bending of harmonic k >= 2 (Hoppe 1871; Blevins table 9-1):
/// ω² = EI/(ρA R⁴) k²(k² − 1)²/(k² + 1), and its gyroscopic factor is Bryan's 2k/(k² + 1).
#[test]
fn thin_ring_bending_and_bryan_factor() {
    let (radius, t, b) = (0.5, 0.01, 0.02);
    let s = body(
        0.0025,
        vec![rect(radius - t / 2.0, radius + t / 2.0, -b / 2.0, b / 2.0)],
    );
    let set = ModeSet::compute(&s, 4, 200.0).expect("modes");
    let m = &s.material;
    let inertia = b * t.powi(3) / 12.0;
    let area = b * t;
    for k in 2..=4usize {
        let kf = k as f64;
        let exact =
            (m.youngs_modulus * inertia / (m.density * area * radius.powi(4)) * kf * kf * (kf * kf - 1.0).powi(2)
                / (kf * kf + 1.0))
                .sqrt()
                / (2.0 * std::f64::consts::PI);
        let md = set
            .modes
            .iter()
            .find(|md| md.k == k && md.energy[2] < 0.1)
            .unwrap_or_else(|| panic!("no in-plane mode of k = {k}"));
        assert!(
            (md.frequency_hz / exact - 1.0).abs() < 0.005,
            "k = {k}: {} vs {exact} Hz",
            md.frequency_hz
        );
        let bryan = 2.0 * kf / (kf * kf + 1.0);
        assert!(
            (md.gyro / bryan - 1.0).abs() < 0.005,
            "k = {k}: γ = {} vs {bryan}",
            md.gyro
        );
        assert_eq!(md.multiplicity(), 2);
    }
}

/// Mesh convergence of the built-in wheelset: every mode below 1 kHz with h = 0.02 m within 1 %
/// of the same mode with h = 0.01 m.
#[test]
fn builtin_converges_with_the_mesh() {
    let coarse = ModeSet::compute(&builtin::section(builtin::MESH_SIZE), 6, 1000.0).expect("coarse");
    let fine = ModeSet::compute(&builtin::section(builtin::MESH_SIZE / 2.0), 6, 1100.0).expect("fine");
    assert!(coarse.modes.len() >= 8, "{} modes below 1 kHz", coarse.modes.len());
    for k in 0..=6 {
        let a: Vec<f64> = coarse
            .modes
            .iter()
            .filter(|m| m.k == k)
            .map(|m| m.frequency_hz)
            .collect();
        let b: Vec<f64> = fine.modes.iter().filter(|m| m.k == k).map(|m| m.frequency_hz).collect();
        for (i, f) in a.iter().enumerate() {
            let g = b.get(i).copied().unwrap_or(f64::NAN);
            assert!(
                (f / g - 1.0).abs() < 0.01,
                "k = {k}, mode {i}: {f} Hz (h) vs {g} Hz (h/2)"
            );
        }
    }
}

#[test]
#[ignore]
fn print_builtin_without_axleboxes() {
    let mut s = builtin::section(builtin::MESH_SIZE);
    s.rings.clear();
    let set = ModeSet::compute(&s, 1, 700.0).expect("modes");
    for m in set.modes.iter().filter(|m| m.k == 1) {
        println!("k=1 without axlebox rings: {:.1} Hz", m.frequency_hz);
    }
}

/// Four-point bending of a uniform shaft: upward point loads Q on the surface at y = ±a,
/// downward bearing loads Q on journal circles at ±b. Relative to the journal centres the
/// mid-span rises by Q c (3L² − 4c²)/(24 EI) + Q c/(κGA) (L = 2b, c = b − a; Timoshenko shear
/// coefficient κ = 6(1+ν)/(7+6ν) of a circle; e.g. Roark's formulas, table 8.1 case 1e).
#[test]
fn statics_of_a_uniform_shaft_is_four_point_bending() {
    use super::statics::{LoadCase, solve};
    let (radius, a, b) = (0.04, 0.5, 1.0);
    let s = body(
        0.01,
        vec![vec![
            [0.0, -1.1],
            [radius, -1.1],
            [radius, 1.1],
            [0.0, 1.1],
            [0.0, b],
            [0.0, 0.0],
            [0.0, -b],
        ]],
    );
    let q = 1.0e4;
    let case = LoadCase {
        contacts: vec![[radius, a], [radius, -a]],
        journals: vec![[radius, b, 0.1], [radius, -b, 0.1]],
        wheel_load: q,
        harmonics: 16,
    };
    let sol = solve(&s, &case).expect("statics");
    let m = &s.material;
    let g = m.youngs_modulus / (2.0 * (1.0 + m.poisson));
    let area = std::f64::consts::PI * radius * radius;
    let ei = m.youngs_modulus * std::f64::consts::PI * radius.powi(4) / 4.0;
    let kappa = 6.0 * (1.0 + m.poisson) / (7.0 + 6.0 * m.poisson);
    let (l, c) = (2.0 * b, b - a);
    let exact = q * c * (3.0 * l * l - 4.0 * c * c) / (24.0 * ei) + q * c / (kappa * g * area);
    let centre = (0..sol.mesh.nodes.len())
        .find(|&i| sol.mesh.nodes[i] == [0.0, 0.0])
        .expect("centre node");
    let fe = -sol.at_load[centre][0];
    assert!(
        (fe / exact - 1.0).abs() < 0.01,
        "mid-span {fe:.6e} m vs beam {exact:.6e} m"
    );
    // The section at the load is the same on the opposite side (φ = π) only for the beam part:
    // there the axis node moves the same, because the axis carries only k = 1 (cos π = −1 for
    // U_r, and e_r turned by π).
    assert!((sol.opposite[centre][0] + sol.at_load[centre][0]).abs() < 1e-9 * exact);
}

/// The built-in wheelset under the coach's wheel load: cambers symmetric, outward, of the size
/// of beam theory of the axle between the wheels (κ = Q (b − a)/EI over 0.75 m: 1 mrad for
/// 56 kN) plus the wheel's own flexibility; converged in the number of harmonics (8 vs 16).
#[test]
fn builtin_statics_is_symmetric_and_converged() {
    let q = 56_000.0;
    let s24 = super::statics::builtin(builtin::MESH_SIZE, q, 16).expect("statics");
    let s12 = super::statics::builtin(builtin::MESH_SIZE, q, 8).expect("statics");
    println!("{s24:?}");
    let [l, r] = s24.camber_change_mrad;
    assert!((l - r).abs() < 1e-6 * l.abs(), "{l} vs {r}");
    let beam = q * 0.25 / (2.1e11 * std::f64::consts::PI * 0.09f64.powi(4) / 4.0) * 0.75 * 1e3;
    assert!(
        l > 0.8 * beam && l < 3.0 * beam,
        "camber {l} mrad, axle alone {beam} mrad"
    );
    assert!(
        (s12.camber_change_mrad[0] / l - 1.0).abs() < 0.01,
        "K = 8: {} vs K = 16: {l}",
        s12.camber_change_mrad[0]
    );
    assert!(s24.axle_midspan_deflection_mm > 0.0);
}

fn builtin_modal(max_freq: f64, harmonics: usize) -> (super::modal::ModalWheelset, Section) {
    let section = builtin::section(builtin::MESH_SIZE);
    let set = ModeSet::compute(&section, harmonics, max_freq).expect("modes");
    (super::modal::ModalWheelset::builtin(&set, 0.0), section)
}

/// A free spinning flexible wheelset without damping (axle-frame equations, 300 km/h) keeps the
/// energy of its elastic motion in the material frame: the axle-frame equations are the body's
/// gyroscopic equations transformed exactly (a wrong gyroscopic or convective term makes the
/// energy drift at the spin frequency). With damping it decays.
#[test]
fn free_spinning_flexible_wheelset_conserves_energy() {
    let (mut ws, _) = builtin_modal(1500.0, 6);
    let spin = 300.0 / 3.6 / builtin::NOMINAL_RADIUS;
    for (i, q) in ws.q.iter_mut().enumerate() {
        *q = nalgebra::Complex::new(1e-4 * ((i % 5) as f64 - 2.0), 5e-5 * ((i % 3) as f64 - 1.0));
    }
    for (i, v) in ws.v.iter_mut().enumerate() {
        *v = nalgebra::Complex::new(0.02 * ((i % 4) as f64 - 1.5), 0.0);
    }
    let e0 = ws.energy(spin);
    let zero = vec![nalgebra::Complex::new(0.0, 0.0); ws.modes.len()];
    let mut damped = ws.clone();
    damped
        .modes
        .iter_mut()
        .for_each(|m| m.damping = super::modal::DEFAULT_DAMPING);
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        ws.step(2e-5, spin, &zero);
        damped.step(2e-5, spin, &zero);
        worst = worst.max((ws.energy(spin) / e0 - 1.0).abs());
    }
    assert!(worst < 1e-10, "energy drift {worst:e} over 0.08 s");
    // Each mode's energy decays as e^(−2ζωt) (rotating damping acts in the material frame).
    let ed = damped.energy(spin) / e0;
    let t = 4000.0 * 2e-5;
    let (wmin, wmax) = ws
        .modes
        .iter()
        .fold((f64::MAX, 0.0_f64), |(a, b), m| (a.min(m.omega), b.max(m.omega)));
    let zeta = super::modal::DEFAULT_DAMPING;
    let (lo, hi) = ((-2.0 * zeta * wmax * t).exp(), (-2.0 * zeta * wmin * t).exp());
    assert!(
        ed > 0.95 * lo && ed < hi,
        "damped energy ratio {ed} outside [{lo}, {hi}]"
    );
    // The invariant is specific: the axle-frame quadratic form alone is not conserved.
    let naive: f64 = ws
        .modes
        .iter()
        .zip(ws.q.iter().zip(&ws.v))
        .map(|(m, (q, v))| 0.5 * (v.norm_sqr() + m.omega * m.omega * q.norm_sqr()))
        .sum();
    assert!((naive / ws.energy(spin) - 1.0).abs() > 1e-6);
}

/// The modal model at rest reproduces the FE static camber of the same harmonics (k <= 6): the
/// elastic modes to 3 kHz, loads projected on them, amplitudes W/ω².
#[test]
fn modal_model_reproduces_the_fe_static_camber() {
    let q = 56_000.0;
    let harmonics = 6;
    let (ws, section) = builtin_modal(3000.0, harmonics);
    let w = ws.forces(
        &[([-q, 0.0, 0.0], 0.0), ([-q, 0.0, 0.0], 0.0)],
        &[[q, 0.0, 0.0], [q, 0.0, 0.0]],
    );
    let a = ws.static_amplitudes(&w);
    let modal = -ws.rim_rotation(&a, 0, 0.0) * 1e3;
    let modal_right = ws.rim_rotation(&a, 1, 0.0) * 1e3;
    let fe = super::statics::builtin(section.mesh_size, q, harmonics)
        .expect("statics")
        .camber_change_mrad[0];
    println!("camber: modal {modal:.4} mrad (right {modal_right:.4}), FE {fe:.4} mrad");
    assert!((modal_right / modal - 1.0).abs() < 1e-6);
    assert!((modal / fe - 1.0).abs() < 0.03, "modal {modal} vs FE {fe} mrad");
}

/// The axle-frame frequencies reported by `--speed-kmh` are the free solutions of the modal
/// model: a pair started in one travelling wave keeps |w| and turns at the forward rate.
#[test]
fn axle_frame_frequencies_are_the_modal_free_solutions() {
    let (mut ws, _) = builtin_modal(400.0, 2);
    let spin = 250.0 / 3.6 / builtin::NOMINAL_RADIUS;
    let i = ws.modes.iter().position(|m| m.k == 1).expect("a k = 1 mode");
    let m = ws.modes[i].clone();
    let mode = super::model::Mode {
        k: m.k,
        frequency_hz: m.omega / (2.0 * std::f64::consts::PI),
        shape: vec![],
        energy: [0.0; 3],
        gyro: m.gyro,
    };
    for (sign, f) in [(1.0, mode.axle_frame_hz(spin).0), (-1.0, mode.axle_frame_hz(spin).1)] {
        // The forward wave turns with +λ, the backward one with −λ (w = e^(±iλt)).
        let lam = sign * 2.0 * std::f64::consts::PI * f;
        ws.q.iter_mut().for_each(|q| *q = nalgebra::Complex::new(0.0, 0.0));
        ws.v.iter_mut().for_each(|v| *v = nalgebra::Complex::new(0.0, 0.0));
        ws.q[i] = nalgebra::Complex::new(1e-4, 0.0);
        ws.v[i] = nalgebra::Complex::new(0.0, lam * 1e-4);
        let zero = vec![nalgebra::Complex::new(0.0, 0.0); ws.modes.len()];
        let (h, n) = (1e-5, 2000);
        for _ in 0..n {
            ws.step(h, spin, &zero);
        }
        let t = h * n as f64;
        let expected = nalgebra::Complex::new(0.0, lam * t).exp() * 1e-4;
        let err = (ws.q[i] - expected).norm() / 1e-4;
        // Implicit midpoint: phase error about (λh)² λt / 12.
        assert!(err < 0.01, "wave {sign:+}: off by {err} after {t} s (f = {f} Hz)");
    }
}

/// Cost of one modal step of the built-in wheelset (modes to 1.5 kHz, k <= 6), printed.
#[test]
#[ignore]
fn print_modal_step_time() {
    let (mut ws, _) = builtin_modal(1500.0, 6);
    let w = vec![nalgebra::Complex::new(1.0, 0.5); ws.modes.len()];
    let n = 20_000;
    let t = std::time::Instant::now();
    for _ in 0..n {
        ws.step(1e-4, 180.0, &w);
    }
    let per = t.elapsed().as_secs_f64() / n as f64;
    let f = ws.forces(
        &[([1.0, 0.0, 0.0], 0.0), ([1.0, 0.0, 0.0], 0.0)],
        &[[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
    );
    println!(
        "{} modes: {:.3} µs per step, forces {}",
        ws.modes.len(),
        per * 1e6,
        f.len()
    );
}

/// Axial bearing forces act on the k = 0 modes only, and equal and opposite ones at the two
/// journals do work only on the axially antisymmetric ones; k >= 1 modes are untouched.
#[test]
fn axial_journal_forces_excite_k0_only() {
    let (ws, _) = builtin_modal(800.0, 2);
    let w = ws.forces(&[], &[[0.0, 0.0, 1e3], [0.0, 0.0, -1e3]]);
    let mut some = false;
    for (m, f) in ws.modes.iter().zip(&w) {
        if m.k == 0 {
            some |= f.norm() > 1.0;
        } else {
            assert!(f.norm() == 0.0, "k = {}: {f}", m.k);
        }
    }
    assert!(some, "no k = 0 mode excited");
}
