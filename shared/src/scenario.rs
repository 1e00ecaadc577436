//! Scenario documents: TOML text with one table per process (`[run]`, `[vehicle]`, `[track]`,
//! `[contact]`), `--set section.key=value` overrides, and typed, range-checked access.
//!
//! Every key a model reads goes through [`Section`], which names the key, the file and the
//! expected range in its error, and [`Section::finish`] refuses keys that nobody read, so a
//! misspelt key is an error, never a silently used default. All values are SI.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fmt;

/// An error in a scenario, with the place it comes from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ScenarioError {
    /// What kind of document: "scenario", or "case" for a contact case file.
    pub document: &'static str,
    /// The file, or `builtin:<name>`.
    pub source_name: String,
    /// `section.key`, or empty for a syntax error.
    pub key: String,
    /// 1-based line and column, where known.
    pub location: Option<(usize, usize)>,
    pub problem: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.document, self.source_name)?;
        if let Some((line, col)) = self.location {
            write!(f, ", line {line}, column {col}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": key `{}`", self.key)?;
        }
        write!(f, ": {}", self.problem)
    }
}

/// Admissible range of a number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite value.
    Any,
    /// > 0.
    Positive,
    /// >= 0.
    NonNegative,
    /// Closed interval [lo, hi].
    Closed(f64, f64),
    /// Half-open interval [lo, hi).
    HalfOpen(f64, f64),
}

impl Range {
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Any => true,
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Closed(lo, hi) => (lo..=hi).contains(&v),
                Range::HalfOpen(lo, hi) => v >= lo && v < hi,
            }
    }

    pub fn describe(self) -> String {
        match self {
            Range::Any => "a finite number".into(),
            Range::Positive => "a number > 0".into(),
            Range::NonNegative => "a number >= 0".into(),
            Range::Closed(lo, hi) => format!("a number in [{lo}, {hi}]"),
            Range::HalfOpen(lo, hi) => format!("a number in [{lo}, {hi})"),
        }
    }
}

/// A parsed scenario with its origin.
#[derive(Debug, Clone)]
pub struct ScenarioDoc {
    pub source_name: String,
    /// "scenario", or "case" for a flat contact case file.
    document: &'static str,
    text: String,
    pub table: toml::Table,
    /// Keys set from the command line (their errors have no file location).
    overridden: BTreeSet<String>,
}

