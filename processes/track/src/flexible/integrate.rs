//! Time integration of the ring track: the trapezoidal rule (Newmark's average acceleration,
//! unconditionally stable, energy-conserving for the undamped linear system) per Bloch block,
//! its matrices formed and factorised once.
//!
//! Per block b ([`super::ring`]) with unknowns z (rail modes of both rails, Bloch sleeper DOF),
//! M z̈ + C ż + K z = f(t), M diagonal (1 per rail mode, the sleeper's mass and inertias). The
//! step (Newmark, β = 1/4, γ = 1/2):
//!
//!   S z_{n+1} = f_{n+1} + M (4/h² z_n + 4/h ż_n + z̈_n) + C (2/h z_n + ż_n),  S = K + 2/h C + 4/h² M,
//!   z̈_{n+1} = 4/h² (z_{n+1} − z_n) − 4/h ż_n − z̈_n,  ż_{n+1} = ż_n + h/2 (z̈_n + z̈_{n+1}),
//!
//! S⁻¹ formed once per block (dense, ≤ 32 × 32 for 128 sleepers to 3 kHz). The track is real,
//! so block n_S − b is the complex conjugate of block b: only b = 0 … n_S/2 are integrated and
//! the others enter as 2 Re(…).
//!
//! Damping in time: pads and ballast viscous, c = η k / ω_d at f_d ([`super::TrackParams`]
//! `viscous_at_hz`); rail modes c_m = η_r ω_m (their loss factor at their own frequency).
//!
//! # One product per step
//!
//! The free part y = S⁻¹ r₀, r₀ = M u + C v with u = a₀ z + a₁ ż + z̈, v = a₂ z + ż
//! (a₀ = 4/h², a₁ = 4/h, a₂ = 2/h), would take two dense products per block (C v, then S⁻¹ r₀).
//! The pads' damping is proportional to their stiffness (c_p = η_p / ω_d), so
//! C = c_p K + D with D sparse: on the rail rows diagonal (η_r ω_m − c_p ω_m²), on the
//! sleeper's rows the ballast's (c_b − c_p) K_b, zero between rails and sleeper. Then
//! S = γ K + a₂ D + a₀ M, γ = 1 + a₂ c_p, and S⁻¹ K = (I − S⁻¹ (a₂ D + a₀ M)) / γ give
//!
//!   y = (c_p/γ) v + S⁻¹ [M (u − (c_p a₀/γ) v) + D v / γ],
//!
//! one product by S⁻¹ per block for the free part and one by its rail columns for the loads
//! at t + h (z_{n+1} = y + S⁻¹ f_{n+1}). Exact algebra: the two forms differ by round-off
//! (test `one_product_step_is_the_two_product_step`).
//!
//! # S⁻¹ real and half
//!
//! S is Hermitian, and more: with the phase scaling D = diag(d), d = i on the *odd* unknowns
//! and 1 on the others, R = D^H S D is real symmetric. The odd unknowns are the Bloch sleeper's
//! X, θ_y, θ_z and the axial waves at c = 0. Why: the waves' ψ are (−i sgn(c) U, V, W) with U,
//! V, W real ([`super::ring`]), and each pad is sampled at Gauss points ±ξ with equal weights
//! about the sleeper, so Σ e^{i(κ_j − κ_i)ξ} is real and Σ ξ e^{−iκξ} imaginary. A wave–wave
//! entry is then real (U U or V V, W W products times the real sum); a wave's coupling to the
//! sleeper's Y, Z, θ_x real (V, W times the real sum), to X imaginary (−i U times the real sum)
//! and to θ_y, θ_z imaginary (the lever ξ along the track: V, W times the imaginary sum, or
//! −i U times a real lever); sleeper–sleeper entries real; the axial wave at c = 0 (U real)
//! the other way round, hence odd. The construction checks it: the largest imaginary part of
//! D^H S D must be round-off (≤ 1e-12 of its largest entry), else
//! [`FlexibleError::NotRealBlock`]. So S⁻¹ = D R⁻¹ D^H with R⁻¹ real symmetric, inverted once
//! by a real LU and kept packed: its diagonal, then each column's strict lower part padded with
//! zeros to a multiple of 4 ([`pack_symmetric`]); the entry below the diagonal is the mean of
//! the LU inverse's (i, j) and (j, i). A quarter of the bytes of the complex S⁻¹ (a block of 28
//! unknowns: 3.5 kB instead of 12.5 kB, the ring's 65 integrated blocks 0.25 MB instead of
//! 0.8 MB) and a quarter of the multiplications (a real matrix times a complex vector: two real
//! products sharing the matrix's loads). The products apply D^H and D by exchanging the odd
//! rows' real and imaginary parts. This changes the results by round-off against the complex
//! LU's S⁻¹ (test `packed_inverse_is_the_lu_inverse`: entries within 2e-16 of the block's
//! largest, S S⁻¹ = I to 1e-15; `one_product_step_is_the_two_product_step` steps against the
//! complex LU's S⁻¹).
//!
//! Wheels move along the ring (x = x₀ + v t, any x, wrapped by the periodicity): a force F on
//! rail r's head at x enters every mode as ψ̄ · R_rᵀ F e^{−iκx}/√l_R; the head's displacement and
//! velocity under the wheel are the modal sums at x. For a set of wheels ([`HeadSet`]) these
//! sums and loads are taken four wheels of a rail at a time, each wave's coefficients and state
//! read once for the four, with the single wheel's products and sums lane by lane (the same
//! results to the bit), and a step is two sweeps over the blocks, each doing all of a block's
//! work at once ([`TimeTrack::begin_step_set`], [`TimeTrack::end_step_set`]).

use std::ops::Deref;

use super::error::FlexibleError;
use super::ring::RingTrack;
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};

/// A wheel's force on a rail head at a position along the ring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelLoad {
    /// 0 = left, 1 = right.
    pub rail: usize,
    /// Position along the ring (m).
    pub x: f64,
    /// Force on the rail (y, z), track frame (N).
    pub force: [f64; 2],
}

/// A generalised load on a rail head: force (x, y, z) at the crown and moment (about x, y, z)
/// on the head, track frame (N, N m); the work-conjugate of [`TimeTrack::pose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadLoad {
    pub rail: usize,
    pub x: f64,
    pub load: [f64; 6],
}

struct TBlock {
    n: usize,
    /// Rail waves of the block (indices into the track's waves), both rails in this order.
    waves: Vec<usize>,
    weight: f64,
    /// Per rail, the head pose shapes of the block's waves ([`super::ring`]), and the waves'
    /// indices c + C into a phase table.
    pose: [Vec<[c64; 6]>; 2],
    cidx: Vec<usize>,
    /// The waves' k + K of c = b + k n_S: their index into the factors A_k
    /// ([`TimeTrack::factors`]; the block's waves of one c mostly come in runs, by the order
    /// of [`super::ring`]'s waves: wavenumber, then mode).
    kidx: Vec<usize>,
    /// The same shapes as real coefficients per rail (for the cheap sums of
    /// [`TimeTrack::pose_of`]): u_x = a_re + i a_im, u_y, u_z, θ_x real, θ_y = −iκ u_z, θ_z = iκ u_y;
    /// stored as [a_re, a_im, u_y, u_z, θ_x, κ u_y, κ u_z].
    coef: [Vec<[f64; 7]>; 2],
    /// S⁻¹ = D R⁻¹ D^H (module docs, "S⁻¹ real and half"): R⁻¹ real symmetric, packed
    /// ([`pack_symmetric`]), and the odd unknowns (those D takes as i) in increasing order.
    sinv: Vec<f64>,
    odd: Vec<usize>,
    /// S⁻¹ from the complex LU of S, row-major n × n: the reference the packed S⁻¹ is tested
    /// against.
    #[cfg(test)]
    sinv_lu: Vec<c64>,
    /// C, row-major n × n (for the reference step of the tests and the consistent start).
    c: Vec<c64>,
    /// D = C − c_p K (module docs, "One product per step"): its diagonal on the rail rows and
    /// its sleeper block (c_b − c_p) K_ballast, both divided by γ = 1 + a₂ c_p.
    d_rail: Vec<f64>,
    d_sleeper: [[f64; 6]; 6],
    z: Vec<c64>,
    zd: Vec<c64>,
    zdd: Vec<c64>,
    /// The free part S⁻¹ r₀ of the step in progress ([`TimeTrack::begin_step`]), and the
    /// loads at t + h of the wheel-by-wheel functions ([`TimeTrack::end_step_at`]; the sweeps
    /// of [`HeadSet`] take theirs in scratch, as v = a₂ z + ż).
    y: Vec<c64>,
    f_next: Vec<c64>,
    /// M and K (for the energy, the statics and the initial acceleration).
    m: Vec<f64>,
    k: Mat<c64>,
}

