//! The modal model of the flexible wheelset in the axle frame (Kaiser 2012 §2.1, eqs. 19–20).
//!
//! Frame: the floating (axle) frame follows the rigid-body motion of the wheelset but not its
//! spin χ, so the contact (at the bottom, axle-frame azimuth φ = 0, where e_r points down)
//! stays at a fixed place of the mode shapes. (e_r, e_φ, e_y) is right-handed; at φ = 0,
//! e_r = −z and e_φ = −x (the rolling direction reversed).
//!
//! Coordinates: one q per k = 0 mode; per k >= 1 pair the axle-frame amplitudes (a, b) of
//!   u_r = U_r (a cos kφ + b sin kφ), u_φ = U_φ (a sin kφ − b cos kφ), u_y = U_y (a cos kφ + b sin kφ),
//! w = a + i b. In the body (material) frame the pair z = e^(−ikχ) w obeys
//!   z̈ + 2iγΩ ż + ω² z = Z                  (Coriolis with the factor γ of [`super::model`])
//! so that in the axle frame (χ̇ = Ω constant over a step)
//!   ẅ + 2i(γ − k)Ω ẇ + (ω² − k²Ω² + 2kγΩ²) w + 2ζω (ẇ − ikΩ w) = W,
//! with the free frequencies √(ω² + γ²Ω²) ± (k − γ)Ω. The modal damping ζ acts in the material
//! (rotating damping) and is a parameter (0.1 % assumed by default: [`DEFAULT_DAMPING`]).
//! Centrifugal stiffening and spin softening are neglected (O(Ω²/ω²)); the k = 0 modes are
//! not coupled by the spin. The rigid-body motion is not part of the modal model (the
//! vehicle's rigid wheelset carries it); the forces are self-equilibrated on the elastic part,
//! i.e. projected on the mass-normalised elastic modes only.
//!
//! Generalised forces: a point force (F_r, F_φ, F_y) at a node and azimuth φ gives
//!   W_a = F_r U_r cos kφ + F_φ U_φ sin kφ + F_y U_y cos kφ,
//!   W_b = F_r U_r sin kφ − F_φ U_φ cos kφ + F_y U_y sin kφ
//! (k = 0: W = F·U). A bearing force P_down (along e_r(0)) and P_2 (along e_φ(0)) spread over a
//! journal circle acts on k = 1 only: (W_a, W_b) = (P_down, P_2) mean((U_r − U_φ)/2); an axial
//! bearing force P_y on k = 0 only: W = P_y mean(U_y).
//! Energy of the elastic motion (in the material frame, conserved without damping and forces):
//!   E = Σ_k=0 ½(q̇² + ω²q²) + Σ_k>=1 ½(|ẇ − ikΩw|² + ω²|w|²).
//! Time step: the implicit midpoint rule (conserves that quadratic invariant exactly).

use nalgebra::Complex;

use super::model::ModeSet;
use super::statics::section_rotation;

/// Modal damping ratio assumed when none is given (0.1 %).
pub const DEFAULT_DAMPING: f64 = 0.001;

type C = Complex<f64>;

/// One mode (a k >= 1 entry stands for its cos/sin pair).
#[derive(Debug, Clone)]
pub struct ModalMode {
    pub k: usize,
    /// rad/s
    pub omega: f64,
    pub gyro: f64,
    pub damping: f64,
    /// (U_r, U_φ, U_y) at each observation point (contact nodes).
    pub at_point: Vec<[f64; 3]>,
    /// Rim-section rotation (rad, r → y) per unit a at φ = 0, per observation point.
    pub rim_rotation: Vec<f64>,
    /// mean((U_r − U_φ)/2) over each journal's nodes (k = 1), else 0.
    pub journal: Vec<f64>,
    /// mean(U_y) over each journal's nodes (k = 0), else 0.
    pub journal_axial: Vec<f64>,
}

/// The modal wheelset: modes and their state.
#[derive(Debug, Clone)]
pub struct ModalWheelset {
    pub modes: Vec<ModalMode>,
    /// w (k >= 1) or q (k = 0, imaginary part unused).
    pub q: Vec<C>,
    pub v: Vec<C>,
}

