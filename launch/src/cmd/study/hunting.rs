//! Permanent hunting (Kaiser 2012 §3.2): the coach of one configuration at a speed, the leading
//! wheelset disturbed laterally by 3 mm (the built-in `hunting` scenario), classified by the
//! vehicle's run summary after the transient (`results.hunting`: the largest |ws1.y| of the
//! last window above the threshold and not shrinking against the window before it), with the
//! limit cycle's amplitude and zero-crossing frequency.
//!
//! The nonlinear critical speed is bracketed by bisection between a speed at which the motion
//! decays and one at which it hunts, to a stated resolution. It starts from the sweep: the
//! slowest hunting speed there is the upper end; the lower end is the fastest decaying speed
//! below it, or, if there is none, a speed well below (`--bisect-from-kmh`) that must decay —
//! run only if the bisection never finds a decaying speed (otherwise that run is the lower end).
//! Bisection assumes one transition in the bracket; a speed that hunts below one that decays
//! (a hysteresis of the limit cycle) stays visible in the list of runs.

use std::path::Path;

/// The step of the hunting runs of RR, FR and RF, s ([`FF_HUNTING_STEP_S`] for FF). The
/// `hunting` scenario's 5e-4 s converges the 400 km/h limit cycle but not the onset of hunting:
/// the RR coach at 250 km/h, 3 mm disturbance, FASTSIM, hunts at ±7.1 mm with 5e-4 s and decays
/// with 2.5e-4 s and 1e-4 s (at 280 km/h it hunts, ±7.5 mm, with 1e-4 s); the explicit coupling
/// of the light rigid-rails body (89 kg laterally on 27.6 MN/m, behind a 1e9 N/m contact) feeds
/// the hunting mode at the large step. Flexible wheelsets need 1e-4 s anyway
/// (`railcosim_vehicle::config::FLEXIBLE_MAX_STEP_S`), so these configurations differ only in
/// their flexibilities, not in their step (docs/study.md).
pub const HUNTING_STEP_S: f64 = 1.0e-4;

/// The step of FF's hunting runs, s. With flexible wheelsets on the flexible track the rim
/// section (about 28 kg laterally at the contact) meets the rail head (about 5 kg) in the stiff
/// flange contact; their coupled contact mode, near 2 kHz, is beyond what the explicit
/// coupling resolves at 1e-4 s. At 400 km/h (FASTSIM, 3 s) the leading wheels' peak normal
/// force is 446–459 kN at 1e-4 s, 123–127 kN at 5e-5 s and 123–127 kN at 2.5e-5 s; the limit
/// cycle 13.155 / 13.388 / 13.386 mm (docs/study.md). RR, FR and RF agree within 5 % at 1e-4 s
/// and 5e-5 s and keep [`HUNTING_STEP_S`].
pub const FF_HUNTING_STEP_S: f64 = 5.0e-5;

/// The BEM's tolerances in the study's hunting runs (`contact.bem_normal_tol`,
/// `contact.bem_tangential_tol`), tenfold the scenario defaults (1e-6, 1e-5): the 10 s FF run at
/// 400 km/h and 5e-5 s gives the same limit cycle (±13.5 mm at 5.50 Hz), the same peak forces
/// (122–127 kN Fn, 92.1–96.2 kN |Fy| on the leading wheels) and the same power density maxima
/// to the printed digits in 574 s instead of 728 s (docs/study.md). Centred running, whose
/// patches the report shows, keeps the defaults.
pub const HUNTING_BEM_TOLERANCES: [(&str, f64); 2] =
    [("contact.bem_normal_tol", 1e-5), ("contact.bem_tangential_tol", 1e-4)];

/// The step of `config`'s hunting runs, s.
pub fn hunting_step(config: super::config::Config) -> f64 {
    match config {
        super::config::Config::FF => FF_HUNTING_STEP_S,
        _ => HUNTING_STEP_S,
    }
}

