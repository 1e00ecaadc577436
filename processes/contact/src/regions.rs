//! The interpenetration regions of a rigid wheel on its rail, from the gap of the wheel slices
//! over the whole wheel profile: the pose-continuous basis of the FASTSIM model's patches.
//!
//! # Why regions, not gap minima
//!
//! A local minimum of the gap over the wheel profile is an ill-conditioned place to put a patch
//! where wheel and rail are nearly conformal (S1002's flange root on 60E1's gauge corner): the
//! gap varies by a few µm over several mm there, so the minimum can move by mm — from the flange
//! root to the flange flank, 30° of contact angle — for a µm of wheelset motion, and a Hertz
//! ellipse built from the curvature at that point jumps with it. What varies continuously with
//! the pose is the interpenetrated set itself: for each wheel slice s (on a fixed grid of the
//! wheel profile) the vertical gap g(s) along the rail's e_v, minimised over the angle about the
//! axle, is a continuous function of the pose, and so are the regions where g < 0, their depth
//! and their depth-weighted centroid.
//!
//! # Definitions
//!
//! Slices s_k on a fixed grid of step [`COARSE_STEP`] / [`FINE_DIVISIONS`]; only coarse cells
//! with a gap below [`REFINE_GAP`] at either end are refined (the gap cannot fall from there to
//! below zero inside a 0.5 mm cell on these profiles). A region is a maximal run of slices with
//! g < 0, closed by its two zero crossings interpolated linearly to the neighbouring slices. Per
//! slice the normal interpenetration e_k = −g_k (n_k·e_v) (n_k the rail normal under it); along
//! the polygon of rail points end_L, P_1, …, P_m, end_R (e = 0 at the ends) the trapezoid
//! weights w_k = e_k (|P_k − P_{k−1}| + |P_{k+1} − P_k|) / 2. The region's
//!
//! - depth δ = max e_k, vertical depth max(−g_k),
//! - width: the polygon's length (the interpenetrated arc across the rail),
//! - point Σ w_k P_k / Σ w_k, normal ∝ Σ w_k n_k, profile coordinate Σ w_k s_k / Σ w_k.
//!
//! For a quadratic gap δ − B y² these give back B = δ / (width/2)² = 16 δ³ / (9 W²) with
//! W = Σ w_k (the FASTSIM ellipse takes the latter). Every one is continuous in
//! the pose while the region keeps its identity; a region is born or dies with δ = 0. Where two
//! regions approach each other the ridge between them (the highest gap of the slices in
//! between) falls to zero and they become one: [`Region::merged`] is the union of their
//! polygons, which is what the single region is when the ridge has just gone below zero.

use nalgebra::Vector3;

use crate::geometry::{GapSlice, GeometryError, RailPlacement, WheelPlacement, gap_slices, gap_slices_into};
use crate::profile::Profile;

/// Step of the first scan of the wheel profile, m.
pub const COARSE_STEP: f64 = 0.5e-3;
/// Slices per coarse step where the gap is refined.
pub const FINE_DIVISIONS: usize = 5;
/// Coarse cells with a gap below this at one end are refined, m.
pub const REFINE_GAP: f64 = 0.2e-3;

/// One interpenetration region (or the union of several, [`Region::merged`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Largest normal interpenetration δ, m.
    pub depth: f64,
    /// Largest vertical interpenetration (along e_v), m.
    pub vertical_depth: f64,
    /// Length of the interpenetrated arc across the rail, m.
    pub width: f64,
    /// Depth-weighted centroid of the rail points, inertial, m.
    pub point: Vector3<f64>,
    /// Depth-weighted mean rail normal (unit), inertial.
    pub normal: Vector3<f64>,
    /// Depth-weighted mean wheel profile coordinate, m.
    pub s: f64,
    /// Σ w_k, m²: the region's integrated interpenetration (its share of a union).
    pub weight: f64,
    /// The two ends (zero crossings) of the interpenetrated arc on the rail, inertial, m.
    pub ends: (Vector3<f64>, Vector3<f64>),
    /// The rail point and rail normal of the deepest slice (largest e_k): the rigid contact
    /// point of the region and its local normal (the `contact-point` reference).
    pub deepest_point: Vector3<f64>,
    pub deepest_normal: Vector3<f64>,
}

