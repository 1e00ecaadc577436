//! Errors of the vehicle models: a run that cannot go on (divergence, lift-off, derailment),
//! inputs of the wrong shape, outputs that cannot be written.

use railcosim_shared::output::OutputError;
use railcosim_shared::participant::InProcessError;
use railcosim_shared::{ModelError, ScenarioError};

use crate::coach::equilibrium::SettleError;

/// Why a vehicle model stops.
#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    #[error("the {model} needs {expected} contact results, got {got}")]
    ContactCount {
        model: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("t = {t:.6} s: the vehicle state is not finite ({coordinate}, {count} of {total} values): divergence")]
    NotFinite {
        t: f64,
        coordinate: String,
        count: usize,
        total: usize,
    },
    #[error("t = {t:.6} s: contact {contact} ({wheel}) returned a non-finite force or moment")]
    ContactNotFinite { t: f64, contact: usize, wheel: String },
    #[error(
        "t = {t:.6} s: contact {contact} ({wheel}) has carried no normal force since t = {since:.6} s, longer than {limit} s: wheel lift-off"
    )]
    LiftOff {
        t: f64,
        contact: usize,
        wheel: String,
        since: f64,
        limit: f64,
    },
    #[error(
        "t = {t:.6} s: wheelset {wheelset} rose by {rise_mm:.1} mm (limit {limit_mm:.1} mm) at y = {y_mm:.1} mm: flange climb, derailment"
    )]
    FlangeClimb {
        t: f64,
        wheelset: usize,
        rise_mm: f64,
        limit_mm: f64,
        y_mm: f64,
    },
    #[error(
        "t = {t:.6} s: wheelset {wheelset} is displaced laterally by {y_mm:.1} mm (limit {limit_mm:.1} mm): derailment"
    )]
    Derailed {
        t: f64,
        wheelset: usize,
        y_mm: f64,
        limit_mm: f64,
    },
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("the flexible wheelsets' modes")]
    Modes(#[from] crate::wheelset::WheelsetError),
    #[error(transparent)]
    TooManyModes(#[from] crate::coach::flexible::TooManyModes),
}

/// Why an in-process coach run ([`crate::coach::setup::CoachRun`]) cannot be built or run.
#[derive(Debug, thiserror::Error)]
pub enum CoachRunError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("the scenario's vehicle is not the coach (vehicle.model = \"coach\")")]
    NotCoach,
    #[error("the coach needs 8 contact models, got {0}")]
    ContactCount(usize),
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    #[error(transparent)]
    Settle(#[from] SettleError),
    #[error(
        "static equilibrium: wheelset(s) {wheelsets:?} cannot be seated on the rails at vehicle.initial_lateral = {initial_lateral} m (beyond the flange clearance?)"
    )]
    Unseated {
        wheelsets: Vec<usize>,
        initial_lateral: f64,
    },
    #[error(transparent)]
    Run(#[from] InProcessError),
    #[error("writing the outputs")]
    Output(#[source] ModelError),
}
