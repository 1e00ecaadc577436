//! `railcosim sweep SCENARIO --speeds-kmh FROM:TO:STEP`: runs a scenario at a series of
//! speeds, classifies the motion of the leading wheelset after the transient (decaying or
//! persistent hunting, with its limit-cycle amplitude), reports the nonlinear critical speed
//! (the lowest speed with persistent hunting) and plots all phase portraits of `ws1.y` versus
//! its rate in one figure.
//!
//! Classification: the last `tail` fraction of the history (default 25 %) is the limit-cycle
//! window; A_tail is the largest |ws1.y| there and A_prev the largest |ws1.y| in the window of
//! the same length before it. The motion hunts persistently when A_tail >= `min_amplitude`
//! (default 0.5 mm) and A_tail >= 0.9 A_prev (not decaying); otherwise it decays.
//!
//! Every speed runs in `<sweep folder>/<v>kmh/`. A run that fails does not stop the sweep; an
//! interrupt (SIGINT, SIGTERM) ends the run at hand as `railcosim run` does and stops the
//! sweep. Either way the finished runs stay, `sweep.json` lists the speeds without a finished
//! run (`missing_speeds_kmh`), and `--resume DIR` runs only those again (reusing every run of
//! DIR whose `summary.json` says `ok`).

use std::path::{Path, PathBuf};

use anyhow::bail;
use clap::Args;
use railcosim_shared::output::Table;
use serde::Serialize;

use crate::cmd::run::{execute, prepare};

/// The step at which the nonlinear critical speed of the coach is converged, s (the study's
/// hunting step, `study::hunting::HUNTING_STEP_S`; docs/study.md).
pub const CRITICAL_STEP_S: f64 = crate::cmd::study::hunting::HUNTING_STEP_S;

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Scenario file or built-in name (usually `hunting`).
    pub scenario: String,
    /// Speeds in km/h as FROM:TO:STEP (km/h on this option only; scenario keys are SI).
    #[arg(long)]
    pub speeds_kmh: String,
    /// Override a scenario key for every run.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Folder of the sweep (default runs/sweep-<scenario>-<time>); refused if not empty.
    #[arg(long, conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the sweep in DIR: reuse its finished runs, run the missing speeds.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Empty a non-empty --out folder first.
    #[arg(long)]
    pub force: bool,
    /// Smallest limit-cycle amplitude counted as hunting, mm.
    #[arg(long, default_value_t = 0.5)]
    pub min_amplitude_mm: f64,
    /// Fraction of the history taken as the limit-cycle window.
    #[arg(long, default_value_t = 0.25)]
    pub tail: f64,
    /// Print the sweep results as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Result at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedResult {
    pub speed_kmh: f64,
    pub status: String,
    pub hunting: bool,
    /// Largest |ws1.y| in the limit-cycle window, mm.
    pub amplitude_mm: f64,
    /// Largest |ws1.y| in the window before it, mm.
    pub previous_amplitude_mm: f64,
    pub run_dir: String,
    pub error: Option<String>,
}

#[derive(Debug, Serialize)]
pub struct SweepReport {
    pub scenario: String,
    pub speeds: Vec<SpeedResult>,
    /// Lowest speed with persistent hunting, km/h.
    pub critical_speed_kmh: Option<f64>,
    /// Speeds without a finished run (failed, interrupted or not run): `--resume` runs them.
    pub missing_speeds_kmh: Vec<f64>,
    /// Fastest speed below it at which the motion decays, km/h (None: the slowest speed of
    /// the range already hunts, so the critical speed is at or below it).
    pub decaying_below_kmh: Option<f64>,
    pub plot: Option<String>,
}

/// Parses FROM:TO:STEP into the list of values (`crate::range`), at most 1000.
pub fn parse_range(spec: &str, what: &str) -> anyhow::Result<Vec<f64>> {
    crate::range::parse(spec, what, 1000)
}

/// Limit-cycle amplitude of `y` in the last `tail` fraction and in the window before it.
pub fn amplitudes(y: &[f64], tail: f64) -> (f64, f64) {
    let n = y.len();
    let w = ((n as f64 * tail) as usize).clamp(1, n / 2);
    let max_abs = |s: &[f64]| s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    (max_abs(&y[n - w..]), max_abs(&y[n - 2 * w..n - w]))
}

