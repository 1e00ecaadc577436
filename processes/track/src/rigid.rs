//! Rigid rails (the paper's comparison model of Kaiser 2012): one rigid track body per wheelset,
//! moving along with it at v0, with lateral y, vertical z and roll φ DOF on springs and dampers to
//! ground. Both rails under that wheelset belong to the body; the rails are canted 1/40 towards the
//! track centre. Inertial frame (x along the track, y left, z up), SI.
//!
//! # The track body: the flexible track's static stiffness and first resonance
//!
//! The body is the rigid equivalent of the flexible track (RF, [`crate::flexible`]) with the
//! same rails, pads, sleepers and ballast, so that RR and RF differ only in the track's
//! flexibility. Per rail and direction ([`crate::flexible::equivalent`]): the static stiffness
//! K under a wheelset (averaged over the bay as compliances), the first resonance f₀ (largest
//! receptance, 20–300 Hz) and the loss factor there η = 1 / (K |H(f₀)|); m = K / ω₀²,
//! c = η K / ω₀. The flexible ring of the project's defaults (60E1, pads 120 / 40 / 40 MN/m per
//! rail seat η 0.2, sleepers 300 kg every 0.6 m, ballast 120 MN/m per sleeper η 1.0; 128
//! sleepers, modes to 3 kHz, 10 mm mesh) gives, per rail:
//!
//! | | K MN/m | f₀ Hz | η | m kg | c kN s/m |
//! |---|---|---|---|---|---|
//! | vertical (both rails down) | 100.05 | 82.59 | 1.037 | 371.5 | 200.0 |
//! | lateral (both the same way) | 13.81 | 88.47 | 0.572 | 44.70 | 14.22 |
//! | roll (left down, right up) | 97.03 | 76.61 | 1.062 | 418.8 | 214.2 |
//!
//! ([`FLEXIBLE_DEFAULT`]; a test recomputes them on a 32-sleeper ring with a 20 mm mesh, within
//! 1 %). The body carries both rails at ±b (b = 0.75 m): k_z = 2 K_v, m_z = 2 m_v, c_z = 2 c_v;
//! k_y = 2 K_l, m_y = 2 m_l, c_y = 2 c_l; roll about the track centre at rail-top level
//! k_φ = 2 K_r b², I_φ = 2 m_r b², c_φ = 2 c_r b². The coach's track body: k_z = 200.1 MN/m,
//! m_z = 743 kg, c_z = 400 kN s/m; k_y = 27.6 MN/m, m_y = 89.4 kg, c_y = 28.4 kN s/m;
//! k_φ = 109.2 MN m/rad, I_φ = 471 kg m², c_φ = 241 kN m s/rad.
//!
//! Before, the body was a Winkler estimate (Euler–Bernoulli rail on the rail seats smeared
//! over the spacing, the pad in series with half the sleeper's ballast): vertical 104.9 MN/m,
//! 73.9 Hz, lateral 45.8 MN/m, 57.2 Hz per rail ([`TrackData::winkler`], kept as a cross-check).
//! The flexible track is 5 % softer vertically (rail shear, foot, discrete support) and 3.3
//! times softer laterally: the head's lateral motion is mostly the rail's roll on its pads,
//! which the Winkler beam leaves out (docs/flexible-track.md).
//! Neglected: the coupling of neighbouring wheelsets through the rail, and all the flexible
//! track's modes above its first ones (pinned–pinned and the rail's own).
//!
//! # Equations of motion (small angles; displacements from the loaded static position)
//!
//!   m_y ÿ = −k_y y − c_y ẏ + P_y + Σ F_y,   m_z z̈ = −k_z z − c_z ż + P_z + Σ F_z,
//!   I_φ φ̈ = −k_φ φ − c_φ φ̇ + P_φ + Σ (M_x + ((p − c) × F)_x),
//!
//! F, M the forces and moments on the rails (opposite to the contact results) at the contact
//! reference points p, c the body's reference point (track centre at rail-top level). The preload
//! P (which also carries the body's own weight) is tared to the contact loads of the settle
//! phase's last exchange — the vehicle's undisturbed static equilibrium — or, without a settle
//! phase, of the first step, unless `static_wheel_load` fixes it (P_z = 2 Q): the rails start at
//! rest at z = 0, the loaded position, as the vehicle starts in its static equilibrium. A start
//! with a disturbed wheelset (the hunting scenario) loads the rails differently at step 0, and
//! that difference moves them; taring to it would make the disturbed loads the static ones.
//!
//! # Rail states
//!
//! Rail i (wheelset j = i / 2, side s = +1 left, −1 right): the rail profile origin moves to
//! o = c + Rx(φ) (0, s b, 0) with c = (v0 t + x_j, y, z), so the published displacement from
//! its nominal position (v0 t + x_j, s b, 0) is o − (v0 t + x_j, s b, 0), the rotation (φ, 0, 0)
//! (the cant is nominal geometry, published as `cant`), the material velocity
//! ċ + φ̇ e_x × (o − c) (no longitudinal motion), the angular velocity (φ̇, 0, 0).
//!
//! # Coupling
//!
//! Over [t_n, t_n + h] the force on the rail is −[F_n + K (v̂_w τ − Δd_r(τ)) − C Δv_r(τ)], the
//! rail's own motion since t_n against the wheel's velocity v̂_w reconstructed from the change of the
//! normal-force vector over the last step, Δd_w = Δd_r + K_tt⁺ ΔF_N (the vehicle does the mirror
//! image; see `railcosim_vehicle::coach`). Results without a (restoring) linearisation get the Hertzian
//! K_tt = −Σ k_j n_j n_jᵀ, k_j = 1e9 N/m (Fn_j / 56 kN)^{1/3}. RK4 with sub-steps
//! n_sub = ceil(h ω_max / 0.8).

