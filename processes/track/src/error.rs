//! Errors of the track models.

use railcosim_shared::output::OutputError;

/// Why a track model stops.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    #[error("the rigid track has {bodies} bodies and needs {expected} contact results, got {got}")]
    ContactCount { bodies: usize, expected: usize, got: usize },
    #[error("t = {t:.6} s: the rigid track body under wheelset {wheelset} diverged (state not finite)")]
    Diverged { t: f64, wheelset: usize },
    #[error("t = {t:.6} s: the flexible track diverged (state not finite)")]
    FlexibleDiverged { t: f64 },
    #[error(
        "track.sleepers = {sleepers}: the ring of {ring_m} m puts wheelsets {} and {} {distance_m:.2} m apart; \
         the vehicle needs a ring of at least {needed_m:.1} m (more sleepers)",
        wheelsets.0, wheelsets.1
    )]
    RingTooShort {
        sleepers: usize,
        ring_m: f64,
        wheelsets: (usize, usize),
        distance_m: f64,
        needed_m: f64,
    },
    #[error(transparent)]
    Flexible(#[from] crate::flexible::FlexibleError),
    #[error(transparent)]
    Modes(#[from] crate::rail_modes::ModesError),
    #[error(transparent)]
    Scenario(#[from] railcosim_shared::ScenarioError),
    #[error(transparent)]
    Output(#[from] OutputError),
}
