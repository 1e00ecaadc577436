//! The process set of one run: spawning participants, the lifecycle handshake over iceoryx2,
//! watching children and step progress, and tearing everything down (docs/architecture.md, "The step and the protocol").
//!
//! Failure handling: a child that exits early, is killed, reports an error, or makes no step
//! progress for `run.stall_timeout` ends the run, and so does SIGINT or SIGTERM to the
//! launcher. The launcher kills the hung processes at once (the culprits of a stall), sends
//! Stop to all others (again every 20 ms, so that a participant still starting sees it too)
//! and waits up to `run.stall_timeout` (at least 0.5 s) for them to write their outputs and
//! exit, writing the distribution slices that still arrive; who is left then is killed. A
//! second SIGINT or SIGTERM during that wait kills everyone at once (a third one ends the
//! launcher itself: the handlers are reset). Then every child is reaped, the iceoryx2
//! resources of the run's nodes are removed (also the remnants iceoryx2 cannot remove of a
//! child killed while it created its node, `crate::stale::remove_remnants_of`), and the error
//! names the role, pid, exit status or signal, and the last step completed.

use std::collections::BTreeMap;
use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use railcosim_shared::participant::board::{Board, Word};
use railcosim_shared::participant::{Ipc, Transport, create_node, event, pubsub};
use railcosim_shared::role::env;
use railcosim_shared::*;

use crate::supervise::describe_status;

/// What runs a role: the built-in binary or a user's command line.
#[derive(Debug, Clone)]
pub enum Program {
    Builtin(PathBuf),
    /// A shell command line, run as `sh -c "exec COMMAND"`.
    Shell(String),
}

impl Program {
    pub fn describe(&self) -> String {
        match self {
            Program::Builtin(p) => p.display().to_string(),
            Program::Shell(c) => c.clone(),
        }
    }
}

/// Everything the process set needs to start.
pub struct Plan {
    pub run_id: u64,
    pub run_dir: PathBuf,
    pub scenario_path: PathBuf,
    pub contacts: usize,
    pub steps: u64,
    pub programs: BTreeMap<Role, Program>,
    pub ready_timeout: Duration,
    pub stall_timeout: Duration,
    /// Extra environment for every child (e.g. the spin budget).
    pub env: Vec<(String, String)>,
    /// Most exchanges of the settle phase.
    pub settle_exchanges: u64,
    /// How the participants wake each other (`run.transport`).
    pub transport: Transport,
}

/// Most exchanges the launcher allows the settle phase (the coach needs a few dozen).
pub const SETTLE_EXCHANGES: u64 = 5000;

/// How one child ended.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ProcessReport {
    pub role: String,
    pub pid: u32,
    pub command: String,
    /// "exit 0", "exit 3", "signal 9 (SIGKILL)", "killed by the launcher" or "stopped by the launcher (exit 0)".
    pub exit: String,
    pub last_step: Option<u64>,
}

/// Outcome of a process set run.
pub struct Outcome {
    pub processes: Vec<ProcessReport>,
    pub wall_time: Duration,
    pub error: Option<anyhow::Error>,
    /// The run ended because of SIGINT or SIGTERM.
    pub interrupted: bool,
    /// The vehicle's report of the settle phase (None: not reached, or no settling needed).
    pub settle: Option<SettleReport>,
    /// Wall time of the settle phase.
    pub settle_time: Option<Duration>,
}

struct Participant {
    role: Role,
    child: Child,
    program: Program,
    status: Option<ExitStatus>,
    hello: bool,
    ready: bool,
    done: bool,
    /// The Settled status text (the vehicle's settle report).
    settled: Option<String>,
    last_step: Option<u64>,
    killed: bool,
    /// Still running when the launcher sent Stop after a failure or an interrupt.
    stopped: bool,
}

/// SIGINT and SIGTERM received since the handlers were installed, and the last of them.
static SIGNALS: AtomicUsize = AtomicUsize::new(0);
static LAST_SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    LAST_SIGNAL.store(sig, Ordering::SeqCst);
    if SIGNALS.fetch_add(1, Ordering::SeqCst) >= 1 {
        // The second signal kills the processes at once (see `run`); a third ends the
        // launcher itself.
        // SAFETY: signal() is async-signal-safe.
        unsafe {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
        }
    }
}

