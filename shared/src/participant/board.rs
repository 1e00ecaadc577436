//! The step board of a run: a few words of POSIX shared memory that decide who rings whom,
//! and the futex words the participants sleep on (docs/coupling.md).
//!
//! # Contract
//! The launcher creates the board (`/dev/shm/<name>`, [`Board::create`]) before it starts the
//! participants and names it in `RAILCOSIM_BOARD`; every participant maps it
//! ([`Board::open`]); the launcher unlinks the name once all are Ready (the mappings stay) and
//! again at the end of the run. The board carries no data: the messages stay in iceoryx2.
//!
//! # The wake pattern (every participant wakes at most once per step)
//! - **States complete.** The vehicle (slot 0) and the track (slot 1) each store the step of
//!   the states they have just published in `last_state_step[slot]` and then load the other
//!   slot; the one that finds the other at the same step has completed the pair and rings the
//!   contacts. Both stores and loads are sequentially consistent, so of two publishers at the
//!   same instant at least one sees the other (both may ring: one wake-up, one extra look).
//! - **Results complete.** Every contact adds one to `results_count` after publishing its
//!   result; the one whose addition makes the count a multiple of N rings vehicle and track.
//!   A contact publishes step n only after both states of n, which need all results of n − 1,
//!   so the counts of two steps never mix.
//!
//! # The bell (an event count on a futex word)
//! Contacts sleep on the word `states`, vehicle and track on `results`. Ringing is
//! `word += 1`, then `FUTEX_WAKE` (all sleepers) only if `sleepers[word] > 0`. A waiter reads
//! the word *before* it looks at its subscribers, registers as a sleeper and calls
//! `FUTEX_WAIT(word, seen)`, which returns at once if the word moved since: a ring between the
//! look and the sleep is never lost (the kernel compares the word under its hash-bucket lock).
//! The launcher rings both words after every control message.
//!
//! # Control messages
//! The launcher adds one to `control` after every control message it sends (Settle, Start,
//! Stop), before it rings. A participant reads its iceoryx2 control subscriber only when the
//! word has moved since its last read ([`Board::control_seq`]): an atomic load per step
//! instead of two `receive` calls. The message is delivered before the word moves, so a
//! participant that sees the new value finds the message.

use std::ffi::CString;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::Duration;

use crate::error::SdkError;

/// Identifies a board mapping ("railbod1").
const BOARD_MAGIC: u64 = 0x7261_696c_626f_6431;
/// Version 2: the `control` word.
const BOARD_VERSION: u32 = 2;

/// Count name of the CPU time (user + system, ns) a process spent during the steps, summed
/// over the processes like `latency::WAKE_UPS`.
pub const CPU_NS: &str = "cpu ns";

/// One cache line per word, so that the two groups of sleepers do not share a line.
#[repr(C, align(64))]
struct Line<T>(T);

#[repr(C)]
struct Layout {
    magic: u64,
    version: u32,
    contacts: u32,
    /// Futex word of the contacts (rung when the states of a step are complete).
    states: Line<AtomicU32>,
    /// Futex word of vehicle and track (rung when the results of a step are complete).
    results: Line<AtomicU32>,
    states_sleepers: Line<AtomicU32>,
    results_sleepers: Line<AtomicU32>,
    /// The step of the last states published by the vehicle (0) and the track (1), + 1 (0: none).
    last_state_step: [Line<AtomicU64>; 2],
    /// Results published so far (all steps, settle exchanges included).
    results_count: Line<AtomicU64>,
    /// Processes that have mapped the board and are ready (used by `bench coupling`'s peers).
    arrived: Line<AtomicU32>,
    /// Control messages the launcher has sent (module docs, "Control messages").
    control: Line<AtomicU32>,
    /// The step of every contact's last result, + 1 (0: none yet): the launcher's view of
    /// progress, so that it needs no subscriber on the step messages.
    last_result_step: [AtomicU64; crate::protocol::MAX_WHEELS],
}

/// Which futex word a participant sleeps on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Word {
    /// The contacts' word.
    States,
    /// Vehicle's and track's word.
    Results,
}

