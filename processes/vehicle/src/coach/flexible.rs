//! The coach's flexible wheelsets (`vehicle.wheelsets = "flexible"`): the modal model of the
//! built-in wheelset ([`crate::wheelset::modal`], Kaiser 2012 §2.1, eqs. 19–20) attached to each
//! of the four rigid wheelsets of the coach.
//!
//! # Frames and coordinates
//!
//! The rigid wheelset of the coach (centre, yaw ψ, roll φ, spin χ) is the floating frame: the
//! axle frame A follows the rigid motion but not the spin, so the contact stays at azimuth
//! φ = 0 of the mode shapes (the bottom, e_r = −z_A, e_φ = −x_A, e_y = y_A). The elastic
//! modes are mass-orthogonal to the six rigid-body fields (removed exactly), so the inertial
//! loads of the rigid motion (uniform and linear fields) do not excite them, and the rigid
//! wheelset keeps the benchmark's mass and inertias: RR and FR differ only in flexibility.
//!
//! Modal coordinates per wheelset, real, packed: one q per k = 0 mode, (a, b) per k >= 1 pair
//! (w = a + i b). With U = (U_r, U_φ, U_y) the mode shape at a taping-line node, the
//! deformation at the contact in frame A is
//!
//!   k = 0: u_A = (−U_φ q, U_y q, −U_r q),    k >= 1: u_A = (U_φ b, U_y a, −U_r a),
//!
//! the rim section's rotation about x_A is θ = Σ R a (R the least-squares rim rotation per
//! unit amplitude; r → y positive is +x_A at φ = 0), and the journal centre (mean over the
//! journal circle) moves by u_J = (−J b, J_y q, −J a) (J on k = 1, J_y on k = 0 only).
//! Velocities of the contact section are material rates: the amplitude ẇ − ikΩw (the
//! particle passing through the contact moves through the axle-frame deformation pattern),
//! those of the journal axle-frame rates ẇ (the axlebox does not spin).
//!
//! # Equations
//!
//! Per k >= 1 pair (Ω = χ̇ of that wheelset, ζ the modal damping, acting in the material):
//!
//!   ẅ + 2i(γ − k)Ω ẇ + (ω² − k²Ω² + 2kγΩ²) w + 2ζω (ẇ − ikΩ w) = W,
//!
//! per k = 0 mode q̈ + 2ζω q̇ + ω² q = W, with the generalised forces of the contact forces
//! F_A (on the wheel, at the taping-line node) and the primary-suspension forces P_A (on the
//! wheelset, at the journal centre), virtual work F·δu:
//!
//!   k = 0: W = Σ (−F_z U_r − F_x U_φ + F_y U_y) + Σ P_y J_y,
//!   k >= 1: W_a = Σ (−F_z U_r + F_y U_y) − Σ P_z J,  W_b = Σ F_x U_φ − Σ P_x J.
//!
//! The contact's moment is not projected (the patch sits at the node). Centrifugal stiffening
//! is neglected (see [`crate::wheelset::modal`]).
//!
//! # Time step
//!
//! The modal coordinates are integrated with the coach (classical RK4 on the same sub-steps),
//! the contact linearisation acting on the deformed contact point inside the step. Their rate
//! bound |λ| <= hypot(√(ω_max² + k_c Σ|U|²) + 2 k_max Ω, c_c Σ|U|²) (k_c, c_c the contact's
//! normal stiffness and creep damping on the rim) enters the sub-step count at RK4's
//! stability, h |λ| <= 2 (its region reaches 2.8 on both axes; the rigid rates at 0.8, for
//! accuracy): the highest modes are the edge of the truncation and RK4 damps them numerically
//! by about (hω)⁶/144 per step (1.5 kHz at a 0.1 ms sub-step, hω = 0.94: 0.5 % per step;
//! 600 Hz: 2e-5, far below the modal damping's 2πζ = 0.6 % per period). The built-in
//! wheelset, modes to 1.5 kHz, at 200 km/h with the FASTSIM contact: ω_max = 9357 rad/s,
//! Σ|U|² = 0.042 1/kg, |K_tt| = 1.5e9 N/m, |C_tt| = 2.9e5 N s/m: |λ| <= 1.8e4 1/s, one
//! sub-step at h = 0.1 ms (`examples/flexible_step.rs`).
//!
//! # Statics
//!
//! The settle phase sets the modal coordinates to the static deflection (w = W / c, c the
//! stiffness term above at the settling spin) under the contact results and the primary
//! preloads, alternating with the height solve until both agree. The primary springs are fitted
//! to the wheelset as it deflects statically ([`FlexWheelsets`] keeps the settled journal
//! deflection as their reference), so the settled state is an exact equilibrium.

use nalgebra::Vector3;

use crate::wheelset::modal::ModalWheelset;

/// Most real modal coordinates per wheelset.
pub const MAX_MODAL: usize = 64;

/// Modal coordinates and rates of the four wheelsets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlexState {
    pub q: [[f64; MAX_MODAL]; 4],
    pub v: [[f64; MAX_MODAL]; 4],
}

