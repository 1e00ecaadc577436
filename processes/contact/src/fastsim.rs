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
    // Per strip: its y, half length a(y) and cell length, the x increment of the adhesion
    // traction, the y increment's constant and x-proportional parts, the pressure's
    // p0 (1 − y²/b²) (the pressure is that − (p0/a²) x²) and V/dx.
    let column = || Vec::with_capacity(ny);
    let mut st = Strips {
        y: column(),
        ay: column(),
        dx: column(),
        inc_x: column(),
        inc_y0: column(),
        inc_yx: column(),
        p_y: column(),
        rate: column(),
        px: vec![0.0; ny],
        py: vec![0.0; ny],
        sum_tx: vec![0.0; ny],
        sum_ty: vec![0.0; ny],
        sum_xty: vec![0.0; ny],
        sum_power: vec![0.0; ny],
        max_power: vec![0.0; ny],
        n_slip: vec![0.0; ny],
    };
    for iy in 0..ny {
        let y = -b + (iy as f64 + 0.5) * dy;
        let ay = a * (1.0 - (y / b).powi(2)).max(0.0).sqrt();
        let dx = 2.0 * ay / nx as f64;
        st.y.push(y);
        st.ay.push(ay);
        st.dx.push(dx);
        st.inc_x.push((xi_l1 - phi_l3 * y) * dx);
        st.inc_y0.push(eta_l2 * dx);
        st.inc_yx.push(phi_l3 * dx);
        st.p_y.push(p0 * (1.0 - (y / b).powi(2)));
        st.rate.push(speed / dx);
    }
    let law = Law { dy, l1, l2, mu, p0_a2 };
    sweep(&law, &mut st, nx, &mut cell);
    for j in 0..ny {
        let da = st.dx[j] * dy;
        t.fx += st.sum_tx[j] * da;
        t.fy += st.sum_ty[j] * da;
        t.mz += (st.sum_xty[j] - st.y[j] * st.sum_tx[j]) * da;
        t.power += st.sum_power[j] * da;
        if st.max_power[j] > t.max_power_density {
            t.max_power_density = st.max_power[j];
        }
        t.n_slip += st.n_slip[j] as usize;
    }
    Ok(t)
}

/// The constants of the traction law over the patch.
struct Law {
    dy: f64,
    l1: f64,
    l2: f64,
    mu: f64,
    p0_a2: f64,
}

/// The strips of the march, one entry per strip in each column: their constants and the
/// running state and sums of their cells.
struct Strips {
    y: Vec<f64>,
    ay: Vec<f64>,
    dx: Vec<f64>,
    inc_x: Vec<f64>,
    inc_y0: Vec<f64>,
    inc_yx: Vec<f64>,
    p_y: Vec<f64>,
    rate: Vec<f64>,
    /// Traction of the last cell marched.
    px: Vec<f64>,
    py: Vec<f64>,
    sum_tx: Vec<f64>,
    sum_ty: Vec<f64>,
    sum_xty: Vec<f64>,
    sum_power: Vec<f64>,
    max_power: Vec<f64>,
    n_slip: Vec<f64>,
}

/// Marches every strip from its leading edge, one cell of all strips at a time (the strips
/// are independent, so their cells vectorise); with AVX (checked at run time) four strips per
/// instruction. The same operations in the same order lane by lane (no fused multiply–add),
/// so the same results to the bit either way.
fn sweep(law: &Law, strips: &mut Strips, nx: usize, cell: &mut impl FnMut(&Cell)) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX, checked just above.
        unsafe { sweep_avx(law, strips, nx, cell) };
        return;
    }
    sweep_body(law, strips, nx, cell);
}

/// [`sweep`] compiled for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn sweep_avx(law: &Law, strips: &mut Strips, nx: usize, cell: &mut impl FnMut(&Cell)) {
    sweep_body(law, strips, nx, cell);
}

#[inline(always)]
fn sweep_body(law: &Law, st: &mut Strips, nx: usize, cell: &mut impl FnMut(&Cell)) {
    let ny = st.y.len();
    let (y, ay0, dx) = (&st.y[..ny], &st.ay[..ny], &st.dx[..ny]);
    let (inc_x, inc_y0, inc_yx) = (&st.inc_x[..ny], &st.inc_y0[..ny], &st.inc_yx[..ny]);
    let (p_y, rate) = (&st.p_y[..ny], &st.rate[..ny]);
    let (px, py) = (&mut st.px[..ny], &mut st.py[..ny]);
    let (sum_tx, sum_ty, sum_xty) = (&mut st.sum_tx[..ny], &mut st.sum_ty[..ny], &mut st.sum_xty[..ny]);
    let (sum_power, max_power, n_slip) = (&mut st.sum_power[..ny], &mut st.max_power[..ny], &mut st.n_slip[..ny]);
    for k in 0..nx {
        let centre = k as f64 + 0.5;
        for j in 0..ny {
            let x = ay0[j] - centre * dx[j];
            let p = p_y[j] - law.p0_a2 * x * x;
            let pr = if p > 0.0 { p } else { 0.0 };
            let ax = px[j] - inc_x[j];
            let ay = py[j] - (inc_y0[j] + inc_yx[j] * x);
            let bound = law.mu * pr;
            let mag2 = ax * ax + ay * ay;
            // Slip where the adhesion traction exceeds the bound: scaled back to it. The slip
            // velocity is the elastic rate s = V L (τ_adh − τ) / dx per component (L1, L2), so
            // the power density |τ| |s| = bound (1 − f) V/dx |(L1 τx_adh, L2 τy_adh)|.
            let slip = mag2 > bound * bound;
            let f = if slip { bound / mag2.sqrt() } else { 1.0 };
            let (lx, ly) = (law.l1 * ax, law.l2 * ay);
            let pd = if slip {
                bound * (1.0 - f) * rate[j] * (lx * lx + ly * ly).sqrt()
            } else {
                0.0
            };
            let (tx, ty) = (ax * f, ay * f);
            sum_tx[j] += tx;
            sum_ty[j] += ty;
            sum_xty[j] += x * ty;
            sum_power[j] += pd;
            max_power[j] = if pd > max_power[j] { pd } else { max_power[j] };
            n_slip[j] += if slip { 1.0 } else { 0.0 };
            px[j] = tx;
            py[j] = ty;
            cell(&Cell {
                i: j * nx + (nx - 1 - k),
                x,
                y: y[j],
                area: dx[j] * law.dy,
                pressure: pr,
                tx,
                ty,
                state: if slip {
                    ElementState::Slip
                } else {
                    ElementState::Adhesion
                },
                power_density: pd,
            });
        }
    }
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
