//! Kalker's FASTSIM (Kalker 1982, VSD 11; Kalker 1990 §3.3) on the Hertz ellipse.
//!
//! Simplified theory: the displacement difference is u = L τ with one flexibility per
//! creepage, chosen so that full adhesion reproduces the linear theory (Kalker's C11, C22, C23
//! of [`crate::hertz`]):
//!
//!   L1 = 8a/(3 C11 G),   L2 = 8a/(3 C22 G),   L3 = π a²/(4 G √(ab) C23).
//!
//! Same frame and signs as [`crate::tangential`]: x along the direction of travel, particles
//! stream from the leading edge x = +a(y) to the trailing edge x = −a(y), a(y) = a √(1 − y²/b²).
//! Along each strip, from the leading edge, the adhesion traction increment over dx is
//! Δτx = −(ξ/L1 − φ y/L3) dx, Δτy = −(η/L2 + φ x/L3) dx; where |τ| exceeds the traction
//! bound μ p with the parabolic pressure p = 2F/(π a b) (1 − x²/a² − y²/b²) of the
//! simplified theory, it is scaled back to the bound (slip). The slip velocity is then
//! V L (τ_adh − τ)/dx, so the power density is |τ| |s|.

use crate::error::ContactError;
use crate::hertz::{Hertz, KalkerCoefficients};
use crate::tangential::{Creepage, ElementState};

/// FASTSIM result on an nx × ny grid of strips over the ellipse.
#[derive(Debug, Clone, PartialEq)]
pub struct FastsimSolution {
    pub nx: usize,
    pub ny: usize,
    /// Cell centres along x (per strip: x_k(y)), stored per cell, m.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Cell area, m².
    pub area: Vec<f64>,
    pub pressure: Vec<f64>,
    pub tx: Vec<f64>,
    pub ty: Vec<f64>,
    pub state: Vec<ElementState>,
    pub power_density: Vec<f64>,
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    pub power: f64,
    pub n_slip: usize,
}

/// The totals of a FASTSIM solution without its cell arrays ([`fastsim_totals`]): what the
/// contact model needs every step; the arrays are built only for a recorded distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastsimTotals {
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    pub power: f64,
    /// Largest power density of a cell, W/m².
    pub max_power_density: f64,
    pub n_slip: usize,
    /// Cells inside the ellipse (all of them: the strips cover it).
    pub n_contact: usize,
}

/// One cell of the march: index, centre, area, pressure, traction, state, power density.
struct Cell {
    i: usize,
    x: f64,
    y: f64,
    area: f64,
    pressure: f64,
    tx: f64,
    ty: f64,
    state: ElementState,
    power_density: f64,
}