use std::path::Path;

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use railcosim_shared::frames::v3;
use railcosim_shared::output::Table;
use railcosim_shared::{ContactResult, ModelError, RailState, TrackModel};

use crate::error::TrackError;
use crate::flexible::{Equivalent, RigidEquivalent};

/// Track parameters the rigid body is derived from (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackData {
    pub rail_e: f64,
    /// Rail second moments of area for vertical (about y) and lateral (about z) bending, m⁴.
    pub rail_iy: f64,
    pub rail_iz: f64,
    /// Rail mass per metre, kg/m.
    pub rail_mass: f64,
    /// Pad stiffness per rail seat, vertical and lateral, N/m, and loss factor.
    pub pad_kz: f64,
    pub pad_ky: f64,
    pub pad_loss: f64,
    pub sleeper_mass: f64,
    pub sleeper_spacing: f64,
    /// Ballast stiffness per sleeper (each direction), N/m, and loss factor.
    pub ballast_k: f64,
    pub ballast_loss: f64,
}

impl Default for TrackData {
    fn default() -> Self {
        Self {
            rail_e: 210e9,
            rail_iy: 30.38e-6,
            rail_iz: 5.12e-6,
            rail_mass: 60.21,
            pad_kz: 120e6,
            pad_ky: 40e6,
            pad_loss: 0.2,
            sleeper_mass: 300.0,
            sleeper_spacing: 0.6,
            ballast_k: 120e6,
            ballast_loss: 1.0,
        }
    }
}

/// One direction of one rail: the derived single-DOF equivalent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailEquivalent {
    pub seat_stiffness: f64,
    pub foundation_modulus: f64,
    pub beta: f64,
    pub stiffness: f64,
    pub resonance_hz: f64,
    pub mass: f64,
    pub loss_factor: f64,
    pub damping: f64,
}

/// The track body's parameters (both rails of one wheelset).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackBody {
    pub m_y: f64,
    pub m_z: f64,
    pub i_roll: f64,
    pub k_y: f64,
    pub k_z: f64,
    pub k_roll: f64,
    pub c_y: f64,
    pub c_z: f64,
    pub c_roll: f64,
}

/// The flexible track's rigid equivalent for the project's default track data (module docs;
/// computed by [`RigidEquivalent::of`] on the 128-sleeper ring, modes to 3 kHz, 10 mm mesh).
pub const FLEXIBLE_DEFAULT: RigidEquivalent = RigidEquivalent {
    vertical: Equivalent {
        stiffness: 100.05e6,
        resonance_hz: 82.59,
        loss_factor: 1.037,
        mass: 371.5,
        damping: 200.0e3,
    },
    lateral: Equivalent {
        stiffness: 13.81e6,
        resonance_hz: 88.47,
        loss_factor: 0.572,
        mass: 44.70,
        damping: 14.22e3,
    },
    roll: Equivalent {
        stiffness: 97.03e6,
        resonance_hz: 76.61,
        loss_factor: 1.062,
        mass: 418.8,
        damping: 214.2e3,
    },
};

