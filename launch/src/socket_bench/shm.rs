//! The shared-memory peers of `bench coupling`: the wake pattern of a run on the step board
//! (`railcosim_shared::participant::board`), with no message at all (`floor`) or with iceoryx2
//! byte-slice messages of `--payload` bytes on every hop (`iceoryx2`, for the payload sweep).
//!
//! Per step n, as in a run with `run.transport = "iceoryx2"`:
//! 1. vehicle and track (iceoryx2: each publishes its message of step n) mark step n on the
//!    board; the one that completes the pair rings the contacts' futex word;
//! 2. contact i wakes once both marks show n (iceoryx2: takes both messages, checks their
//!    headers), (publishes its result,) adds one to the result count; the one that completes
//!    the count of N rings vehicle's and track's word;
//! 3. vehicle and track wake once the count is N (n + 1) (iceoryx2: take all N results).
//!
//! The floor is this with nothing else: the scheduling cost of waking N + 2 processes twice per
//! step. A message starts with the step index and the send time (two little-endian u64); the
//! rest is neither written nor read: the zero-copy case, where the producer writes its data in
//! place and a receiver reads what it needs. Senders loan a slice of `MaybeUninit<u8>` (every
//! state of such a byte is valid, so nothing is read uninitialised).
//!
//! `--addr` is the board's name (the bench launcher creates it); vehicle and track echo it as
//! their address once their ports exist. Every peer says it is ready on the board; vehicle and
//! track start the steps when all N + 2 are. Histograms: `step exchange` (vehicle), the
//! per-hop receive latencies (iceoryx2 only) and the wake-up count.

use std::mem::MaybeUninit;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use railcosim_shared::latency::{LatencyRecorder, NET_RESCUES};
use railcosim_shared::participant::board::{Board, Usage, Waited, Word};
use railcosim_shared::participant::{Ipc, WAKE_SAFETY_NET, create_node};
use railcosim_shared::{Role, monotonic_ns};

use super::*;

type Bytes = [MaybeUninit<u8>];
type Pub = iceoryx2::port::publisher::Publisher<Ipc, Bytes, ()>;
type Sub = iceoryx2::port::subscriber::Subscriber<Ipc, Bytes, ()>;

/// The iceoryx2 ports of one peer (none for the floor).
struct Ports {
    _node: Node<Ipc>,
    publisher: Pub,
    subs: Vec<Sub>,
}

fn service(board: &str, what: &str) -> anyhow::Result<ServiceName> {
    let name = format!("railcosim/bench{}/{what}", board.trim_start_matches('/'));
    name.as_str()
        .try_into()
        .map_err(|e| anyhow!("service name {name}: {e:?}"))
}

fn open_ports(args: &PeerArgs, role: Role, board: &str) -> anyhow::Result<Option<Ports>> {
    if args.transport != Transport::Iceoryx2 {
        return Ok(None);
    }
    let node = create_node(&format!("railcosim-bench-{role}-{}", std::process::id()))?;
    let bytes = args.payload.max(16);
    let open = |what: &str| -> anyhow::Result<_> {
        let name = service(board, what)?;
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            let r = node
                .service_builder(&name)
                .publish_subscribe::<Bytes>()
                .max_publishers(2)
                .max_subscribers(MAX_WHEELS + 2)
                .max_nodes(MAX_WHEELS + 4)
                .subscriber_max_buffer_size(2)
                .history_size(0)
                .enable_safe_overflow(true)
                .open_or_create();
            match r {
                Ok(f) => return Ok(f),
                Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(2)),
                Err(e) => return Err(anyhow!("service {what}: {e:?}")),
            }
        }
    };
    let own = match role {
        Role::Vehicle => "wheel".to_string(),
        Role::Track => "rail".to_string(),
        Role::Contact(i) => format!("result{i}"),
    };
    let publisher = open(&own)?
        .publisher_builder()
        .initial_max_slice_len(bytes)
        .create()
        .map_err(|e| anyhow!("publisher {own}: {e:?}"))?;
    let sources: Vec<String> = match role {
        Role::Contact(_) => vec!["wheel".into(), "rail".into()],
        _ => (0..args.contacts).map(|i| format!("result{i}")).collect(),
    };
    let mut subs = Vec::new();
    for s in &sources {
        subs.push(
            open(s)?
                .subscriber_builder()
                .create()
                .map_err(|e| anyhow!("subscriber {s}: {e:?}"))?,
        );
    }
    Ok(Some(Ports {
        _node: node,
        publisher,
        subs,
    }))
}

