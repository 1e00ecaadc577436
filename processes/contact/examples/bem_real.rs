//! Profiling probe: the BEM on the real S1002/60E1 gap field of a hunting wheelset (as in
//! `railcosim bench contact`), warm solves step by step:
//! `cargo run --release -p railcosim-contact --example bem_real -- [STEPS] [gs]`;
//! `REPS=4000` repeats the warm solves over the steps (for `perf record`).
use railcosim_contact::bem::{BemContact, BemSettings, Solver};
use railcosim_contact::geometry::{Side, WheelsetGeometry};
use railcosim_contact::grid::GapField;
use railcosim_contact::interpenetration::{PatchOptions, wheelset_patches};
use railcosim_contact::normal::{NormalSpec, SolverControl};
use railcosim_contact::tangential::Creepage;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let geom = WheelsetGeometry::standard()?;
    let v = 200.0 / 3.6;
    let h = 1e-4;
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(31);
    let solver = if std::env::args().nth(2).as_deref() == Some("gs") {
        Solver::Gs
    } else {
        Solver::Fast
    };
    let mut fields = Vec::new();
    let tg = Instant::now();
    for k in 0..=n {
        let t = k as f64 * h;
        let y = 1e-3 * (2.0 * std::f64::consts::PI * 2.8 * t).sin();
        let yaw = 0.3e-3 * (2.0 * std::f64::consts::PI * 2.8 * t).cos();
        let rigid = geom.solve(y, yaw)?;
        let mut pose = rigid.pose;
        pose.z -= 49.5e-6;
        let f = wheelset_patches(&geom, &pose, Side::Left, &PatchOptions::default())?;
        let wp = geom.wheel_placement(&pose, Side::Left);
        let (_, field) = f.into_iter().next().ok_or_else(|| anyhow::anyhow!("no patch"))?;
        let omega = wp.rot * nalgebra::Vector3::new(0.0, v / 0.46, 0.0);
        let phi = omega.dot(&field.frame.n) / v;
        fields.push((field, phi));
    }
    println!(
        "geometry {:.3} ms/step",
        tg.elapsed().as_secs_f64() * 1e3 / (n + 1) as f64
    );
    let g0 = &fields[0].0.grid;
    println!("grid {} x {}, phi {}", g0.nx, g0.ny, fields[0].1);
    {
        let f = &fields[0].0;
        let g = f.grid;
        let (mut a, mut b, mut c, mut d) = (usize::MAX, 0, usize::MAX, 0);
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                if f.gap[g.index(ix, iy)] < 0.0 {
                    a = a.min(ix);
                    b = b.max(ix);
                    c = c.min(iy);
                    d = d.max(iy);
                }
            }
        }
        println!("overlap bbox x {a}..{b} y {c}..{d}");
    }
    let mut set = BemSettings {
        solver,
        ..BemSettings::default()
    };
    set.normal_control.tol = 1e-4;
    set.tangential_control.tol = 1e-4;
    let mut bem = BemContact::new(set)?;
    // One steady-rolling solve at the wheel's approach with the spin of the field alone.
    let spin_solve = |bem: &mut BemContact, f: &GapField, phi: f64| {
        bem.solve(
            f,
            NormalSpec::Approach(0.0),
            Creepage {
                phi,
                ..Default::default()
            },
            v,
            0.3,
        )
    };
    let mut times = Vec::new();
    for (k, (f, phi)) in fields.iter().enumerate() {
        let t0 = Instant::now();
        let s = spin_solve(&mut bem, f, *phi)?;
        let dt = t0.elapsed().as_secs_f64() * 1e3;
        if k > 0 {
            times.push(dt);
        }
        if k == 0 {
            let g = s.grid;
            let (mut a, mut b, mut c, mut d) = (usize::MAX, 0, usize::MAX, 0);
            for iy in 0..g.ny {
                for ix in 0..g.nx {
                    if s.pressure[g.index(ix, iy)] > 0.0 {
                        a = a.min(ix);
                        b = b.max(ix);
                        c = c.min(iy);
                        d = d.max(iy);
                    }
                }
            }
            println!("contact bbox x {a}..{b} y {c}..{d}");
        }
        if k < 3 || k == n {
            println!(
                "k {k}: {:.3} ms grid {}x{} nc {} nslip {} Fn {:.0} Fy {:.2} Mz {:.4} pmax {:.1} itn {} itt {} fallbacks {}",
                dt,
                s.grid.nx,
                s.grid.ny,
                s.n_contact,
                s.n_slip,
                s.fn_,
                s.fy,
                s.mz,
                s.pmax * 1e-6,
                s.normal_iterations,
                s.tangential_iterations,
                bem.fallbacks
            );
        }
    }
    if let Ok(r) = std::env::var("REPS") {
        let r: usize = r.parse()?;
        let t0 = Instant::now();
        for j in 0..r {
            let m = fields.len() - 1;
            let k = if (j / m) % 2 == 0 { j % m } else { m - j % m };
            let (f, phi) = &fields[k];
            spin_solve(&mut bem, f, *phi)?;
        }
        println!("reps mean {:.3} ms", t0.elapsed().as_secs_f64() * 1e3 / r as f64);
    }
    times.sort_by(|a, b| a.total_cmp(b));
    println!("warm median {:.3} ms", times[times.len() / 2]);
    let _ = SolverControl::default();
    Ok(())
}
