//! Built-in scenarios (the TOML files under `launch/scenarios/`, compiled in) and scenario
//! resolution: a path to a TOML file, or the name of a built-in.

use anyhow::{Context, bail};
use railcosim_contact::model::ContactConfig;
use railcosim_shared::{RunConfig, ScenarioDoc};
use railcosim_track::config::TrackConfig;
use railcosim_vehicle::config::VehicleConfig;

/// The scenario `railcosim run` runs without arguments.
pub const DEFAULT: &str = "coach";

/// (name, TOML text) of every built-in scenario.
pub const BUILTIN: &[(&str, &str)] = &[
    ("single-wheelset", include_str!("../scenarios/single-wheelset.toml")),
    ("hunting", include_str!("../scenarios/hunting.toml")),
    ("centred-200", include_str!("../scenarios/centred-200.toml")),
    ("coach", include_str!("../scenarios/coach.toml")),
];

/// Finds a scenario by file path or built-in name.
pub fn load(spec: &str) -> anyhow::Result<ScenarioDoc> {
    let path = std::path::Path::new(spec);
    if path.exists() || spec.ends_with(".toml") {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading scenario file {spec}"))?;
        return Ok(ScenarioDoc::parse(&text, spec)?);
    }
    match BUILTIN.iter().find(|(name, _)| *name == spec) {
        Some((name, text)) => Ok(ScenarioDoc::parse(text, &format!("builtin:{name}"))?),
        None => bail!(
            "no scenario file and no built-in scenario named '{spec}'; built-ins: {}",
            BUILTIN.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// A scenario checked in full before any process starts.
#[derive(Debug, Clone)]
pub struct Checked {
    pub doc: ScenarioDoc,
    pub name: String,
    pub run: RunConfig,
    pub vehicle: VehicleConfig,
    /// Checked here so that a bad `[track]` or `[contact]` is refused before any process
    /// starts; the processes read their own sections again (the launcher builds a flexible
    /// track once before the run, to fill the modes cache).
    pub track: TrackConfig,
    #[allow(dead_code)]
    pub contact: ContactConfig,
}

impl Checked {
    pub fn new(doc: ScenarioDoc, fallback_name: &str) -> anyhow::Result<Self> {
        doc.check_sections(&["run", "vehicle", "track", "contact"])?;
        let run = RunConfig::from_doc(&doc)?;
        let vehicle = VehicleConfig::from_doc(&doc)?;
        let track = TrackConfig::from_doc(&doc)?;
        let contact = ContactConfig::from_doc(&doc)?;
        let name = doc.name_or(fallback_name);
        Ok(Self {
            doc,
            name,
            run,
            vehicle,
            track,
            contact,
        })
    }

    pub fn contacts(&self) -> usize {
        self.vehicle.wheel_count()
    }
}

/// `railcosim scenarios`: one line per built-in.
pub fn list() -> anyhow::Result<()> {
    for (name, text) in BUILTIN {
        let doc = ScenarioDoc::parse(text, name)?;
        let description = doc.table.get("description").and_then(|v| v.as_str()).unwrap_or("");
        let default = if *name == DEFAULT { " (default)" } else { "" };
        println!("{name:<18} {description}{default}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_is_valid() {
        for (name, _) in BUILTIN {
            let doc = load(name).unwrap();
            Checked::new(doc, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn unknown_name_lists_builtins() {
        let e = load("no-such-scenario").unwrap_err().to_string();
        assert!(e.contains("single-wheelset"), "{e}");
    }
}
