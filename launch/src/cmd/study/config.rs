//! The four configurations of Kaiser (2012) §3: rigid or flexible wheelsets (first letter) on
//! rigid or flexible rails (second letter), as scenario overrides of the built-in scenarios.

use serde::Serialize;

/// One of RR, FR, RF, FF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Config {
    RR,
    FR,
    RF,
    FF,
}

impl Config {
    pub const ALL: [Config; 4] = [Config::RR, Config::FR, Config::RF, Config::FF];

    pub fn name(self) -> &'static str {
        match self {
            Config::RR => "RR",
            Config::FR => "FR",
            Config::RF => "RF",
            Config::FF => "FF",
        }
    }

    /// What the letters mean, for the report.
    pub fn description(self) -> &'static str {
        match self {
            Config::RR => "rigid wheelsets, rigid rails",
            Config::FR => "flexible wheelsets, rigid rails",
            Config::RF => "rigid wheelsets, flexible track",
            Config::FF => "flexible wheelsets, flexible track",
        }
    }

    pub fn flexible_wheelsets(self) -> bool {
        matches!(self, Config::FR | Config::FF)
    }

    pub fn flexible_track(self) -> bool {
        matches!(self, Config::RF | Config::FF)
    }

    /// The scenario keys that select this configuration. Flexible wheelsets also take their
    /// largest stable step (the `hunting` scenario's 5e-4 s, chosen by convergence of the rigid
    /// coach, is refused for them).
    pub fn sets(self) -> Vec<String> {
        let mut sets = vec![
            format!(
                "vehicle.wheelsets={}",
                if self.flexible_wheelsets() { "flexible" } else { "rigid" }
            ),
            format!(
                "track.model={}",
                if self.flexible_track() { "flexible" } else { "rigid" }
            ),
        ];
        if self.flexible_wheelsets() {
            sets.push(format!("run.step={}", railcosim_vehicle::config::FLEXIBLE_MAX_STEP_S));
        }
        sets
    }

    /// Parses a comma-separated list such as `RR,FF` (case-insensitive).
    pub fn parse_list(spec: &str) -> anyhow::Result<Vec<Config>> {
        let mut out = Vec::new();
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let c = Config::ALL
                .into_iter()
                .find(|c| c.name().eq_ignore_ascii_case(part))
                .ok_or_else(|| {
                    anyhow::anyhow!("--configs: unknown configuration {part:?} (expected RR, FR, RF or FF)")
                })?;
            if !out.contains(&c) {
                out.push(c);
            }
        }
        if out.is_empty() {
            anyhow::bail!("--configs: no configuration given (expected a list such as RR,FR,RF,FF)");
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configurations_select_wheelsets_and_track() {
        assert_eq!(Config::RR.sets(), ["vehicle.wheelsets=rigid", "track.model=rigid"]);
        assert_eq!(
            Config::FF.sets(),
            ["vehicle.wheelsets=flexible", "track.model=flexible", "run.step=0.0001"]
        );
        assert_eq!(Config::parse_list("ff, rr,FF").unwrap(), [Config::FF, Config::RR]);
        assert!(Config::parse_list("RX").unwrap_err().to_string().contains("RX"));
    }
}
