//! The vehicle's side of the settle phase over the protocol (`crate::settle`).

use iceoryx2::port::publisher::Publisher;

use super::link::*;
use super::ports::*;
use super::traits::*;
use super::wake::Published;
use crate::error::SdkError;
use crate::protocol::*;
use crate::settle::{ContactOracle, OracleError};
/// The run's contacts over the protocol, for the vehicle's settle solve: one exchange per
/// evaluation, with steps `SETTLE_STEP_BASE + k`.
pub(crate) struct RemoteOracle<'a> {
    link: &'a mut Link,
    publisher: &'a Publisher<Ipc, WheelStates, ()>,
    subs: &'a [StepSub<ContactResult>],
    msg: WheelStates,
    got: Vec<bool>,
    max: u64,
    exchanges: u64,
    /// The SDK error that ended the settle phase (reported as such, not as a model error).
    failure: Option<SdkError>,
}

impl ContactOracle for RemoteOracle<'_> {
    fn wheel_count(&self) -> usize {
        self.subs.len()
    }

    fn evaluate(&mut self, wheels: &[WheelState], results: &mut [ContactResult]) -> Result<(), OracleError> {
        if self.failure.is_some() {
            return Err(OracleError::Aborted);
        }
        if self.exchanges >= self.max {
            return Err(OracleError::Exhausted(self.max));
        }
        let n = self.subs.len().min(wheels.len()).min(results.len());
        let step = SETTLE_STEP_BASE + self.exchanges;
        self.exchanges += 1;
        self.msg.header = header(self.link.ctx.role, self.link.ctx.run_id, step);
        self.msg.wheels[..n].copy_from_slice(&wheels[..n]);
        self.msg.header.send_time_ns = monotonic_ns();
        let r = self
            .publisher
            .send_copy(self.msg)
            .map_err(ipc("wheel send"))
            .and_then(|_| self.link.announce(Published::States { slot: 0, step }))
            .and_then(|_| receive_results(self.link, self.subs, &mut results[..n], &mut self.got[..n], step));
        r.map_err(|e| {
            self.failure = Some(e);
            OracleError::Aborted
        })
    }

    fn exchanges(&self) -> u64 {
        self.exchanges
    }
}

/// The vehicle's side of the settle phase: the model's solve over the protocol, then Settled
/// with its report to the launcher.
pub(crate) fn settle_vehicle<M: VehicleModel + ?Sized>(
    link: &mut Link,
    publisher: &Publisher<Ipc, WheelStates, ()>,
    subs: &[StepSub<ContactResult>],
    model: &mut M,
    max: u64,
) -> Result<(), SdkError> {
    let mut oracle = RemoteOracle {
        link,
        publisher,
        subs,
        msg: WheelStates {
            count: subs.len() as u32,
            speed: model.speed(),
            ..Default::default()
        },
        got: vec![false; subs.len()],
        max,
        exchanges: 0,
        failure: None,
    };
    let settled = model.settle(&mut oracle);
    let exchanges = oracle.exchanges;
    if let Some(e) = oracle.failure.take() {
        return Err(e);
    }
    let report = settled.map_err(SdkError::Settle)?;
    let text = report.map_or_else(|| "{}".to_string(), |r| r.to_status_text());
    link.send_status(StatusKind::Settled, exchanges, &text)
}
