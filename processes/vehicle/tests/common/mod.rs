//! Shared set-up of the coach tests: coach + rigid track + stand-in contact, in process.

#![allow(dead_code)]

use railcosim_contact::standin::StandinContact;
use railcosim_shared::participant::step_in_process;
use railcosim_shared::{ContactModel, RailState, TrackModel};
use railcosim_track::rigid::{RigidTrack, RigidTrackParams, TrackData};
use railcosim_vehicle::coach::{Coach, CoachParams};

pub struct Rig {
    pub coach: Coach,
    pub track: RigidTrack,
    pub contacts: Vec<Box<dyn ContactModel>>,
}

pub fn contacts(c: StandinContact) -> Vec<Box<dyn ContactModel>> {
    (0..8).map(|_| Box::new(c) as Box<dyn ContactModel>).collect()
}

/// Coach on rigid rails with the stand-in contact, settled to static equilibrium.
pub fn rig(p: CoachParams, h: f64, output_every: u64) -> Rig {
    rig_with(p, h, output_every, StandinContact::default())
}

pub fn rig_with(p: CoachParams, h: f64, output_every: u64, c: StandinContact) -> Rig {
    let speed = p.speed;
    let mut coach = Coach::new(p, h, output_every);
    let tp = RigidTrackParams::new(&TrackData::default(), speed, coach.geo.wheelset_x.to_vec());
    let track = RigidTrack::new(tp, h, output_every);
    let mut contacts = contacts(c);
    let mut rails = vec![RailState::default(); 8];
    track.rail_states(&mut rails);
    let settled = coach.settle(&rails, &mut contacts).expect("static equilibrium");
    assert!(settled.unseated.is_empty(), "unseated wheelsets {:?}", settled.unseated);
    Rig { coach, track, contacts }
}

impl Rig {
    pub fn run(&mut self, seconds: f64, h: f64) -> Result<(), railcosim_shared::participant::InProcessError> {
        let steps = (seconds / h).round() as u64;
        step_in_process(&mut self.coach, &mut self.track, &mut self.contacts, steps)
    }

    pub fn series(&self, name: &str) -> Vec<f64> {
        self.coach
            .table
            .series(name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
}

/// Amplitude (half peak-to-peak) of a series over its last `fraction`.
pub fn tail_amplitude(x: &[f64], fraction: f64) -> f64 {
    let n = x.len();
    let start = ((1.0 - fraction) * n as f64) as usize;
    let tail = &x[start.min(n.saturating_sub(1))..];
    let max = tail.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = tail.iter().cloned().fold(f64::INFINITY, f64::min);
    0.5 * (max - min)
}

/// Coach on ideal fixed rails (cant 1/40) with the stand-in contact, settled.
pub fn fixed_rig(p: CoachParams, h: f64) -> (Coach, railcosim_track::fixed::FixedRails, Vec<Box<dyn ContactModel>>) {
    let mut coach = Coach::new(p, h, 1);
    let mut track = railcosim_track::fixed::FixedRails::new(coach.p.speed, 1.0 / 40.0, h);
    for (i, x) in track.wheel_x.iter_mut().enumerate().take(8) {
        *x = coach.geo.wheelset_x[i / 2];
    }
    let mut contacts = contacts(StandinContact::default());
    let mut rails = vec![RailState::default(); 8];
    track.rail_states(&mut rails);
    let settled = coach.settle(&rails, &mut contacts).expect("static equilibrium");
    assert!(settled.unseated.is_empty());
    (coach, track, contacts)
}

/// The coach of a scenario settled and run in process with the scenario's own track and
/// contact models (one contact model per wheel).
pub fn run_scenario(doc: &railcosim_shared::ScenarioDoc) -> railcosim_vehicle::coach::setup::CoachRun {
    let contact = railcosim_contact::model::ContactConfig::from_doc(doc).expect("contact");
    let mut r = railcosim_vehicle::coach::setup::CoachRun::from_doc(
        doc,
        railcosim_track::config::TrackConfig::from_scenario(doc).expect("track"),
        (0..8).map(|_| contact.build()).collect(),
    )
    .expect("settled coach");
    r.run().expect("run");
    r
}
