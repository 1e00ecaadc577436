//! Boundary element contact of one patch: normal problem then steady-rolling tangential
//! problem on the undeformed gap of a [`GapField`] (Kalker's CONTACT approach under
//! quasi-identity; Kaiser 2012 §2.3, eqs. 24–35).
//!
//! [`BemContact`] keeps the influence kernels and FFT plans of the last grids and the last two
//! pressures and tractions: a running simulation calls it every step with a slightly moved
//! gap, and the next solve starts from their linear extrapolation 2 x_n − x_{n−1}
//! ([`BemContact::set_extrapolation`]; the last solution alone after a jump of the patch).
//! The start changes the iterations only, not the answer beyond the solvers' tolerances.
//! Results are SI; [`PatchSolution`] has the distributions on the grid and the integral
//! values.

pub use crate::error::ContactError;
use std::time::Instant;

use crate::grid::{GapField, Grid};
use crate::influence::{Element, Kernel};
use crate::normal::{NormalFft, NormalSpec, SolverControl, solve_gs};
use crate::tangential::{Creepage, ElementState, Rolling, TangFft, TangGs, TangMarch};

/// Which solver pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// Gauss–Seidel baselines (normal and tangential).
    Gs,
    /// FFT-based CG (normal) and FFT defect correction with Anderson mixing (tangential),
    /// with warm starts.
    #[default]
    Fast,
}

/// Settings of the BEM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BemSettings {
    /// Combined shear modulus G, Pa, and Poisson's ratio ν of the (identical) bodies.
    pub shear_modulus: f64,
    pub poisson: f64,
    pub element: Element,
    pub solver: Solver,
    pub normal_control: SolverControl,
    pub tangential_control: SolverControl,
    /// Solve on the part of the gap field that can be in contact (see [`BemContact::solve`])
    /// instead of the whole potential area. Exact; off only to compare.
    pub crop: bool,
}

impl Default for BemSettings {
    fn default() -> Self {
        BemSettings {
            shear_modulus: 81.0e9,
            poisson: 0.3,
            element: Element::Constant,
            solver: Solver::Fast,
            normal_control: SolverControl {
                tol: 1e-6,
                max_iter: 500,
            },
            tangential_control: SolverControl {
                tol: 1e-5,
                max_iter: 500,
            },
            crop: true,
        }
    }
}

/// Solution of one contact patch.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchSolution {
    pub grid: Grid,
    /// The grid the problems were solved on: the window of `grid` that can be in contact
    /// ([`BemSettings::crop`]), or `grid` itself.
    pub solved_grid: Grid,
    /// Pressure, Pa; traction on the wheel, Pa; states; slip velocity, m/s; power density, W/m².
    pub pressure: Vec<f64>,
    pub tx: Vec<f64>,
    pub ty: Vec<f64>,
    pub state: Vec<ElementState>,
    pub sx: Vec<f64>,
    pub sy: Vec<f64>,
    pub power_density: Vec<f64>,
    /// Normal force, N; creep forces on the wheel, N; spin moment about the normal through the
    /// frame origin, N·m.
    pub fn_: f64,
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    /// Rigid approach, m.
    pub approach: f64,
    /// Contact area, m²; maximum pressure, Pa.
    pub area: f64,
    pub pmax: f64,
    /// Half extents of the contact area along x and y, m (measured over element edges).
    pub half_x: f64,
    pub half_y: f64,
    /// Pressure centroid in the contact frame (x, y), m.
    pub centre: (f64, f64),
    pub n_contact: usize,
    pub n_slip: usize,
    /// Total frictional power, W; the largest power density, W/m².
    pub power: f64,
    pub max_power_density: f64,
    pub normal_iterations: usize,
    pub tangential_iterations: usize,
    /// Wall time of the solve, s.
    pub time: f64,
}

impl PatchSolution {
    /// Contact point (pressure centroid) in inertial coordinates.
    pub fn contact_point(&self, gap: &GapField) -> nalgebra::Vector3<f64> {
        gap.frame.origin + gap.frame.x * self.centre.0 + gap.frame.y * self.centre.1
    }
}

