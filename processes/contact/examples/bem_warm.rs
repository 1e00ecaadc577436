//! Timing probe of the BEM solve alone as a run calls it (default `BemSettings`: tolerances
//! 1e-6 normal, 1e-5 tangential; `NormalSpec::Approach(0.0)`): the left wheel's real-profile
//! gap field of a wheelset hunting y = A sin(2π 2.8 Hz t), steps of STEP_S, pressed 49.5 µm
//! into the rail, solved step by step by two solvers interleaved in the same run: warm from
//! the last solution alone, and warm from the extrapolation of the last two (the default):
//! `cargo run --release -p railcosim-contact --example bem_warm -- [STEPS] [AMPLITUDE_MM] [STEP_S]`.
//! The geometry is computed before the timing.
use railcosim_contact::bem::{BemContact, BemSettings};
use railcosim_contact::geometry::{Side, WheelsetGeometry};
use railcosim_contact::interpenetration::{PatchOptions, wheelset_patches};
use railcosim_contact::normal::NormalSpec;
use railcosim_contact::tangential::Creepage;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let arg = |i: usize, d: f64| std::env::args().nth(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let n = arg(1, 400.0) as usize;
    let amp = arg(2, 0.5) * 1e-3;
    let h = arg(3, 2.5e-4);
    let geom = WheelsetGeometry::standard()?;
    let v = 200.0 / 3.6;
    let w = 2.0 * std::f64::consts::PI * 2.8;
    let mut fields = Vec::new();
    for k in 0..n {
        let t = k as f64 * h;
        let pose = geom.solve(amp * (w * t).sin(), amp * w / v * (w * t).cos())?;
        let mut pose = pose.pose;
        pose.z -= 49.5e-6;
        let f = wheelset_patches(&geom, &pose, Side::Left, &PatchOptions::default())?;
        let wp = geom.wheel_placement(&pose, Side::Left);
        let (_, field) = f.into_iter().next().ok_or_else(|| anyhow::anyhow!("no patch"))?;
        let omega = wp.rot * nalgebra::Vector3::new(0.0, v / 0.46, 0.0);
        let phi = omega.dot(&field.frame.n) / v;
        fields.push((field, phi));
    }
    let mut plain = BemContact::new(BemSettings::default())?;
    plain.set_extrapolation(false);
    let mut extrap = BemContact::new(BemSettings::default())?;
    let (mut tp, mut te, mut ip, mut ie) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut worst = [0.0f64; 2];
    for (k, (f, phi)) in fields.iter().enumerate() {
        let creep = Creepage {
            phi: *phi,
            ..Default::default()
        };
        let t0 = Instant::now();
        let a = plain.solve(f, NormalSpec::Approach(0.0), creep, v, 0.3)?;
        let t1 = Instant::now();
        let b = extrap.solve(f, NormalSpec::Approach(0.0), creep, v, 0.3)?;
        let t2 = Instant::now();
        if k > 0 {
            tp.push((t1 - t0).as_secs_f64() * 1e3);
            te.push((t2 - t1).as_secs_f64() * 1e3);
            ip.push(a.normal_iterations + a.tangential_iterations);
            ie.push(b.normal_iterations + b.tangential_iterations);
            worst[0] = worst[0].max((a.fn_ - b.fn_).abs() / a.fn_);
            worst[1] = worst[1].max((a.fy - b.fy).abs() / (0.3 * a.fn_));
        }
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        (v[v.len() / 2], v[v.len() * 9 / 10])
    };
    let medi = |v: &mut Vec<usize>| {
        v.sort_unstable();
        v[v.len() / 2]
    };
    let ((p50, p90), (e50, e90)) = (med(&mut tp), med(&mut te));
    println!(
        "{} warm steps of {h} s, A = {} mm, grid {} x {}:",
        n - 1,
        amp * 1e3,
        fields[0].0.grid.nx,
        fields[0].0.grid.ny
    );
    println!(
        "  last solution: p50 {p50:.3} ms  p90 {p90:.3} ms  iterations median {}",
        medi(&mut ip)
    );
    println!(
        "  extrapolated:  p50 {e50:.3} ms  p90 {e90:.3} ms  iterations median {}",
        medi(&mut ie)
    );
    println!(
        "  ratio of medians {:.2}; largest difference Fn {:.1e} (rel), Fy {:.1e} (of mu Fn); fallbacks {} / {}",
        p50 / e50,
        worst[0],
        worst[1],
        plain.fallbacks,
        extrap.fallbacks
    );
    Ok(())
}