impl Default for FlexState {
    fn default() -> Self {
        Self {
            q: [[0.0; MAX_MODAL]; 4],
            v: [[0.0; MAX_MODAL]; 4],
        }
    }
}

/// One mode (a k >= 1 entry stands for its cos/sin pair), at the points the coach uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlexMode {
    pub k: usize,
    /// rad/s
    pub omega: f64,
    pub gyro: f64,
    pub damping: f64,
    /// Index of q (k = 0) or a (k >= 1; b at offset + 1) in the packed coordinates.
    pub offset: usize,
    /// (U_r, U_φ, U_y) at the left and right taping-line nodes.
    pub contact: [[f64; 3]; 2],
    /// Rim-section rotation per unit amplitude, left and right.
    pub rim: [f64; 2],
    /// Journal-centre translation per unit amplitude (k = 1), left and right.
    pub journal: [f64; 2],
    /// Axial journal translation per unit amplitude (k = 0), left and right.
    pub journal_axial: [f64; 2],
}

/// Deformation of one wheelset at its contacts and journals, frame A, index 0 left, 1 right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deformation {
    pub contact: [Vector3<f64>; 2],
    pub rim: [f64; 2],
    pub contact_rate: [Vector3<f64>; 2],
    pub rim_rate: [f64; 2],
    pub journal: [Vector3<f64>; 2],
    pub journal_rate: [Vector3<f64>; 2],
}

impl Default for Deformation {
    fn default() -> Self {
        Self {
            contact: [Vector3::zeros(); 2],
            rim: [0.0; 2],
            contact_rate: [Vector3::zeros(); 2],
            rim_rate: [0.0; 2],
            journal: [Vector3::zeros(); 2],
            journal_rate: [Vector3::zeros(); 2],
        }
    }
}

/// The modes of the coach's flexible wheelsets (the same for all four).
#[derive(Debug, Clone, PartialEq)]
pub struct FlexWheelsets {
    pub modes: Vec<FlexMode>,
    /// Real coordinates used per wheelset.
    pub n: usize,
    /// Highest modal frequency, rad/s, and highest k.
    pub omega_max: f64,
    pub k_max: usize,
    /// Largest Σ |U|² over the modes at a contact node (1/kg): the contact stiffness k on the
    /// rim raises the highest frequency to at most √(ω_max² + k Σ|U|²).
    pub contact_weight: f64,
    /// Journal deflection at which the primary springs carry their preload (set by the
    /// settle phase), frame A, per wheelset, left and right.
    pub journal_ref: [[Vector3<f64>; 2]; 4],
}

/// Why the modes cannot be attached.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{needed} modal coordinates per wheelset exceed the coach's {MAX_MODAL}: lower vehicle.wheelset_max_freq or vehicle.wheelset_harmonics"
)]
pub struct TooManyModes {
    pub needed: usize,
}

