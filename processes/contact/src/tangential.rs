//! Steady-state rolling: the tangential contact problem on a uniform grid with Coulomb
//! friction (Kalker 1990 §5.3; Vollebregt & Kalker; Kaiser 2012 eqs. 33–35), for quasi-identical
//! bodies (the tangential problem does not feed back into the pressure).
//!
//! **Frame and sign conventions.** Contact frame of [`crate::grid`]: x along the direction of
//! travel of the wheel, y lateral, n from rail into wheel. τ = (τx, τy) is the tangential
//! traction exerted by the rail on the wheel, u = u(wheel) − u(rail) the tangential
//! displacement difference, u = A τ with the Cerruti coefficients of [`crate::influence`].
//! The creepages ξ, η and spin φ (1/m) are the rigid slip of the wheel relative to the rail,
//! divided by the rolling speed V: w(x, y) = (ξ − φ y, η + φ x).
//!
//! **Previous-particle rule, derived.** The contact patch travels with the wheel at +V along
//! x, so in the contact frame the material of both bodies streams through it at −V: a particle
//! enters at the front x = +a (leading edge) and leaves at x = −a (trailing edge). The
//! particle now at x was at x + da one time step Δt = da/V earlier. The slip velocity (rigid
//! slip plus the rate of the elastic displacement difference along the particle's path) is
//! s = V (w − ∂u/∂x), discretised per element i (centre x_i, upstream neighbour i+1 at
//! x_i + da) as
//!
//!   (S1)  s_i = w(x_i + da/2) + (u_i − u_{i+1})/da  [+ κ_i τ_i at a leading element, L3],
//!
//! Kaiser's u*(x, y) = u(x − da, y) in Kalker's frame, whose x axis points against the
//! direction of travel. In steady state u_i − u_{i+1} = (B τ)_i with the Toeplitz matrix
//! B(o) = A(o) − A(o + e_x), one element upstream. Consequence (checked by a test): particles
//! enter unstrained, so the adhesion area touches the leading edge and slip occurs at the
//! trailing edge (Carter 1926; Kaiser 2012 Fig. 10).
//!
//! **Order of the scheme.** (u_i − u_{i+1})/da = −∂u/∂x(x_i + da/2) + O(da²): the difference
//! is centred on the midpoint m_i = x_i + da/2, not on the element centre. Writing
//! q_j = τ_j − τ_{j+1} (the jump of the piecewise constant traction at m_j), u_i − u_{i+1} =
//! Σ_j A(m_i − m_j) q_j exactly: a collocation of the constant-element kernel for −da ∂τ/∂x on
//! the staggered grid m_j, second order in the interior. Three terms of the former scheme
//! were first order and are removed:
//! 1. the rigid slip was taken at x_i: with spin, w_y = η + φ x, this is a spurious lateral
//!    creepage −φ da/2 (a first-order error of Fy, docs/contact-bem.md). (R1): w at m_i.
//! 2. The leading element L of each run compares with u_{L+1} at x_L + da, outside the
//!    contact, where u departs from the adhesion field: with the traction T √(x_e − x) at the
//!    leading edge x_e, the local 2-D half-plane solution (Hilbert transform) gives beyond the
//!    edge ∂u/∂x = (smooth continuation) + π cos θ K T √(x − x_e), K = k_n n nᵀ + k_t t tᵀ,
//!    k_n = 2(1 − ν)/(π G) (traction normal to the edge, plane strain), k_t = 2/(π G) (along
//!    the edge, antiplane), n the outward edge normal at angle θ to x (from the slope dx_e/dy
//!    between neighbouring rows), t ⟂ n. The particle is in contact only from x_e on, so the
//!    consistent equation is u_L − u(x_e) + ∫_{x_L}^{x_e} w dx = (slip), which is (S1) with
//!
//!    (L1)  e = x_e − x_L,  d = x_L + da − x_e,  T = τ_L/√e,
//!    (L2)  u_{L+1} − u(x_e) = ∫_{x_e}^{x_L+da} w dx + (2/3) π cos θ K T d^{3/2},
//!    (L3)  κ_L = (2/3) π cos θ K d^{3/2}/(√e · da).
//!
//!    The edge x_e comes from the pressure (p² is linear near an edge, extrapolated from the
//!    last two elements of the run, e ∈ [0.02, 1] da). Without (L3) the error depends on where
//!    the edge falls on the grid (∝ d^{3/2}; the figures against Carter are in docs/contact-bem.md).
//! 3. The friction law paired τ_i (at x_i) with the direction of s_i (at m_i): with spin the
//!    slip direction turns along x, an O(da) error of Mz. (F2): the slip direction at the
//!    element centre, s̄_i = (3 s_i − s_{i+1})/2 (second-order extrapolation from upstream;
//!    the centred average (s_i + s_{i−1})/2 is as accurate but couples to the not yet swept
//!    downstream element and needs 3–6× more sweeps).
//!
//! The observed orders of convergence and the errors against Carter and Kalker are measured
//! in `tests/convergence.rs` and `tests/physics.rs` and listed in docs/contact-bem.md.
//!
//! **Friction law.** Adhesion: s_i = 0 and |τ| ≤ μ p (F1). Slip: τ = −μ p s̄/|s̄| (F2). Per
//! element the law is solved exactly given the slip contribution s0 of all other elements;
//! with the diagonal self coefficient C, slip gives s = s0 + C τ, and τ = −μ p e with
//! e_k = s0_k/(σ + μ p C_k), σ = |s| the root of Σ e_k² = 1 (Newton); for (F2) s0 and C are
//! those of s̄ (see `element_law`).
//!
//! **Outputs.** Traction, adhesion/slip map, slip velocity V s (m/s), frictional power
//! density |τ|·|V s| (W/m²; W/mm² only at the edges), creep forces Fx, Fy, spin moment
//! Mz = Σ (x τy − y τx) ΔA about the patch origin, and the total frictional power, W.
//!
//! **Solvers.** A plain element-wise Gauss–Seidel on s = w + B τ/da does not converge: the
//! self coefficient B(0) = A(0) − A(e_x) is small against the slowly decaying (Hilbert-like,
//! 1/r) sum of the not yet updated downstream coefficients, and the iteration flips signs.
//! Since the difference along x commutes with the Toeplitz A, B τ = A q with the traction
//! increments q_i = τ_i − τ_{i+1} along each row, and A is symmetric positive definite. The
//! solvers therefore sweep the elements from the leading to the trailing edge (Vollebregt's
//! SteadyGS ordering) and update each element as a change of its increment q_i: the traction
//! of the element and of all contact elements downstream of it in its row shifts by the same
//! δ, so the element's own slip responds with c_i = (A(0) − A(i − t_i + 1))/da (t_i the
//! trailing end of its contact run) and the element law above is solved with that c_i. This
//! is Gauss–Seidel on the SPD system in q with the friction law enforced in τ, under-relaxed
//! with ω = 0.5 (see [`RELAX`]), reduced when the residual stalls.
//! - [`TangGs`] (baseline): the slip of each element from the full direct sum before each
//!   element update.
//! - [`TangFft`] (fast): defect correction — the exact slip of all elements by one FFT
//!   product per outer iteration, then one such sweep in which an element's slip is corrected
//!   only for the increment changes of this sweep within a (2R+1)² near-field stencil of A;
//!   Anderson mixing over the last [`ANDERSON_DEPTH`] sweeps (the relaxed sweeps alone
//!   converge linearly and slowly: 100–340 sweeps for small creepages; with the mixing 20–30
//!   from cold, a few from a warm start). Its convergence test is a true residual: with the
//!   exact slip of the current traction, the largest change |τ_law − τ| / (μ pmax) the
//!   element friction law would make (zero exactly at the solution), not the size of the
//!   last relaxed update; a previous traction serves as a warm start.
//! - [`TangMarch`] (last resort if [`TangFft`] does not converge; seen at hard flange impacts,
//!   FF at 400 km/h): marching the instationary problem in pseudo-time steps Δt = da/V with
//!   u* = u^n(x + da) held per step, each step an SPD problem A/da solved by Gauss–Seidel;
//!   robust but thousands of sweeps. [`TangMarch::solve_accepting`] keeps a march whose
//!   budget runs out within a given residual (the BEM: 1000 tolerances, counted).