impl ScenarioDoc {
    /// Parses TOML text; `source_name` is the file path or `builtin:<name>`.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        let doc = Self::parse_as(text, source_name, "scenario")?;
        for (name, value) in &doc.table {
            if !value.is_table() && name != "name" && name != "description" {
                return Err(ScenarioError {
                    document: doc.document,
                    source_name: source_name.to_string(),
                    key: name.clone(),
                    location: locate(text, None, name),
                    problem: "expected a table such as [run], [vehicle], [track] or [contact], or the string keys name and description".into(),
                });
            }
        }
        Ok(doc)
    }

    /// Parses a flat document without sections (a contact case file, `document` = "case"),
    /// read through [`ScenarioDoc::root`].
    pub fn parse_flat(text: &str, source_name: &str, document: &'static str) -> Result<Self, ScenarioError> {
        Self::parse_as(text, source_name, document)
    }

    fn parse_as(text: &str, source_name: &str, document: &'static str) -> Result<Self, ScenarioError> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let location = e.span().map(|span| line_col(text, span.start));
            ScenarioError {
                document,
                source_name: source_name.to_string(),
                key: String::new(),
                location,
                problem: e.message().trim().to_string(),
            }
        })?;
        Ok(Self {
            source_name: source_name.to_string(),
            document,
            text: text.to_string(),
            table,
            overridden: BTreeSet::new(),
        })
    }

    /// The scenario's name (`name = "..."`), or the given fallback.
    pub fn name_or(&self, fallback: &str) -> String {
        self.table
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or(fallback)
            .to_string()
    }

    /// Applies one `section.key=value` override. The value is read as a TOML value (number,
    /// boolean, quoted string, array); anything else is taken as a bare string.
    pub fn set(&mut self, assignment: &str) -> Result<(), ScenarioError> {
        let err = |key: &str, problem: String| ScenarioError {
            document: self.document,
            source_name: "--set".into(),
            key: key.to_string(),
            location: None,
            problem,
        };
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| err(assignment, "expected KEY=VALUE, e.g. vehicle.mass=1500".into()))?;
        let key = key.trim();
        let (section, field) = key
            .split_once('.')
            .ok_or_else(|| err(key, "expected SECTION.KEY, e.g. vehicle.mass".into()))?;
        if section.is_empty() || field.is_empty() || field.contains('.') {
            return Err(err(key, "expected SECTION.KEY, e.g. vehicle.mass".into()));
        }
        let raw = raw.trim();
        let value = format!("v = {raw}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.to_string()));
        let entry = self
            .table
            .entry(section.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(t) = entry else {
            return Err(err(key, format!("`{section}` is not a table")));
        };
        t.insert(field.to_string(), value);
        self.overridden.insert(key.to_string());
        Ok(())
    }

    /// Typed access to one section; absent sections read as empty.
    pub fn section(&self, name: &'static str) -> Section<'_> {
        Section {
            doc: self,
            name,
            table: self.table.get(name).and_then(|v| v.as_table()),
            used: RefCell::new(BTreeSet::new()),
        }
    }

    /// Typed access to the top level of a flat document ([`ScenarioDoc::parse_flat`]).
    pub fn root(&self) -> Section<'_> {
        Section {
            doc: self,
            name: "",
            table: Some(&self.table),
            used: RefCell::new(BTreeSet::new()),
        }
    }

    /// Refuses top-level tables that no model reads.
    pub fn check_sections(&self, known: &[&str]) -> Result<(), ScenarioError> {
        for name in self.table.keys() {
            if name != "name" && name != "description" && !known.contains(&name.as_str()) {
                return Err(ScenarioError {
                    document: self.document,
                    source_name: self.source_name.clone(),
                    key: name.clone(),
                    location: locate(&self.text, None, name),
                    problem: format!("unknown section; expected one of {}", known.join(", ")),
                });
            }
        }
        Ok(())
    }

    /// The scenario as run (after overrides), as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.table).unwrap_or_default()
    }

    fn error(&self, section: &str, key: &str, problem: String) -> ScenarioError {
        let (full, section) = if section.is_empty() {
            (key.to_string(), None)
        } else {
            (format!("{section}.{key}"), Some(section))
        };
        let (source_name, location) = if self.overridden.contains(&full) {
            ("--set".to_string(), None)
        } else {
            (self.source_name.clone(), locate(&self.text, section, key))
        };
        ScenarioError {
            document: self.document,
            source_name,
            key: full,
            location,
            problem,
        }
    }
}

/// Typed, range-checked reader of one scenario section. Call [`Section::finish`] after the
/// last read so that unknown keys are refused.
pub struct Section<'a> {
    doc: &'a ScenarioDoc,
    name: &'static str,
    table: Option<&'a toml::Table>,
    used: RefCell<BTreeSet<String>>,
}

