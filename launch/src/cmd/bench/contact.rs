//! `railcosim bench contact`: contact solve times (cold, warm, Gauss–Seidel baseline).
//!
//! The benchmark runs on the real gap field of the centred S1002 / 60E1 (1:40) wheel from the
//! geometry, the pose moved step by step as a hunting wheelset ([`bench_contact`]); the
//! Hertz-equivalent quadric of that contact ([`bench_case`]) is a secondary block.

use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use railcosim_contact::bem::{BemContact, BemSettings, PatchSolution, Solver};
use railcosim_contact::influence::Element;
use railcosim_contact::normal::NormalSpec;
use railcosim_contact::tangential::Creepage;
use railcosim_contact::wheel_rail::{PatchModel, WheelRailContact, WheelRailSettings};
use serde_json::{Value, json};

use crate::cmd::contact::solve::*;

/// `railcosim bench contact [--json]`
#[derive(Debug, Args)]
pub struct BenchContactArgs {
    /// Print the results as JSON on stdout instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Number of timed repetitions per measurement (medians are reported).
    #[arg(long, default_value_t = 31)]
    pub repeats: usize,
    /// Relative tolerance of the normal solvers (Σ|Δp|/Σp for CG, max|Δp|/max p for GS).
    /// Default: coupling tolerance; the warm result's error against a tight solve is reported.
    #[arg(long, default_value_t = 1e-4)]
    pub tol_normal: f64,
    /// Relative tolerance of the tangential solvers (fast: friction-law residual / μ pmax;
    /// GS: largest traction change / μ pmax).
    #[arg(long, default_value_t = 1e-4)]
    pub tol_tangential: f64,
}

/// Per-step times (ms) of the coach's wheel–rail contact model on the real profiles: the
/// geometry (patches and gap field) and the solve, with the wheel height perturbed each step.
pub(crate) fn wheel_rail_step_times(model: PatchModel, n: usize) -> anyhow::Result<Vec<f64>> {
    use railcosim_contact::geometry::WheelsetGeometry;

    use railcosim_shared::{ContactModel, RailState, WheelState};
    let geom = WheelsetGeometry::standard()?;
    let z0 = geom.z_centred() - 49.5e-6;
    let mut c = WheelRailContact::new(
        WheelRailSettings {
            model,
            ..WheelRailSettings::default()
        },
        geom,
    )
    .map_err(anyhow::Error::msg)?;
    let v = 200.0 / 3.6;
    let rail = RailState::at_rest(0.025);
    let mut times = Vec::new();
    for k in 0..=n {
        let w = WheelState {
            origin: [0.0, 0.0, z0 + 1e-6 * (k as f64).sin()],
            velocity: [v, 0.0, 0.0],
            spin_rate: v / 0.46,
            nominal_radius: 0.46,
            ..Default::default()
        };
        let t0 = Instant::now();
        c.solve(k as u64, 0, &w, &rail, v).map_err(anyhow::Error::msg)?;
        if k > 0 {
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
    }
    Ok(times)
}

/// The benchmark case: Hertz-equivalent quadric of the centred S1002 / 60E1 contact.
///
/// Wheel rolling radius 0.46 m (A = 1/(2·0.46)); laterally the rail head R300 against the
/// S1002 tread at its nominal point s = 0, where section B gives f'(0) = −3.358537058e-2 and
/// f''(0) = 2 · 1.565681624e-3 /mm: the tread is concave (radius grows away from s = 0), so
/// B = ½ (1/0.3 − κ_w) with κ_w = f''/(1 + f'²)^(3/2). Wheel load 56 kN, G = 81 GPa
/// (E = 210 GPa, ν = 0.3), μ = 0.3, 200 km/h, da = 0.75 mm, pure rolling with the spin of a
/// 25 mrad contact angle (φ = sin γ / r0).
pub fn bench_case() -> QuadricCase {
    let fp: f64 = -3.358537058e-2;
    let fpp = 2.0 * 1.565681624e-3 * 1e3; // 1/m
    let kw = fpp / (1.0 + fp * fp).powf(1.5);
    let r0 = 0.46;
    QuadricCase {
        a_curv: 0.5 / r0,
        b_curv: 0.5 * (1.0 / 0.3 - kw),
        normal: NormalSpec::Force(56.0e3),
        g: 81.0e9,
        nu: 0.3,
        mu: 0.3,
        speed: 200.0 / 3.6,
        creep: Creepage {
            xi: 0.0,
            eta: 0.0,
            phi: (0.025f64).sin() / r0,
        },
        da: 0.75e-3,
        solver: Solver::Fast,
        fastsim: false,
        element: Element::Constant,
        half_x: None,
        half_y: None,
        tol_normal: BemSettings::default().normal_control.tol,
        tol_tangential: BemSettings::default().tangential_control.tol,
        max_iter: None,
    }
}

pub(crate) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
}