pub fn command(args: &SweepArgs) -> anyhow::Result<()> {
    let speeds = parse_range(&args.speeds_kmh, "--speeds-kmh")?;
    if !(0.0..1.0).contains(&args.tail) || args.tail <= 0.0 {
        bail!("--tail must be in (0, 1), got {}", args.tail);
    }
    // Check the scenario once with the first speed before anything runs.
    let mut sets = args.set.clone();
    sets.push(format!("vehicle.speed={}", speeds[0] / 3.6));
    let first = prepare(Some(&args.scenario), &sets)?;
    let name = first.name.clone();
    if first.run.step > CRITICAL_STEP_S * (1.0 + 1e-9) {
        eprintln!(
            "note: run.step = {:.1e} s; the onset of hunting converges at {CRITICAL_STEP_S:.0e} s (the RR coach \
             hunts at 250 km/h with 5e-4 s and decays with 2.5e-4 and 1e-4 s): for a critical speed add \
             --set run.step={CRITICAL_STEP_S:.0e}",
            first.run.step
        );
    }
    let root = match (&args.resume, &args.out) {
        (Some(dir), _) => {
            if !dir.is_dir() {
                bail!("--resume {}: no such sweep folder", dir.display());
            }
            dir.clone()
        }
        (None, Some(dir)) => {
            crate::cmd::run::prepare_out_dir(dir, args.force, 0)?;
            dir.clone()
        }
        (None, None) => {
            let dir = PathBuf::from("runs").join(format!("sweep-{name}-{}", crate::cmd::run::stamp()));
            crate::cmd::run::prepare_out_dir(&dir, false, 0)?;
            dir
        }
    };
    crate::procset::install_signal_handlers();
    let bar = crate::progress::bar(
        speeds.len() as u64,
        "sweep",
        "speeds",
        crate::progress::RateFrom::Now,
        false,
    );
    let mut results = Vec::new();
    let mut portraits: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut reused = 0;
    for &v in &speeds {
        if crate::procset::interrupted() {
            break;
        }
        bar.set_message(format!("sweep {v:.0} km/h"));
        let mut sets = args.set.clone();
        sets.push(format!("vehicle.speed={}", v / 3.6));
        let checked = prepare(Some(&args.scenario), &sets)?;
        let dir = root.join(format!("{v:.0}kmh"));
        let finished = args.resume.is_some() && finished_run(&dir);
        let (status, error) = if finished {
            reused += 1;
            ("ok".to_string(), None)
        } else {
            crate::cmd::run::prepare_out_dir(&dir, true, crate::cmd::run::needed_bytes(&checked))?;
            let summary = execute(&checked, &dir, &Default::default(), true, Vec::new())?;
            (summary.status, summary.error)
        };
        let table = Table::read_csv(&dir.join("timeseries.csv")).ok();
        let (a, prev, portrait) = match table
            .as_ref()
            .and_then(|t| Some((t.series("ws1.y")?, t.series("ws1.y_dot")?)))
        {
            Some((y, ydot)) if y.len() >= 8 => {
                let (a, prev) = amplitudes(&y, args.tail);
                let start = y.len() - ((y.len() as f64 * args.tail * 2.0) as usize).min(y.len());
                let pts: Vec<(f64, f64)> = y[start..]
                    .iter()
                    .zip(&ydot[start..])
                    .map(|(a, b)| (a * 1e3, *b))
                    .collect();
                (a, prev, pts)
            }
            _ => (f64::NAN, f64::NAN, Vec::new()),
        };
        let ok = error.is_none();
        let hunting = ok && a * 1e3 >= args.min_amplitude_mm && a >= 0.9 * prev;
        results.push(SpeedResult {
            speed_kmh: v,
            status,
            hunting,
            amplitude_mm: a * 1e3,
            previous_amplitude_mm: prev * 1e3,
            run_dir: dir.display().to_string(),
            error,
        });
        portraits.push((format!("{v:.0} km/h"), portrait));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let critical = results.iter().find(|r| r.hunting).map(|r| r.speed_kmh);
    // The critical speed lies between the fastest decaying speed below the first hunting one
    // and that one; if the slowest speed already hunts, only an upper bound is known.
    let below = critical.and_then(|vc| {
        results
            .iter()
            .filter(|r| r.speed_kmh < vc && r.error.is_none() && !r.hunting)
            .map(|r| r.speed_kmh)
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
    });
    let plot = plot_portraits(&root, &name, &portraits)
        .map(|p| p.display().to_string())
        .ok();
    let missing: Vec<f64> = speeds
        .iter()
        .copied()
        .filter(|v| !results.iter().any(|r| r.speed_kmh == *v && r.status == "ok"))
        .collect();
    let report = SweepReport {
        scenario: name.clone(),
        speeds: results,
        critical_speed_kmh: critical,
        missing_speeds_kmh: missing.clone(),
        decaying_below_kmh: below,
        plot,
    };
    std::fs::write(root.join("sweep.json"), serde_json::to_string_pretty(&report)?)?;
    eprintln!("sweep of {name}: {}", root.display());
    eprintln!(
        "  {:>9} {:>8} {:>14} {:>10}",
        "km/h", "motion", "amplitude mm", "status"
    );
    for r in &report.speeds {
        let motion = if r.hunting { "hunting" } else { "decays" };
        eprintln!(
            "  {:>9.1} {:>8} {:>14.3} {:>10}",
            r.speed_kmh, motion, r.amplitude_mm, r.status
        );
        if let Some(e) = &r.error {
            eprintln!("            {e}");
        }
    }
    match critical {
        Some(v) => {
            eprintln!("  nonlinear critical speed (lowest speed with persistent hunting): {v:.1} km/h");
            match below {
                Some(b) => {
                    eprintln!("  (the motion decays at {b:.1} km/h: the critical speed lies in ({b:.1}, {v:.1}] km/h)")
                }
                None => eprintln!(
                    "  (it hunts already at the slowest speed of the range: the critical speed is at or below {v:.1} km/h; extend --speeds-kmh downwards)"
                ),
            }
        }
        None => eprintln!("  no persistent hunting in this range"),
    }
    if let Some(p) = &report.plot {
        eprintln!("  phase portraits: {p}");
    }
    if reused > 0 {
        eprintln!("  reused {reused} finished run(s) of {}", root.display());
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    }
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(|v| format!("{v:.0}")).collect();
        let sets: String = args.set.iter().map(|s| format!(" --set {s}")).collect();
        eprintln!(
            "  missing speeds (km/h): {}; run them with: railcosim sweep {} --speeds-kmh {}{sets} --resume {}",
            list.join(", "),
            args.scenario,
            args.speeds_kmh,
            root.display()
        );
        if crate::procset::interrupted() {
            bail!("sweep interrupted; finished runs are kept in {}", root.display());
        }
    }
    Ok(())
}

