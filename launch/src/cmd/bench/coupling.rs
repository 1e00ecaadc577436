//! `railcosim bench coupling`: the coupling protocol alone (docs/coupling.md). The process
//! set runs with null models (no physics) over iceoryx2 with each `run.transport` asked for,
//! then the same exchange runs over Unix domain sockets and TCP loopback, and the step exchange,
//! the per-hop latencies and the wake-ups per step (voluntary context switches of all
//! processes during the steps, / steps) are reported side by side. Every participant of every
//! transport waits alike: it looks for its data with yields for `--spin-us`, then sleeps
//! (`railcosim_shared::participant`, "Waiting"). `--floor` adds the same wake pattern on bare
//! futex words without any message, waiting in the same way, and prints every exchange as a
//! ratio to it; with a spin budget it also runs the floor sleeping at once (`floor-sleeping`:
//! what the wake-ups themselves cost);
//! `--payload-kb` repeats the exchange with messages of those sizes on every hop (iceoryx2
//! byte slices woken through the step board, UDS, TCP).

use std::collections::BTreeMap;

use anyhow::Context;
use clap::Args;
use railcosim_shared::ScenarioDoc;
use railcosim_shared::latency::{NET_RESCUES, Quantiles, WAKE_UPS};
use railcosim_shared::participant::Transport as Wake;
use railcosim_shared::participant::board::CPU_NS;
use serde::Serialize;

use crate::scenarios::Checked;
use crate::socket_bench::{Transport, run_peer_bench};

#[derive(Debug, Args)]
pub struct CouplingArgs {
    /// Macro steps per transport.
    #[arg(long, default_value_t = 20_000)]
    pub steps: u64,
    /// Number of contact processes (1..=8).
    #[arg(long, default_value_t = 8)]
    pub contacts: usize,
    /// How long every participant (every transport, the floor) looks for its data with yields
    /// before it blocks, µs (`RAILCOSIM_SPIN_US`; 0: block at once).
    #[arg(long, default_value_t = railcosim_shared::participant::DEFAULT_SPIN_US)]
    pub spin_us: u64,
    /// Skip the socket transports.
    #[arg(long)]
    pub iceoryx2_only: bool,
    /// The `run.transport` values of the iceoryx2 process set to measure, comma-separated
    /// (iceoryx2, iceoryx2-events-once, iceoryx2-events); the first is reported as "iceoryx2".
    #[arg(long, value_delimiter = ',', default_value = "iceoryx2,iceoryx2-events")]
    pub transports: Vec<String>,
    /// Also measure the floor: the same wake pattern on bare futexes, no message, waiting as the
    /// transports do (and, with a spin budget, once more sleeping at once: "floor-sleeping"); every step
    /// exchange is then also printed as a ratio to it.
    #[arg(long)]
    pub floor: bool,
    /// Also measure the floor's wake pattern woken by iceoryx2 events: the default IPC event
    /// (Unix datagram, "floor-datagram") and a service type with the semaphore event
    /// ("floor-semaphore").
    #[arg(long)]
    pub wake_mechanisms: bool,
    /// Payload sweep: message sizes in KiB (comma-separated, 1..=65536), the same exchange with
    /// messages of that size on every hop, for iceoryx2, UDS and TCP.
    #[arg(long, value_delimiter = ',')]
    pub payload_kb: Vec<usize>,
    /// Steps per transport and size of the payload sweep.
    #[arg(long, default_value_t = 500)]
    pub sweep_steps: u64,
    /// Plot the step exchange of every transport against its percentile into this directory
    /// (`coupling_step_exchange.png`, `.svg`), and with `--payload-kb` the p50 against the
    /// payload (`coupling_payload.png`, `.svg`, log axes)
    #[arg(long)]
    pub plot: Option<std::path::PathBuf>,
    /// Print the measured figures as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Pin every process of every transport to one CPU by its role (`RAILCOSIM_PIN=1`,
    /// `railcosim_shared::participant::affinity`).
    #[arg(long)]
    pub pin: bool,
    /// Also time the single iceoryx2 operations of a step in one thread (send_copy, receive
    /// with a copy or in place, an empty receive, update_connections), ns per call.
    #[arg(long)]
    pub ops: bool,
}

