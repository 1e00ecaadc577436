//! `railcosim study kaiser2012`: the four configurations of Kaiser (2012) §3 — RR, FR, RF, FF —
//! in centred running at 200 km/h and in permanent hunting over a speed sweep, the nonlinear
//! critical speed of each by bisection, one self-contained `report.html` and `results.json`.
//!
//! Every run is an ordinary run folder under the study's folder (`<config>/centred`,
//! `<config>/hunting-<v>kmh`), so each can be opened, plotted or re-run on its own. All
//! configurations are checked (scenario keys) before the first run starts. `--jobs N` lets N
//! configurations go at once (default 1), each one run at a time: a run of ten processes that
//! poll with yields keeps the 2 cores busy by itself, and a second one no longer shortens the
//! study (docs/study.md).
//!
//! Rooms: [`config`] (the configurations as scenario keys), [`centred`] and [`hunting`] (one
//! run each and what is read from it; the bisection), [`paper`] (the paper's figures),
//! [`report`] (HTML and the figures), [`pack`] (a study's finished runs, small, to go on
//! elsewhere with `--resume`).

pub mod centred;
pub mod config;
pub mod hunting;
pub mod pack;
pub mod paper;
pub mod profiles;
pub mod report;
pub mod shifts;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use indicatif::ProgressBar;
use serde::Serialize;

use self::centred::CentredResult;
use self::config::Config;
use self::hunting::{Bracket, HuntPoint};
use crate::cmd::run::{execute, needed_bytes, prepare, prepare_out_dir};

#[derive(Debug, Subcommand)]
pub enum StudyCmd {
    /// Kaiser (2012) §3: RR, FR, RF and FF in centred running at 200 km/h and permanent
    /// hunting, with the critical speeds, as report.html and results.json.
    Kaiser2012(Kaiser2012Args),
    /// The finished hunting runs of a study folder, packed small (scenario, summary, phase
    /// portrait) to go on with `--resume` on another machine or another day.
    Pack(pack::PackArgs),
}

#[derive(Debug, Args)]
pub struct Kaiser2012Args {
    /// Folder of the study (default runs/study-kaiser2012-<time>); refused if not empty.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Empty a non-empty --out folder first.
    #[arg(long)]
    pub force: bool,
    /// Continue the study in --out: every run whose folder holds a finished summary.json
    /// (status ok) of the very scenario this study would run is read back, not run again;
    /// the others run (their folders emptied). For a long study interrupted or split over
    /// several sittings; results.json adds up every run's own wall time.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Cheap settings: FASTSIM hunting, short runs, a coarse sweep and bisection.
    #[arg(long)]
    pub quick: bool,
    /// Contact model of every run, bem or fastsim (default: bem; with --quick, FASTSIM for
    /// hunting and the BEM for the short centred runs).
    #[arg(long, value_parser = ["bem", "fastsim"])]
    pub contact: Option<String>,
    /// Hunting speeds in km/h as FROM:TO:STEP (default 330:400:10, the paper's; --quick 330:400:70).
    #[arg(long)]
    pub speeds_kmh: Option<String>,
    /// Simulated time of each hunting run, s (default 10; --quick 3).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Simulated time of each centred run, s (default 0.5; --quick 0.05).
    #[arg(long)]
    pub centred_duration: Option<f64>,
    /// Configurations to run, comma-separated (default RR,FR,RF,FF).
    #[arg(long, default_value = "RR,FR,RF,FF")]
    pub configs: String,
    /// Where the bisection of the critical speed starts when the sweep has no decaying speed
    /// below its slowest hunting one, km/h (default 150; --quick 200). It must decay; it is run
    /// only if no bisection step decays.
    #[arg(long)]
    pub bisect_from_kmh: Option<f64>,
    /// Width to which the critical speed is bracketed, km/h (default 5; --quick 10).
    #[arg(long)]
    pub resolution_kmh: Option<f64>,
    /// Configurations that run at the same time, each its own sequence of runs (1 to 4). Since
    /// the participants poll with yields instead of sleeping, one run keeps both cores busy
    /// and a second one no longer helps (quick study 167 s with 1, 173 s with 2; two BEM runs
    /// 15.3 s one after the other, 15.2 s at once: docs/study.md).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Print results.json on stdout at the end.
    #[arg(long)]
    pub json: bool,
}