/// The ring track in time. `R` holds the track: a reference for a short-lived integration, an
/// `Arc` for a model that owns it.
pub struct TimeTrack<R: Deref<Target = RingTrack>> {
    track: R,
    pub h: f64,
    pub t: f64,
    blocks: Vec<TBlock>,
    /// c_p / γ and c_p a₀ / γ of the one-product step (module docs).
    cp_gamma: f64,
    beta: f64,
    /// Scratch of the products: the right-hand side and the accumulators, real and imaginary.
    scratch: [Vec<f64>; 4],
    /// Scratch of one block: v = a₂ z + ż of the step's start, and the loads at t + h of the
    /// sweeps.
    vs: Vec<c64>,
    fs: Vec<c64>,
    /// Highest |c| of the rail waves, and the highest |k| of c = b + k n_S over the
    /// integrated blocks b ([`TimeTrack::factors`]).
    cmax: usize,
    kmax: usize,
}

impl<R: Deref<Target = RingTrack>> TimeTrack<R> {
    /// `damped = false`: no damping at all (for the energy test). h: the step (s), 1e-6 to 1e-2.
    pub fn new(track: R, h: f64, damped: bool) -> Result<TimeTrack<R>, FlexibleError> {
        if !(1e-6..=1e-2).contains(&h) {
            return Err(FlexibleError::OutOfRange {
                field: "time step",
                value: h,
                expected: "1e-6 to 1e-2 s",
            });
        }
        let p = &track.params;
        let ns = p.sleepers;
        let wd = 2.0 * std::f64::consts::PI * p.viscous_at_hz;
        let (cp, cb, er) = if damped {
            (p.pad_loss / wd, p.ballast_loss / wd, p.rail_loss)
        } else {
            (0.0, 0.0, 0.0)
        };
        let cmax = track
            .waves
            .iter()
            .map(|w| w.c.unsigned_abs() as usize)
            .max()
            .unwrap_or(0);
        let kmax = cmax / ns + 1;
        let mut blocks = vec![];
        for b in 0..=ns / 2 {
            let blk = &track.blocks[b];
            let nb = blk.waves.len();
            let n = 2 * nb + 6;
            let mut k = Mat::<c64>::zeros(n, n);
            let mut c = Mat::<c64>::zeros(n, n);
            let mut m = vec![1.0; n];
            for i in 0..n {
                for j in 0..n {
                    k[(i, j)] = blk.kpad[(i, j)];
                    c[(i, j)] = blk.kpad[(i, j)] * cp;
                    if i >= 2 * nb && j >= 2 * nb {
                        let kb = track.kballast[i - 2 * nb][j - 2 * nb];
                        k[(i, j)] += kb;
                        c[(i, j)] += kb * cb;
                    }
                }
                if i < 2 * nb {
                    let w = track.waves[blk.waves[i % nb]].omega;
                    k[(i, i)] += w * w;
                    c[(i, i)] += er * w;
                } else {
                    m[i] = track.msleeper[i - 2 * nb];
                }
            }
            let s_eff = Mat::<c64>::from_fn(n, n, |i, j| {
                let mut v = k[(i, j)] + c[(i, j)] * (2.0 / h);
                if i == j {
                    v += c64::new(4.0 / (h * h) * m[i], 0.0);
                }
                v
            });
            // The phase scaling D (module docs, "S⁻¹ real and half"): R = D^H S D is real.
            let odd: Vec<usize> = (0..n)
                .filter(|&i| {
                    if i < 2 * nb {
                        track.waves[blk.waves[i % nb]].axial
                    } else {
                        ODD_SLEEPER_DOF.contains(&(i - 2 * nb))
                    }
                })
                .collect();
            let mut is_odd = vec![false; n];
            odd.iter().for_each(|&i| is_odd[i] = true);
            let (mut largest, mut imag) = (0.0f64, 0.0f64);
            let mut r = Mat::<f64>::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    let v = scale(is_odd[i], is_odd[j], s_eff[(i, j)]);
                    largest = largest.max(v.norm());
                    imag = imag.max(v.im.abs());
                    r[(i, j)] = v.re;
                }
            }
            if imag.is_nan() || imag > REAL_TOLERANCE * largest {
                return Err(FlexibleError::NotRealBlock {
                    block: b,
                    ratio: imag / largest,
                });
            }
            let rinv = r.partial_piv_lu().solve(Mat::<f64>::identity(n, n));
            // D = C − c_p K: the rails' own damping less c_p ω² on their diagonal, the
            // ballast's (c_b − c_p) K_b on the sleeper's; the pads' part of C is c_p K exactly.
            let gamma = 1.0 + cp * 2.0 / h;
            let d_rail = (0..2 * nb)
                .map(|i| {
                    let w = track.waves[blk.waves[i % nb]].omega;
                    (er * w - cp * w * w) / gamma
                })
                .collect();
            let d_sleeper = track.kballast.map(|row| row.map(|kb| (cb - cp) * kb / gamma));
            let weight = if b == 0 || 2 * b == ns { 1.0 } else { 2.0 };
            let zero = vec![c64::new(0.0, 0.0); n];
            let pose: [Vec<[c64; 6]>; 2] =
                [0, 1].map(|r| blk.waves.iter().map(|&wi| track.waves[wi].pose[r]).collect());
            let coef = [0, 1].map(|r| {
                blk.waves
                    .iter()
                    .map(|&wi| {
                        let w = &track.waves[wi];
                        let p = w.pose[r];
                        [
                            p[0].re,
                            p[0].im,
                            p[1].re,
                            p[2].re,
                            p[3].re,
                            w.kappa * p[1].re,
                            w.kappa * p[2].re,
                        ]
                    })
                    .collect()
            });
            let kidx = blk
                .waves
                .iter()
                .map(|&wi| ((track.waves[wi].c - b as i64) / ns as i64 + kmax as i64) as usize)
                .collect();
            let cidx = blk
                .waves
                .iter()
                .map(|&wi| (track.waves[wi].c + cmax as i64) as usize)
                .collect();
            blocks.push(TBlock {
                n,
                waves: blk.waves.clone(),
                weight,
                pose,
                cidx,
                kidx,
                coef,
                sinv: pack_symmetric(&rinv),
                odd,
                #[cfg(test)]
                sinv_lu: {
                    let lu = s_eff.partial_piv_lu().solve(Mat::<c64>::identity(n, n));
                    (0..n * n).map(|ij| lu[(ij / n, ij % n)]).collect()
                },
                d_rail,
                d_sleeper,
                c: (0..n * n).map(|ij| c[(ij / n, ij % n)]).collect(),
                z: zero.clone(),
                zd: zero.clone(),
                zdd: zero.clone(),
                y: zero.clone(),
                f_next: zero,
                m,
                k,
            });
        }
        let gamma = 1.0 + cp * 2.0 / h;
        // The packed products read and write up to 3 rows past n (zero padding).
        let largest = blocks.iter().map(|b| b.n + 4).max().unwrap_or(0);
        Ok(TimeTrack {
            track,
            h,
            t: 0.0,
            blocks,
            cp_gamma: cp / gamma,
            beta: cp * 4.0 / (h * h) / gamma,
            scratch: std::array::from_fn(|_| vec![0.0; largest]),
            vs: vec![c64::new(0.0, 0.0); largest],
            fs: vec![c64::new(0.0, 0.0); largest],
            cmax,
            kmax,
        })
    }

    /// The track being integrated.
    pub fn track(&self) -> &RingTrack {
        &self.track
    }

    /// e^{iκ_c x} / √l_R for c = −C … C (index c + C): with c = b + k n_S (b = c mod n_S, the
    /// wave's Bloch block), the product E_b A_k of [`TimeTrack::factors`]; x is wrapped onto
    /// the ring.
    pub fn phases(&self, x: f64, out: &mut Vec<c64>) {
        let cmax = self.cmax as i64;
        let ns = self.track.params.sleepers as i64;
        let (mut eb, mut ak) = (vec![], vec![]);
        self.factors(x, ns as usize, &mut eb, &mut ak);
        out.clear();
        out.extend((-cmax..=cmax).map(|c| {
            let b = c.rem_euclid(ns);
            let k = (c - b) / ns + self.kmax as i64;
            eb[b as usize] * ak[k as usize]
        }));
    }

    /// The phase factors at x of [`TimeTrack::phases`]: E_b = e^{i 2π b x / l_R} / √l_R for
    /// b = 0 … `blocks` − 1 (by powers of e^{i 2π x / l_R}, re-anchored every 32 powers against
    /// round-off growth) and A_k = e^{i 2π k x / a} for k = −K … K at index k + K (K =
    /// `kmax`: powers of A_1, the negative ones conjugate); x is wrapped onto the ring.
    fn factors(&self, x: f64, blocks: usize, eb: &mut Vec<c64>, ak: &mut Vec<c64>) {
        let l = self.track.ring_length;
        let ns = self.track.params.sleepers as f64;
        let x = x.rem_euclid(l);
        let sl = 1.0 / l.sqrt();
        let tau = 2.0 * std::f64::consts::PI;
        let e1 = c64::from_polar(1.0, tau * x / l);
        eb.clear();
        let mut p = c64::new(sl, 0.0);
        for b in 0..blocks {
            if b > 0 {
                p = if b % 32 == 0 {
                    c64::from_polar(sl, tau * x * b as f64 / l)
                } else {
                    p * e1
                };
            }
            eb.push(p);
        }
        let km = self.kmax;
        ak.clear();
        ak.resize(2 * km + 1, c64::new(1.0, 0.0));
        let a1 = c64::from_polar(1.0, tau * x * ns / l);
        let mut p = c64::new(1.0, 0.0);
        for k in 1..=km {
            p = if k % 32 == 0 {
                c64::from_polar(1.0, tau * x * ns * k as f64 / l)
            } else {
                p * a1
            };
            ak[km + k] = p;
            ak[km - k] = p.conj();
        }
    }

    /// The phases e^{iκ_m x} / √l_R of every block's waves in block order at x (`tab` is
    /// scratch for the phase table): one wheel's H of the module docs together with the
    /// shapes, with which its loads enter and its pose is read.
    pub fn head_shapes(&self, x: f64, tab: &mut Vec<c64>, out: &mut Vec<c64>) {
        self.phases(x, tab);
        out.clear();
        for blk in &self.blocks {
            out.extend(blk.cidx.iter().map(|&ci| tab[ci]));
        }
    }

    /// Adds the generalised load `load` on rail r's head (its phases `hs`,
    /// [`TimeTrack::head_shapes`]) to every block: to `f_next` when `into_next`, else straight
    /// into the accelerations as M⁻¹ f (the correction of a step's start for a changed load).
    /// Mode m takes conj(P_m e^{iκx}/√l_R) · Q, P_m's components real or imaginary.
    fn add_load(&mut self, rail: usize, hs: &[c64], load: &[f64; 6], into_next: bool) {
        let mut off = 0;
        let [qx, qy, qz, mx, my, mz] = *load;
        for blk in &mut self.blocks {
            let nb = blk.waves.len();
            let rows = rail * nb..(rail + 1) * nb;
            // The rail rows' modal masses are 1 (the modes are mass-normalised, [`super::ring`]):
            // M⁻¹ f = f there.
            let target = if into_next {
                &mut blk.f_next[rows]
            } else {
                &mut blk.zdd[rows]
            };
            for ((t, a), ph) in target.iter_mut().zip(&blk.coef[rail]).zip(&hs[off..off + nb]) {
                let g = c64::new(
                    a[0] * qx + a[2] * qy + a[3] * qz + a[4] * mx,
                    -a[1] * qx + a[6] * my - a[5] * mz,
                );
                *t += ph.conj() * g;
            }
            off += nb;
        }
    }

    /// Pose of rail r's head for its phases `hs` from two block vectors at once (chosen by
    /// `of`: z, ż, y or a combination): Re Σ P_m e^{iκx} q_m / √l_R, one real product per
    /// component and wave.
    fn pose_of2(&self, rail: usize, hs: &[c64], of: impl Fn(&TBlock, usize) -> (c64, c64)) -> [[f64; 6]; 2] {
        let mut out = [[0.0; 6]; 2];
        let mut off = 0;
        for blk in &self.blocks {
            let nb = blk.waves.len();
            let mut acc = [[0.0; 6]; 2];
            for (i, (a, ph)) in blk.coef[rail].iter().zip(&hs[off..off + nb]).enumerate() {
                let (q0, q1) = of(blk, rail * nb + i);
                for (acc, q) in acc.iter_mut().zip([q0, q1]) {
                    let pq = ph * q;
                    accumulate(acc, a, pq);
                }
            }
            for (o, a) in out.iter_mut().zip(&acc) {
                for k in 0..6 {
                    o[k] += blk.weight * a[k];
                }
            }
            off += nb;
        }
        out
    }

    /// Pose of rail r's head for its phases `hs` from one block vector.
    fn pose_of(&self, rail: usize, hs: &[c64], of: impl Fn(&TBlock, usize) -> c64) -> [f64; 6] {
        let mut out = [0.0; 6];
        let mut off = 0;
        for blk in &self.blocks {
            let nb = blk.waves.len();
            let mut acc = [0.0; 6];
            for (i, (a, ph)) in blk.coef[rail].iter().zip(&hs[off..off + nb]).enumerate() {
                accumulate(&mut acc, a, ph * of(blk, rail * nb + i));
            }
            for k in 0..6 {
                out[k] += blk.weight * acc[k];
            }
            off += nb;
        }
        out
    }

    /// Pose of rail r's head at x (track frame: the crown's displacement (x, y, z), m, and
    /// the head's rotation about x, y, z, rad) and its rate.
    pub fn pose(&self, rail: usize, x: f64) -> ([f64; 6], [f64; 6]) {
        let (mut tab, mut hs) = (vec![], vec![]);
        self.head_shapes(x, &mut tab, &mut hs);
        let [p, v] = self.pose_of2(rail, &hs, |b, i| (b.z[i], b.zd[i]));
        (p, v)
    }

    /// Advances by h with the wheel loads at t + h (those of t were given at the last step).
    pub fn step(&mut self, loads: &[WheelLoad]) {
        let head: Vec<HeadLoad> = loads
            .iter()
            .map(|w| HeadLoad {
                rail: w.rail,
                x: w.x,
                load: [0.0, w.force[0], w.force[1], 0.0, 0.0, 0.0],
            })
            .collect();
        self.begin_step();
        self.end_step(&head);
    }

    /// The free part of a step: y = S⁻¹ r₀ with r₀ = M (a₀ z + a₁ ż + z̈) + C (a₂ z + ż), the
    /// response to the state alone ([`TimeTrack::end_step`] adds the loads at t + h). Formed
    /// with one product by S⁻¹ (module docs, "One product per step").
    pub fn begin_step(&mut self) {
        let c = self.consts();
        for blk in &mut self.blocks {
            begin_block(blk, &mut self.scratch, &mut self.vs, &c);
        }
    }

    /// The step's constants for the per-block functions.
    fn consts(&self) -> StepConsts {
        let h = self.h;
        StepConsts {
            h,
            a0: 4.0 / (h * h),
            a1: 4.0 / h,
            a2: 2.0 / h,
            cg: self.cp_gamma,
            beta: self.beta,
        }
    }

    /// [`TimeTrack::begin_step`] as the equations of the module docs state it, two products
    /// per block (C (a₂ z + ż), then S⁻¹ r₀): the reference the one-product step is tested
    /// against.
    #[cfg(test)]
    pub(super) fn begin_step_reference(&mut self) {
        let h = self.h;
        let (a0, a1, a2) = (4.0 / (h * h), 4.0 / h, 2.0 / h);
        for blk in &mut self.blocks {
            let n = blk.n;
            let r: Vec<c64> = (0..n).map(|i| blk.z[i] * a2 + blk.zd[i]).collect();
            let r0: Vec<c64> = (0..n)
                .map(|i| {
                    let row = &blk.c[i * n..(i + 1) * n];
                    let mut acc = (blk.z[i] * a0 + blk.zd[i] * a1 + blk.zdd[i]) * blk.m[i];
                    for (a, y) in row.iter().zip(&r) {
                        acc += a * y;
                    }
                    acc
                })
                .collect();
            for i in 0..n {
                let mut acc = c64::new(0.0, 0.0);
                for (j, y) in r0.iter().enumerate() {
                    acc += blk.sinv_lu[i * n + j] * y;
                }
                blk.y[i] = acc;
            }
        }
    }

    /// The free response's pose of rail r's head for its shapes at t + h, and
    /// H ᵀ (a₂ z + ż) there (with which the head's velocity at t + h follows from its pose:
    /// v = a₂ p − H ᵀ (a₂ z + ż)).
    pub fn free_pose(&self, rail: usize, hs: &[c64]) -> ([f64; 6], [f64; 6]) {
        let a2 = 2.0 / self.h;
        let [p, w] = self.pose_of2(rail, hs, |b, i| (b.y[i], b.z[i] * a2 + b.zd[i]));
        (p, w)
    }

    /// Ends the step begun by [`TimeTrack::begin_step`] with the loads at t + h:
    /// z_{n+1} = y + S⁻¹ f_{n+1}, then ż, z̈ by Newmark.
    pub fn end_step(&mut self, loads: &[HeadLoad]) {
        let mut tab = vec![];
        let shapes: Vec<Vec<c64>> = loads
            .iter()
            .map(|w| {
                let mut hs = vec![];
                self.head_shapes(w.x, &mut tab, &mut hs);
                hs
            })
            .collect();
        let at: Vec<(usize, &[c64], [f64; 6])> = loads
            .iter()
            .zip(&shapes)
            .map(|(w, hs)| (w.rail, hs.as_slice(), w.load))
            .collect();
        self.end_step_at(&at);
    }

    /// [`TimeTrack::end_step`] with the loads' head shapes given: (rail, shapes, load).
    pub fn end_step_at(&mut self, loads: &[(usize, &[c64], [f64; 6])]) {
        for blk in &mut self.blocks {
            blk.f_next.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
        }
        for (rail, hs, load) in loads {
            self.add_load(*rail, hs, load, true);
        }
        self.finish_step();
    }

    /// The end of a step once `f_next` holds the loads at t + h: z_{n+1} = y + S⁻¹ f_{n+1},
    /// then ż, z̈ by Newmark.
    fn finish_step(&mut self) {
        let c = self.consts();
        for blk in &mut self.blocks {
            let f = std::mem::take(&mut blk.f_next);
            finish_block(blk, &f, &mut self.scratch, &c);
            blk.f_next = f;
        }
        self.t += self.h;
    }

    /// [`TimeTrack::end_step`] with the complex LU's S⁻¹ in plain complex sums: the reference
    /// the packed S⁻¹'s step is tested against.
    #[cfg(test)]
    pub(super) fn end_step_reference(&mut self, loads: &[HeadLoad]) {
        for blk in &mut self.blocks {
            blk.f_next.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
        }
        let (mut tab, mut hs) = (vec![], vec![]);
        for w in loads {
            self.head_shapes(w.x, &mut tab, &mut hs);
            self.add_load(w.rail, &hs, &w.load, true);
        }
        let h = self.h;
        let (a0, a1) = (4.0 / (h * h), 4.0 / h);
        for blk in &mut self.blocks {
            let n = blk.n;
            for i in 0..n {
                let mut acc = blk.y[i];
                for j in 0..n {
                    acc += blk.sinv_lu[i * n + j] * blk.f_next[j];
                }
                let znew = (acc - blk.z[i]) * a0 - blk.zd[i] * a1 - blk.zdd[i];
                blk.zd[i] += (blk.zdd[i] + znew) * (h / 2.0);
                blk.zdd[i] = znew;
                blk.z[i] = acc;
            }
        }
        self.t += self.h;
    }

    /// The largest difference between the packed S⁻¹ and the complex LU's over the blocks,
    /// relative to each block's largest entry, and the largest of |S S⁻¹ − I| with the packed
    /// S⁻¹ (S = K + a₂ C + a₀ M from the blocks' K, C and M).
    #[cfg(test)]
    pub(super) fn packed_inverse_error(&self) -> (f64, f64) {
        let (a0, a2) = (4.0 / (self.h * self.h), 2.0 / self.h);
        let (mut vs_lu, mut identity) = (0.0f64, 0.0f64);
        for blk in &self.blocks {
            let n = blk.n;
            let big = blk.sinv_lu.iter().map(|v| v.norm()).fold(0.0, f64::max);
            for i in 0..n {
                for j in 0..n {
                    vs_lu = vs_lu.max((blk.sinv(i, j) - blk.sinv_lu[i * n + j]).norm() / big);
                    let mut e = c64::new(0.0, 0.0);
                    for k in 0..n {
                        let mut sik = blk.k[(i, k)] + blk.c[i * n + k] * a2;
                        if i == k {
                            sik += a0 * blk.m[i];
                        }
                        e += sik * blk.sinv(k, j);
                    }
                    if i == j {
                        e -= 1.0;
                    }
                    identity = identity.max(e.norm());
                }
            }
        }
        (vs_lu, identity)
    }

    /// Pose of rail r's head (as [`TimeTrack::pose`]) for its shapes.
    pub fn pose_at(&self, rail: usize, hs: &[c64]) -> [f64; 6] {
        self.pose_of(rail, hs, |b, i| b.z[i])
    }

    /// Changes the load at the start of the step about to begin: the accelerations z̈_n take
    /// the difference `delta` between the load the contact reported and the one the last step
    /// ended with (M z̈ = f − C ż − K z with M diagonal).
    pub fn correct_start(&mut self, rail: usize, hs: &[c64], delta: &[f64; 6]) {
        self.add_load(rail, hs, delta, false);
    }

    /// The step's compliance of rail r's head at x (6 × 6, track frame, row: pose, column:
    /// load): how much the pose at t + h moves per unit load at t + h through S⁻¹,
    /// G = Σ_b w_b Re(Pᵀ S_b⁻¹ P̄) over the head's pose shapes P at x.
    pub fn step_compliance(&self, rail: usize, x: f64) -> [[f64; 6]; 6] {
        let mut tab = vec![];
        self.phases(x, &mut tab);
        let mut g = [[0.0; 6]; 6];
        for blk in &self.blocks {
            let nb = blk.waves.len();
            let p: Vec<[c64; 6]> = blk.pose[rail]
                .iter()
                .zip(&blk.cidx)
                .map(|(sh, &ci)| sh.map(|v| v * tab[ci]))
                .collect();
            for col in 0..6 {
                // u = S⁻¹ P̄ e_col on the rail's rows.
                let u: Vec<c64> = (0..nb)
                    .map(|i| {
                        (0..nb)
                            .map(|j| blk.sinv(rail * nb + i, rail * nb + j) * p[j][col].conj())
                            .sum()
                    })
                    .collect();
                for (k, gk) in g.iter_mut().enumerate() {
                    let v: c64 = (0..nb).map(|i| p[i][k] * u[i]).sum();
                    gk[col] += blk.weight * v.re;
                }
            }
        }
        g
    }

    /// Puts the track at rest in its static deflection under `loads` (K z = f per block, ż = 0,
    /// z̈ = 0: the loads are balanced).
    pub fn rest_under(&mut self, loads: &[HeadLoad]) {
        for blk in &mut self.blocks {
            blk.f_next.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
        }
        let (mut tab, mut hs) = (vec![], vec![]);
        for w in loads {
            self.head_shapes(w.x, &mut tab, &mut hs);
            self.add_load(w.rail, &hs, &w.load, true);
        }
        for blk in &mut self.blocks {
            let n = blk.n;
            let f = Mat::<c64>::from_fn(n, 1, |i, _| blk.f_next[i]);
            let z = blk.k.partial_piv_lu().solve(&f);
            for i in 0..n {
                blk.z[i] = z[(i, 0)];
                blk.zd[i] = c64::new(0.0, 0.0);
                blk.zdd[i] = c64::new(0.0, 0.0);
            }
        }
    }

    /// Roll (rad, about x; the section's rigid rotation, M-projected) and roll rate (rad/s) of
    /// rail r's section at x.
    pub fn roll(&self, rail: usize, x: f64) -> (f64, f64) {
        let tr = &*self.track;
        let mut tab = vec![];
        self.phases(x, &mut tab);
        let cmax = self.cmax as i64;
        let (mut r, mut rd) = (0.0, 0.0);
        for blk in &self.blocks {
            let nb = blk.waves.len();
            let (mut a, mut ad) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
            for (i, &wi) in blk.waves.iter().enumerate() {
                let wv = &tr.waves[wi];
                let ph = tab[(wv.c + cmax) as usize] * wv.roll;
                a += blk.z[rail * nb + i] * ph;
                ad += blk.zd[rail * nb + i] * ph;
            }
            r += blk.weight * a.re;
            rd += blk.weight * ad.re;
        }
        (r, rd)
    }

    /// Displacement and velocity (y, z; track frame) of rail r's head at x.
    pub fn head(&self, rail: usize, x: f64) -> ([f64; 2], [f64; 2]) {
        let (p, v) = self.pose(rail, x);
        ([p[1], p[2]], [v[1], v[2]])
    }

    /// Mechanical energy ½ żᴴ M ż + ½ zᴴ K z of the whole ring (J).
    pub fn energy(&self) -> f64 {
        let mut e = 0.0;
        for blk in &self.blocks {
            let n = blk.n;
            let mut eb = 0.0;
            for i in 0..n {
                eb += 0.5 * blk.m[i] * blk.zd[i].norm_sqr();
                let mut kz = c64::new(0.0, 0.0);
                for j in 0..n {
                    kz += blk.k[(i, j)] * blk.z[j];
                }
                eb += 0.5 * (blk.z[i].conj() * kz).re;
            }
            e += blk.weight * eb;
        }
        e
    }

    /// Sets the velocity of the Bloch sleeper DOF `dof` (0..6) of block b to `v` (a start for
    /// tests, without loads), with the consistent acceleration z̈ = −M⁻¹ (C ż + K z).
    pub fn kick_sleeper(&mut self, b: usize, dof: usize, v: f64) {
        let blk = &mut self.blocks[b];
        let n = blk.n;
        blk.zd[n - 6 + dof] = c64::new(v, 0.0);
        for i in 0..n {
            let mut acc = c64::new(0.0, 0.0);
            for j in 0..n {
                acc += blk.c[i * n + j] * blk.zd[j] + blk.k[(i, j)] * blk.z[j];
            }
            blk.zdd[i] = -acc / blk.m[i];
        }
    }
}