/// How a wait on the board ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waited {
    /// The word had moved already: no sleep.
    Moved,
    /// Slept and was woken.
    Woken,
    /// Slept for the whole timeout (the safety net).
    TimedOut,
}

/// A mapping of the run's board.
pub struct Board {
    ptr: NonNull<Layout>,
    name: CString,
}

// SAFETY: the mapping is shared memory accessed only through atomics; the pointer stays valid
// for the life of the value (unmapped on drop).
unsafe impl Send for Board {}
unsafe impl Sync for Board {}

fn board_error(name: &str, what: &str) -> SdkError {
    SdkError::Board {
        name: name.to_string(),
        problem: format!("{what}: {}", std::io::Error::last_os_error()),
    }
}

impl Board {
    /// Creates the board `name` (a POSIX shm name, "/railcosim-…") for `contacts` contacts.
    pub fn create(name: &str, contacts: usize) -> Result<Self, SdkError> {
        let c = Self::cname(name)?;
        // SAFETY: c is a valid NUL-terminated string; the flags create a new object or fail.
        let fd = unsafe { libc::shm_open(c.as_ptr(), libc::O_RDWR | libc::O_CREAT | libc::O_EXCL, 0o600) };
        if fd < 0 {
            return Err(board_error(name, "shm_open (create)"));
        }
        let len = size_of::<Layout>();
        // SAFETY: fd is the descriptor just opened.
        if unsafe { libc::ftruncate(fd, len as libc::off_t) } != 0 {
            let e = board_error(name, "ftruncate");
            // SAFETY: as above; the name was created by this call.
            unsafe {
                libc::close(fd);
                libc::shm_unlink(c.as_ptr());
            }
            return Err(e);
        }
        let board = Self::map(fd, name, c)?;
        // The object is zero-filled by ftruncate; the header is written before anyone opens it
        // (the launcher creates the board before it starts the participants).
        // SAFETY: nobody else maps the board yet; the header fields are plain data.
        unsafe {
            let p = board.ptr.as_ptr();
            (*p).magic = BOARD_MAGIC;
            (*p).version = BOARD_VERSION;
            (*p).contacts = contacts as u32;
        }
        Ok(board)
    }

    /// Maps the existing board `name` and checks that it is a board for `contacts` contacts.
    pub fn open(name: &str, contacts: usize) -> Result<Self, SdkError> {
        let c = Self::cname(name)?;
        // SAFETY: c is a valid NUL-terminated string.
        let fd = unsafe { libc::shm_open(c.as_ptr(), libc::O_RDWR, 0) };
        if fd < 0 {
            return Err(board_error(name, "shm_open"));
        }
        // SAFETY: an all-zero stat is a valid value of this plain C struct.
        let mut st: libc::stat = unsafe { std::mem::zeroed() };
        // SAFETY: fd is open, st is a valid out-parameter.
        if unsafe { libc::fstat(fd, &mut st) } != 0 || (st.st_size as usize) < size_of::<Layout>() {
            // SAFETY: fd is open.
            unsafe { libc::close(fd) };
            return Err(SdkError::Board {
                name: name.to_string(),
                problem: format!("{} bytes, expected {}", st.st_size, size_of::<Layout>()),
            });
        }
        let board = Self::map(fd, name, c)?;
        let l = board.layout();
        if l.magic != BOARD_MAGIC || l.version != BOARD_VERSION || l.contacts as usize != contacts {
            return Err(SdkError::Board {
                name: name.to_string(),
                problem: format!(
                    "magic {:016x} version {} for {} contacts, expected {BOARD_MAGIC:016x} version {BOARD_VERSION} for {contacts}",
                    l.magic, l.version, l.contacts
                ),
            });
        }
        Ok(board)
    }

    fn cname(name: &str) -> Result<CString, SdkError> {
        if !name.starts_with('/') || name[1..].contains('/') || name.len() > 250 {
            return Err(SdkError::Board {
                name: name.to_string(),
                problem: "expected a POSIX shared-memory name \"/NAME\" (no other '/', at most 250 bytes)".into(),
            });
        }
        CString::new(name).map_err(|_| SdkError::Board {
            name: name.to_string(),
            problem: "contains a NUL byte".into(),
        })
    }