pub fn command(cmd: &StudyCmd) -> anyhow::Result<()> {
    match cmd {
        StudyCmd::Kaiser2012(a) => kaiser2012(a),
        StudyCmd::Pack(a) => pack::pack(a),
    }
}

/// The settings of one study and its progress.
pub struct Study {
    pub centred_contact: String,
    pub hunting_contact: String,
    pub centred_duration_s: f64,
    pub hunting_duration_s: f64,
    pub speeds_kmh: Vec<f64>,
    pub resolution_kmh: f64,
    pub bisect_from_kmh: f64,
    bar: ProgressBar,
    /// `--resume`: finished runs are read back (module docs of [`Study::execute`]).
    resume: bool,
    /// Runs read back instead of run, and every run's own wall time, µs (read back or run).
    reused: std::sync::atomic::AtomicU64,
    runs_wall_us: std::sync::atomic::AtomicU64,
}

/// What the study takes from a run: from the run just made, or read back from the
/// `summary.json` of a finished one (`--resume`).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct RunOutcome {
    pub status: String,
    pub error: Option<String>,
    /// The run's own wall time (its `summary.json`), s.
    pub wall_time_s: f64,
    #[serde(default)]
    pub results: BTreeMap<String, serde_json::Value>,
}

/// The outcome of the finished run in `dir` if it is this very scenario (`scenario.toml` the
/// same text) and ended well; None otherwise (it is then run again).
fn finished_run(dir: &Path, checked: &crate::scenarios::Checked) -> Option<RunOutcome> {
    let toml = std::fs::read_to_string(dir.join("scenario.toml")).ok()?;
    if toml != checked.doc.to_toml() {
        return None;
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let outcome: RunOutcome = serde_json::from_str(&text).ok()?;
    (outcome.status == "ok" && outcome.error.is_none()).then_some(outcome)
}

impl Study {
    fn from_args(a: &Kaiser2012Args) -> anyhow::Result<Study> {
        let hunting_contact = a
            .contact
            .clone()
            .unwrap_or_else(|| if a.quick { "fastsim" } else { "bem" }.to_string());
        let centred_contact = a.contact.clone().unwrap_or_else(|| "bem".to_string());
        let speeds = a
            .speeds_kmh
            .clone()
            .unwrap_or_else(|| if a.quick { "330:400:70" } else { "330:400:10" }.to_string());
        let speeds_kmh = crate::range::parse(&speeds, "--speeds-kmh", 100)?;
        if let Some(v) = speeds_kmh.iter().find(|v| !(**v >= 10.0 && **v <= 600.0)) {
            bail!("--speeds-kmh: {v} km/h is out of range (expected 10 to 600 km/h)");
        }
        let hunting_duration_s = a.duration.unwrap_or(if a.quick { 3.0 } else { 10.0 });
        if !(0.5..=100.0).contains(&hunting_duration_s) {
            bail!("--duration {hunting_duration_s} s is out of range (expected 0.5 to 100 s)");
        }
        let centred_duration_s = a.centred_duration.unwrap_or(if a.quick { 0.05 } else { 0.5 });
        if !(0.005..=20.0).contains(&centred_duration_s) {
            bail!("--centred-duration {centred_duration_s} s is out of range (expected 0.005 to 20 s)");
        }
        let resolution_kmh = a.resolution_kmh.unwrap_or(if a.quick { 10.0 } else { 5.0 });
        if !(1.0..=100.0).contains(&resolution_kmh) {
            bail!("--resolution-kmh {resolution_kmh} is out of range (expected 1 to 100 km/h)");
        }
        let bisect_from_kmh = a.bisect_from_kmh.unwrap_or(if a.quick { 200.0 } else { 150.0 });
        if !(10.0..=600.0).contains(&bisect_from_kmh) {
            bail!("--bisect-from-kmh {bisect_from_kmh} is out of range (expected 10 to 600 km/h)");
        }
        Ok(Study {
            centred_contact,
            hunting_contact,
            centred_duration_s,
            hunting_duration_s,
            speeds_kmh,
            resolution_kmh,
            bisect_from_kmh,
            bar: ProgressBar::hidden(),
            resume: a.resume,
            reused: Default::default(),
            runs_wall_us: Default::default(),
        })
    }

    /// Runs the built-in `scenario` with `sets` in `dir` (emptied first), counting it on the
    /// study's progress bar; with `--resume` a finished run of the same scenario in `dir` is
    /// read back instead ([`finished_run`]).
    pub fn execute(&self, scenario: &str, sets: &[String], dir: &Path) -> anyhow::Result<RunOutcome> {
        use std::sync::atomic::Ordering::Relaxed;
        let checked = prepare(Some(scenario), sets)?;
        if self.resume
            && let Some(done) = finished_run(dir, &checked)
        {
            self.reused.fetch_add(1, Relaxed);
            self.runs_wall_us.fetch_add((done.wall_time_s * 1e6) as u64, Relaxed);
            self.bar.inc(1);
            return Ok(done);
        }
        prepare_out_dir(dir, true, needed_bytes(&checked))?;
        self.bar.set_message(format!("{}", dir.display()));
        let summary = execute(&checked, dir, &BTreeMap::new(), true, Vec::new())?;
        self.bar.inc(1);
        self.runs_wall_us.fetch_add((summary.wall_time_s * 1e6) as u64, Relaxed);
        Ok(RunOutcome {
            status: summary.status,
            error: summary.error,
            wall_time_s: summary.wall_time_s,
            results: summary.results,
        })
    }
}

/// The hunting results of one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct HuntingResult {
    /// The slowest speed of the sweep at which the motion hunts permanently, km/h.
    pub lowest_hunting_speed_kmh: Option<f64>,
    /// [fastest decaying, slowest hunting] speed from the bisection, km/h.
    pub critical_speed_kmh: Bracket,
    /// Every hunting run, sweep and bisection, in order of speed.
    pub speeds: Vec<HuntPoint>,
}