/// A region's slices before reduction and its two ends (zero crossings) on the rail.
#[derive(Debug, Clone)]
struct Run {
    slices: Vec<GapSlice>,
    /// Normal interpenetration e_k of each slice, m.
    depths: Vec<f64>,
    left: Vector3<f64>,
    right: Vector3<f64>,
}

/// The regions of a wheel on its rail, in order along the wheel profile, and the ridges (the
/// highest vertical gap, m, of the slices) between neighbours (`ridges[i]` between regions i and
/// i + 1; infinite where a slice in between misses the rail).
#[derive(Debug, Clone, Default)]
pub struct Regions {
    pub regions: Vec<Region>,
    pub ridges: Vec<f64>,
    /// The rail point of the highest slice between neighbours (where `ridges` is finite).
    pub ridge_points: Vec<Vector3<f64>>,
    runs: Vec<Run>,
}

impl Regions {
    /// The union of regions `i..=j` as one region.
    pub fn merged(&self, i: usize, j: usize) -> Option<Region> {
        reduce(&self.runs[i..=j])
    }
}

/// The scan slices of a wheel profile: its domain at about [`COARSE_STEP`], every
/// [`FINE_DIVISIONS`]-th slice of the fixed fine grid.
pub fn coarse_slices(wheel: &Profile) -> Vec<f64> {
    let (a, b) = wheel.domain();
    let n = (((b - a) / COARSE_STEP).ceil() as usize).max(2);
    let nf = n * FINE_DIVISIONS;
    (0..=n)
        .map(|i| a + (b - a) * (i * FINE_DIVISIONS) as f64 / nf as f64)
        .collect()
}

/// Scans the wheel profile for the interpenetration regions. Errors: `OffRail` when no slice
/// of the wheel is above the rail, `Lifted` when none interpenetrates it.
pub fn regions(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
) -> Result<Regions, GeometryError> {
    scan(wheel, wp, rail, rp, None).unwrap_or_else(unreachable_window)
}

/// Smallest refinement threshold of [`regions_windowed`], m: far above the largest dip of the
/// gap of these profiles inside a coarse cell (|g''| h² / 8 ≈ 3 µm for h = 0.5 mm and the
/// 13 mm gauge corner).
pub const REFINE_FLOOR: f64 = 10e-6;

/// The regions from the scan slices of `mask` only (indices of [`coarse_slices`]), refining
/// only the cells with an end below T = max([`REFINE_FLOOR`], `ridge_share` (d + 10 µm) + 5 µm),
/// d = −(smallest coarse gap), instead of [`REFINE_GAP`]. With `ridge_share` the share of the
/// deeper region's depth below which the caller blends two regions (the FASTSIM model's
/// `MERGE_RIDGE`), that gives the regions of [`regions`] and every ridge that matters: a ridge
/// below T is sampled as by [`regions`] (every coarse slice between the two regions lies below
/// it, so every cell between is refined in both), a ridge above T counts as infinite where
/// [`regions`] gives it its finite value, and both lie above the blending threshold.
/// Provided no slice outside the mask comes within T of the rail. None (scan the whole profile
/// instead) where an edge slice of a run of the mask is missing or has a gap below `edge_gap`,
/// or where no masked slice is above the rail (the geometry tables' windows,
/// [`crate::geometry_table`]).
pub fn regions_windowed(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    mask: &[bool],
    edge_gap: f64,
    ridge_share: f64,
) -> Option<Result<Regions, GeometryError>> {
    scan(
        wheel,
        wp,
        rail,
        rp,
        Some(Window {
            mask,
            lower: None,
            edge_gap,
            share: ridge_share,
        }),
    )
}

