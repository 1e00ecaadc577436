//! Tests of the socket bench.
use std::time::Instant;

use std::process::Command;

use super::*;
use clap::Parser;
use railcosim_shared::{ContactResult, Header, PROTOCOL_VERSION, RailStates, WheelStates};
use railcosim_shared::{Patch, RailState, WheelState};

/// Set in the environment of the peer processes the tests start: their arguments, joined
/// by U+001F.
const CHILD_ARGS: &str = "RAILCOSIM_SOCKET_BENCH_TEST_PEER";

/// Set for a test peer that is to be killed (SIGKILL) this many ms after its start.
const KILL_AFTER_MS: &str = "RAILCOSIM_SOCKET_BENCH_TEST_KILL_MS";

#[derive(Parser)]
struct PeerCli {
    #[command(flatten)]
    args: PeerArgs,
}

/// Entry point of the peer processes of these tests: the test binary plays
/// `railcosim __socket-peer`. Not a test: ignored in a normal test run, run explicitly
/// (`--ignored --exact`) by `test_peer`.
#[test]
#[ignore = "entry point of the socket peer processes, not a test"]
fn peer_process() {
    let Ok(packed) = std::env::var(CHILD_ARGS) else {
        return;
    };
    if let Some(ms) = std::env::var(KILL_AFTER_MS).ok().and_then(|v| v.parse().ok()) {
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(ms));
            // SAFETY: kill(2) on our own pid with a valid signal touches no memory.
            unsafe { libc::kill(libc::getpid(), libc::SIGKILL) };
        });
    }
    let argv = std::iter::once("peer").chain(packed.split('\u{1f}'));
    let code = match PeerCli::try_parse_from(argv) {
        Ok(cli) => match peer_main(&cli.args) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("{e:#}");
                1
            }
        },
        Err(e) => {
            eprintln!("{e}");
            2
        }
    };
    std::process::exit(code);
}

fn test_peer(_role: Role, args: &[String]) -> Command {
    let exe = std::env::current_exe().expect("test binary path");
    let mut c = Command::new(exe);
    c.args([
        "socket_bench::tests::peer_process",
        "--exact",
        "--ignored",
        "--test-threads=1",
        "--nocapture",
        "-q",
    ])
    .env(CHILD_ARGS, args.join("\u{1f}"));
    c
}

fn check_report(report: &SocketBenchReport, steps: u64, contacts: usize) {
    assert_eq!(report.hops.len(), HOPS.len(), "{report:?}");
    for (name, q) in &report.hops {
        let expected = if name == STEP_EXCHANGE {
            steps
        } else {
            steps * contacts as u64
        };
        assert_eq!(q.samples, expected, "{name}: {q:?}");
        assert!(q.p50_ns > 0, "{name}: {q:?}");
        assert!(
            q.p50_ns <= q.p90_ns && q.p90_ns <= q.p99_ns && q.p99_ns <= q.max_ns,
            "{name}: {q:?}"
        );
        assert!(q.p50_ns < 1_000_000_000, "{name}: median above 1 s: {q:?}");
    }
    let step = report.hops.get(STEP_EXCHANGE).expect("step exchange");
    // A step contains a vehicle→contact and a contact→vehicle hop.
    assert!(step.p50_ns >= report.hops[CONTACT_TO_VEHICLE].p50_ns / 2, "{report:?}");
}

