//! The wake pattern of a run with iceoryx2 events instead of futex words, no message at all:
//! how much of the step the wake-up mechanism itself costs (docs/coupling.md, "The wake-up").
//!
//! - `floor-datagram`: iceoryx2 0.10's default IPC event (`ipc::Service`, whose event is
//!   `iceoryx2-cal`'s `UnixDatagramShmCountingBitSet`: a notifier sends a datagram on the
//!   listener's Unix socket);
//! - `floor-semaphore`: the same event over [`SemaphoreIpc`], a service type of our own that
//!   is `ipc::Service` in every concept but the event, `SemaphoreShmCountingBitSet` (a
//!   process-shared POSIX semaphore in the event's shared memory, a futex underneath).
//!
//! Completion is decided on the step board as in the `floor` (`shm` module); the completer
//! notifies every receiver's listener (`wake/<role>`), a receiver sleeps in its listener's
//! `timed_wait` (the safety net bounding it) and looks at the board when it wakes. The
//! semaphore service type cannot talk to the Python package (whose `ServiceType.Ipc` has the
//! datagram event), which is one reason a run does not use it (docs/coupling.md).

use std::fmt::Debug;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;
use railcosim_shared::latency::{LatencyRecorder, NET_RESCUES};
use railcosim_shared::participant::WAKE_SAFETY_NET;
use railcosim_shared::participant::board::{Board, Usage};
use railcosim_shared::{Role, monotonic_ns};

use super::shm::meet;
use super::*;

/// `ipc::Service` with the semaphore event (module docs).
#[derive(Debug, Clone)]
pub struct SemaphoreIpc {}

impl iceoryx2::service::Service for SemaphoreIpc {
    type StaticStorage = static_storage::recommended::Ipc;
    type ConfigSerializer = serialize::recommended::Recommended;
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::PersistentIpc<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> = dynamic_storage::recommended::Ipc<T>;
    type ServiceNameHasher = hash::recommended::Recommended;
    type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
    type Connection = zero_copy_connection::recommended::Ipc;
    type Event = event::SemaphoreShmCountingBitSet;
    type Monitoring = monitoring::recommended::Ipc;
    type Reactor = reactor::recommended::Ipc;
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> = arc_sync_policy::single_threaded::SingleThreaded<T>;
    type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<KeyType>;
    type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
    type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
}

impl iceoryx2::service::internal::ServiceInternal<SemaphoreIpc> for SemaphoreIpc {}

/// A peer's listener and the notifiers of the roles it rings.
struct Bells<S: iceoryx2::service::Service> {
    _node: Node<S>,
    listener: Listener<S>,
    notifiers: Vec<Notifier<S>>,
}

fn event_name(board: &str, role: Role) -> anyhow::Result<ServiceName> {
    let name = format!("railcosim/bench{}/wake/{role}", board.trim_start_matches('/'));
    name.as_str()
        .try_into()
        .map_err(|e| anyhow!("service name {name}: {e:?}"))
}

fn open_bells<S: iceoryx2::service::Service>(board: &str, me: Role, ring: &[Role]) -> anyhow::Result<Bells<S>> {
    set_log_level_from_env_or(LogLevel::Error);
    let node_name: NodeName = format!("railcosim-bench-{me}-{}", std::process::id())
        .as_str()
        .try_into()
        .map_err(|e| anyhow!("node name: {e:?}"))?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| anyhow!("node: {e:?}"))?;
    let open = |role: Role| -> anyhow::Result<_> {
        let name = event_name(board, role)?;
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            match node
                .service_builder(&name)
                .event()
                .max_notifiers(MAX_WHEELS + 4)
                .max_listeners(2)
                .max_nodes(MAX_WHEELS + 4)
                .open_or_create()
            {
                Ok(f) => return Ok(f),
                Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(2)),
                Err(e) => return Err(anyhow!("event service wake/{role}: {e:?}")),
            }
        }
    };
    let listener = open(me)?
        .listener_builder()
        .create()
        .map_err(|e| anyhow!("listener: {e:?}"))?;
    let mut notifiers = Vec::new();
    for &r in ring {
        notifiers.push(
            open(r)?
                .notifier_builder()
                .create()
                .map_err(|e| anyhow!("notifier {r}: {e:?}"))?,
        );
    }
    Ok(Bells {
        _node: node,
        listener,
        notifiers,
    })
}