impl Section<'_> {
    fn raw(&self, key: &str) -> Option<&toml::Value> {
        self.used.borrow_mut().insert(key.to_string());
        self.table.and_then(|t| t.get(key))
    }

    pub fn error(&self, key: &str, problem: impl Into<String>) -> ScenarioError {
        self.doc.error(self.name, key, problem.into())
    }

    /// Whether the key is present (marks it as known).
    pub fn has(&self, key: &str) -> bool {
        self.raw(key).is_some()
    }

    /// A number (integers are accepted) with a default; `unit` is named in errors.
    pub fn f64(&self, key: &str, default: f64, range: Range, unit: &str) -> Result<f64, ScenarioError> {
        match self.opt_f64(key, range, unit)? {
            Some(v) => Ok(v),
            None => Ok(default),
        }
    }

    /// A number that must be given.
    pub fn required_f64(&self, key: &str, range: Range, unit: &str) -> Result<f64, ScenarioError> {
        match self.opt_f64(key, range, unit)? {
            Some(v) => Ok(v),
            None => {
                let unit_txt = if unit.is_empty() {
                    String::new()
                } else {
                    format!(" ({unit})")
                };
                Err(self.error(key, format!("missing: expected {}{unit_txt}", range.describe())))
            }
        }
    }

    pub fn opt_f64(&self, key: &str, range: Range, unit: &str) -> Result<Option<f64>, ScenarioError> {
        let Some(value) = self.raw(key) else {
            return Ok(None);
        };
        let unit_txt = if unit.is_empty() {
            String::new()
        } else {
            format!(" ({unit})")
        };
        let v = match value {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(self.error(
                    key,
                    format!(
                        "expected {}{unit_txt}, found {} {other}",
                        range.describe(),
                        other.type_str()
                    ),
                ));
            }
        };
        if !range.contains(v) {
            return Err(self.error(
                key,
                format!("{v} is out of range: expected {}{unit_txt}", range.describe()),
            ));
        }
        Ok(Some(v))
    }

    /// A non-negative integer within [min, max].
    pub fn usize(&self, key: &str, default: usize, min: usize, max: usize) -> Result<usize, ScenarioError> {
        let Some(value) = self.raw(key) else {
            return Ok(default);
        };
        match value {
            // Compared as u64 (a TOML integer is an i64; `max as i64` would wrap for
            // usize::MAX and refuse every value).
            toml::Value::Integer(i) if u64::try_from(*i).is_ok_and(|u| u >= min as u64 && u <= max as u64) => {
                Ok(*i as usize)
            }
            toml::Value::Integer(i) => Err(self.error(
                key,
                format!("{i} is out of range: expected an integer in [{min}, {max}]"),
            )),
            other => Err(self.error(
                key,
                format!(
                    "expected an integer in [{min}, {max}], found {} {other}",
                    other.type_str()
                ),
            )),
        }
    }

    pub fn bool(&self, key: &str, default: bool) -> Result<bool, ScenarioError> {
        match self.raw(key) {
            None => Ok(default),
            Some(toml::Value::Boolean(b)) => Ok(*b),
            Some(other) => Err(self.error(
                key,
                format!("expected true or false, found {} {other}", other.type_str()),
            )),
        }
    }

    /// One of the given words.
    pub fn choice(&self, key: &str, default: &str, allowed: &[&str]) -> Result<String, ScenarioError> {
        let v = self.string(key, default)?;
        if allowed.contains(&v.as_str()) {
            Ok(v)
        } else {
            Err(self.error(key, format!("'{v}' is not one of: {}", allowed.join(", "))))
        }
    }

    pub fn string(&self, key: &str, default: &str) -> Result<String, ScenarioError> {
        match self.raw(key) {
            None => Ok(default.to_string()),
            Some(toml::Value::String(s)) => Ok(s.clone()),
            Some(other) => Err(self.error(key, format!("expected a string, found {} {other}", other.type_str()))),
        }
    }

    /// Refuses keys of this section that were never read.
    pub fn finish(&self) -> Result<(), ScenarioError> {
        let Some(table) = self.table else {
            return Ok(());
        };
        let used = self.used.borrow();
        for key in table.keys() {
            if !used.contains(key) {
                let known: Vec<&str> = used.iter().map(String::as_str).collect();
                let place = if self.name.is_empty() {
                    format!("this {}", self.doc.document)
                } else {
                    format!("[{}]", self.name)
                };
                return Err(self.error(key, format!("unknown key; {place} knows: {}", known.join(", "))));
            }
        }
        Ok(())
    }
}

/// Default `run.stall_timeout`, s: no step of FASTSIM, Hertz or the rigid bodies takes near it.
pub const STALL_TIMEOUT_S: f64 = 1.5;

/// Default `run.stall_timeout` with `contact.model = "bem"`, s. The BEM's longest single step
/// is its fallback march (a pseudo-time march when the tangential iteration runs out of its
/// budget, in hard flange impacts): in FF hunting at 330–360 km/h (5e-5 s, 2-core EPYC,
/// 2026-12-24) one contact process took 1.1–2.0 s for one step, and two 10 s runs were
/// declared hung at 7.18 and 7.67 s with the 1.5 s of [`STALL_TIMEOUT_S`] (docs/study.md).
pub const BEM_STALL_TIMEOUT_S: f64 = 10.0;

/// The `[run]` section, shared by all processes.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Simulated time, s.
    pub duration: f64,
    /// Macro step h, s.
    pub step: f64,
    /// Interval of the recorded time histories, s (a multiple of the step is used).
    pub output_interval: f64,
    /// A run with no step progress for this long is declared hung, s (default
    /// [`STALL_TIMEOUT_S`], [`BEM_STALL_TIMEOUT_S`] with the BEM contact).
    pub stall_timeout: f64,
    /// Time allowed for all processes to start and report ready, s.
    pub ready_timeout: f64,
    /// How the participants wake each other (`participant::wake`), if the scenario names it
    /// (else the launcher chooses: `iceoryx2`, or `iceoryx2-events` when a role is replaced by
    /// a command).
    pub transport: Option<crate::participant::Transport>,
}

