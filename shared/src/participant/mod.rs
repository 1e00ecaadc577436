//! Participant SDK: the ports of one role, the lifecycle handshake with the launcher, and the
//! step loop of explicit Jacobi coupling (docs/architecture.md, "The step and the protocol").
//!
//! A process is a model behind one of the traits [`VehicleModel`], [`TrackModel`] or
//! [`ContactModel`] and a call of [`run_vehicle`], [`run_track`] or [`run_contact`]:
//!
//! ```text
//! step n:  vehicle --WheelStates(n)--> contact i <--RailStates(n)-- track
//!          contact i --ContactResult(n)--> vehicle, track
//!          vehicle and track integrate t_n -> t_{n+1} and publish step n+1
//! ```
//!
//! Waiting: a receiver first polls its subscribers for a bounded budget (default
//! [`DEFAULT_SPIN_US`], `RAILCOSIM_SPIN_US`), calling `sched_yield` between looks, then blocks
//! on its futex word of the step board or its iceoryx2 event service ("wake/<role>"), which the
//! sender that completes its set rings. Yielding is what makes the wait cheap on a machine with
//! fewer cores than processes: a producer that is runnable on the same CPU gets it at once, and
//! a receiver that finds its data while polling was woken by nobody — no futex wake, no
//! inter-processor interrupt to a halted virtual CPU, which is what a step's wake-ups cost on
//! a KVM guest. Polling without yielding starves the producers (11 processes on 2 cores); the
//! measured figures are in docs/coupling.md ("Yielding instead of sleeping").
//!
//! Ending: every role checks for the launcher's Stop once per step (and whenever it blocks).
//! After the last step, after a failure and after a Stop alike, the role writes its outputs
//! (the model's `finish`: the part files it streamed since [`VehicleModel::stream_parts`],
//! up to the last recorded step) and its latency histograms before it returns; a role stopped
//! by the launcher returns `Ok` (the run was ended by another process or by the user). A part
//! stream that cannot write ends the run with [`SdkError::Output`] naming the file.
//!
//! Rooms: [`affinity`] (opt-in CPU pinning), [`ports`] (services, nodes, step subscribers), [`link`] (context, handshake, waiting,
//! the end of a role), [`traits`] (the model traits), `body` (the step loop of vehicle and
//! track), `contact` (the step loop of a contact), `settle` (the vehicle's settle phase over
//! the protocol), [`in_process`] (the same phases in one process).

pub mod affinity;
pub mod binary_contract;
pub mod board;
pub mod in_process;
pub mod link;
pub mod ports;
pub mod traits;
pub mod wake;

mod body;
mod contact;
mod settle;

pub use crate::error::SdkError;
pub use body::{run_track, run_vehicle};
pub use contact::run_contact;
pub use in_process::{InProcessError, run_in_process, settle_in_process, step_in_process};
pub use link::{Context, Link, version_requested};
pub use ports::{DEFAULT_SPIN_US, Ipc, WAKE_SAFETY_NET, create_node, event, limits, pubsub, spin_budget};
pub use traits::{ContactModel, ModelError, TrackModel, VehicleModel};
pub use wake::Transport;
