//! Socket half of `railcosim bench coupling` (README, "Coupling latency"): the step exchange of the null-model process set over Unix domain sockets
//! and over TCP loopback (127.0.0.1 only), to compare with the same exchange over iceoryx2.
//!
//! # What runs
//! One OS process per role, exactly as in the iceoryx2 run: a vehicle, a track and K contact
//! processes, all started as `railcosim __socket-peer ...`. Vehicle and track listen; every
//! contact connects to both. Per step n (explicit Jacobi coupling, as in
//! [`railcosim_shared::participant`]):
//! 1. the vehicle sends `WheelStates(n)` to every contact, the track sends `RailStates(n)`;
//! 2. contact i, once it has both, replies `ContactResult(n)` to the vehicle and to the track;
//! 3. vehicle and track wait for the results of all contacts before step n + 1.
//!
//! The models are null models (no physics, the contact copies a few fields), so the figures are
//! those of the transport and the step loop alone. Messages are the raw bytes of the protocol's
//! fixed-size `#[repr(C)]` structs (no serialisation), written with one `write_all` per message
//! on blocking sockets (TCP_NODELAY on TCP) and read with `read_exact`; a receiver waiting for
//! several peers blocks in `poll(2)` and takes the messages in arrival order. Nothing spins: on
//! 2 cores with 10 processes, blocking is what a socket-based co-simulation would do.
//!
//! # What it measures
//! HDR histograms (ns of CLOCK_MONOTONIC, [`railcosim_shared::latency`]) of
//! - `step exchange`: in the vehicle, from just before the first write of `WheelStates(n)` to
//!   the receipt of the last `ContactResult(n)` (one sample per step);
//! - `vehicle→contact`, `track→contact`, `contact→vehicle`, `contact→track`: receive time
//!   (after `read_exact` returned the whole message) minus the header's send time, stamped just
//!   before the write of that very message (one sample per step and contact).
//!
//! # Connection set-up
//! Each connection starts with a [`Hello`] from the contact (magic, protocol version, layout
//! hash, role), so a server knows which contact is which and refuses a peer of another protocol
//! version; the server answers one byte `ACK` on every connection once all K contacts are
//! there, and each contact answers `READY` once both servers have acknowledged. So no step is
//! timed before the whole set is connected.
//!
//! The launcher side ([`run_socket_bench`]) runs everything in a fresh private temp directory
//! (sockets, address files, histograms, the peers' stderr), removed afterwards; it waits for
//! the peers with a timeout, and on any failure kills and reaps every peer still running and
//! names the one that failed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use anyhow::{Context as _, anyhow, bail};
use railcosim_shared::latency::Quantiles;
use railcosim_shared::{MAX_WHEELS, Role};

mod connection;
mod event_floor;
mod launcher;
mod ops;
mod peers;
mod shm;
mod wire;

use connection::*;
use launcher::*;
use peers::*;
use wire::*;

pub use ops::{BATCH as OPS_BATCH, OpCost, iceoryx2_ops};
/// Name of the hidden subcommand that runs one peer.
pub const PEER_SUBCOMMAND: &str = "__socket-peer";

/// Hop names of the report (the same names as the iceoryx2 run's latency table).
pub const STEP_EXCHANGE: &str = "step exchange";
pub const VEHICLE_TO_CONTACT: &str = "vehicle→contact";
pub const TRACK_TO_CONTACT: &str = "track→contact";
pub const CONTACT_TO_VEHICLE: &str = "contact→vehicle";
pub const CONTACT_TO_TRACK: &str = "contact→track";
const HOPS: [&str; 5] = [
    STEP_EXCHANGE,
    VEHICLE_TO_CONTACT,
    TRACK_TO_CONTACT,
    CONTACT_TO_VEHICLE,
    CONTACT_TO_TRACK,
];

