//! Roles of the process set and the iceoryx2 service names of a run.
//!
//! Every service of a run lives under `railcosim/<run-id>/`, where the run id is a random
//! 64-bit number chosen by the launcher, printed as 16 hex digits. Two runs on one machine
//! therefore never share a service.

use std::fmt;
use std::str::FromStr;

use crate::protocol::MAX_WHEELS;

/// A participant of the step loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    Vehicle,
    Track,
    /// Contact process of wheel `i` (0..7 = 2 (ws - 1) + side, L = 0, R = 1).
    Contact(u8),
}

impl Role {
    /// Numeric code used in headers and status messages: vehicle 1, track 2, contact i 16 + i.
    pub fn code(self) -> u32 {
        match self {
            Role::Vehicle => 1,
            Role::Track => 2,
            Role::Contact(i) => 16 + i as u32,
        }
    }

    pub fn from_code(code: u32) -> Option<Role> {
        match code {
            1 => Some(Role::Vehicle),
            2 => Some(Role::Track),
            c if (16..16 + MAX_WHEELS as u32).contains(&c) => Some(Role::Contact((c - 16) as u8)),
            _ => None,
        }
    }

    /// All roles of a run with `contacts` contact processes.
    pub fn all(contacts: usize) -> Vec<Role> {
        let mut roles = vec![Role::Vehicle, Role::Track];
        roles.extend((0..contacts as u8).map(Role::Contact));
        roles
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Role::Vehicle => write!(f, "vehicle"),
            Role::Track => write!(f, "track"),
            Role::Contact(i) => write!(f, "contact.{i}"),
        }
    }
}

/// Error for a role string that names no role.
#[derive(Debug, thiserror::Error)]
#[error("unknown role '{0}': expected vehicle, track or contact.N with N = 0..7")]
pub struct UnknownRole(pub String);

impl FromStr for Role {
    type Err = UnknownRole;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "vehicle" => Ok(Role::Vehicle),
            "track" => Ok(Role::Track),
            _ => s
                .strip_prefix("contact.")
                .and_then(|n| n.parse::<u8>().ok())
                .filter(|&n| (n as usize) < MAX_WHEELS)
                .map(Role::Contact)
                .ok_or_else(|| UnknownRole(s.to_string())),
        }
    }
}

/// Service names of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunNames {
    pub run_id: u64,
}

impl RunNames {
    pub fn new(run_id: u64) -> Self {
        Self { run_id }
    }

    fn prefix(&self) -> String {
        format!("railcosim/{:016x}", self.run_id)
    }

    pub fn wheel_states(&self) -> String {
        format!("{}/wheel_states", self.prefix())
    }
    pub fn rail_states(&self) -> String {
        format!("{}/rail_states", self.prefix())
    }
    pub fn contact(&self, i: u8) -> String {
        format!("{}/contact/{i}", self.prefix())
    }
    pub fn status(&self) -> String {
        format!("{}/status", self.prefix())
    }
    pub fn control(&self) -> String {
        format!("{}/control", self.prefix())
    }
    /// Event service a participant blocks on; senders notify it after publishing.
    pub fn wake(&self, role: Role) -> String {
        format!("{}/wake/{role}", self.prefix())
    }
    /// Event service of the launcher (status messages).
    pub fn wake_launcher(&self) -> String {
        format!("{}/wake/launcher", self.prefix())
    }
    /// Distribution slices for the recorder (pressure, traction, power density grids).
    pub fn slices(&self, i: u8) -> String {
        format!("{}/slices/{i}", self.prefix())
    }
}

/// Environment variables by which the launcher hands a participant its run.
pub mod env {
    /// Run id, 16 hex digits.
    pub const RUN_ID: &str = "RAILCOSIM_RUN_ID";
    /// Role, e.g. `contact.3`.
    pub const ROLE: &str = "RAILCOSIM_ROLE";
    /// Path of the scenario as run (TOML).
    pub const SCENARIO: &str = "RAILCOSIM_SCENARIO";
    /// Run folder, where a participant writes its part of the output.
    pub const RUN_DIR: &str = "RAILCOSIM_RUN_DIR";
    /// Number of contact processes of the run.
    pub const CONTACTS: &str = "RAILCOSIM_CONTACTS";
    /// Spin budget before blocking on an event, microseconds.
    pub const SPIN_US: &str = "RAILCOSIM_SPIN_US";
    /// How participants wake each other (`run.transport`: `iceoryx2`, `iceoryx2-events-once`,
    /// `iceoryx2-events`; unset: `iceoryx2-events`, what any iceoryx2 program speaks).
    pub const TRANSPORT: &str = "RAILCOSIM_TRANSPORT";
    /// POSIX shared-memory name of the run's step board (`participant::board`), for the
    /// transports that use it.
    pub const BOARD: &str = "RAILCOSIM_BOARD";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_round_trip() {
        for role in Role::all(8) {
            assert_eq!(role.to_string().parse::<Role>().ok(), Some(role));
            assert_eq!(Role::from_code(role.code()), Some(role));
        }
        assert!("contact.8".parse::<Role>().is_err());
        assert!("wheel".parse::<Role>().is_err());
    }

    #[test]
    fn run_names_are_distinct_per_run() {
        let a = RunNames::new(1);
        let b = RunNames::new(2);
        assert_ne!(a.wheel_states(), b.wheel_states());
        assert_eq!(a.contact(3), "railcosim/0000000000000001/contact/3");
    }
}