    fn map(fd: libc::c_int, name: &str, c: CString) -> Result<Self, SdkError> {
        // SAFETY: a fresh shared read-write mapping of the object behind fd; the descriptor is
        // closed afterwards (the mapping keeps the object).
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                size_of::<Layout>(),
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        let e = board_error(name, "mmap");
        // SAFETY: fd is open.
        unsafe { libc::close(fd) };
        if p == libc::MAP_FAILED {
            return Err(e);
        }
        Ok(Self {
            ptr: NonNull::new(p.cast()).ok_or(e)?,
            name: c,
        })
    }

    fn layout(&self) -> &Layout {
        // SAFETY: the mapping is at least size_of::<Layout>() bytes, page-aligned, and lives as
        // long as self; the shared fields are atomics.
        unsafe { self.ptr.as_ref() }
    }

    /// Removes the name (the mappings stay valid); a name already gone is no error.
    pub fn unlink(&self) {
        // SAFETY: a valid NUL-terminated string.
        unsafe { libc::shm_unlink(self.name.as_ptr()) };
    }

    /// Removes the board `name` if it exists (stale boards of dead launchers).
    pub fn remove(name: &str) -> bool {
        let Ok(c) = Self::cname(name) else { return false };
        // SAFETY: a valid NUL-terminated string.
        unsafe { libc::shm_unlink(c.as_ptr()) == 0 }
    }

    /// Vehicle (`slot` 0) or track (1) has published its states of `step`: true if that
    /// completes the pair (the caller rings the contacts).
    pub fn states_published(&self, slot: usize, step: u64) -> bool {
        let l = self.layout();
        l.last_state_step[slot & 1]
            .0
            .store(step.wrapping_add(1), Ordering::SeqCst);
        l.last_state_step[(slot & 1) ^ 1].0.load(Ordering::SeqCst) == step.wrapping_add(1)
    }

    /// Contact `contact` has published its result of `step`: true if that completes the
    /// step's set.
    pub fn result_published(&self, contact: usize, step: u64) -> bool {
        let l = self.layout();
        if let Some(s) = l.last_result_step.get(contact) {
            s.store(step.wrapping_add(1), Ordering::Relaxed);
        }
        let n = l.contacts.max(1) as u64;
        (l.results_count.0.fetch_add(1, Ordering::SeqCst) + 1).is_multiple_of(n)
    }

    /// The step of the last states of vehicle (`slot` 0) or track (1), + 1 (0: none yet).
    pub fn states_step(&self, slot: usize) -> u64 {
        self.layout().last_state_step[slot & 1].0.load(Ordering::SeqCst)
    }

    /// The last step published by `role`, if any (the launcher's progress watch).
    pub fn last_step(&self, role: crate::Role) -> Option<u64> {
        let l = self.layout();
        let v = match role {
            crate::Role::Vehicle => l.last_state_step[0].0.load(Ordering::Relaxed),
            crate::Role::Track => l.last_state_step[1].0.load(Ordering::Relaxed),
            crate::Role::Contact(i) => l.last_result_step.get(i as usize)?.load(Ordering::Relaxed),
        };
        v.checked_sub(1)
    }

    /// Results published so far.
    pub fn results_count(&self) -> u64 {
        self.layout().results_count.0.load(Ordering::SeqCst)
    }

    /// Says that this process is ready; returns how many are.
    pub fn arrive(&self) -> u32 {
        self.layout().arrived.0.fetch_add(1, Ordering::SeqCst) + 1
    }

    /// How many processes said they are ready.
    pub fn arrived(&self) -> u32 {
        self.layout().arrived.0.load(Ordering::SeqCst)
    }

    /// The launcher has sent a control message (call after the send, before ringing).
    pub fn control_sent(&self) {
        self.layout().control.0.fetch_add(1, Ordering::SeqCst);
    }