use crate::error::ContactError;
use crate::fftconv::VectorConv;
use crate::influence::Kernel;

/// Creepages of the wheel relative to the rail.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Creepage {
    /// Longitudinal creepage ξ, -.
    pub xi: f64,
    /// Lateral creepage η, -.
    pub eta: f64,
    /// Spin creepage φ, 1/m.
    pub phi: f64,
}

/// State of an element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementState {
    Exterior,
    Adhesion,
    Slip,
}

impl ElementState {
    /// The state as sent in `Distribution::state`: 0 exterior, 1 adhesion, 2 slip.
    pub fn code(self) -> u8 {
        match self {
            ElementState::Exterior => 0,
            ElementState::Adhesion => 1,
            ElementState::Slip => 2,
        }
    }

    /// Inverse of [`ElementState::code`]; unknown codes read as exterior.
    pub fn from_code(code: u8) -> Self {
        match code {
            1 => ElementState::Adhesion,
            2 => ElementState::Slip,
            _ => ElementState::Exterior,
        }
    }
}

/// Steady-rolling tangential solution.
#[derive(Debug, Clone, PartialEq)]
pub struct TangentialSolution {
    /// Traction on the wheel, Pa.
    pub tx: Vec<f64>,
    pub ty: Vec<f64>,
    pub state: Vec<ElementState>,
    /// Slip velocity of the wheel relative to the rail, m/s (0 in adhesion).
    pub sx: Vec<f64>,
    pub sy: Vec<f64>,
    /// Frictional power density |τ| |s|, W/m².
    pub power_density: Vec<f64>,
    /// Creep forces on the wheel, N, and spin moment about the normal through the patch origin, N·m.
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    /// Total frictional power, W.
    pub power: f64,
    pub iterations: usize,
    pub residual: f64,
}

/// Friction and rolling data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rolling<'a> {
    pub creep: Creepage,
    /// Rolling speed V, m/s (> 0, travel along +x).
    pub speed: f64,
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Per element (grid order), added to the plane's rigid slip: the actual surfaces' rigid
    /// slip minus the plane's (`rigid_slip = "surface"`); None: the plane's alone.
    pub slip_offset: Option<&'a [[f64; 2]]>,
}

pub(crate) fn validate(r: &Rolling<'_>) -> Result<(), ContactError> {
    if !(r.mu >= 0.0 && r.mu.is_finite()) {
        return Err(ContactError::BadInput(format!(
            "friction coefficient must be >= 0, got {}",
            r.mu
        )));
    }
    if !(r.speed > 0.0 && r.speed.is_finite()) {
        return Err(ContactError::BadInput(format!(
            "rolling speed must be positive, got {} m/s",
            r.speed
        )));
    }
    let c = r.creep;
    if !(c.xi.is_finite() && c.eta.is_finite() && c.phi.is_finite()) {
        return Err(ContactError::BadInput("creepages must be finite".into()));
    }
    Ok(())
}

/// Exact element-wise friction law: given the slip s0 without the element's own traction and
/// the self coefficients c (s = s0 + c τ), the traction bound g = μ p.
#[inline]
pub fn local_solve(s0: [f64; 2], c: [f64; 2], g: f64) -> ([f64; 2], ElementState) {
    if g <= 0.0 {
        return ([0.0, 0.0], ElementState::Exterior);
    }
    let ta = [-s0[0] / c[0], -s0[1] / c[1]];
    if ta[0] * ta[0] + ta[1] * ta[1] <= g * g {
        return (ta, ElementState::Adhesion);
    }
    (slip_solve(s0, c, g), ElementState::Slip)
}

