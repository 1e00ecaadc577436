//! The iceoryx2 ports of a run: services with the run's fixed limits, nodes, and the step
//! subscribers with their header checks.

use std::time::{Duration, Instant};

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::link::*;
use crate::error::SdkError;
use crate::latency::LatencyRecorder;
use crate::protocol::*;
use crate::role::Role;
/// iceoryx2 service variant used by every process (inter-process, `/dev/shm`).
pub type Ipc = ipc::Service;

/// Default budget of polling with yields before blocking, µs (`RAILCOSIM_SPIN_US` sets
/// another; measured in docs/coupling.md, "Yielding instead of sleeping").
pub const DEFAULT_SPIN_US: u64 = 500;

/// The polling budget of this process: `RAILCOSIM_SPIN_US` (µs) or [`DEFAULT_SPIN_US`].
pub fn spin_budget() -> Result<Duration, SdkError> {
    match std::env::var(crate::role::env::SPIN_US) {
        Ok(s) => s
            .trim()
            .parse::<u64>()
            .ok()
            .filter(|&us| us <= 10_000_000)
            .map(Duration::from_micros)
            .ok_or(SdkError::Env {
                var: crate::role::env::SPIN_US,
                problem: format!("`{s}`: expected microseconds in 0..=10000000"),
            }),
        Err(_) => Ok(Duration::from_micros(DEFAULT_SPIN_US)),
    }
}

/// Port limits, identical in every process so that `open_or_create` always matches.
pub mod limits {
    pub const MAX_NODES: usize = 40;
    pub const MAX_PUBLISHERS: usize = 4;
    pub const MAX_SUBSCRIBERS: usize = 16;
    pub const MAX_STATUS_PUBLISHERS: usize = 24;
    pub const BUFFER: usize = 4;
    pub const STATUS_BUFFER: usize = 64;
    pub const MAX_NOTIFIERS: usize = 24;
    pub const MAX_LISTENERS: usize = 4;
}

/// Longest a participant blocks on its wake-up event before it looks at its subscribers
/// again (see `Link::wait_until`).
pub const WAKE_SAFETY_NET: Duration = Duration::from_millis(1);

/// Opens (or creates) a publish-subscribe service with the run's fixed limits.
pub fn pubsub<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<Ipc>,
    name: &str,
) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<Ipc, T, ()>, SdkError> {
    let service_name: ServiceName = name.try_into().map_err(ipc(name))?;
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let r = node
            .service_builder(&service_name)
            .publish_subscribe::<T>()
            .max_publishers(if name.ends_with("/status") {
                limits::MAX_STATUS_PUBLISHERS
            } else {
                limits::MAX_PUBLISHERS
            })
            .max_subscribers(if name.contains("/slices/") {
                2
            } else {
                limits::MAX_SUBSCRIBERS
            })
            .max_nodes(limits::MAX_NODES)
            .subscriber_max_buffer_size(if name.ends_with("/status") {
                limits::STATUS_BUFFER
            } else {
                limits::BUFFER
            })
            .history_size(0)
            .enable_safe_overflow(true)
            .open_or_create();
        match r {
            Ok(f) => return Ok(f),
            // Another process may be creating the same service right now: retry briefly.
            Err(e) if Instant::now() < deadline => {
                let _ = e;
                std::thread::sleep(Duration::from_millis(2));
            }
            Err(e) => {
                return Err(SdkError::Ipc {
                    context: format!("service {name}"),
                    source: Box::new(e),
                });
            }
        }
    }
}

/// Opens (or creates) an event service with the run's fixed limits.
pub fn event(
    node: &Node<Ipc>,
    name: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Ipc>, SdkError> {
    let service_name: ServiceName = name.try_into().map_err(ipc(name))?;
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let r = node
            .service_builder(&service_name)
            .event()
            .max_notifiers(limits::MAX_NOTIFIERS)
            .max_listeners(limits::MAX_LISTENERS)
            .max_nodes(limits::MAX_NODES)
            .open_or_create();
        match r {
            Ok(f) => return Ok(f),
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(2)),
            Err(e) => {
                return Err(SdkError::Ipc {
                    context: format!("event service {name}"),
                    source: Box::new(e),
                });
            }
        }
    }
}

/// Creates the node of a participant (signals are left to their default actions, so the
/// launcher's SIGTERM ends a participant at once).
pub fn create_node(name: &str) -> Result<Node<Ipc>, SdkError> {
    // iceoryx2 warns that no config file exists; its defaults are what we want.
    set_log_level_from_env_or(LogLevel::Error);
    let node_name: NodeName = name.try_into().map_err(ipc(name))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(ipc("node"))
}

/// Keeps an iceoryx2 error as the source of an [`SdkError::Ipc`] saying what was being done.
pub(crate) fn ipc<E: std::error::Error + Send + Sync + 'static>(context: &str) -> impl FnOnce(E) -> SdkError + '_ {
    move |e| SdkError::Ipc {
        context: context.to_string(),
        source: Box::new(e),
    }
}

/// A received step message, read in place in shared memory (zero copy): a contact reads its
/// own wheel and rail of the 8 there, not the whole message.
pub(crate) type StepSample<T> = iceoryx2::sample::Sample<Ipc, T, ()>;