/// How long a peer waits for any single message or connection before giving up.
const IO_TIMEOUT: Duration = Duration::from_secs(10);
/// How long the launcher waits for vehicle and track to listen.
const LISTEN_TIMEOUT: Duration = Duration::from_secs(10);
/// Launcher timeout of the whole bench: this plus [`STEP_ALLOWANCE`] per step.
const RUN_BASE_TIMEOUT: Duration = Duration::from_secs(20);
const STEP_ALLOWANCE: Duration = Duration::from_millis(5);
/// How often the launcher looks for the servers' addresses, and for exits during the run (the
/// latter rarely, not to disturb the measurement; it only bounds how soon a failure is seen).
const LISTEN_POLL: Duration = Duration::from_millis(1);
const RUN_POLL: Duration = Duration::from_millis(10);

/// Byte a server sends on every connection once all contacts said hello.
const ACK: u8 = b'A';
/// Byte a contact sends to both servers once both acknowledged.
const READY: u8 = b'R';

/// The transport of a bench run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Transport {
    /// Unix domain stream sockets.
    Uds,
    /// TCP over the loopback interface, 127.0.0.1 only.
    Tcp,
    /// The wake pattern alone on the step board's futex words, no message at all (the floor).
    Floor,
    /// iceoryx2 byte-slice messages of `--payload` bytes woken through the step board, as the
    /// participants of a run (`shm` module).
    Iceoryx2,
    /// The floor's pattern woken by iceoryx2 0.10's default IPC event (Unix datagram).
    FloorDatagram,
    /// The floor's pattern woken by an iceoryx2 event of the semaphore service type.
    FloorSemaphore,
}

impl Transport {
    pub fn name(self) -> &'static str {
        match self {
            Transport::Uds => "uds",
            Transport::Tcp => "tcp",
            Transport::Floor => "floor",
            Transport::Iceoryx2 => "iceoryx2",
            Transport::FloorDatagram => "floor-datagram",
            Transport::FloorSemaphore => "floor-semaphore",
        }
    }

    /// Whether the peers meet on a step board (no sockets).
    pub fn uses_board(self) -> bool {
        !matches!(self, Transport::Uds | Transport::Tcp)
    }
}

impl std::fmt::Display for Transport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Per-hop latency quantiles of one socket bench run, keyed by the hop names above
/// ([`STEP_EXCHANGE`], [`VEHICLE_TO_CONTACT`], ...); every hop is present.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SocketBenchReport {
    pub hops: BTreeMap<String, Quantiles>,
    /// Counts summed over the peers (`wake-ups`: voluntary context switches during the steps).
    pub counts: BTreeMap<String, u64>,
    /// Latency against percentile per hop (percentile %, µs), for plots.
    #[serde(skip)]
    pub curves: BTreeMap<String, Vec<(f64, f64)>>,
}

/// Runs the null-model step exchange over `transport` with one vehicle, one track and
/// `contacts` contact processes for `steps` steps, and returns the per-hop quantiles.
///
/// `exe` is the `railcosim` binary (normally `std::env::current_exe()`); the peers are started
/// as `exe __socket-peer ...`. Blocks until all peers have finished (or one failed, or the run
/// timed out after 20 s + 5 ms per step); no peer outlives the call. The peers also die with
/// the calling thread (PR_SET_PDEATHSIG), so call it from a thread that lives until it returns.
///
/// ```ignore
/// let exe = std::env::current_exe()?;
/// let uds = run_socket_bench(&exe, Transport::Uds, 2000, 8)?;
/// let p99 = uds.hops[STEP_EXCHANGE].p99_ns;
/// ```
#[cfg(test)]
pub fn run_socket_bench(
    exe: &Path,
    transport: Transport,
    steps: u64,
    contacts: usize,
) -> anyhow::Result<SocketBenchReport> {
    run_peer_bench(exe, transport, steps, contacts, 0, 0, false)
}