/// The slip branch of [`local_solve`]: τ = −g s/|s| with s = s0 + c τ, c ≥ 0.
#[inline]
pub fn slip_solve(s0: [f64; 2], c: [f64; 2], g: f64) -> [f64; 2] {
    if g <= 0.0 || s0[0] == 0.0 && s0[1] == 0.0 {
        return [0.0, 0.0];
    }
    // With τ = −g e, s = s0 − g c e ∥ e, i.e. e_k = s0_k/(σ + g c_k), σ = |s|, the root of
    // S(σ) = Σ s0_k²/(σ + g c_k)² = 1. Newton runs on ψ(σ) = S^(−1/2) − 1 instead of S − 1:
    // S^(−1/2) = |s0|⁻¹ (Σ w_k (σ + g c_k)⁻²)^(−1/2), w_k = s0_k²/|s0|², is a power mean
    // (exponent −2) of the affine σ + g c_k, hence concave increasing in σ, and exactly linear
    // when c_x = c_y. So Newton converges monotonically from any start with ψ ≤ 0, e.g.
    // σ0 = max(0, |s0| − g max c) (there σ0 + g c_k ≤ |s0|), in one step when c_x = c_y and
    // in a few otherwise (on S − 1, convex, it took many more from the same start).
    let mut sig = (s0[0].hypot(s0[1]) - g * c[0].max(c[1])).max(0.0);
    for _ in 0..50 {
        let d0 = sig + g * c[0];
        let d1 = sig + g * c[1];
        let (q0, q1) = (s0[0] * s0[0] / (d0 * d0), s0[1] * s0[1] / (d1 * d1));
        let sum = q0 + q1;
        let ds = -2.0 * (q0 / d0 + q1 / d1);
        // ψ / ψ' with ψ' = −S^(−3/2) S'/2.
        let r = sum.sqrt();
        let step = -2.0 * sum * (1.0 - r) / ds;
        if !step.is_finite() {
            break;
        }
        sig -= step;
        if step.abs() <= 1e-14 * (sig.abs() + g * c[0].max(c[1])) {
            break;
        }
    }
    let e = [s0[0] / (sig + g * c[0]), s0[1] / (sig + g * c[1])];
    let ne = (e[0] * e[0] + e[1] * e[1]).sqrt();
    [-g * e[0] / ne, -g * e[1] / ne]
}

/// Steady-rolling kernels B(o) = A(o) − A(o + e_x), per unit da (1/Pa).
struct RollKernel {
    nx: usize,
    ny: usize,
    w: usize,
    mx: isize,
    my: isize,
    bxx: Vec<f64>,
    bxy: Vec<f64>,
    byy: Vec<f64>,
}

impl RollKernel {
    fn new(k: &Kernel) -> Self {
        let (nx, ny) = (k.grid.nx, k.grid.ny);
        let mx = nx as isize - 1;
        let my = ny as isize - 1;
        let w = (2 * mx + 1) as usize;
        let n = w * (2 * my + 1) as usize;
        let (mut bxx, mut bxy, mut byy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let inv = 1.0 / k.grid.dx;
        for oy in -my..=my {
            for ox in -mx..=mx {
                let a = k.at(ox, oy);
                let b = k.at(ox + 1, oy);
                let q = ((oy + my) as usize) * w + (ox + mx) as usize;
                bxx[q] = (k.xx[a] - k.xx[b]) * inv;
                bxy[q] = (k.xy[a] - k.xy[b]) * inv;
                byy[q] = (k.yy[a] - k.yy[b]) * inv;
            }
        }
        RollKernel {
            nx,
            ny,
            w,
            mx,
            my,
            bxx,
            bxy,
            byy,
        }
    }
    #[inline]
    fn at(&self, ox: isize, oy: isize) -> usize {
        ((oy + self.my) as usize) * self.w + (ox + self.mx) as usize
    }
}

/// Rigid slip w = (ξ − φ y, η + φ x̄) of every element, evaluated at the midpoint
/// x̄ = x + dx/2 between the element centre and its previous particle (module docs, eq. R1).
fn rigid_slip(k: &Kernel, roll: &Rolling<'_>) -> (Vec<f64>, Vec<f64>) {
    let creep = roll.creep;
    let g = k.grid;
    let mut wx = vec![0.0; g.len()];
    let mut wy = vec![0.0; g.len()];
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let (x, y) = g.centre(ix, iy);
            let i = g.index(ix, iy);
            wx[i] = creep.xi - creep.phi * y;
            wy[i] = creep.eta + creep.phi * (x + 0.5 * g.dx);
            if let Some(o) = roll.slip_offset.and_then(|o| o.get(i)) {
                wx[i] += o[0];
                wy[i] += o[1];
            }
        }
    }
    (wx, wy)
}

/// Forces, slip velocities and power from the traction and the exact midpoint slip s (module
/// docs, eq. S1) on the whole grid; the slip velocity of a slip element is that of the element
/// centre, V s̄.
fn finish(
    k: &Kernel,
    roll: &Rolling,
    tx: Vec<f64>,
    ty: Vec<f64>,
    state: Vec<ElementState>,
    rx: &[f64],
    ry: &[f64],
    iterations: usize,
    residual: f64,
) -> TangentialSolution {
    let g = k.grid;
    let da = g.element_area();
    let n = g.len();
    let (mut sx, mut sy, mut pd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut fx, mut fy, mut mz, mut pw) = (0.0, 0.0, 0.0, 0.0);
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let i = g.index(ix, iy);
            let (x, y) = g.centre(ix, iy);
            fx += tx[i] * da;
            fy += ty[i] * da;
            mz += (x * ty[i] - y * tx[i]) * da;
            if state[i] == ElementState::Slip {
                let (cx, cy) = if ix > 0 {
                    (0.5 * (rx[i] + rx[i - 1]), 0.5 * (ry[i] + ry[i - 1]))
                } else {
                    (rx[i], ry[i])
                };
                sx[i] = roll.speed * cx;
                sy[i] = roll.speed * cy;
                pd[i] = tx[i].hypot(ty[i]) * sx[i].hypot(sy[i]);
                pw += pd[i] * da;
            }
        }
    }
    TangentialSolution {
        tx,
        ty,
        state,
        sx,
        sy,
        power_density: pd,
        fx,
        fy,
        mz,
        power: pw,
        iterations,
        residual,
    }
}

/// Under-relaxation of the element updates. Unrelaxed, the trailing-edge slip elements and
/// their upstream neighbours exchange a period-2 oscillation (an eigenvalue near −1 of the
/// sweep); ω = 0.5 removes it (measured: 26 sweeps for ξ = 1e-4 on a 17 × 17 grid, against no
/// convergence for ω >= 0.7).
pub const RELAX: f64 = 0.5;

/// Relaxation with a stall guard: when the residual has not halved over a window of 60
/// sweeps (a limit cycle of the slip elements), ω is reduced by 0.7 (down to 0.1).
struct Relax {
    omega: f64,
    count: usize,
    window_start: f64,
}

impl Relax {
    fn new() -> Self {
        Relax {
            omega: RELAX,
            count: 0,
            window_start: f64::INFINITY,
        }
    }
    fn observe(&mut self, residual: f64) {
        self.count += 1;
        if self.count == 1 {
            self.window_start = residual;
        } else if self.count >= 60 {
            if residual > 0.5 * self.window_start {
                self.omega = (self.omega * 0.7).max(0.1);
            }
            self.count = 0;
        }
    }
}