/// Kernel caches kept besides the current one.
const SPARE_CACHES: usize = 6;

/// Elements added around the rigid overlap when cropping, and the rounding of the cropped
/// grid's counts (fewer distinct sizes, fewer kernels to compute as the patch moves).
const CROP_MARGIN: usize = 1;
const CROP_ROUND: usize = 4;

/// A window of a grid: element (ix0, iy0) of the full grid is element (0, 0) of the window;
/// the window may reach beyond the full grid (no surface there).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Window {
    ix0: isize,
    iy0: isize,
    nx: usize,
    ny: usize,
}

/// The window over every element with gap < `threshold` plus the margin, counts rounded up
/// to [`CROP_ROUND`] and centred; None if no element is below the threshold or the window
/// would not be smaller than the grid.
fn overlap_window(gap: &GapField, threshold: f64) -> Option<Window> {
    let g = gap.grid;
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0usize, usize::MAX, 0usize);
    for iy in 0..g.ny {
        let row = &gap.gap[iy * g.nx..(iy + 1) * g.nx];
        for (ix, &v) in row.iter().enumerate() {
            if v < threshold {
                x0 = x0.min(ix);
                x1 = x1.max(ix);
                y0 = y0.min(iy);
                y1 = y1.max(iy);
            }
        }
    }
    if x0 == usize::MAX {
        return None;
    }
    let fit = |lo: usize, hi: usize, n: usize| -> (isize, usize) {
        let need = hi - lo + 1 + 2 * CROP_MARGIN;
        let m = need.div_ceil(CROP_ROUND) * CROP_ROUND;
        if m >= n {
            return (0, n);
        }
        let extra = m - need;
        let start = lo as isize - CROP_MARGIN as isize - (extra / 2) as isize;
        (start.clamp(0, (n - m) as isize), m)
    };
    let (ix0, nx) = fit(x0, x1, g.nx);
    let (iy0, ny) = fit(y0, y1, g.ny);
    if nx == g.nx && ny == g.ny {
        return None;
    }
    Some(Window { ix0, iy0, nx, ny })
}

/// The gap field of a window.
fn crop_field(gap: &GapField, w: Window, out: &mut GapField) {
    let g = gap.grid;
    out.frame = gap.frame;
    out.grid = Grid {
        nx: w.nx,
        ny: w.ny,
        x0: g.x0 + w.ix0 as f64 * g.dx,
        y0: g.y0 + w.iy0 as f64 * g.dy,
        ..g
    };
    out.gap.clear();
    out.slip_offset.clear();
    for jy in 0..w.ny {
        let iy = w.iy0 + jy as isize;
        for jx in 0..w.nx {
            let ix = w.ix0 + jx as isize;
            let inside = ix >= 0 && iy >= 0 && (ix as usize) < g.nx && (iy as usize) < g.ny;
            out.gap.push(if inside {
                gap.gap[iy as usize * g.nx + ix as usize]
            } else {
                crate::interpenetration::NO_SURFACE_GAP
            });
            if !gap.slip_offset.is_empty() {
                out.slip_offset.push(if inside {
                    gap.slip_offset[iy as usize * g.nx + ix as usize]
                } else {
                    [0.0; 2]
                });
            }
        }
    }
}

/// Whether every element of `gap` outside the window has gap >= `threshold`.
fn window_holds(gap: &GapField, w: Window, threshold: f64) -> bool {
    let g = gap.grid;
    for iy in 0..g.ny {
        let row = &gap.gap[iy * g.nx..(iy + 1) * g.nx];
        let in_y = iy as isize >= w.iy0 && (iy as isize) < w.iy0 + w.ny as isize;
        for (ix, &v) in row.iter().enumerate() {
            let in_x = ix as isize >= w.ix0 && (ix as isize) < w.ix0 + w.nx as isize;
            if !(in_x && in_y) && v < threshold {
                return false;
            }
        }
    }
    true
}