/// Perturbed pose of step k of a running simulation: the patch centre wanders by up to
/// 0.1 mm laterally and 0.02 mm longitudinally, the load by ±2 %, the spin by ±5 % and a
/// longitudinal creepage of up to 2e-5 appears.
pub(crate) fn perturbed(
    case: &QuadricCase,
    base: &railcosim_contact::grid::GapField,
    k: usize,
) -> (railcosim_contact::grid::GapField, NormalSpec, Creepage) {
    let t = k as f64 * 0.37;
    let (sx, sy) = (2e-5 * t.sin(), 1e-4 * (0.7 * t).sin());
    let mut gap = base.clone();
    let g = gap.grid;
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let (x, y) = g.centre(ix, iy);
            gap.gap[g.index(ix, iy)] = case.a_curv * (x - sx).powi(2) + case.b_curv * (y - sy).powi(2);
        }
    }
    let f = match case.normal {
        NormalSpec::Force(f) => NormalSpec::Force(f * (1.0 + 0.02 * (1.3 * t).sin())),
        n => n,
    };
    let c = Creepage {
        xi: 2e-5 * (0.9 * t).cos(),
        eta: case.creep.eta,
        phi: case.creep.phi * (1.0 + 0.05 * (1.1 * t).sin()),
    };
    (gap, f, c)
}