/// Lanes of the batched wheel passes ([`HeadSet`]): up to this many wheels of one rail at once.
const LANES: usize = 4;

/// A set of wheels for the batched, fused passes of a step ([`TimeTrack::begin_step_set`],
/// [`TimeTrack::end_step_set`]): the wheels are grouped by rail, [`LANES`] to a group in their
/// order; a group keeps its lanes' phase factors side by side (real and imaginary parts
/// apart), E_b for the integrated blocks and A_k ([`TimeTrack::factors`]), at the wheels'
/// present positions and, during a step, at the next ones. The passes take the blocks one
/// after the other and do all of a block's work while its data are in the cache: in the first
/// sweep the start's correction, the free part and the free poses; in the second the loads, the
/// step's end and the poses. A wave's phase in a lane is E_b A_k, formed once for the block's
/// run of waves of one c. A pass reads each wave's shape coefficients and state once for the
/// whole group, and the lanes' sums vectorise. Every lane takes the products and sums of the
/// wheel-by-wheel functions ([`TimeTrack::free_pose`], [`TimeTrack::pose_at`],
/// [`TimeTrack::end_step_at`], [`TimeTrack::correct_start`]) in their order, so the results are
/// theirs to the bit (test `batched_passes_are_the_single_ones`).
#[derive(Debug, Clone)]
pub struct HeadSet {
    /// Per wheel: its group and lane.
    slots: Vec<(usize, usize)>,
    groups: Vec<Group>,
    /// Scratch of [`TimeTrack::factors`].
    eb: Vec<c64>,
    ak: Vec<c64>,
}