/// Everything one configuration gave.
#[derive(Debug, Clone, Serialize)]
pub struct ConfigResult {
    pub description: &'static str,
    pub centred: CentredResult,
    pub hunting: HuntingResult,
}

/// `results.json`.
#[derive(Debug, Serialize)]
pub struct StudyResults {
    pub command: String,
    pub settings: serde_json::Value,
    pub wall_time_s: f64,
    /// Every run's own wall time added up, s: with `--resume` also those of earlier sittings
    /// (launch and analysis outside the runs not counted).
    pub runs_wall_time_s: f64,
    /// Runs read back from an earlier sitting (`--resume`).
    pub runs_reused: u64,
    pub configurations: BTreeMap<&'static str, ConfigResult>,
    /// Contact position and pressure of the leading left wheel against y_ws (Figure 14).
    pub contact_vs_shift: Vec<shifts::Shift>,
    pub paper: paper::Paper,
}

fn kaiser2012(a: &Kaiser2012Args) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let mut study = Study::from_args(a)?;
    let configs = Config::parse_list(&a.configs)?;
    if !(1..=4).contains(&a.jobs) {
        bail!("--jobs {} is out of range (expected 1 to 4)", a.jobs);
    }
    // Every configuration's scenarios are checked before anything runs.
    for c in &configs {
        for scenario in ["centred-200", "hunting"] {
            prepare(Some(scenario), &c.sets()).with_context(|| {
                format!(
                    "configuration {} ({}) in scenario {scenario}",
                    c.name(),
                    c.description()
                )
            })?;
        }
    }
    let root = match &a.out {
        Some(dir) if a.resume => {
            std::fs::create_dir_all(dir).with_context(|| format!("--out {}: cannot create it", dir.display()))?;
            dir.clone()
        }
        Some(dir) => {
            prepare_out_dir(dir, a.force, 0)?;
            dir.clone()
        }
        None if a.resume => bail!("--resume continues the study in --out DIR: give the folder"),
        None => {
            let dir = PathBuf::from("runs").join(format!("study-kaiser2012-{}", crate::cmd::run::stamp()));
            prepare_out_dir(&dir, false, 0)?;
            dir
        }
    };
    // One study per folder at a time (a resumed one must not meet its first sitting).
    let _lock = lock_folder(&root)?;
    crate::procset::install_signal_handlers();
    let span = study.speeds_kmh[0] - study.bisect_from_kmh;
    let per_config = 1 + study.speeds_kmh.len() as u64 + 1 + hunting::bisection_runs(span.abs(), study.resolution_kmh);
    study.bar = crate::progress::bar(
        per_config * configs.len() as u64,
        "study",
        "runs",
        crate::progress::RateFrom::Now,
        false,
    );
    let out = run_configs(&study, &configs, &root, a.jobs)?;
    study.bar.set_message("contact against the lateral shift (Figure 14)");
    let load = out
        .values()
        .find_map(|c: &ConfigResult| c.centred.normal_force_kn)
        .map_or(56.0e3, |kn| kn * 1e3);
    let contact_vs_shift = if crate::procset::interrupted() {
        Vec::new()
    } else {
        shifts::solve(&root.join("figure14"), load, 200.0 / 3.6)
    };
    study.bar.finish_and_clear();
    let results = StudyResults {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        settings: serde_json::json!({
            "quick": a.quick,
            "centred_contact": study.centred_contact,
            "hunting_contact": study.hunting_contact,
            "centred_duration_s": study.centred_duration_s,
            "hunting_duration_s": study.hunting_duration_s,
            "speeds_kmh": study.speeds_kmh,
            "resolution_kmh": study.resolution_kmh,
            "bisect_from_kmh": study.bisect_from_kmh,
            "jobs": a.jobs,
        }),
        wall_time_s: t0.elapsed().as_secs_f64(),
        runs_wall_time_s: study.runs_wall_us.load(std::sync::atomic::Ordering::Relaxed) as f64 * 1e-6,
        runs_reused: study.reused.load(std::sync::atomic::Ordering::Relaxed),
        configurations: out,
        contact_vs_shift,
        paper: paper::paper(),
    };
    std::fs::write(root.join("results.json"), serde_json::to_string_pretty(&results)?)?;
    let html = report::write(&root, &results)?;
    print_summary(&results, &root, &html);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    }
    if crate::procset::interrupted() {
        bail!("study interrupted; the finished runs are kept in {}", root.display());
    }
    Ok(())
}