impl RunConfig {
    pub fn from_doc(doc: &ScenarioDoc) -> Result<Self, ScenarioError> {
        let s = doc.section("run");
        let duration = s.f64("duration", 1.0, Range::Positive, "s")?;
        let step = s.f64("step", 1e-4, Range::Positive, "s")?;
        let output_interval = s.f64("output_interval", step, Range::Positive, "s")?;
        // The BEM's rare fallback march in a hard flange impact takes one contact process
        // over a second for one step (FF hunting, 5e-5 s: up to 1.99 s on a 2-core EPYC);
        // a hang is still seen within seconds.
        let bem = doc.section("contact").string("model", "").is_ok_and(|m| m == "bem");
        let default_stall = if bem { BEM_STALL_TIMEOUT_S } else { STALL_TIMEOUT_S };
        let stall_timeout = s.f64("stall_timeout", default_stall, Range::Positive, "s")?;
        let ready_timeout = s.f64("ready_timeout", 60.0, Range::Positive, "s")?;
        let names = crate::participant::Transport::NAMES;
        let transport = if s.has("transport") {
            let t = s.choice("transport", names[0], &names)?;
            Some(
                t.parse()
                    .map_err(|e: crate::participant::wake::UnknownTransport| s.error("transport", e.to_string()))?,
            )
        } else {
            None
        };
        if step > duration {
            return Err(s.error(
                "step",
                format!("step {step} s is longer than run.duration {duration} s"),
            ));
        }
        s.finish()?;
        Ok(Self {
            duration,
            step,
            output_interval,
            stall_timeout,
            ready_timeout,
            transport,
        })
    }

    /// Number of macro steps.
    pub fn steps(&self) -> u64 {
        (self.duration / self.step).round().max(1.0) as u64
    }