/// The quadric block of the benchmark (secondary): cold, warm and Gauss–Seidel on the
/// Hertz-equivalent quadric of the centred contact.
pub(crate) fn bench_quadric(args: &BenchContactArgs, n: usize) -> anyhow::Result<Value> {
    let mut case = bench_case();
    case.tol_normal = args.tol_normal;
    case.tol_tangential = args.tol_tangential;
    let base = case.gap()?;
    let hertz = case.hertz()?;
    let mut cold = Vec::new();
    let mut last = None;
    for _ in 0..n {
        let t0 = Instant::now();
        let mut bem = BemContact::new(case.settings())?;
        let s = bem.solve(&base, case.normal, case.creep, case.speed, case.mu)?;
        cold.push(t0.elapsed().as_secs_f64() * 1e3);
        last = Some(s);
    }
    let mut bem = BemContact::new(case.settings())?;
    bem.solve(&base, case.normal, case.creep, case.speed, case.mu)?;
    let mut warm = Vec::new();
    for k in 1..=n {
        let (gap, f, c) = perturbed(&case, &base, k);
        let t0 = Instant::now();
        bem.solve(&gap, f, c, case.speed, case.mu)?;
        warm.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let gs_settings = BemSettings {
        solver: Solver::Gs,
        crop: false,
        ..case.settings()
    };
    let mut gs = BemContact::new(gs_settings)?;
    gs.solve(&base, case.normal, case.creep, case.speed, case.mu)?;
    let nb = n.min(11);
    let mut base_warm = Vec::new();
    for k in 1..=nb {
        let (gap, f, c) = perturbed(&case, &base, k);
        let t0 = Instant::now();
        gs.solve(&gap, f, c, case.speed, case.mu)?;
        base_warm.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let Some(s) = last else { bail!("no benchmark solve ran") };
    let (warm_ms, baseline_ms) = (median(&mut warm), median(&mut base_warm));
    Ok(json!({
        "case": "Hertz-equivalent quadric of the centred S1002/60E1 1:40 contact (prescribed force, pose perturbed: centre ±0.1 mm, load ±2 %, spin ±5 %, ξ up to 2e-5)",
        "a_curvature": case.a_curv, "b_curvature": case.b_curv, "normal_force": 56.0e3,
        "nx": s.grid.nx, "ny": s.grid.ny, "n_contact": s.n_contact, "n_slip": s.n_slip,
        "cold_ms": median(&mut cold), "warm_ms": warm_ms, "baseline_ms": baseline_ms,
        "speedup": baseline_ms / warm_ms,
        "fn": s.fn_, "fy": s.fy, "mz": s.mz, "pmax_mpa": s.pmax * 1e-6,
        "hertz": hertz.map(|h| hertz_json(&h, case.nu)),
    }))
}

/// The rolling speed, step and wheelset motion of the real-profile benchmark: a wheelset
/// hunting at 200 km/h (kinematic wavelength V/f, lateral amplitude 1 mm, yaw amplitude
/// 2π f Y / V), sampled every h = 1e-4 s from the centred position, with the approach that
/// gives the centred wheel about 56 kN.
const BENCH_SPEED: f64 = 200.0 / 3.6;
const BENCH_STEP: f64 = 1e-4;
const BENCH_HUNT_HZ: f64 = 2.8;
const BENCH_HUNT_Y: f64 = 1e-3;
const BENCH_APPROACH: f64 = 49.5e-6;

/// One step of the real-profile benchmark: the left wheel's gap field, its creepage and the
/// time the geometry took to make it.
struct RealStep {
    field: railcosim_contact::grid::GapField,
    creep: Creepage,
    geometry_ms: f64,
    y: f64,
    yaw: f64,
}

/// The gap fields of steps 0..=n of the hunting wheelset (S1002 on 60E1 1:40, left wheel,
/// pure rolling with the spin φ = ω_wheel·n / V of the contact angle).
fn real_steps(n: usize) -> anyhow::Result<Vec<RealStep>> {
    use railcosim_contact::geometry::{Side, TrackLayout, WheelsetGeometry, WheelsetLayout};
    use railcosim_contact::interpenetration::{PatchOptions, wheelset_patches};
    use railcosim_contact::profile::Profile;
    let layout = WheelsetLayout::default();
    let geom = WheelsetGeometry::new(Profile::s1002(), Profile::rail_60e1(), TrackLayout::default(), layout)?;
    let omega = 2.0 * std::f64::consts::PI * BENCH_HUNT_HZ;
    let psi = BENCH_HUNT_Y * omega / BENCH_SPEED;
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * BENCH_STEP;
        let (y, yaw) = (BENCH_HUNT_Y * (omega * t).sin(), psi * (omega * t).cos());
        let rigid = geom
            .solve(y, yaw)
            .context("rigid contact geometry of the benchmark pose")?;
        let mut pose = rigid.pose;
        pose.z -= BENCH_APPROACH;
        let t0 = Instant::now();
        let fields = wheelset_patches(&geom, &pose, Side::Left, &PatchOptions::default())?;
        let geometry_ms = t0.elapsed().as_secs_f64() * 1e3;
        let Some((_, field)) = fields.into_iter().next() else {
            bail!("no contact patch at step {k} (y = {:.3} mm)", y * 1e3)
        };
        let wp = geom.wheel_placement(&pose, Side::Left);
        // Wheel spin ω = (V / r0) times the axle direction (A's y axis).
        let nrm = field.frame.n;
        let axle_n = (0..3).map(|i| wp.rot[(i, 1)] * nrm[i]).sum::<f64>();
        let creep = Creepage {
            xi: 0.0,
            eta: 0.0,
            phi: axle_n / layout.nominal_radius,
        };
        out.push(RealStep {
            field,
            creep,
            geometry_ms,
            y,
            yaw,
        });
    }
    Ok(out)
}

/// Relative errors of a solution against a reference: Fn, Fy, Mz, pmax; Fx relative to the
/// tangential force (Fx is small in pure rolling).
pub(crate) fn rel_errors(s: &PatchSolution, r: &PatchSolution) -> [f64; 5] {
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-12);
    let ft = r.fx.hypot(r.fy).max(1e-12);
    [
        rel(s.fn_, r.fn_),
        rel(s.fy, r.fy),
        rel(s.mz, r.mz),
        rel(s.pmax, r.pmax),
        (s.fx - r.fx).abs() / ft,
    ]
}

pub(crate) fn errors_json(e: [f64; 5]) -> Value {
    json!({ "fn_rel_err": e[0], "fy_rel_err": e[1], "mz_rel_err": e[2], "pmax_rel_err": e[3], "fx_err_rel_to_ft": e[4] })
}