/// Runs every configuration, `jobs` configurations at a time (each its own thread running its
/// centred run, sweep and bisection one after the other). Stops at the first error.
fn run_configs(
    study: &Study,
    configs: &[Config],
    root: &Path,
    jobs: usize,
) -> anyhow::Result<BTreeMap<&'static str, ConfigResult>> {
    let out = std::sync::Mutex::new(BTreeMap::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failed = std::sync::atomic::AtomicBool::new(false);
    let worker = || -> anyhow::Result<()> {
        loop {
            if crate::procset::interrupted() || failed.load(std::sync::atomic::Ordering::SeqCst) {
                return Ok(());
            }
            let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            let Some(&c) = configs.get(k) else {
                return Ok(());
            };
            match run_config(study, c, &root.join(c.name())) {
                Ok(r) => {
                    out.lock()
                        .map_err(|_| anyhow::anyhow!("a study thread panicked"))?
                        .insert(c.name(), r);
                }
                Err(e) => {
                    failed.store(true, std::sync::atomic::Ordering::SeqCst);
                    return Err(e.context(format!("configuration {}", c.name())));
                }
            }
        }
    };
    let jobs = jobs.clamp(1, configs.len().max(1));
    if jobs == 1 {
        worker()?;
    } else {
        std::thread::scope(|s| -> anyhow::Result<()> {
            let handles: Vec<_> = (0..jobs).map(|_| s.spawn(worker)).collect();
            for h in handles {
                h.join().map_err(|_| anyhow::anyhow!("a study thread panicked"))??;
            }
            Ok(())
        })?;
    }
    out.into_inner().map_err(|_| anyhow::anyhow!("a study thread panicked"))
}

