//! One participant's link to the launcher: its context from the environment, its lifecycle
//! ports, the handshake (Hello, Ready, Settle, Start, Stop), waiting, and the end of a role.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;

use super::board::{Board, Usage, Waited, Word};
use super::ports::*;
use super::traits::ModelError;
use super::wake::{Published, Transport};
use crate::error::{Mismatch, SdkError};
use crate::latency::LatencyRecorder;
use crate::protocol::*;
use crate::role::{Role, RunNames, env};
/// What the launcher tells a participant through the environment.
#[derive(Debug, Clone)]
pub struct Context {
    pub run_id: u64,
    pub role: Role,
    pub scenario_path: PathBuf,
    pub run_dir: PathBuf,
    pub contacts: usize,
    pub spin: Duration,
    /// How participants wake each other (`run.transport`).
    pub transport: Transport,
    /// The step board's shared-memory name, for the transports that use one.
    pub board: Option<String>,
}

impl Context {
    /// The run's scenario document (the file the launcher wrote into the run folder).
    pub fn scenario(&self) -> Result<crate::ScenarioDoc, SdkError> {
        let text = std::fs::read_to_string(&self.scenario_path).map_err(|source| SdkError::ReadScenario {
            path: self.scenario_path.clone(),
            source,
        })?;
        Ok(crate::ScenarioDoc::parse(
            &text,
            &self.scenario_path.display().to_string(),
        )?)
    }

    pub fn from_env() -> Result<Self, SdkError> {
        fn var(name: &'static str) -> Result<String, SdkError> {
            std::env::var(name).map_err(|_| SdkError::Env {
                var: name,
                problem: "not set (participants are started by the launcher `railcosim run`)".into(),
            })
        }
        let run_id = u64::from_str_radix(&var(env::RUN_ID)?, 16).map_err(|e| SdkError::Env {
            var: env::RUN_ID,
            problem: format!("expected 16 hex digits: {e}"),
        })?;
        let role = var(env::ROLE)?.parse::<Role>().map_err(|e| SdkError::Env {
            var: env::ROLE,
            problem: e.to_string(),
        })?;
        let contacts = var(env::CONTACTS)?
            .parse::<usize>()
            .ok()
            .filter(|&n| (1..=MAX_WHEELS).contains(&n))
            .ok_or(SdkError::Env {
                var: env::CONTACTS,
                problem: format!("expected 1..={MAX_WHEELS}"),
            })?;
        let transport = match std::env::var(env::TRANSPORT) {
            Ok(s) => s.parse::<Transport>().map_err(|e| SdkError::Env {
                var: env::TRANSPORT,
                problem: e.to_string(),
            })?,
            Err(_) => Transport::Events,
        };
        let board = std::env::var(env::BOARD).ok();
        if transport.uses_board() && board.is_none() {
            return Err(SdkError::Env {
                var: env::BOARD,
                problem: format!("not set, but transport {transport} needs the run's step board"),
            });
        }
        Ok(Self {
            run_id,
            role,
            scenario_path: var(env::SCENARIO)?.into(),
            run_dir: var(env::RUN_DIR)?.into(),
            contacts,
            spin: spin_budget()?,
            transport,
            board,
        })
    }
}

/// The ports every participant has plus the checks of incoming headers.
pub struct Link {
    pub ctx: Context,
    pub(crate) names: RunNames,
    pub(crate) node: Node<Ipc>,
    pub(crate) status: Publisher<Ipc, Status, ()>,
    pub(crate) control: Subscriber<Ipc, Control, ()>,
    pub(crate) launcher_bell: Notifier<Ipc>,
    pub(crate) listener: Listener<Ipc>,
    pub(crate) bells: Vec<Notifier<Ipc>>,
    /// The run's step board (transports that use one).
    pub(crate) board: Option<Board>,
    /// The board word this role sleeps on.
    pub(crate) word: Word,
    /// Wake-ups and CPU time when the steps began, and waits the safety net ended that
    /// then found their data (`latency::NET_RESCUES`).
    pub(crate) usage_at_start: Usage,
    pub(crate) net_rescues: u64,
    pub latency: LatencyRecorder,
    /// Steps to run, from the launcher's Start.
    pub steps: u64,
    /// A Start or Settle received while waiting for something else (a settle exchange).
    pub(crate) pending: Option<Control>,
    /// The board's control count at the last read of the control subscriber (None: never
    /// read; always None without a board).
    pub(crate) control_seen: Option<u32>,
}

