//! `railcosim run`: resolve and check a scenario, check and lay out the run folder, run the
//! process set, join the participants' parts into `timeseries.csv`, and write `latency.csv`
//! and `summary.json`; `railcosim join`: the same assembly afterwards, for a run whose
//! launcher died.
//!
//! Lifecycle of a run folder:
//! 1. Before any process starts, the folder is checked ([`prepare_out_dir`]): a folder that
//!    exists and is not empty is refused unless `--force` (which empties it); it must be
//!    writable and its file system must have room for the time histories.
//! 2. `scenario.toml` and a `summary.json` with `status = "running"` are written.
//! 3. While the run goes, the participants stream their rows to `parts/<role>.csv` and the
//!    launcher writes every distribution slice as it arrives (`distributions/`).
//! 4. At the end — also after a failure or an interrupt, when the healthy participants have
//!    been stopped and have written their parts — the parts are joined into `timeseries.csv`
//!    up to the last row every part holds ([`join_parts`]), results, latency and plots are made
//!    from what there is, and `summary.json` gets `status` (`ok`, `failed`, `interrupted`),
//!    `steps_done` and `last_time_s`. A run that ended well removes `parts/`; any other keeps
//!    them, so that `railcosim join` can rebuild from them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, anyhow, bail};
use clap::Args;
use railcosim_shared::Role;
use railcosim_shared::latency::{self, Quantiles};
use railcosim_shared::output::Table;
use railcosim_shared::participant::Transport;

use crate::procset::{self, Plan, ProcessReport, Program};
use crate::scenarios::{self, Checked};

#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// A scenario TOML file or the name of a built-in scenario (see `railcosim scenarios`);
    /// default: `coach` (the coach at 200 km/h on rigid rails, FASTSIM, leading wheelset
    /// pushed 3 mm aside, 0.5 s).
    pub scenario: Option<String>,
    /// Run folder (default runs/<scenario>-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scenario key, e.g. --set vehicle.speed=60 (SI units).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run a role with another command: vehicle, track, contact (all) or contact.N.
    #[arg(long = "replace", value_name = "ROLE=COMMAND")]
    pub replace: Vec<String>,
    /// Print summary.json to stdout at the end.
    #[arg(long)]
    pub json: bool,
    /// Empty the --out folder first if it is not empty (otherwise such a folder is refused).
    #[arg(long)]
    pub force: bool,
}

/// `railcosim join RUN_DIR`.
#[derive(Debug, Args, Clone)]
pub struct JoinArgs {
    /// Run folder whose `parts/` to join (a run whose launcher died, or any run that kept them).
    pub run_dir: PathBuf,
    /// Print the rebuilt summary.json to stdout.
    #[arg(long)]
    pub json: bool,
}

/// The summary of a run (`summary.json`).
#[derive(Debug, serde::Serialize)]
pub struct Summary {
    pub scenario: String,
    pub status: String,
    pub error: Option<String>,
    pub run_id: String,
    pub run_dir: String,
    /// Steps the scenario asked for.
    pub steps: u64,
    /// Steps every process completed (= `steps` for a run that ended well).
    pub steps_done: u64,
    /// Simulated time of the last row of `timeseries.csv`, s (None: no row).
    pub last_time_s: Option<f64>,
    pub step_s: f64,
    pub duration_s: f64,
    pub wall_time_s: f64,
    pub sim_seconds_per_wall_second: f64,
    /// The settle phase before the run (static equilibrium with the run's own processes):
    /// `iterations`, `exchanges`, `residual_n`, `tolerance_n`, `wall_time_s`; None when the
    /// vehicle needs no settling or the run ended before.
    pub settle: Option<serde_json::Value>,
    pub processes: Vec<ProcessReport>,
    pub latency: BTreeMap<String, Quantiles>,
    /// How the participants woke each other (`run.transport`).
    pub transport: String,
    /// Counts summed over the processes, during the steps: `wake-ups` (voluntary context
    /// switches), `safety-net rescues` (waits the 1 ms safety net ended
    /// and that then found their data: wake-ups due that did not come).
    pub counts: BTreeMap<String, u64>,
    /// Model-specific results (e.g. the analytic critical speed), by name.
    pub results: BTreeMap<String, serde_json::Value>,
    /// Latency against percentile per hop (percentile %, µs), for plots.
    #[serde(skip)]
    pub latency_curves: BTreeMap<String, Vec<(f64, f64)>>,
}

/// Parses `--replace ROLE=COMMAND` into the roles it replaces.
pub fn parse_replacements(specs: &[String], contacts: usize) -> anyhow::Result<BTreeMap<Role, String>> {
    let mut out = BTreeMap::new();
    for spec in specs {
        let (role, command) = spec
            .split_once('=')
            .ok_or_else(|| anyhow!("--replace '{spec}': expected ROLE=COMMAND, e.g. contact.1=./my-contact"))?;
        let command = command.trim();
        if command.is_empty() {
            bail!("--replace '{spec}': the command is empty");
        }
        let roles: Vec<Role> = if role == "contact" {
            (0..contacts as u8).map(Role::Contact).collect()
        } else {
            let r: Role = role.parse().map_err(|_| {
                anyhow!(
                    "--replace '{spec}': unknown role '{role}': expected vehicle, track, contact (every wheel) \
                     or contact.N with N = 0..{}",
                    contacts.saturating_sub(1)
                )
            })?;
            if let Role::Contact(i) = r
                && i as usize >= contacts
            {
                bail!(
                    "--replace '{spec}': this scenario has contacts 0..{} only",
                    contacts - 1
                );
            }
            vec![r]
        };
        check_command(role, command)?;
        for r in roles {
            out.insert(r, command.to_string());
        }
    }
    Ok(out)
}

