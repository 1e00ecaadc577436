//! The flexible track (Kaiser 2012 §2.2, after Ripke): two 60E1 rails by 2.5-D finite elements
//! ([`crate::rail_modes`]) on discrete pads over a ring of rigid 6-DOF sleepers on ballast.
//!
//! - [`params`]: the track data and their defaults;
//! - [`ring`]: the track on the ring, its Bloch blocks, receptances and statics;
//! - [`integrate`]: its time integration with moving wheel loads;
//! - [`model`]: the track model of a run (rail states under the wheels, contact forces, tare);
//! - [`equivalent`]: the rigid-rails body derived from the ring (RR from RF);
//! - [`error`]: the errors.

pub mod equivalent;
pub mod error;
pub mod integrate;
pub mod model;
pub mod params;
pub mod ring;

pub use equivalent::{Equivalent, RigidEquivalent};
pub use error::FlexibleError;
pub use integrate::{HeadLoad, HeadSet, TimeTrack, WheelLoad};
pub use model::{FlexibleConfig, FlexibleTrack};
pub use params::TrackParams;
pub use ring::{At, Loading, RingTrack, StaticResponse};

#[cfg(test)]
mod tests;