/// The launcher's first command after Ready.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Phase {
    /// The settle phase, with at most this many exchanges.
    Settle(u64),
    /// The run, with this many steps.
    Start(u64),
}

impl Link {
    /// Creates the node, the lifecycle ports and the wake-up event of this role, and says
    /// Hello to the launcher.
    pub fn open(ctx: Context) -> Result<Self, SdkError> {
        super::affinity::pin_from_env(ctx.role)?;
        let names = RunNames::new(ctx.run_id);
        let node = create_node(&format!("railcosim-{}-{:016x}", ctx.role, ctx.run_id))?;
        let status = pubsub::<Status>(&node, &names.status())?
            .publisher_builder()
            .create()
            .map_err(ipc("status publisher"))?;
        let control = pubsub::<Control>(&node, &names.control())?
            .subscriber_builder()
            .create()
            .map_err(ipc("control subscriber"))?;
        let launcher_bell = event(&node, &names.wake_launcher())?
            .notifier_builder()
            .create()
            .map_err(ipc("launcher notifier"))?;
        let listener = event(&node, &names.wake(ctx.role))?
            .listener_builder()
            .create()
            .map_err(ipc("wake listener"))?;
        let role = ctx.role;
        let board = match (&ctx.board, ctx.transport.uses_board()) {
            (Some(name), true) => Some(Board::open(name, ctx.contacts)?),
            (None, true) => {
                return Err(SdkError::Env {
                    var: env::BOARD,
                    problem: format!("not set, but transport {} needs the run's step board", ctx.transport),
                });
            }
            _ => None,
        };
        let word = match role {
            Role::Contact(_) => Word::States,
            _ => Word::Results,
        };
        let link = Self {
            ctx,
            names,
            node,
            status,
            control,
            launcher_bell,
            listener,
            bells: Vec::new(),
            board,
            word,
            usage_at_start: Usage::start(),
            control_seen: None,
            net_rescues: 0,
            latency: LatencyRecorder::new(&role.to_string()),
            steps: 0,
            pending: None,
        };
        link.send_status(StatusKind::Hello, 0, "")?;
        Ok(link)
    }

    pub fn names(&self) -> RunNames {
        self.names
    }

    pub fn node(&self) -> &Node<Ipc> {
        &self.node
    }

    /// Sends a lifecycle status to the launcher.
    pub fn send_status(&self, kind: StatusKind, step: u64, message: &str) -> Result<(), SdkError> {
        let msg = Status::new(kind, self.ctx.run_id, self.ctx.role.code(), step, message);
        self.status.send_copy(msg).map_err(ipc("status send"))?;
        self.ring_launcher()
    }

    /// Wakes the launcher (it sleeps between its rounds of watching).
    pub(crate) fn ring_launcher(&self) -> Result<(), SdkError> {
        self.launcher_bell.notify().map_err(ipc("launcher notify"))?;
        Ok(())
    }

    /// Adds a notifier for the wake-up event of `role` (transports that ring events).
    pub(crate) fn add_bell(&mut self, role: Role) -> Result<(), SdkError> {
        if !self.ctx.transport.uses_events() {
            return Ok(());
        }
        let n = event(&self.node, &self.names.wake(role))?
            .notifier_builder()
            .create()
            .map_err(ipc("notifier"))?;
        self.bells.push(n);
        Ok(())
    }

    /// After a publication: rings the receivers if this one completed their set (every time
    /// with `iceoryx2-events`), on the run's wake mechanism (`participant::wake`).
    pub(crate) fn announce(&self, p: Published) -> Result<(), SdkError> {
        let ring = match (&self.board, p) {
            (Some(b), Published::States { slot, step }) => b.states_published(slot, step),
            (Some(b), Published::Result { contact, step }) => b.result_published(contact, step),
            (None, _) => true,
        };
        if !ring {
            return Ok(());
        }
        match &self.board {
            Some(b) if !self.ctx.transport.uses_events() => b.ring(match p {
                Published::States { .. } => Word::States,
                Published::Result { .. } => Word::Results,
            }),
            _ => {
                for bell in &self.bells {
                    bell.notify().map_err(ipc("notify"))?;
                }
            }
        }
        Ok(())
    }

