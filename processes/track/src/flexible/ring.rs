//! The flexible track on the ring: two 2.5-D rails on distributed pads over rigid 6-DOF sleepers
//! on ballast, split into n_S independent Bloch blocks.
//!
//! # Unknowns
//!
//! Rail r's displacement is a sum of complex waves over the section's modes ([`crate::rail_modes`]):
//!
//!   u_r(x, y, z, t) = Σ_m q_{r,m}(t) ψ_m(y, z) e^{iκ_m x} / √l_R,
//!
//! m = (c, j), c = −C … C, ψ = (−i sgn(c) U, V, W) of the section's real mode (U, V, W) (the
//! combination phase c + i · phase s of [`crate::rail_modes::element`]; c = 0: the real in-plane or
//! axial mode). They are orthonormal (∫ ρ ū·u = 1), so each q has unit mass and stiffness ω_m².
//! The rail's section frame (y', z', origin at the middle of the foot's underside) is turned by
//! θ_r = ±atan(cant) about x, the head leaning towards the track centre (left rail r = 0 at
//! y = +b: θ > 0). Sleeper s (at x_s = s a) moves rigidly: S_s = (X, Y, Z, θ_x, θ_y, θ_z) of its
//! centroid, 0.0925 m below its top, the rail seats' level z = 0.
//!
//! # Bloch decomposition
//!
//! The ring repeats one bay n_S times. With S_s = Σ_b Ŝ_b e^{2πi b s / n_S} / √n_S and
//! e^{iκ_c x_s} = e^{2πi c s / n_S}, a pad at sleeper s couples Ŝ_b only to the rail waves with
//! c ≡ b (mod n_S): the track falls apart into n_S blocks b, each with the rail modes of its
//! aliases c ∈ {b, b ± n_S, …} on both rails and the 6 Bloch sleeper DOF (≈ 2 · 25 + 6 unknowns for
//! 128 sleepers to 3 kHz). Each pad spring (stiffness k between the rail's foot point and the
//! sleeper's seat point in one direction) with relative displacement δ_s = Σ_b e^{2πi b s/n_S}
//! hᵀ z_b contributes ½ k Σ_s |δ_s|² = ½ k n_S Σ_b |hᵀ z_b|², i.e. K_b += n_S k h̄ hᵀ with
//! h = (ψ_m,d(node) e^{iκ_m ξ} / √l_R on the rail's modes, −t_d / √n_S on the sleeper),
//! t_d = (e_d, ρ × e_d) for the seat point at ρ from the sleeper's centroid.
//!
//! The pad of a rail seat is distributed over the foot's underside (its nodes, with the weights
//! of the quadratic edges) and over the seat length (3 Gauss points): per seat the springs sum to
//! k_z normal to the foot, k_y along it, k_x along the track. The ballast is distributed over the
//! sleeper's underside (2 × 2 Gauss points, exact for its moments).
//!
//! A force F (track frame) on rail r's head (the crown node) at x_F enters mode m as
//! ψ̄_m · (R_rᵀ F) e^{−iκ_m x_F} / √l_R; the head's displacement at x is
//! R_r Σ_m q_m ψ_m e^{iκ_m x} / √l_R.

use super::params::TrackParams;
use crate::rail_modes::{Phases, RailModes, SectionModel};
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};

/// One complex rail wave (c, j) with the data the track needs.
#[derive(Debug, Clone)]
pub(super) struct Wave {
    pub(super) c: i64,
    pub(super) kappa: f64,
    pub(super) omega: f64,
    /// ψ at the head's crown node, local (x, y', z').
    pub(super) head: [c64; 3],
    /// ψ at the foot's underside nodes, local (x, y', z').
    foot: Vec<[c64; 3]>,
    /// The section's roll (rad per unit q) of the wave.
    pub(super) roll: f64,
    /// An axial wave at c = 0 (U real, V = W = 0): its ψ is real in x, where every other wave's
    /// is imaginary (−i sgn(c) U) or zero; [`super::integrate`] takes it as an odd unknown.
    pub(super) axial: bool,
    /// Pose of the head under the wheel per unit q, per rail (track frame): the crown's
    /// displacement (x, y, z) and the head's rotation (about x: the least-squares rotation of
    /// the head's nodes, distortion included; about y and z: the slopes −∂u_z/∂x, ∂u_y/∂x).
    pub(super) pose: [[c64; 6]; 2],
}