/// One configuration: centred running, the sweep, the bisection of the critical speed.
fn run_config(study: &Study, c: Config, dir: &Path) -> anyhow::Result<ConfigResult> {
    let centred = centred::run(study, c, &dir.join("centred"))?;
    let mut points = Vec::new();
    for &v in &study.speeds_kmh {
        if crate::procset::interrupted() {
            break;
        }
        points.push(hunting::run(
            study,
            c,
            v,
            &dir.join(format!("hunting-{v:.0}kmh")),
            true,
        )?);
    }
    let lowest = points.iter().filter(|p| p.hunting).map(|p| p.kmh).reduce(f64::min);
    let bracket = if crate::procset::interrupted() {
        [None, None]
    } else {
        hunting::bisect(&mut points, study.bisect_from_kmh, study.resolution_kmh, |v| {
            hunting::run(study, c, v, &dir.join(format!("hunting-{v:.0}kmh")), false)
        })?
    };
    points.sort_by(|a, b| a.kmh.total_cmp(&b.kmh));
    Ok(ConfigResult {
        description: c.description(),
        centred,
        hunting: HuntingResult {
            lowest_hunting_speed_kmh: lowest,
            critical_speed_kmh: bracket,
            speeds: points,
        },
    })
}

/// A number with `digits` decimals, or "–" for none.
pub fn show(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.digits$}"))
}

/// A bracket as text: "(235, 240] km/h", "≤ 150 km/h", "> 400 km/h".
pub fn bracket_text(b: &Bracket) -> String {
    match b {
        [Some(lo), Some(hi)] => format!("({lo:.0}, {hi:.0}] km/h"),
        [None, Some(hi)] => format!("≤ {hi:.0} km/h"),
        [Some(lo), None] => format!("> {lo:.0} km/h"),
        [None, None] => "not measured".to_string(),
    }
}

/// Holds an exclusive lock on `root/study.lock` while the study runs: a second study (or a
/// `--resume`) in the same folder is refused instead of emptying the first one's runs.
fn lock_folder(root: &Path) -> anyhow::Result<std::fs::File> {
    use std::os::fd::AsRawFd;
    let path = root.join("study.lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("--out: cannot open {}", path.display()))?;
    // SAFETY: flock on a file descriptor this function owns; LOCK_NB never blocks.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
        bail!(
            "--out {}: another study is running in this folder (it holds {}); wait for it or give another folder",
            root.display(),
            path.display()
        );
    }
    Ok(file)
}

fn print_summary(r: &StudyResults, root: &Path, html: &Path) {
    if r.runs_reused > 0 {
        eprintln!(
            "study kaiser2012: {} ({:.0} s wall; {} runs read back; all runs {:.0} s)",
            root.display(),
            r.wall_time_s,
            r.runs_reused,
            r.runs_wall_time_s
        );
    } else {
        eprintln!("study kaiser2012: {} ({:.0} s wall)", root.display(), r.wall_time_s);
    }
    eprintln!(
        "  {:<4} {:>15} {:>12} {:>18} {:>16} {:>22}",
        "cfg", "rim-rail mrad", "pmax MPa", "P_F/A maxima W/mm²", "lowest hunt km/h", "critical speed"
    );
    for (name, c) in &r.configurations {
        let maxima: Vec<String> = c
            .centred
            .power_density_maxima_w_mm2
            .iter()
            .map(|v| format!("{v:.1}"))
            .collect();
        eprintln!(
            "  {:<4} {:>15} {:>12} {:>18} {:>16} {:>22}",
            name,
            show(c.centred.rim_rail_angle_mrad, 2),
            show(c.centred.pmax_mpa, 0),
            if maxima.is_empty() {
                "–".to_string()
            } else {
                maxima.join(" / ")
            },
            show(c.hunting.lowest_hunting_speed_kmh, 0),
            bracket_text(&c.hunting.critical_speed_kmh)
        );
    }
    eprintln!("  report: {}", html.display());
    eprintln!("  results: {}", root.join("results.json").display());
}
