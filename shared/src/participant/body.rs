//! The step loop of the two integrating roles, vehicle and track, written once: publish this
//! role's states of step n, wait for every contact's result of step n, record, integrate to
//! t_n+1. What differs — the message, the model trait, the settle phase (the vehicle drives
//! it, the track answers it) and the latency hops — is the [`Body`] of the role.

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::ZeroCopySend;

use super::link::*;
use super::ports::*;
use super::settle::settle_vehicle;
use super::traits::*;
use super::wake::Published;
use crate::error::{Mismatch, SdkError};
use crate::protocol::*;
use crate::role::RunNames;

/// Runs the vehicle role: publish wheel states, collect all contact results, integrate.
/// Returns `Ok` also when the launcher stopped the run; the outputs up to there are written.
pub fn run_vehicle<M: VehicleModel + ?Sized>(ctx: Context, model: &mut M) -> Result<(), SdkError> {
    let n_contacts = model.wheel_count();
    if n_contacts != ctx.contacts {
        return Err(SdkError::Mismatch(Mismatch {
            what: "number of contacts".into(),
            expected: ctx.contacts.to_string(),
            found: n_contacts.to_string(),
        }));
    }
    stopped_is_done(run_body(ctx, &mut VehicleBody(model)))
}

/// Runs the track role: publish rail states, collect all contact results, integrate.
pub fn run_track<M: TrackModel + ?Sized>(ctx: Context, model: &mut M) -> Result<(), SdkError> {
    stopped_is_done(run_body(ctx, &mut TrackBody(model)))
}