/// A window's solution on the full grid.
fn expand(s: PatchSolution, full: Grid, w: Window) -> PatchSolution {
    // Values of the window's elements placed into the full grid, `fill` elsewhere.
    fn put<T: Copy>(v: &[T], fill: T, full: Grid, w: Window) -> Vec<T> {
        let mut out = vec![fill; full.len()];
        for jy in 0..w.ny {
            let iy = w.iy0 + jy as isize;
            if iy < 0 || iy as usize >= full.ny {
                continue;
            }
            for jx in 0..w.nx {
                let ix = w.ix0 + jx as isize;
                if ix >= 0 && (ix as usize) < full.nx {
                    out[iy as usize * full.nx + ix as usize] = v[jy * w.nx + jx];
                }
            }
        }
        out
    }
    let state = put(&s.state, ElementState::Exterior, full, w);
    let put = |v: &[f64]| put(v, 0.0, full, w);
    PatchSolution {
        grid: full,
        pressure: put(&s.pressure),
        tx: put(&s.tx),
        ty: put(&s.ty),
        sx: put(&s.sx),
        sy: put(&s.sy),
        power_density: put(&s.power_density),
        state,
        ..s
    }
}

struct Cache {
    grid: Grid,
    kernel: Kernel,
    nfft: Option<NormalFft>,
    tfft: Option<TangFft>,
    tgs: Option<TangGs>,
}

/// The boundary element contact model of one patch, with warm-start state.
pub struct BemContact {
    pub settings: BemSettings,
    cache: Option<Cache>,
    spare: Vec<Cache>,
    p: Vec<f64>,
    tx: Vec<f64>,
    ty: Vec<f64>,
    approach: Option<f64>,
    /// How many solves needed the pseudo-time-march fallback of the tangential problem.
    pub fallbacks: usize,
    /// Fallback marches kept at a residual between the tangential tolerance and
    /// [`LOOSE_FACTOR`] times it (their budget ran out).
    pub loose: usize,
    /// Grid of the warm-start data.
    warm_grid: Option<Grid>,
    /// Pressure and traction of the solve before the last, on `warm_grid` (empty when there is
    /// none): with the last solution they extrapolate the start of the next solve.
    hist_p: Vec<f64>,
    hist_tx: Vec<f64>,
    hist_ty: Vec<f64>,
    /// Start from the linear extrapolation of the last two solutions (see
    /// [`BemContact::set_extrapolation`]).
    extrapolate: bool,
    /// Buffer of the cropped gap field.
    sub: GapField,
}

/// Largest relative change Σ|p_n − p_{n−1}| / Σ p_n between the last two solutions for which
/// the next start is extrapolated (beyond it the patch jumped: the last solution alone is the
/// better start).
const EXTRAPOLATE_MAX_CHANGE: f64 = 0.25;

/// A tangential fallback march that runs out of its budget is kept if its residual is below
/// this many tangential tolerances (1e-2 of μ pmax at the default 1e-5). A kept state's force
/// error is of the order of its residual (test
/// `a_march_out_of_budget_is_kept_only_within_the_accepted_residual`). The hard flange impacts
/// of FF at 400 km/h (Fn to 430 kN, pmax 5.4 GPa) ran 10 000 sweeps to 1.9e-4 and 1.6e-3 and,
/// refused, ended the run. Counted in [`BemContact::loose`] and logged by the wheel–rail model.
pub const LOOSE_FACTOR: f64 = 1000.0;

/// The start 2 a − b (the linear extrapolation of the sequence b, a) written into `a`.
fn extrapolate_into(a: &mut [f64], b: &[f64]) {
    for (x, y) in a.iter_mut().zip(b) {
        *x = 2.0 * *x - y;
    }
}