/// As [`run_socket_bench`] for any [`Transport`], with every message `payload` bytes long
/// (0: the protocol's own messages; the floor carries none); every peer looks for its data
/// `spin_us` µs with yields before it blocks (`RAILCOSIM_SPIN_US`, as a run's participants);
/// `pin`: every peer pins itself to its role's CPU (`railcosim_shared::participant::affinity`).
pub fn run_peer_bench(
    exe: &Path,
    transport: Transport,
    steps: u64,
    contacts: usize,
    payload: usize,
    spin_us: u64,
    pin: bool,
) -> anyhow::Result<SocketBenchReport> {
    run_bench_payload(
        transport,
        steps,
        contacts,
        payload,
        &std::env::temp_dir(),
        &|_role, args| {
            let mut command = Command::new(exe);
            command.arg(PEER_SUBCOMMAND).args(args);
            command.env(railcosim_shared::role::env::SPIN_US, spin_us.to_string());
            if pin {
                command.env(railcosim_shared::participant::affinity::PIN_ENV, "1");
            }
            command
        },
    )
}

/// Arguments of `railcosim __socket-peer` (internal; started by [`run_socket_bench`]).
#[derive(Debug, Clone, clap::Args)]
pub struct PeerArgs {
    #[arg(long, value_enum)]
    pub transport: Transport,
    /// vehicle, track or contact.N.
    #[arg(long)]
    pub role: Role,
    /// Vehicle and track: the address to listen on (UDS: a socket path; TCP: 127.0.0.1:PORT,
    /// port 0 for any free one). Contact: twice, the vehicle's address, then the track's.
    #[arg(long, required = true)]
    pub addr: Vec<String>,
    /// Number of steps.
    #[arg(long)]
    pub steps: u64,
    /// Number of contact processes.
    #[arg(long)]
    pub contacts: usize,
    /// Bytes of every message (a header, then padding); 0: the protocol's own messages.
    #[arg(long, default_value_t = 0)]
    pub payload: usize,
    /// Bench directory: the peer writes its histograms to DIR/latency/ROLE.hist and, as a
    /// server, the address it listens on to DIR/ROLE.addr.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs one peer of the socket bench; the entry point of `railcosim __socket-peer`.
pub fn peer_main(args: &PeerArgs) -> anyhow::Result<()> {
    crate::supervise::die_with_parent();
    let what = format!("socket peer {} ({})", args.role, args.transport);
    railcosim_shared::participant::affinity::pin_from_env(args.role).with_context(|| what.clone())?;
    check_size(args.steps, args.contacts).with_context(|| what.clone())?;
    if args.payload != 0 && args.payload < size_of::<railcosim_shared::Header>() {
        bail!(
            "--payload {} is shorter than a message header ({} bytes)",
            args.payload,
            size_of::<railcosim_shared::Header>()
        );
    }
    match (args.role, args.transport.uses_board()) {
        (Role::Contact(i), _) if (i as usize) >= args.contacts => {
            Err(anyhow!("the bench has only {} contacts", args.contacts))
        }
        (Role::Vehicle | Role::Track, false) => run_server(args),
        (Role::Contact(i), false) => run_contact(args, i),
        (Role::Vehicle | Role::Track, true) => match args.transport {
            Transport::FloorDatagram => event_floor::run_body::<iceoryx2::prelude::ipc::Service>(args),
            Transport::FloorSemaphore => event_floor::run_body::<event_floor::SemaphoreIpc>(args),
            _ => shm::run_body(args),
        },
        (Role::Contact(i), true) => match args.transport {
            Transport::FloorDatagram => event_floor::run_contact::<iceoryx2::prelude::ipc::Service>(args, i),
            Transport::FloorSemaphore => event_floor::run_contact::<event_floor::SemaphoreIpc>(args, i),
            _ => shm::run_contact(args, i),
        },
    }
    .with_context(|| what)
}

fn check_size(steps: u64, contacts: usize) -> anyhow::Result<()> {
    if steps == 0 {
        bail!("steps must be at least 1");
    }
    if !(1..=MAX_WHEELS).contains(&contacts) {
        bail!("contacts must be in 1..={MAX_WHEELS}, got {contacts}");
    }
    Ok(())
}

#[cfg(test)]
mod tests;