/// Latencies of one transport.
#[derive(Debug, Serialize)]
pub struct TransportReport {
    /// The full step exchange (vehicle: send of the wheel states to receipt of the last
    /// contact result).
    pub p50_ns: u64,
    pub p90_ns: u64,
    pub p99_ns: u64,
    pub max_ns: u64,
    pub samples: u64,
    /// Wake-ups of all processes per step (their voluntary context switches during the
    /// steps, as the kernel counts them, over the steps).
    pub wakes_per_step: Option<f64>,
    /// CPU time of all processes per step, µs (user + system during the steps, as the kernel
    /// counts it, over the steps). On 2 cores the step takes at least half of it.
    pub cpu_us_per_step: Option<f64>,
    /// Waits that the 1 ms safety net ended and that then found their data (wake-ups due
    /// that did not come), over all processes and steps.
    pub safety_net_rescues: Option<u64>,
    /// The iceoryx2 process set's `run.transport`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transport: Option<String>,
    pub hops: BTreeMap<String, Quantiles>,
    /// The step exchange against its percentile (percentile %, µs), for the plot.
    #[serde(skip)]
    pub step_curve: Vec<(f64, f64)>,
}

impl TransportReport {
    fn from_hops(
        hops: BTreeMap<String, Quantiles>,
        curves: &BTreeMap<String, Vec<(f64, f64)>>,
        counts: &BTreeMap<String, u64>,
        steps: u64,
    ) -> anyhow::Result<Self> {
        let step = *hops
            .get("step exchange")
            .context("no step-exchange histogram was recorded")?;
        // Hops with no sample (the floor has no messages) are left out.
        let hops: BTreeMap<String, Quantiles> = hops.into_iter().filter(|(_, q)| q.samples > 0).collect();
        Ok(Self {
            p50_ns: step.p50_ns,
            p90_ns: step.p90_ns,
            p99_ns: step.p99_ns,
            max_ns: step.max_ns,
            samples: step.samples,
            wakes_per_step: counts.get(WAKE_UPS).map(|&w| w as f64 / steps.max(1) as f64),
            cpu_us_per_step: counts.get(CPU_NS).map(|&c| c as f64 * 1e-3 / steps.max(1) as f64),
            safety_net_rescues: counts.get(NET_RESCUES).copied(),
            transport: None,
            hops,
            step_curve: curves.get("step exchange").cloned().unwrap_or_default(),
        })
    }
}

fn null_scenario(steps: u64, contacts: usize, transport: Wake) -> anyhow::Result<Checked> {
    let step = 1e-4;
    let text = format!(
        "name = \"bench-coupling\"\n[run]\nduration = {}\nstep = {step}\nstall_timeout = 5.0\ntransport = \"{transport}\"\n[vehicle]\nmodel = \"null\"\nwheels = {contacts}\n[track]\nmodel = \"fixed\"\n[contact]\nmodel = \"null\"\n",
        steps as f64 * step
    );
    Checked::new(ScenarioDoc::parse(&text, "builtin:bench-coupling")?, "bench-coupling")
}