use railcosim_shared::output::Table;
use serde::Serialize;

use super::Study;
use super::config::Config;

/// One hunting run.
#[derive(Debug, Clone, Serialize)]
pub struct HuntPoint {
    pub kmh: f64,
    pub hunting: bool,
    pub amplitude_mm: Option<f64>,
    pub frequency_hz: Option<f64>,
    /// Largest |lateral force| on the leading left wheel (contact 0), kN: the flange impacts.
    pub max_lateral_force_kn: Option<f64>,
    pub status: String,
    pub error: Option<String>,
    pub run_dir: String,
    /// Part of the sweep (true) or of the bisection (false).
    pub sweep: bool,
    /// The phase portrait (ws1.y mm, d(ws1.y)/dt m/s) of the last half of the run.
    #[serde(skip)]
    pub portrait: Vec<(f64, f64)>,
}

/// Runs `config` at `kmh` in `dir`.
pub fn run(study: &Study, config: Config, kmh: f64, dir: &Path, sweep: bool) -> anyhow::Result<HuntPoint> {
    let mut sets = config.sets();
    sets.retain(|s| !s.starts_with("run.step="));
    sets.push(format!("run.step={}", hunting_step(config)));
    sets.push(format!("vehicle.speed={}", kmh / 3.6));
    sets.push(format!("run.duration={}", study.hunting_duration_s));
    sets.push(format!("contact.model={}", study.hunting_contact));
    if study.hunting_contact == "bem" {
        sets.extend(HUNTING_BEM_TOLERANCES.iter().map(|(k, v)| format!("{k}={v}")));
    }
    let summary = study.execute("hunting", &sets, dir)?;
    let results = &summary.results;
    let ok = summary.error.is_none();
    let portrait = portrait(dir)
        .unwrap_or_default()
        .iter()
        .map(|&[_, y, v]| (y * 1e3, v))
        .collect();
    Ok(HuntPoint {
        kmh,
        hunting: ok && results.get("hunting").and_then(|v| v.as_bool()).unwrap_or(false),
        amplitude_mm: results.get("limit_cycle_amplitude_mm").and_then(|v| v.as_f64()),
        frequency_hz: results.get("ws1_frequency_hz").and_then(|v| v.as_f64()),
        max_lateral_force_kn: results
            .get("max_lateral_force_n")
            .and_then(|v| v.as_array()?.first()?.as_f64())
            .map(|f| f * 1e-3),
        status: summary.status.clone(),
        error: summary.error.clone(),
        run_dir: dir.display().to_string(),
        sweep,
        portrait,
    })
}

/// What a packed hunting run keeps of its time histories (`railcosim study pack`): `t` (s),
/// `ws1.y` (m) and `ws1.y_dot` (m/s) over the last half of the run, the report's phase portrait.
pub const PORTRAIT_FILE: &str = "portrait.csv";

/// The phase portrait of the hunting run in `dir`, rows [t s, ws1.y m, d(ws1.y)/dt m/s] over
/// the last half of the run: from its `timeseries.csv`, or, for a packed run, which has none,
/// from its [`PORTRAIT_FILE`]. None if neither can be read.
pub fn portrait(dir: &Path) -> Option<Vec<[f64; 3]>> {
    let (table, whole_run) = match Table::read_csv(&dir.join("timeseries.csv")) {
        Ok(t) => (t, true),
        Err(_) => (Table::read_csv(&dir.join(PORTRAIT_FILE)).ok()?, false),
    };
    let (t, y, v) = (table.series("t")?, table.series("ws1.y")?, table.series("ws1.y_dot")?);
    let start = if whole_run { y.len() / 2 } else { 0 };
    Some((start..y.len()).map(|i| [t[i], y[i], v[i]]).collect())
}

