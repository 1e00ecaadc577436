//! railcosim-shared: the coupling protocol of railcosim (docs/architecture.md, "The step and the protocol").
//!
//! - [`protocol`]: the `#[repr(C)]` zero-copy messages and their version and layout hash;
//! - [`role`]: roles of the process set and the run's iceoryx2 service names;
//! - [`error`]: the SDK's errors;
//! - [`participant`]: the participant SDK (ports, handshake, step loop, waiting strategy);
//! - [`settle`]: the settle phase (static equilibrium before the run over the protocol);
//! - [`scenario`]: scenario documents with typed, range-checked keys;
//! - [`cache`]: where computed modes are cached (`$RAILCOSIM_CACHE_DIR`);
//! - [`coupling`]: shared linear algebra of the explicit coupling;
//! - [`layout`]: the vehicle's speed and wheelset positions, read once for vehicle and track;
//! - [`latency`]: HDR latency histograms per hop;
//! - [`output`]: the time-history table each process writes;
//! - [`cache`]: where computed modes are cached.

pub mod cache;
pub mod coupling;
pub mod error;
pub mod frames;
pub mod latency;
pub mod layout;
pub mod output;
pub mod participant;
pub mod protocol;
pub mod role;
pub mod scenario;
pub mod settle;

pub use layout::VehicleLayout;
pub use participant::{ContactModel, Context, ModelError, SdkError, TrackModel, VehicleModel};
pub use protocol::*;
pub use role::{Role, RunNames};
pub use scenario::{Range, RunConfig, ScenarioDoc, ScenarioError, Section};
pub use settle::{ContactOracle, LocalOracle, OracleError, SettleReport};

/// An error with its causes as one line, "outer: inner: …", for errors that travel as text
/// (a status message to the launcher, a field of a case-file error).
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(&c.to_string());
        cause = c.source();
    }
    out
}