impl ModalWheelset {
    /// From computed modes; `points` the observation/contact nodes, `rims` the rim nodes of each
    /// point (for the section rotation), `journals` the node sets of the journal circles.
    pub fn new(
        set: &ModeSet,
        points: &[usize],
        rims: &[Vec<usize>],
        journals: &[Vec<usize>],
        damping: f64,
    ) -> ModalWheelset {
        let modes: Vec<ModalMode> = set
            .modes
            .iter()
            .map(|m| ModalMode {
                k: m.k,
                omega: 2.0 * std::f64::consts::PI * m.frequency_hz,
                gyro: m.gyro,
                damping,
                at_point: points.iter().map(|&n| m.shape[n]).collect(),
                rim_rotation: rims.iter().map(|r| section_rotation(&set.mesh, &m.shape, r)).collect(),
                journal: journals
                    .iter()
                    .map(|j| {
                        if m.k == 1 && !j.is_empty() {
                            j.iter().map(|&n| 0.5 * (m.shape[n][0] - m.shape[n][1])).sum::<f64>() / j.len() as f64
                        } else {
                            0.0
                        }
                    })
                    .collect(),
                journal_axial: journals
                    .iter()
                    .map(|j| {
                        if m.k == 0 && !j.is_empty() {
                            j.iter().map(|&n| m.shape[n][2]).sum::<f64>() / j.len() as f64
                        } else {
                            0.0
                        }
                    })
                    .collect(),
            })
            .collect();
        let n = modes.len();
        ModalWheelset {
            modes,
            q: vec![C::new(0.0, 0.0); n],
            v: vec![C::new(0.0, 0.0); n],
        }
    }

    /// The modal model of the built-in wheelset's modes: observation points at the two taping
    /// lines (r = 0.46 m, y = ±0.75 m: left, right), the rims r >= 0.40 m for their section
    /// rotation, the journal circles at ±1.0 m (left, right).
    pub fn builtin(set: &ModeSet, damping: f64) -> ModalWheelset {
        use super::statics::{builtin_case, nearest, rim_nodes};
        let case = builtin_case(&set.section, 1.0, set.harmonics);
        let m = &set.mesh;
        let points: Vec<usize> = case.contacts.iter().map(|&p| nearest(m, p)).collect();
        let rims = vec![rim_nodes(m, 1.0), rim_nodes(m, -1.0)];
        let journals: Vec<Vec<usize>> = case
            .journals
            .iter()
            .map(|j| {
                (0..m.nodes.len())
                    .filter(|&i| {
                        (m.nodes[i][0] - j[0]).abs() < 1e-7 && (m.nodes[i][1] - j[1]).abs() <= 0.5 * j[2] + 1e-7
                    })
                    .collect()
            })
            .collect();
        ModalWheelset::new(set, &points, &rims, &journals, damping)
    }

    /// Generalised forces of point forces (F_r, F_φ, F_y) at the observation points (azimuth φ)
    /// and bearing forces (down, along e_φ(0), axial) at the journals.
    pub fn forces(&self, point: &[([f64; 3], f64)], journal: &[[f64; 3]]) -> Vec<C> {
        self.modes
            .iter()
            .map(|m| {
                let kf = m.k as f64;
                let mut w = C::new(0.0, 0.0);
                for (p, (f, phi)) in point.iter().enumerate() {
                    let u = m.at_point[p];
                    let (c, s) = ((kf * phi).cos(), (kf * phi).sin());
                    if m.k == 0 {
                        w.re += f[0] * u[0] + f[1] * u[1] + f[2] * u[2];
                    } else {
                        w.re += f[0] * u[0] * c + f[1] * u[1] * s + f[2] * u[2] * c;
                        w.im += f[0] * u[0] * s - f[1] * u[1] * c + f[2] * u[2] * s;
                    }
                }
                for (j, f) in journal.iter().enumerate() {
                    w.re += f[0] * m.journal[j];
                    w.im += f[1] * m.journal[j];
                    w.re += f[2] * m.journal_axial[j];
                }
                w
            })
            .collect()
    }