/// Whether SIGINT or SIGTERM arrived since the handlers were installed.
pub fn interrupted() -> bool {
    SIGNALS.load(Ordering::SeqCst) > 0
}

/// Name of the last signal received (SIGINT or SIGTERM).
fn last_signal_name() -> &'static str {
    match LAST_SIGNAL.load(Ordering::SeqCst) {
        libc::SIGTERM => "SIGTERM",
        _ => "SIGINT",
    }
}

/// Installs SIGINT/SIGTERM handlers so that an interrupted launcher still tears down.
pub fn install_signal_handlers() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Removes the resources of every dead iceoryx2 node on this machine (stale resources of
/// crashed runs), then the node remnants iceoryx2 cannot remove itself (`crate::stale`).
/// Returns how many nodes were cleaned.
pub fn remove_stale_nodes() -> usize {
    let mut cleaned = 0;
    let config = Config::global_config();
    let _ = Node::<Ipc>::list(config, |state| {
        if let NodeState::<Ipc>::Dead(view) = state
            && view.try_remove_stale_resources().is_ok()
        {
            cleaned += 1;
        }
        CallbackProgression::Continue
    });
    let node_dir = std::path::PathBuf::from(config.global.node_dir().to_string());
    let service_dir = std::path::PathBuf::from(config.global.service_dir().to_string());
    cleaned
        + crate::stale::remove_node_remnants(&node_dir, &service_dir, Duration::from_secs(10)).nodes
        + remove_stale_boards()
}

/// The step board's name of a run of this launcher (the pid names the owner, for
/// [`remove_stale_boards`]).
fn board_name(run_id: u64) -> String {
    format!("/{BOARD_PREFIX}{}-{run_id:016x}", std::process::id())
}

const BOARD_PREFIX: &str = "railcosim-board-";

/// Removes the step boards in /dev/shm whose launcher is gone (a launcher killed before its
/// participants were ready; afterwards the name is unlinked already).
fn remove_stale_boards() -> usize {
    let Ok(dir) = std::fs::read_dir("/dev/shm") else {
        return 0;
    };
    let mut removed = 0;
    for entry in dir.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(BOARD_PREFIX)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<i32>().ok()) else {
            continue;
        };
        // SAFETY: signal 0 only checks that the process exists.
        let alive =
            unsafe { libc::kill(pid, 0) } == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM);
        if !alive && Board::remove(&format!("/{}", name.to_string_lossy())) {
            removed += 1;
        }
    }
    removed
}