/// Runs the iceoryx2 process set with null models and returns its hop quantiles.
pub fn iceoryx2_bench(
    steps: u64,
    contacts: usize,
    spin_us: u64,
    transport: Wake,
    pin: bool,
) -> anyhow::Result<TransportReport> {
    anyhow::ensure!(
        (1..=railcosim_shared::MAX_WHEELS).contains(&contacts),
        "--contacts must be in 1..=8, got {contacts}"
    );
    anyhow::ensure!(steps >= 10, "--steps must be >= 10, got {steps}");
    let checked = null_scenario(steps, contacts, transport)?;
    let dir = std::env::temp_dir().join(format!(
        "railcosim-bench-{}-{}",
        std::process::id(),
        rand::random::<u32>()
    ));
    let mut env = vec![(railcosim_shared::role::env::SPIN_US.to_string(), spin_us.to_string())];
    if pin {
        env.push((railcosim_shared::participant::affinity::PIN_ENV.to_string(), "1".into()));
    }
    let summary = crate::cmd::run::execute(&checked, &dir, &BTreeMap::new(), true, env);
    let _ = std::fs::remove_dir_all(&dir);
    let summary = summary?;
    if let Some(e) = summary.error {
        anyhow::bail!("iceoryx2 benchmark run failed: {e}");
    }
    let hops: BTreeMap<String, Quantiles> = summary
        .latency
        .into_iter()
        .filter(|(k, _)| !k.ends_with("compute"))
        .collect();
    let mut r = TransportReport::from_hops(hops, &summary.latency_curves, &summary.counts, steps)?;
    r.transport = Some(summary.transport);
    Ok(r)
}

fn print_table(name: &str, r: &TransportReport) {
    let wakes = r.wakes_per_step.map_or("-".into(), |w| format!("{w:.1}"));
    let net = r.safety_net_rescues.map_or("-".into(), |n| n.to_string());
    let cpu = r.cpu_us_per_step.map_or("-".into(), |c| format!("{c:.1}"));
    eprintln!("{name}: {wakes} wake-ups per step, {cpu} µs CPU per step, {net} waits rescued by the safety net");
    crate::cmd::run::print_latency_table(&r.hops);
}

/// p50 and p99 of one transport at one payload.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SweepPoint {
    pub p50_ns: u64,
    pub p99_ns: u64,
}

/// One payload size of the sweep.
#[derive(Debug, Serialize)]
pub struct SweepRow {
    pub payload_kb: usize,
    pub iceoryx2: SweepPoint,
    pub uds: SweepPoint,
    pub tcp: SweepPoint,
}

/// Everything `bench coupling --json` prints.
#[derive(Debug, Serialize)]
pub struct CouplingReport {
    /// Per transport: "iceoryx2" (the first of `--transports`), the other iceoryx2 transports
    /// by their `run.transport` name, "uds", "tcp", and "floor" with `--floor`.
    #[serde(flatten)]
    pub transports: BTreeMap<String, TransportReport>,
    /// Step exchange p50 of every transport over the floor's.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub ratio_to_floor: BTreeMap<String, f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub payload_sweep: Vec<SweepRow>,
    /// `--ops`: the single iceoryx2 operations, ns per call.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub iceoryx2_ops: Vec<crate::socket_bench::OpCost>,
    /// The machine measured on (CPU, CPUs, the idle state of a virtual machine's CPUs).
    pub machine: super::machine::Machine,
}

fn peer_report(
    exe: &std::path::Path,
    t: Transport,
    steps: u64,
    contacts: usize,
    payload: usize,
    spin_us: u64,
    pin: bool,
) -> anyhow::Result<TransportReport> {
    let r = run_peer_bench(exe, t, steps, contacts, payload, spin_us, pin)?;
    TransportReport::from_hops(r.hops, &r.curves, &r.counts, steps)
}

