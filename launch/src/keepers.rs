//! Keeping the CPUs awake during a run (opt-in, environment variable `RAILCOSIM_KEEP_AWAKE`).
//!
//! # Why
//! A step of a run wakes every participant once (docs/coupling.md). When the process woken
//! sits on a CPU that has nothing to do, that CPU has halted, and in a virtual machine a
//! halted virtual CPU is a host thread that must be scheduled again before the woken process
//! runs. A keeper is a thread per CPU, pinned to it, at the idle scheduling policy
//! (`SCHED_IDLE`: it runs only when nothing else wants the CPU, and a waking process preempts it
//! at once), that spins with the CPU's pause hint, so the CPU never halts while the run lasts.
//! It costs the idle time of the CPUs (power), not the participants' time.
//!
//! # Contract
//! `RAILCOSIM_KEEP_AWAKE` unset, empty or `0`: no keepers. `1`: one keeper per CPU the launcher
//! may run on, from the start of the process set to its end ([`Keepers`] stops and joins them
//! when dropped). Any other value is an error naming the variable.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use anyhow::{Result, bail};

/// The environment variable that asks for keepers.
pub const KEEP_AWAKE_ENV: &str = "RAILCOSIM_KEEP_AWAKE";

/// Whether `RAILCOSIM_KEEP_AWAKE` asks for keepers.
pub fn requested() -> Result<bool> {
    match std::env::var(KEEP_AWAKE_ENV) {
        Err(_) => Ok(false),
        Ok(v) => match v.as_str() {
            "" | "0" => Ok(false),
            "1" => Ok(true),
            other => bail!("{KEEP_AWAKE_ENV}='{other}': expected 0 or empty (no keepers) or 1 (one per CPU)"),
        },
    }
}

/// The running keepers; dropping stops them.
pub struct Keepers {
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

impl Keepers {
    /// One keeper per allowed CPU (none if the CPUs cannot be listed).
    pub fn start() -> Keepers {
        let stop = Arc::new(AtomicBool::new(false));
        let threads = allowed_cpus()
            .into_iter()
            .filter_map(|cpu| {
                let stop = Arc::clone(&stop);
                std::thread::Builder::new()
                    .name(format!("keeper-{cpu}"))
                    .spawn(move || keep(cpu, &stop))
                    .ok()
            })
            .collect();
        Keepers { stop, threads }
    }
}

impl Drop for Keepers {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// The keeper of `cpu`: pinned there at the idle policy, spinning until `stop`.
fn keep(cpu: usize, stop: &AtomicBool) {
    // SAFETY: an all-zero cpu_set_t is an empty set; cpu came from the allowed set (below
    // CPU_SETSIZE); pid 0 is the calling thread.
    let pinned = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set) == 0
    };
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: pid 0 is the calling thread; lowering one's own policy needs no privilege.
    let idle = unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) } == 0;
    if !(pinned && idle) {
        // A keeper that could compete with the participants must not run.
        return;
    }
    while !stop.load(Ordering::Relaxed) {
        for _ in 0..64 {
            std::hint::spin_loop();
        }
    }
}

/// The CPUs the launcher may run on.
fn allowed_cpus() -> Vec<usize> {
    // SAFETY: an all-zero cpu_set_t is a valid out-parameter of its size; pid 0 is the caller.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    if unsafe { libc::sched_getaffinity(0, size_of::<libc::cpu_set_t>(), &mut set) } != 0 {
        return Vec::new();
    }
    // SAFETY: CPU_ISSET reads the set filled above, for indices below CPU_SETSIZE.
    (0..libc::CPU_SETSIZE as usize)
        .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
        .collect()
}