/// [`regions_windowed`] with a lower bound `lower[i]` of the rigid gap of every scan slice i
/// of the mask (−∞: none): a slice is evaluated only where its bound does not prove it clear of
/// the refinement threshold T, or where it is a neighbour of a slice below T (a refined cell's
/// other end) or an edge of a run whose bound does not clear `edge_gap`. The slices left out
/// lie above T, where [`regions_windowed`] uses them only to decide that their cells are not
/// refined; so the regions are those of [`regions_windowed`] wherever the bounds hold (the
/// geometry tables' bounds, [`crate::geometry_table::lookup`]; tested in
/// `tests/geometry_table.rs`).
#[allow(clippy::too_many_arguments)]
pub fn regions_bounded(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    mask: &[bool],
    lower: &[f64],
    edge_gap: f64,
    ridge_share: f64,
) -> Option<Result<Regions, GeometryError>> {
    if lower.len() != mask.len() {
        return None;
    }
    scan(
        wheel,
        wp,
        rail,
        rp,
        Some(Window {
            mask,
            lower: Some(lower),
            edge_gap,
            share: ridge_share,
        }),
    )
}

/// The scan window of [`regions_windowed`] and [`regions_bounded`].
#[derive(Clone, Copy)]
struct Window<'a> {
    mask: &'a [bool],
    lower: Option<&'a [f64]>,
    edge_gap: f64,
    share: f64,
}

/// The refinement threshold of a windowed scan whose smallest coarse gap is `smallest`.
fn window_threshold(smallest: f64, share: f64) -> f64 {
    REFINE_FLOOR.max(share * (-smallest + 10e-6) + 5e-6)
}

/// The coarse slices of a bounded window (`lower` given): evaluated where needed (see
/// [`regions_bounded`]), the others standing in with their bound as the gap. None where the
/// scan cannot be trusted (an edge too close to the rail, no slice on the rail).
fn bounded_coarse(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    s_of: &dyn Fn(usize) -> f64,
    w: &Window,
    lower: &[f64],
) -> Option<Vec<Option<GapSlice>>> {
    let n = w.mask.len();
    let mut coarse: Vec<Option<GapSlice>> = vec![None; n];
    let mut done = vec![false; n];
    let mut buf: Vec<Option<GapSlice>> = Vec::with_capacity(n);
    let mut eval = |list: &[usize], coarse: &mut Vec<Option<GapSlice>>, done: &mut Vec<bool>| {
        buf.clear();
        gap_slices_into(wheel, wp, rail, rp, None, list.iter().map(|&i| s_of(i)), &mut buf);
        for (&i, sl) in list.iter().zip(&buf) {
            coarse[i] = *sl;
            done[i] = true;
        }
    };
    let in_mask = |i: usize| w.mask[i];
    // 1. The slice of the smallest bound and its neighbours: an upper bound of the smallest gap.
    let first = (0..n)
        .filter(|&i| in_mask(i))
        .min_by(|&a, &b| lower[a].total_cmp(&lower[b]))?;
    let around: Vec<usize> = (first.saturating_sub(1)..=(first + 1).min(n - 1))
        .filter(|&i| in_mask(i))
        .collect();
    eval(&around, &mut coarse, &mut done);
    let gap = |o: &Option<GapSlice>| o.map_or(f64::INFINITY, |s| s.gap);
    let known = around.iter().map(|&i| gap(&coarse[i])).fold(f64::INFINITY, f64::min);
    // 2. Every slice whose bound does not clear the largest threshold the scan can have.
    let floor = (0..n)
        .filter(|&i| in_mask(i) && !done[i])
        .map(|i| lower[i])
        .fold(known, f64::min);
    let reach = window_threshold(floor, w.share).min(w.edge_gap);
    let below: Vec<usize> = (0..n)
        .filter(|&i| in_mask(i) && !done[i] && !(lower[i] >= reach))
        .collect();
    eval(&below, &mut coarse, &mut done);
    // 3. The edges of the mask's runs whose bound does not clear the edge gap.
    let edges: Vec<usize> = (0..n)
        .filter(|&i| in_mask(i) && !done[i])
        .filter(|&i| (i > 0 && !w.mask[i - 1]) || (i + 1 < n && !w.mask[i + 1]))
        .filter(|&i| !(lower[i] >= w.edge_gap))
        .collect();
    eval(&edges, &mut coarse, &mut done);
    // 4. The other end of every cell that will be refined.
    let smallest = (0..n)
        .filter(|&i| done[i])
        .map(|i| gap(&coarse[i]))
        .fold(f64::INFINITY, f64::min);
    if !smallest.is_finite() {
        return None;
    }
    let t = window_threshold(smallest, w.share);
    let ends: Vec<usize> = (0..n)
        .filter(|&i| in_mask(i) && !done[i])
        .filter(|&i| {
            (i > 0 && done[i - 1] && gap(&coarse[i - 1]) < t) || (i + 1 < n && done[i + 1] && gap(&coarse[i + 1]) < t)
        })
        .collect();
    eval(&ends, &mut coarse, &mut done);
    // The rest stand in with their bound (>= reach >= t): never refined, never an end.
    for i in (0..n).filter(|&i| in_mask(i) && !done[i]) {
        coarse[i] = Some(GapSlice {
            s: s_of(i),
            gap: lower[i],
            theta: 0.0,
            u_rail: 0.0,
            rail_point: Vector3::zeros(),
            normal: Vector3::zeros(),
        });
    }
    Some(coarse)
}

