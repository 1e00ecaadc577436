//! The launcher side of the socket bench: starts the peers, waits for them, collects the
//! histograms; no peer outlives it.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self};
use std::os::unix::fs::DirBuilderExt;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use railcosim_shared::latency::{self, Quantiles};
use railcosim_shared::{Role, monotonic_ns};

use super::*;

/// Fresh private directory of one bench run, removed on drop.
pub(super) struct BenchDir(PathBuf);

impl BenchDir {
    /// A new directory under `base`.
    pub(super) fn create(base: &Path, transport: Transport) -> anyhow::Result<Self> {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let mut last_error = None;
        for _ in 0..100 {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = base.join(format!(
                "railcosim-{transport}-{}-{:x}-{n}",
                std::process::id(),
                monotonic_ns()
            ));
            match std::fs::DirBuilder::new().mode(0o700).create(&path) {
                Ok(()) => return Ok(Self(path)),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_error = Some(e),
                Err(e) => return Err(e).with_context(|| format!("creating bench directory {}", path.display())),
            }
        }
        Err(anyhow!(
            "no fresh bench directory under {}: {last_error:?}",
            base.display()
        ))
    }

    pub(super) fn path(&self) -> &Path {
        &self.0
    }

    pub(super) fn str(&self) -> anyhow::Result<&str> {
        self.0
            .to_str()
            .ok_or_else(|| anyhow!("temp directory {} is not UTF-8", self.0.display()))
    }
}

impl Drop for BenchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The bench's step board, its name removed when the bench ends.
struct UnlinkOnDrop(railcosim_shared::participant::board::Board);

impl Drop for UnlinkOnDrop {
    fn drop(&mut self) {
        self.0.unlink();
    }
}

pub(super) struct Peer {
    pub(super) role: Role,
    pub(super) child: Child,
    pub(super) stderr: PathBuf,
    pub(super) status: Option<ExitStatus>,
}

/// The peer processes of one bench run; any still running on drop are killed and reaped.
#[derive(Default)]
pub(super) struct Peers {
    pub(super) list: Vec<Peer>,
}

/// Most characters of a failed peer's stderr quoted in the error.
pub(super) const STDERR_EXCERPT: usize = 2000;

impl Peers {
    pub(super) fn spawn(&mut self, role: Role, mut command: Command, dir: &Path) -> anyhow::Result<()> {
        let stderr = dir.join(format!("{role}.stderr"));
        let file = File::create(&stderr).with_context(|| format!("creating {}", stderr.display()))?;
        // RUST_LIB_BACKTRACE=0: a peer's error is a few lines of context, not an anyhow backtrace.
        command
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file)
            .env("RUST_LIB_BACKTRACE", "0");
        let child = command.spawn().with_context(|| {
            format!(
                "starting socket peer {role} ({})",
                command.get_program().to_string_lossy()
            )
        })?;
        self.list.push(Peer {
            role,
            child,
            stderr,
            status: None,
        });
        Ok(())
    }

    /// Collects exits. Ok(true) when all peers have exited successfully; an error naming the
    /// failed peers once any has failed. One peer's death makes its neighbours fail with a lost
    /// connection, so the error names a peer killed by a signal first (the likely cause), then
    /// the others in role order; only the first one's stderr is quoted.
    pub(super) fn check(&mut self) -> anyhow::Result<bool> {
        let mut all_done = true;
        for p in &mut self.list {
            if p.status.is_none() {
                p.status = p
                    .child
                    .try_wait()
                    .with_context(|| format!("waiting for socket peer {}", p.role))?;
            }
            all_done &= p.status.is_some();
        }
        let mut failed: Vec<(&Peer, ExitStatus)> = self
            .list
            .iter()
            .filter_map(|p| p.status.filter(|s| !s.success()).map(|s| (p, s)))
            .collect();
        failed.sort_by_key(|(_, s)| s.signal().is_none());
        let Some(&(first, status)) = failed.first() else {
            return Ok(all_done);
        };
        let text = std::fs::read_to_string(&first.stderr).unwrap_or_default();
        let text = crate::supervise::last_chars(text.trim(), STDERR_EXCERPT);
        let mut message = format!(
            "socket peer {} (pid {}) {}",
            first.role,
            first.child.id(),
            format!("ended with {}", crate::supervise::describe_status(&status))
        );
        if !text.is_empty() {
            message.push_str(&format!(": {text}"));
        }
        for (p, s) in &failed[1..] {
            message.push_str(&format!(
                "; also {} (pid {}) {}",
                p.role,
                p.child.id(),
                format!("ended with {}", crate::supervise::describe_status(s))
            ));
        }
        Err(anyhow!(message))
    }

    pub(super) fn running(&self) -> String {
        let names: Vec<String> = self
            .list
            .iter()
            .filter(|p| p.status.is_none())
            .map(|p| format!("{} (pid {})", p.role, p.child.id()))
            .collect();
        names.join(", ")
    }

    /// Waits for DIR/ROLE.addr, written by a server once it listens.
    pub(super) fn wait_for_addr(&mut self, dir: &Path, role: Role, deadline: Instant) -> anyhow::Result<String> {
        let path = dir.join(format!("{role}.addr"));
        loop {
            match std::fs::read_to_string(&path) {
                Ok(addr) => return Ok(addr),
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
            }
            if self.check()? {
                bail!("socket peer {role} exited without listening");
            }
            if Instant::now() >= deadline {
                bail!(
                    "socket peer {role} did not listen within {} s",
                    LISTEN_TIMEOUT.as_secs()
                );
            }
            std::thread::sleep(LISTEN_POLL);
        }
    }

    /// Waits until all peers have exited successfully.
    pub(super) fn wait_all(&mut self, deadline: Instant, timeout: Duration) -> anyhow::Result<()> {
        while !self.check()? {
            if Instant::now() >= deadline {
                bail!(
                    "timed out after {} s; still running: {}",
                    timeout.as_secs(),
                    self.running()
                );
            }
            std::thread::sleep(RUN_POLL);
        }
        Ok(())
    }
}