#[derive(Debug, Clone)]
struct Group {
    rail: usize,
    /// The wheels of the used lanes, in lane order.
    wheels: Vec<usize>,
    /// The lanes' factors at their present positions and at the next ones.
    now: Factors,
    next: Factors,
}

/// Phase factors of a group's lanes (unused lanes zero): E_b per integrated block b, A_k at
/// k + K.
#[derive(Debug, Clone)]
struct Factors {
    eb_re: Vec<[f64; LANES]>,
    eb_im: Vec<[f64; LANES]>,
    ak_re: Vec<[f64; LANES]>,
    ak_im: Vec<[f64; LANES]>,
}

impl Factors {
    fn set(&mut self, lane: usize, eb: &[c64], ak: &[c64]) {
        for (k, v) in eb.iter().enumerate() {
            self.eb_re[k][lane] = v.re;
            self.eb_im[k][lane] = v.im;
        }
        for (k, v) in ak.iter().enumerate() {
            self.ak_re[k][lane] = v.re;
            self.ak_im[k][lane] = v.im;
        }
    }
}

impl HeadSet {
    /// Number of wheels.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

/// A group's lane values of the wheels `loads` (per wheel, six components) and the lanes
/// used: all of the group's wheels, or with `skip_zero` those whose load is not zero.
fn lanes_of(grp: &Group, loads: &[[f64; 6]], skip_zero: bool) -> ([[f64; LANES]; 6], [bool; LANES]) {
    let mut q = [[0.0; LANES]; 6];
    let mut used = [false; LANES];
    for (l, &wh) in grp.wheels.iter().enumerate() {
        used[l] = !skip_zero || loads[wh].iter().any(|v| *v != 0.0);
        for k in 0..6 {
            q[k][l] = loads[wh][k];
        }
    }
    (q, used)
}

impl<R: Deref<Target = RingTrack>> TimeTrack<R> {
    /// A head set for wheels on the rails `rails` (0 = left, 1 = right; one entry per wheel),
    /// their phases zero until [`TimeTrack::place`] sets them.
    pub fn head_set(&self, rails: &[usize]) -> HeadSet {
        let factors = || Factors {
            eb_re: vec![[0.0; LANES]; self.blocks.len()],
            eb_im: vec![[0.0; LANES]; self.blocks.len()],
            ak_re: vec![[0.0; LANES]; 2 * self.kmax + 1],
            ak_im: vec![[0.0; LANES]; 2 * self.kmax + 1],
        };
        let mut groups: Vec<Group> = vec![];
        let mut slots = Vec::with_capacity(rails.len());
        for (w, &rail) in rails.iter().enumerate() {
            let g = match groups.iter().rposition(|g| g.rail == rail) {
                Some(g) if groups[g].wheels.len() < LANES => g,
                _ => {
                    groups.push(Group {
                        rail,
                        wheels: vec![],
                        now: factors(),
                        next: factors(),
                    });
                    groups.len() - 1
                }
            };
            slots.push((g, groups[g].wheels.len()));
            groups[g].wheels.push(w);
        }
        HeadSet {
            slots,
            groups,
            eb: vec![],
            ak: vec![],
        }
    }