/// Values of `old` at the element centres of `new` (nearest element; 0 outside `old`).
fn remap(old: &Grid, v: &[f64], new: &Grid) -> Vec<f64> {
    let mut out = vec![0.0; new.len()];
    for iy in 0..new.ny {
        for ix in 0..new.nx {
            let (x, y) = new.centre(ix, iy);
            let jx = ((x - old.x0) / old.dx).round();
            let jy = ((y - old.y0) / old.dy).round();
            if jx >= 0.0 && jy >= 0.0 && (jx as usize) < old.nx && (jy as usize) < old.ny {
                out[new.index(ix, iy)] = v[old.index(jx as usize, jy as usize)];
            }
        }
    }
    out
}

fn same_grid(a: &Grid, b: &Grid) -> bool {
    a.nx == b.nx && a.ny == b.ny && (a.dx - b.dx).abs() <= 1e-12 * a.dx && (a.dy - b.dy).abs() <= 1e-12 * a.dy
}

impl BemContact {
    pub fn new(settings: BemSettings) -> Result<Self, ContactError> {
        crate::hertz::check_material(settings.shear_modulus, settings.poisson)?;
        Ok(BemContact {
            settings,
            cache: None,
            spare: Vec::new(),
            p: Vec::new(),
            tx: Vec::new(),
            ty: Vec::new(),
            approach: None,
            fallbacks: 0,
            loose: 0,
            warm_grid: None,
            hist_p: Vec::new(),
            hist_tx: Vec::new(),
            hist_ty: Vec::new(),
            extrapolate: true,
            sub: GapField {
                grid: Grid::default(),
                frame: crate::grid::ContactFrame {
                    origin: nalgebra::Vector3::zeros(),
                    x: nalgebra::Vector3::x(),
                    y: nalgebra::Vector3::y(),
                    n: nalgebra::Vector3::z(),
                },
                gap: Vec::new(),
                slip_offset: Vec::new(),
            },
        })
    }

    /// Forget the warm start (the next solve is cold; kernels stay cached).
    pub fn reset_warm_start(&mut self) {
        self.p.clear();
        self.tx.clear();
        self.ty.clear();
        self.approach = None;
        self.warm_grid = None;
        self.hist_p.clear();
        self.hist_tx.clear();
        self.hist_ty.clear();
    }

    /// Whether a warm solve starts from the linear extrapolation 2 x_n − x_{n−1} of the last
    /// two solutions (pressure clipped at 0, traction projected on the new traction bound)
    /// instead of x_n alone (on by default, fast solvers only). A running simulation steps the
    /// pose smoothly, so the extrapolation's error is second order in the step instead of
    /// first: fewer iterations to the same tolerance. It changes only the start; the converged
    /// answer is the same within the solvers' tolerances (test `tests/warm_start.rs`). Not
    /// used after a jump (the last two pressures differ by more than
    /// [`EXTRAPOLATE_MAX_CHANGE`]), nor when they differ by less than ten normal tolerances (a
    /// pose standing still: the last solution is converged already), nor for the Gauss–Seidel
    /// baselines.
    pub fn set_extrapolation(&mut self, on: bool) {
        self.extrapolate = on;
    }

    /// Forget kernels and warm start.
    pub fn clear(&mut self) {
        self.cache = None;
        self.spare.clear();
        self.reset_warm_start();
    }