    /// What this role's futex word holds now (read before looking at the subscribers).
    fn seen(&self) -> u32 {
        match &self.board {
            Some(b) if !self.ctx.transport.uses_events() => b.seen(self.word),
            _ => 0,
        }
    }

    /// Sleeps until rung or `timeout` (the board's futex word, or the iceoryx2 event).
    /// Returns whether the timeout ended the sleep.
    fn block(&mut self, seen: u32, timeout: Duration) -> Result<bool, SdkError> {
        match &self.board {
            Some(b) if !self.ctx.transport.uses_events() => Ok(b.wait(self.word, seen, timeout) == Waited::TimedOut),
            _ => {
                let mut rung = false;
                self.listener
                    .timed_wait(|_| rung = true, timeout)
                    .map_err(ipc("wait"))?;
                Ok(!rung)
            }
        }
    }

    /// Starts counting this role's wake-ups (voluntary context switches) and safety-net
    /// rescues, at the first step.
    pub(crate) fn begin_counting(&mut self) {
        self.net_rescues = 0;
        self.usage_at_start = Usage::start();
    }

    /// Records the counts since [`Link::begin_counting`] with the latency histograms
    /// (wake-ups, CPU time, rescues).
    pub(crate) fn end_counting(&mut self) {
        self.usage_at_start.record(&mut self.latency);
        self.latency.count(crate::latency::NET_RESCUES, self.net_rescues);
    }

    /// Reports Ready and waits for the launcher's first command: Settle (the settle phase,
    /// see [`crate::settle`]) or Start.
    pub(crate) fn await_command(&mut self, ports: &[&dyn UpdateConnections]) -> Result<Phase, SdkError> {
        self.send_status(StatusKind::Ready, 0, "")?;
        self.next_command(ports)
    }

    /// Waits (bounded) for the launcher's next Settle or Start; on Start the step count is
    /// taken and every port's connections are updated.
    pub(crate) fn next_command(&mut self, ports: &[&dyn UpdateConnections]) -> Result<Phase, SdkError> {
        let deadline = Instant::now() + Duration::from_secs(600);
        loop {
            let seen = self.seen();
            if self.stop_requested()? {
                return Err(SdkError::Stopped);
            }
            if let Some(c) = self.pending.take() {
                for p in ports {
                    p.update_connections().map_err(ipc("update_connections"))?;
                }
                if c.command == Command::Start as u32 {
                    self.steps = c.steps;
                    return Ok(Phase::Start(c.steps));
                }
                return Ok(Phase::Settle(c.steps));
            }
            if Instant::now() > deadline {
                return Err(SdkError::Timeout(
                    Duration::from_secs(600),
                    "the launcher's start".into(),
                ));
            }
            self.block(seen, Duration::from_millis(50))?;
        }
    }

    /// Reads the control queue now (a Stop ends the wait with [`SdkError::Stopped`]).
    pub(crate) fn poll_control(&mut self) -> Result<(), SdkError> {
        if self.stop_requested()? {
            return Err(SdkError::Stopped);
        }
        Ok(())
    }

    /// Whether the launcher's Start has arrived (ends the settle phase of track and contacts).
    pub(crate) fn start_pending(&self) -> bool {
        self.pending.is_some_and(|c| c.command == Command::Start as u32)
    }

