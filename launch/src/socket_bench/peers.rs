//! The peers of the socket bench: vehicle, track and contact, each in its own process.

use std::io::{Read, Write};
use std::os::fd::RawFd;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context as _, bail};
use railcosim_shared::latency::LatencyRecorder;
use railcosim_shared::participant::board::Usage;
use railcosim_shared::{ContactResult, RailStates, Role, WheelStates, monotonic_ns};

use super::*;

/// Writes DIR/ROLE.addr atomically (write, then rename), for the launcher to pick up.
pub(super) fn publish_addr(dir: &Path, role: Role, addr: &str) -> anyhow::Result<()> {
    let tmp = dir.join(format!("{role}.addr.tmp"));
    let path = dir.join(format!("{role}.addr"));
    std::fs::write(&tmp, addr).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

/// Vehicle or track: listen, accept all contacts, then run the steps.
pub(super) fn run_server(args: &PeerArgs) -> anyhow::Result<()> {
    let role = args.role;
    let k = args.contacts;
    let [bind] = args.addr.as_slice() else {
        bail!("{role} takes one --addr (where to listen), got {}", args.addr.len());
    };
    let listener = Listener::bind(args.transport, bind)?;
    publish_addr(&args.out, role, &listener.local_addr()?)?;

    // Hello from every contact, then ACK to all, then READY from all.
    let mut slots: Vec<Option<Conn>> = (0..k).map(|_| None).collect();
    let deadline = Instant::now() + IO_TIMEOUT;
    for accepted in 0..k {
        let left = deadline.saturating_duration_since(Instant::now());
        let mut conn = listener
            .accept(left)
            .with_context(|| format!("waiting for contacts to connect ({accepted} of {k} connected)"))?;
        let hello: Hello = read_pod(&mut conn).context("reading a contact's hello")?;
        let i = hello.contact(k)? as usize;
        if slots[i].is_some() {
            bail!("contact.{i} connected twice");
        }
        slots[i] = Some(conn);
    }
    let mut conns: Vec<Conn> = slots.into_iter().flatten().collect();
    for (i, c) in conns.iter_mut().enumerate() {
        c.write_all(&[ACK])
            .with_context(|| format!("acknowledging contact.{i}"))?;
    }
    for (i, c) in conns.iter_mut().enumerate() {
        match read_byte(c).with_context(|| format!("waiting for contact.{i} to be ready"))? {
            READY => {}
            b => bail!("contact.{i} sent {b:#04x} instead of READY"),
        }
    }
    // Contacts connect only after both servers listen, so this never waits for the track.
    drop(listener);

    let vehicle = role == Role::Vehicle;
    let mut rec = LatencyRecorder::new(&role.to_string());
    let from_contact = rec.hop(if vehicle { CONTACT_TO_VEHICLE } else { CONTACT_TO_TRACK });
    let step_hop = vehicle.then(|| rec.hop(STEP_EXCHANGE));
    let fds: Vec<RawFd> = conns.iter().map(|c| c.as_raw_fd()).collect();
    let mut waiting = vec![false; k];
    let mut poller = Poller::with_spin(railcosim_shared::participant::spin_budget()?);
    let mut wheels = WheelStates {
        count: k as u32,
        speed: 30.0,
        ..Default::default()
    };
    let mut rails = RailStates {
        count: k as u32,
        ..Default::default()
    };
    let usage = Usage::start();
    // --payload: every message is a frame of that many bytes (a header, then padding).
    let mut frame = vec![0u8; args.payload];
    let mut incoming = vec![0u8; args.payload];
    for n in 0..args.steps {
        let t_sent = monotonic_ns();
        for (i, c) in conns.iter_mut().enumerate() {
            let bytes = if !frame.is_empty() {
                let mut h = step_header(role, n);
                h.send_time_ns = monotonic_ns();
                put_header(&mut frame, &h);
                &frame[..]
            } else if vehicle {
                wheels.header = step_header(role, n);
                wheels.header.send_time_ns = monotonic_ns();
                bytes_of(&wheels)
            } else {
                rails.header = step_header(role, n);
                rails.header.send_time_ns = monotonic_ns();
                bytes_of(&rails)
            };
            c.write_all(bytes)
                .with_context(|| format!("sending step {n} to contact.{i}"))?;
        }
        waiting.fill(true);
        let mut left = k;
        while left > 0 {
            let ready = poller
                .wait(&fds, &waiting, IO_TIMEOUT)
                .with_context(|| format!("waiting for the results of step {n}"))?;
            for &i in ready {
                let from = Role::Contact(i as u8);
                let header = if incoming.is_empty() {
                    let result: ContactResult =
                        read_pod(&mut conns[i]).with_context(|| format!("receiving step {n} from {from}"))?;
                    // Null model: apply nothing, just keep the state moving so nothing is constant.
                    if vehicle {
                        wheels.wheels[i].origin[1] = result.force[1];
                    } else {
                        rails.rails[i].track_x = result.reference_point[0];
                    }
                    result.header
                } else {
                    conns[i]
                        .read_exact(&mut incoming)
                        .with_context(|| format!("receiving step {n} from {from}"))?;
                    header_of(&incoming)?
                };
                let now = monotonic_ns();
                check_header(&header, from, n)?;
                rec.record(from_contact, now.saturating_sub(header.send_time_ns));
                waiting[i] = false;
                left -= 1;
            }
        }
        if let Some(h) = step_hop {
            rec.record(h, monotonic_ns().saturating_sub(t_sent));
        }
    }
    usage.record(&mut rec);
    rec.write(&args.out)?;
    Ok(())
}

/// Contact i: connect to both servers, then answer every step.
pub(super) fn run_contact(args: &PeerArgs, i: u8) -> anyhow::Result<()> {
    let role = Role::Contact(i);
    let [vehicle_addr, track_addr] = args.addr.as_slice() else {
        bail!(
            "{role} takes two --addr (the vehicle's, then the track's), got {}",
            args.addr.len()
        );
    };
    let mut conns: [Conn; 2] = [
        connect(args.transport, vehicle_addr).context("connecting to the vehicle")?,
        connect(args.transport, track_addr).context("connecting to the track")?,
    ];
    const PEERS: [Role; 2] = [Role::Vehicle, Role::Track];
    for (c, peer) in conns.iter_mut().zip(PEERS) {
        c.write_all(bytes_of(&Hello::new(role)))
            .with_context(|| format!("saying hello to the {peer}"))?;
    }
    for (c, peer) in conns.iter_mut().zip(PEERS) {
        match read_byte(c).with_context(|| format!("waiting for the {peer} to acknowledge"))? {
            ACK => {}
            b => bail!("the {peer} sent {b:#04x} instead of ACK"),
        }
    }
    for (c, peer) in conns.iter_mut().zip(PEERS) {
        c.write_all(&[READY])
            .with_context(|| format!("telling the {peer} we are ready"))?;
    }

    let mut rec = LatencyRecorder::new(&role.to_string());
    let hops = [rec.hop(VEHICLE_TO_CONTACT), rec.hop(TRACK_TO_CONTACT)];
    let fds = [conns[0].as_raw_fd(), conns[1].as_raw_fd()];
    let mut poller = Poller::with_spin(railcosim_shared::participant::spin_budget()?);
    let mut wheels = WheelStates::default();
    let mut rails = RailStates::default();
    let mut result = ContactResult {
        contact: i as u32,
        ..Default::default()
    };
    let w = i as usize;
    let mut frame = vec![0u8; args.payload];
    let mut incoming = vec![0u8; args.payload];
    let usage = Usage::start();
    for n in 0..args.steps {
        let mut waiting = [true, true];
        while waiting.iter().any(|&x| x) {
            let ready = poller
                .wait(&fds, &waiting, IO_TIMEOUT)
                .with_context(|| format!("waiting for the states of step {n}"))?;
            for &j in ready {
                let from = PEERS[j];
                let header = if !incoming.is_empty() {
                    conns[j]
                        .read_exact(&mut incoming)
                        .with_context(|| format!("receiving step {n} from the {from}"))?;
                    header_of(&incoming)?
                } else if j == 0 {
                    wheels = read_pod(&mut conns[0]).with_context(|| format!("receiving step {n} from the vehicle"))?;
                    wheels.header
                } else {
                    rails = read_pod(&mut conns[1]).with_context(|| format!("receiving step {n} from the track"))?;
                    rails.header
                };
                let now = monotonic_ns();
                check_header(&header, from, n)?;
                rec.record(hops[j], now.saturating_sub(header.send_time_ns));
                waiting[j] = false;
            }
        }
        // Null model: copy the kinematics into the result, no physics.
        result.force = wheels.wheels[w].velocity;
        result.moment = wheels.wheels[w].angular_velocity;
        result.reference_point = rails.rails[w].displacement;
        result.reference_point[0] = rails.rails[w].track_x + wheels.speed * 1e-3;
        for (c, peer) in conns.iter_mut().zip(PEERS) {
            result.header = step_header(role, n);
            result.header.send_time_ns = monotonic_ns();
            let bytes = if frame.is_empty() {
                bytes_of(&result)
            } else {
                put_header(&mut frame, &result.header);
                &frame[..]
            };
            c.write_all(bytes)
                .with_context(|| format!("sending the result of step {n} to the {peer}"))?;
        }
    }
    usage.record(&mut rec);
    rec.write(&args.out)?;
    Ok(())
}
