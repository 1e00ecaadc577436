//! The rigid-rails body (RR, [`crate::rigid`]) derived from the flexible track (RF), so that
//! the two differ only in the track's flexibility (Kaiser 2012 compares RR and RF).
//!
//! Per rail and per loading of a wheelset (both rails loaded at the same x, [`Loading`]):
//! vertical (both down), lateral (both the same way) and roll (left down, right up), the
//! flexible ring gives
//! - the static stiffness K = 1 / H(0), H the receptance of the loaded rail's head, averaged
//!   over the bay as compliances: 1/K = (1/K_above + 1/K_between) / 2 (the body moves with the
//!   wheelset over the sleepers);
//! - the first resonance ω₀: the largest |H| between 20 and 300 Hz (golden section on a 2 Hz
//!   scan), the mean of above and between;
//! - the loss factor there: the ring's damping is hysteretic (k (1 + iη)), for which a single
//!   DOF peaks at ω₀ with |H| = 1 / (η K), so η = 1 / (K |H(ω₀)|) (mean of above and between).
//!
//! The single DOF with these three figures: m = K / ω₀², viscous c = η K / ω₀ (the loss factor
//! turned into viscous damping at ω₀, as the Winkler estimate did before). The body carries
//! both rails at ±b: k_z = 2 K_v, k_y = 2 K_l, k_φ = 2 K_r b² (and m, c alike; I_φ = 2 m_r b²).

use super::ring::{At, Loading, RingTrack};

/// One direction's single-DOF equivalent, per rail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equivalent {
    /// Static stiffness (N/m).
    pub stiffness: f64,
    pub resonance_hz: f64,
    pub loss_factor: f64,
    /// m = K / ω₀² (kg).
    pub mass: f64,
    /// c = η K / ω₀ (N s/m).
    pub damping: f64,
}

impl Equivalent {
    /// From the three figures (module docs).
    pub fn new(stiffness: f64, resonance_hz: f64, loss_factor: f64) -> Equivalent {
        let w0 = 2.0 * std::f64::consts::PI * resonance_hz;
        Equivalent {
            stiffness,
            resonance_hz,
            loss_factor,
            mass: stiffness / (w0 * w0),
            damping: loss_factor * stiffness / w0,
        }
    }
}

/// The three directions of the flexible track's rigid equivalent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidEquivalent {
    pub vertical: Equivalent,
    pub lateral: Equivalent,
    pub roll: Equivalent,
}

fn peak(track: &RingTrack, loading: Loading, at: At) -> (f64, f64) {
    let mag = |f: f64| track.receptance(loading, at, f).norm();
    let (mut best, mut fb) = (0.0, 20.0);
    let mut f = 20.0;
    while f <= 300.0 {
        let m = mag(f);
        if m > best {
            best = m;
            fb = f;
        }
        f += 2.0;
    }
    // Golden section on [fb − 2, fb + 2].
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = ((fb - 2.0).max(20.0), fb + 2.0);
    for _ in 0..30 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if mag(c) > mag(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let f = 0.5 * (a + b);
    (f, mag(f))
}

fn direction(track: &RingTrack, loading: Loading) -> Equivalent {
    let mut compliance = 0.0;
    let mut freq = 0.0;
    let mut height = 0.0;
    for at in [At::AboveSleeper, At::BetweenSleepers] {
        let h0 = track.static_receptance(loading, at);
        let (f, hmax) = peak(track, loading, at);
        compliance += 0.5 * h0;
        freq += 0.5 * f;
        height += 0.5 * hmax / h0;
    }
    // η = 1 / (K |H(ω₀)|), with |H(ω₀)| K averaged as the ratio of peak to static.
    Equivalent::new(1.0 / compliance, freq, 1.0 / height)
}

impl RigidEquivalent {
    /// The equivalent of a ring (module docs).
    pub fn of(track: &RingTrack) -> RigidEquivalent {
        RigidEquivalent {
            vertical: direction(track, Loading::Vertical),
            lateral: direction(track, Loading::Lateral),
            roll: direction(track, Loading::Roll),
        }
    }
}