    fn prepare(&mut self, grid: &Grid) -> Result<(), ContactError> {
        if !(grid.dx > 0.0 && grid.dy > 0.0 && grid.dx.is_finite() && grid.dy.is_finite()) {
            return Err(ContactError::BadInput(format!(
                "element size must be positive, got dx = {} m, dy = {} m",
                grid.dx, grid.dy
            )));
        }
        if grid.nx < 3 || grid.ny < 3 {
            return Err(ContactError::BadInput(format!(
                "grid of {} x {} elements is too small (>= 3 x 3)",
                grid.nx, grid.ny
            )));
        }
        let settings = self.settings;
        let fits = |c: &Cache| {
            same_grid(&c.grid, grid)
                && c.kernel.element == settings.element
                && c.kernel.shear_modulus == settings.shear_modulus
                && c.kernel.poisson == settings.poisson
        };
        let reuse = self.cache.as_ref().is_some_and(fits);
        // Carry the warm start over to the new grid by physical position (the geometry's
        // patch grid moves and resizes from step to step).
        if let Some(old) = self.warm_grid
            && old != *grid
            && !self.p.is_empty()
        {
            self.p = remap(&old, &self.p, grid);
            if self.tx.len() == old.len() {
                self.tx = remap(&old, &self.tx, grid);
                self.ty = remap(&old, &self.ty, grid);
            }
            if self.hist_p.len() == old.len() {
                self.hist_p = remap(&old, &self.hist_p, grid);
            }
            if self.hist_tx.len() == old.len() {
                self.hist_tx = remap(&old, &self.hist_tx, grid);
                self.hist_ty = remap(&old, &self.hist_ty, grid);
            }
        }
        self.warm_grid = Some(*grid);
        if !reuse {
            // Kernels and FFT plans of the last few grid sizes are kept (the patch grid of a
            // running simulation changes size by an element now and then).
            let found = self.spare.iter().position(fits);
            let next = match found {
                Some(k) => self.spare.remove(k),
                None => Cache {
                    grid: *grid,
                    kernel: Kernel::new(grid, settings.element, settings.shear_modulus, settings.poisson),
                    nfft: None,
                    tfft: None,
                    tgs: None,
                },
            };
            if let Some(old) = self.cache.replace(next) {
                self.spare.insert(0, old);
                self.spare.truncate(SPARE_CACHES);
            }
            if let Some(c) = self.cache.as_mut() {
                c.grid = *grid;
                c.kernel.grid = *grid;
            }
        } else if let Some(c) = self.cache.as_mut() {
            c.grid = *grid;
            c.kernel.grid = *grid;
        }
        Ok(())
    }

    /// Solve the normal and tangential problems of one patch.
    ///
    /// With [`BemSettings::crop`] the problems are solved on a window of the gap field: the
    /// elements whose undeformed gap lies below the approach δ, plus a margin. Exact: the
    /// displacement difference A p is positive, so an element with g ≥ δ has a deformed gap
    /// g − δ + (A p) > 0 and carries no pressure. For a prescribed force, δ is taken from the
    /// previous solve (with 10 % more penetration) and the window is checked against the δ
    /// found, and enlarged and solved again if an element outside it has g < δ.
    pub fn solve(
        &mut self,
        gap: &GapField,
        normal: NormalSpec,
        creep: Creepage,
        speed: f64,
        mu: f64,
    ) -> Result<PatchSolution, ContactError> {
        let t0 = Instant::now();
        let full = gap.grid;
        if gap.gap.len() != full.len() {
            return Err(ContactError::BadInput(format!(
                "gap has {} values for a grid of {} elements",
                gap.gap.len(),
                full.len()
            )));
        }
        if gap.gap.iter().any(|v| !v.is_finite()) {
            return Err(ContactError::BadInput("gap contains non-finite values".into()));
        }
        let gmin = gap.gap.iter().cloned().fold(f64::INFINITY, f64::min);
        let mut threshold = match normal {
            NormalSpec::Approach(d) => Some(d),
            NormalSpec::Force(_) => self.approach.filter(|d| *d > gmin).map(|d| d + 0.1 * (d - gmin)),
        };
        if !self.settings.crop {
            threshold = None;
        }
        for _ in 0..4 {
            let Some(w) = threshold.and_then(|t| overlap_window(gap, t)) else {
                break;
            };
            let mut sub = std::mem::replace(
                &mut self.sub,
                GapField {
                    grid: full,
                    frame: gap.frame,
                    gap: Vec::new(),
                    slip_offset: Vec::new(),
                },
            );
            crop_field(gap, w, &mut sub);
            let r = self.solve_grid(&sub, normal, creep, speed, mu);
            self.sub = sub;
            let s = r?;
            if matches!(normal, NormalSpec::Force(_)) && !window_holds(gap, w, s.approach) {
                threshold = Some(s.approach + 0.1 * (s.approach - gmin));
                continue;
            }
            let mut s = expand(s, full, w);
            check_edges(&full, &s.pressure)?;
            s.time = t0.elapsed().as_secs_f64();
            return Ok(s);
        }
        let mut s = self.solve_grid(gap, normal, creep, speed, mu)?;
        check_edges(&full, &s.pressure)?;
        s.time = t0.elapsed().as_secs_f64();
        Ok(s)
    }