pub(super) struct Block {
    /// Indices into `waves` of the block's rail modes (the same for both rails).
    pub(super) waves: Vec<usize>,
    /// Pad stiffness (Hermitian, without its loss factor), (2 n_b + 6)².
    pub(super) kpad: Mat<c64>,
}

/// The assembled ring track.
pub struct RingTrack {
    pub params: TrackParams,
    pub ring_length: f64,
    pub(super) waves: Vec<Wave>,
    pub(super) blocks: Vec<Block>,
    pub(super) kballast: [[f64; 6]; 6],
    pub(super) msleeper: [f64; 6],
    /// Lateral positions (local y') and weights (sum 1) of the foot's underside nodes.
    foot_y: Vec<f64>,
    foot_w: Vec<f64>,
    /// Height of the crown above the foot (m).
    head_z: f64,
}

/// Where along the bay a load acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum At {
    AboveSleeper,
    BetweenSleepers,
}

/// The loading of both rails at the same x.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loading {
    /// Both rails pushed down in phase (a wheelset's vertical load).
    Vertical,
    /// Both rails pushed the same way laterally (antimetric about the track centre plane).
    Lateral,
    /// The left rail pushed down, the right one up (the rails' roll about the track centre).
    Roll,
}

/// Static response of [`RingTrack::statics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticResponse {
    /// Downward deflection of the rail head under the load (m).
    pub deflection: f64,
    /// Downward deflection of the sleeper nearest the load (its centroid, m).
    pub sleeper_deflection: f64,
    /// Roll of the loaded rail's section (rad, about x).
    pub rail_roll: f64,
    /// Vertical deflection of the left and right rail heads (m, down positive).
    pub left_right: [f64; 2],
    /// Roll of the left and right rails' sections (rad).
    pub roll_left_right: [f64; 2],
}