    /// Puts wheel `wheel` of the set at x: its phases, those of [`TimeTrack::head_shapes`].
    pub fn place(&self, set: &mut HeadSet, wheel: usize, x: f64) {
        let (g, lane) = set.slots[wheel];
        self.factors(x, self.blocks.len(), &mut set.eb, &mut set.ak);
        set.groups[g].now.set(lane, &set.eb, &set.ak);
    }

    /// The first sweep of a step for the set's wheels, block by block: the start's correction
    /// [`TimeTrack::correct_start`] of every wheel (`delta` per wheel, in the wheels' order; a
    /// wheel whose delta is zero is left out, as the model leaves it out), the free part
    /// [`TimeTrack::begin_step`], then the wheels moved to `x_next` (per wheel) and their free
    /// poses [`TimeTrack::free_pose`] there: (pose, Hᵀ (a₂ z + ż)) per wheel in `out`.
    pub fn begin_step_set(
        &mut self,
        set: &mut HeadSet,
        delta: &[[f64; 6]],
        x_next: &[f64],
        out: &mut [([f64; 6], [f64; 6])],
    ) {
        for (wh, &x) in x_next.iter().enumerate() {
            let (g, lane) = set.slots[wh];
            self.factors(x, self.blocks.len(), &mut set.eb, &mut set.ak);
            set.groups[g].next.set(lane, &set.eb, &set.ak);
        }
        let lanes: Vec<_> = set.groups.iter().map(|g| lanes_of(g, delta, true)).collect();
        let mut pose = vec![[[0.0; LANES]; 6]; set.groups.len()];
        let mut rate = pose.clone();
        let c = self.consts();
        let TimeTrack {
            blocks, scratch, vs, ..
        } = self;
        blocks.iter().take(PREFETCH_AHEAD).for_each(prefetch_block);
        for b in 0..blocks.len() {
            if let Some(ahead) = blocks.get(b + PREFETCH_AHEAD) {
                prefetch_block(ahead);
            }
            let blk = &mut blocks[b];
            let nb = blk.waves.len();
            for (grp, (q, used)) in set.groups.iter().zip(&lanes) {
                if used.iter().any(|u| *u) {
                    let r = grp.rail;
                    add_block(
                        &mut blk.zdd[r * nb..(r + 1) * nb],
                        &blk.coef[r],
                        &blk.kidx,
                        &grp.now,
                        b,
                        q,
                        used,
                    );
                }
            }
            begin_block(blk, scratch, vs, &c);
            for (g, grp) in set.groups.iter().enumerate() {
                let r = grp.rail;
                let rows = r * nb..(r + 1) * nb;
                let [p, w] = read_block([&blk.y[rows.clone()], &vs[rows]], &blk.coef[r], &blk.kidx, &grp.next, b);
                add_weighted(&mut pose[g], blk.weight, &p);
                add_weighted(&mut rate[g], blk.weight, &w);
            }
        }
        for (g, grp) in set.groups.iter_mut().enumerate() {
            std::mem::swap(&mut grp.now, &mut grp.next);
            for (l, &wh) in grp.wheels.iter().enumerate() {
                out[wh] = (lane(&pose[g], l), lane(&rate[g], l));
            }
        }
    }