    /// Record every `output_every()` steps.
    pub fn output_every(&self) -> u64 {
        (self.output_interval / self.step).round().max(1.0) as u64
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

/// Line and column of `key = ...` inside `[section]` (or at top level), by a plain scan.
fn locate(text: &str, section: Option<&str>, key: &str) -> Option<(usize, usize)> {
    let mut current: Option<String> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix('[') {
            current = rest.split(']').next().map(|s| s.trim().to_string());
            if section.is_none() && current.as_deref() == Some(key) {
                return Some((i + 1, line.len() - trimmed.len() + 1));
            }
            continue;
        }
        if current.as_deref() == section
            && let Some(rest) = trimmed.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return Some((i + 1, line.len() - trimmed.len() + 1));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"t\"\n[run]\nduration = 2.0\nstep = 1e-3\n[vehicle]\nmass = -5\n";

    #[test]
    fn syntax_error_names_line_and_column() {
        let e = ScenarioDoc::parse("[run]\nduration = = 2\n", "x.toml").unwrap_err();
        assert_eq!(e.location.map(|l| l.0), Some(2));
        assert!(e.to_string().contains("x.toml, line 2"), "{e}");
    }

    #[test]
    fn range_error_names_key_file_and_line() {
        let doc = ScenarioDoc::parse(TEXT, "s.toml").unwrap();
        let s = doc.section("vehicle");
        let e = s.f64("mass", 1.0, Range::Positive, "kg").unwrap_err();
        assert_eq!(e.key, "vehicle.mass");
        assert_eq!(e.location, Some((6, 1)));
        let msg = e.to_string();
        assert!(
            msg.contains("> 0") && msg.contains("kg") && msg.contains("s.toml"),
            "{msg}"
        );
    }

    #[test]
    fn run_transport_is_one_of_the_known_names() {
        let doc = ScenarioDoc::parse("[run]\ntransport = \"iceoryx2-events\"\n", "s.toml").unwrap();
        let run = RunConfig::from_doc(&doc).unwrap();
        assert_eq!(run.transport, Some(crate::participant::Transport::Events));
        let doc = ScenarioDoc::parse("[run]\n", "s.toml").unwrap();
        assert_eq!(RunConfig::from_doc(&doc).unwrap().transport, None);
        let doc = ScenarioDoc::parse("[run]\ntransport = \"tcp\"\n", "s.toml").unwrap();
        let e = RunConfig::from_doc(&doc).unwrap_err();
        assert_eq!(e.key, "run.transport");
        let msg = e.to_string();
        assert!(msg.contains("iceoryx2-events-once") && msg.contains("s.toml"), "{msg}");
    }

    /// Integer keys up to usize::MAX take every non-negative value and refuse negative ones
    /// (`contact.record_every` was refused for every value when `max as i64` wrapped to −1).
    #[test]
    fn an_unbounded_integer_key_takes_any_non_negative_value() {
        let doc = ScenarioDoc::parse("[contact]\nevery = 10\nlimit = 7\nnegative = -1\n", "s.toml").unwrap();
        let c = doc.section("contact");
        assert_eq!(c.usize("every", 0, 0, usize::MAX).unwrap(), 10);
        assert_eq!(c.usize("missing", 3, 0, usize::MAX).unwrap(), 3);
        assert!(c.usize("negative", 0, 0, usize::MAX).is_err());
        let e = c.usize("limit", 0, 0, 5).unwrap_err();
        assert!(e.to_string().contains("7 is out of range"), "{e}");
    }

    /// The BEM's default stall timeout is its own; a stated one wins for every model.
    #[test]
    fn the_bem_waits_longer_before_a_run_is_declared_hung() {
        let stall = |text: &str| {
            RunConfig::from_doc(&ScenarioDoc::parse(text, "s.toml").unwrap())
                .unwrap()
                .stall_timeout
        };
        assert_eq!(stall("[run]\nduration = 1\n"), STALL_TIMEOUT_S);
        assert_eq!(stall("[contact]\nmodel = \"fastsim\"\n"), STALL_TIMEOUT_S);
        assert_eq!(stall("[contact]\nmodel = \"bem\"\n"), BEM_STALL_TIMEOUT_S);
        assert_eq!(stall("[run]\nstall_timeout = 3\n[contact]\nmodel = \"bem\"\n"), 3.0);
    }

    #[test]
    fn unknown_key_is_refused() {
        let doc = ScenarioDoc::parse("[run]\nduratoin = 1\n", "s.toml").unwrap();
        let e = RunConfig::from_doc(&doc).unwrap_err();
        assert_eq!(e.key, "run.duratoin");
    }

    #[test]
    fn overrides_apply_and_are_blamed_on_the_command_line() {
        let mut doc = ScenarioDoc::parse(TEXT, "s.toml").unwrap();
        doc.set("run.step=0.5").unwrap();
        doc.set("vehicle.model=wickens").unwrap();
        assert_eq!(doc.section("vehicle").string("model", "").unwrap(), "wickens");
        let run = RunConfig::from_doc(&doc).unwrap();
        assert_eq!(run.step, 0.5);
        assert_eq!(run.steps(), 4);
        doc.set("run.step=-1").unwrap();
        let e = RunConfig::from_doc(&doc).unwrap_err();
        assert_eq!(e.source_name, "--set");
        assert!(doc.set("novalue").is_err());
    }

    #[test]
    fn wrong_type_is_named() {
        let doc = ScenarioDoc::parse("[run]\nduration = \"long\"\n", "s.toml").unwrap();
        let e = RunConfig::from_doc(&doc).unwrap_err();
        assert!(e.problem.contains("found string"), "{e}");
    }

    #[test]
    fn flat_case_documents_name_file_line_key_and_range() {
        let doc = ScenarioDoc::parse_flat("kind = \"quadric\"\nda = -1e-3\nfoo = 1\n", "c.toml", "case").unwrap();
        let r = doc.root();
        let e = r.f64("da", 1e-3, Range::Positive, "m").unwrap_err().to_string();
        assert!(
            e.starts_with("case c.toml, line 2") && e.contains("`da`") && e.contains("> 0"),
            "{e}"
        );
        let e = r.required_f64("mu", Range::NonNegative, "-").unwrap_err().to_string();
        assert!(e.contains("`mu`") && e.contains("missing"), "{e}");
        r.string("kind", "").unwrap();
        let e = r.finish().unwrap_err().to_string();
        assert!(
            e.contains("`foo`") && e.contains("unknown key; this case knows") && e.contains("line 3"),
            "{e}"
        );
        let e = r.choice("kind", "", &["wheel-rail"]).unwrap_err().to_string();
        assert!(e.contains("wheel-rail"), "{e}");
        let e = ScenarioDoc::parse_flat("a = = 1", "bad.toml", "case")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("case bad.toml, line 1"), "{e}");
    }
}