/// Refuses a replacement whose program (the first word of the command line) does not exist.
fn check_command(role: &str, command: &str) -> anyhow::Result<()> {
    let program = command.split_whitespace().next().unwrap_or("");
    let found = if program.contains('/') {
        Path::new(program).exists()
    } else {
        std::env::var_os("PATH")
            .map(|paths| std::env::split_paths(&paths).any(|dir| dir.join(program).is_file()))
            .unwrap_or(false)
    };
    if found {
        Ok(())
    } else {
        bail!("--replace {role}: cannot start command '{command}': program '{program}' is neither a file nor on PATH")
    }
}

/// Directory of the launcher executable, where the process binaries are installed.
pub fn exe_dir() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the railcosim executable")?;
    exe.parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| anyhow!("the executable has no parent directory"))
}

/// The built-in binary of a role.
pub fn builtin_program(role: Role) -> anyhow::Result<Program> {
    let name = match role {
        Role::Vehicle => "railcosim-vehicle",
        Role::Track => "railcosim-track",
        Role::Contact(_) => "railcosim-contact",
    };
    let path = exe_dir()?.join(name);
    if !path.exists() {
        bail!(
            "process binary {} not found next to the launcher (build the workspace with cargo build --release, \
             or install the launcher and the three process crates into one folder: README, \"Installing railcosim on PATH\")",
            path.display()
        );
    }
    Ok(Program::Builtin(path))
}

fn fresh_run_dir(name: &str) -> PathBuf {
    let stamp = stamp();
    let base = PathBuf::from("runs").join(format!("{name}-{stamp}"));
    if !base.exists() {
        return base;
    }
    (2..)
        .map(|k| PathBuf::from("runs").join(format!("{name}-{stamp}-{k}")))
        .find(|p| !p.exists())
        .unwrap_or(base)
}

/// Local time as YYYYmmdd-HHMMSS without a date crate.
pub fn stamp() -> String {
    let mut t: libc::time_t = 0;
    let mut tm: libc::tm = unsafe { std::mem::zeroed() };
    // SAFETY: time and localtime_r write into values we own.
    unsafe {
        libc::time(&mut t);
        libc::localtime_r(&t, &mut tm);
    }
    format!(
        "{:04}{:02}{:02}-{:02}{:02}{:02}",
        tm.tm_year + 1900,
        tm.tm_mon + 1,
        tm.tm_mday,
        tm.tm_hour,
        tm.tm_min,
        tm.tm_sec
    )
}

/// Resolves, overrides and checks a scenario; nothing is written.
pub fn prepare(spec: Option<&str>, sets: &[String]) -> anyhow::Result<Checked> {
    let spec = spec.unwrap_or(scenarios::DEFAULT);
    let mut doc = scenarios::load(spec)?;
    for s in sets {
        doc.set(s)?;
    }
    let fallback = Path::new(spec)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(spec)
        .to_string();
    Checked::new(doc, &fallback)
}

/// Runs a checked scenario in `run_dir` and returns the summary (also on failure).
pub fn execute(
    checked: &Checked,
    run_dir: &Path,
    replace: &BTreeMap<Role, String>,
    quiet: bool,
    extra_env: Vec<(String, String)>,
) -> anyhow::Result<Summary> {
    let contacts = checked.contacts();
    let mut programs = BTreeMap::new();
    for role in Role::all(contacts) {
        let program = match replace.get(&role) {
            Some(cmd) => Program::Shell(cmd.clone()),
            None => builtin_program(role)?,
        };
        programs.insert(role, program);
    }
    // The flexible track's rail modes take tens of seconds to compute the first time: computed
    // here (and cached), the track process reads them from the cache well within
    // run.ready_timeout; building the track here also refuses a ring too short for the vehicle.
    if !replace.contains_key(&Role::Track)
        && let railcosim_track::config::TrackConfig::Flexible(cfg) = &checked.track
    {
        if !quiet {
            eprintln!(
                "flexible track: rail modes of {} sleepers to {:.0} Hz (cached in {})",
                cfg.track.sleepers,
                cfg.max_freq,
                crate::cache::cache_dir().display()
            );
        }
        let layout = railcosim_shared::VehicleLayout::from_doc(&checked.doc)?;
        checked
            .track
            .build_for(&checked.run, layout.speed, &layout.wheelset_x)
            .context("building the flexible track")?;
    }
    std::fs::create_dir_all(run_dir).with_context(|| format!("creating run folder {}", run_dir.display()))?;
    let scenario_path = run_dir.join("scenario.toml");
    std::fs::write(&scenario_path, checked.doc.to_toml())
        .with_context(|| format!("writing {}", scenario_path.display()))?;
    let scenario_path = scenario_path.canonicalize()?;
    let run_dir = run_dir.canonicalize()?;

    // Flexible wheelsets: their modes computed (or found) in the cache now, so that the vehicle
    // process reads them at start instead of computing them before its Hello.
    if let railcosim_vehicle::config::VehicleConfig::Coach(p) = &checked.vehicle {
        p.wheelsets
            .modes(Some(&crate::cache::cache_dir()))
            .context("the flexible wheelsets' modes")?;
    }
    procset::remove_stale_nodes();
    // A command in place of a built-in speaks iceoryx2 but maybe not the step board.
    let transport = checked.run.transport.unwrap_or(if replace.is_empty() {
        Transport::Futex
    } else {
        Transport::Events
    });
    let run_id: u64 = rand::random::<u64>() | 1;
    let steps = checked.run.steps();
    // Until the run has ended, summary.json says so: a folder whose launcher died shows it.
    let running = serde_json::json!({
        "scenario": checked.name,
        "status": "running",
        "run_id": format!("{run_id:016x}"),
        "run_dir": run_dir.display().to_string(),
        "steps": steps,
        "step_s": checked.run.step,
        "duration_s": checked.run.duration,
    });
    let summary_path = run_dir.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&running)?)
        .with_context(|| format!("writing {}", summary_path.display()))?;
    let plan = Plan {
        run_id,
        run_dir: run_dir.clone(),
        scenario_path,
        contacts,
        steps,
        programs,
        ready_timeout: Duration::from_secs_f64(checked.run.ready_timeout),
        stall_timeout: Duration::from_secs_f64(checked.run.stall_timeout),
        env: extra_env,
        settle_exchanges: procset::SETTLE_EXCHANGES,
        transport,
    };
    let bar = crate::progress::bar(
        steps,
        &checked.name,
        "steps",
        crate::progress::RateFrom::FirstUnit,
        quiet,
    );
    let outcome = procset::run(&plan, |s| bar.set_position(s + 1));
    bar.finish_and_clear();

    // Join what the participants wrote, also after a failure (histories up to that point).
    let ended_well = outcome.error.is_none();
    let assembled = assemble(checked, &run_dir, !ended_well)?;
    let wall = outcome.wall_time.as_secs_f64();
    let mut error = outcome.error.map(|e| format!("{e:#}"));
    if let (None, Err(e)) = (&error, &assembled.joined) {
        error = Some(format!("joining the parts: {e:#}"));
    }
    let last_time_s = assembled.joined.as_ref().ok().and_then(|j| j.last_time_s);
    let Assembled {
        results,
        latency,
        latency_curves,
        counts,
        ..
    } = assembled;
    // After a failure: the lowest step the launcher saw reported (it lags the processes by the
    // interval of their progress reports), or the step of the last row that every part holds
    // (exact to the recording interval), whichever is later.
    let steps_done = if error.is_none() {
        steps
    } else {
        let reported = outcome.processes.iter().filter_map(|p| p.last_step).min().unwrap_or(0);
        let recorded = last_time_s.map_or(0, |t| (t / checked.run.step).round() as u64);
        reported.max(recorded).min(steps)
    };
    let status = match (&error, outcome.interrupted) {
        (None, _) => "ok",
        (Some(_), true) => "interrupted",
        (Some(_), false) => "failed",
    };
    let summary = Summary {
        scenario: checked.name.clone(),
        status: status.into(),
        error,
        run_id: format!("{run_id:016x}"),
        run_dir: run_dir.display().to_string(),
        steps,
        steps_done,
        last_time_s,
        step_s: checked.run.step,
        duration_s: checked.run.duration,
        wall_time_s: wall,
        sim_seconds_per_wall_second: steps_done as f64 * checked.run.step / wall.max(1e-9),
        settle: outcome.settle.map(|r| {
            serde_json::json!({
                "iterations": r.iterations,
                "exchanges": r.exchanges,
                "residual_n": r.residual_n,
                "tolerance_n": r.tolerance_n,
                "wall_time_s": outcome.settle_time.map(|t| t.as_secs_f64()),
            })
        }),
        processes: outcome.processes,
        latency,
        transport: transport.name().to_string(),
        counts,
        results,
        latency_curves,
    };
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", summary_path.display()))?;
    Ok(summary)
}