/// Contact runs and per-element coefficients of the discrete equations on one pressure field,
/// shared by the solvers.
struct Sweep {
    /// Contact elements in sweep order (leading edge first).
    order: Vec<usize>,
    /// Trailing end (column) of the contiguous contact run downstream of each element.
    tail: Vec<usize>,
    /// Response c_i (x, y) of the element's own slip s_i to a change of its increment (its
    /// traction and that of its run downstream shifting alike), including the leading-edge
    /// term, 1/Pa.
    c: Vec<[f64; 2]>,
    /// Response of the upstream neighbour's slip s_{i+1} to the same change, 1/Pa (for the
    /// slip at the element centre, [`element_law`]).
    cup: Vec<[f64; 2]>,
    /// Leading-edge term κ (xx, xy, yy) of each element per unit dx, 1/Pa: s_i gains κ τ_i
    /// (eq. L3); zero except for the leading element of each run.
    lead: Vec<[f64; 3]>,
}

impl Sweep {
    /// The leading-edge term κ τ_i of element i.
    #[inline]
    fn lead_term(&self, i: usize, tx: f64, ty: f64) -> [f64; 2] {
        let l = self.lead[i];
        [l[0] * tx + l[1] * ty, l[1] * tx + l[2] * ty]
    }
}

/// Distance e = x_e − x_L from the centre of a run's leading element L (column `end`) to the
/// leading edge x_e, from the pressure: near an edge p ∝ √(x_e − x), so p² is linear and
/// is extrapolated to zero from the last two elements; e ∈ [0.02 dx, dx] (L is in contact,
/// L + 1 is not). A run of one element, or a pressure not falling towards the edge: the
/// element boundary, e = dx/2.
fn lead_edge_distance(pressure: &[f64], row: usize, start: usize, end: usize, dx: f64) -> f64 {
    if end == start {
        return 0.5 * dx;
    }
    let (q0, q1) = (pressure[row + end].powi(2), pressure[row + end - 1].powi(2));
    if q1 > q0 {
        (dx * q0 / (q1 - q0)).clamp(0.02 * dx, dx)
    } else {
        0.5 * dx
    }
}

fn sweep_setup(k: &Kernel, pressure: &[f64]) -> Sweep {
    let (nx, ny) = (k.grid.nx, k.grid.ny);
    let (dx, dy) = (k.grid.dx, k.grid.dy);
    let n = nx * ny;
    let mut tail = vec![0usize; n];
    let mut c = vec![[0.0; 2]; n];
    let mut cup = vec![[0.0; 2]; n];
    let mut lead = vec![[0.0; 3]; n];
    let inv = 1.0 / dx;
    let at = |ox: usize| k.at(ox as isize, 0);
    // Contact runs of every row: (start, end, x_e).
    let mut runs: Vec<Vec<(usize, usize, f64)>> = vec![Vec::new(); ny];
    for iy in 0..ny {
        let mut start = 0usize;
        for ix in 0..nx {
            let i = iy * nx + ix;
            if pressure[i] > 0.0 {
                if ix == 0 || pressure[i - 1] <= 0.0 {
                    start = ix;
                }
                tail[i] = start;
                // Increment of i: τ_tail..τ_i shift by δ. s_i changes by
                // Σ_j (A(i − j) − A(i + 1 − j)) δ / dx = (A(0) − A(i − tail + 1)) δ / dx, and
                // the upstream neighbour's s_{i+1} by (A(1) − A(i − tail + 2)) δ / dx.
                let (o0, o1, oe, oe2) = (at(0), at(1), at(ix - start + 1), at(ix - start + 2));
                c[i] = [(k.xx[o0] - k.xx[oe]) * inv, (k.yy[o0] - k.yy[oe]) * inv];
                cup[i] = [(k.xx[o1] - k.xx[oe2]) * inv, (k.yy[o1] - k.yy[oe2]) * inv];
                if ix + 1 == nx || pressure[i + 1] <= 0.0 {
                    let e = lead_edge_distance(pressure, iy * nx, start, ix, dx);
                    runs[iy].push((start, ix, k.grid.centre(ix, iy).0 + e));
                }
            }
        }
    }
    // Leading-edge term (module docs, eqs. L1–L3): the edge normal from the slope dx_e/dy of
    // the edge between neighbouring rows (the run of the neighbouring row overlapping this
    // one), K = k_n n nᵀ + k_t t tᵀ with k_n = 2(1 − ν)/(π G), k_t = 2/(π G).
    let kn = 2.0 * (1.0 - k.poisson) / (std::f64::consts::PI * k.shear_modulus);
    let kt = 2.0 / (std::f64::consts::PI * k.shear_modulus);
    let neighbour = |iy: isize, start: usize, end: usize| -> Option<f64> {
        if iy < 0 || iy >= ny as isize {
            return None;
        }
        runs[iy as usize]
            .iter()
            .find(|&&(s0, e0, _)| s0 <= end && e0 >= start)
            .map(|&(_, _, xe)| xe)
    };
    for iy in 0..ny {
        for &(start, end, xe) in &runs[iy] {
            let up = neighbour(iy as isize + 1, start, end);
            let down = neighbour(iy as isize - 1, start, end);
            let slope = match (up, down) {
                (Some(a), Some(b)) => (a - b) / (2.0 * dy),
                (Some(a), None) => (a - xe) / dy,
                (None, Some(b)) => (xe - b) / dy,
                (None, None) => 0.0,
            };
            let norm = (1.0 + slope * slope).sqrt();
            let (nxc, nyc) = (1.0 / norm, -slope / norm);
            let e = (xe - k.grid.centre(end, iy).0).clamp(0.02 * dx, dx);
            let d = dx - e;
            let f = 2.0 / 3.0 * std::f64::consts::PI * nxc * d.powf(1.5) / e.sqrt() * inv;
            let i = iy * nx + end;
            lead[i] = [
                f * (kn * nxc * nxc + kt * nyc * nyc),
                f * (kn - kt) * nxc * nyc,
                f * (kn * nyc * nyc + kt * nxc * nxc),
            ];
            c[i][0] += lead[i][0];
            c[i][1] += lead[i][2];
        }
    }
    let mut order = Vec::new();
    for ix in (0..nx).rev() {
        for iy in 0..ny {
            let i = iy * nx + ix;
            if pressure[i] > 0.0 {
                order.push(i);
            }
        }
    }
    Sweep {
        order,
        tail,
        c,
        cup,
        lead,
    }
}