    /// Solve on the grid of `gap` as it is.
    fn solve_grid(
        &mut self,
        gap: &GapField,
        normal: NormalSpec,
        creep: Creepage,
        speed: f64,
        mu: f64,
    ) -> Result<PatchSolution, ContactError> {
        let t0 = Instant::now();
        if !gap.slip_offset.is_empty() && gap.slip_offset.len() != gap.grid.len() {
            return Err(ContactError::BadInput(format!(
                "slip offset has {} values for a grid of {} elements",
                gap.slip_offset.len(),
                gap.grid.len()
            )));
        }
        let roll = Rolling {
            creep,
            speed,
            mu,
            slip_offset: (!gap.slip_offset.is_empty()).then_some(&gap.slip_offset[..]),
        };
        crate::tangential::validate(&roll)?;
        let grid = gap.grid;
        self.prepare(&grid)?;
        let settings = self.settings;
        let Some(cache) = self.cache.as_mut() else {
            return Err(ContactError::BadInput("internal: kernel cache missing".into()));
        };
        let n = grid.len();
        // Extrapolated start (fast solvers): only from two solutions on this grid that differ
        // by a step, not a jump.
        let fast = settings.solver == Solver::Fast;
        let extrap = fast && self.extrapolate && self.p.len() == n && self.hist_p.len() == n && {
            let (mut d, mut s) = (0.0, 0.0);
            for (a, b) in self.p.iter().zip(&self.hist_p) {
                d += (a - b).abs();
                s += a;
            }
            // A change within a few normal tolerances (a pose that stands still) is solver
            // noise: extrapolating it only disturbs a start that is already converged.
            s > 0.0 && d <= EXTRAPOLATE_MAX_CHANGE * s && d > 10.0 * settings.normal_control.tol * s
        };
        // The last solution becomes the history of the next solve.
        let last_p = if fast { self.p.clone() } else { Vec::new() };
        if extrap {
            extrapolate_into(&mut self.p, &self.hist_p);
            self.p.iter_mut().for_each(|v| *v = v.max(0.0));
        }
        // Normal problem.
        let ns = match settings.solver {
            Solver::Gs => solve_gs(
                &cache.kernel,
                &gap.gap,
                normal,
                settings.normal_control,
                &mut self.p,
                self.approach,
            )?,
            Solver::Fast => {
                let nf = cache.nfft.get_or_insert_with(|| NormalFft::new(&cache.kernel));
                nf.solve(
                    grid.element_area(),
                    &gap.gap,
                    normal,
                    settings.normal_control,
                    &mut self.p,
                )?
            }
        };
        self.approach = Some(ns.approach);
        // Tangential problem.
        let warm = if self.tx.len() == n {
            Some((&self.tx[..], &self.ty[..]))
        } else {
            None
        };
        // Extrapolated traction, projected on the new bound |τ| <= μ p.
        let extrap_t = (extrap && warm.is_some() && self.hist_tx.len() == n).then(|| {
            let (mut ex, mut ey) = (self.tx.clone(), self.ty.clone());
            extrapolate_into(&mut ex, &self.hist_tx);
            extrapolate_into(&mut ey, &self.hist_ty);
            for ((a, b), p) in ex.iter_mut().zip(ey.iter_mut()).zip(&ns.pressure) {
                let g = mu * p.max(0.0);
                let r = a.hypot(*b);
                if r > g {
                    let f = if r > 0.0 { g / r } else { 0.0 };
                    *a *= f;
                    *b *= f;
                }
            }
            (ex, ey)
        });
        let first = match settings.solver {
            Solver::Gs => {
                let tg = cache.tgs.get_or_insert_with(|| TangGs::new(&cache.kernel));
                tg.solve(&cache.kernel, &ns.pressure, &roll, settings.tangential_control, warm)
            }
            Solver::Fast => {
                let tf = cache.tfft.get_or_insert_with(|| TangFft::new(&cache.kernel));
                let ctl = settings.tangential_control;
                match &extrap_t {
                    // From the extrapolation, and should that fail, from the last solution.
                    Some((ex, ey)) => match tf.solve(&cache.kernel, &ns.pressure, &roll, ctl, Some((ex, ey))) {
                        Err(ContactError::NotConverged { iterations, .. }) => {
                            tf.solve(&cache.kernel, &ns.pressure, &roll, ctl, warm).map(|mut t| {
                                t.iterations += iterations;
                                t
                            })
                        }
                        r => r,
                    },
                    None => tf.solve(&cache.kernel, &ns.pressure, &roll, ctl, warm),
                }
            }
        };
        let ts = match first {
            Ok(t) => t,
            // Last resort if the solver did not converge (counted in `fallbacks`): the robust
            // pseudo-time march, with a budget of 20x the sweeps.
            Err(ContactError::NotConverged { iterations, .. }) => {
                // Budget: about 4e9 multiply-adds of direct sums (a few seconds), at most 20x
                // the sweeps; beyond that the non-convergence is reported.
                let nc = ns.pressure.iter().filter(|&&p| p > 0.0).count().max(1) as f64;
                let budget = (4e9 / (16.0 * nc * nc)).max(20.0) as usize;
                let max_iter = budget.min(20 * settings.tangential_control.max_iter);
                let ctl = SolverControl {
                    max_iter,
                    ..settings.tangential_control
                };
                // From the last step's traction where there is one (a flange impact starts
                // from the step before it, not from nothing). A march that runs out of its
                // budget within LOOSE_FACTOR tolerances is kept and counted in `loose`.
                let accept = LOOSE_FACTOR * settings.tangential_control.tol;
                let mut t = TangMarch.solve_accepting(&cache.kernel, &ns.pressure, &roll, ctl, warm, accept)?;
                if t.residual >= settings.tangential_control.tol {
                    self.loose += 1;
                }
                t.iterations += iterations;
                self.fallbacks += 1;
                t
            }
            Err(e) => return Err(e),
        };
        if fast {
            self.hist_p = last_p;
            if self.tx.len() == n {
                self.hist_tx = std::mem::take(&mut self.tx);
                self.hist_ty = std::mem::take(&mut self.ty);
            } else {
                self.hist_tx.clear();
                self.hist_ty.clear();
            }
        }
        self.tx.clone_from(&ts.tx);
        self.ty.clone_from(&ts.ty);
        let da = grid.element_area();
        let (mut n_contact, mut n_slip) = (0, 0);
        let (mut xmin, mut xmax, mut ymin, mut ymax) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        let (mut cx, mut cy) = (0.0, 0.0);
        let mut pmax = 0.0f64;
        for iy in 0..grid.ny {
            for ix in 0..grid.nx {
                let i = grid.index(ix, iy);
                let p = ns.pressure[i];
                if p > 0.0 {
                    n_contact += 1;
                    let (x, y) = grid.centre(ix, iy);
                    xmin = xmin.min(x - 0.5 * grid.dx);
                    xmax = xmax.max(x + 0.5 * grid.dx);
                    ymin = ymin.min(y - 0.5 * grid.dy);
                    ymax = ymax.max(y + 0.5 * grid.dy);
                    cx += p * x;
                    cy += p * y;
                    pmax = pmax.max(p);
                }
                if ts.state[i] == ElementState::Slip {
                    n_slip += 1;
                }
            }
        }
        let psum: f64 = ns.pressure.iter().sum();
        let centre = if psum > 0.0 { (cx / psum, cy / psum) } else { (0.0, 0.0) };
        let (half_x, half_y) = if n_contact > 0 {
            (0.5 * (xmax - xmin), 0.5 * (ymax - ymin))
        } else {
            (0.0, 0.0)
        };
        let max_pd = ts.power_density.iter().cloned().fold(0.0, f64::max);
        Ok(PatchSolution {
            grid,
            solved_grid: grid,
            fn_: ns.force,
            fx: ts.fx,
            fy: ts.fy,
            mz: ts.mz,
            approach: ns.approach,
            area: n_contact as f64 * da,
            pmax,
            half_x,
            half_y,
            centre,
            n_contact,
            n_slip,
            power: ts.power,
            max_power_density: max_pd,
            normal_iterations: ns.iterations,
            tangential_iterations: ts.iterations,
            pressure: ns.pressure,
            tx: ts.tx,
            ty: ts.ty,
            state: ts.state,
            sx: ts.sx,
            sy: ts.sy,
            power_density: ts.power_density,
            time: t0.elapsed().as_secs_f64(),
        })
    }
}