/// What [`assemble`] made of a run folder.
pub struct Assembled {
    /// The join of the parts into `timeseries.csv`.
    pub joined: anyhow::Result<Joined>,
    pub results: BTreeMap<String, serde_json::Value>,
    pub latency: BTreeMap<String, Quantiles>,
    pub latency_curves: BTreeMap<String, Vec<(f64, f64)>>,
    pub counts: BTreeMap<String, u64>,
}

/// Joins the parts, computes the results, writes `latency.csv` and makes every plot the
/// folder's data allow. `keep_parts`: leave `parts/` in place (a run that did not end well).
fn assemble(checked: &Checked, run_dir: &Path, keep_parts: bool) -> anyhow::Result<Assembled> {
    let model_results = read_model_results(run_dir);
    let joined = join_parts(run_dir);
    if joined.is_ok() && !keep_parts {
        std::fs::remove_dir_all(run_dir.join("parts"))
            .with_context(|| format!("removing {}", run_dir.join("parts").display()))?;
    }
    let histograms = latency::read_all(run_dir).unwrap_or_default();
    let latency_curves: BTreeMap<String, Vec<(f64, f64)>> = histograms
        .iter()
        .filter(|(_, h)| !h.is_empty())
        .map(|(k, h)| (k.clone(), latency::quantile_curve(h)))
        .collect();
    if let Err(e) = plot_latency(
        &run_dir.join("plots").join("latency"),
        "coupling latency per hop",
        &latency_curves,
    ) {
        eprintln!("warning: latency plot of {}: {e:#}", run_dir.display());
    }
    let latency: BTreeMap<String, Quantiles> = histograms.iter().map(|(k, h)| (k.clone(), Quantiles::of(h))).collect();
    if !latency.is_empty() || !run_dir.join("latency.csv").exists() {
        write_latency_csv(&run_dir.join("latency.csv"), &latency)?;
    }
    let counts = latency::read_counts(run_dir).unwrap_or_default();
    let _ = std::fs::remove_dir_all(run_dir.join("latency"));
    let mut results = model_results;
    if let railcosim_vehicle::config::VehicleConfig::Wickens(p) = &checked.vehicle
        && let Some(vc) = p.critical_speed()
    {
        results.insert("analytic_critical_speed_m_s".into(), serde_json::json!(vc));
    }
    if let Ok(j) = joined.as_ref()
        && j.rows > 0
        && let railcosim_vehicle::config::VehicleConfig::Coach(_) = &checked.vehicle
    {
        coach_results(&j.table, checked.run.duration, track_cant(&checked.track), &mut results);
    }
    // The run is over and its cores are free: the time-history plots and the patch maps are
    // drawn side by side.
    std::thread::scope(|scope| {
        scope.spawn(|| {
            if let Err(e) = plot_distributions(run_dir) {
                eprintln!("warning: distribution plots of {}: {e:#}", run_dir.display());
            }
        });
        if let Ok(j) = joined.as_ref()
            && j.rows > 0
            && let Err(e) = plot_run(run_dir, &j.table)
        {
            eprintln!("warning: plots of {}: {e:#}", run_dir.display());
        }
    });
    Ok(Assembled {
        joined,
        results,
        latency,
        latency_curves,
        counts,
    })
}