/// `railcosim bench coupling`.
pub fn coupling(args: &CouplingArgs) -> anyhow::Result<()> {
    let transports: Vec<Wake> = args
        .transports
        .iter()
        .map(|t| t.parse::<Wake>().with_context(|| "--transports"))
        .collect::<anyhow::Result<_>>()?;
    anyhow::ensure!(!transports.is_empty(), "--transports names no transport");
    for &kb in &args.payload_kb {
        anyhow::ensure!((1..=65536).contains(&kb), "--payload-kb {kb}: expected 1..=65536 KiB");
    }
    anyhow::ensure!(
        args.sweep_steps >= 10,
        "--sweep-steps must be >= 10, got {}",
        args.sweep_steps
    );
    let mut report = CouplingReport {
        transports: BTreeMap::new(),
        ratio_to_floor: BTreeMap::new(),
        payload_sweep: Vec::new(),
        iceoryx2_ops: Vec::new(),
        machine: super::machine::Machine::read(),
    };
    if args.ops {
        eprintln!(
            "iceoryx2 operations, {} batches of {} calls ...",
            200,
            crate::socket_bench::OPS_BATCH
        );
        report.iceoryx2_ops = crate::socket_bench::iceoryx2_ops(200)?;
    }
    let t0 = std::time::Instant::now();
    for (k, &t) in transports.iter().enumerate() {
        eprintln!(
            "iceoryx2 ({t}): {} steps, {} contacts, spin {} µs ...",
            args.steps, args.contacts, args.spin_us
        );
        let name = if k == 0 {
            "iceoryx2".to_string()
        } else {
            t.name().to_string()
        };
        report.transports.insert(
            name,
            iceoryx2_bench(args.steps, args.contacts, args.spin_us, t, args.pin)?,
        );
    }
    let exe = std::env::current_exe()?;
    if !args.iceoryx2_only {
        for t in [Transport::Uds, Transport::Tcp] {
            eprintln!("{t}: {} steps, {} contacts ...", args.steps, args.contacts);
            report.transports.insert(
                t.name().into(),
                peer_report(&exe, t, args.steps, args.contacts, 0, args.spin_us, args.pin)?,
            );
        }
    }
    if args.wake_mechanisms {
        for t in [Transport::FloorDatagram, Transport::FloorSemaphore] {
            eprintln!("{t}: {} steps, {} contacts ...", args.steps, args.contacts);
            report.transports.insert(
                t.name().into(),
                peer_report(&exe, t, args.steps, args.contacts, 0, args.spin_us, args.pin)?,
            );
        }
    }
    if args.floor {
        eprintln!("floor: {} steps, {} contacts ...", args.steps, args.contacts);
        let floor = peer_report(
            &exe,
            Transport::Floor,
            args.steps,
            args.contacts,
            0,
            args.spin_us,
            args.pin,
        )?;
        let f = floor.p50_ns.max(1) as f64;
        for (name, r) in &report.transports {
            report.ratio_to_floor.insert(name.clone(), r.p50_ns as f64 / f);
        }
        report.transports.insert("floor".into(), floor);
        if args.spin_us > 0 {
            // The floor of processes that sleep at once: what the wake-ups themselves cost,
            // which a participant that finds its data while polling does not pay.
            eprintln!("floor, sleeping at once: {} steps ...", args.steps);
            let sleeping = peer_report(&exe, Transport::Floor, args.steps, args.contacts, 0, 0, args.pin)?;
            report.transports.insert("floor-sleeping".into(), sleeping);
        }
    }
    for &kb in &args.payload_kb {
        let bytes = kb * 1024;
        let point = |t: Transport| -> anyhow::Result<SweepPoint> {
            eprintln!("payload {kb} KiB, {t}: {} steps ...", args.sweep_steps);
            let r = peer_report(&exe, t, args.sweep_steps, args.contacts, bytes, args.spin_us, args.pin)?;
            Ok(SweepPoint {
                p50_ns: r.p50_ns,
                p99_ns: r.p99_ns,
            })
        };
        report.payload_sweep.push(SweepRow {
            payload_kb: kb,
            iceoryx2: point(Transport::Iceoryx2)?,
            uds: point(Transport::Uds)?,
            tcp: point(Transport::Tcp)?,
        });
    }
    for (name, r) in &report.transports {
        print_table(name, r);
    }
    print_summary(&report);
    eprintln!(
        "({} steps each, {} contacts, {:.1} s in all; {})",
        args.steps,
        args.contacts,
        t0.elapsed().as_secs_f64(),
        report.machine.line()
    );
    if let Some(dir) = &args.plot {
        let curves: BTreeMap<String, Vec<(f64, f64)>> = report
            .transports
            .iter()
            .map(|(name, r)| (name.to_string(), r.step_curve.clone()))
            .collect();
        let title = format!("step exchange, {} contacts, {} steps", args.contacts, args.steps);
        crate::cmd::run::plot_latency(&dir.join("coupling_step_exchange"), &title, &curves)?;
        eprintln!("plot: {}", dir.join("coupling_step_exchange.png").display());
        if !report.payload_sweep.is_empty() {
            plot_sweep(&dir.join("coupling_payload"), args.contacts, &report.payload_sweep)?;
            eprintln!("plot: {}", dir.join("coupling_payload.png").display());
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    }
    Ok(())
}

/// The step exchange p50 of every transport in one line each, with the ratios the goals
/// name (docs/coupling.md), and the payload sweep as a table.
fn print_summary(r: &CouplingReport) {
    let p50 = |name: &str| r.transports.get(name).map(|t| t.p50_ns as f64 * 1e-3);
    eprintln!("step exchange p50:");
    for (name, t) in &r.transports {
        let floor = r
            .ratio_to_floor
            .get(name)
            .map_or(String::new(), |x| format!(", {x:.2}× the floor"));
        let cpu = t
            .cpu_us_per_step
            .map_or(String::new(), |c| format!(", CPU {c:.1} µs per step"));
        eprintln!("  {name:<22} {:>8.1} µs{floor}{cpu}", t.p50_ns as f64 * 1e-3);
    }
    if let Some(i) = p50("iceoryx2") {
        for other in ["uds", "tcp"] {
            if let Some(o) = p50(other) {
                eprintln!("  {other} / iceoryx2 = {:.2}", o / i.max(1e-9));
            }
        }
    }
    if !r.iceoryx2_ops.is_empty() {
        eprintln!("iceoryx2 operations, one thread, median of the batch means:");
        for o in &r.iceoryx2_ops {
            eprintln!("  {:<52} {:>8.0} ns", o.op, o.median_ns);
        }
    }
    if !r.payload_sweep.is_empty() {
        eprintln!("payload sweep, step exchange p50 / p99 (µs):");
        eprintln!(
            "  {:>8}  {:>19}  {:>19}  {:>19}  uds/iox2  tcp/iox2",
            "KiB", "iceoryx2", "uds", "tcp"
        );
        for row in &r.payload_sweep {
            let cell = |p: &SweepPoint| format!("{:>9.1} / {:>7.1}", p.p50_ns as f64 * 1e-3, p.p99_ns as f64 * 1e-3);
            let i = row.iceoryx2.p50_ns.max(1) as f64;
            eprintln!(
                "  {:>8}  {}  {}  {}  {:>8.1}  {:>8.1}",
                row.payload_kb,
                cell(&row.iceoryx2),
                cell(&row.uds),
                cell(&row.tcp),
                row.uds.p50_ns as f64 / i,
                row.tcp.p50_ns as f64 / i
            );
        }
    }
}

/// p50 against the payload per transport, log axes, as `<stem>.png` and `<stem>.svg`.
fn plot_sweep(stem: &std::path::Path, contacts: usize, rows: &[SweepRow]) -> anyhow::Result<()> {
    use crate::plot::{Chart, Series, line_chart};
    let series = |f: fn(&SweepRow) -> SweepPoint| -> Vec<(f64, f64)> {
        rows.iter()
            .map(|r| (r.payload_kb as f64, f(r).p50_ns as f64 * 1e-3))
            .collect()
    };
    let chart = Chart::new(
        format!("step exchange p50 against message size, {contacts} contacts"),
        "message size (KiB)",
        "step exchange p50 (µs)",
    )
    .log_log()
    .with(Series::line_points("iceoryx2", series(|r| r.iceoryx2)).with_colour(0))
    .with(Series::line_points("uds", series(|r| r.uds)).with_colour(1))
    .with(Series::line_points("tcp", series(|r| r.tcp)).with_colour(2));
    if let Some(dir) = stem.parent() {
        std::fs::create_dir_all(dir)?;
    }
    for ext in ["png", "svg"] {
        line_chart(&stem.with_extension(ext), &chart)?;
    }
    Ok(())
}