/// Writes `rows` of [`portrait`] as [`PORTRAIT_FILE`] in `dir`, six significant digits (far
/// below a plot's resolution; the packed file is about a third of the full precision's size).
pub fn write_portrait(dir: &Path, rows: &[[f64; 3]]) -> std::io::Result<()> {
    use std::fmt::Write as _;
    let mut text = String::from("t,ws1.y,ws1.y_dot\n");
    for [t, y, v] in rows {
        let _ = writeln!(text, "{t:.5},{y:.5e},{v:.5e}");
    }
    std::fs::write(dir.join(PORTRAIT_FILE), text)
}

/// The bracket [decays, hunts] of the critical speed, km/h (None: that end is not known).
pub type Bracket = [Option<f64>; 2];

/// Brackets the critical speed to `resolution` km/h by bisection, starting from the runs
/// `known` and running more with `run` (which returns the run at a speed). Returns the bracket;
/// both of its ends are runs (the lower one decaying, the upper one hunting).
pub fn bisect(
    known: &mut Vec<HuntPoint>,
    from_kmh: f64,
    resolution: f64,
    mut run: impl FnMut(f64) -> anyhow::Result<HuntPoint>,
) -> anyhow::Result<Bracket> {
    let valid = |p: &&HuntPoint| p.error.is_none();
    let Some(mut hi) = known
        .iter()
        .filter(valid)
        .filter(|p| p.hunting)
        .map(|p| p.kmh)
        .reduce(f64::min)
    else {
        // Nothing hunts: the critical speed is above the fastest decaying speed.
        let lo = known.iter().filter(valid).map(|p| p.kmh).reduce(f64::max);
        return Ok([lo, None]);
    };
    // The lower end: the fastest decaying run below `hi`, or `from_kmh`, taken as decaying
    // until a run shows it: it is run only if every bisection step hunts (the bracket's lower
    // end is then still `from_kmh`), otherwise the bracket's lower end is a decaying run anyway.
    let (mut lo, mut lo_run) = match known
        .iter()
        .filter(valid)
        .filter(|p| !p.hunting && p.kmh < hi)
        .map(|p| p.kmh)
        .reduce(f64::max)
    {
        Some(lo) => (lo, true),
        None if from_kmh < hi => (from_kmh, false),
        None => return Ok([None, Some(hi)]),
    };
    while hi - lo > resolution {
        // The middle, on a whole km/h.
        let mid = (0.5 * (lo + hi)).round().clamp(lo + 1.0, hi - 1.0);
        let p = run(mid)?;
        let (hunts, failed) = (p.hunting, p.error.is_some());
        known.push(p);
        if failed {
            break;
        }
        if hunts {
            hi = mid;
        } else {
            (lo, lo_run) = (mid, true);
        }
    }
    if !lo_run {
        let p = run(lo)?;
        let (hunts, failed) = (p.hunting, p.error.is_some());
        known.push(p);
        if failed {
            return Ok([None, Some(hi)]);
        }
        if hunts {
            return Ok([None, Some(lo)]);
        }
    }
    Ok([Some(lo), Some(hi)])
}