/// Pressure on the outermost rows/columns means the patch does not fit.
fn check_edges(grid: &Grid, p: &[f64]) -> Result<(), ContactError> {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut hit_x = false;
    let mut hit_y = false;
    for iy in 0..ny {
        if p[grid.index(0, iy)] > 0.0 || p[grid.index(nx - 1, iy)] > 0.0 {
            hit_x = true;
        }
    }
    for ix in 0..nx {
        if p[grid.index(ix, 0)] > 0.0 || p[grid.index(ix, ny - 1)] > 0.0 {
            hit_y = true;
        }
    }
    // The patch is wider than the grid by an unknown amount; ask for at least a quarter more
    // (and two elements), which a retry confirms.
    let short = |n: usize, d: f64| {
        let e = (n / 4).max(2);
        (e as f64 * d * 1e3, e)
    };
    if hit_x {
        let (mm, e) = short(nx, grid.dx);
        return Err(ContactError::GridTooSmall {
            axis: "x",
            grid_half_mm: 0.5 * nx as f64 * grid.dx * 1e3,
            n: nx,
            short_mm: mm,
            short_elements: e,
        });
    }
    if hit_y {
        let (mm, e) = short(ny, grid.dy);
        return Err(ContactError::GridTooSmall {
            axis: "y",
            grid_half_mm: 0.5 * ny as f64 * grid.dy * 1e3,
            n: ny,
            short_mm: mm,
            short_elements: e,
        });
    }
    Ok(())
}