    /// The static amplitudes under generalised forces at rest (Ω = 0): w = W/ω².
    pub fn static_amplitudes(&self, w: &[C]) -> Vec<C> {
        self.modes.iter().zip(w).map(|(m, f)| f / (m.omega * m.omega)).collect()
    }

    /// Rim-section rotation (rad, r → y) at observation point p, azimuth φ, for amplitudes q.
    pub fn rim_rotation(&self, q: &[C], p: usize, phi: f64) -> f64 {
        self.modes
            .iter()
            .zip(q)
            .map(|(m, a)| {
                let kf = m.k as f64;
                if m.k == 0 {
                    m.rim_rotation[p] * a.re
                } else {
                    m.rim_rotation[p] * (a.re * (kf * phi).cos() + a.im * (kf * phi).sin())
                }
            })
            .sum()
    }

    /// Displacement (u_r, u_φ, u_y) at observation point p, azimuth φ.
    pub fn displacement(&self, q: &[C], p: usize, phi: f64) -> [f64; 3] {
        let mut u = [0.0; 3];
        for (m, a) in self.modes.iter().zip(q) {
            let s = m.at_point[p];
            let kf = m.k as f64;
            let (c, sn) = ((kf * phi).cos(), (kf * phi).sin());
            if m.k == 0 {
                for d in 0..3 {
                    u[d] += s[d] * a.re;
                }
            } else {
                u[0] += s[0] * (a.re * c + a.im * sn);
                u[1] += s[1] * (a.re * sn - a.im * c);
                u[2] += s[2] * (a.re * c + a.im * sn);
            }
        }
        u
    }

    /// Energy of the elastic motion in the material frame at spin Ω (module docs).
    pub fn energy(&self, spin: f64) -> f64 {
        self.modes
            .iter()
            .zip(self.q.iter().zip(&self.v))
            .map(|(m, (q, v))| {
                if m.k == 0 {
                    0.5 * (v.re * v.re + m.omega * m.omega * q.re * q.re)
                } else {
                    let rel = v - C::new(0.0, m.k as f64 * spin) * q;
                    0.5 * (rel.norm_sqr() + m.omega * m.omega * q.norm_sqr())
                }
            })
            .sum()
    }

    /// One implicit-midpoint step of length h at spin Ω under generalised forces W (held over
    /// the step).
    pub fn step(&mut self, h: f64, spin: f64, w: &[C]) {
        for (i, m) in self.modes.iter().enumerate() {
            let kf = m.k as f64;
            let (om, z) = (m.omega, m.damping);
            // ẅ + d ẇ + c w = W
            let (c, d) = if m.k == 0 {
                (C::new(om * om, 0.0), C::new(2.0 * z * om, 0.0))
            } else {
                (
                    C::new(
                        om * om - kf * kf * spin * spin + 2.0 * kf * m.gyro * spin * spin,
                        -2.0 * z * om * kf * spin,
                    ),
                    C::new(2.0 * z * om, 2.0 * (m.gyro - kf) * spin),
                )
            };
            let f = if m.k == 0 { C::new(w[i].re, 0.0) } else { w[i] };
            // (I − hA/2) y1 = (I + hA/2) y0 + h (0, f),  A = [[0, 1], [−c, −d]].
            let (q0, v0) = (self.q[i], self.v[i]);
            let hh = 0.5 * h;
            let r1 = q0 + v0 * hh;
            let r2 = v0 + (-c * q0 - d * v0) * hh + f * h;
            // [1, −hh; hh c, 1 + hh d] [q1; v1] = [r1; r2]
            let det = C::new(1.0, 0.0) + d * hh + c * hh * hh;
            let q1 = (r1 * (C::new(1.0, 0.0) + d * hh) + r2 * hh) / det;
            let v1 = (r2 - c * hh * r1) / det;
            self.q[i] = q1;
            self.v[i] = v1;
        }
    }
}