/// What the vehicle and the track role do differently.
trait Body {
    type Msg: std::fmt::Debug + ZeroCopySend + Copy + 'static;
    /// What the role publishes, for error messages ("wheel", "rail").
    const WHAT: &'static str;
    /// The role's slot on the step board (vehicle 0, track 1).
    const SLOT: usize;
    /// Latency hop of the results arriving, and of the role's own compute.
    const RESULT_HOP: &'static str;
    const COMPUTE_HOP: &'static str;
    /// Latency hop of the whole step exchange (publish to last result), if recorded.
    const EXCHANGE_HOP: Option<&'static str>;
    fn service(names: &RunNames) -> String;
    fn message(&self, n_contacts: usize) -> Self::Msg;
    /// Fills the role's states of the current state into `msg` under `header`.
    fn fill(&mut self, msg: &mut Self::Msg, n_contacts: usize, header: Header);
    fn stream_parts(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError>;
    fn record(&mut self, n: u64, results: &[ContactResult]);
    fn advance(&mut self, n: u64, results: &[ContactResult]) -> Result<(), ModelError>;
    fn finish(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError>;
    /// The role's part of the settle phase (up to the launcher's Start).
    fn settle(&mut self, exchange: &mut Exchange<'_, Self::Msg>, max: u64) -> Result<(), SdkError>;
}

/// The ports of an integrating role and its buffers.
struct Exchange<'a, T: std::fmt::Debug + ZeroCopySend + 'static> {
    link: &'a mut Link,
    publisher: &'a Publisher<Ipc, T, ()>,
    subs: &'a [StepSub<ContactResult>],
    msg: T,
    results: Vec<ContactResult>,
    got: Vec<bool>,
}

impl<T: std::fmt::Debug + ZeroCopySend + Copy + 'static> Exchange<'_, T> {
    /// Sends the message of `step` and rings the contacts if that completes their states.
    fn publish(&mut self, what: &str, slot: usize, step: u64) -> Result<(), SdkError> {
        self.publisher
            .send_copy(self.msg)
            .map_err(ipc(what))
            .and_then(|_| self.link.announce(Published::States { slot, step }))
    }
}

fn run_body<B: Body>(ctx: Context, body: &mut B) -> Result<(), SdkError> {
    let n_contacts = ctx.contacts;
    let mut link = Link::open(ctx)?;
    let names = link.names();
    let publisher = pubsub::<B::Msg>(link.node(), &B::service(&names))?
        .publisher_builder()
        .create()
        .map_err(ipc("publisher"))?;
    let subs = contact_subscribers(&mut link, n_contacts, B::RESULT_HOP)?;
    let r = body.stream_parts(&link.ctx.run_dir).map_err(SdkError::Model);
    report(&link, 0, r)?;
    let exchange_hop = B::EXCHANGE_HOP.map(|h| link.latency.hop(h));
    let compute_hop = link.latency.hop(B::COMPUTE_HOP);
    let run_id = link.ctx.run_id;
    let role = link.ctx.role;
    let msg = body.message(n_contacts);
    let mut ports: Vec<&dyn UpdateConnections> = vec![&publisher];
    ports.extend(subs.iter().map(|s| &s.sub as &dyn UpdateConnections));
    let r = link.await_command(&ports);
    let phase = report(&link, 0, r)?;
    let mut x = Exchange {
        link: &mut link,
        publisher: &publisher,
        subs: &subs,
        msg,
        results: vec![ContactResult::default(); n_contacts],
        got: vec![false; n_contacts],
    };
    if let Phase::Settle(max) = phase {
        let r = body.settle(&mut x, max);
        report(x.link, 0, r)?;
        let r = x.link.next_command(&ports).and_then(expect_start);
        report(x.link, 0, r)?;
    }
    let steps = x.link.steps;
    let send = format!("{} send", B::WHAT);
    x.link.begin_counting();
    let stepped = (|| -> Result<(), SdkError> {
        for n in 0..steps {
            body.fill(&mut x.msg, n_contacts, header(role, run_id, n));
            let t_sent = monotonic_ns();
            let r = x.publish(&send, B::SLOT, n);
            report(x.link, n, r)?;
            let r = receive_results(x.link, x.subs, &mut x.results, &mut x.got, n);
            report(x.link, n, r)?;
            let t_back = monotonic_ns();
            if let Some(hop) = exchange_hop {
                x.link.latency.record(hop, t_back - t_sent);
            }
            body.record(n, &x.results);
            if let Err(e) = body.advance(n, &x.results) {
                return report(x.link, n, Err(SdkError::Model(e)));
            }
            check_output(x.link, n)?;
            x.link.latency.record(compute_hop, monotonic_ns() - t_back);
        }
        Ok(())
    })();
    drop(x);
    let run_dir = link.ctx.run_dir.clone();
    conclude(&mut link, steps, stepped, || body.finish(&run_dir))
}

/// Sets the send time last, just before the message goes out.
fn stamp(mut h: Header) -> Header {
    h.send_time_ns = monotonic_ns();
    h
}

struct VehicleBody<'a, M: VehicleModel + ?Sized>(&'a mut M);

impl<M: VehicleModel + ?Sized> Body for VehicleBody<'_, M> {
    type Msg = WheelStates;
    const WHAT: &'static str = "wheel";
    const SLOT: usize = 0;
    const RESULT_HOP: &'static str = "contact→vehicle";
    const COMPUTE_HOP: &'static str = "vehicle compute";
    const EXCHANGE_HOP: Option<&'static str> = Some("step exchange");

    fn service(names: &RunNames) -> String {
        names.wheel_states()
    }

    fn message(&self, n_contacts: usize) -> WheelStates {
        WheelStates {
            count: n_contacts as u32,
            speed: self.0.speed(),
            ..Default::default()
        }
    }

    fn fill(&mut self, msg: &mut WheelStates, n_contacts: usize, header: Header) {
        self.0.wheel_states(&mut msg.wheels[..n_contacts]);
        msg.speed = self.0.speed();
        msg.header = stamp(header);
    }

    fn stream_parts(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError> {
        self.0.stream_parts(run_dir)
    }

    fn record(&mut self, n: u64, results: &[ContactResult]) {
        self.0.record(n, results)
    }

    fn advance(&mut self, n: u64, results: &[ContactResult]) -> Result<(), ModelError> {
        self.0.advance(n, results)
    }

    fn finish(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError> {
        self.0.finish(run_dir)
    }

    /// The vehicle drives the settle phase: its model's solve, one exchange per evaluation.
    fn settle(&mut self, x: &mut Exchange<'_, WheelStates>, max: u64) -> Result<(), SdkError> {
        settle_vehicle(x.link, x.publisher, x.subs, &mut *self.0, max)
    }
}

struct TrackBody<'a, M: TrackModel + ?Sized>(&'a mut M);

impl<M: TrackModel + ?Sized> Body for TrackBody<'_, M> {
    type Msg = RailStates;
    const WHAT: &'static str = "rail";
    const SLOT: usize = 1;
    const RESULT_HOP: &'static str = "contact→track";
    const COMPUTE_HOP: &'static str = "track compute";
    const EXCHANGE_HOP: Option<&'static str> = None;

    fn service(names: &RunNames) -> String {
        names.rail_states()
    }

    fn message(&self, n_contacts: usize) -> RailStates {
        RailStates {
            count: n_contacts as u32,
            ..Default::default()
        }
    }

    fn fill(&mut self, msg: &mut RailStates, n_contacts: usize, header: Header) {
        self.0.rail_states(&mut msg.rails[..n_contacts]);
        msg.header = stamp(header);
    }

    fn stream_parts(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError> {
        self.0.stream_parts(run_dir)
    }

    fn record(&mut self, n: u64, results: &[ContactResult]) {
        self.0.record(n, results)
    }

    fn advance(&mut self, n: u64, results: &[ContactResult]) -> Result<(), ModelError> {
        self.0.advance(n, results)
    }

    fn finish(&mut self, run_dir: &std::path::Path) -> Result<(), ModelError> {
        self.0.finish(run_dir)
    }

    /// The track answers every settle exchange with its rails, hands the model the results,
    /// until the launcher's Start.
    fn settle(&mut self, x: &mut Exchange<'_, RailStates>, _max: u64) -> Result<(), SdkError> {
        let (role, run_id) = (x.link.ctx.role, x.link.ctx.run_id);
        let n_contacts = x.results.len();
        for k in 0.. {
            let step = SETTLE_STEP_BASE + k;
            self.fill(&mut x.msg, n_contacts, header(role, run_id, step));
            x.publish("rail send", Self::SLOT, step)?;
            if receive_results_or_start(x.link, x.subs, &mut x.results, &mut x.got, step)? {
                break;
            }
            self.0.settle(&x.results).map_err(SdkError::Model)?;
        }
        Ok(())
    }
}
