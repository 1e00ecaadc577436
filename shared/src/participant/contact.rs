//! The step loop of a contact role.

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::update_connections::UpdateConnections;

use super::link::*;
use super::ports::*;
use super::traits::*;
use super::wake::Published;
use crate::error::SdkError;
use crate::protocol::*;
use crate::role::{Role, env};
/// Runs one contact role: take wheel i and rail i of step n, solve, publish the result.
pub fn run_contact<M: ContactModel + ?Sized>(ctx: Context, model: &mut M) -> Result<(), SdkError> {
    stopped_is_done(run_contact_steps(ctx, model))
}

pub(crate) fn run_contact_steps<M: ContactModel + ?Sized>(ctx: Context, model: &mut M) -> Result<(), SdkError> {
    let Role::Contact(i) = ctx.role else {
        return Err(SdkError::Env {
            var: env::ROLE,
            problem: format!("{} is not a contact role", ctx.role),
        });
    };
    if i as usize >= ctx.contacts {
        return Err(SdkError::Env {
            var: env::ROLE,
            problem: format!("contact.{i} does not exist in a run with {} contacts", ctx.contacts),
        });
    }
    let mut link = Link::open(ctx)?;
    let names = link.names();
    let publisher = pubsub::<ContactResult>(link.node(), &names.contact(i))?
        .publisher_builder()
        .create()
        .map_err(ipc("contact publisher"))?;
    let wheel_hop = link.latency.hop("vehicle→contact");
    let rail_hop = link.latency.hop("track→contact");
    let wheels = StepSub::new(
        pubsub::<WheelStates>(link.node(), &names.wheel_states())?
            .subscriber_builder()
            .create()
            .map_err(ipc("wheel subscriber"))?,
        wheel_hop,
        "wheel states",
    );
    let rails = StepSub::new(
        pubsub::<RailStates>(link.node(), &names.rail_states())?
            .subscriber_builder()
            .create()
            .map_err(ipc("rail subscriber"))?,
        rail_hop,
        "rail states",
    );
    link.add_bell(Role::Vehicle)?;
    link.add_bell(Role::Track)?;
    let slices = pubsub::<Distribution>(link.node(), &names.slices(i))?
        .publisher_builder()
        .create()
        .map_err(ipc("slice publisher"))?;
    let compute_hop = link.latency.hop("contact compute");
    let ports: Vec<&dyn UpdateConnections> = vec![&publisher, &wheels.sub, &rails.sub];
    let r = link.await_command(&ports);
    let mut c = ContactPorts {
        link: &mut link,
        publisher: &publisher,
        wheels: &wheels,
        rails: &rails,
        contact: i,
    };
    if let Phase::Settle(_) = report(c.link, 0, r)? {
        // Solve every settle exchange until the launcher's Start.
        for k in 0.. {
            let step = SETTLE_STEP_BASE + k;
            let r = c.take_both(step, true);
            let Some((w, r)) = report(c.link, 0, r)? else {
                break; // Start
            };
            let r = c.solve(model, step, &w, &r).and_then(|res| c.publish(res, step));
            report(c.link, 0, r)?;
        }
        let r = c.link.next_command(&ports).and_then(expect_start);
        report(c.link, 0, r)?;
    }
    let steps = c.link.steps;
    c.link.begin_counting();
    let stepped = (|| -> Result<(), SdkError> {
        for n in 0..steps {
            let r = c.take_both(n, false);
            let Some((wheel, rail)) = report(c.link, n, r)? else {
                unreachable!("take_both returns the states when it is not waiting for Start")
            };
            let t0 = monotonic_ns();
            let r = c.solve(model, n, &wheel, &rail);
            // The samples go back to their publishers before the result goes out.
            drop((wheel, rail));
            let result = report(c.link, n, r)?;
            c.link.latency.record(compute_hop, monotonic_ns() - t0);
            let r = c.publish(result, n);
            report(c.link, n, r)?;
            // Distributions for the recorder, after the result is out: off the step's path.
            if model.wants_distributions(n, steps) {
                let mut sent = false;
                for patch in 0..model.patch_count() {
                    let Ok(mut sample) = slices.loan() else {
                        break; // the recorder is behind: drop, never wait
                    };
                    if model.fill_distribution(patch, &mut sample) {
                        sample.header = header(c.link.ctx.role, c.link.ctx.run_id, n);
                        sample.header.send_time_ns = monotonic_ns();
                        sample.contact = i as u32;
                        sample.patch = patch as u32;
                        sent |= sample.send().is_ok();
                    }
                }
                if sent {
                    // The launcher sleeps between its rounds of watching: ring it so that
                    // it writes the slices before the next ones come. Best effort, like the
                    // slices themselves: a missed ring delays them by one round, and never
                    // ends the run.
                    let _ = c.link.ring_launcher();
                }
            }
        }
        Ok(())
    })();
    let run_dir = link.ctx.run_dir.clone();
    conclude(&mut link, steps, stepped, || model.finish(&run_dir))
}