impl<S: iceoryx2::service::Service> Bells<S> {
    fn ring(&self) -> anyhow::Result<()> {
        for n in &self.notifiers {
            n.notify().map_err(|e| anyhow!("notify: {e:?}"))?;
        }
        Ok(())
    }

    /// Sleeps until `done()`; counts the waits the net ended that then found it done.
    fn wait(&self, rescues: &mut u64, mut done: impl FnMut() -> bool) -> anyhow::Result<()> {
        let deadline = Instant::now() + IO_TIMEOUT;
        let mut net_ended = false;
        while !done() {
            if Instant::now() > deadline {
                bail!("nothing arrived within {} s", IO_TIMEOUT.as_secs());
            }
            let mut rung = false;
            self.listener
                .timed_wait(|_| rung = true, WAKE_SAFETY_NET)
                .map_err(|e| anyhow!("wait: {e:?}"))?;
            net_ended = !rung;
        }
        *rescues += u64::from(net_ended);
        Ok(())
    }
}

/// Vehicle or track.
pub(super) fn run_body<S: iceoryx2::service::Service>(args: &PeerArgs) -> anyhow::Result<()> {
    let role = args.role;
    let k = args.contacts;
    let [name] = args.addr.as_slice() else {
        bail!("{role} takes one --addr (the board), got {}", args.addr.len());
    };
    let board = Board::open(name, k)?;
    let contacts: Vec<Role> = (0..k as u8).map(Role::Contact).collect();
    let bells = open_bells::<S>(name, role, &contacts)?;
    publish_addr(&args.out, role, name)?;
    board.arrive();
    meet(&board, k)?;
    let slot = usize::from(role == Role::Track);
    let mut rec = LatencyRecorder::new(&role.to_string());
    let step_hop = (slot == 0).then(|| rec.hop(STEP_EXCHANGE));
    for h in [
        VEHICLE_TO_CONTACT,
        TRACK_TO_CONTACT,
        CONTACT_TO_VEHICLE,
        CONTACT_TO_TRACK,
    ] {
        rec.hop(h);
    }
    let mut rescues = 0;
    let usage = Usage::start();
    for n in 0..args.steps {
        let t_sent = monotonic_ns();
        if board.states_published(slot, n) {
            bells.ring()?;
        }
        let target = (n + 1) * k as u64;
        bells.wait(&mut rescues, || board.results_count() >= target)?;
        if let Some(h) = step_hop {
            rec.record(h, monotonic_ns().saturating_sub(t_sent));
        }
    }
    usage.record(&mut rec);
    rec.count(NET_RESCUES, rescues);
    rec.write(&args.out)?;
    Ok(())
}

/// Contact i.
pub(super) fn run_contact<S: iceoryx2::service::Service>(args: &PeerArgs, i: u8) -> anyhow::Result<()> {
    let role = Role::Contact(i);
    let k = args.contacts;
    let [name, _] = args.addr.as_slice() else {
        bail!("{role} takes two --addr (the board, twice), got {}", args.addr.len());
    };
    let board = Board::open(name, k)?;
    let bells = open_bells::<S>(name, role, &[Role::Vehicle, Role::Track])?;
    board.arrive();
    meet(&board, k)?;
    let mut rec = LatencyRecorder::new(&role.to_string());
    let mut rescues = 0;
    let usage = Usage::start();
    for n in 0..args.steps {
        bells.wait(&mut rescues, || {
            board.states_step(0) == n + 1 && board.states_step(1) == n + 1
        })?;
        if board.result_published(i as usize, n) {
            bells.ring()?;
        }
    }
    usage.record(&mut rec);
    rec.count(NET_RESCUES, rescues);
    rec.write(&args.out)?;
    Ok(())
}