/// The element friction law of the discrete problem (module docs, eqs. F1–F2): adhesion
/// s_i = 0 (the slip at the midpoint x_i + dx/2); in slip, τ_i = −μ p_i s̄_i/|s̄_i| with the
/// slip at the element centre extrapolated from the element and its upstream neighbour,
/// s̄_i = (3 s_i − s_{i+1})/2.
///
/// `si` is s_i with the current traction `t` of the element and `c` its response to a change
/// of `t`; `up` gives the upstream neighbour's slip and response, evaluated in slip only
/// (None at a leading element: then
/// s̄_i = s_i); `g` = μ p.
#[inline]
fn element_law(
    si: [f64; 2],
    up: impl FnOnce() -> Option<([f64; 2], [f64; 2])>,
    t: [f64; 2],
    c: [f64; 2],
    g: f64,
) -> ([f64; 2], ElementState) {
    let s0 = [si[0] - c[0] * t[0], si[1] - c[1] * t[1]];
    let (ta, st) = local_solve(s0, c, g);
    if st != ElementState::Slip {
        return (ta, st);
    }
    match (st, up()) {
        (ElementState::Slip, Some((sn, cn))) => {
            let cb = [1.5 * c[0] - 0.5 * cn[0], 1.5 * c[1] - 0.5 * cn[1]];
            let sb0 = [
                1.5 * si[0] - 0.5 * sn[0] - cb[0] * t[0],
                1.5 * si[1] - 0.5 * sn[1] - cb[1] * t[1],
            ];
            // The slip branch needs |s̄| > 0 at the bound, i.e. the traction of s̄ = 0 outside
            // it; otherwise (rare, near the slip boundary) the direction of s_i is kept.
            let inside = (sb0[0] / cb[0]).powi(2) + (sb0[1] / cb[1]).powi(2) <= g * g;
            if cb[0] > 0.0 && cb[1] > 0.0 && !inside {
                (slip_solve(sb0, cb, g), ElementState::Slip)
            } else {
                (ta, st)
            }
        }
        _ => (ta, st),
    }
}

fn start_traction(n: usize, pressure: &[f64], warm: Option<(&[f64], &[f64])>) -> (Vec<f64>, Vec<f64>) {
    let (mut tx, mut ty) = match warm {
        Some((a, b)) if a.len() == n && b.len() == n => (a.to_vec(), b.to_vec()),
        _ => (vec![0.0; n], vec![0.0; n]),
    };
    for i in 0..n {
        if pressure[i] <= 0.0 {
            tx[i] = 0.0;
            ty[i] = 0.0;
        }
    }
    (tx, ty)
}

/// Gauss–Seidel baseline with direct sums.
pub struct TangGs {
    rk: RollKernel,
}

impl TangGs {
    pub fn new(k: &Kernel) -> Self {
        TangGs { rk: RollKernel::new(k) }
    }

    fn slip_at(&self, i: usize, contact: &[usize], tx: &[f64], ty: &[f64]) -> [f64; 2] {
        let rk = &self.rk;
        let (ix, iy) = ((i % rk.nx) as isize, (i / rk.nx) as isize);
        let (mut sx, mut sy) = (0.0, 0.0);
        for &j in contact {
            let (jx, jy) = ((j % rk.nx) as isize, (j / rk.nx) as isize);
            let q = rk.at(ix - jx, iy - jy);
            sx += rk.bxx[q] * tx[j] + rk.bxy[q] * ty[j];
            sy += rk.bxy[q] * tx[j] + rk.byy[q] * ty[j];
        }
        [sx, sy]
    }

    /// Solve; `warm` (tx, ty) of the grid's length is used as the start.
    pub fn solve(
        &self,
        k: &Kernel,
        pressure: &[f64],
        roll: &Rolling,
        ctl: crate::normal::SolverControl,
        warm: Option<(&[f64], &[f64])>,
    ) -> Result<TangentialSolution, ContactError> {
        validate(roll)?;
        let nx = self.rk.nx;
        let n = nx * self.rk.ny;
        let (wx, wy) = rigid_slip(k, roll);
        let (mut tx, mut ty) = start_traction(n, pressure, warm);
        let sw = sweep_setup(k, pressure);
        let mut state = vec![ElementState::Exterior; n];
        let pmax = pressure.iter().cloned().fold(0.0, f64::max);
        let scale = (roll.mu * pmax).max(1e-300);
        let mut residual = f64::INFINITY;
        let mut iters = 0;
        let mut relax = Relax::new();
        for it in 1..=ctl.max_iter {
            iters = it;
            let mut dmax = 0.0f64;
            for &i in &sw.order {
                let si = self.slip_at(i, &sw.order, &tx, &ty);
                let l = sw.lead_term(i, tx[i], ty[i]);
                let si = [wx[i] + si[0] + l[0], wy[i] + si[1] + l[1]];
                let nb = || {
                    (i % nx + 1 < nx && pressure[i + 1] > 0.0).then(|| {
                        let s = self.slip_at(i + 1, &sw.order, &tx, &ty);
                        let l = sw.lead_term(i + 1, tx[i + 1], ty[i + 1]);
                        ([wx[i + 1] + s[0] + l[0], wy[i + 1] + s[1] + l[1]], sw.cup[i])
                    })
                };
                let g = roll.mu * pressure[i];
                let (t, st) = element_law(si, nb, [tx[i], ty[i]], sw.c[i], g);
                let d = [relax.omega * (t[0] - tx[i]), relax.omega * (t[1] - ty[i])];
                dmax = dmax.max(d[0].abs()).max(d[1].abs());
                let row = i - i % nx;
                for kx in sw.tail[i]..=(i % nx) {
                    tx[row + kx] += d[0];
                    ty[row + kx] += d[1];
                }
                state[i] = st;
            }
            residual = dmax / scale;
            relax.observe(residual);
            if residual < ctl.tol {
                break;
            }
        }
        if residual >= ctl.tol {
            return Err(ContactError::NotConverged {
                solver: "tangential Gauss–Seidel",
                iterations: iters,
                residual,
            });
        }
        let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let contact = pressure[i] > 0.0;
            if contact || (i % nx + 1 < nx && pressure[i + 1] > 0.0) {
                let s = self.slip_at(i, &sw.order, &tx, &ty);
                let l = if contact {
                    sw.lead_term(i, tx[i], ty[i])
                } else {
                    [0.0; 2]
                };
                rx[i] = wx[i] + s[0] + l[0];
                ry[i] = wy[i] + s[1] + l[1];
            }
        }
        Ok(finish(k, roll, tx, ty, state, &rx, &ry, iters, residual))
    }
}

