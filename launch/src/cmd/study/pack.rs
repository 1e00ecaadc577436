//! `railcosim study pack FROM --to ARCHIVE`: the finished hunting runs of a study, small enough
//! to carry to another machine and to go on there with `--resume`.
//!
//! The full study (BEM everywhere, 10 s per hunting run) takes longer than a working day on a
//! 2-core machine, and a machine's files may not outlive the day. A packed run keeps what
//! `--resume` reads back and what the report shows of it: `scenario.toml` (the very scenario,
//! compared as text), `summary.json` (status, wall time, results) and [`hunting::PORTRAIT_FILE`]
//! (the last half of y_ws and its rate, six significant digits): about 150 kB instead of 35 MB.
//! Centred runs are not packed: the report shows their patches (every contact's last
//! distribution, the plots), and a later sitting runs them again (FF's, the dearest, in about
//! 35 s). Unfinished and failed runs are not packed either: `--resume` runs them again.
//!
//! Packing into an archive adds the runs of this sitting to those of earlier ones; a run folder
//! there is replaced only if it is itself a packed run (only the three files), so a study's
//! full output is never overwritten.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::Args;

use super::RunOutcome;
use super::config::Config;
use super::hunting;

#[derive(Debug, Args)]
pub struct PackArgs {
    /// The study's folder (its --out).
    pub from: PathBuf,
    /// The archive: created if missing; runs packed there before are kept unless packed again.
    #[arg(long)]
    pub to: PathBuf,
}

/// The files of a packed run.
const PACKED_FILES: [&str; 3] = ["scenario.toml", "summary.json", hunting::PORTRAIT_FILE];

/// One run that was not packed, and why.
struct Skipped {
    run: String,
    why: String,
}

pub fn pack(a: &PackArgs) -> anyhow::Result<()> {
    if !a.from.is_dir() {
        bail!(
            "study pack: {} is not a folder (expected the --out folder of a study)",
            a.from.display()
        );
    }
    if same_folder(&a.from, &a.to) {
        bail!(
            "study pack: --to {} is the study's own folder; pack into another one",
            a.to.display()
        );
    }
    let mut packed: Vec<(String, f64)> = Vec::new();
    let mut skipped = Vec::new();
    let mut bytes = 0u64;
    for c in Config::ALL {
        let config_dir = a.from.join(c.name());
        let Ok(entries) = std::fs::read_dir(&config_dir) else {
            continue;
        };
        let mut runs: Vec<String> = entries
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| config_dir.join(n).is_dir())
            .collect();
        runs.sort();
        for run in runs {
            let name = format!("{}/{run}", c.name());
            let src = config_dir.join(&run);
            if !run.starts_with("hunting-") {
                skipped.push(Skipped {
                    run: name,
                    why: "not a hunting run; a later sitting runs it again".into(),
                });
                continue;
            }
            match pack_run(&src, &a.to.join(c.name()).join(&run)) {
                Ok(Some((wall, size))) => {
                    packed.push((name, wall));
                    bytes += size;
                }
                Ok(None) => skipped.push(Skipped {
                    run: name,
                    why: "not finished well; a later sitting runs it again".into(),
                }),
                Err(e) => return Err(e.context(format!("study pack: run {}", src.display()))),
            }
        }
    }
    if packed.is_empty() {
        bail!(
            "study pack: {} holds no finished hunting run (expected <config>/hunting-<v>kmh folders with a summary.json of status ok)",
            a.from.display()
        );
    }
    let wall: f64 = packed.iter().map(|(_, w)| w).sum();
    eprintln!(
        "packed {} finished hunting runs into {} ({:.1} MB; their own wall time {:.0} s = {:.1} h):",
        packed.len(),
        a.to.display(),
        bytes as f64 / 1e6,
        wall,
        wall / 3600.0
    );
    for (run, w) in &packed {
        eprintln!("  {run:<24} {w:>7.1} s");
    }
    for s in &skipped {
        eprintln!("  not packed: {}: {}", s.run, s.why);
    }
    eprintln!(
        "go on elsewhere: copy {} to a folder DIR, then `railcosim study kaiser2012 --out DIR --resume` with the same settings",
        a.to.display()
    );
    Ok(())
}

/// Packs the run in `src` into `dst` if it finished well: Some((its wall time s, bytes
/// written)); None if it did not finish well or its portrait cannot be read.
fn pack_run(src: &Path, dst: &Path) -> anyhow::Result<Option<(f64, u64)>> {
    let Ok(text) = std::fs::read_to_string(src.join("summary.json")) else {
        return Ok(None);
    };
    let Ok(outcome) = serde_json::from_str::<RunOutcome>(&text) else {
        return Ok(None);
    };
    if outcome.status != "ok" || outcome.error.is_some() || !src.join("scenario.toml").is_file() {
        return Ok(None);
    }
    let Some(portrait) = hunting::portrait(src) else {
        return Ok(None);
    };
    if dst.exists() {
        let foreign: Vec<String> = std::fs::read_dir(dst)
            .with_context(|| format!("cannot read {}", dst.display()))?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| !PACKED_FILES.contains(&n.as_str()))
            .collect();
        if !foreign.is_empty() {
            bail!(
                "--to: {} holds more than a packed run ({}); pack into a folder of its own",
                dst.display(),
                foreign.join(", ")
            );
        }
    }
    std::fs::create_dir_all(dst).with_context(|| format!("--to: cannot create {}", dst.display()))?;
    for file in ["scenario.toml", "summary.json"] {
        std::fs::copy(src.join(file), dst.join(file))
            .with_context(|| format!("cannot copy {} to {}", src.join(file).display(), dst.display()))?;
    }
    hunting::write_portrait(dst, &portrait)
        .with_context(|| format!("cannot write {}", dst.join(hunting::PORTRAIT_FILE).display()))?;
    let size = PACKED_FILES
        .iter()
        .filter_map(|f| std::fs::metadata(dst.join(f)).ok())
        .map(|m| m.len())
        .sum();
    Ok(Some((outcome.wall_time_s, size)))
}

/// Whether `a` and `b` name the same existing folder.
fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