/// The rail inclination of the track (a slope, 1/40).
fn track_cant(track: &railcosim_track::config::TrackConfig) -> f64 {
    use railcosim_track::config::TrackConfig;
    match track {
        TrackConfig::Fixed { cant } | TrackConfig::Rigid { cant, .. } => *cant,
        TrackConfig::Flexible(f) => f.track.cant,
    }
}

/// The coach's summary figures (static wheel loads, per-wheel maxima, rim–rail angles, limit
/// cycle of ws1).
fn coach_results(table: &Table, duration: f64, cant: f64, results: &mut BTreeMap<String, serde_json::Value>) {
    use railcosim_vehicle::coach::summary::{rim_rail_angles, summarise};
    // Two windows fit in the run, the first after the start-up transient of the first fifth.
    let window = (0.4 * duration).clamp(0.01, 2.0);
    let Some(s) = summarise(table, window, 0.5e-3) else {
        return;
    };
    let per_wheel = |f: &dyn Fn(&railcosim_vehicle::coach::summary::WheelSummary) -> f64| -> serde_json::Value {
        s.wheels.iter().map(f).collect::<Vec<f64>>().into()
    };
    results.insert("static_wheel_load_n".into(), per_wheel(&|w| w.static_load_n));
    results.insert("max_normal_force_n".into(), per_wheel(&|w| w.max_normal_force_n));
    results.insert("max_lateral_force_n".into(), per_wheel(&|w| w.max_lateral_force_n));
    results.insert("max_pmax_mpa".into(), per_wheel(&|w| w.max_pmax_mpa));
    results.insert(
        "max_power_density_w_mm2".into(),
        per_wheel(&|w| w.max_power_density_w_mm2),
    );
    results.insert("two_patch_fraction".into(), per_wheel(&|w| w.two_patch_fraction));
    if let Some(a) = rim_rail_angles(table, window, cant) {
        results.insert(
            "rim_rail_angle_mrad".into(),
            a.iter().map(|x| x * 1e3).collect::<Vec<f64>>().into(),
        );
    }
    results.insert(
        "limit_cycle_amplitude_mm".into(),
        (s.limit_cycle_amplitude_m * 1e3).into(),
    );
    results.insert("limit_cycle_window_s".into(), s.window_s.into());
    results.insert("hunting".into(), s.hunting.into());
    results.insert("ws1_motion".into(), s.motion().into());
    results.insert(
        "previous_window_amplitude_mm".into(),
        (s.previous_amplitude_m * 1e3).into(),
    );
    // A frequency of a motion that has died out is that of round-off, and one from less than
    // two periods is no frequency: none.
    results.insert(
        "ws1_frequency_hz".into(),
        if s.limit_cycle_amplitude_m > s.threshold_m && s.periods >= 2.0 {
            s.frequency_hz.into()
        } else {
            serde_json::Value::Null
        },
    );
}

/// Time history and phase portrait of the leading wheelset's lateral motion, PNG and SVG
/// in `plots/`.
fn plot_run(run_dir: &Path, table: &Table) -> anyhow::Result<()> {
    use crate::plot::{Chart, Series, line_chart};
    let (Some(t), Some(y)) = (table.series("t"), table.series("ws1.y")) else {
        return Ok(());
    };
    let dir = run_dir.join("plots");
    std::fs::create_dir_all(&dir)?;
    let history = Chart::new("leading wheelset: lateral displacement", "t (s)", "ws1.y (mm)").with(Series::line(
        "ws1.y",
        t.iter().zip(&y).map(|(t, y)| (*t, y * 1e3)).collect(),
    ));
    for ext in ["png", "svg"] {
        line_chart(&dir.join(format!("ws1_y.{ext}")), &history)?;
    }
    if let Some(v) = table.series("ws1.y_dot") {
        let portrait = Chart::new("leading wheelset: phase portrait", "ws1.y (mm)", "d(ws1.y)/dt (m/s)").with(
            Series::line("ws1", y.iter().zip(&v).map(|(y, v)| (y * 1e3, *v)).collect()),
        );
        for ext in ["png", "svg"] {
            line_chart(&dir.join(format!("ws1_phase.{ext}")), &portrait)?;
        }
    }
    Ok(())
}

/// Latency against percentile (to the 99th, µs) of each named curve, as `<stem>.png` and
/// `<stem>.svg`; the maxima are in the tables.
pub(crate) fn plot_latency(stem: &Path, title: &str, curves: &BTreeMap<String, Vec<(f64, f64)>>) -> anyhow::Result<()> {
    use crate::plot::{Chart, Series, line_chart};
    if curves.is_empty() {
        return Ok(());
    }
    let mut chart = Chart::new(title, "percentile (%)", "latency (µs)");
    for (k, (name, points)) in curves.iter().enumerate() {
        chart = chart.with(Series::line(name.clone(), points.clone()).with_colour(k));
    }
    if let Some(dir) = stem.parent() {
        std::fs::create_dir_all(dir)?;
    }
    for ext in ["png", "svg"] {
        line_chart(&stem.with_extension(ext), &chart)?;
    }
    Ok(())
}