    /// The second sweep of the step begun by [`TimeTrack::begin_step_set`], block by block:
    /// [`TimeTrack::end_step_at`] with the loads of the set's wheels (`loads` per wheel), then
    /// their poses [`TimeTrack::pose_at`] in `out`.
    pub fn end_step_set(&mut self, set: &HeadSet, loads: &[[f64; 6]], out: &mut [[f64; 6]]) {
        let lanes: Vec<_> = set.groups.iter().map(|g| lanes_of(g, loads, false)).collect();
        let mut pose = vec![[[0.0; LANES]; 6]; set.groups.len()];
        let c = self.consts();
        let TimeTrack {
            blocks, scratch, fs, ..
        } = self;
        // The blocks' data are in the cache from the first sweep: no prefetch.
        for (b, blk) in blocks.iter_mut().enumerate() {
            let nb = blk.waves.len();
            let f = &mut fs[..2 * nb];
            f.fill(c64::new(0.0, 0.0));
            for (grp, (q, used)) in set.groups.iter().zip(&lanes) {
                let r = grp.rail;
                add_block(
                    &mut f[r * nb..(r + 1) * nb],
                    &blk.coef[r],
                    &blk.kidx,
                    &grp.now,
                    b,
                    q,
                    used,
                );
            }
            finish_block(blk, f, scratch, &c);
            for (g, grp) in set.groups.iter().enumerate() {
                let r = grp.rail;
                let [p] = read_block([&blk.z[r * nb..(r + 1) * nb]], &blk.coef[r], &blk.kidx, &grp.now, b);
                add_weighted(&mut pose[g], blk.weight, &p);
            }
        }
        self.t += self.h;
        for (g, grp) in set.groups.iter().enumerate() {
            for (l, &wh) in grp.wheels.iter().enumerate() {
                out[wh] = lane(&pose[g], l);
            }
        }
    }
}

/// How many blocks ahead of the one in work the sweeps prefetch.
const PREFETCH_AHEAD: usize = 1;

/// Asks the processor to fetch a block's data of the step into the cache (software prefetch,
/// a hint without effect on the results): S⁻¹, the shape coefficients and the states, every
/// 64-byte line. A run's track process finds them evicted by the other processes at the start
/// of its step; the hardware's own prefetch does not look ahead across the blocks' separate
/// arrays.
#[inline]
fn prefetch_block(blk: &TBlock) {
    #[cfg(target_arch = "x86_64")]
    {
        fn lines<T>(v: &[T]) {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let p = v.as_ptr().cast::<i8>();
            let bytes = std::mem::size_of_val(v);
            let mut off = 0;
            while off < bytes {
                // SAFETY: a prefetch reads nothing; the address lies within v.
                unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(off)) };
                off += 64;
            }
        }
        lines(&blk.sinv);
        lines(&blk.coef[0]);
        lines(&blk.coef[1]);
        lines(&blk.z);
        lines(&blk.zd);
        lines(&blk.zdd);
        lines(&blk.y);
        lines(&blk.m);
        lines(&blk.d_rail);
        lines(&blk.kidx);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = blk;
}

fn lane(v: &[[f64; LANES]; 6], l: usize) -> [f64; 6] {
    std::array::from_fn(|k| v[k][l])
}

/// out += w acc, component by component and lane by lane.
fn add_weighted(out: &mut [[f64; LANES]; 6], w: f64, acc: &[[f64; LANES]; 6]) {
    for k in 0..6 {
        for l in 0..LANES {
            out[k][l] += w * acc[k][l];
        }
    }
}

/// A group's sums of one block's waves for the pose from the block vectors `vs` (each its rail's
/// rows: z, y or v), lane by lane [`TimeTrack::pose_of`]'s sums of the block (before its
/// weight): per vector, Σ_m Re(P_m ph_m q_m) with ph_m = E_b A_k of the lanes.
#[inline]
fn read_block<const N: usize>(
    vs: [&[c64]; N],
    coef: &[[f64; 7]],
    kidx: &[usize],
    f: &Factors,
    b: usize,
) -> [[[f64; LANES]; 6]; N] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX, checked just above.
        return unsafe { read_block_avx(vs, coef, kidx, f, b) };
    }
    read_block_body(vs, coef, kidx, f, b)
}

/// [`read_block`] in AVX: the lanes in one register; the same products and sums as
/// [`read_block_body`] lane by lane (no fused multiply–add).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn read_block_avx<const N: usize>(
    vs: [&[c64]; N],
    coef: &[[f64; 7]],
    kidx: &[usize],
    f: &Factors,
    b: usize,
) -> [[[f64; LANES]; 6]; N] {
    use std::arch::x86_64::*;
    let nb = coef.len();
    assert!(kidx.len() >= nb && vs.iter().all(|v| v.len() >= nb));
    let zero = _mm256_setzero_pd();
    let mut acc = [[zero; 6]; N];
    // SAFETY (all loads): every [f64; LANES] holds 4 values.
    let (er, ei) = unsafe {
        (
            _mm256_loadu_pd(f.eb_re[b].as_ptr()),
            _mm256_loadu_pd(f.eb_im[b].as_ptr()),
        )
    };
    let (mut pr, mut pi) = (zero, zero);
    let mut last = usize::MAX;
    for i in 0..nb {
        let k = kidx[i];
        if k != last {
            let (ar, ai) = unsafe {
                (
                    _mm256_loadu_pd(f.ak_re[k].as_ptr()),
                    _mm256_loadu_pd(f.ak_im[k].as_ptr()),
                )
            };
            // E_b A_k as c64's product.
            pr = _mm256_sub_pd(_mm256_mul_pd(er, ar), _mm256_mul_pd(ei, ai));
            pi = _mm256_add_pd(_mm256_mul_pd(er, ai), _mm256_mul_pd(ei, ar));
            last = k;
        }
        let a = &coef[i];
        let c = |k: usize| _mm256_set1_pd(a[k]);
        for (acc, v) in acc.iter_mut().zip(&vs) {
            let q = v[i];
            let (qr, qi) = (_mm256_set1_pd(q.re), _mm256_set1_pd(q.im));
            let x = _mm256_sub_pd(_mm256_mul_pd(pr, qr), _mm256_mul_pd(pi, qi));
            let y = _mm256_add_pd(_mm256_mul_pd(pr, qi), _mm256_mul_pd(pi, qr));
            acc[0] = _mm256_add_pd(acc[0], _mm256_sub_pd(_mm256_mul_pd(c(0), x), _mm256_mul_pd(c(1), y)));
            acc[1] = _mm256_add_pd(acc[1], _mm256_mul_pd(c(2), x));
            acc[2] = _mm256_add_pd(acc[2], _mm256_mul_pd(c(3), x));
            acc[3] = _mm256_add_pd(acc[3], _mm256_mul_pd(c(4), x));
            acc[4] = _mm256_add_pd(acc[4], _mm256_mul_pd(c(6), y));
            acc[5] = _mm256_sub_pd(acc[5], _mm256_mul_pd(c(5), y));
        }
    }
    let mut res = [[[0.0; LANES]; 6]; N];
    for (r, a) in res.iter_mut().zip(&acc) {
        for k in 0..6 {
            // SAFETY: r[k] holds LANES = 4 values.
            unsafe { _mm256_storeu_pd(r[k].as_mut_ptr(), a[k]) };
        }
    }
    res
}

/// [`read_block`] without AVX, and the definition of its sums: [`TimeTrack::pose_of`]'s of one
/// block, lane by lane.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
fn read_block_body<const N: usize>(
    vs: [&[c64]; N],
    coef: &[[f64; 7]],
    kidx: &[usize],
    f: &Factors,
    b: usize,
) -> [[[f64; LANES]; 6]; N] {
    let mut acc = [[[0.0; LANES]; 6]; N];
    let (er, ei) = (f.eb_re[b], f.eb_im[b]);
    for (i, (a, &k)) in coef.iter().zip(kidx).enumerate() {
        let (ar, ai) = (f.ak_re[k], f.ak_im[k]);
        for (acc, v) in acc.iter_mut().zip(&vs) {
            let q = v[i];
            for l in 0..LANES {
                // ph = E_b A_k and ph q as c64's products, then accumulate().
                let (pr, pi) = (er[l] * ar[l] - ei[l] * ai[l], er[l] * ai[l] + ei[l] * ar[l]);
                let re = pr * q.re - pi * q.im;
                let im = pr * q.im + pi * q.re;
                acc[0][l] += a[0] * re - a[1] * im;
                acc[1][l] += a[2] * re;
                acc[2][l] += a[3] * re;
                acc[3][l] += a[4] * re;
                acc[4][l] += a[6] * im;
                acc[5][l] -= a[5] * im;
            }
        }
    }
    acc
}

/// Adds a group's loads `q` (component, lane) of the lanes `used` to one block's rows of the
/// group's rail (`target`: z̈ or f_next), lane by lane [`TimeTrack::add_load`]'s products, the
/// lanes added in order.
#[inline]
fn add_block(
    target: &mut [c64],
    coef: &[[f64; 7]],
    kidx: &[usize],
    f: &Factors,
    b: usize,
    q: &[[f64; LANES]; 6],
    used: &[bool; LANES],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX, checked just above.
        unsafe { add_block_avx(target, coef, kidx, f, b, q, used) };
        return;
    }
    add_block_body(target, coef, kidx, f, b, q, used);
}

