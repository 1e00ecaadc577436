//! `railcosim bench track`: one macro step of the flexible track with 8 moving wheels.

use std::time::Instant;

use anyhow::bail;
use clap::Args;
use serde_json::json;

use crate::cmd::track::*;

/// `railcosim bench track [--sleepers N] [--steps N] [--json]`
#[derive(Debug, Args)]
pub struct BenchTrackArgs {
    /// Sleepers on the ring
    #[arg(long, default_value_t = 128)]
    pub sleepers: usize,
    /// Timed macro steps
    #[arg(long, default_value_t = 2000)]
    pub steps: usize,
    /// Macro step, s
    #[arg(long, default_value_t = 1e-4)]
    pub step: f64,
    /// Print the results as JSON on stdout instead of the summary
    #[arg(long)]
    pub json: bool,
}

/// Times one macro step of the flexible track with the coach's 8 wheels moving at 200 km/h
/// (wheelsets at 0, 2.5, 19.0, 21.5 m: bogie wheelbase 2.5 m, bogie centres 19 m apart): the
/// rail heads' states under the 8 wheels, then the step with their forces (80 kN down each).
pub fn bench_track(a: &BenchTrackArgs) -> anyhow::Result<()> {
    if !(a.step > 0.0 && a.step <= 1e-2) {
        bail!("--step {} s is out of range (expected 0 < step <= 0.01 s)", a.step);
    }
    if !(10..=1_000_000).contains(&a.steps) {
        bail!("--steps {} is out of range (expected 10 to 1e6)", a.steps);
    }
    let (track, _) = ring_track(a.sleepers, 10e-3)?;
    let t0 = Instant::now();
    let mut tt = railcosim_track::flexible::TimeTrack::new(&track, a.step, true)?;
    let setup = t0.elapsed();
    let v0 = 200.0 / 3.6;
    let xs = [0.0, 2.5, 19.0, 21.5];
    let mut times = Vec::with_capacity(a.steps);
    let mut sink = 0.0;
    for n in 0..a.steps {
        let t = (n + 1) as f64 * a.step;
        let start = Instant::now();
        let mut loads = [railcosim_track::flexible::WheelLoad {
            rail: 0,
            x: 0.0,
            force: [0.0, 0.0],
        }; 8];
        for (w, load) in loads.iter_mut().enumerate() {
            let x = v0 * t + xs[w / 2];
            let (u, _v) = tt.head(w % 2, x);
            sink += u[1];
            *load = railcosim_track::flexible::WheelLoad {
                rail: w % 2,
                x,
                force: [0.0, -80e3],
            };
        }
        tt.step(&loads);
        times.push(start.elapsed().as_secs_f64() * 1e6);
    }
    let mut sorted = times.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| sorted[((sorted.len() - 1) as f64 * p).round() as usize];
    let out = json!({
        "sleepers": a.sleepers,
        "steps": a.steps,
        "step_s": a.step,
        "rail_coordinates_per_rail": track.rail_coordinates(),
        "largest_block": track.largest_block(),
        "setup_s": setup.as_secs_f64(),
        "p50_us": q(0.5),
        "p90_us": q(0.9),
        "p99_us": q(0.99),
        "mean_head_deflection_m": -sink / (8.0 * a.steps as f64),
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "Flexible track, {} sleepers, {} rail coordinates per rail, blocks up to {} unknowns (setup {:.2} s):",
        a.sleepers,
        track.rail_coordinates(),
        track.largest_block(),
        setup.as_secs_f64()
    );
    println!(
        "  one macro step with 8 moving wheels: p50 {:.0} µs, p90 {:.0} µs, p99 {:.0} µs ({} steps)",
        q(0.5),
        q(0.9),
        q(0.99),
        a.steps
    );
    Ok(())
}
