//! The FASTSIM discretisation of the wheel–rail model (`fastsim_nx` × `fastsim_ny`, default
//! 30 × 30) by convergence. Per patch, on the patches of a 400 km/h hunting cycle — the tread
//! (a/b ≈ 1.3), the flange flank (a/b ≈ 24) and the tread under a lateral shift (a/b ≈ 0.6) —
//! at the creepages of the cycle (partial slip and near saturation), the creep forces of an
//! n × n grid converge to those of 480 × 480 at first order (the strips' leading cells and the
//! slip boundary): measured 6.9, 3.4, 2.2, 1.6, 1.0 % of μFn at n = 10, 20, 30, 40, 60. The
//! grid is chosen by what it changes in the result the step is chosen by (item 6): the 400 km/h
//! limit cycle of `hunting` moves by less than 1 % from 30 × 30 to 60 × 60 (docs/geometry-tables.md,
//! `railcosim run hunting --set run.duration=4 --set contact.fastsim_nx=60 --set
//! contact.fastsim_ny=60`), so 30 × 30 stays; this test pins the per-patch convergence that
//! choice rests on.

use railcosim_contact::fastsim::fastsim;
use railcosim_contact::hertz::Hertz;
use railcosim_contact::tangential::Creepage;

const G: f64 = 210e9 / 2.6;
const NU: f64 = 0.3;
const MU: f64 = 0.3;

/// (name, A, B (1/m), Fn (N), creepage).
fn cases() -> Vec<(&'static str, f64, f64, f64, Creepage)> {
    let c = |xi, eta, phi| Creepage { xi, eta, phi };
    vec![
        ("tread, partial slip", 1.09, 1.6, 56e3, c(-1e-3, 1.5e-3, 0.1)),
        ("tread, near saturation", 1.09, 1.6, 56e3, c(-3e-3, 6e-3, 0.3)),
        ("flange, spin", 1.2, 180.0, 150e3, c(-2e-3, 2e-3, 2.0)),
        ("shifted tread", 1.1, 0.4, 56e3, c(5e-4, -2e-3, 0.05)),
    ]
}

/// Largest |F(n) − F(480)| / (μ Fn) over the cases, and the case.
fn error(n: usize) -> (f64, &'static str) {
    let mut worst = (0.0f64, "");
    for (name, a, b, f, creep) in cases() {
        let h = Hertz::new(a, b, f, G, NU).expect("hertz");
        let fine = fastsim(&h, G, NU, creep, 111.0, MU, 480, 480).expect("fastsim");
        let s = fastsim(&h, G, NU, creep, 111.0, MU, n, n).expect("fastsim");
        let e = (s.fx - fine.fx).hypot(s.fy - fine.fy) / (MU * f);
        if e > worst.0 {
            worst = (e, name);
        }
    }
    worst
}

#[test]
fn fastsim_creep_forces_converge_at_first_order_and_the_default_grid_is_within_2_5_percent() {
    let default = railcosim_contact::wheel_rail::WheelRailSettings::default().fastsim_cells;
    assert_eq!(default, (30, 30));
    let errors: Vec<f64> = [10, 20, 30, 40, 60]
        .iter()
        .map(|&n| {
            let (e, case) = error(n);
            eprintln!(
                "{n} x {n}: largest creep force error {:.3} % of μFn ({case})",
                e * 100.0
            );
            e
        })
        .collect();
    // First order: doubling n halves the error (within 30 %), from 10 to 20 and 30 to 60.
    for (coarse, fine) in [(errors[0], errors[1]), (errors[2], errors[4])] {
        let ratio = fine / coarse;
        assert!((ratio - 0.5).abs() < 0.15, "error ratio {ratio} on doubling n");
    }
    assert!(errors[2] < 0.025, "30 x 30: {} of μFn", errors[2]);
}