/// Fast solver: FFT slip + near-field SteadyGS defect correction, with warm start.
pub struct TangFft {
    rk: RollKernel,
    conv: VectorConv,
    /// Near-field stencil of A/da: offsets (i − m) and the coefficients xx, xy, yy.
    near: Vec<(isize, isize, f64, f64, f64)>,
    rx: Vec<f64>,
    ry: Vec<f64>,
}

/// Half width R of the near-field stencil of [`TangFft`].
pub const NEAR: isize = 2;

impl TangFft {
    pub fn new(k: &Kernel) -> Self {
        let rk = RollKernel::new(k);
        let conv = {
            let r = &rk;
            VectorConv::new(
                rk.nx,
                rk.ny,
                &|ox, oy| r.bxx[r.at(ox, oy)],
                &|ox, oy| r.bxy[r.at(ox, oy)],
                &|ox, oy| r.byy[r.at(ox, oy)],
            )
        };
        let inv = 1.0 / k.grid.dx;
        let mut near = Vec::new();
        for oy in -NEAR..=NEAR {
            for ox in -NEAR..=NEAR {
                if ox.abs() > k.mx as isize || oy.abs() > k.my as isize {
                    continue;
                }
                let q = k.at(ox, oy);
                near.push((ox, oy, k.xx[q] * inv, k.xy[q] * inv, k.yy[q] * inv));
            }
        }
        let n = rk.nx * rk.ny;
        TangFft {
            rk,
            conv,
            near,
            rx: vec![0.0; n],
            ry: vec![0.0; n],
        }
    }

    /// Solve; `warm` (tx, ty) of the grid's length is used as the start.
    ///
    /// Each iteration: the exact slip of the current traction by one FFT product; the
    /// residual, max over the elements of |τ_law − τ| / (μ pmax), τ_law the element's exact
    /// friction law given that slip (zero exactly at the solution; the convergence test);
    /// one relaxed near-field sweep; and Anderson mixing ([`ANDERSON_DEPTH`]) of the sweeps'
    /// results, projected on the traction bound.
    pub fn solve(
        &mut self,
        k: &Kernel,
        pressure: &[f64],
        roll: &Rolling,
        ctl: crate::normal::SolverControl,
        warm: Option<(&[f64], &[f64])>,
    ) -> Result<TangentialSolution, ContactError> {
        validate(roll)?;
        let (nx, ny) = (self.rk.nx, self.rk.ny);
        let n = nx * ny;
        let (wx, wy) = rigid_slip(k, roll);
        let (mut tx, mut ty) = start_traction(n, pressure, warm);
        let sw = sweep_setup(k, pressure);
        let nc = sw.order.len();
        let mut state = vec![ElementState::Exterior; n];
        let pmax = pressure.iter().cloned().fold(0.0, f64::max);
        let scale = (roll.mu * pmax).max(1e-300);
        // Increment changes on a grid with one extra column at ix = −1 (stored at column 0).
        let w = nx + 1;
        let (mut qx, mut qy) = (vec![0.0; w * ny], vec![0.0; w * ny]);
        let mut touched: Vec<usize> = Vec::new();
        let mut residual = f64::INFINITY;
        let mut iters = 0;
        let mut relax = Relax::new();
        let mut aa = Anderson::new(2 * nc, ANDERSON_DEPTH);
        let (mut xv, mut gv, mut mixed) = (vec![0.0; 2 * nc], vec![0.0; 2 * nc], vec![0.0; 2 * nc]);
        let mut converged = false;
        let (mut t0x, mut t0y) = (vec![0.0; n], vec![0.0; n]);
        for it in 1..=ctl.max_iter {
            iters = it;
            self.conv.apply(&tx, &ty, &mut self.rx, &mut self.ry);
            for &i in &sw.order {
                let l = sw.lead_term(i, tx[i], ty[i]);
                self.rx[i] += l[0];
                self.ry[i] += l[1];
            }
            // Residual of the friction law with the exact slip.
            let mut rmax = 0.0f64;
            for &i in &sw.order {
                let si = [wx[i] + self.rx[i], wy[i] + self.ry[i]];
                let nb = || {
                    (i % nx + 1 < nx && pressure[i + 1] > 0.0)
                        .then(|| ([wx[i + 1] + self.rx[i + 1], wy[i + 1] + self.ry[i + 1]], sw.cup[i]))
                };
                let g = roll.mu * pressure[i];
                let (t, st) = element_law(si, nb, [tx[i], ty[i]], sw.c[i], g);
                let r = (t[0] - tx[i]).abs().max((t[1] - ty[i]).abs());
                // NaN-propagating maximum: a non-finite traction must not pass as converged.
                rmax = if r > rmax || r.is_nan() { r } else { rmax };
                state[i] = st;
            }
            residual = rmax / scale;
            if residual < ctl.tol {
                converged = true;
                break;
            }
            let omega = relax.omega;
            relax.observe(residual);
            if relax.omega != omega {
                aa.reset();
            }
            for (m, &i) in sw.order.iter().enumerate() {
                xv[2 * m] = tx[i];
                xv[2 * m + 1] = ty[i];
            }
            for &m in &touched {
                qx[m] = 0.0;
                qy[m] = 0.0;
            }
            touched.clear();
            t0x.copy_from_slice(&tx);
            t0y.copy_from_slice(&ty);
            for &i in &sw.order {
                let (ix, iy) = ((i % nx) as isize, (i / nx) as isize);
                let dn = near_slip(&self.near, &qx, &qy, nx, ny, ix, iy);
                let si = [wx[i] + self.rx[i] + dn[0], wy[i] + self.ry[i] + dn[1]];
                let nb = || {
                    (i % nx + 1 < nx && pressure[i + 1] > 0.0).then(|| {
                        let j = i + 1;
                        let dd = near_slip(&self.near, &qx, &qy, nx, ny, ix + 1, iy);
                        let l = sw.lead_term(j, tx[j] - t0x[j], ty[j] - t0y[j]);
                        (
                            [wx[j] + self.rx[j] + dd[0] + l[0], wy[j] + self.ry[j] + dd[1] + l[1]],
                            sw.cup[i],
                        )
                    })
                };
                let g = roll.mu * pressure[i];
                let (t, _) = element_law(si, nb, [tx[i], ty[i]], sw.c[i], g);
                let d = [relax.omega * (t[0] - tx[i]), relax.omega * (t[1] - ty[i])];
                let row = i - i % nx;
                let tail = sw.tail[i];
                for kx in tail..=(i % nx) {
                    tx[row + kx] += d[0];
                    ty[row + kx] += d[1];
                }
                let m1 = iy as usize * w + (ix + 1) as usize;
                let m2 = iy as usize * w + tail;
                qx[m1] += d[0];
                qy[m1] += d[1];
                qx[m2] -= d[0];
                qy[m2] -= d[1];
                touched.push(m1);
                touched.push(m2);
            }
            for (m, &i) in sw.order.iter().enumerate() {
                gv[2 * m] = tx[i];
                gv[2 * m + 1] = ty[i];
            }
            if aa.step(&xv, &gv, &mut mixed) {
                for (m, &i) in sw.order.iter().enumerate() {
                    let (a, b) = (mixed[2 * m], mixed[2 * m + 1]);
                    let g = roll.mu * pressure[i];
                    let r = a.hypot(b);
                    let f = if r > g && r > 0.0 { g / r } else { 1.0 };
                    tx[i] = a * f;
                    ty[i] = b * f;
                }
            }
        }
        if !converged {
            return Err(ContactError::NotConverged {
                solver: "tangential FFT/GS",
                iterations: iters,
                residual,
            });
        }
        let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            rx[i] = wx[i] + self.rx[i];
            ry[i] = wy[i] + self.ry[i];
        }
        Ok(finish(k, roll, tx, ty, state, &rx, &ry, iters, residual))
    }
}