/// The step ports of contact `contact`.
struct ContactPorts<'a> {
    link: &'a mut Link,
    publisher: &'a Publisher<Ipc, ContactResult, ()>,
    wheels: &'a StepSub<WheelStates>,
    rails: &'a StepSub<RailStates>,
    contact: u8,
}

impl ContactPorts<'_> {
    /// Waits for the wheel and the rail states of `step`; `None` if `until_start` and the
    /// launcher's Start came first (the end of the settle phase). The two messages stay in
    /// shared memory: [`ContactPorts::solve`] reads this contact's wheel and rail in place.
    #[allow(clippy::type_complexity)]
    fn take_both(
        &mut self,
        step: u64,
        until_start: bool,
    ) -> Result<Option<(StepSample<WheelStates>, StepSample<RailStates>)>, SdkError> {
        let run_id = self.link.ctx.run_id;
        let (wheels, rails) = (self.wheels, self.rails);
        let mut wheel: Option<StepSample<WheelStates>> = None;
        let mut rail: Option<StepSample<RailStates>> = None;
        self.link.wait_until(|l| {
            if until_start && (wheels.run_has_begun() || rails.run_has_begun()) {
                // A message of the run came first: the Start that preceded it is in the
                // control queue by now.
                l.poll_control()?;
            }
            if until_start && l.start_pending() {
                return Ok(true);
            }
            if wheel.is_none() {
                wheel = take(wheels, |m: &WheelStates| &m.header, run_id, step, &mut l.latency)?;
            }
            if rail.is_none() {
                rail = take(rails, |m: &RailStates| &m.header, run_id, step, &mut l.latency)?;
            }
            Ok(wheel.is_some() && rail.is_some())
        })?;
        Ok(wheel.zip(rail))
    }

    /// Solves this contact at `step`.
    fn solve<M: ContactModel + ?Sized>(
        &self,
        model: &mut M,
        step: u64,
        w: &WheelStates,
        r: &RailStates,
    ) -> Result<ContactResult, SdkError> {
        let i = self.contact;
        model
            .solve(step, i, &w.wheels[i as usize], &r.rails[i as usize], w.speed)
            .map_err(SdkError::model)
    }

    /// Publishes the result of `step` and rings vehicle and track if it completes the set.
    fn publish(&mut self, mut result: ContactResult, step: u64) -> Result<(), SdkError> {
        let i = self.contact;
        result.header = header(self.link.ctx.role, self.link.ctx.run_id, step);
        result.contact = i as u32;
        result.header.send_time_ns = monotonic_ns();
        self.publisher
            .send_copy(result)
            .map_err(ipc("contact send"))
            .and_then(|_| {
                self.link.announce(Published::Result {
                    contact: i as usize,
                    step,
                })
            })
    }
}