impl Ports {
    fn connect(&self) -> anyhow::Result<()> {
        self.publisher
            .update_connections()
            .map_err(|e| anyhow!("update_connections: {e:?}"))?;
        for s in &self.subs {
            s.update_connections()
                .map_err(|e| anyhow!("update_connections: {e:?}"))?;
        }
        Ok(())
    }

    /// Sends a message of `len` bytes for `step`, only its first 16 bytes written.
    fn send(&self, len: usize, step: u64) -> anyhow::Result<()> {
        let sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| anyhow!("loan: {e:?}"))?;
        // SAFETY: every bit pattern (initialised or not) is a valid MaybeUninit<u8>.
        let mut sample = unsafe { sample.assume_init() };
        let p = sample.payload_mut();
        let t = monotonic_ns();
        for (k, b) in step.to_le_bytes().into_iter().chain(t.to_le_bytes()).enumerate() {
            p[k] = MaybeUninit::new(b);
        }
        sample.send().map_err(|e| anyhow!("send: {e:?}"))?;
        Ok(())
    }

    /// Takes the message of `step` from subscriber `i` if there: its latency, ns.
    fn take(&self, i: usize, step: u64) -> anyhow::Result<Option<u64>> {
        let Some(sample) = self.subs[i].receive().map_err(|e| anyhow!("receive: {e:?}"))? else {
            return Ok(None);
        };
        let p = sample.payload();
        let word = |k: usize| {
            let mut b = [0u8; 8];
            for (j, x) in b.iter_mut().enumerate() {
                // SAFETY: the sender wrote the first 16 bytes (`send`).
                *x = unsafe { p[8 * k + j].assume_init() };
            }
            u64::from_le_bytes(b)
        };
        let (got, sent) = (word(0), word(1));
        if got != step {
            bail!("message of step {got} on subscriber {i}, expected step {step}");
        }
        Ok(Some(monotonic_ns().saturating_sub(sent)))
    }
}

/// Looks for `done()` for the `spin` budget with yields, then sleeps on `word` until it, the
/// safety net bounding every sleep (as the SDK's participants wait); counts the waits the net
/// ended that then found their data (`latency::NET_RESCUES`).
fn wait(
    board: &Board,
    word: Word,
    spin: Duration,
    rescues: &mut u64,
    mut done: impl FnMut() -> anyhow::Result<bool>,
) -> anyhow::Result<()> {
    let deadline = Instant::now() + IO_TIMEOUT;
    let t0 = Instant::now();
    let mut net_ended = false;
    loop {
        let seen = board.seen(word);
        if done()? {
            *rescues += u64::from(net_ended);
            return Ok(());
        }
        if t0.elapsed() < spin {
            std::thread::yield_now();
            continue;
        }
        net_ended = board.wait(word, seen, WAKE_SAFETY_NET) == Waited::TimedOut;
        if net_ended && Instant::now() > deadline {
            bail!("nothing arrived within {} s", IO_TIMEOUT.as_secs());
        }
    }
}