/// Slip change at element (ix, iy) from the increment changes (qx, qy) of the current sweep,
/// through the near-field stencil of A/dx (the increment grid has one extra column, ix = −1,
/// stored at column 0).
#[inline]
fn near_slip(
    near: &[(isize, isize, f64, f64, f64)],
    qx: &[f64],
    qy: &[f64],
    nx: usize,
    ny: usize,
    ix: isize,
    iy: isize,
) -> [f64; 2] {
    let w = nx + 1;
    let mut s = [0.0; 2];
    for &(ox, oy, axx, axy, ayy) in near {
        let (mx, my) = (ix - ox, iy - oy);
        if mx < -1 || my < 0 || mx >= nx as isize || my >= ny as isize {
            continue;
        }
        let m = my as usize * w + (mx + 1) as usize;
        let (ax, ay) = (qx[m], qy[m]);
        if ax != 0.0 || ay != 0.0 {
            s[0] += axx * ax + axy * ay;
            s[1] += axy * ax + ayy * ay;
        }
    }
    s
}

/// History depth of the Anderson mixing of [`TangFft`].
pub const ANDERSON_DEPTH: usize = 6;

/// Anderson mixing (type II) of a fixed-point map x → G(x): from the last m differences of
/// iterates ΔX and residuals ΔF (f = G(x) − x), x⁺ = G(x) − (ΔX + ΔF) γ with γ the least
/// squares solution of ΔF γ ≈ f.
struct Anderson {
    m: usize,
    dx: std::collections::VecDeque<Vec<f64>>,
    df: std::collections::VecDeque<Vec<f64>>,
    x_prev: Vec<f64>,
    f_prev: Vec<f64>,
    f: Vec<f64>,
    has_prev: bool,
}

impl Anderson {
    fn new(len: usize, m: usize) -> Self {
        Anderson {
            m,
            dx: Default::default(),
            df: Default::default(),
            x_prev: vec![0.0; len],
            f_prev: vec![0.0; len],
            f: vec![0.0; len],
            has_prev: false,
        }
    }

    fn reset(&mut self) {
        self.dx.clear();
        self.df.clear();
        self.has_prev = false;
    }

    /// One step from x and G(x); writes x⁺ to `out` and returns true, or false when there is
    /// no history yet (x⁺ = G(x)) or the least-squares problem is singular.
    fn step(&mut self, x: &[f64], g: &[f64], out: &mut [f64]) -> bool {
        for ((f, a), b) in self.f.iter_mut().zip(x).zip(g) {
            *f = b - a;
        }
        if self.has_prev {
            let (mut ddx, mut ddf) = if self.dx.len() >= self.m {
                (
                    self.dx.pop_front().unwrap_or_default(),
                    self.df.pop_front().unwrap_or_default(),
                )
            } else {
                (vec![0.0; x.len()], vec![0.0; x.len()])
            };
            ddx.resize(x.len(), 0.0);
            ddf.resize(x.len(), 0.0);
            for j in 0..x.len() {
                ddx[j] = x[j] - self.x_prev[j];
                ddf[j] = self.f[j] - self.f_prev[j];
            }
            self.dx.push_back(ddx);
            self.df.push_back(ddf);
        }
        self.x_prev.copy_from_slice(x);
        self.f_prev.copy_from_slice(&self.f);
        self.has_prev = true;
        let k = self.df.len();
        if k == 0 {
            return false;
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(u, v)| u * v).sum::<f64>();
        let mut m = nalgebra::DMatrix::<f64>::zeros(k, k);
        let mut r = nalgebra::DVector::<f64>::zeros(k);
        for a in 0..k {
            for b in a..k {
                let v = dot(&self.df[a], &self.df[b]);
                m[(a, b)] = v;
                m[(b, a)] = v;
            }
            r[a] = dot(&self.df[a], &self.f);
        }
        let tr = (0..k).map(|a| m[(a, a)]).sum::<f64>();
        if !(tr > 0.0 && tr.is_finite()) {
            self.reset();
            return false;
        }
        for a in 0..k {
            m[(a, a)] += 1e-12 * tr;
        }
        let Some(gamma) = m.cholesky().map(|c| c.solve(&r)) else {
            self.reset();
            return false;
        };
        out.copy_from_slice(g);
        for a in 0..k {
            let ga = gamma[a];
            for ((o, u), v) in out.iter_mut().zip(&self.dx[a]).zip(&self.df[a]) {
                *o -= ga * (u + v);
            }
        }
        true
    }
}

/// Inner sweeps per pseudo-time step at most, and the inner tolerance relative to the outer.
const INNER_MAX: usize = 400;
const INNER_FACTOR: f64 = 0.2;