/// [`add_block`] in AVX: the lanes' contributions in one register, the unused lanes' set to
/// −0 (which leaves any sum as it is), then added to each row in the lanes' order; the same
/// products and sums as [`add_block_body`] (no fused multiply–add).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn add_block_avx(
    target: &mut [c64],
    coef: &[[f64; 7]],
    kidx: &[usize],
    f: &Factors,
    b: usize,
    q: &[[f64; LANES]; 6],
    used: &[bool; LANES],
) {
    use std::arch::x86_64::*;
    let nb = coef.len();
    assert!(kidx.len() >= nb && target.len() >= nb);
    // SAFETY (the loads and stores below): every array read or written holds LANES = 4 values.
    let [qx, qy, qz, mx, my, mz] = q.map(|c| unsafe { _mm256_loadu_pd(c.as_ptr()) });
    let mask = used.map(|u| if u { f64::from_bits(u64::MAX) } else { 0.0 });
    let mask = unsafe { _mm256_loadu_pd(mask.as_ptr()) };
    let neg = _mm256_set1_pd(-0.0);
    let zero = _mm256_setzero_pd();
    let (er, ei) = unsafe {
        (
            _mm256_loadu_pd(f.eb_re[b].as_ptr()),
            _mm256_loadu_pd(f.eb_im[b].as_ptr()),
        )
    };
    let (mut pr, mut p_im) = (zero, zero);
    let mut last = usize::MAX;
    for (i, t) in target.iter_mut().take(nb).enumerate() {
        let k = kidx[i];
        if k != last {
            let (ar, ai) = unsafe {
                (
                    _mm256_loadu_pd(f.ak_re[k].as_ptr()),
                    _mm256_loadu_pd(f.ak_im[k].as_ptr()),
                )
            };
            // E_b A_k as c64's product, then its conjugate.
            pr = _mm256_sub_pd(_mm256_mul_pd(er, ar), _mm256_mul_pd(ei, ai));
            let pi = _mm256_add_pd(_mm256_mul_pd(er, ai), _mm256_mul_pd(ei, ar));
            p_im = _mm256_xor_pd(pi, neg);
            last = k;
        }
        let a = &coef[i];
        let c = |k: usize| _mm256_set1_pd(a[k]);
        let g_re = _mm256_add_pd(
            _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(c(0), qx), _mm256_mul_pd(c(2), qy)),
                _mm256_mul_pd(c(3), qz),
            ),
            _mm256_mul_pd(c(4), mx),
        );
        let g_im = _mm256_sub_pd(
            _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(-a[1]), qx), _mm256_mul_pd(c(6), my)),
            _mm256_mul_pd(c(5), mz),
        );
        let cr = _mm256_sub_pd(_mm256_mul_pd(pr, g_re), _mm256_mul_pd(p_im, g_im));
        let ci = _mm256_add_pd(_mm256_mul_pd(pr, g_im), _mm256_mul_pd(p_im, g_re));
        let (cr, ci) = (_mm256_blendv_pd(neg, cr, mask), _mm256_blendv_pd(neg, ci, mask));
        // The lanes as (re, im) pairs: lanes 0, 2 in `even`, 1, 3 in `odd`.
        let even = _mm256_unpacklo_pd(cr, ci);
        let odd = _mm256_unpackhi_pd(cr, ci);
        let tp = (t as *mut c64).cast::<f64>();
        // SAFETY: c64 is two f64 (re, im) side by side.
        unsafe {
            let mut v = _mm_loadu_pd(tp);
            v = _mm_add_pd(v, _mm256_castpd256_pd128(even));
            v = _mm_add_pd(v, _mm256_castpd256_pd128(odd));
            v = _mm_add_pd(v, _mm256_extractf128_pd::<1>(even));
            v = _mm_add_pd(v, _mm256_extractf128_pd::<1>(odd));
            _mm_storeu_pd(tp, v);
        }
    }
}

/// [`add_block`] without AVX, and the definition of its sums: [`TimeTrack::add_load`]'s of one
/// block, lane by lane, the lanes added in order.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
fn add_block_body(
    target: &mut [c64],
    coef: &[[f64; 7]],
    kidx: &[usize],
    f: &Factors,
    b: usize,
    q: &[[f64; LANES]; 6],
    used: &[bool; LANES],
) {
    let [qx, qy, qz, mx, my, mz] = q;
    let (er, ei) = (f.eb_re[b], f.eb_im[b]);
    for ((t, a), &k) in target.iter_mut().zip(coef).zip(kidx) {
        let (ar, ai) = (f.ak_re[k], f.ak_im[k]);
        for l in 0..LANES {
            if used[l] {
                let g_re = a[0] * qx[l] + a[2] * qy[l] + a[3] * qz[l] + a[4] * mx[l];
                let g_im = -a[1] * qx[l] + a[6] * my[l] - a[5] * mz[l];
                // conj(E_b A_k) g, as c64's products.
                let (p_re, p_im) = (er[l] * ar[l] - ei[l] * ai[l], -(er[l] * ai[l] + ei[l] * ar[l]));
                t.re += p_re * g_re - p_im * g_im;
                t.im += p_re * g_im + p_im * g_re;
            }
        }
    }
}

/// The step's constants: h, a₀ = 4/h², a₁ = 4/h, a₂ = 2/h, c_p/γ and c_p a₀/γ (module docs).
struct StepConsts {
    h: f64,
    a0: f64,
    a1: f64,
    a2: f64,
    cg: f64,
    beta: f64,
}

/// [`TimeTrack::begin_step`] of one block: its free part y = S⁻¹ r₀, and v = a₂ z + ż in
/// `vs` (its first n values).
fn begin_block(blk: &mut TBlock, scratch: &mut [Vec<f64>; 4], vs: &mut [c64], c: &StepConsts) {
    let (a0, a1, a2, cg, beta) = (c.a0, c.a1, c.a2, c.cg, c.beta);
    let [g_re, g_im, acc_re, acc_im] = scratch;
    let n = blk.n;
    let nr = n - 6;
    // v = a₂ z + ż, g = M (u − β v) + D v / γ (the rails' D diagonal, the sleeper's
    // 6 × 6 below).
    let (g_re, g_im) = (&mut g_re[..n + 4], &mut g_im[..n + 4]);
    let rows = (blk.z.iter().zip(&blk.zd).zip(&blk.zdd))
        .zip(blk.m.iter().zip(vs.iter_mut()))
        .zip(g_re.iter_mut().zip(g_im.iter_mut()));
    let d = blk.d_rail.iter().map(Some).chain(std::iter::repeat(None));
    for (((((z, zd), zdd), (m, vo)), (gr, gi)), d) in rows.zip(d) {
        let v = *z * a2 + *zd;
        let u = *z * a0 + *zd * a1 + *zdd;
        let mut g = (u - v * beta) * *m;
        if let Some(d) = d {
            g += v * *d;
        }
        *vo = v;
        *gr = g.re;
        *gi = g.im;
    }
    for (a, row) in blk.d_sleeper.iter().enumerate() {
        let mut g = c64::new(0.0, 0.0);
        for (d, v) in row.iter().zip(&vs[nr..n]) {
            g += *v * *d;
        }
        g_re[nr + a] += g.re;
        g_im[nr + a] += g.im;
    }
    // y = (c_p/γ) v + D R (D^H g).
    for &i in &blk.odd {
        (g_re[i], g_im[i]) = (g_im[i], -g_re[i]);
    }
    g_re[n..].fill(0.0);
    g_im[n..].fill(0.0);
    acc_re[..n + 4].fill(0.0);
    acc_im[..n + 4].fill(0.0);
    sym_gaxpy(n, n, &blk.sinv, g_re, g_im, acc_re, acc_im);
    for &i in &blk.odd {
        (acc_re[i], acc_im[i]) = (-acc_im[i], acc_re[i]);
    }
    for ((y, v), (ar, ai)) in blk.y.iter_mut().zip(&vs[..n]).zip(acc_re.iter().zip(acc_im.iter())) {
        *y = *v * cg + c64::new(*ar, *ai);
    }
}

/// [`TimeTrack::finish_step`] of one block with its loads at t + h on the rail rows `f_next`.
fn finish_block(blk: &mut TBlock, f_next: &[c64], scratch: &mut [Vec<f64>; 4], c: &StepConsts) {
    let (h, a0, a1) = (c.h, c.a0, c.a1);
    let [f_re, f_im, acc_re, acc_im] = scratch;
    let n = blk.n;
    let nr = 2 * blk.waves.len();
    // f_next lives on the rail rows only: the first nr columns of R⁻¹. In D^H's frame:
    // D^H z = D^H y + R⁻¹ D^H f.
    for ((f, r), i) in f_next[..nr].iter().zip(f_re.iter_mut()).zip(f_im.iter_mut()) {
        *r = f.re;
        *i = f.im;
    }
    f_re[nr..n + 4].fill(0.0);
    f_im[nr..n + 4].fill(0.0);
    for ((y, r), i) in blk.y.iter().zip(acc_re.iter_mut()).zip(acc_im.iter_mut()) {
        *r = y.re;
        *i = y.im;
    }
    for &i in &blk.odd {
        (f_re[i], f_im[i]) = (f_im[i], -f_re[i]);
        (acc_re[i], acc_im[i]) = (acc_im[i], -acc_re[i]);
    }
    sym_gaxpy(n, nr, &blk.sinv, f_re, f_im, acc_re, acc_im);
    for &i in &blk.odd {
        (acc_re[i], acc_im[i]) = (-acc_im[i], acc_re[i]);
    }
    let rows =
        (blk.z.iter_mut().zip(blk.zd.iter_mut()).zip(blk.zdd.iter_mut())).zip(acc_re[..n].iter().zip(&acc_im[..n]));
    for (((z, zd), zdd), (ar, ai)) in rows {
        let acc = c64::new(*ar, *ai);
        let znew = (acc - *z) * a0 - *zd * a1 - *zdd;
        *zd += (*zdd + znew) * (h / 2.0);
        *zdd = znew;
        *z = acc;
    }
}

