//! `bench coupling --ops`: what the single iceoryx2 operations of a step cost, in one process
//! and one thread (no wake-up, no other core: the instructions and the caches of one core).
//!
//! Services of the protocol's own message types (`WheelStates`, `ContactResult`, `Control`)
//! with the run's limits (`participant::pubsub`), one publisher and one subscriber each.
//! Every operation is timed in batches of [`BATCH`] calls; the figure is the median over the
//! batches of the mean time per call, ns. With the count of every operation per step (the
//! table printed with it, docs/coupling.md) it bounds what iceoryx2 adds to the floor's step.

use std::time::Instant;

use anyhow::{Context as _, anyhow};
use iceoryx2::port::update_connections::UpdateConnections;
use railcosim_shared::participant::{create_node, pubsub};
use railcosim_shared::{ContactResult, Control, WheelStates};

/// Calls per timed batch.
pub const BATCH: usize = 1000;

/// One operation's cost.
#[derive(Debug, Clone, serde::Serialize)]
pub struct OpCost {
    pub op: &'static str,
    /// Median over the batches of the mean per call, ns.
    pub median_ns: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Times `op` in `batches` batches of [`BATCH`] calls.
fn time(batches: usize, mut op: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<f64> {
    let mut means = Vec::with_capacity(batches);
    for _ in 0..batches {
        let t0 = Instant::now();
        for _ in 0..BATCH {
            op()?;
        }
        means.push(t0.elapsed().as_nanos() as f64 / BATCH as f64);
    }
    Ok(median(means))
}

/// Measures the operations (module docs) with `batches` batches each.
pub fn iceoryx2_ops(batches: usize) -> anyhow::Result<Vec<OpCost>> {
    let tag = format!("{}-{:x}", std::process::id(), railcosim_shared::monotonic_ns());
    let node = create_node(&format!("railcosim-bench-ops-{tag}"))?;
    let e = |what: &'static str| move |e: railcosim_shared::participant::SdkError| anyhow!("{what}: {e}");
    let wheels = pubsub::<WheelStates>(&node, &format!("railcosim/ops{tag}/wheel_states")).map_err(e("service"))?;
    let results = pubsub::<ContactResult>(&node, &format!("railcosim/ops{tag}/contact/0")).map_err(e("service"))?;
    let control = pubsub::<Control>(&node, &format!("railcosim/ops{tag}/control")).map_err(e("service"))?;
    let dbg = |what: &'static str| move |e: &dyn std::fmt::Debug| anyhow!("{what}: {e:?}");
    let wp = wheels.publisher_builder().create().map_err(|x| dbg("publisher")(&x))?;
    let ws = wheels
        .subscriber_builder()
        .create()
        .map_err(|x| dbg("subscriber")(&x))?;
    let rp = results.publisher_builder().create().map_err(|x| dbg("publisher")(&x))?;
    let rs = results
        .subscriber_builder()
        .create()
        .map_err(|x| dbg("subscriber")(&x))?;
    let cs = control
        .subscriber_builder()
        .create()
        .map_err(|x| dbg("subscriber")(&x))?;
    for p in [&wp as &dyn UpdateConnections, &ws, &rp, &rs, &cs] {
        p.update_connections().map_err(|x| dbg("update_connections")(&x))?;
    }
    let msg = WheelStates {
        count: 8,
        ..Default::default()
    };
    let result = ContactResult::default();
    let mut sink = 0.0f64;
    let mut out = Vec::new();
    let mut add = |op: &'static str, ns: f64| out.push(OpCost { op, median_ns: ns });

    add(
        "WheelStates send_copy (2.7 KiB) + receive, dropped",
        time(batches, || {
            wp.send_copy(msg).map_err(|x| dbg("send")(&x))?;
            // The sample goes back at once (the cost of the send and the receive proper).
            while ws.receive().map_err(|x| dbg("receive")(&x))?.is_some() {}
            Ok(())
        })?,
    );
    add(
        "WheelStates send_copy + receive, copy it out",
        time(batches, || {
            wp.send_copy(msg).map_err(|x| dbg("send")(&x))?;
            let s = ws.receive().map_err(|x| dbg("receive")(&x))?.context("no sample")?;
            let copy: WheelStates = *s;
            sink += std::hint::black_box(copy).speed;
            Ok(())
        })?,
    );
    add(
        "WheelStates send_copy + receive, one wheel in place",
        time(batches, || {
            wp.send_copy(msg).map_err(|x| dbg("send")(&x))?;
            let s = ws.receive().map_err(|x| dbg("receive")(&x))?.context("no sample")?;
            sink += std::hint::black_box(&s.wheels[3]).spin_rate;
            Ok(())
        })?,
    );
    add(
        "ContactResult send_copy (1.1 KiB) + receive, copy out",
        time(batches, || {
            rp.send_copy(result).map_err(|x| dbg("send")(&x))?;
            let s = rs.receive().map_err(|x| dbg("receive")(&x))?.context("no sample")?;
            let copy: ContactResult = *s;
            sink += std::hint::black_box(copy).residual;
            Ok(())
        })?,
    );
    add(
        "receive on an empty subscriber",
        time(batches, || {
            let s = cs.receive().map_err(|x| dbg("receive")(&x))?;
            sink += f64::from(u8::from(s.is_some()));
            Ok(())
        })?,
    );
    add(
        "update_connections, nothing changed",
        time(batches, || {
            ws.update_connections().map_err(|x| dbg("update_connections")(&x))?;
            Ok(())
        })?,
    );
    std::hint::black_box(sink);
    Ok(out)
}