/// Displacement difference u = A τ at element (ix, iy) by direct summation over `contact`.
fn direct_u(k: &Kernel, ix: isize, iy: isize, contact: &[usize], tx: &[f64], ty: &[f64]) -> [f64; 2] {
    let nx = k.grid.nx;
    let (mut ux, mut uy) = (0.0, 0.0);
    for &j in contact {
        let (jx, jy) = ((j % nx) as isize, (j / nx) as isize);
        let q = k.at(ix - jx, iy - jy);
        ux += k.xx[q] * tx[j] + k.xy[q] * ty[j];
        uy += k.xy[q] * tx[j] + k.yy[q] * ty[j];
    }
    [ux, uy]
}

/// Robust fallback: pseudo-time marching of the instationary problem (Δt = da/V) with direct
/// sums; each step's problem has the SPD operator A/da and is solved by Gauss–Seidel.
pub struct TangMarch;

impl TangMarch {
    /// Solve; `warm` (tx, ty) of the grid's length is used as the start.
    pub fn solve(
        &self,
        k: &Kernel,
        pressure: &[f64],
        roll: &Rolling,
        ctl: crate::normal::SolverControl,
        warm: Option<(&[f64], &[f64])>,
    ) -> Result<TangentialSolution, ContactError> {
        self.solve_accepting(k, pressure, roll, ctl, warm, ctl.tol)
    }

    /// As [`TangMarch::solve`], but when the budget `ctl.max_iter` of sweeps runs out with the
    /// residual (the largest traction change of the last pseudo-time step over μ pmax) still at
    /// or above `ctl.tol`, the march's state is returned if the residual is below `accept`
    /// (its `residual` field tells the caller); `NotConverged` otherwise.
    pub fn solve_accepting(
        &self,
        k: &Kernel,
        pressure: &[f64],
        roll: &Rolling,
        ctl: crate::normal::SolverControl,
        warm: Option<(&[f64], &[f64])>,
        accept: f64,
    ) -> Result<TangentialSolution, ContactError> {
        validate(roll)?;
        let (nx, ny) = (k.grid.nx, k.grid.ny);
        let n = nx * ny;
        let inv = 1.0 / k.grid.dx;
        let (wx, wy) = rigid_slip(k, roll);
        let (mut tx, mut ty) = start_traction(n, pressure, warm);
        let sw = sweep_setup(k, pressure);
        let order = &sw.order;
        let mut state = vec![ElementState::Exterior; n];
        // Each step changes the element's own traction only: s_i responds with A(0)/dx (plus
        // the leading-edge term), s_{i−1} with A(1)/dx.
        let c0 = [k.xx[k.at(0, 0)] * inv, k.yy[k.at(0, 0)] * inv];
        let cd = [k.xx[k.at(1, 0)] * inv, k.yy[k.at(1, 0)] * inv];
        let pmax = pressure.iter().cloned().fold(0.0, f64::max);
        let scale = (roll.mu * pmax).max(1e-300);
        let (mut usx, mut usy) = (vec![0.0; n], vec![0.0; n]);
        let mut residual = f64::INFINITY;
        let mut iters = 0;
        let mut sweeps = 0;
        for it in 1..=ctl.max_iter {
            iters = it;
            // Previous particle's displacement: u^n one element upstream.
            for &i in order {
                let (ix, iy) = ((i % nx) as isize, (i / nx) as isize);
                let u = direct_u(k, ix + 1, iy, order, &tx, &ty);
                usx[i] = u[0];
                usy[i] = u[1];
            }
            let (px, py) = (tx.clone(), ty.clone());
            for _ in 0..INNER_MAX {
                let mut dmax = 0.0f64;
                for &i in order {
                    let (ix, iy) = ((i % nx) as isize, (i / nx) as isize);
                    let u = direct_u(k, ix, iy, order, &tx, &ty);
                    let l = sw.lead_term(i, tx[i], ty[i]);
                    let si = [
                        wx[i] + (u[0] - usx[i]) * inv + l[0],
                        wy[i] + (u[1] - usy[i]) * inv + l[1],
                    ];
                    let nb = || {
                        (i % nx + 1 < nx && pressure[i + 1] > 0.0).then(|| {
                            let j = i + 1;
                            let u = direct_u(k, ix + 1, iy, order, &tx, &ty);
                            let l = sw.lead_term(j, tx[j], ty[j]);
                            (
                                [
                                    wx[j] + (u[0] - usx[j]) * inv + l[0],
                                    wy[j] + (u[1] - usy[j]) * inv + l[1],
                                ],
                                cd,
                            )
                        })
                    };
                    let c = [c0[0] + sw.lead[i][0], c0[1] + sw.lead[i][2]];
                    let g = roll.mu * pressure[i];
                    let (t, st) = element_law(si, nb, [tx[i], ty[i]], c, g);
                    dmax = dmax.max((t[0] - tx[i]).abs()).max((t[1] - ty[i]).abs());
                    tx[i] = t[0];
                    ty[i] = t[1];
                    state[i] = st;
                }
                sweeps += 1;
                if dmax < INNER_FACTOR * ctl.tol * scale || sweeps >= ctl.max_iter {
                    break;
                }
            }
            let dmax = order
                .iter()
                .map(|&i| (tx[i] - px[i]).abs().max((ty[i] - py[i]).abs()))
                .fold(0.0, f64::max);
            residual = dmax / scale;
            if residual < ctl.tol || sweeps >= ctl.max_iter {
                break;
            }
        }
        if !(residual < ctl.tol.max(accept)) {
            return Err(ContactError::NotConverged {
                solver: "tangential pseudo-time march",
                iterations: sweeps,
                residual,
            });
        }
        let _ = iters;
        let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let contact = pressure[i] > 0.0;
            if contact || (i % nx + 1 < nx && pressure[i + 1] > 0.0) {
                let (ix, iy) = ((i % nx) as isize, (i / nx) as isize);
                let u0 = direct_u(k, ix, iy, order, &tx, &ty);
                let u1 = direct_u(k, ix + 1, iy, order, &tx, &ty);
                let l = if contact {
                    sw.lead_term(i, tx[i], ty[i])
                } else {
                    [0.0; 2]
                };
                rx[i] = wx[i] + (u0[0] - u1[0]) * inv + l[0];
                ry[i] = wy[i] + (u0[1] - u1[1]) * inv + l[1];
            }
        }
        Ok(finish(k, roll, tx, ty, state, &rx, &ry, sweeps, residual))
    }
}
