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
//! Waiting: a receiver first polls its subscribers for a bounded spin budget (default
//! [`DEFAULT_SPIN_US`]), then blocks on its own iceoryx2 event service ("wake/<role>"), which
//! every sender it listens to notifies after publishing. On 2 cores with 11 processes, pure
//! spinning starves the processes that would produce the awaited data; the measured figures
//! are in the README ("Waiting strategy").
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
pub use ports::{DEFAULT_SPIN_US, Ipc, WAKE_SAFETY_NET, create_node, event, limits, pubsub};
pub use traits::{ContactModel, ModelError, TrackModel, VehicleModel};
pub use wake::Transport;