/// Runs of bisection needed from a bracket of `width` km/h to `resolution`.
pub fn bisection_runs(width: f64, resolution: f64) -> u64 {
    if width <= resolution {
        0
    } else {
        (width / resolution).log2().ceil() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(kmh: f64, critical: f64) -> HuntPoint {
        HuntPoint {
            kmh,
            hunting: kmh >= critical,
            amplitude_mm: None,
            frequency_hz: None,
            max_lateral_force_kn: None,
            status: "ok".into(),
            error: None,
            run_dir: String::new(),
            sweep: false,
            portrait: Vec::new(),
        }
    }

    #[test]
    fn bisection_brackets_the_transition_to_the_resolution() {
        let critical = 237.4;
        let mut known: Vec<HuntPoint> = [330.0, 365.0, 400.0].iter().map(|v| point(*v, critical)).collect();
        let mut runs = 0;
        let b = bisect(&mut known, 100.0, 5.0, |v| {
            runs += 1;
            Ok(point(v, critical))
        })
        .unwrap();
        let (lo, hi) = (b[0].unwrap(), b[1].unwrap());
        assert!(lo < critical && critical <= hi && hi - lo <= 5.0, "{b:?}");
        assert!(runs <= 1 + bisection_runs(230.0, 5.0), "{runs} runs");
    }

    #[test]
    fn the_start_speed_is_run_only_when_no_bisection_step_decays() {
        let ran = |critical: f64| {
            let mut known = vec![point(330.0, critical)];
            let mut speeds = Vec::new();
            let b = bisect(&mut known, 200.0, 10.0, |v| {
                speeds.push(v);
                Ok(point(v, critical))
            })
            .unwrap();
            (b, speeds)
        };
        // A step decays: the lower end is that run, 200 km/h is never run.
        let (b, speeds) = ran(262.0);
        assert!(!speeds.contains(&200.0), "{speeds:?}");
        let (lo, hi) = (b[0].unwrap(), b[1].unwrap());
        assert!(lo < 262.0 && 262.0 <= hi && hi - lo <= 10.0, "{b:?}");
        assert!(speeds.contains(&lo) && speeds.contains(&hi), "{b:?} {speeds:?}");
        assert_eq!(speeds.len() as u64, bisection_runs(130.0, 10.0));
        // Every step hunts: 200 km/h is run last and decides.
        let (b, speeds) = ran(203.0);
        assert_eq!(speeds.last(), Some(&200.0));
        assert_eq!(b[0], Some(200.0));
        let (b, _) = ran(150.0);
        assert_eq!(b, [None, Some(200.0)]);
    }

    #[test]
    fn a_hunting_start_or_no_hunting_leaves_an_open_end() {
        let mut known = vec![point(330.0, 50.0)];
        let b = bisect(&mut known, 100.0, 5.0, |v| Ok(point(v, 50.0))).unwrap();
        assert_eq!(b, [None, Some(100.0)]);
        let mut known = vec![point(330.0, 500.0), point(400.0, 500.0)];
        let b = bisect(&mut known, 100.0, 5.0, |v| Ok(point(v, 500.0))).unwrap();
        assert_eq!(b, [Some(400.0), None]);
    }

    /// The portrait is the last half of the run; a packed run gives the same portrait from
    /// its portrait.csv, to six significant digits.
    #[test]
    fn a_packed_portrait_reads_back_as_the_last_half_of_the_run() {
        let root = std::env::temp_dir().join(format!("railcosim-portrait-{}", std::process::id()));
        let (full, packed) = (root.join("full"), root.join("packed"));
        std::fs::create_dir_all(&full).unwrap();
        std::fs::create_dir_all(&packed).unwrap();
        let mut table = Table::new(vec!["t".into(), "ws1.x".into(), "ws1.y".into(), "ws1.y_dot".into()]);
        let w = 2.0 * std::f64::consts::PI * 5.6;
        for i in 0..=1000 {
            let t = i as f64 * 1e-3;
            table.push(vec![t, 91.7 * t, 9.3e-3 * (w * t).sin(), 9.3e-3 * w * (w * t).cos()]);
        }
        table.write_csv(&full.join("timeseries.csv")).unwrap();
        let from_run = portrait(&full).unwrap();
        assert_eq!(from_run.len(), 501);
        assert_eq!(from_run[0][0], 0.5);
        assert_eq!(from_run[500], [1.0, 9.3e-3 * w.sin(), 9.3e-3 * w * w.cos()]);
        assert!(portrait(&packed).is_none(), "nothing to read yet");
        write_portrait(&packed, &from_run).unwrap();
        let read_back = portrait(&packed).unwrap();
        assert_eq!(read_back.len(), from_run.len());
        for (a, b) in read_back.iter().zip(&from_run) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() <= 6e-6 * b[k].abs().max(1e-3), "{a:?} vs {b:?}");
            }
        }
        std::fs::remove_dir_all(&root).unwrap();
    }
}