    /// Reads the launcher's control messages: true for a Stop; a Start or Settle is kept for
    /// [`Link::next_command`]; a control message of another version is refused (reported).
    pub(crate) fn stop_requested(&mut self) -> Result<bool, SdkError> {
        // With a board, the launcher counts its control messages there: the subscriber is
        // read only when the count moved (board module docs, "Control messages").
        if let Some(b) = &self.board {
            let seq = b.control_seq();
            if self.control_seen == Some(seq) {
                return Ok(false);
            }
            self.control_seen = Some(seq);
        }
        while let Some(sample) = self.control.receive().map_err(ipc("control receive"))? {
            let c = *sample;
            if c.magic != MAGIC || c.protocol_version != PROTOCOL_VERSION || c.layout_hash != layout_hash() {
                let e = SdkError::Mismatch(Mismatch {
                    what: "launcher protocol version".into(),
                    expected: format!("{PROTOCOL_VERSION} (layout {:016x})", layout_hash()),
                    found: format!("{} (layout {:016x})", c.protocol_version, c.layout_hash),
                });
                let _ = self.send_status(StatusKind::Error, 0, &e.to_string());
                return Err(e);
            }
            match c.command {
                x if x == Command::Stop as u32 => return Ok(true),
                x if x == Command::Start as u32 || x == Command::Settle as u32 => self.pending = Some(c),
                _ => {}
            }
        }
        Ok(false)
    }

    /// Polls `ready` for the spin budget, yielding the CPU between looks, then blocks on the
    /// wake-up event until it succeeds (participant module docs, "Waiting").
    pub(crate) fn wait_until(
        &mut self,
        mut ready: impl FnMut(&mut Self) -> Result<bool, SdkError>,
    ) -> Result<(), SdkError> {
        // A Stop is seen once per step even when every message is already there (a busy run
        // never blocks, so the check after the wake-up below would never come).
        if self.stop_requested()? {
            return Err(SdkError::Stopped);
        }
        let t0 = Instant::now();
        let mut net_ended = false;
        loop {
            let seen = self.seen();
            if ready(self)? {
                if net_ended {
                    self.net_rescues += 1;
                }
                return Ok(());
            }
            if t0.elapsed() < self.ctx.spin {
                // Yield, not spin: a runnable producer on this CPU gets it at once, and the
                // process that waits is woken by nobody (no futex wake, no IPI to a halted CPU).
                std::thread::yield_now();
                continue;
            }
            // Block on the wake-up, but never longer than WAKE_SAFETY_NET: iceoryx2 0.10's
            // event can lose a wake-up when two notifiers ring one listener at nearly the same
            // instant (the second notifier sees the state NOTIFIED left by the first, after
            // the listener had already drained the first datagram, and sends none), which
            // left a contact process asleep for good under CI load. The board's futex word
            // loses none (`board` module docs), but a participant that does not ring (a
            // program that ignores the board) is then still seen within the net. The
            // launcher rings every participant when it sends Stop, and a participant dies
            // with its launcher (PR_SET_PDEATHSIG). A ring left over from an earlier step
            // only causes one extra look at the subscribers.
            net_ended = self.block(seen, WAKE_SAFETY_NET)?;
            if self.stop_requested()? {
                return Err(SdkError::Stopped);
            }
        }
    }

    /// After the last step: report Done and wait (bounded) for the launcher's Stop so that
    /// no sample is dropped while someone still reads it.
    pub fn finish(&mut self, step: u64) -> Result<(), SdkError> {
        self.send_status(StatusKind::Done, step, "")?;
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            let seen = self.seen();
            if self.stop_requested()? {
                break;
            }
            self.block(seen, Duration::from_millis(20))?;
        }
        Ok(())
    }
}

/// After the settle phase only Start may come.
pub(crate) fn expect_start(phase: Phase) -> Result<(), SdkError> {
    match phase {
        Phase::Start(_) => Ok(()),
        Phase::Settle(_) => Err(SdkError::Mismatch(Mismatch {
            what: "launcher command after the settle phase".into(),
            expected: "Start".into(),
            found: "a second Settle".into(),
        })),
    }
}

/// Blanket adapter: everything that can fail in a participant ends here, reported to the
/// launcher before the process exits.
pub(crate) fn report<T>(link: &Link, step: u64, r: Result<T, SdkError>) -> Result<T, SdkError> {
    if let Err(e) = &r
        && !matches!(e, SdkError::Stopped)
    {
        let _ = link.send_status(StatusKind::Error, step, &crate::error_chain(e));
    }
    r
}