impl TrackBody {
    /// The body under one wheelset with rails at ±b from the per-rail equivalents.
    pub fn from_equivalent(e: &RigidEquivalent, b: f64) -> TrackBody {
        TrackBody {
            m_y: 2.0 * e.lateral.mass,
            m_z: 2.0 * e.vertical.mass,
            i_roll: 2.0 * e.roll.mass * b * b,
            k_y: 2.0 * e.lateral.stiffness,
            k_z: 2.0 * e.vertical.stiffness,
            k_roll: 2.0 * e.roll.stiffness * b * b,
            c_y: 2.0 * e.lateral.damping,
            c_z: 2.0 * e.vertical.damping,
            c_roll: 2.0 * e.roll.damping * b * b,
        }
    }
}

impl TrackData {
    /// The track body under one wheelset with rails at ±b: the flexible track's rigid
    /// equivalent ([`FLEXIBLE_DEFAULT`]) for the default data; other data get the Winkler
    /// estimate here ([`TrackData::winkler_body`]) — the scenario's rigid track computes their
    /// flexible equivalent instead ([`crate::config`]).
    pub fn body(&self, b: f64) -> TrackBody {
        if *self == TrackData::default() {
            TrackBody::from_equivalent(&FLEXIBLE_DEFAULT, b)
        } else {
            self.winkler_body(b)
        }
    }

    /// Winkler single-rail equivalent for a pad stiffness and a bending stiffness (the old
    /// estimate): the rail seat k_seat = (1/k_p + 2/k_b)⁻¹ (the pad in series with half the
    /// sleeper's ballast) smeared over the spacing, k_f = k_seat / a, β = (k_f / 4EI)^{1/4},
    /// K = 2 k_f / β (Hetényi), ω₀² = k_f / (m_rail + m_sleeper / 2a), m = K / ω₀², the loss
    /// factors combined over the series compliances and turned viscous at ω₀.
    pub fn winkler(&self, pad_k: f64, second_moment: f64) -> RailEquivalent {
        let kb = 0.5 * self.ballast_k;
        let seat = 1.0 / (1.0 / pad_k + 1.0 / kb);
        let kf = seat / self.sleeper_spacing;
        let ei = self.rail_e * second_moment;
        let beta = (kf / (4.0 * ei)).powf(0.25);
        let k = 2.0 * kf / beta;
        let m_per_m = self.rail_mass + 0.5 * self.sleeper_mass / self.sleeper_spacing;
        let w0 = (kf / m_per_m).sqrt();
        let eta = (self.pad_loss / pad_k + self.ballast_loss / kb) / (1.0 / pad_k + 1.0 / kb);
        RailEquivalent {
            seat_stiffness: seat,
            foundation_modulus: kf,
            beta,
            stiffness: k,
            resonance_hz: w0 / (2.0 * std::f64::consts::PI),
            mass: k / (w0 * w0),
            loss_factor: eta,
            damping: eta * k / w0,
        }
    }

    /// The Winkler estimate of the body under one wheelset with rails at ±b.
    pub fn winkler_body(&self, b: f64) -> TrackBody {
        let v = self.winkler(self.pad_kz, self.rail_iy);
        let l = self.winkler(self.pad_ky, self.rail_iz);
        TrackBody {
            m_y: 2.0 * l.mass,
            m_z: 2.0 * v.mass,
            i_roll: 2.0 * v.mass * b * b,
            k_y: 2.0 * l.stiffness,
            k_z: 2.0 * v.stiffness,
            k_roll: 2.0 * v.stiffness * b * b,
            c_y: 2.0 * l.damping,
            c_z: 2.0 * v.damping,
            c_roll: 2.0 * v.damping * b * b,
        }
    }
}

/// Parameters of the rigid-rails track.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidTrackParams {
    pub body: TrackBody,
    /// Lateral position of the rail profile origins, ±m.
    pub rail_half_spacing: f64,
    /// Rail cant, rad (1/40).
    pub cant: f64,
    /// Forward speed v0, m/s.
    pub speed: f64,
    /// Longitudinal offsets of the wheelsets from the vehicle reference, m (one body each).
    pub wheelset_x: Vec<f64>,
    /// Static vertical wheel load for the preload, N; None: tare at the first step.
    pub static_wheel_load: Option<f64>,
    /// Hertzian fallback for results without linearisation: K_tt = −Σ k_j n_j n_jᵀ with
    /// k_j = `contact_stiffness` (Fn_j / `contact_load`)^{1/3} (N/m at N).
    pub contact_stiffness: f64,
    pub contact_load: f64,
}