    /// Control messages sent so far: a participant reads its control subscriber only when
    /// this moved since its last read.
    pub fn control_seq(&self) -> u32 {
        self.layout().control.0.load(Ordering::SeqCst)
    }

    fn word(&self, w: Word) -> (&AtomicU32, &AtomicU32) {
        let l = self.layout();
        match w {
            Word::States => (&l.states.0, &l.states_sleepers.0),
            Word::Results => (&l.results.0, &l.results_sleepers.0),
        }
    }

    /// The current value of a word, read before looking at the subscribers.
    pub fn seen(&self, w: Word) -> u32 {
        self.word(w).0.load(Ordering::SeqCst)
    }

    /// Rings a word: every sleeper on it wakes (one syscall, and none if nobody sleeps).
    pub fn ring(&self, w: Word) {
        let (word, sleepers) = self.word(w);
        word.fetch_add(1, Ordering::SeqCst);
        if sleepers.load(Ordering::SeqCst) > 0 {
            futex_wake(word);
        }
    }

    /// Sleeps on a word unless it moved since `seen`, at most `timeout`.
    pub fn wait(&self, w: Word, seen: u32, timeout: Duration) -> Waited {
        let (word, sleepers) = self.word(w);
        sleepers.fetch_add(1, Ordering::SeqCst);
        let r = futex_wait(word, seen, timeout);
        sleepers.fetch_sub(1, Ordering::SeqCst);
        r
    }
}

impl Drop for Board {
    fn drop(&mut self) {
        // SAFETY: the mapping of size_of::<Layout>() bytes made in `map`.
        unsafe { libc::munmap(self.ptr.as_ptr().cast(), size_of::<Layout>()) };
    }
}

/// `FUTEX_WAKE` of every waiter on `word` (shared, not private: the word is in shm).
pub fn futex_wake(word: &AtomicU32) {
    // SAFETY: the futex syscall on a valid, aligned u32 in memory that lives during the call.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAKE,
            i32::MAX,
            std::ptr::null::<libc::timespec>(),
        );
    }
}

/// `FUTEX_WAIT` on `word` while it holds `seen`, at most `timeout`.
pub fn futex_wait(word: &AtomicU32, seen: u32, timeout: Duration) -> Waited {
    let ts = libc::timespec {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: as in futex_wake; ts is a valid relative timeout.
    let rc = unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAIT,
            seen,
            &ts as *const libc::timespec,
        )
    };
    if rc == 0 {
        return Waited::Woken;
    }
    match std::io::Error::last_os_error().raw_os_error() {
        Some(libc::ETIMEDOUT) => Waited::TimedOut,
        Some(libc::EAGAIN) => Waited::Moved,
        // EINTR: a signal; the caller looks again.
        _ => Waited::Woken,
    }
}

/// Voluntary context switches of the calling thread so far (the kernel's count of the times
/// it went to sleep): the wake-ups of a participant, measured by the OS.
pub fn voluntary_switches() -> u64 {
    thread_usage().0
}

/// CPU time (user + system) of the calling thread so far, ns.
pub fn cpu_time_ns() -> u64 {
    thread_usage().1
}

/// The calling thread's voluntary context switches and CPU time (ns); zeros if the kernel
/// refuses `getrusage`.
fn thread_usage() -> (u64, u64) {
    // SAFETY: an all-zero rusage is a valid value of this plain C struct.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: ru is a valid out-parameter.
    if unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut ru) } != 0 {
        return (0, 0);
    }
    let ns = |t: libc::timeval| t.tv_sec as u64 * 1_000_000_000 + t.tv_usec as u64 * 1000;
    (ru.ru_nvcsw as u64, ns(ru.ru_utime) + ns(ru.ru_stime))
}

/// Counts of one process during the steps: wake-ups (voluntary context switches) and CPU
/// time, from [`Usage::start`] to [`Usage::record`].
#[derive(Debug, Clone, Copy)]
pub struct Usage {
    switches: u64,
    cpu_ns: u64,
}

impl Usage {
    pub fn start() -> Self {
        let (switches, cpu_ns) = thread_usage();
        Self { switches, cpu_ns }
    }