/// A subscriber that expects exactly one message per step.
pub(crate) struct StepSub<T: std::fmt::Debug + ZeroCopySend + 'static> {
    pub(crate) sub: Subscriber<Ipc, T, ()>,
    pub(crate) hop: usize,
    pub(crate) what: String,
    /// A message of the run that arrived while a settle exchange was awaited (the launcher's
    /// Start is then already in the control queue): kept (borrowed) for the run's first step.
    pub(crate) held: std::cell::Cell<Option<StepSample<T>>>,
}

impl<T: std::fmt::Debug + ZeroCopySend + Copy + 'static> StepSub<T> {
    pub(crate) fn new(sub: Subscriber<Ipc, T, ()>, hop: usize, what: impl Into<String>) -> Self {
        Self {
            sub,
            hop,
            what: what.into(),
            held: std::cell::Cell::new(None),
        }
    }

    /// Whether a message of the run arrived during the settle phase (the run has begun).
    pub(crate) fn run_has_begun(&self) -> bool {
        let held = self.held.take();
        let begun = held.is_some();
        self.held.set(held);
        begun
    }
}

/// Receives the message of `step` from a step subscriber, if there; records its latency
/// (not for the exchanges of the settle phase). The message stays in shared memory (the
/// sample borrows it until dropped; the caller reads what it needs in place). A message left
/// over from the settle phase (its step is a settle step, see [`is_settle_step`]) is dropped
/// when a step of the run is awaited: the track answers once more after the vehicle's last
/// settle exchange. A message of the run that arrives while a settle exchange is awaited is
/// held for the run ([`StepSub::run_has_begun`]).
pub(crate) fn take<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
    s: &StepSub<T>,
    header: impl Fn(&T) -> &Header,
    run_id: u64,
    step: u64,
    latency: &mut LatencyRecorder,
) -> Result<Option<StepSample<T>>, SdkError> {
    loop {
        let msg = match s.held.take() {
            Some(m) => m,
            None => match s.sub.receive().map_err(ipc("receive"))? {
                None => return Ok(None),
                Some(sample) => sample,
            },
        };
        {
            {
                let h = header(&msg);
                if h.protocol_version == PROTOCOL_VERSION && is_settle_step(h.step) != is_settle_step(step) {
                    if is_settle_step(step) {
                        s.held.set(Some(msg));
                        return Ok(None);
                    }
                    continue;
                }
                h.check(run_id, step, &s.what)?;
                if !is_settle_step(step) {
                    latency.record(s.hop, monotonic_ns().saturating_sub(h.send_time_ns));
                }
                return Ok(Some(msg));
            }
        }
    }
}

/// The header of this role's step message `step` (the send time is set when it is sent).
pub(crate) fn header(role: Role, run_id: u64, step: u64) -> Header {
    Header::new(role.code(), run_id, step)
}

/// Subscribers to every contact's results, with their latency hop, and notifiers to the
/// contacts' wake events.
pub(crate) fn contact_subscribers(
    link: &mut Link,
    n_contacts: usize,
    hop: &str,
) -> Result<Vec<StepSub<ContactResult>>, SdkError> {
    let names = link.names();
    let mut subs = Vec::new();
    for i in 0..n_contacts as u8 {
        let hop = link.latency.hop(hop);
        let sub = pubsub::<ContactResult>(link.node(), &names.contact(i))?
            .subscriber_builder()
            .create()
            .map_err(ipc("contact subscriber"))?;
        subs.push(StepSub::new(sub, hop, format!("contact.{i} result")));
        link.add_bell(Role::Contact(i))?;
    }
    Ok(subs)
}

/// Waits until every contact's result of step `n` has arrived.
pub(crate) fn receive_results(
    link: &mut Link,
    subs: &[StepSub<ContactResult>],
    results: &mut [ContactResult],
    got: &mut [bool],
    n: u64,
) -> Result<(), SdkError> {
    collect_results(link, subs, results, got, n, false).map(|_| ())
}

/// As [`receive_results`] for a settle exchange, but also returns (true) when the launcher's
/// Start ends the settle phase.
pub(crate) fn receive_results_or_start(
    link: &mut Link,
    subs: &[StepSub<ContactResult>],
    results: &mut [ContactResult],
    got: &mut [bool],
    n: u64,
) -> Result<bool, SdkError> {
    collect_results(link, subs, results, got, n, true)
}

fn collect_results(
    link: &mut Link,
    subs: &[StepSub<ContactResult>],
    results: &mut [ContactResult],
    got: &mut [bool],
    n: u64,
    until_start: bool,
) -> Result<bool, SdkError> {
    let run_id = link.ctx.run_id;
    got.iter_mut().for_each(|g| *g = false);
    // The results first: the contacts publish the last settle exchange's results before the
    // vehicle can report Settled and the launcher send Start, so they are there when Start is;
    // a track that looked at Start first would miss them (and tare to the exchange before).
    link.wait_until(|l| {
        let mut all = true;
        for (i, s) in subs.iter().enumerate() {
            if !got[i] {
                if let Some(m) = take(s, |m: &ContactResult| &m.header, run_id, n, &mut l.latency)? {
                    results[i] = *m;
                    got[i] = true;
                } else {
                    all = false;
                }
            }
        }
        Ok(all || (until_start && l.start_pending()))
    })?;
    Ok(until_start && !got.iter().all(|g| *g) && link.start_pending())
}