/// Never reached: a scan without a window always answers.
fn unreachable_window() -> Result<Regions, GeometryError> {
    Err(GeometryError::Layout(
        "region scan without a window gave no answer".into(),
    ))
}

fn scan(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    window: Option<Window>,
) -> Option<Result<Regions, GeometryError>> {
    let (a, b) = wheel.domain();
    let n = (((b - a) / COARSE_STEP).ceil() as usize).max(2);
    let nf = n * FINE_DIVISIONS;
    let s_of = |j: usize| a + (b - a) * j as f64 / nf as f64;
    let coarse = match window {
        None => {
            let coarse_s: Vec<f64> = (0..=n).map(|i| s_of(i * FINE_DIVISIONS)).collect();
            gap_slices(wheel, wp, rail, rp, &coarse_s)
        }
        Some(w) if w.mask.len() != n + 1 => return None,
        Some(w) if w.lower.is_some() => {
            let lower = w.lower.unwrap_or(&[]);
            let coarse = bounded_coarse(wheel, wp, rail, rp, &|i| s_of(i * FINE_DIVISIONS), &w, lower)?;
            let (mask, edge_gap) = (w.mask, w.edge_gap);
            for i in (0..=n).filter(|&i| mask[i]) {
                let edge = (i > 0 && !mask[i - 1]) || (i < n && !mask[i + 1]);
                if edge && !coarse[i].is_some_and(|s: GapSlice| s.gap >= edge_gap) {
                    return None;
                }
            }
            coarse
        }
        Some(w) => {
            let (mask, edge_gap) = (w.mask, w.edge_gap);
            let idx: Vec<usize> = (0..=n).filter(|&i| mask[i]).collect();
            let s: Vec<f64> = idx.iter().map(|&i| s_of(i * FINE_DIVISIONS)).collect();
            let mut coarse = vec![None; n + 1];
            for (&i, sl) in idx.iter().zip(gap_slices(wheel, wp, rail, rp, &s)) {
                coarse[i] = sl;
            }
            // Every edge of a run of the mask (not an end of the profile) must be clear of the rail.
            for i in idx.iter().copied() {
                let edge = (i > 0 && !mask[i - 1]) || (i < n && !mask[i + 1]);
                if edge && !coarse[i].is_some_and(|s: GapSlice| s.gap >= edge_gap) {
                    return None;
                }
            }
            coarse
        }
    };
    let gap = |o: &Option<GapSlice>| o.map_or(f64::INFINITY, |s| s.gap);
    let smallest = coarse.iter().map(gap).fold(f64::INFINITY, f64::min);
    if !smallest.is_finite() {
        if window.is_some() {
            return None;
        }
        return Some(Err(GeometryError::OffRail {
            side: wp.side,
            y_mm: wp.centre.y * 1e3,
            why: "no part of the wheel is above the rail".into(),
        }));
    }
    let refine_gap = match window {
        None => REFINE_GAP,
        Some(w) => {
            let t = window_threshold(smallest, w.share);
            if t > w.edge_gap {
                return None;
            }
            t
        }
    };
    // Fine slices of the refined cells (fixed positions on the wheel profile).
    let mut fine: Vec<(usize, Option<GapSlice>)> = Vec::with_capacity(4 * FINE_DIVISIONS * 8);
    let mut inner: Vec<Option<GapSlice>> = Vec::with_capacity(FINE_DIVISIONS);
    for i in 0..n {
        if gap(&coarse[i]).min(gap(&coarse[i + 1])) >= refine_gap {
            continue;
        }
        let j0 = i * FINE_DIVISIONS;
        if fine.last().is_none_or(|(j, _)| *j != j0) {
            fine.push((j0, coarse[i]));
        }
        inner.clear();
        let samples = (1..FINE_DIVISIONS).map(|k| s_of(j0 + k));
        gap_slices_into(wheel, wp, rail, rp, coarse[i].as_ref(), samples, &mut inner);
        fine.extend(inner.iter().enumerate().map(|(k, sl)| (j0 + 1 + k, *sl)));
        fine.push((j0 + FINE_DIVISIONS, coarse[i + 1]));
    }
    let smallest = fine.iter().map(|(_, s)| gap(s)).fold(smallest, f64::min);
    if !(smallest < 0.0) {
        return Some(Err(GeometryError::Lifted {
            side: wp.side,
            gap_mm: smallest * 1e3,
        }));
    }
    // Runs of interpenetrating slices, closed by interpolated zero crossings; the ridge to the
    // previous run is the highest gap of the slices since it (infinite across a missing slice).
    let ev = rp.e_v();
    let mut out = Regions::default();
    let mut current: Option<Run> = None;
    let mut ridge = f64::NEG_INFINITY;
    let mut ridge_point = Vector3::zeros();
    let mut prev: Option<(usize, GapSlice)> = None;
    let crossing = |inside: &GapSlice, outside: &GapSlice| {
        let t = inside.gap / (inside.gap - outside.gap);
        inside.rail_point + (outside.rail_point - inside.rail_point) * t
    };
    for &(j, sl) in &fine {
        let before = prev.filter(|(jp, _)| jp + 1 == j).map(|(_, s)| s);
        match sl {
            Some(sl) if sl.gap < 0.0 => {
                let continues = before.is_some_and(|b| b.gap < 0.0) && current.is_some();
                if let (true, Some(run)) = (continues, current.as_mut()) {
                    run.slices.push(sl);
                    run.depths.push(-sl.gap * sl.normal.dot(&ev).abs());
                    run.right = sl.rail_point;
                } else {
                    if let Some(run) = current.take() {
                        // Closed without an outside neighbour (a missing slice follows it).
                        out.runs.push(run);
                        ridge = f64::INFINITY;
                    }
                    if before.is_none() {
                        ridge = f64::INFINITY;
                    }
                    if !out.runs.is_empty() {
                        out.ridges.push(ridge);
                        out.ridge_points.push(ridge_point);
                    }
                    // Room for the run's slices up front (growing a Vec of slices one by one
                    // copies it again and again).
                    let room = fine.len();
                    let mut slices = Vec::with_capacity(room);
                    let mut depths = Vec::with_capacity(room);
                    slices.push(sl);
                    depths.push(-sl.gap * sl.normal.dot(&ev).abs());
                    current = Some(Run {
                        slices,
                        depths,
                        left: before.map_or(sl.rail_point, |o| crossing(&sl, &o)),
                        right: sl.rail_point,
                    });
                }
            }
            other => {
                if let Some(mut run) = current.take() {
                    ridge = f64::NEG_INFINITY;
                    match (other, before) {
                        (Some(o), Some(last)) => run.right = crossing(&last, &o),
                        _ => ridge = f64::INFINITY,
                    }
                    out.runs.push(run);
                }
                match other {
                    Some(o) if before.is_some() || prev.is_none() => {
                        if o.gap > ridge {
                            ridge = o.gap;
                            ridge_point = o.rail_point;
                        }
                    }
                    _ => ridge = f64::INFINITY,
                }
            }
        }
        prev = sl.map(|s| (j, s));
    }
    if let Some(run) = current.take() {
        out.runs.push(run);
    }
    out.ridges.truncate(out.runs.len().saturating_sub(1));
    out.ridge_points.truncate(out.ridges.len());
    out.regions = out
        .runs
        .iter()
        .filter_map(|r| reduce(std::slice::from_ref(r)))
        .collect();
    if out.regions.len() != out.runs.len() {
        // A run without interpenetrated length: drop its neighbours' bookkeeping consistently.
        let keep: Vec<bool> = out
            .runs
            .iter()
            .map(|r| reduce(std::slice::from_ref(r)).is_some())
            .collect();
        let mut runs = Vec::new();
        let mut ridges = Vec::new();
        let mut points = Vec::new();
        let mut last = (f64::NEG_INFINITY, Vector3::zeros());
        for (i, run) in out.runs.drain(..).enumerate() {
            if keep[i] {
                if !runs.is_empty() {
                    ridges.push(last.0);
                    points.push(last.1);
                }
                runs.push(run);
                last = (f64::NEG_INFINITY, Vector3::zeros());
            }
            if i < out.ridges.len() && out.ridges[i] > last.0 {
                last = (out.ridges[i], out.ridge_points[i]);
            }
        }
        out.runs = runs;
        out.ridges = ridges;
        out.ridge_points = points;
    }
    if out.regions.is_empty() {
        return Some(Err(GeometryError::Lifted {
            side: wp.side,
            gap_mm: 0.0,
        }));
    }
    Some(Ok(out))
}