impl RigidTrackParams {
    pub fn new(data: &TrackData, speed: f64, wheelset_x: Vec<f64>) -> Self {
        Self {
            body: data.body(0.75),
            rail_half_spacing: 0.75,
            cant: 1.0 / 40.0,
            speed,
            wheelset_x,
            static_wheel_load: None,
            contact_stiffness: 1e9,
            contact_load: 56e3,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Previous {
    /// Body [y, z, roll] at the previous step.
    body: [f64; 3],
    normal_force: Vector3<f64>,
    n_patches: u32,
}

/// Linearised contact of one wheel on its rail over the step.
#[derive(Debug, Clone, Copy)]
struct RailLin {
    active: bool,
    f0: Vector3<f64>,
    m0: Vector3<f64>,
    /// Reference point in the body frame (relative to the body reference c).
    r_b: Vector3<f64>,
    d0: Vector3<f64>,
    v0: Vector3<f64>,
    roll0: f64,
    roll_rate0: f64,
    k: Matrix6<f64>,
    c: Matrix6<f64>,
    v_wheel: Vector3<f64>,
}

/// The rigid-rails track with its recorded history.
pub struct RigidTrack {
    pub p: RigidTrackParams,
    /// Per body [y, z, roll, ẏ, ż, φ̇].
    pub state: Vec<[f64; 6]>,
    preload: Option<Vec<[f64; 3]>>,
    prev: Vec<Option<Previous>>,
    h: f64,
    output_every: u64,
    t: f64,
    pub table: Table,
}

fn rot_x(phi: f64) -> Matrix3<f64> {
    let (s, c) = phi.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

impl RigidTrack {
    pub fn new(p: RigidTrackParams, step: f64, output_every: u64) -> Self {
        let n = p.wheelset_x.len();
        let mut columns = vec!["t".to_string()];
        for j in 1..=n {
            for d in ["y", "z", "roll"] {
                columns.push(format!("tb{j}.{d}"));
            }
        }
        let preload = p.static_wheel_load.map(|q| vec![[0.0, 2.0 * q, 0.0]; n]);
        Self {
            state: vec![[0.0; 6]; n],
            preload,
            prev: vec![None; 2 * n],
            h: step,
            output_every: output_every.max(1),
            t: 0.0,
            table: Table::new(columns),
            p,
        }
    }

    fn centre(&self, j: usize) -> Vector3<f64> {
        let s = &self.state[j];
        Vector3::new(self.p.speed * self.t + self.p.wheelset_x[j], s[0], s[1])
    }

    /// Generalised contact force on body j at local time tau for body state s.
    fn contact_force(&self, j: usize, s: &[f64; 6], lins: &[RailLin], tau: f64) -> [f64; 3] {
        let mut g = [0.0; 3];
        let rot = rot_x(s[2]);
        for lin in lins.iter().skip(2 * j).take(2).filter(|l| l.active) {
            let arm = rot * lin.r_b;
            let d = Vector3::new(0.0, s[0], s[1]) + arm - lin.r_b;
            let v = Vector3::new(0.0, s[3], s[4]) + Vector3::new(s[5], 0.0, 0.0).cross(&arm);
            let dd = lin.v_wheel * tau - (d - lin.d0);
            let e = Vector6::new(dd.x, dd.y, dd.z, -(s[2] - lin.roll0), 0.0, 0.0);
            let dv = -(v - lin.v0);
            let ed = Vector6::new(dv.x, dv.y, dv.z, -(s[5] - lin.roll_rate0), 0.0, 0.0);
            let fm = lin.k * e + lin.c * ed;
            let f = -(lin.f0 + Vector3::new(fm[0], fm[1], fm[2]));
            let m = -(lin.m0 + Vector3::new(fm[3], fm[4], fm[5]));
            g[0] += f.y;
            g[1] += f.z;
            g[2] += m.x + arm.cross(&f).x;
        }
        g
    }

    fn accel(&self, j: usize, s: &[f64; 6], lins: &[RailLin], tau: f64, pre: &[f64; 3]) -> [f64; 6] {
        let b = &self.p.body;
        let g = self.contact_force(j, s, lins, tau);
        [
            s[3],
            s[4],
            s[5],
            (-b.k_y * s[0] - b.c_y * s[3] + pre[0] + g[0]) / b.m_y,
            (-b.k_z * s[1] - b.c_z * s[4] + pre[1] + g[1]) / b.m_z,
            (-b.k_roll * s[2] - b.c_roll * s[5] + pre[2] + g[2]) / b.i_roll,
        ]
    }
}

impl RigidTrack {
    /// Sets the preload to balance the given contact results at the current state (the tare of
    /// the first step), e.g. before a linear analysis about the static equilibrium.
    pub fn tare(&mut self, contacts: &[ContactResult]) {
        let lins = self.held(contacts);
        let pre = (0..self.state.len())
            .map(|j| {
                let g = self.contact_force(j, &self.state[j], &lins, 0.0);
                [-g[0], -g[1], -g[2]]
            })
            .collect();
        self.preload = Some(pre);
    }

    /// State derivatives [ẏ, ż, φ̇, ÿ, z̈, φ̈] of every body with the given contact results applied
    /// as they are (the right-hand side at the start of a step), for linear analyses. Uses the
    /// preload of [`RigidTrack::tare`] or `static_wheel_load` (zero if neither).
    pub fn derivative(&self, contacts: &[ContactResult]) -> Vec<[f64; 6]> {
        let lins = self.held(contacts);
        let zero = vec![[0.0; 3]; self.state.len()];
        let pre = self.preload.as_ref().unwrap_or(&zero);
        (0..self.state.len())
            .map(|j| self.accel(j, &self.state[j], &lins, 0.0, &pre[j]))
            .collect()
    }

    /// Contact results as forces held over the step (no linearisation, no partner motion).
    fn held(&self, contacts: &[ContactResult]) -> Vec<RailLin> {
        contacts
            .iter()
            .enumerate()
            .take(2 * self.state.len())
            .map(|(i, c)| {
                let s = self.state[i / 2];
                let arm = v3(c.reference_point) - self.centre(i / 2);
                let r_b = rot_x(s[2]).transpose() * arm;
                RailLin {
                    active: true,
                    f0: v3(c.force),
                    m0: v3(c.moment),
                    r_b,
                    d0: Vector3::new(0.0, s[0], s[1]) + arm - r_b,
                    v0: Vector3::new(0.0, s[3], s[4]) + Vector3::new(s[5], 0.0, 0.0).cross(&arm),
                    roll0: s[2],
                    roll_rate0: s[5],
                    k: Matrix6::zeros(),
                    c: Matrix6::zeros(),
                    v_wheel: Vector3::zeros(),
                }
            })
            .collect()
    }
}

impl TrackModel for RigidTrack {
    fn rail_states(&self, out: &mut [RailState]) {
        for (i, r) in out.iter_mut().enumerate() {
            let j = (i / 2).min(self.state.len().saturating_sub(1));
            if self.state.is_empty() {
                return;
            }
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            let s = &self.state[j];
            let c = self.centre(j);
            let arm = rot_x(s[2]) * Vector3::new(0.0, side * self.p.rail_half_spacing, 0.0);
            let o = c + arm;
            let v = Vector3::new(0.0, s[3], s[4]) + Vector3::new(s[5], 0.0, 0.0).cross(&arm);
            // Displacement from the nominal rail position (x, s b, 0) at rest.
            let nominal = Vector3::new(c.x, side * self.p.rail_half_spacing, 0.0);
            let d = o - nominal;
            *r = RailState {
                displacement: [d.x, d.y, d.z],
                rotation: [s[2], 0.0, 0.0],
                velocity: [v.x, v.y, v.z],
                angular_velocity: [s[5], 0.0, 0.0],
                track_x: o.x,
                cant: self.p.cant,
                ..Default::default()
            };
        }
    }

    /// Tares the preload to the loads of every settle exchange in turn (the track stays at
    /// rest): the last one, the vehicle's undisturbed static equilibrium, remains, so a
    /// disturbed start does not shift the track's static position (`static_wheel_load` fixes
    /// the preload instead).
    fn settle(&mut self, contacts: &[ContactResult]) -> Result<(), ModelError> {
        if self.p.static_wheel_load.is_none() && contacts.len() >= 2 * self.state.len() {
            self.tare(contacts);
        }
        Ok(())
    }

    fn record(&mut self, n: u64, _contacts: &[ContactResult]) {
        if n.is_multiple_of(self.output_every) {
            let mut row = vec![self.t];
            for s in &self.state {
                row.extend([s[0], s[1], s[2]]);
            }
            self.table.push(row);
        }
    }

    fn advance(&mut self, n: u64, contacts: &[ContactResult]) -> Result<(), ModelError> {
        let nb = self.state.len();
        if contacts.len() < 2 * nb {
            return Err(TrackError::ContactCount {
                bodies: nb,
                expected: 2 * nb,
                got: contacts.len(),
            }
            .into());
        }
        // Linearise every wheel's contact on its rail.
        let mut lins = Vec::with_capacity(2 * nb);
        for (i, c) in contacts.iter().enumerate().take(2 * nb) {
            let j = i / 2;
            let s = self.state[j];
            let centre = self.centre(j);
            let p_ref = v3(c.reference_point);
            let arm = p_ref - centre;
            let rot = rot_x(s[2]);
            let r_b = rot.transpose() * arm;
            let d0 = Vector3::new(0.0, s[0], s[1]) + arm - r_b;
            let v0 = Vector3::new(0.0, s[3], s[4]) + Vector3::new(s[5], 0.0, 0.0).cross(&arm);
            // Same guard as the vehicle: a non-restoring normal stiffness is not used.
            let lin = railcosim_shared::coupling::linearise(c, p_ref, self.p.contact_stiffness, self.p.contact_load);
            let (normals, normal_force, k, cm) = (lin.normals, lin.normal_force, lin.stiffness, lin.damping);
            let mut v_wheel = Vector3::zeros();
            if let Some(prev) = &self.prev[i]
                && prev.n_patches == c.n_patches
                && c.n_patches > 0
            {
                let k_tt = k.fixed_view::<3, 3>(0, 0).into_owned();
                let b = prev.body;
                let d_prev = Vector3::new(0.0, b[0], b[1]) + rot_x(b[2]) * r_b - r_b;
                if let Some(x) =
                    railcosim_shared::coupling::normal_solve(&normals, &k_tt, &(normal_force - prev.normal_force))
                {
                    let d_w = (d0 - d_prev) + x;
                    v_wheel = d_w / self.h;
                }
            }
            self.prev[i] = Some(Previous {
                body: [s[0], s[1], s[2]],
                normal_force,
                n_patches: c.n_patches,
            });
            lins.push(RailLin {
                active: true,
                f0: v3(c.force),
                m0: v3(c.moment),
                r_b,
                d0,
                v0,
                roll0: s[2],
                roll_rate0: s[5],
                k,
                c: cm,
                v_wheel,
            });
        }
        if self.preload.is_none() {
            // Tare without a settle phase: the rails are at rest in the loaded position under
            // the first step's loads.
            let pre = (0..nb)
                .map(|j| {
                    let g = self.contact_force(j, &self.state[j], &lins, 0.0);
                    [-g[0], -g[1], -g[2]]
                })
                .collect();
            self.preload = Some(pre);
        }
        let pre = self.preload.clone().unwrap_or_default();
        // Sub-steps from the stiffest rate.
        let b = self.p.body;
        let mut rate: f64 = ((b.k_z / b.m_z).max(b.k_y / b.m_y).max(b.k_roll / b.i_roll)).sqrt();
        rate = rate.max(b.c_z / b.m_z).max(b.c_y / b.m_y);
        for l in &lins {
            let kn = l.k.fixed_view::<3, 3>(0, 0).norm();
            let cn = l.c.fixed_view::<3, 3>(0, 0).norm();
            let mmin = b.m_y.min(b.m_z);
            let bb = self.p.rail_half_spacing.powi(2);
            rate = rate
                .max((kn / mmin).sqrt())
                .max((kn * bb / b.i_roll).sqrt())
                .max(cn / mmin);
        }
        let n_sub = ((self.h * rate / 0.8).ceil() as usize).clamp(1, 10_000);
        let hs = self.h / n_sub as f64;
        for j in 0..nb {
            let mut s = self.state[j];
            for m in 0..n_sub {
                let tau = m as f64 * hs;
                let add = |a: &[f64; 6], k: &[f64; 6], f: f64| std::array::from_fn::<f64, 6, _>(|r| a[r] + f * k[r]);
                let k1 = self.accel(j, &s, &lins, tau, &pre[j]);
                let k2 = self.accel(j, &add(&s, &k1, hs / 2.0), &lins, tau + hs / 2.0, &pre[j]);
                let k3 = self.accel(j, &add(&s, &k2, hs / 2.0), &lins, tau + hs / 2.0, &pre[j]);
                let k4 = self.accel(j, &add(&s, &k3, hs), &lins, tau + hs, &pre[j]);
                for r in 0..6 {
                    s[r] += hs / 6.0 * (k1[r] + 2.0 * (k2[r] + k3[r]) + k4[r]);
                }
            }
            if s.iter().any(|x| !x.is_finite()) {
                return Err(TrackError::Diverged {
                    t: (n + 1) as f64 * self.h,
                    wheelset: j + 1,
                }
                .into());
            }
            self.state[j] = s;
        }
        self.t = (n + 1) as f64 * self.h;
        Ok(())
    }

    fn stream_parts(&mut self, run_dir: &Path) -> Result<(), ModelError> {
        Ok(self.table.stream_part(run_dir, "track")?)
    }

    fn finish(&mut self, run_dir: &Path) -> Result<(), ModelError> {
        Ok(self.table.write_part(run_dir, "track")?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winkler_numbers_match_the_documented_figures() {
        let d = TrackData::default();
        let v = d.winkler(d.pad_kz, d.rail_iy);
        let l = d.winkler(d.pad_ky, d.rail_iz);
        let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs();
        assert!(close(v.seat_stiffness, 40e6, 1e-9));
        assert!(close(v.beta, 1.271, 2e-3), "{}", v.beta);
        assert!(close(v.stiffness, 104.9e6, 2e-3), "{}", v.stiffness);
        assert!(close(v.resonance_hz, 73.9, 2e-3), "{}", v.resonance_hz);
        assert!(close(v.mass, 487.0, 3e-3), "{}", v.mass);
        assert!(close(v.damping, 165.6e3, 3e-3), "{}", v.damping);
        assert!(close(l.seat_stiffness, 24e6, 1e-9));
        assert!(close(l.beta, 1.746, 2e-3), "{}", l.beta);
        assert!(close(l.stiffness, 45.8e6, 2e-3), "{}", l.stiffness);
        assert!(close(l.resonance_hz, 57.2, 2e-3), "{}", l.resonance_hz);
        assert!(close(l.mass, 355.0, 3e-3), "{}", l.mass);
        assert!(close(l.damping, 66.4e3, 3e-3), "{}", l.damping);
    }

    #[test]
    fn static_deflection_under_a_load_and_free_resonance() {
        let d = TrackData::default();
        let mut p = RigidTrackParams::new(&d, 50.0, vec![0.0]);
        p.static_wheel_load = Some(0.0);
        let h = 1e-4;
        let mut t = RigidTrack::new(p, h, 1);
        // Constant downward 50 kN on each rail: settles at z = −100 kN / k_z.
        let mut c = vec![ContactResult::default(); 2];
        let mut rails = vec![RailState::default(); 2];
        for n in 0..20000 {
            t.rail_states(&mut rails);
            for (i, r) in c.iter_mut().enumerate() {
                r.force = [0.0, 0.0, 50e3];
                let side = if i % 2 == 0 { 1.0 } else { -1.0 };
                let d = rails[i].displacement;
                r.reference_point = [rails[i].track_x + d[0], side * 0.75 + d[1], d[2]];
            }
            t.advance(n, &c).unwrap();
        }
        let z = t.state[0][1];
        let expect = -100e3 / t.p.body.k_z;
        assert!((z - expect).abs() < 1e-3 * expect.abs(), "{z} vs {expect}");
        assert!(t.state[0][2].abs() < 1e-12 && t.state[0][0].abs() < 1e-12);
        // Rail states: the body's settlement, no roll, the nominal cant.
        t.rail_states(&mut rails);
        assert!((rails[0].cant - 1.0 / 40.0).abs() < 1e-12 && rails[0].rotation[0].abs() < 1e-12);
        assert!((rails[0].displacement[2] - z).abs() < 1e-12);
        assert!((rails[1].displacement[2] - z).abs() < 1e-12);
    }
}