pub(super) fn rot(theta: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl RingTrack {
    /// Assembles the track from the section, its ring modes and the track data. The modes must
    /// belong to a ring of `params.sleepers × params.spacing`.
    pub fn new(
        model: &SectionModel,
        modes: &RailModes,
        params: TrackParams,
    ) -> Result<RingTrack, super::FlexibleError> {
        params.validate()?;
        let lr = params.sleepers as f64 * params.spacing;
        if (modes.ring_length - lr).abs() > 1e-9 * lr {
            return Err(super::FlexibleError::RingMismatch {
                modes_m: modes.ring_length,
                track_m: lr,
            });
        }
        let nodes = &model.mesh.nodes;
        // Crown node and the foot's underside with the quadratic edges' weights.
        let h = nodes.iter().map(|p| p[1]).fold(0.0, f64::max);
        let head = (0..nodes.len())
            .min_by(|&i, &j| {
                let d = |k: usize| nodes[k][0].hypot(nodes[k][1] - h);
                d(i).total_cmp(&d(j))
            })
            .unwrap_or(0);
        let mut weight = vec![0.0; nodes.len()];
        for e in &model.mesh.elements {
            for (a, b, m) in [(e[0], e[1], e[3]), (e[1], e[2], e[4]), (e[2], e[0], e[5])] {
                if nodes[a][1].abs() < 1e-12 && nodes[b][1].abs() < 1e-12 {
                    let l = (nodes[a][0] - nodes[b][0]).abs();
                    weight[a] += l / 6.0;
                    weight[b] += l / 6.0;
                    weight[m] += 4.0 * l / 6.0;
                }
            }
        }
        let foot: Vec<usize> = (0..nodes.len()).filter(|&i| weight[i] > 0.0).collect();
        let wsum: f64 = foot.iter().map(|&i| weight[i]).sum();
        let foot_w: Vec<f64> = foot.iter().map(|&i| weight[i] / wsum).collect();
        let foot_y: Vec<f64> = foot.iter().map(|&i| nodes[i][0]).collect();
        // The head: nodes down to the foot of its flank (EN 13674-1: 37.5 mm below the crown).
        let head_nodes: Vec<usize> = (0..nodes.len())
            .filter(|&i| nodes[i][1] >= h - crate::rail_section::geometry::HEAD_FLANK_DEPTH - 1e-9)
            .collect();
        let nh = head_nodes.len().max(1) as f64;
        let (hy, hz) = head_nodes
            .iter()
            .fold((0.0, 0.0), |a, &i| (a.0 + nodes[i][0] / nh, a.1 + nodes[i][1] / nh));
        let head_r2: f64 = head_nodes
            .iter()
            .map(|&i| (nodes[i][0] - hy).powi(2) + (nodes[i][1] - hz).powi(2))
            .sum();
        let head_roll = |shape: &[f64]| -> f64 {
            head_nodes
                .iter()
                .map(|&i| {
                    let (dy, dz) = (nodes[i][0] - hy, nodes[i][1] - hz);
                    dy * shape[3 * i + 2] - dz * shape[3 * i + 1]
                })
                .sum::<f64>()
                / head_r2
        };
        let cant_angle = params.cant.atan();
        let rollm = &model.rigid_m[3];
        let rolln = model.rigid_norm[3];
        let psi = |shape: &[f64], a: usize, c: i64| -> [c64; 3] {
            let (u, v, w) = (shape[3 * a], shape[3 * a + 1], shape[3 * a + 2]);
            let ux = match c.signum() {
                1 => c64::new(0.0, -u),
                -1 => c64::new(0.0, u),
                _ => c64::new(u, 0.0),
            };
            [ux, c64::new(v, 0.0), c64::new(w, 0.0)]
        };
        let mut waves = vec![];
        for wm in &modes.waves {
            for md in &wm.modes {
                let roll: f64 = rollm.iter().zip(&md.shape).map(|(a, b)| a * b).sum::<f64>() / rolln;
                let signs: &[i64] = if md.phases == Phases::Both { &[1, -1] } else { &[0] };
                let hroll = head_roll(&md.shape);
                for &sg in signs {
                    let c = sg * wm.c as i64;
                    let kappa = c as f64 * 2.0 * std::f64::consts::PI / lr;
                    let crown = psi(&md.shape, head, c);
                    let pose = [cant_angle, -cant_angle].map(|th| {
                        let (s, co) = f64::sin_cos(th);
                        let uy = crown[1] * co - crown[2] * s;
                        let uz = crown[1] * s + crown[2] * co;
                        let ik = c64::new(0.0, kappa);
                        [crown[0], uy, uz, c64::new(hroll, 0.0), -(ik * uz), ik * uy]
                    });
                    waves.push(Wave {
                        c,
                        kappa,
                        omega: md.omega,
                        head: crown,
                        foot: foot.iter().map(|&a| psi(&md.shape, a, c)).collect(),
                        roll,
                        axial: md.phases == Phases::Axial,
                        pose,
                    });
                }
            }
        }
        let ns = params.sleepers as i64;
        let mut track = RingTrack {
            params,
            ring_length: lr,
            waves,
            blocks: vec![],
            kballast: [[0.0; 6]; 6],
            msleeper: [0.0; 6],
            foot_y,
            foot_w,
            head_z: h,
        };
        let [ixx, iyy, izz] = params.sleeper_inertia();
        let m = params.sleeper_mass;
        track.msleeper = [m, m, m, ixx, iyy, izz];
        track.kballast = track.ballast();
        for b in 0..ns {
            let idx: Vec<usize> = (0..track.waves.len())
                .filter(|&i| track.waves[i].c.rem_euclid(ns) == b)
                .collect();
            let kpad = track.pad_block(&idx);
            track.blocks.push(Block { waves: idx, kpad });
        }
        Ok(track)
    }

    /// Number of rail modal coordinates per rail.
    pub fn rail_coordinates(&self) -> usize {
        self.waves.len()
    }

    /// Largest Bloch block size.
    pub fn largest_block(&self) -> usize {
        self.blocks.iter().map(|b| 2 * b.waves.len() + 6).max().unwrap_or(0)
    }

    pub(super) fn theta(&self, r: usize) -> f64 {
        let a = self.params.cant.atan();
        if r == 0 { a } else { -a }
    }

    fn rail_y(&self, r: usize) -> f64 {
        if r == 0 {
            self.params.rail_half_spacing
        } else {
            -self.params.rail_half_spacing
        }
    }

    /// Ballast 6 × 6 stiffness about the sleeper's centroid (springs over its underside).
    fn ballast(&self) -> [[f64; 6]; 6] {
        let [l, w, hgt] = self.params.sleeper_size;
        let g = 0.5 / 3f64.sqrt();
        let k = self.params.ballast_k / 4.0;
        let mut kb = [[0.0; 6]; 6];
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                let rho = [sx * g * w, sy * g * l, -hgt / 2.0];
                for d in 0..3 {
                    let mut e = [0.0; 3];
                    e[d] = 1.0;
                    let rc = cross(rho, e);
                    let t = [e[0], e[1], e[2], rc[0], rc[1], rc[2]];
                    for i in 0..6 {
                        for j in 0..6 {
                            kb[i][j] += k * t[i] * t[j];
                        }
                    }
                }
            }
        }
        kb
    }

    /// The pad springs' stiffness of one block (without loss factor).
    fn pad_block(&self, idx: &[usize]) -> Mat<c64> {
        let nb = idx.len();
        let n = 2 * nb + 6;
        let mut k = Mat::<c64>::zeros(n, n);
        let p = &self.params;
        let ns = p.sleepers as f64;
        let sl = 1.0 / self.ring_length.sqrt();
        let ss = 1.0 / ns.sqrt();
        let hs = p.sleeper_size[2] / 2.0;
        // 3-point Gauss–Legendre over the seat length, weights summing to 1.
        let gx = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
        let gw = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];
        let kd = [p.pad_kx, p.pad_ky, p.pad_kz];
        let mut h = vec![c64::new(0.0, 0.0); n];
        for r in 0..2 {
            let th = self.theta(r);
            let (s, c) = th.sin_cos();
            let dirs = [[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]];
            for (g, &xg) in gx.iter().enumerate() {
                let xi = xg * p.seat_length / 2.0;
                for (f, (&eta, &wf)) in self.foot_y.iter().zip(&self.foot_w).enumerate() {
                    let pt = rot(th, [eta, 0.0]);
                    let rho = [xi, self.rail_y(r) + pt[0], pt[1] + hs];
                    for d in 0..3 {
                        let kk = kd[d] * gw[g] * wf * ns;
                        h.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
                        for (i, &wi) in idx.iter().enumerate() {
                            let wv = &self.waves[wi];
                            let ph = c64::from_polar(1.0, wv.kappa * xi);
                            h[r * nb + i] = wv.foot[f][d] * ph * sl;
                        }
                        let e = dirs[d];
                        let rc = cross(rho, e);
                        let t = [e[0], e[1], e[2], rc[0], rc[1], rc[2]];
                        for q in 0..6 {
                            h[2 * nb + q] = c64::new(-t[q] * ss, 0.0);
                        }
                        for i in 0..n {
                            if h[i] == c64::new(0.0, 0.0) {
                                continue;
                            }
                            let hi = h[i].conj() * kk;
                            for j in 0..n {
                                k[(i, j)] += hi * h[j];
                            }
                        }
                    }
                }
            }
        }
        k
    }

    /// Solves the blocks at circular frequency ω for forces on both rail heads at x_f, F[r] in
    /// the track frame (y, z); returns the (y, z) displacement of both heads at x_r, the sleeper
    /// nearest x_r's vertical displacement and the rails' roll. `damped`: loss factors on.
    fn solve(
        &self,
        omega: f64,
        damped: bool,
        x_f: f64,
        force: [[f64; 2]; 2],
        x_r: f64,
    ) -> ([[c64; 2]; 2], c64, [c64; 2]) {
        let p = &self.params;
        let (ep, eb, er) = if damped {
            (p.pad_loss, p.ballast_loss, p.rail_loss)
        } else {
            (0.0, 0.0, 0.0)
        };
        let sl = 1.0 / self.ring_length.sqrt();
        let ns = p.sleepers;
        let s_near = ((x_r / p.spacing).round() as i64).rem_euclid(ns as i64) as usize;
        let mut head = [[c64::new(0.0, 0.0); 2]; 2];
        let mut sleeper = c64::new(0.0, 0.0);
        let mut roll = [c64::new(0.0, 0.0); 2];
        let w2 = omega * omega;
        for (b, blk) in self.blocks.iter().enumerate() {
            let nb = blk.waves.len();
            let n = 2 * nb + 6;
            let pad = c64::new(1.0, ep);
            let bal = c64::new(1.0, eb);
            let z = Mat::<c64>::from_fn(n, n, |i, j| {
                let mut v = blk.kpad[(i, j)] * pad;
                if i == j && i < 2 * nb {
                    let wv = &self.waves[blk.waves[i % nb]];
                    v += c64::new(wv.omega * wv.omega, wv.omega * wv.omega * er) - w2;
                }
                if i >= 2 * nb && j >= 2 * nb {
                    let (a, bb) = (i - 2 * nb, j - 2 * nb);
                    v += bal * self.kballast[a][bb];
                    if a == bb {
                        v -= w2 * self.msleeper[a];
                    }
                }
                v
            });
            let mut f = Mat::<c64>::zeros(n, 1);
            for r in 0..2 {
                let fl = rot(-self.theta(r), force[r]);
                for (i, &wi) in blk.waves.iter().enumerate() {
                    let wv = &self.waves[wi];
                    let ph = c64::from_polar(sl, -wv.kappa * x_f);
                    f[(r * nb + i, 0)] = (wv.head[1].conj() * fl[0] + wv.head[2].conj() * fl[1]) * ph;
                }
            }
            let lu = z.partial_piv_lu();
            let q = lu.solve(&f);
            for r in 0..2 {
                let mut loc = [c64::new(0.0, 0.0); 2];
                for (i, &wi) in blk.waves.iter().enumerate() {
                    let wv = &self.waves[wi];
                    let ph = c64::from_polar(sl, wv.kappa * x_r) * q[(r * nb + i, 0)];
                    loc[0] += wv.head[1] * ph;
                    loc[1] += wv.head[2] * ph;
                    roll[r] += ph * wv.roll;
                }
                let (s, c) = self.theta(r).sin_cos();
                head[r][0] += loc[0] * c - loc[1] * s;
                head[r][1] += loc[0] * s + loc[1] * c;
            }
            // Sleeper s_near: S = Σ_b Ŝ_b e^{2πi b s / n_S} / √n_S.
            let ph = c64::from_polar(
                1.0 / (ns as f64).sqrt(),
                2.0 * std::f64::consts::PI * (b * s_near) as f64 / ns as f64,
            );
            sleeper += q[(2 * nb + 2, 0)] * ph;
        }
        (head, sleeper, roll)
    }

    fn x_of(&self, at: At) -> f64 {
        match at {
            At::AboveSleeper => 0.0,
            At::BetweenSleepers => 0.5 * self.params.spacing,
        }
    }

    fn forces(loading: Loading) -> [[f64; 2]; 2] {
        match loading {
            Loading::Vertical => [[0.0, -1.0], [0.0, -1.0]],
            Loading::Lateral => [[1.0, 0.0], [1.0, 0.0]],
            Loading::Roll => [[0.0, -1.0], [0.0, 1.0]],
        }
    }

    /// Receptance of the left rail's head at the load (m/N, complex) for both rails loaded with
    /// 1 N each at `at`: vertical (down) or lateral (same direction on both, antimetric).
    pub fn receptance(&self, loading: Loading, at: At, freq_hz: f64) -> c64 {
        let x = self.x_of(at);
        let (head, _, _) = self.solve(2.0 * std::f64::consts::PI * freq_hz, true, x, Self::forces(loading), x);
        match loading {
            Loading::Vertical | Loading::Roll => -head[0][1],
            Loading::Lateral => head[0][0],
        }
    }

    /// Static receptance (m/N, undamped, ω = 0) of the left rail's head under the loading of
    /// [`RingTrack::receptance`].
    pub fn static_receptance(&self, loading: Loading, at: At) -> f64 {
        let x = self.x_of(at);
        let (head, _, _) = self.solve(0.0, false, x, Self::forces(loading), x);
        match loading {
            Loading::Vertical | Loading::Roll => -head[0][1].re,
            Loading::Lateral => head[0][0].re,
        }
    }

    /// Static response to a vertical load `load` (N, down) on each rail at `at` (undamped, ω = 0).
    pub fn statics(&self, load: f64, at: At) -> StaticResponse {
        let x = self.x_of(at);
        let f = [[0.0, -load], [0.0, -load]];
        let (head, sl, roll) = self.solve(0.0, false, x, f, x);
        StaticResponse {
            deflection: -head[0][1].re,
            sleeper_deflection: -sl.re,
            rail_roll: roll[0].re,
            left_right: [-head[0][1].re, -head[1][1].re],
            roll_left_right: [roll[0].re, roll[1].re],
        }
    }

    /// Static lateral deflection of the rail heads (m) under `load` (N) on each head, both the
    /// same way (+y), at `at` (undamped, ω = 0); the left rail's.
    pub fn static_lateral(&self, load: f64, at: At) -> f64 {
        let x = self.x_of(at);
        let (head, _, _) = self.solve(0.0, false, x, [[load, 0.0], [load, 0.0]], x);
        head[0][0].re
    }

    /// Height of the crown above the foot (m).
    pub fn head_height(&self) -> f64 {
        self.head_z
    }
}
