//! How the participants of a run wake each other: the scenario key `run.transport`
//! (docs/coupling.md has the measured figures).
//!
//! The messages always go over iceoryx2 publish-subscribe; what differs is who rings and what
//! a participant sleeps on:
//!
//! | `run.transport` | who rings | a participant sleeps on | wake-ups per step (N contacts) |
//! |---|---|---|---|
//! | `iceoryx2` (default) | the publisher that completes a set ([`super::board`]) | a futex word of the step board | N + 2 |
//! | `iceoryx2-events-once` | the same | its iceoryx2 event (`wake/<role>`, Unix datagram) | N + 2 |
//! | `iceoryx2-events` | every publisher, after every message | its iceoryx2 event | up to 2N + 2N |
//!
//! `iceoryx2-events` needs nothing but iceoryx2, so any iceoryx2 program takes part (the Python
//! contact of `examples/python/` does); the launcher picks it when a role is replaced by a
//! command and the scenario does not name a transport. The two others need every participant
//! to use the step board.

use std::str::FromStr;

/// The wake-up scheme of a run (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Transport {
    /// Completion on the step board, futex bells.
    Futex,
    /// Completion on the step board, iceoryx2 event bells.
    EventsOnce,
    /// Every message rings its receivers' iceoryx2 events.
    Events,
}

impl Transport {
    /// The scenario values, in the order of the table above.
    pub const NAMES: [&'static str; 3] = ["iceoryx2", "iceoryx2-events-once", "iceoryx2-events"];
    pub const ALL: [Transport; 3] = [Transport::Futex, Transport::EventsOnce, Transport::Events];

    pub fn name(self) -> &'static str {
        match self {
            Transport::Futex => Self::NAMES[0],
            Transport::EventsOnce => Self::NAMES[1],
            Transport::Events => Self::NAMES[2],
        }
    }

    /// Whether the run needs a step board.
    pub fn uses_board(self) -> bool {
        !matches!(self, Transport::Events)
    }

    /// Whether the participants sleep on iceoryx2 events (else on the board's futex words).
    pub fn uses_events(self) -> bool {
        !matches!(self, Transport::Futex)
    }
}

impl std::fmt::Display for Transport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown transport name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown transport '{0}', expected one of: iceoryx2, iceoryx2-events-once, iceoryx2-events")]
pub struct UnknownTransport(pub String);

impl FromStr for Transport {
    type Err = UnknownTransport;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| UnknownTransport(s.to_string()))
    }
}

/// What a participant has just published, for [`super::Link::announce`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Published {
    /// Vehicle (slot 0) or track (1): its states of `step`.
    States { slot: usize, step: u64 },
    /// Contact `contact`: its result of `step`.
    Result { contact: usize, step: u64 },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_reads_back() {
        for t in Transport::ALL {
            assert_eq!(t.name().parse::<Transport>(), Ok(t));
        }
        let e = "tcp".parse::<Transport>().unwrap_err();
        assert!(e.to_string().contains("iceoryx2-events-once"));
    }
}