    /// Records `latency::WAKE_UPS` and [`CPU_NS`] since [`Usage::start`] into `rec`.
    pub fn record(&self, rec: &mut crate::latency::LatencyRecorder) {
        let (switches, cpu_ns) = thread_usage();
        rec.count(crate::latency::WAKE_UPS, switches.saturating_sub(self.switches));
        rec.count(CPU_NS, cpu_ns.saturating_sub(self.cpu_ns));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::time::Instant;

    fn name(tag: &str) -> String {
        format!(
            "/railcosim-test-{tag}-{}-{:x}",
            std::process::id(),
            crate::protocol::monotonic_ns()
        )
    }

    #[test]
    fn the_second_publisher_of_a_step_completes_the_states() {
        let n = name("states");
        let b = Board::create(&n, 2).expect("board");
        let o = Board::open(&n, 2).expect("open");
        b.unlink();
        // The last settle exchange (5): the vehicle first, then the track completes it.
        assert!(!b.states_published(0, 5));
        assert!(o.states_published(1, 5));
        // The track answers once more (6) after the settle phase; then step 0 of the run,
        // whichever comes first.
        assert!(!o.states_published(1, 6));
        assert!(!b.states_published(0, 0));
        assert!(o.states_published(1, 0));
        assert!(!o.states_published(1, 1));
        assert!(b.states_published(0, 1));
        // Results: every second one completes a set of two contacts.
        assert!(!b.result_published(0, 0));
        assert!(o.result_published(1, 0));
        assert!(!o.result_published(1, 1));
        assert!(b.result_published(0, 1));
        assert_eq!(b.last_step(crate::Role::Contact(1)), Some(1));
        assert_eq!(b.last_step(crate::Role::Vehicle), Some(1));
        assert_eq!(b.last_step(crate::Role::Contact(5)), None);
    }

    /// The launcher's control count is seen by every mapping, and only a send moves it.
    #[test]
    fn a_control_message_moves_the_count_every_participant_sees() {
        let n = name("control");
        let launcher = Board::create(&n, 2).expect("board");
        let participant = Board::open(&n, 2).expect("open");
        launcher.unlink();
        let before = participant.control_seq();
        assert_eq!(participant.control_seq(), before);
        launcher.control_sent();
        assert_eq!(participant.control_seq(), before.wrapping_add(1));
        launcher.ring(Word::States);
        assert_eq!(
            participant.control_seq(),
            before.wrapping_add(1),
            "a ring is no control message"
        );
    }

    #[test]
    fn opening_a_board_for_another_count_of_contacts_is_refused() {
        let n = name("count");
        let b = Board::create(&n, 8).expect("board");
        let e = Board::open(&n, 2).err().expect("refused");
        b.unlink();
        assert!(e.to_string().contains(&n), "{e}");
        assert!(Board::open("no-slash", 2).is_err());
    }

    /// A ring between the look at the subscribers and the sleep is not lost: the wait
    /// returns at once; a ring while asleep wakes the sleeper long before the timeout.
    #[test]
    fn a_ring_is_never_lost() {
        let n = name("ring");
        let b = Arc::new(Board::create(&n, 1).expect("board"));
        b.unlink();
        let seen = b.seen(Word::States);
        b.ring(Word::States);
        assert_eq!(b.wait(Word::States, seen, Duration::from_secs(5)), Waited::Moved);
        let seen = b.seen(Word::States);
        let ringer = b.clone();
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            ringer.ring(Word::States);
        });
        let t0 = Instant::now();
        let mut woken = false;
        while t0.elapsed() < Duration::from_secs(5) {
            match b.wait(Word::States, seen, Duration::from_secs(5)) {
                Waited::TimedOut => break,
                _ => {
                    if b.seen(Word::States) != seen {
                        woken = true;
                        break;
                    }
                }
            }
        }
        t.join().expect("ringer");
        assert!(woken);
        assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
        let seen = b.seen(Word::Results);
        assert_eq!(b.wait(Word::Results, seen, Duration::from_millis(20)), Waited::TimedOut);
    }
}
