//! `railcosim bench track`: one macro step of the flexible track with 8 moving wheels, as the
//! track process takes it (`TrackModel::rail_states` + `advance` of the flexible track model).

use std::time::Instant;

use anyhow::bail;
use clap::Args;
use railcosim_shared::{ContactResult, MAX_PATCHES, Patch, RailState, RunConfig, ScenarioDoc};
use railcosim_track::config::TrackConfig;
use serde_json::json;

/// `railcosim bench track [--sleepers N] [--steps N] [--evict-mib N] [--json]`
#[derive(Debug, Args)]
pub struct BenchTrackArgs {
    /// Sleepers on the ring (64 or 128: the ring must hold the coach)
    #[arg(long, default_value_t = 128)]
    pub sleepers: usize,
    /// Timed macro steps
    #[arg(long, default_value_t = 2000)]
    pub steps: usize,
    /// Macro step, s
    #[arg(long, default_value_t = 1e-4)]
    pub step: f64,
    /// Between the timed steps, write over a buffer of this many MiB (outside the timing): the
    /// track's caches cold as in a run, where other processes run between its steps (0: hot)
    #[arg(long, default_value_t = 0)]
    pub evict_mib: usize,
    /// Print the results as JSON on stdout instead of the summary
    #[arg(long)]
    pub json: bool,
}

/// Times one macro step of the flexible track under the coach's 8 wheels at 200 km/h (the
/// coach's layout), as the track process takes it: the rail states under the wheels, then the
/// step with contact results of 80 kN at the rail heads (one patch each, the Hertzian
/// linearisation of the coupling).
pub fn bench_track(a: &BenchTrackArgs) -> anyhow::Result<()> {
    if !(a.step > 0.0 && a.step <= 1e-2) {
        bail!("--step {} s is out of range (expected 0 < step <= 0.01 s)", a.step);
    }
    if !(10..=1_000_000).contains(&a.steps) {
        bail!("--steps {} is out of range (expected 10 to 1e6)", a.steps);
    }
    if a.evict_mib > 1024 {
        bail!("--evict-mib {} is out of range (expected 0 to 1024)", a.evict_mib);
    }
    let mut evict = vec![0u8; a.evict_mib << 20];
    let text = format!(
        "[run]\nstep = {}\n[vehicle]\nmodel = \"coach\"\nspeed = {}\n[track]\nmodel = \"flexible\"\nsleepers = {}\n",
        a.step,
        200.0 / 3.6,
        a.sleepers
    );
    let doc = ScenarioDoc::parse(&text, "bench track")?;
    let cfg = TrackConfig::from_doc(&doc)?;
    let TrackConfig::Flexible(flex) = &cfg else {
        bail!("not the flexible track")
    };
    let ring = flex.ring()?;
    let run = RunConfig::from_doc(&doc)?;
    let layout = railcosim_shared::VehicleLayout::from_doc(&doc)?;
    let t0 = Instant::now();
    let mut track = cfg.build_for(&run, layout.speed, &layout.wheelset_x)?;
    let setup = t0.elapsed();
    let mut rails = vec![RailState::default(); layout.wheels];
    let mut contacts = vec![ContactResult::default(); layout.wheels];
    let mut times = Vec::with_capacity(a.steps);
    let mut sink = 0.0;
    for n in 0..a.steps {
        let start = Instant::now();
        track.rail_states(&mut rails);
        for (i, (c, r)) in contacts.iter_mut().zip(&rails).enumerate() {
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            let d = r.displacement;
            let point = [r.track_x + d[0], side * 0.75 + d[1], d[2]];
            let mut patches = [Patch::default(); MAX_PATCHES];
            patches[0].point = point;
            patches[0].normal = [0.0, 0.0, 1.0];
            patches[0].normal_force = 80e3;
            *c = ContactResult {
                contact: i as u32,
                n_patches: 1,
                patches,
                force: [0.0, 0.0, 80e3],
                reference_point: point,
                ..Default::default()
            };
            sink += d[2];
        }
        track.advance(n as u64, &contacts).map_err(|e| anyhow::anyhow!("{e}"))?;
        times.push(start.elapsed().as_secs_f64() * 1e6);
        if !evict.is_empty() {
            let v = (n % 251) as u8;
            evict.iter_mut().step_by(64).for_each(|b| *b = b.wrapping_add(v));
            std::hint::black_box(&mut evict);
        }
    }
    let mut sorted = times.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| sorted[((sorted.len() - 1) as f64 * p).round() as usize];
    let out = json!({
        "sleepers": a.sleepers,
        "steps": a.steps,
        "evict_mib": a.evict_mib,
        "step_s": a.step,
        "max_freq_hz": flex.max_freq,
        "rail_coordinates_per_rail": ring.rail_coordinates(),
        "largest_block": ring.largest_block(),
        "setup_s": setup.as_secs_f64(),
        "p50_us": q(0.5),
        "p90_us": q(0.9),
        "p99_us": q(0.99),
        "mean_head_displacement_m": sink / (layout.wheels as f64 * a.steps as f64),
        "machine": super::machine::Machine::read(),
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "Flexible track, {} sleepers, modes to {:.0} Hz: {} rail coordinates per rail, blocks up to {} unknowns (setup {:.2} s):",
        a.sleepers,
        flex.max_freq,
        ring.rail_coordinates(),
        ring.largest_block(),
        setup.as_secs_f64()
    );
    println!(
        "  one macro step with {} moving wheels: p50 {:.0} µs, p90 {:.0} µs, p99 {:.0} µs ({} steps{})",
        layout.wheels,
        q(0.5),
        q(0.9),
        q(0.99),
        a.steps,
        if a.evict_mib > 0 {
            format!(", {} MiB written over between steps", a.evict_mib)
        } else {
            String::new()
        }
    );
    println!("  machine: {}", super::machine::Machine::read().line());
    Ok(())
}