/// The region of the union of runs.
fn reduce(runs: &[Run]) -> Option<Region> {
    let (mut depth, mut vdepth, mut width, mut weight, mut s) = (0.0f64, 0.0f64, 0.0, 0.0, 0.0);
    let mut point = Vector3::zeros();
    let mut normal = Vector3::zeros();
    let mut deepest = None;
    for run in runs {
        let m = run.slices.len();
        let p = |k: usize| run.slices[k].rail_point;
        width += (p(0) - run.left).norm();
        for k in 0..m {
            let sl = &run.slices[k];
            let before = if k == 0 { run.left } else { p(k - 1) };
            let after = if k + 1 == m { run.right } else { p(k + 1) };
            if k + 1 < m {
                width += (p(k + 1) - p(k)).norm();
            }
            let e = run.depths[k].max(0.0);
            let w = e * 0.5 * ((p(k) - before).norm() + (after - p(k)).norm());
            if deepest.is_none() || e > depth {
                deepest = Some((sl.rail_point, sl.normal));
            }
            depth = depth.max(e);
            vdepth = vdepth.max(-sl.gap);
            weight += w;
            point += sl.rail_point * w;
            normal += sl.normal * w;
            s += sl.s * w;
        }
        width += (run.right - p(m - 1)).norm();
    }
    if !(weight > 0.0) {
        return None;
    }
    let (deepest_point, deepest_normal) = deepest?;
    Some(Region {
        depth,
        vertical_depth: vdepth,
        width,
        point: point / weight,
        normal: normal.try_normalize(1e-12)?,
        s: s / weight,
        weight,
        ends: (runs.first()?.left, runs.last()?.right),
        deepest_point,
        deepest_normal: deepest_normal.try_normalize(1e-12)?,
    })
}