pub fn bench_contact(args: &BenchContactArgs) -> anyhow::Result<()> {
    let n = args.repeats.max(3);
    let nb = n.min(11);
    let (speed, mu) = (BENCH_SPEED, 0.3);
    let settings = BemSettings {
        shear_modulus: 81.0e9,
        poisson: 0.3,
        normal_control: railcosim_contact::normal::SolverControl {
            tol: args.tol_normal,
            ..BemSettings::default().normal_control
        },
        tangential_control: railcosim_contact::normal::SolverControl {
            tol: args.tol_tangential,
            ..BemSettings::default().tangential_control
        },
        ..BemSettings::default()
    };
    let steps = real_steps(n)?;
    let spec = NormalSpec::Approach(0.0);
    let first = &steps[0];
    // Cold: a fresh solver each time on step 0 (kernels, FFT plans, no warm start).
    let mut cold = Vec::new();
    let mut cold_sol = None;
    for _ in 0..n {
        let t0 = Instant::now();
        let mut bem = BemContact::new(settings)?;
        let s = bem.solve(&first.field, spec, first.creep, speed, mu)?;
        cold.push(t0.elapsed().as_secs_f64() * 1e3);
        cold_sol = Some(s);
    }
    let Some(s0) = cold_sol else {
        bail!("no benchmark solve ran")
    };
    // Warm: one solver through steps 1..=n.
    let mut bem = BemContact::new(settings)?;
    bem.solve(&first.field, spec, first.creep, speed, mu)?;
    let fallbacks0 = bem.fallbacks;
    let (mut warm, mut warm_itn, mut warm_itt) = (Vec::new(), Vec::new(), Vec::new());
    let mut warm_sols = Vec::new();
    for st in &steps[1..] {
        let t0 = Instant::now();
        let s = bem.solve(&st.field, spec, st.creep, speed, mu)?;
        warm.push(t0.elapsed().as_secs_f64() * 1e3);
        warm_itn.push(s.normal_iterations as f64);
        warm_itt.push(s.tangential_iterations as f64);
        warm_sols.push(s);
    }
    let warm_fallbacks = bem.fallbacks - fallbacks0;
    // Baseline: the paper's Gauss–Seidel (normal) and the GS steady-rolling sweeps
    // (tangential) with direct sums on the geometry's potential area, warm-started alike; and
    // the same on the cropped window (what the crop alone gains).
    let gs_timed = |crop: bool| -> anyhow::Result<(Vec<f64>, Vec<PatchSolution>)> {
        let mut gs = BemContact::new(BemSettings {
            solver: Solver::Gs,
            crop,
            ..settings
        })?;
        gs.solve(&first.field, spec, first.creep, speed, mu)?;
        let (mut t, mut sols) = (Vec::new(), Vec::new());
        for st in &steps[1..=nb] {
            let t0 = Instant::now();
            let s = gs.solve(&st.field, spec, st.creep, speed, mu)?;
            t.push(t0.elapsed().as_secs_f64() * 1e3);
            sols.push(s);
        }
        Ok((t, sols))
    };
    let (mut base, base_sols) = gs_timed(false)?;
    let (mut base_crop, _) = gs_timed(true)?;
    // Accuracy: every warm step (and the baseline's) against a tight cold solve of its pose.
    let tight = BemSettings {
        normal_control: railcosim_contact::normal::SolverControl {
            tol: 1e-10,
            max_iter: 2000,
        },
        tangential_control: railcosim_contact::normal::SolverControl {
            tol: 1e-8,
            max_iter: 5000,
        },
        ..settings
    };
    let (mut err, mut err_gs) = ([0.0f64; 5], [0.0f64; 5]);
    for (k, st) in steps[1..].iter().enumerate() {
        let r = BemContact::new(tight)?.solve(&st.field, spec, st.creep, speed, mu)?;
        for (e, v) in err.iter_mut().zip(rel_errors(&warm_sols[k], &r)) {
            *e = e.max(v);
        }
        if let Some(g) = base_sols.get(k) {
            for (e, v) in err_gs.iter_mut().zip(rel_errors(g, &r)) {
                *e = e.max(v);
            }
        }
    }
    let mut geo: Vec<f64> = steps.iter().map(|s| s.geometry_ms).collect();
    let (cold_ms, warm_ms) = (median(&mut cold), median(&mut warm));
    let (baseline_ms, baseline_crop_ms) = (median(&mut base), median(&mut base_crop));
    let last = warm_sols.last().unwrap_or(&s0);
    let stl = &steps[steps.len() - 1];
    let (mut wr_bem, mut wr_fastsim) = (
        wheel_rail_step_times(PatchModel::Bem, n)?,
        wheel_rail_step_times(PatchModel::Fastsim, n)?,
    );
    let quadric = bench_quadric(args, n)?;
    let out = json!({
        "case": "S1002 on 60E1 1:40, left wheel, real-profile gap field (geometry), centred wheelset with 49.5 µm approach (Fn ≈ 56 kN found by the solver), da = 0.75 mm, G = 81 GPa, ν = 0.3, μ = 0.3, 200 km/h, pure rolling with the spin of the contact angle",
        "steps": format!("hunting wheelset, y = {} mm sin(2π {} Hz t), yaw = 2π f y/V cos(2π f t), h = {} s, from the centred pose", BENCH_HUNT_Y * 1e3, BENCH_HUNT_HZ, BENCH_STEP),
        "timed": "cold_ms, warm_ms, baseline_ms: the BEM solve (normal + tangential) of one patch on its given gap field, nothing of the geometry; cold: fresh solver (kernels, FFT plans, no warm start); warm: one solver through the steps (warm start, cached kernels); baseline: Gauss-Seidel normal + tangential with direct sums on the geometry's potential area, warm-started alike",
        "cold_ms": cold_ms, "warm_ms": warm_ms, "baseline_ms": baseline_ms, "speedup": baseline_ms / warm_ms,
        "baseline_cropped_ms": baseline_crop_ms, "speedup_vs_cropped_baseline": baseline_crop_ms / warm_ms,
        "geometry_ms": median(&mut geo),
        "nx": s0.grid.nx, "ny": s0.grid.ny, "elements": s0.grid.len(),
        "solved_nx": s0.solved_grid.nx, "solved_ny": s0.solved_grid.ny,
        "n_contact": s0.n_contact, "n_slip": s0.n_slip,
        "warm_iterations_normal_median": median(&mut warm_itn), "warm_iterations_tangential_median": median(&mut warm_itt),
        "warm_fallbacks": warm_fallbacks,
        "normal_tol": args.tol_normal, "tangential_tol": args.tol_tangential,
        "repeats": n, "baseline_repeats": nb,
        "warm_accuracy_vs_tight_solve": errors_json(err),
        "baseline_accuracy_vs_tight_solve": errors_json(err_gs),
        "patch": patch_json(&s0, [0.0, 0.0, 0.0], "bem-fast"),
        "last_step": { "y_mm": stl.y * 1e3, "yaw_mrad": stl.yaw * 1e3, "fn": last.fn_, "fy": last.fy, "mz": last.mz, "pmax_mpa": last.pmax * 1e-6, "phi": stl.creep.phi },
        "wheel_rail_step_bem_ms": median(&mut wr_bem),
        "wheel_rail_step_fastsim_ms": median(&mut wr_fastsim),
        "wheel_rail_case": "S1002 on 60E1 1:40 from the poses (geometry, gap field, solve; as in a coupled step), centred, 49.5 µm approach (≈ 56 kN), height perturbed by ±1 µm per step",
        "quadric": quadric,
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    println!("bench contact: S1002 on 60E1 1:40, real-profile gap field, centred, 200 km/h, pure rolling + spin");
    println!(
        "  grid {} x {} (da 0.75 mm; solved on a {} x {} window), {} elements in contact, {} in slip",
        s0.grid.nx, s0.grid.ny, s0.solved_grid.nx, s0.solved_grid.ny, s0.n_contact, s0.n_slip
    );
    println!(
        "  Fn {:.0} N  Fy {:.1} N  Mz {:.3} N·m  pmax {:.1} MPa  (phi {:.4} 1/m)",
        s0.fn_,
        s0.fy,
        s0.mz,
        s0.pmax * 1e-6,
        first.creep.phi
    );
    println!(
        "  BEM solve (normal + tangential on the given gap): cold {cold_ms:.3} ms   warm {warm_ms:.3} ms   baseline (GS) {baseline_ms:.3} ms   speed-up {:.1}x",
        baseline_ms / warm_ms
    );
    println!(
        "  GS on the cropped window {baseline_crop_ms:.3} ms ({:.1}x); geometry (gap field) {:.3} ms per step; medians of {n} (baseline {nb})",
        baseline_crop_ms / warm_ms,
        f(&out, "geometry_ms")
    );
    println!(
        "  warm iterations (median) normal {} tangential {}, fallbacks {warm_fallbacks}; tolerances normal {:e}, tangential {:e}",
        out["warm_iterations_normal_median"],
        out["warm_iterations_tangential_median"],
        args.tol_normal,
        args.tol_tangential
    );
    for (name, e) in [("warm", err), ("GS", err_gs)] {
        println!(
            "  {name} vs tight solve (max over steps, relative): Fn {:.1e}  Fy {:.1e}  Mz {:.1e}  pmax {:.1e}  Fx/|Ft| {:.1e}",
            e[0], e[1], e[2], e[3], e[4]
        );
    }
    println!(
        "  one coupled step on the real profiles (geometry + solve): BEM {:.3} ms, FASTSIM {:.3} ms",
        f(&out, "wheel_rail_step_bem_ms"),
        f(&out, "wheel_rail_step_fastsim_ms")
    );
    let q = &out["quadric"];
    println!(
        "  quadric (Hertz-equivalent, {} x {}, {} in contact): cold {:.3} ms  warm {:.3} ms  GS {:.3} ms  speed-up {:.1}x",
        q["nx"],
        q["ny"],
        q["n_contact"],
        f(q, "cold_ms"),
        f(q, "warm_ms"),
        f(q, "baseline_ms"),
        f(q, "speedup")
    );
    Ok(())
}