impl FlexWheelsets {
    /// From the modal model of the built-in wheelset ([`ModalWheelset::builtin`]).
    pub fn new(m: &ModalWheelset) -> Result<Self, TooManyModes> {
        let mut offset = 0;
        let mut modes = Vec::with_capacity(m.modes.len());
        for mode in &m.modes {
            let at = |p: usize| mode.at_point.get(p).copied().unwrap_or([0.0; 3]);
            let two = |v: &Vec<f64>| [v.first().copied().unwrap_or(0.0), v.get(1).copied().unwrap_or(0.0)];
            modes.push(FlexMode {
                k: mode.k,
                omega: mode.omega,
                gyro: mode.gyro,
                damping: mode.damping,
                offset,
                contact: [at(0), at(1)],
                rim: two(&mode.rim_rotation),
                journal: two(&mode.journal),
                journal_axial: two(&mode.journal_axial),
            });
            offset += if mode.k == 0 { 1 } else { 2 };
        }
        if offset > MAX_MODAL {
            return Err(TooManyModes { needed: offset });
        }
        let omega_max = modes.iter().map(|m| m.omega).fold(0.0, f64::max);
        let k_max = modes.iter().map(|m| m.k).max().unwrap_or(0);
        let contact_weight = (0..2)
            .map(|s| {
                modes
                    .iter()
                    .map(|m| m.contact[s].iter().map(|u| u * u).sum::<f64>())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        Ok(Self {
            modes,
            n: offset,
            omega_max,
            k_max,
            contact_weight,
            journal_ref: [[Vector3::zeros(); 2]; 4],
        })
    }

    /// Highest rate of the modal equations at spin Ω with a contact stiffness k_c on the rim,
    /// rad/s (for the sub-step count).
    pub fn rate(&self, spin: f64, contact_stiffness: f64) -> f64 {
        (self.omega_max * self.omega_max + contact_stiffness * self.contact_weight).sqrt()
            + 2.0 * self.k_max as f64 * spin.abs()
    }

    /// Deformation at the contacts and journals for coordinates q, rates v, spin Ω.
    pub fn deformation(&self, q: &[f64; MAX_MODAL], v: &[f64; MAX_MODAL], spin: f64) -> Deformation {
        let mut d = Deformation::default();
        for m in &self.modes {
            let o = m.offset;
            if m.k == 0 {
                let (a, ad) = (q[o], v[o]);
                for s in 0..2 {
                    let [ur, uf, uy] = m.contact[s];
                    d.contact[s] += Vector3::new(-uf * a, uy * a, -ur * a);
                    d.contact_rate[s] += Vector3::new(-uf * ad, uy * ad, -ur * ad);
                    d.rim[s] += m.rim[s] * a;
                    d.rim_rate[s] += m.rim[s] * ad;
                    d.journal[s].y += m.journal_axial[s] * a;
                    d.journal_rate[s].y += m.journal_axial[s] * ad;
                }
            } else {
                let kw = m.k as f64 * spin;
                let (a, b, ad, bd) = (q[o], q[o + 1], v[o], v[o + 1]);
                // Material rate of the amplitude: ẇ − ikΩw.
                let (am, bm) = (ad + kw * b, bd - kw * a);
                for s in 0..2 {
                    let [ur, uf, uy] = m.contact[s];
                    d.contact[s] += Vector3::new(uf * b, uy * a, -ur * a);
                    d.contact_rate[s] += Vector3::new(uf * bm, uy * am, -ur * am);
                    d.rim[s] += m.rim[s] * a;
                    d.rim_rate[s] += m.rim[s] * am;
                    let j = m.journal[s];
                    d.journal[s] += Vector3::new(-j * b, 0.0, -j * a);
                    d.journal_rate[s] += Vector3::new(-j * bd, 0.0, -j * ad);
                }
            }
        }
        d
    }

    /// Generalised forces of contact forces `f` (on the wheel, frame A) and journal forces `p`
    /// (on the wheelset, frame A), left and right, into `w`.
    pub fn forces(&self, f: &[Vector3<f64>; 2], p: &[Vector3<f64>; 2], w: &mut [f64; MAX_MODAL]) {
        for m in &self.modes {
            let o = m.offset;
            let (mut wa, mut wb) = (0.0, 0.0);
            for s in 0..2 {
                let [ur, uf, uy] = m.contact[s];
                let (fs, ps) = (&f[s], &p[s]);
                if m.k == 0 {
                    wa += -fs.z * ur - fs.x * uf + fs.y * uy + ps.y * m.journal_axial[s];
                } else {
                    wa += -fs.z * ur + fs.y * uy - ps.z * m.journal[s];
                    wb += fs.x * uf - ps.x * m.journal[s];
                }
            }
            w[o] = wa;
            if m.k > 0 {
                w[o + 1] = wb;
            }
        }
    }

    /// Stiffness (complex c) and damping (complex d) terms of a mode at spin Ω (module docs).
    fn terms(m: &FlexMode, spin: f64) -> ((f64, f64), (f64, f64)) {
        let (om, z) = (m.omega, m.damping);
        if m.k == 0 {
            return ((om * om, 0.0), (2.0 * z * om, 0.0));
        }
        let k = m.k as f64;
        (
            (
                om * om - k * k * spin * spin + 2.0 * k * m.gyro * spin * spin,
                -2.0 * z * om * k * spin,
            ),
            (2.0 * z * om, 2.0 * (m.gyro - k) * spin),
        )
    }

    /// Modal accelerations under generalised forces `w` into `acc`.
    pub fn accelerations(
        &self,
        q: &[f64; MAX_MODAL],
        v: &[f64; MAX_MODAL],
        spin: f64,
        w: &[f64; MAX_MODAL],
        acc: &mut [f64; MAX_MODAL],
    ) {
        for m in &self.modes {
            let o = m.offset;
            let ((cr, ci), (dr, di)) = Self::terms(m, spin);
            if m.k == 0 {
                acc[o] = w[o] - dr * v[o] - cr * q[o];
            } else {
                let (a, b, ad, bd) = (q[o], q[o + 1], v[o], v[o + 1]);
                acc[o] = w[o] - (dr * ad - di * bd) - (cr * a - ci * b);
                acc[o + 1] = w[o + 1] - (dr * bd + di * ad) - (cr * b + ci * a);
            }
        }
    }

    /// The static coordinates under generalised forces `w` at spin Ω (c w = W), into `q`.
    pub fn static_coordinates(&self, spin: f64, w: &[f64; MAX_MODAL], q: &mut [f64; MAX_MODAL]) {
        for m in &self.modes {
            let o = m.offset;
            let ((cr, ci), _) = Self::terms(m, spin);
            if m.k == 0 {
                q[o] = w[o] / cr;
            } else {
                let den = cr * cr + ci * ci;
                let (wa, wb) = (w[o], w[o + 1]);
                q[o] = (wa * cr + wb * ci) / den;
                q[o + 1] = (wb * cr - wa * ci) / den;
            }
        }
    }
}