/// A participant stopped by the launcher (another process failed, or the user interrupted the
/// run) has written its outputs up to there and ends normally.
pub(crate) fn stopped_is_done(r: Result<(), SdkError>) -> Result<(), SdkError> {
    match r {
        Err(SdkError::Stopped) => Ok(()),
        r => r,
    }
}

/// Ends the step loop of a role: the model's outputs and the latency histograms are written
/// in every case (after a failure or a Stop too: everything up to there), then Done is
/// reported (or the loop's error returned, already reported).
pub(crate) fn conclude(
    link: &mut Link,
    steps: u64,
    stepped: Result<(), SdkError>,
    finish: impl FnOnce() -> Result<(), ModelError>,
) -> Result<(), SdkError> {
    link.end_counting();
    let finished = finish().map_err(SdkError::model);
    let latency = link.latency.write(&link.ctx.run_dir);
    stepped?;
    report(link, steps, finished)?;
    report(link, steps, latency)?;
    link.finish(steps)
}

/// Ends the run when a part stream could not write (disk full, folder gone).
pub(crate) fn check_output(link: &Link, n: u64) -> Result<(), SdkError> {
    match crate::output::stream_error() {
        None => Ok(()),
        Some(e) => report(link, n, Err(SdkError::Output(e))),
    }
}

/// Handles `--version` of a participant binary: prints "NAME VERSION protocol N" and returns
/// true if it was asked for.
pub fn version_requested(name: &str, version: &str) -> bool {
    if std::env::args().any(|a| a == "--version") {
        println!("{name} {version} protocol {PROTOCOL_VERSION}");
        return true;
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    /// A sample that arrives without its wake-up (iceoryx2 0.10 can lose one when two
    /// notifiers ring a listener at once; a program that ignores the step board never rings
    /// its futex word) is still seen within the safety net, and counted as rescued: the wait
    /// does not sleep for good.
    fn lost_wake_up(transport: Transport) {
        let run_id = 0x7e57_0000_0000_0000 | (std::process::id() as u64) << 8 | transport as u64;
        let board_name = format!("/railcosim-test-lost-{run_id:016x}");
        let board = transport
            .uses_board()
            .then(|| std::sync::Arc::new(Board::create(&board_name, 1).expect("board")));
        let ctx = Context {
            run_id,
            role: Role::Contact(0),
            scenario_path: PathBuf::new(),
            run_dir: std::env::temp_dir(),
            contacts: 1,
            spin: Duration::ZERO,
            transport,
            board: board.as_ref().map(|_| board_name.clone()),
        };
        let mut link = Link::open(ctx).expect("link");
        if let Some(b) = &board {
            b.unlink();
        }
        let ready = Arc::new(AtomicBool::new(false));
        let flag = ready.clone();
        let delay = Duration::from_millis(30);
        let names = link.names();
        let late_board = board.clone();
        let setter = std::thread::spawn(move || {
            std::thread::sleep(delay);
            flag.store(true, Ordering::SeqCst); // "published", but nobody rings the bell
            // A late ring after 2 s, so that a wait without the safety net fails this test
            // instead of hanging it.
            std::thread::sleep(Duration::from_secs(2));
            match late_board {
                Some(b) => b.ring(Word::States),
                None => {
                    let node = create_node("railcosim-test-late-ring").expect("node");
                    let bell = event(&node, &names.wake(Role::Contact(0)))
                        .expect("event")
                        .notifier_builder()
                        .create()
                        .expect("notifier");
                    let _ = bell.notify();
                }
            }
        });
        link.begin_counting();
        let t0 = Instant::now();
        link.wait_until(|_| Ok(ready.load(Ordering::SeqCst))).expect("wait");
        let waited = t0.elapsed();
        setter.join().expect("setter");
        assert!(waited >= delay, "{waited:?}");
        assert!(
            waited < delay + Duration::from_millis(500),
            "waited {waited:?} for a sample without a wake-up ({transport})"
        );
        assert_eq!(link.net_rescues, 1, "{transport}");
    }

    #[test]
    fn a_lost_wake_up_costs_at_most_the_safety_net() {
        lost_wake_up(Transport::Events);
    }

    #[test]
    fn a_lost_futex_ring_costs_at_most_the_safety_net() {
        lost_wake_up(Transport::Futex);
    }
}