/// Pressure, traction (arrows), adhesion/slip and frictional power density maps of every
/// patch of the leading wheelset (contacts 0 and 1) at the last recorded step, PNG and SVG in
/// `plots/`: `c0_pressure.png`, ... for the first patch of contact 0, `c0p1_...` for a second.
pub(crate) fn plot_distributions(run_dir: &Path) -> anyhow::Result<()> {
    use crate::contact_plot::{PatchMap, patch_maps};
    let dir = run_dir.join("distributions");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Ok(());
    };
    let mut files: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    files.sort();
    let out = run_dir.join("plots");
    // File names are c<i>-p<patch>-n<step>.csv.
    let parse = |p: &PathBuf| -> Option<(u32, u32, u64)> {
        let stem = p.file_stem()?.to_str()?;
        let mut it = stem.split('-');
        let c = it.next()?.strip_prefix('c')?.parse().ok()?;
        let k = it.next()?.strip_prefix('p')?.parse().ok()?;
        let n = it.next()?.strip_prefix('n')?.parse().ok()?;
        Some((c, k, n))
    };
    for contact in [0u32, 1] {
        let mine: Vec<(u32, u64, &PathBuf)> = files
            .iter()
            .filter_map(|p| parse(p).filter(|(c, _, _)| *c == contact).map(|(_, k, n)| (k, n, p)))
            .collect();
        let Some(last_step) = mine.iter().map(|(_, n, _)| *n).max() else {
            continue;
        };
        for (patch, _, path) in mine.iter().filter(|(_, n, _)| *n == last_step) {
            let text = std::fs::read_to_string(path)?;
            let Some(map) = PatchMap::from_csv(&text) else {
                continue;
            };
            let stem = if *patch == 0 {
                format!("c{contact}")
            } else {
                format!("c{contact}p{patch}")
            };
            patch_maps(&out, &stem, &map)?;
        }
    }
    Ok(())
}

/// Results that models wrote as `parts/results-<role>.json` (JSON objects), merged by key.
fn read_model_results(run_dir: &Path) -> BTreeMap<String, serde_json::Value> {
    let mut out = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(run_dir.join("parts")) else {
        return out;
    };
    let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    paths.sort();
    for path in paths {
        let is_result = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with("results-") && n.ends_with(".json"));
        if !is_result {
            continue;
        }
        let parsed = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
        if let Some(serde_json::Value::Object(map)) = parsed {
            out.extend(map);
        }
    }
    out
}

/// What [`join_parts`] did.
#[derive(Debug, Clone)]
pub struct Joined {
    /// Rows of `timeseries.csv`.
    pub rows: usize,
    /// `t` of its last row, s.
    pub last_time_s: Option<f64>,
    /// What a user should know: truncated lines dropped, rows one part has beyond another.
    pub notes: Vec<String>,
    /// The joined table itself (the results and plots read it from here, not from the file).
    pub table: Table,
}