impl Drop for Peers {
    fn drop(&mut self) {
        for p in &mut self.list {
            if p.status.is_none() {
                let _ = p.child.kill();
                let _ = p.child.wait();
            }
        }
    }
}

/// Arguments of one peer, without the subcommand.
pub(super) fn peer_args(
    transport: Transport,
    role: Role,
    addrs: &[&str],
    steps: u64,
    contacts: usize,
    payload: usize,
    out: &str,
) -> Vec<String> {
    let mut args = vec![
        "--transport".to_string(),
        transport.name().to_string(),
        "--role".to_string(),
        role.to_string(),
    ];
    for a in addrs {
        args.push("--addr".to_string());
        args.push(a.to_string());
    }
    args.extend([
        "--steps".to_string(),
        steps.to_string(),
        "--contacts".to_string(),
        contacts.to_string(),
        "--payload".to_string(),
        payload.to_string(),
        "--out".to_string(),
        out.to_string(),
    ]);
    args
}

/// [`run_socket_bench`] with the parent of the bench directory and the command that starts a
/// peer given its role and arguments (the tests start the test binary itself).
#[cfg(test)]
pub(super) fn run_bench_with(
    transport: Transport,
    steps: u64,
    contacts: usize,
    base: &Path,
    command: &dyn Fn(Role, &[String]) -> Command,
) -> anyhow::Result<SocketBenchReport> {
    run_bench_payload(transport, steps, contacts, 0, base, command)
}

/// [`run_bench_with`] with messages of `payload` bytes.
pub(super) fn run_bench_payload(
    transport: Transport,
    steps: u64,
    contacts: usize,
    payload: usize,
    base: &Path,
    command: &dyn Fn(Role, &[String]) -> Command,
) -> anyhow::Result<SocketBenchReport> {
    check_size(steps, contacts).context("socket bench")?;
    let what = || format!("socket bench over {transport} ({contacts} contacts, {steps} steps)");
    // Declared before `peers`, so it is removed after they are reaped.
    let dir = BenchDir::create(base, transport).with_context(what)?;
    let mut peers = Peers::default();
    let out = dir.str()?;
    let timeout = RUN_BASE_TIMEOUT + STEP_ALLOWANCE * u32::try_from(steps).unwrap_or(u32::MAX);
    let deadline = Instant::now() + timeout;
    // The step board of the shared-memory transports, named by the launcher, unlinked when
    // the bench ends (dropped after the peers are reaped).
    let board = if transport.uses_board() {
        static BOARDS: AtomicU32 = AtomicU32::new(0);
        let name = format!(
            "/railcosim-bench-{}-{}",
            std::process::id(),
            BOARDS.fetch_add(1, Ordering::Relaxed)
        );
        let b = railcosim_shared::participant::board::Board::create(&name, contacts).with_context(what)?;
        Some((UnlinkOnDrop(b), name))
    } else {
        None
    };
    let run = |peers: &mut Peers| -> anyhow::Result<()> {
        for role in [Role::Vehicle, Role::Track] {
            let bind = match (&board, transport) {
                (Some((_, name)), _) => name.clone(),
                (None, Transport::Uds) => dir.path().join(format!("{role}.sock")).display().to_string(),
                (None, _) => "127.0.0.1:0".to_string(),
            };
            let args = peer_args(transport, role, &[&bind], steps, contacts, payload, out);
            peers.spawn(role, command(role, &args), dir.path())?;
        }
        let listen_deadline = Instant::now() + LISTEN_TIMEOUT;
        let vehicle = peers.wait_for_addr(dir.path(), Role::Vehicle, listen_deadline)?;
        let track = peers.wait_for_addr(dir.path(), Role::Track, listen_deadline)?;
        for i in 0..contacts as u8 {
            let role = Role::Contact(i);
            let args = peer_args(transport, role, &[&vehicle, &track], steps, contacts, payload, out);
            peers.spawn(role, command(role, &args), dir.path())?;
        }
        peers.wait_all(deadline, timeout)
    };
    run(&mut peers).with_context(what)?;
    drop(peers);
    drop(board);

    let merged = latency::read_all(dir.path())
        .with_context(|| format!("reading the histograms in {}", dir.path().display()))
        .with_context(what)?;
    let counts = latency::read_counts(dir.path())
        .with_context(|| format!("reading the counts in {}", dir.path().display()))
        .with_context(what)?;
    let mut hops = BTreeMap::new();
    let mut curves = BTreeMap::new();
    for name in HOPS {
        let h = merged
            .get(name)
            .ok_or_else(|| anyhow!("no histogram '{name}' was written"))
            .with_context(what)?;
        hops.insert(name.to_string(), Quantiles::of(h));
        curves.insert(name.to_string(), latency::quantile_curve(h));
    }
    Ok(SocketBenchReport { hops, counts, curves })
}
