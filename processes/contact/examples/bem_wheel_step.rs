//! Timing probe of the coach's BEM wheel–rail contact as a run calls it: one
//! `WheelRailContact` (geometry + BEM on every patch) through a sequence of wheel poses, step
//! by step, as a contact process sees them:
//! `cargo run --release -p railcosim-contact --example bem_wheel_step -- [STEPS] [AMPLITUDE_MM] [STEP_S]`.
//!
//! The wheelset hunts y = A sin(2π 2.8 Hz t) with the yaw of kinematic rolling, pressed
//! 49.5 µm into the rails (≈ 56 kN on the centred wheel), both wheels solved every step; the
//! time of each `solve` call (what the run's hop table calls contact compute) is printed as
//! median and 90th percentile. A = 0.5 mm by default stays on the tread (one or two patches),
//! A = 7 mm reaches the flange. `REPS=k` repeats the sequence k times (for `perf record`);
//! `DUMP=FILE` writes every solve's force and moment (full precision) to FILE, to compare two
//! builds (with the solve's time and the patches' BEM iterations); `COLD=1` solves every step with a fresh model (no warm start: the reference).
use railcosim_contact::geometry::WheelsetGeometry;
use railcosim_contact::wheel_rail::{PatchModel, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, RailState, WheelState};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let arg = |i: usize, d: f64| std::env::args().nth(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let n = arg(1, 400.0) as usize;
    let amp = arg(2, 0.5) * 1e-3;
    let h = arg(3, 2.5e-4);
    let reps: usize = std::env::var("REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let geom = WheelsetGeometry::standard()?;
    let v = 200.0 / 3.6;
    let f = 2.8;
    let w = 2.0 * std::f64::consts::PI * f;
    let mut states = Vec::new();
    for k in 0..n {
        let t = k as f64 * h;
        let y = amp * (w * t).sin();
        let yaw = amp * w / v * (w * t).cos();
        let pose = geom.solve(y, yaw)?.pose;
        let mut s = WheelState::rolling([0.0, pose.y, pose.z - 49.5e-6], [pose.yaw, pose.roll, 0.0], v, 0.46);
        s.velocity[1] = amp * w * (w * t).cos();
        s.origin[0] = v * t;
        states.push(s);
    }
    let rail = RailState::at_rest(0.025);
    // One contact model per wheel, as one process per wheel in a run.
    let mut cs = Vec::new();
    for _ in 0..2 {
        let settings = WheelRailSettings {
            model: PatchModel::Bem,
            ..WheelRailSettings::default()
        };
        cs.push(WheelRailContact::new(settings, geom.clone()).map_err(anyhow::Error::msg)?);
    }
    let mut times = Vec::new();
    let mut patches = [0usize; 3];
    let mut iterations = Vec::new();
    let cold = std::env::var("COLD").is_ok();
    let mut dump = match std::env::var("DUMP") {
        Ok(path) => Some(std::io::BufWriter::new(std::fs::File::create(path)?)),
        Err(_) => None,
    };
    let t_all = Instant::now();
    for r in 0..reps {
        for (k, s) in states.iter().enumerate() {
            for wheel in 0..2u8 {
                if cold {
                    cs[wheel as usize] = WheelRailContact::new(cs[wheel as usize].settings.clone(), geom.clone())
                        .map_err(anyhow::Error::msg)?;
                }
                let t0 = Instant::now();
                let res = cs[wheel as usize]
                    .solve(k as u64, wheel, s, &rail, v)
                    .map_err(anyhow::Error::msg)?;
                let dt = t0.elapsed().as_secs_f64() * 1e3;
                if let (Some(d), 0) = (dump.as_mut(), r) {
                    use std::io::Write;
                    let [fx, fy, fz] = res.force;
                    let [mx, my, mz] = res.moment;
                    let its: Vec<usize> = (0..res.n_patches as usize)
                        .filter_map(|p| cs[wheel as usize].patch_iterations(p))
                        .collect();
                    writeln!(
                        d,
                        "{k} {wheel} {} {fx:.12e} {fy:.12e} {fz:.12e} {mx:.12e} {my:.12e} {mz:.12e} {dt:.4} {its:?}",
                        res.n_patches
                    )?;
                }
                if r == 0 && k > 0 {
                    times.push(dt);
                    patches[(res.n_patches as usize).min(2)] += 1;
                    iterations
                        .extend((0..res.n_patches as usize).filter_map(|p| cs[wheel as usize].patch_iterations(p)));
                }
                if r == 0 && wheel == 0 && (k == 1 || k == n / 4 || k == n - 1) {
                    println!(
                        "step {k} y {:.3} mm: Fz {:.0} N Fy {:.1} N, {} patches, {:.3} ms",
                        s.origin[1] * 1e3,
                        res.force[2],
                        res.force[1],
                        res.n_patches,
                        dt
                    );
                }
            }
        }
    }
    let total = t_all.elapsed().as_secs_f64();
    times.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
    println!(
        "{} solves (2 wheels x {} steps of {h} s, A = {} mm): p50 {:.3} ms  p90 {:.3} ms  mean {:.3} ms; patches 0/1/2: {:?}",
        times.len(),
        n - 1,
        amp * 1e3,
        q(0.5),
        q(0.9),
        times.iter().sum::<f64>() / times.len() as f64,
        patches
    );
    iterations.sort_unstable();
    if let Some(m) = iterations.get(iterations.len() / 2) {
        println!(
            "BEM iterations per patch (normal + tangential): median {m}, max {:?}",
            iterations.last()
        );
    }
    if reps > 1 {
        println!("all reps: mean {:.3} ms per solve", total * 1e3 / (reps * n * 2) as f64);
    }
    Ok(())
}