/// Removes the nodes of this run once its processes (`pids`) are reaped. Another launcher may
/// be cleaning the same dead nodes at that moment (iceoryx2 lets one cleaner at a time), so
/// this waits up to 1 s for them to be gone.
fn remove_run_nodes(run_id: u64, pids: &[u32]) {
    let tag = format!("{run_id:016x}");
    let deadline = Instant::now() + Duration::from_secs(1);
    let config = Config::global_config();
    let node_dir = PathBuf::from(config.global.node_dir().to_string());
    let service_dir = PathBuf::from(config.global.service_dir().to_string());
    loop {
        remove_stale_nodes();
        crate::stale::remove_remnants_of(&node_dir, &service_dir, pids, &tag);
        let mut left = 0;
        let _ = Node::<Ipc>::list(Config::global_config(), |state| {
            let name = match &state {
                NodeState::<Ipc>::Alive(v) => v.details().as_ref().map(|d| d.name().to_string()),
                NodeState::<Ipc>::Dead(v) => v.details().as_ref().map(|d| d.name().to_string()),
                _ => None,
            };
            if name.is_some_and(|n| n.contains(&tag)) {
                left += 1;
            }
            CallbackProgression::Continue
        });
        if left == 0 || Instant::now() > deadline {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

struct StepWatch {
    wheels: Subscriber<Ipc, WheelStates, ()>,
    rails: Subscriber<Ipc, RailStates, ()>,
    contacts: Vec<Subscriber<Ipc, ContactResult, ()>>,
}

/// Ports the launcher holds during a run.
struct LauncherPorts {
    _node: Node<Ipc>,
    status: Subscriber<Ipc, Status, ()>,
    control: Publisher<Ipc, Control, ()>,
    listener: Listener<Ipc>,
    /// Subscribers to the step messages, for the progress watch of a run without a board
    /// (with a board, progress is read from it and the launcher costs the step nothing).
    steps: Option<StepWatch>,
    slices: Vec<Subscriber<Ipc, Distribution, ()>>,
    _bells: Vec<iceoryx2::port::notifier::Notifier<Ipc>>,
    /// The run's step board and its name, for the transports that use one.
    board: Option<(Board, String)>,
}

fn ipc_err<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> anyhow::Error + '_ {
    move |e| anyhow!("iceoryx2 {what}: {e:?}")
}

impl LauncherPorts {
    fn open(run_id: u64, contacts: usize, transport: Transport) -> anyhow::Result<Self> {
        let names = RunNames::new(run_id);
        let board = if transport.uses_board() {
            let name = board_name(run_id);
            Some((Board::create(&name, contacts)?, name))
        } else {
            None
        };
        let node = create_node(&format!("railcosim-launcher-{run_id:016x}"))?;
        let status = pubsub::<Status>(&node, &names.status())?
            .subscriber_builder()
            .create()
            .map_err(ipc_err("status"))?;
        let control = pubsub::<Control>(&node, &names.control())?
            .publisher_builder()
            .create()
            .map_err(ipc_err("control"))?;
        let listener = event(&node, &names.wake_launcher())?
            .listener_builder()
            .create()
            .map_err(ipc_err("listener"))?;
        let wheels = pubsub::<WheelStates>(&node, &names.wheel_states())?;
        let rails = pubsub::<RailStates>(&node, &names.rail_states())?;
        let mut subs = Vec::new();
        let mut slices = Vec::new();
        let mut bells = Vec::new();
        for i in 0..contacts as u8 {
            slices.push(
                pubsub::<Distribution>(&node, &names.slices(i))?
                    .subscriber_builder()
                    .create()
                    .map_err(ipc_err("slices"))?,
            );
            // The services are created here in every case (same limits everywhere).
            let service = pubsub::<ContactResult>(&node, &names.contact(i))?;
            if board.is_none() {
                subs.push(service.subscriber_builder().create().map_err(ipc_err("contact"))?);
            }
        }
        // Notifiers to every participant's wake event, so a Stop is seen at once.
        for role in Role::all(contacts) {
            bells.push(
                event(&node, &names.wake(role))?
                    .notifier_builder()
                    .create()
                    .map_err(ipc_err("notifier"))?,
            );
        }
        let steps = match board {
            Some(_) => None,
            None => Some(StepWatch {
                wheels: wheels.subscriber_builder().create().map_err(ipc_err("wheels"))?,
                rails: rails.subscriber_builder().create().map_err(ipc_err("rails"))?,
                contacts: subs,
            }),
        };
        Ok(Self {
            _node: node,
            status,
            control,
            listener,
            steps,
            slices,
            _bells: bells,
            board,
        })
    }

    /// Calls `note(role, step)` with the steps published since the last call (every message,
    /// or with a board the last step of every role).
    fn progress(&self, contacts: usize, mut note: impl FnMut(Role, u64)) {
        match (&self.steps, &self.board) {
            (Some(w), _) => {
                while let Ok(Some(s)) = w.wheels.receive() {
                    note(Role::Vehicle, s.header.step);
                }
                while let Ok(Some(s)) = w.rails.receive() {
                    note(Role::Track, s.header.step);
                }
                for (i, sub) in w.contacts.iter().enumerate() {
                    while let Ok(Some(s)) = sub.receive() {
                        note(Role::Contact(i as u8), s.header.step);
                    }
                }
            }
            (None, Some((b, _))) => {
                for role in Role::all(contacts) {
                    if let Some(s) = b.last_step(role) {
                        note(role, s);
                    }
                }
            }
            (None, None) => {}
        }
    }

    /// Removes the board's name (the participants have mapped it once they are Ready).
    fn unlink_board(&self) {
        if let Some((b, _)) = &self.board {
            b.unlink();
        }
    }

    fn send(&self, c: Control) -> anyhow::Result<()> {
        self.control.send_copy(c).map_err(ipc_err("control send"))?;
        for b in &self._bells {
            let _ = b.notify();
        }
        if let Some((b, _)) = &self.board {
            // After the send: a participant that sees the count move finds the message.
            b.control_sent();
            b.ring(Word::States);
            b.ring(Word::Results);
        }
        Ok(())
    }
}

fn spawn(plan: &Plan, role: Role, program: &Program, board: Option<&str>) -> anyhow::Result<Child> {
    let logs = plan.run_dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    let log_path = logs.join(format!("{role}.log"));
    let log = File::create(&log_path).with_context(|| format!("creating {}", log_path.display()))?;
    let log2 = log.try_clone()?;
    let mut cmd = match program {
        Program::Builtin(path) => Command::new(path),
        Program::Shell(line) => {
            let mut c = Command::new("/bin/sh");
            c.arg("-c").arg(format!("exec {line}"));
            c
        }
    };
    cmd.env(env::RUN_ID, format!("{:016x}", plan.run_id))
        .env(env::ROLE, role.to_string())
        .env(env::SCENARIO, &plan.scenario_path)
        .env(env::RUN_DIR, &plan.run_dir)
        .env(env::CONTACTS, plan.contacts.to_string())
        .env(env::TRANSPORT, plan.transport.name())
        .envs(board.map(|b| (env::BOARD, b)))
        .envs(plan.env.iter().map(|(k, v)| (k.as_str(), v.as_str())))
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log2);
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            // Own process group (the terminal's Ctrl-C reaches the launcher, which tears down),
            // and die with the launcher.
            libc::setpgid(0, 0);
            crate::supervise::die_with_parent();
            Ok(())
        });
    }
    cmd.spawn()
        .map_err(|e| anyhow!("cannot start role {role} with command '{}': {e}", program.describe()))
}