/// Whether `dir` holds a run that ended well (its `summary.json` says `ok`).
fn finished_run(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|s| s["status"] == "ok")
        && dir.join("timeseries.csv").exists()
}

fn plot_portraits(root: &Path, name: &str, portraits: &[(String, Vec<(f64, f64)>)]) -> anyhow::Result<PathBuf> {
    use crate::plot::{Chart, Series, line_chart};
    let mut chart = Chart::new(
        format!("{name}: phase portraits of the leading wheelset (last part of each run)"),
        "ws1.y (mm)",
        "d(ws1.y)/dt (m/s)",
    );
    // One colour per speed along a colour map (slow: dark, fast: light), so that any number
    // of speeds stays readable.
    let n = portraits.len().max(2) - 1;
    for (k, (label, pts)) in portraits.iter().enumerate().filter(|(_, (_, p))| !p.is_empty()) {
        let rgb = crate::plot::colour_map(0.9 * k as f64 / n as f64);
        chart = chart.with(Series::line(label.clone(), pts.clone()).with_rgb(rgb));
    }
    let png = root.join("phase_portraits.png");
    line_chart(&png, &chart)?;
    line_chart(&root.join("phase_portraits.svg"), &chart)?;
    Ok(png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_inclusively() {
        assert_eq!(parse_range("250:450:25", "x").unwrap().len(), 9);
        assert_eq!(parse_range("300:300:10", "x").unwrap(), vec![300.0]);
        assert!(parse_range("300:200:10", "x").is_err());
        assert!(parse_range("300:400", "x").is_err());
        assert!(parse_range("300:400:0", "x").is_err());
    }

    #[test]
    fn amplitudes_tell_decay_from_limit_cycle() {
        let t: Vec<f64> = (0..4000).map(|i| i as f64 * 1e-3).collect();
        let decaying: Vec<f64> = t.iter().map(|t| 3e-3 * (-t).exp() * (20.0 * t).sin()).collect();
        let (a, p) = amplitudes(&decaying, 0.25);
        assert!(a < 0.9 * p);
        let cycle: Vec<f64> = t.iter().map(|t| 5e-3 * (20.0 * t).sin()).collect();
        let (a, p) = amplitudes(&cycle, 0.25);
        assert!((a - 5e-3).abs() < 1e-5 && a >= 0.9 * p);
    }
}