/// Waits until every peer has said it is ready.
pub(super) fn meet(board: &Board, contacts: usize) -> anyhow::Result<()> {
    let deadline = Instant::now() + IO_TIMEOUT;
    while (board.arrived() as usize) < contacts + 2 {
        if Instant::now() > deadline {
            bail!("only {} of {} peers ready", board.arrived(), contacts + 2);
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    Ok(())
}

/// Vehicle or track.
pub(super) fn run_body(args: &PeerArgs) -> anyhow::Result<()> {
    let role = args.role;
    let k = args.contacts;
    let [name] = args.addr.as_slice() else {
        bail!("{role} takes one --addr (the board), got {}", args.addr.len());
    };
    let board = Board::open(name, k)?;
    let ports = open_ports(args, role, name)?;
    publish_addr(&args.out, role, name)?;
    board.arrive();
    meet(&board, k)?;
    if let Some(p) = &ports {
        p.connect()?;
    }
    let slot = usize::from(role == Role::Track);
    let mut rec = LatencyRecorder::new(&role.to_string());
    let from_contact = rec.hop(if slot == 0 {
        CONTACT_TO_VEHICLE
    } else {
        CONTACT_TO_TRACK
    });
    let step_hop = (slot == 0).then(|| rec.hop(STEP_EXCHANGE));
    let mut got = vec![false; k];
    let mut rescues = 0;
    let spin = railcosim_shared::participant::spin_budget()?;
    let usage = Usage::start();
    for n in 0..args.steps {
        let t_sent = monotonic_ns();
        if let Some(p) = &ports {
            p.send(args.payload.max(16), n)
                .with_context(|| format!("sending step {n}"))?;
        }
        if board.states_published(slot, n) {
            board.ring(Word::States);
        }
        let target = (n + 1) * k as u64;
        got.fill(false);
        wait(&board, Word::Results, spin, &mut rescues, || {
            if let Some(p) = &ports {
                for (i, g) in got.iter_mut().enumerate() {
                    if !*g && let Some(ns) = p.take(i, n)? {
                        rec.record(from_contact, ns);
                        *g = true;
                    }
                }
                Ok(got.iter().all(|&g| g))
            } else {
                Ok(board.results_count() >= target)
            }
        })
        .with_context(|| format!("waiting for the results of step {n}"))?;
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
pub(super) fn run_contact(args: &PeerArgs, i: u8) -> anyhow::Result<()> {
    let role = Role::Contact(i);
    let k = args.contacts;
    let [name, _] = args.addr.as_slice() else {
        bail!("{role} takes two --addr (the board, twice), got {}", args.addr.len());
    };
    let board = Board::open(name, k)?;
    let ports = open_ports(args, role, name)?;
    board.arrive();
    meet(&board, k)?;
    if let Some(p) = &ports {
        p.connect()?;
    }
    let mut rec = LatencyRecorder::new(&role.to_string());
    let hops = [rec.hop(VEHICLE_TO_CONTACT), rec.hop(TRACK_TO_CONTACT)];
    let mut rescues = 0;
    let spin = railcosim_shared::participant::spin_budget()?;
    let usage = Usage::start();
    for n in 0..args.steps {
        let mut got = [false; 2];
        wait(&board, Word::States, spin, &mut rescues, || {
            if let Some(p) = &ports {
                for (j, g) in got.iter_mut().enumerate() {
                    if !*g && let Some(ns) = p.take(j, n)? {
                        rec.record(hops[j], ns);
                        *g = true;
                    }
                }
                Ok(got == [true, true])
            } else {
                Ok(board.states_step(0) == n + 1 && board.states_step(1) == n + 1)
            }
        })
        .with_context(|| format!("waiting for the states of step {n}"))?;
        if let Some(p) = &ports {
            p.send(args.payload.max(16), n)
                .with_context(|| format!("sending the result of step {n}"))?;
        }
        if board.result_published(i as usize, n) {
            board.ring(Word::Results);
        }
    }
    usage.record(&mut rec);
    rec.count(NET_RESCUES, rescues);
    rec.write(&args.out)?;
    Ok(())
}