/// Undeformed gap g = A x² + B y² on a grid centred on the origin (a quadric patch).
pub fn quadric_gap(a_curv: f64, b_curv: f64, grid: Grid) -> GapField {
    let mut gap = vec![0.0; grid.len()];
    for iy in 0..grid.ny {
        for ix in 0..grid.nx {
            let (x, y) = grid.centre(ix, iy);
            gap[grid.index(ix, iy)] = a_curv * x * x + b_curv * y * y;
        }
    }
    let frame = crate::grid::ContactFrame {
        origin: nalgebra::Vector3::zeros(),
        x: nalgebra::Vector3::x(),
        y: nalgebra::Vector3::y(),
        n: nalgebra::Vector3::z(),
    };
    GapField {
        grid,
        frame,
        gap,
        slip_offset: Vec::new(),
    }
}

/// A grid of spacing da centred on the origin covering |x| <= hx, |y| <= hy (odd counts).
pub fn centred_grid(hx: f64, hy: f64, da: f64) -> Result<Grid, ContactError> {
    if !(da > 0.0 && da.is_finite()) {
        return Err(ContactError::BadInput(format!(
            "element size da must be positive, got {da} m"
        )));
    }
    let nx = 2 * (hx / da).ceil() as usize + 1;
    let ny = 2 * (hy / da).ceil() as usize + 1;
    if nx * ny > 4_000_000 {
        return Err(ContactError::BadInput(format!(
            "grid of {nx} x {ny} elements is too large; increase da"
        )));
    }
    Ok(Grid {
        nx,
        ny,
        dx: da,
        dy: da,
        x0: -((nx / 2) as f64) * da,
        y0: -((ny / 2) as f64) * da,
    })
}