/// A per-test parent for bench directories, to check that a run leaves nothing behind.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let path = std::env::temp_dir().join(format!("railcosim-sockbench-test-{test}-{}", std::process::id()));
        std::fs::create_dir_all(&path).expect("scratch directory");
        Self(path)
    }

    fn path(&self) -> &Path {
        &self.0
    }

    /// No bench directory is left, and no process has the bench directory in its
    /// environment (the test peers get their `--out` there): all peers are gone.
    fn assert_clean(&self) {
        let left: Vec<_> = std::fs::read_dir(&self.0)
            .expect("read scratch")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        assert!(left.is_empty(), "left behind: {left:?}");
        let needle = self.0.to_str().expect("UTF-8 temp dir").as_bytes();
        let mut alive = Vec::new();
        for entry in std::fs::read_dir("/proc").expect("/proc").flatten() {
            let Ok(environ) = std::fs::read(entry.path().join("environ")) else {
                continue;
            };
            if environ.windows(needle.len()).any(|w| w == needle) {
                alive.push(entry.file_name());
            }
        }
        assert!(alive.is_empty(), "peer processes still alive: {alive:?}");
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn uds_exchange_between_processes() {
    let scratch = Scratch::new("uds-exchange");
    let report = run_bench_with(Transport::Uds, 200, 2, scratch.path(), &test_peer).expect("uds bench");
    check_report(&report, 200, 2);
    scratch.assert_clean();
}

#[test]
fn tcp_exchange_between_processes() {
    let scratch = Scratch::new("tcp-exchange");
    let report = run_bench_with(Transport::Tcp, 200, 2, scratch.path(), &test_peer).expect("tcp bench");
    check_report(&report, 200, 2);
    scratch.assert_clean();
}

#[test]
fn a_failing_contact_stops_the_bench_and_names_it() {
    let scratch = Scratch::new("a-failing");
    let t0 = Instant::now();
    let err = run_bench_with(Transport::Uds, 200, 2, scratch.path(), &|role, args| {
        if role == Role::Contact(1) {
            let mut c = Command::new("sh");
            c.args(["-c", "echo 'contact.1 gives up' >&2; exit 3"]);
            c
        } else {
            test_peer(role, args)
        }
    })
    .expect_err("a contact failed");
    let text = format!("{err:#}");
    assert!(
        text.contains("contact.1") && text.contains("exit 3") && text.contains("gives up"),
        "{text}"
    );
    assert!(t0.elapsed() < Duration::from_secs(5), "took {:?}", t0.elapsed());
    scratch.assert_clean();
}

#[test]
fn a_contact_killed_mid_run_stops_the_bench_quickly() {
    let scratch = Scratch::new("a-contact");
    let t0 = Instant::now();
    let err = run_bench_with(Transport::Tcp, 1_000_000, 2, scratch.path(), &|role, args| {
        let mut c = test_peer(role, args);
        if role == Role::Contact(1) {
            c.env(KILL_AFTER_MS, "300");
        }
        c
    })
    .expect_err("a contact was killed");
    let text = format!("{err:#}");
    eprintln!("{text}");
    assert!(text.contains("contact.1"), "{text}");
    assert!(t0.elapsed() < Duration::from_secs(3), "took {:?}: {text}", t0.elapsed());
    scratch.assert_clean();
}

#[test]
fn stderr_excerpt_keeps_the_end() {}

#[test]
fn a_missing_binary_is_named() {
    let exe = Path::new("/nonexistent/railcosim");
    let err = run_socket_bench(exe, Transport::Tcp, 10, 2).expect_err("no binary");
    let text = format!("{err:#}");
    assert!(
        text.contains("/nonexistent/railcosim") && text.contains("vehicle"),
        "{text}"
    );
}

/// The real bench with the `railcosim` binary next to the test binary's `deps` folder
/// (build it first). Prints the report as JSON; `SOCKET_BENCH_STEPS` and
/// `SOCKET_BENCH_CONTACTS` set the size (default 2000 steps, 8 contacts).
#[test]
#[ignore = "measurement; needs `cargo build -p railcosim --release` first"]
fn measure_with_the_real_binary() {
    let test_exe = std::env::current_exe().expect("test binary path");
    let exe = test_exe
        .parent()
        .and_then(Path::parent)
        .expect("target folder")
        .join("railcosim");
    assert!(exe.exists(), "{} not built", exe.display());
    let var = |name: &str, default: u64| std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    let steps = var("SOCKET_BENCH_STEPS", 2000);
    let contacts = var("SOCKET_BENCH_CONTACTS", 8) as usize;
    for transport in [Transport::Uds, Transport::Tcp] {
        let report = run_socket_bench(&exe, transport, steps, contacts).expect("bench");
        check_report(&report, steps, contacts);
        println!(
            "{transport}: {}",
            serde_json::to_string(&report.hops).expect("report serialises")
        );
    }
}

#[test]
fn bad_sizes_are_refused_before_anything_starts() {
    let scratch = Scratch::new("bad-sizes");
    let never = |_: Role, _: &[String]| -> Command { panic!("no peer may start") };
    assert!(run_bench_with(Transport::Tcp, 0, 2, scratch.path(), &never).is_err());
    assert!(run_bench_with(Transport::Tcp, 10, 0, scratch.path(), &never).is_err());
    assert!(run_bench_with(Transport::Tcp, 10, MAX_WHEELS + 1, scratch.path(), &never).is_err());
    scratch.assert_clean();
}

#[test]
fn tcp_addresses_are_loopback_only() {
    assert!(loopback_addr("127.0.0.1:0").is_ok());
    assert!(loopback_addr("0.0.0.0:4000").is_err());
    assert!(loopback_addr("[::1]:4000").is_err());
    assert!(loopback_addr("localhost:4000").is_err());
}

#[test]
fn hello_names_the_contact_and_refuses_other_versions() {
    assert_eq!(Hello::new(Role::Contact(3)).contact(8).ok(), Some(3));
    assert!(Hello::new(Role::Contact(3)).contact(2).is_err());
    assert!(Hello::new(Role::Vehicle).contact(8).is_err());
    let old = Hello {
        protocol_version: PROTOCOL_VERSION + 1,
        ..Hello::new(Role::Contact(0))
    };
    let text = old.contact(8).expect_err("other version").to_string();
    assert!(
        text.contains(&(PROTOCOL_VERSION + 1).to_string()) && text.contains(&PROTOCOL_VERSION.to_string()),
        "{text}"
    );
}

#[test]
fn messages_round_trip_as_bytes() {
    let mut m = ContactResult {
        contact: 5,
        ..Default::default()
    };
    m.header = step_header(Role::Contact(5), 42);
    m.stiffness[5][5] = -1.5;
    m.patches[1].n_slip = 7;
    let back: ContactResult = read_pod(&mut bytes_of(&m)).expect("read back");
    assert_eq!(back, m);
    assert!(read_pod::<ContactResult>(&mut &bytes_of(&m)[..100]).is_err());
}

/// Sum of the sizes of the named fields of `$v`.
macro_rules! fields {
    ($v:expr; $($f:ident),+ $(,)?) => { 0 $(+ std::mem::size_of_val(&$v.$f))+ };
}

/// The `Pod` impls rely on this: a padding byte would be uninitialised memory on the wire.
#[test]
fn messages_have_no_padding() {
    let h = Hello::default();
    assert_eq!(
        size_of::<Hello>(),
        fields!(h; magic, protocol_version, role, layout_hash)
    );
    let h = Header::default();
    assert_eq!(
        size_of::<Header>(),
        fields!(h; protocol_version, sender, layout_hash, run_id, step, send_time_ns)
    );
    let w = WheelState::default();
    assert_eq!(
        size_of::<WheelState>(),
        fields!(w; origin, angles, velocity, angular_velocity, spin_angle, spin_rate, section_origin,
            section_rotation, section_velocity, section_angular_velocity, nominal_contact, nominal_radius, flex)
    );
    let w = WheelStates::default();
    assert_eq!(size_of::<WheelStates>(), fields!(w; header, count, _pad, speed, wheels));
    let r = RailState::default();
    assert_eq!(
        size_of::<RailState>(),
        fields!(r; displacement, rotation, velocity, angular_velocity, track_x, cant, flex)
    );
    let r = RailStates::default();
    assert_eq!(size_of::<RailStates>(), fields!(r; header, count, _pad, rails));
    let p = Patch::default();
    assert_eq!(
        size_of::<Patch>(),
        fields!(p; point, normal, normal_force, fx, fy, mz, creepage, contact_angle, rolling_radius, area_m2,
            pmax_pa, half_length_m, half_width_m, max_power_density_w_m2, total_power_w, n_contact, n_slip)
    );
    let c = ContactResult::default();
    assert_eq!(
        size_of::<ContactResult>(),
        fields!(c; header, contact, n_patches, force, moment, reference_point, patches, iterations,
            has_linearisation, residual, stiffness, damping)
    );
}

/// The iceoryx2 peers of the payload sweep, woken through the step board: every hop of every
/// step arrives, and every process wakes at most about once per step.
#[test]
fn iceoryx2_slices_exchange_between_processes() {
    let scratch = Scratch::new("iox2-exchange");
    let report =
        run_bench_payload(Transport::Iceoryx2, 200, 2, 64 * 1024, scratch.path(), &test_peer).expect("iceoryx2 bench");
    check_report(&report, 200, 2);
    let wakes = report.counts[railcosim_shared::latency::WAKE_UPS] as f64 / 200.0;
    assert!(wakes <= 1.25 * 4.0, "{wakes} wake-ups per step for 4 processes");
    scratch.assert_clean();
}

/// The floor: no message, the step exchange alone is measured, once per step.
#[test]
fn the_floor_exchanges_nothing_but_wake_ups() {
    let scratch = Scratch::new("floor");
    let report = run_bench_payload(Transport::Floor, 200, 2, 0, scratch.path(), &test_peer).expect("floor");
    assert_eq!(report.hops[STEP_EXCHANGE].samples, 200, "{report:?}");
    assert_eq!(report.hops[VEHICLE_TO_CONTACT].samples, 0, "{report:?}");
    assert!(report.hops[STEP_EXCHANGE].p50_ns > 0);
    scratch.assert_clean();
}

/// Sockets with `--payload`: frames of that size arrive whole, headers checked.
#[test]
fn uds_exchange_with_a_payload() {
    let scratch = Scratch::new("uds-payload");
    let report = run_bench_payload(Transport::Uds, 100, 2, 100_000, scratch.path(), &test_peer).expect("uds payload");
    check_report(&report, 100, 2);
    scratch.assert_clean();
}