impl TBlock {
    /// Entry (i, j) of S⁻¹ = D R⁻¹ D^H from the packed R⁻¹: d_i conj(d_j) R⁻¹_ij with d = i on
    /// the odd unknowns, 1 on the others.
    fn sinv(&self, i: usize, j: usize) -> c64 {
        let v = packed_at(&self.sinv, self.n, i, j);
        match (self.odd.binary_search(&i).is_ok(), self.odd.binary_search(&j).is_ok()) {
            (true, false) => c64::new(0.0, v),
            (false, true) => c64::new(0.0, -v),
            _ => c64::new(v, 0.0),
        }
    }
}

/// The Bloch sleeper DOF (X, Y, Z, θ_x, θ_y, θ_z) that couple to the rail waves through
/// imaginary entries (module docs, "S⁻¹ real and half"): X, θ_y, θ_z.
const ODD_SLEEPER_DOF: [usize; 3] = [0, 4, 5];

/// Largest imaginary part of D^H S D, relative to its largest entry, taken as round-off.
const REAL_TOLERANCE: f64 = 1e-12;

/// conj(d_i) v d_j for d = i on the odd unknowns, 1 on the others.
fn scale(odd_i: bool, odd_j: bool, v: c64) -> c64 {
    match (odd_i, odd_j) {
        (true, false) => c64::new(v.im, -v.re),
        (false, true) => c64::new(-v.im, v.re),
        _ => v,
    }
}

/// Length of column j's strict lower part in the packed storage: n − 1 − j rows, padded with
/// zeros to a multiple of 4.
fn packed_len(n: usize, j: usize) -> usize {
    (n - 1 - j).next_multiple_of(4)
}

/// A real symmetric n × n matrix packed: its diagonal (n values), then column by column its
/// strict lower part (rows j + 1 .. n of column j, [`packed_len`] values with the zero
/// padding). Each entry below the diagonal is the mean of (i, j) and (j, i).
fn pack_symmetric(a: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut p: Vec<f64> = (0..n).map(|i| a[(i, i)]).collect();
    for j in 0..n {
        let len = packed_len(n, j);
        for i in j + 1..j + 1 + len {
            p.push(if i < n { 0.5 * (a[(i, j)] + a[(j, i)]) } else { 0.0 });
        }
    }
    p
}

/// Entry (i, j) of a [`pack_symmetric`] matrix of order n.
fn packed_at(p: &[f64], n: usize, i: usize, j: usize) -> f64 {
    if i == j {
        return p[i];
    }
    let (lo, hi) = (i.min(j), i.max(j));
    let off: usize = n + (0..lo).map(|k| packed_len(n, k)).sum::<usize>();
    p[off + hi - lo - 1]
}

/// y += R x for R real symmetric of order n packed ([`pack_symmetric`]) and x complex (real
/// and imaginary parts apart: two real products sharing R's loads), with x's rows from `cols`
/// on zero (only R's first `cols` columns are read). x and y hold n + 3 values at least, x's
/// past n zero. Column by column: row j takes R_jj x_j plus the dot of the column's lower part
/// with x below j (in four partial sums, added as (s₀ + s₂) + (s₁ + s₃)), and the rows below j
/// take the column times x_j. With AVX (checked at run time) the four partial sums and rows in
/// one register: the same products and sums, so the same result to the bit (no fused
/// multiply–add).
#[inline]
fn sym_gaxpy(n: usize, cols: usize, p: &[f64], x_re: &[f64], x_im: &[f64], y_re: &mut [f64], y_im: &mut [f64]) {
    let total = n + (0..n).map(|j| packed_len(n, j)).sum::<usize>();
    assert!(cols <= n && p.len() >= total);
    assert!(x_re.len() >= n + 3 && x_im.len() >= n + 3 && y_re.len() >= n + 3 && y_im.len() >= n + 3);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX, checked just above; the lengths, just above.
        unsafe { sym_gaxpy_avx(n, cols, p, x_re, x_im, y_re, y_im) };
        return;
    }
    sym_gaxpy_body(n, cols, p, x_re, x_im, y_re, y_im);
}

/// [`sym_gaxpy`] in AVX. The caller checks the lengths.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn sym_gaxpy_avx(
    n: usize,
    cols: usize,
    p: &[f64],
    x_re: &[f64],
    x_im: &[f64],
    y_re: &mut [f64],
    y_im: &mut [f64],
) {
    use std::arch::x86_64::*;
    let (xr, xi) = (x_re.as_ptr(), x_im.as_ptr());
    let (yr, yi) = (y_re.as_mut_ptr(), y_im.as_mut_ptr());
    let mut off = n;
    for j in 0..cols {
        let len = packed_len(n, j);
        // SAFETY (all loads and stores): the column's len values at off < p.len(); rows
        // j + 1 .. j + 1 + len ≤ n + 3 of x and y.
        unsafe {
            let col = p.as_ptr().add(off);
            let (bj_r, bj_i) = (_mm256_set1_pd(*xr.add(j)), _mm256_set1_pd(*xi.add(j)));
            let (mut sr, mut si) = (_mm256_setzero_pd(), _mm256_setzero_pd());
            let mut k = 0;
            while k < len {
                let a = _mm256_loadu_pd(col.add(k));
                let i = j + 1 + k;
                sr = _mm256_add_pd(sr, _mm256_mul_pd(a, _mm256_loadu_pd(xr.add(i))));
                si = _mm256_add_pd(si, _mm256_mul_pd(a, _mm256_loadu_pd(xi.add(i))));
                _mm256_storeu_pd(
                    yr.add(i),
                    _mm256_add_pd(_mm256_loadu_pd(yr.add(i)), _mm256_mul_pd(a, bj_r)),
                );
                _mm256_storeu_pd(
                    yi.add(i),
                    _mm256_add_pd(_mm256_loadu_pd(yi.add(i)), _mm256_mul_pd(a, bj_i)),
                );
                k += 4;
            }
            let hr = _mm_add_pd(_mm256_castpd256_pd128(sr), _mm256_extractf128_pd::<1>(sr));
            let hi = _mm_add_pd(_mm256_castpd256_pd128(si), _mm256_extractf128_pd::<1>(si));
            let (mut tr, mut ti) = ([0.0; 2], [0.0; 2]);
            _mm_storeu_pd(tr.as_mut_ptr(), hr);
            _mm_storeu_pd(ti.as_mut_ptr(), hi);
            let d = *p.as_ptr().add(j);
            *yr.add(j) += d * *xr.add(j) + (tr[0] + tr[1]);
            *yi.add(j) += d * *xi.add(j) + (ti[0] + ti[1]);
        }
        off += len;
    }
}

/// [`sym_gaxpy`] without AVX, and the definition of its sums.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
fn sym_gaxpy_body(n: usize, cols: usize, p: &[f64], x_re: &[f64], x_im: &[f64], y_re: &mut [f64], y_im: &mut [f64]) {
    let mut off = n;
    for j in 0..cols {
        let len = packed_len(n, j);
        let col = &p[off..off + len];
        let (bj_r, bj_i) = (x_re[j], x_im[j]);
        let (mut sr, mut si) = ([0.0; 4], [0.0; 4]);
        for (k, a4) in col.chunks_exact(4).enumerate() {
            for (l, a) in a4.iter().enumerate() {
                let i = j + 1 + 4 * k + l;
                sr[l] += a * x_re[i];
                si[l] += a * x_im[i];
                y_re[i] += a * bj_r;
                y_im[i] += a * bj_i;
            }
        }
        let d = p[j];
        y_re[j] += d * bj_r + ((sr[0] + sr[2]) + (sr[1] + sr[3]));
        y_im[j] += d * bj_i + ((si[0] + si[2]) + (si[1] + si[3]));
        off += len;
    }
}

/// Adds Re(P e^{iκx} q) for one wave (pq = e^{iκx} q / √l_R, P by its real coefficients
/// [a_re, a_im, u_y, u_z, θ_x, κ u_y, κ u_z]) to the six pose components.
#[inline(always)]
fn accumulate(acc: &mut [f64; 6], a: &[f64; 7], pq: c64) {
    let (re, im) = (pq.re, pq.im);
    acc[0] += a[0] * re - a[1] * im;
    acc[1] += a[2] * re;
    acc[2] += a[3] * re;
    acc[3] += a[4] * re;
    // θ_y = Re(−iκ u_z pq) = κ u_z Im(pq), θ_z = Re(iκ u_y pq) = −κ u_y Im(pq).
    acc[4] += a[6] * im;
    acc[5] -= a[5] * im;
}
