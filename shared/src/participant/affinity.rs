//! CPU affinity of the processes of a run (opt-in, environment variable `RAILCOSIM_PIN`).
//!
//! # Contract
//! `RAILCOSIM_PIN` unset, empty or `0`: nothing is pinned (the kernel's scheduler places the
//! processes). `1` or `auto`: every process pins itself to one CPU of the set it is allowed
//! to run on (`sched_getaffinity`), by its role, so that the set is spread evenly and nobody
//! migrates:
//!
//! | role | CPU (index into the allowed set of k CPUs) |
//! |---|---|
//! | vehicle | 0 |
//! | track | 1 mod k |
//! | contact i (wheelset i / 2, side i mod 2) | (i / 2 + i mod 2) mod k |
//!
//! On 2 CPUs that is the vehicle with contacts 0, 3, 4, 7 on the first, the track with 1, 2,
//! 5, 6 on the second: each CPU has two left and two right wheels, one of each of the leading
//! wheelset (a hunting coach loads the flange of one side at a time, and the flange contact
//! costs the most; all left wheels on one CPU would give it the flanges of half a cycle).
//! Every participant built on the SDK pins itself when it opens its link
//! (the launcher passes its environment on); `bench coupling --pin` sets it for every
//! transport it measures (docs/coupling.md has the figures). Any other value is an error
//! naming the variable.

use crate::error::SdkError;
use crate::role::Role;

/// The environment variable that asks for pinning.
pub const PIN_ENV: &str = "RAILCOSIM_PIN";

/// Whether `RAILCOSIM_PIN` asks for pinning.
pub fn pin_requested() -> Result<bool, SdkError> {
    match std::env::var(PIN_ENV) {
        Err(_) => Ok(false),
        Ok(v) => match v.as_str() {
            "" | "0" => Ok(false),
            "1" | "auto" => Ok(true),
            other => Err(SdkError::Env {
                var: PIN_ENV,
                problem: format!("'{other}': expected 0 or empty (no pinning), 1 or auto (one CPU per role)"),
            }),
        },
    }
}

/// The index into the allowed CPUs of `role` with `k` of them (module docs).
pub fn cpu_index(role: Role, k: usize) -> usize {
    let k = k.max(1);
    match role {
        Role::Vehicle => 0,
        Role::Track => 1 % k,
        Role::Contact(i) => (i as usize / 2 + i as usize % 2) % k,
    }
}

/// The CPUs the calling process may run on, in ascending order.
fn allowed_cpus() -> Result<Vec<usize>, SdkError> {
    // SAFETY: an all-zero cpu_set_t is an empty set; it is a valid out-parameter of its size.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: pid 0 is the calling thread; set is valid for size_of::<cpu_set_t>() bytes.
    if unsafe { libc::sched_getaffinity(0, size_of::<libc::cpu_set_t>(), &mut set) } != 0 {
        return Err(SdkError::Env {
            var: PIN_ENV,
            problem: format!("sched_getaffinity: {}", std::io::Error::last_os_error()),
        });
    }
    // SAFETY: CPU_ISSET reads the set filled above, for indices below CPU_SETSIZE.
    Ok((0..libc::CPU_SETSIZE as usize)
        .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
        .collect())
}

/// Pins the calling thread to `role`'s CPU if `RAILCOSIM_PIN` asks for it; returns the CPU.
pub fn pin_from_env(role: Role) -> Result<Option<usize>, SdkError> {
    if !pin_requested()? {
        return Ok(None);
    }
    let cpus = allowed_cpus()?;
    let Some(&cpu) = cpus.get(cpu_index(role, cpus.len())) else {
        return Ok(None);
    };
    // SAFETY: an all-zero cpu_set_t is an empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: cpu came from the allowed set, so it is below CPU_SETSIZE.
    unsafe { libc::CPU_SET(cpu, &mut set) };
    // SAFETY: pid 0 is the calling thread; set is a valid set of its size.
    if unsafe { libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set) } != 0 {
        return Err(SdkError::Env {
            var: PIN_ENV,
            problem: format!("sched_setaffinity to CPU {cpu}: {}", std::io::Error::last_os_error()),
        });
    }
    Ok(Some(cpu))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_cpus_take_five_processes_each() {
        let mut per_cpu = [0; 2];
        for role in Role::all(8) {
            per_cpu[cpu_index(role, 2)] += 1;
        }
        assert_eq!(per_cpu, [5, 5]);
        assert_ne!(cpu_index(Role::Vehicle, 2), cpu_index(Role::Track, 2));
        // Two left (even) and two right (odd) wheels per CPU, the leading pair split.
        for cpu in 0..2 {
            let mine: Vec<u8> = (0..8).filter(|&i| cpu_index(Role::Contact(i), 2) == cpu).collect();
            assert_eq!(mine.iter().filter(|&&i| i % 2 == 0).count(), 2, "CPU {cpu}: {mine:?}");
            assert_eq!(mine.iter().filter(|&&i| i % 2 == 1).count(), 2, "CPU {cpu}: {mine:?}");
        }
        assert_ne!(cpu_index(Role::Contact(0), 2), cpu_index(Role::Contact(1), 2));
        assert_eq!(cpu_index(Role::Track, 1), 0);
    }
}