fn log_tail(run_dir: &Path, role: Role) -> String {
    let path = run_dir.join("logs").join(format!("{role}.log"));
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let tail = crate::supervise::last_lines(&text, 8);
    if tail.is_empty() {
        String::new()
    } else {
        format!("\n  last lines of {}:\n    {}", path.display(), tail.join("\n    "))
    }
}

/// Runs the process set to completion or failure. `progress` is called with the vehicle's
/// last published step.
pub fn run(plan: &Plan, mut progress: impl FnMut(u64)) -> Outcome {
    let t0 = Instant::now();
    let mut parts: Vec<Participant> = Vec::new();
    let mut ports: Option<LauncherPorts> = None;
    let mut hung: Vec<Role> = Vec::new();
    let mut settle_time = None;
    let mut error = run_inner(plan, &mut ports, &mut parts, &mut hung, &mut settle_time, &mut progress).err();
    // The last steps as they stand now: the watch saw them up to `WATCH_PERIOD` ago, and a
    // failed run reports each role's last step.
    if let Some(p) = &ports {
        p.progress(plan.contacts, |role, step| {
            if is_settle_step(step) {
                return;
            }
            if let Some(part) = parts.iter_mut().find(|x| x.role == role)
                && part.last_step.is_none_or(|s| step > s)
            {
                part.last_step = Some(step);
            }
        });
    }
    let settle = parts
        .iter()
        .find_map(|p| p.settled.as_deref())
        .and_then(SettleReport::from_status_text);
    let interrupted = error.is_some() && interrupted();
    if interrupted {
        let step = parts.iter().filter_map(|p| p.last_step).min();
        error = Some(anyhow!(
            "interrupted by {} after step {}; the other processes were stopped and wrote their outputs",
            last_signal_name(),
            step.map_or("none".into(), |s| s.to_string())
        ));
    }
    // Tear down: reap who has ended; after a failure kill the hung, stop the others in order.
    reap(&mut parts);
    if error.is_some() {
        for p in parts
            .iter_mut()
            .filter(|p| p.status.is_none() && hung.contains(&p.role))
        {
            let _ = p.child.kill();
            p.killed = true;
            p.status = p.child.wait().ok();
        }
        let grace = plan.stall_timeout.max(Duration::from_millis(500));
        for p in parts.iter_mut().filter(|p| p.status.is_none()) {
            p.stopped = true;
        }
        stop_in_order(plan, ports.as_ref(), &mut parts, grace);
    } else {
        let deadline = Instant::now() + Duration::from_secs(3);
        while parts.iter().any(|p| p.status.is_none()) && Instant::now() < deadline {
            reap(&mut parts);
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    for p in parts.iter_mut().filter(|p| p.status.is_none()) {
        let _ = p.child.kill();
        p.killed = true;
        p.status = p.child.wait().ok();
    }
    if let Some(p) = &ports {
        p.unlink_board();
    }
    drop(ports);
    let pids: Vec<u32> = parts.iter().map(|p| p.child.id()).collect();
    remove_run_nodes(plan.run_id, &pids);
    let processes = parts
        .iter()
        .map(|p| ProcessReport {
            role: p.role.to_string(),
            pid: p.child.id(),
            command: p.program.describe(),
            exit: if p.killed {
                "killed by the launcher".into()
            } else if p.stopped && p.status.as_ref().is_some_and(|s| s.success()) {
                "stopped by the launcher (exit 0)".into()
            } else {
                p.status
                    .as_ref()
                    .map(describe_status)
                    .unwrap_or_else(|| "unknown".into())
            },
            last_step: p.last_step,
        })
        .collect();
    Outcome {
        processes,
        wall_time: t0.elapsed(),
        error,
        interrupted,
        settle,
        settle_time,
    }
}

/// Records the exit status of every child that has ended.
fn reap(parts: &mut [Participant]) {
    for p in parts.iter_mut() {
        if p.status.is_none()
            && let Ok(Some(s)) = p.child.try_wait()
        {
            p.status = Some(s);
        }
    }
}

/// Sends Stop (every 20 ms) until every child has exited or `grace` has passed or a second
/// signal asks to end at once, writing the distribution slices that still arrive.
fn stop_in_order(plan: &Plan, ports: Option<&LauncherPorts>, parts: &mut [Participant], grace: Duration) {
    let deadline = Instant::now() + grace;
    let mut last_stop: Option<Instant> = None;
    loop {
        reap(parts);
        if parts.iter().all(|p| p.status.is_some()) || SIGNALS.load(Ordering::SeqCst) >= 2 {
            return;
        }
        if Instant::now() > deadline {
            return;
        }
        if let Some(ports) = ports {
            if last_stop.is_none_or(|t| t.elapsed() >= Duration::from_millis(20)) {
                let _ = ports.send(Control::new(railcosim_shared::Command::Stop, plan.run_id, 0));
                last_stop = Some(Instant::now());
            }
            drain_slices(plan, ports);
            let _ = ports.listener.timed_wait(|_| {}, Duration::from_millis(2));
            while let Ok(Some(_)) = ports.status.receive() {}
        } else {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

/// Writes the distribution slices received so far (a write error is a warning here: the run
/// is ending anyway).
fn drain_slices(plan: &Plan, ports: &LauncherPorts) {
    for sub in &ports.slices {
        while let Ok(Some(d)) = sub.receive() {
            if let Err(e) = crate::recorder::write_distribution(&plan.run_dir, &d) {
                eprintln!("warning: {e:#}");
            }
        }
    }
}

fn run_inner(
    plan: &Plan,
    ports_slot: &mut Option<LauncherPorts>,
    parts: &mut Vec<Participant>,
    hung: &mut Vec<Role>,
    settle_time: &mut Option<Duration>,
    progress: &mut dyn FnMut(u64),
) -> anyhow::Result<()> {
    let ports = ports_slot.insert(LauncherPorts::open(plan.run_id, plan.contacts, plan.transport)?);
    let ports = &*ports;
    let board = ports.board.as_ref().map(|(_, name)| name.clone());
    for (role, program) in &plan.programs {
        let child = spawn(plan, *role, program, board.as_deref())?;
        parts.push(Participant {
            role: *role,
            child,
            program: program.clone(),
            status: None,
            hello: false,
            ready: false,
            done: false,
            settled: None,
            last_step: None,
            killed: false,
            stopped: false,
        });
    }

    // Phase 1: Hello (version check) and Ready from everyone.
    let deadline = Instant::now() + plan.ready_timeout;
    while !parts.iter().all(|p| p.ready) {
        poll(plan, ports, parts)?;
        if Instant::now() > deadline {
            let missing: Vec<String> = parts
                .iter()
                .filter(|p| !p.ready)
                .map(|p| format!("{} (pid {})", p.role, p.child.id()))
                .collect();
            return Err(anyhow!(
                "not ready within run.ready_timeout = {:?}: {}",
                plan.ready_timeout,
                missing.join(", ")
            ));
        }
    }

    ports.unlink_board();

    // Phase 2: the settle phase (static equilibrium with the processes that will run).
    let t_settle = Instant::now();
    settle(plan, ports, parts, hung)?;
    *settle_time = Some(t_settle.elapsed());

    // Phase 3: run.
    ports.send(Control::new(railcosim_shared::Command::Start, plan.run_id, plan.steps))?;
    let mut last_progress = Instant::now();
    let mut last_seen: BTreeMap<Role, u64> = BTreeMap::new();
    while !parts.iter().all(|p| p.done) {
        poll(plan, ports, parts)?;
        let mut advanced = false;
        let mut note = |role: Role, step: u64, last_seen: &mut BTreeMap<Role, u64>| {
            // A message left over from the settle phase is not progress of the run.
            if is_settle_step(step) {
                return;
            }
            if last_seen.get(&role).is_none_or(|&s| step > s) {
                last_seen.insert(role, step);
                advanced = true;
            }
        };
        ports.progress(plan.contacts, |role, step| note(role, step, &mut last_seen));
        for sub in &ports.slices {
            while let Ok(Some(d)) = sub.receive() {
                crate::recorder::write_distribution(&plan.run_dir, &d)?;
            }
        }
        for p in parts.iter_mut() {
            if let Some(&s) = last_seen.get(&p.role) {
                p.last_step = Some(s);
            }
        }
        if let Some(&s) = last_seen.get(&Role::Vehicle) {
            progress(s);
        }
        if advanced || parts.iter().any(|p| p.done) {
            last_progress = Instant::now();
        } else if last_progress.elapsed() > plan.stall_timeout {
            let lowest = parts
                .iter()
                .filter(|p| !p.done)
                .map(|p| p.last_step.map_or(-1, |s| s as i64))
                .min()
                .unwrap_or(-1);
            hung.extend(
                parts
                    .iter()
                    .filter(|p| !p.done && p.last_step.map_or(-1, |s| s as i64) == lowest)
                    .map(|p| p.role),
            );
            let culprits: Vec<String> = parts
                .iter()
                .filter(|p| !p.done && p.last_step.map_or(-1, |s| s as i64) == lowest)
                .map(|p| {
                    format!(
                        "{} (pid {}, last step published {})",
                        p.role,
                        p.child.id(),
                        p.last_step.map_or("none".into(), |s| s.to_string())
                    )
                })
                .collect();
            return Err(anyhow!(
                "no step progress for {:?} (run.stall_timeout): stopped answering: {}",
                plan.stall_timeout,
                culprits.join(", ")
            ));
        }
    }
    for sub in &ports.slices {
        while let Ok(Some(d)) = sub.receive() {
            crate::recorder::write_distribution(&plan.run_dir, &d)?;
        }
    }
    // Everyone is done: let them go.
    ports.send(Control::new(railcosim_shared::Command::Stop, plan.run_id, plan.steps))?;
    Ok(())
}

/// The settle phase: Settle to everyone, then wait for the vehicle's Settled, watching for a
/// failure (as in the run) and for exchanges that stop for `run.stall_timeout` (the roles whose
/// last settle exchange is the lowest are named and killed as hung).
fn settle(plan: &Plan, ports: &LauncherPorts, parts: &mut [Participant], hung: &mut Vec<Role>) -> anyhow::Result<()> {
    ports.send(Control::new(
        railcosim_shared::Command::Settle,
        plan.run_id,
        plan.settle_exchanges,
    ))?;
    let mut last_progress = Instant::now();
    let mut seen: BTreeMap<Role, u64> = BTreeMap::new();
    while !parts.iter().any(|p| p.settled.is_some()) {
        poll(plan, ports, parts)?;
        let mut advanced = false;
        let mut note = |role: Role, step: u64| {
            if is_settle_step(step) {
                let k = step - SETTLE_STEP_BASE;
                if seen.get(&role).is_none_or(|&s| k > s) {
                    seen.insert(role, k);
                    advanced = true;
                }
            }
        };
        ports.progress(plan.contacts, &mut note);
        if advanced {
            last_progress = Instant::now();
        } else if last_progress.elapsed() > plan.stall_timeout {
            let at = |p: &Participant| seen.get(&p.role).map_or(-1, |&k| k as i64);
            let lowest = parts.iter().map(at).min().unwrap_or(-1);
            let culprits: Vec<&Participant> = parts.iter().filter(|p| at(p) == lowest).collect();
            hung.extend(culprits.iter().map(|p| p.role));
            let names: Vec<String> = culprits
                .iter()
                .map(|p| {
                    format!(
                        "{} (pid {}, last settle exchange {})",
                        p.role,
                        p.child.id(),
                        seen.get(&p.role).map_or("none".into(), |k| k.to_string())
                    )
                })
                .collect();
            return Err(anyhow!(
                "the settle phase made no progress for {:?} (run.stall_timeout): stopped answering: {}",
                plan.stall_timeout,
                names.join(", ")
            ));
        }
    }
    Ok(())
}

/// Longest the launcher sleeps between two rounds of watching. Everything it must answer
/// at once rings its bell (status messages, and the contacts after they publish
/// distribution slices); what it only polls (child exits, the progress on the step board, a
/// signal) can wait this long. Every round costs the launcher some 100 µs of CPU here (wait
/// status of every child, the subscribers, the bell's socket), taken from the cores that run
/// the steps: a round every 5 ms cost 2 % of a `hunting` run's CPU.
const WATCH_PERIOD: Duration = Duration::from_millis(50);

/// One round of watching: child exits, status messages, interruption.
fn poll(plan: &Plan, ports: &LauncherPorts, parts: &mut [Participant]) -> anyhow::Result<()> {
    if interrupted() {
        return Err(anyhow!("interrupted by {}", last_signal_name()));
    }
    let _ = ports.listener.timed_wait(|_| {}, WATCH_PERIOD);
    while let Some(sample) = ports.status.receive().map_err(ipc_err("status receive"))? {
        let s = *sample;
        let Some(role) = Role::from_code(s.role) else { continue };
        if s.run_id != plan.run_id {
            continue;
        }
        let Some(p) = parts.iter_mut().find(|p| p.role == role) else {
            continue;
        };
        if s.magic != MAGIC || s.protocol_version != PROTOCOL_VERSION || s.layout_hash != layout_hash() {
            let _ = ports.send(Control::new(railcosim_shared::Command::Stop, plan.run_id, 0));
            return Err(anyhow!(
                "role {role} (pid {}, command '{}') speaks protocol version {} (layout {:016x}); this launcher speaks protocol version {} (layout {:016x})",
                s.pid,
                p.program.describe(),
                s.protocol_version,
                s.layout_hash,
                PROTOCOL_VERSION,
                layout_hash()
            ));
        }
        match s.kind() {
            Some(StatusKind::Hello) => p.hello = true,
            Some(StatusKind::Ready) => p.ready = true,
            Some(StatusKind::Settled) => p.settled = Some(s.text()),
            Some(StatusKind::Done) => {
                p.done = true;
                p.last_step = Some(s.step.saturating_sub(1));
            }
            Some(StatusKind::Error) => {
                let _ = ports.send(Control::new(railcosim_shared::Command::Stop, plan.run_id, 0));
                return Err(anyhow!(
                    "role {role} (pid {}) failed at step {}: {}{}",
                    s.pid,
                    s.step,
                    s.text(),
                    log_tail(&plan.run_dir, role)
                ));
            }
            None => {}
        }
    }
    for p in parts.iter_mut() {
        if p.status.is_some() {
            continue;
        }
        match p.child.try_wait() {
            Ok(Some(status)) => {
                p.status = Some(status);
                let clean = status.success() && p.done;
                if !clean {
                    let _ = ports.send(Control::new(railcosim_shared::Command::Stop, plan.run_id, 0));
                    return Err(anyhow!(
                        "role {} (pid {}, command '{}') ended with {} after step {}{}",
                        p.role,
                        p.child.id(),
                        p.program.describe(),
                        describe_status(&status),
                        p.last_step
                            .map_or("none (before the first step)".into(), |s| s.to_string()),
                        log_tail(&plan.run_dir, p.role)
                    ));
                }
            }
            Ok(None) => {}
            Err(e) => return Err(anyhow!("waiting for role {}: {e}", p.role)),
        }
    }
    Ok(())
}