/// Joins `parts/vehicle.csv` and `parts/track.csv` (if there) into `timeseries.csv`, row by row
/// up to the last row both hold (a part of an interrupted run may hold a row more); a last
/// line without its line end (a process killed while writing it) is dropped, never parsed
/// (`output::read_part`). The `t` columns of the rows joined must agree.
pub fn join_parts(run_dir: &Path) -> anyhow::Result<Joined> {
    use railcosim_shared::output::read_part_text;
    let parts = run_dir.join("parts");
    let vehicle_path = parts.join("vehicle.csv");
    if !vehicle_path.exists() {
        bail!(
            "the vehicle wrote no time histories ({} is missing)",
            vehicle_path.display()
        );
    }
    let mut notes = Vec::new();
    let vehicle = read_part_text(&vehicle_path).with_context(|| format!("reading {}", vehicle_path.display()))?;
    if vehicle.part.dropped_truncated_line {
        notes.push(format!("dropped the truncated last line of {}", vehicle_path.display()));
    }
    let mut table = vehicle.part.table;
    let mut track_text = None;
    let track_path = parts.join("track.csv");
    if track_path.exists() {
        let track = read_part_text(&track_path).with_context(|| format!("reading {}", track_path.display()))?;
        if track.part.dropped_truncated_line {
            notes.push(format!("dropped the truncated last line of {}", track_path.display()));
        }
        let track_table = track.part.table;
        if track_table.columns.len() > 1 {
            let n = table.rows.len().min(track_table.rows.len());
            if table.rows.len() != track_table.rows.len() {
                notes.push(format!(
                    "parts/vehicle.csv has {} rows and parts/track.csv {}: joined the first {n}",
                    table.rows.len(),
                    track_table.rows.len()
                ));
            }
            table.rows.truncate(n);
            for (k, (row, extra)) in table.rows.iter().zip(&track_table.rows).enumerate() {
                if row[0] != extra[0] {
                    bail!(
                        "parts/vehicle.csv and parts/track.csv disagree at row {}: t = {} s against {} s",
                        k + 2,
                        row[0],
                        extra[0]
                    );
                }
            }
            table.columns.extend(track_table.columns[1..].iter().cloned());
            for (row, extra) in table.rows.iter_mut().zip(&track_table.rows) {
                row.extend_from_slice(&extra[1..]);
            }
            track_text = Some(track.text);
        }
    }
    // The parts' lines are what `Table::write_csv` writes for their rows: joined as text, line
    // by line (the track's without its t), not formatted again.
    let path = run_dir.join("timeseries.csv");
    let write = || -> std::io::Result<()> {
        use std::io::Write as _;
        let mut w = std::io::BufWriter::new(std::fs::File::create(&path)?);
        let mut extra = track_text.as_deref().map(str::lines);
        for line in vehicle.text.lines().take(table.rows.len() + 1) {
            w.write_all(line.as_bytes())?;
            if let Some(t) = extra.as_mut().and_then(Iterator::next) {
                let rest = t.find(',').map_or("", |i| &t[i..]);
                w.write_all(rest.as_bytes())?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    };
    write().with_context(|| format!("writing {}", path.display()))?;
    Ok(Joined {
        rows: table.rows.len(),
        last_time_s: table.rows.last().map(|r| r[0]),
        notes,
        table,
    })
}

/// Checks the run folder before any process starts: a folder that exists and is not empty is
/// refused unless `force` (which empties it first); the folder is created, must take a file,
/// and its file system must have `needed_bytes` free.
pub fn prepare_out_dir(dir: &Path, force: bool, needed_bytes: u64) -> anyhow::Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            bail!("--out {}: exists and is not a folder", dir.display());
        }
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("--out {}: cannot read the folder", dir.display()))?
            .flatten()
            .map(|e| e.path())
            .collect();
        entries.sort();
        if !entries.is_empty() && !force {
            let first = entries[0]
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            bail!(
                "--out {}: the folder is not empty ({} entr{}, e.g. '{first}'); give a new or empty folder, or --force to empty it first",
                dir.display(),
                entries.len(),
                if entries.len() == 1 { "y" } else { "ies" }
            );
        }
        for e in entries {
            let removed = if e.is_dir() && !e.is_symlink() {
                std::fs::remove_dir_all(&e)
            } else {
                std::fs::remove_file(&e)
            };
            removed.with_context(|| format!("--force: cannot remove {}", e.display()))?;
        }
    }
    // Room first, on the nearest folder that exists, so that a refused run creates nothing.
    let existing = dir.ancestors().find(|a| a.is_dir()).unwrap_or(Path::new("."));
    if let Some(free) = free_bytes(existing)
        && free < needed_bytes
    {
        bail!(
            "--out {}: only {:.1} MB free on its file system; the run needs about {:.1} MB",
            dir.display(),
            free as f64 / 1e6,
            needed_bytes as f64 / 1e6
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("--out {}: cannot create the run folder", dir.display()))?;
    let probe = dir.join(".railcosim-write-test");
    std::fs::write(&probe, b"railcosim")
        .with_context(|| format!("--out {}: the run folder is not writable", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Bytes available to this user on the file system of `dir` (statvfs).
fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs writes into a value we own; the path is NUL-terminated.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    let rc = unsafe { libc::statvfs(c.as_ptr(), &mut st) };
    (rc == 0).then(|| st.f_bavail as u64 * st.f_frsize as u64)
}

/// A generous estimate of the bytes a run writes: its time histories (one row per
/// `run.output_interval`, 24 bytes per value, about 8 + 16 per contact values) plus 4 MB of
/// logs, latency, summary and distributions.
pub fn needed_bytes(checked: &Checked) -> u64 {
    let rows = checked.run.steps() / checked.run.output_every().max(1) + 1;
    let columns = 8 + 16 * checked.contacts() as u64;
    rows * columns * 24 + 4_000_000
}

fn write_latency_csv(path: &Path, latency: &BTreeMap<String, Quantiles>) -> anyhow::Result<()> {
    let mut text = String::from("hop,p50_ns,p90_ns,p99_ns,max_ns,samples\n");
    for (hop, q) in latency {
        text.push_str(&format!(
            "{hop},{},{},{},{},{}\n",
            q.p50_ns, q.p90_ns, q.p99_ns, q.max_ns, q.samples
        ));
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Prints the end-of-run summary on stderr: figures rounded to meaningful digits with their
/// units (summary.json keeps full precision), the coach's wheels as one table.
pub fn print_summary(s: &Summary) {
    let steps = if s.steps_done == s.steps {
        format!("{} steps", s.steps)
    } else {
        format!("{} of {} steps", s.steps_done, s.steps)
    };
    eprintln!(
        "{}: {} — {steps} of {} ms, {} s simulated in {} s wall ({} simulated s per wall s)",
        s.scenario,
        s.status,
        sig(s.step_s * 1e3, 3),
        sig(s.steps_done as f64 * s.step_s, 4),
        sig(s.wall_time_s, 3),
        sig(s.sim_seconds_per_wall_second, 3)
    );
    eprintln!("  run folder: {}", s.run_dir);
    if let Some(line) = settle_line(s.settle.as_ref()) {
        eprintln!("  {line}");
    }
    for line in result_lines(&s.results) {
        eprintln!("  {line}");
    }
    if !s.latency.is_empty() {
        print_latency_table(&s.latency);
    }
}

/// The settle phase in one line: "settled in 12 exchanges (5 iterations): residual 0.03 N
/// (tolerance 0.45 N), 0.21 s".
fn settle_line(settle: Option<&serde_json::Value>) -> Option<String> {
    let s = settle?;
    let f = |k: &str| s.get(k).and_then(|v| v.as_f64());
    Some(format!(
        "settled in {} exchanges ({} iterations): largest wheel-load residual {} N (tolerance {} N), {} s",
        f("exchanges")? as u64,
        f("iterations")? as u64,
        sig(f("residual_n")?, 2),
        sig(f("tolerance_n")?, 2),
        f("wall_time_s").map_or("?".into(), |t| sig(t, 2))
    ))
}

/// `v` rounded to `digits` significant digits, without exponent for everyday magnitudes.
pub(crate) fn sig(v: f64, digits: i32) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..=8).contains(&mag) {
        return format!("{:.*e}", (digits - 1).max(0) as usize, v);
    }
    let decimals = (digits - 1 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Per-wheel results of the coach (arrays of eight), as (key, column head, scale).
const WHEEL_COLUMNS: [(&str, &str, f64); 7] = [
    ("static_wheel_load_n", "static Fz kN", 1e-3),
    ("max_normal_force_n", "max Fn kN", 1e-3),
    ("max_lateral_force_n", "max |Fy| kN", 1e-3),
    ("max_pmax_mpa", "max pmax MPa", 1.0),
    ("max_power_density_w_mm2", "max P/A W/mm²", 1.0),
    ("two_patch_fraction", "two patches %", 100.0),
    ("rim_rail_angle_mrad", "rim–rail mrad", 1.0),
];

/// The lines of the results block: the leading wheelset's motion, a per-wheel table when the
/// results have one, and every other result with its unit (from its key) and rounded.
fn result_lines(results: &BTreeMap<String, serde_json::Value>) -> Vec<String> {
    use serde_json::Value;
    let mut lines = Vec::new();
    let mut shown: Vec<&str> = Vec::new();
    let num = |k: &str| results.get(k).and_then(Value::as_f64);
    if let Some(motion) = results.get("ws1_motion").and_then(Value::as_str) {
        let window = sig(num("limit_cycle_window_s").unwrap_or(0.0), 2);
        let amp = num("limit_cycle_amplitude_mm").unwrap_or(0.0);
        let f = num("ws1_frequency_hz")
            .map(|f| format!(" at {} Hz", sig(f, 3)))
            .unwrap_or_default();
        lines.push(match motion {
            "hunting" => format!(
                "leading wheelset: hunting, ws1.y ±{} mm{f} over the last {window} s",
                sig(amp, 3)
            ),
            "decaying" => format!(
                "leading wheelset: decaying, ws1.y ±{} mm{f} over the last {window} s (was ±{} mm before); \
                 a longer run (--set run.duration=…) shows where it settles",
                sig(amp, 3),
                sig(num("previous_window_amplitude_mm").unwrap_or(0.0), 3)
            ),
            _ => format!(
                "leading wheelset: decays (ws1.y within ±{} mm over the last {window} s)",
                sig(amp, 2)
            ),
        });
        shown.extend([
            "hunting",
            "ws1_motion",
            "limit_cycle_window_s",
            "limit_cycle_amplitude_mm",
            "previous_window_amplitude_mm",
            "ws1_frequency_hz",
        ]);
    }
    let columns: Vec<(&str, &str, f64, &Vec<Value>)> = WHEEL_COLUMNS
        .iter()
        .filter_map(|&(k, head, scale)| match results.get(k) {
            Some(Value::Array(a)) if a.len() == 8 => Some((k, head, scale, a)),
            _ => None,
        })
        .collect();
    if !columns.is_empty() {
        let mut head = format!("{:<9}", "wheel");
        for (_, h, _, _) in &columns {
            head.push_str(&format!(" {h:>14}"));
        }
        lines.push(head);
        for i in 0..8 {
            let mut row = format!(
                "{:<9}",
                format!("c{i} ws{} {}", i / 2 + 1, if i % 2 == 0 { "L" } else { "R" })
            );
            for (_, _, scale, a) in &columns {
                let v = a[i].as_f64().map(|v| v * scale);
                row.push_str(&format!(" {:>14}", v.map(|v| sig(v, 3)).unwrap_or_else(|| "-".into())));
            }
            lines.push(row);
        }
        shown.extend(columns.iter().map(|c| c.0));
    }
    for (k, v) in results {
        if shown.contains(&k.as_str()) {
            continue;
        }
        let text = match v {
            Value::Number(n) => n.as_f64().map(|f| sig(f, 4)).unwrap_or_else(|| n.to_string()),
            Value::Array(a) => a
                .iter()
                .map(|x| x.as_f64().map(|f| sig(f, 4)).unwrap_or_else(|| x.to_string()))
                .collect::<Vec<_>>()
                .join(", "),
            other => other.to_string(),
        };
        lines.push(format!("{}: {text}{}", label_of(k), unit_of(k)));
    }
    lines
}

/// "analytic_critical_speed_m_s" → "analytic critical speed".
fn label_of(key: &str) -> String {
    let base = UNITS
        .iter()
        .find_map(|(suffix, _)| key.strip_suffix(suffix))
        .unwrap_or(key);
    base.replace('_', " ")
}

/// The unit named by a key's suffix, with a leading space.
fn unit_of(key: &str) -> String {
    UNITS
        .iter()
        .find(|(suffix, _)| key.ends_with(suffix))
        .map(|(_, u)| format!(" {u}"))
        .unwrap_or_default()
}

/// Key suffixes and their units, longest first where one ends another.
const UNITS: [(&str, &str); 12] = [
    ("_w_mm2", "W/mm²"),
    ("_m_s", "m/s"),
    ("_kmh", "km/h"),
    ("_mpa", "MPa"),
    ("_mrad", "mrad"),
    ("_rad", "rad"),
    ("_hz", "Hz"),
    ("_mm", "mm"),
    ("_kn", "kN"),
    ("_n", "N"),
    ("_s", "s"),
    ("_m", "m"),
];

/// The latency table (hop, p50, p90, p99, max in µs, samples) on stderr.
pub fn print_latency_table(latency: &BTreeMap<String, Quantiles>) {
    eprintln!(
        "  {:<18} {:>10} {:>10} {:>10} {:>10} {:>9}",
        "hop", "p50 µs", "p90 µs", "p99 µs", "max µs", "samples"
    );
    for (hop, q) in latency {
        eprintln!(
            "  {:<18} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>9}",
            hop,
            q.p50_ns as f64 / 1e3,
            q.p90_ns as f64 / 1e3,
            q.p99_ns as f64 / 1e3,
            q.max_ns as f64 / 1e3,
            q.samples
        );
    }
}

/// `railcosim run`.
pub fn command(args: &RunArgs) -> anyhow::Result<()> {
    let checked = prepare(args.scenario.as_deref(), &args.set)?;
    let replace = parse_replacements(&args.replace, checked.contacts())?;
    let run_dir = args.out.clone().unwrap_or_else(|| fresh_run_dir(&checked.name));
    prepare_out_dir(&run_dir, args.force, needed_bytes(&checked))?;
    procset::install_signal_handlers();
    let summary = execute(&checked, &run_dir, &replace, false, Vec::new())?;
    print_summary(&summary);
    if summary.status != "ok" {
        print_kept(&summary);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    }
    match &summary.error {
        None => Ok(()),
        Some(e) => Err(anyhow!("{e}")),
    }
}

/// After a run that did not end well: what its folder kept.
fn print_kept(s: &Summary) {
    match s.last_time_s {
        Some(t) => eprintln!(
            "  kept: timeseries.csv up to t = {t:.4} s of {} s, the distributions received and the plots that could be made; parts/ stays (railcosim join {} rebuilds from it)",
            s.duration_s, s.run_dir
        ),
        None => eprintln!("  kept: no time histories (the run ended before its first recorded step)"),
    }
}

/// `railcosim join RUN_DIR`: rebuilds `timeseries.csv`, the results, `latency.csv`, the plots
/// and `summary.json` from the parts of a run (e.g. one whose launcher was killed) and says
/// what is missing.
pub fn join_command(args: &JoinArgs) -> anyhow::Result<()> {
    let dir = &args.run_dir;
    let scenario = dir.join("scenario.toml");
    if !scenario.exists() {
        bail!(
            "{}: not a run folder ({} is missing)",
            dir.display(),
            scenario.display()
        );
    }
    if !dir.join("parts").is_dir() {
        bail!(
            "{}: no parts/ to join (a run that ended well has joined them into timeseries.csv already)",
            dir.display()
        );
    }
    let checked = prepare(scenario.to_str(), &[])?;
    let dir = dir.canonicalize()?;
    let summary_path = dir.join("summary.json");
    let previous: serde_json::Value = std::fs::read_to_string(&summary_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_else(|| serde_json::json!({}));
    let assembled = assemble(&checked, &dir, true)?;
    let joined = assembled
        .joined
        .with_context(|| format!("joining the parts of {}", dir.display()))?;
    let steps = checked.run.steps();
    let steps_done = joined
        .last_time_s
        .map_or(0, |t| ((t / checked.run.step).round() as u64).min(steps));
    let complete = steps_done + checked.run.output_every() >= steps;
    let previous_status = previous["status"].as_str().unwrap_or("running").to_string();
    let mut summary = previous.clone();
    let status = match previous_status.as_str() {
        "failed" | "interrupted" => previous_status.clone(),
        _ if complete => "ok".into(),
        _ => "incomplete".into(),
    };
    let fill = |s: &mut serde_json::Value, k: &str, v: serde_json::Value| {
        if let Some(o) = s.as_object_mut() {
            o.insert(k.into(), v);
        }
    };
    fill(&mut summary, "scenario", checked.name.clone().into());
    fill(&mut summary, "status", status.clone().into());
    if status == "incomplete" {
        fill(
            &mut summary,
            "error",
            format!("the launcher ended before the run did (summary.json said '{previous_status}'); joined afterwards by railcosim join").into(),
        );
    }
    fill(&mut summary, "run_dir", dir.display().to_string().into());
    fill(&mut summary, "steps", steps.into());
    fill(&mut summary, "steps_done", steps_done.into());
    fill(&mut summary, "last_time_s", joined.last_time_s.into());
    fill(&mut summary, "step_s", checked.run.step.into());
    fill(&mut summary, "duration_s", checked.run.duration.into());
    fill(&mut summary, "results", serde_json::to_value(&assembled.results)?);
    if !assembled.latency.is_empty() {
        fill(&mut summary, "latency", serde_json::to_value(&assembled.latency)?);
    }
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", summary_path.display()))?;
    eprintln!("joined {}: status {status}", dir.display());
    match joined.last_time_s {
        Some(t) => eprintln!(
            "  timeseries.csv: {} rows, up to t = {t:.4} s of {} s ({steps_done} of {steps} steps)",
            joined.rows, checked.run.duration
        ),
        None => eprintln!("  timeseries.csv: no rows"),
    }
    for n in &joined.notes {
        eprintln!("  {n}");
    }
    let mut missing = Vec::new();
    if !complete {
        missing.push(format!(
            "the steps after t = {:.4} s",
            joined.last_time_s.unwrap_or(0.0)
        ));
    }
    if assembled.latency.is_empty() {
        missing.push("latency histograms (each process writes them when it ends; killed processes wrote none)".into());
    }
    if !dir.join("distributions").is_dir() {
        missing.push("distributions (none were received)".into());
    }
    if !missing.is_empty() {
        eprintln!("  missing: {}", missing.join("; "));
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(56017.5620868, 3), "56018");
        assert_eq!(sig(56.0175620868, 3), "56.0");
        assert_eq!(sig(0.10912, 3), "0.109");
        assert_eq!(sig(1.3062710787556127, 3), "1.31");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(1.2e-7, 2), "1.2e-7");
    }

    #[test]
    fn results_read_as_a_table_with_units() {
        let mut r = BTreeMap::new();
        r.insert("hunting".to_string(), serde_json::json!(false));
        r.insert("ws1_motion".to_string(), serde_json::json!("decays"));
        r.insert("limit_cycle_amplitude_mm".to_string(), serde_json::json!(0.0123456));
        r.insert("limit_cycle_window_s".to_string(), serde_json::json!(0.125));
        r.insert("ws1_frequency_hz".to_string(), serde_json::Value::Null);
        r.insert(
            "static_wheel_load_n".to_string(),
            serde_json::json!(vec![56017.56208683695; 8]),
        );
        r.insert(
            "analytic_critical_speed_m_s".to_string(),
            serde_json::json!(69.04812345),
        );
        let lines = result_lines(&r);
        assert!(lines[0].contains("decays") && !lines[0].contains("Hz"), "{lines:?}");
        assert!(
            lines[1].starts_with("wheel") && lines[1].contains("static Fz kN"),
            "{lines:?}"
        );
        assert!(
            lines[2].starts_with("c0 ws1 L") && lines[2].trim_end().ends_with("56.0"),
            "{lines:?}"
        );
        assert_eq!(lines.len(), 1 + 1 + 8 + 1, "{lines:?}");
        assert_eq!(lines[10], "analytic critical speed: 69.05 m/s");
    }
}