/// The FASTSIM march over the strips (module docs), handing every cell to `cell`; the one loop
/// behind [`fastsim`] and [`fastsim_totals`], so both give the same totals to the bit.
#[allow(clippy::too_many_arguments)]
fn march(
    h: &Hertz,
    g: f64,
    nu: f64,
    creep: Creepage,
    speed: f64,
    mu: f64,
    nx: usize,
    ny: usize,
    mut cell: impl FnMut(&Cell),
) -> Result<FastsimTotals, ContactError> {
    crate::hertz::check_material(g, nu)?;
    if !(mu >= 0.0) || !(speed > 0.0) || nx < 2 || ny < 2 {
        return Err(ContactError::BadInput(format!(
            "FASTSIM needs mu >= 0, speed > 0 and >= 2 x 2 cells (mu = {mu}, speed = {speed}, {nx} x {ny})"
        )));
    }
    let (a, b) = (h.a, h.b);
    let c = KalkerCoefficients::new(a, b, nu);
    let l1 = 8.0 * a / (3.0 * c.c11 * g);
    let l2 = 8.0 * a / (3.0 * c.c22 * g);
    let l3 = std::f64::consts::PI * a * a / (4.0 * g * (a * b).sqrt() * c.c23);
    let p0 = 2.0 * h.force / (std::f64::consts::PI * a * b);
    let dy = 2.0 * b / ny as f64;
    let mut t = FastsimTotals {
        fx: 0.0,
        fy: 0.0,
        mz: 0.0,
        power: 0.0,
        max_power_density: 0.0,
        n_slip: 0,
        n_contact: nx * ny,
    };
    let (xi_l1, eta_l2, phi_l3) = (creep.xi / l1, creep.eta / l2, creep.phi / l3);
    let p0_a2 = p0 / (a * a);
    for iy in 0..ny {
        let y = -b + (iy as f64 + 0.5) * dy;
        let ay = a * (1.0 - (y / b).powi(2)).max(0.0).sqrt();
        let dx = 2.0 * ay / nx as f64;
        // Per strip: the x increment of the adhesion traction, the y increment's constant and
        // x-proportional parts, and the pressure p0 (1 − y²/b²) − (p0/a²) x².
        let inc_x = (xi_l1 - phi_l3 * y) * dx;
        let (inc_y0, inc_yx) = (eta_l2 * dx, phi_l3 * dx);
        let p_y = p0 * (1.0 - (y / b).powi(2));
        let rate = speed / dx;
        let (mut px, mut py) = (0.0, 0.0);
        let (mut sum_tx, mut sum_ty, mut sum_xty, mut sum_power) = (0.0, 0.0, 0.0, 0.0);
        // From the leading edge (+a(y)) backwards.
        for k in 0..nx {
            let x = ay - (k as f64 + 0.5) * dx;
            let pr = (p_y - p0_a2 * x * x).max(0.0);
            let ax = px - inc_x;
            let ay_ = py - (inc_y0 + inc_yx * x);
            let bound = mu * pr;
            let mag2 = ax * ax + ay_ * ay_;
            let (tx, ty, st, power_density) = if mag2 > bound * bound {
                // Slip: the traction scaled back to the bound; the slip velocity from the
                // elastic rate, s = V L (τ_adh − τ) / dx per component (L1, L2), so the
                // power density |τ| |s| = bound (1 − f) V/dx |(L1 τx_adh, L2 τy_adh)|.
                let mag = mag2.sqrt();
                let f = bound / mag;
                let (lx, ly) = (l1 * ax, l2 * ay_);
                let pd = bound * (1.0 - f) * rate * (lx * lx + ly * ly).sqrt();
                (ax * f, ay_ * f, ElementState::Slip, pd)
            } else {
                (ax, ay_, ElementState::Adhesion, 0.0)
            };
            sum_tx += tx;
            sum_ty += ty;
            sum_xty += x * ty;
            sum_power += power_density;
            t.max_power_density = t.max_power_density.max(power_density);
            if st == ElementState::Slip {
                t.n_slip += 1;
            }
            cell(&Cell {
                i: iy * nx + (nx - 1 - k),
                x,
                y,
                area: dx * dy,
                pressure: pr,
                tx,
                ty,
                state: st,
                power_density,
            });
            px = tx;
            py = ty;
        }
        let da = dx * dy;
        t.fx += sum_tx * da;
        t.fy += sum_ty * da;
        t.mz += (sum_xty - y * sum_tx) * da;
        t.power += sum_power * da;
    }
    Ok(t)
}

/// The totals of [`fastsim`] without allocating its cell arrays (the same march).
#[allow(clippy::too_many_arguments)]
pub fn fastsim_totals(
    h: &Hertz,
    g: f64,
    nu: f64,
    creep: Creepage,
    speed: f64,
    mu: f64,
    nx: usize,
    ny: usize,
) -> Result<FastsimTotals, ContactError> {
    march(h, g, nu, creep, speed, mu, nx, ny, |_| {})
}

/// FASTSIM with nx cells per strip and ny strips.
#[allow(clippy::too_many_arguments)]
pub fn fastsim(
    h: &Hertz,
    g: f64,
    nu: f64,
    creep: Creepage,
    speed: f64,
    mu: f64,
    nx: usize,
    ny: usize,
) -> Result<FastsimSolution, ContactError> {
    let n = nx * ny;
    let mut s = FastsimSolution {
        nx,
        ny,
        x: vec![0.0; n],
        y: vec![0.0; n],
        area: vec![0.0; n],
        pressure: vec![0.0; n],
        tx: vec![0.0; n],
        ty: vec![0.0; n],
        state: vec![ElementState::Exterior; n],
        power_density: vec![0.0; n],
        fx: 0.0,
        fy: 0.0,
        mz: 0.0,
        power: 0.0,
        n_slip: 0,
    };
    let t = march(h, g, nu, creep, speed, mu, nx, ny, |c| {
        s.x[c.i] = c.x;
        s.y[c.i] = c.y;
        s.area[c.i] = c.area;
        s.pressure[c.i] = c.pressure;
        s.tx[c.i] = c.tx;
        s.ty[c.i] = c.ty;
        s.state[c.i] = c.state;
        s.power_density[c.i] = c.power_density;
    })?;
    s.fx = t.fx;
    s.fy = t.fy;
    s.mz = t.mz;
    s.power = t.power;
    s.n_slip = t.n_slip;
    Ok(s)
}
