//! Errors of the flexible track.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum FlexibleError {
    /// A track parameter out of its range.
    #[error("flexible track: {field} = {value} is out of range (expected {expected})")]
    OutOfRange {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// The rail modes belong to another ring.
    #[error(
        "flexible track: the rail modes are of a ring of {modes_m} m, the track's is {track_m} m (sleepers × spacing)"
    )]
    RingMismatch { modes_m: f64, track_m: f64 },
    /// A Bloch block's step matrix is not real after its phase scaling (the pads' Gauss points
    /// or the modes' phases are not symmetric as [`super::integrate`] assumes).
    #[error(
        "flexible track: block {block}'s step matrix is not real after the phase scaling (imaginary part {ratio:e} of its largest entry)"
    )]
    NotRealBlock { block: usize, ratio: f64 },
}
