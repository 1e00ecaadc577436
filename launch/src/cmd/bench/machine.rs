//! What a benchmark figure was measured on: the CPU model, the CPUs this process may use, and
//! the idle state of a virtual machine's CPUs, printed and put in the JSON of every bench.
//!
//! The idle state matters for the coupling: a guest whose cpuidle driver is `haltpoll` with
//! `guest_halt_poll_ns` = 0 halts a CPU as soon as it has nothing to run, and waking a process
//! there costs an exit to the host and back (docs/coupling.md, "The floor and the halting
//! CPUs"). Nothing here changes a setting; unreadable files give `None`.

use serde::Serialize;

/// The machine of a benchmark run.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// `model name` of /proc/cpuinfo.
    pub cpu_model: Option<String>,
    /// CPUs this process may run on (`std::thread::available_parallelism`).
    pub cpus: Option<usize>,
    /// /sys/devices/system/cpu/cpuidle/current_driver (`haltpoll` in a KVM guest).
    pub cpuidle_driver: Option<String>,
    /// /sys/module/haltpoll/parameters/guest_halt_poll_ns: how long an idle guest CPU polls
    /// before it halts, ns.
    pub guest_halt_poll_ns: Option<u64>,
}

fn read_trimmed(path: &str) -> Option<String> {
    std::fs::read_to_string(path).ok().map(|s| s.trim().to_string())
}

impl Machine {
    /// Reads the machine's description.
    pub fn read() -> Self {
        let cpu_model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        });
        Machine {
            cpu_model,
            cpus: std::thread::available_parallelism().ok().map(|n| n.get()),
            cpuidle_driver: read_trimmed("/sys/devices/system/cpu/cpuidle/current_driver"),
            guest_halt_poll_ns: read_trimmed("/sys/module/haltpoll/parameters/guest_halt_poll_ns")
                .and_then(|v| v.parse().ok()),
        }
    }

    /// One line for a person: "AMD EPYC, 2 CPUs, cpuidle haltpoll (guest halt poll 0 ns: ...)".
    pub fn line(&self) -> String {
        let mut s = format!(
            "{}, {} CPUs",
            self.cpu_model.as_deref().unwrap_or("unknown CPU"),
            self.cpus.map_or("?".to_string(), |n| n.to_string())
        );
        if let Some(d) = &self.cpuidle_driver {
            s.push_str(&format!(", cpuidle {d}"));
        }
        match self.guest_halt_poll_ns {
            Some(0) => {
                s.push_str(" (guest halt poll 0 ns: an idle CPU halts at once, and waking it exits to the host)")
            }
            Some(ns) => s.push_str(&format!(" (guest halt poll {:.0} µs)", ns as f64 * 1e-3)),
            None => {}
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_names_the_cpus_and_the_halt_poll() {
        let m = Machine {
            cpu_model: Some("AMD EPYC".into()),
            cpus: Some(2),
            cpuidle_driver: Some("haltpoll".into()),
            guest_halt_poll_ns: Some(0),
        };
        let l = m.line();
        assert!(l.starts_with("AMD EPYC, 2 CPUs, cpuidle haltpoll"), "{l}");
        assert!(l.contains("halts at once"), "{l}");
        let m = Machine {
            guest_halt_poll_ns: Some(200_000),
            cpuidle_driver: None,
            ..m
        };
        assert_eq!(m.line(), "AMD EPYC, 2 CPUs (guest halt poll 200 µs)");
        // The machine this runs on is readable or honestly unknown, never an error.
        assert!(!Machine::read().line().is_empty());
    }
}
