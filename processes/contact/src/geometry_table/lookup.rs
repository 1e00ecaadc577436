//! Run-time use of the tables: the relative pose of a wheel section on its rail, the scan
//! window around it, a lower bound of every window slice's rigid gap from the tabulated gaps,
//! and the regions scanned in that window, evaluating exactly only the slices whose bound does
//! not clear the refinement threshold (the on-line scan where the window cannot be trusted).
//!
//! # The bound
//!
//! At the pose (u, φ, ψ, v) — v the height of the taping-line point along e_v — the rigid gap
//! of scan slice k is predicted as ĝ_k = bilinear(g_k over the four nodes around (u, φ)) + v
//! (the vertical position shifts every gap alike). Its error has three parts, each bounded:
//!
//! - interpolation: the slice's lowest point moves across the rail by at most
//!   Δ = du + (|s_k| + 0.05 m) dφ over a cell (the lateral step and the roll's lever: the
//!   slice's offset from the taping-line point, s_k along the axle and under 40 mm of radius
//!   difference). On a rail head of one curvature sign the chord of z(u) over Δ is off z by at
//!   most Δ |Δz'| / 4, |Δz'| the spread of the rail slope under the slice at the four nodes;
//!   [`INTERPOLATION_SAFETY`] times that plus [`BOUND_FLOOR`] (the roll's second-order
//!   terms and f32 rounding, < 0.1 µm) is taken;
//! - yaw, lateral: a yawed axle shortens the slice's offset from the taping-line point by
//!   (1 − cos ψ) ≤ ψ²/2 of (|s_k| + 0.1 r0) (the radius's share through the roll), which moves
//!   the gap by up to (1 + Z) times that, Z the largest |z'| at the four nodes;
//! - yaw, angle: the lowest point of the yawed slice lies at θ* ≈ z' ψ about the axle, lower
//!   than θ = 0 by r z'² ψ² / 2 on a convex rail head; 1.5 r0 Z² ψ² / 2 is taken.
//!
//! Slices with a node off the rail or under a rail slope above [`MAX_BOUND_SLOPE`] (the gauge
//! face, where these bounds are not trusted) get no bound and are evaluated.

use std::sync::Arc;

use nalgebra::Vector3;

use super::{EDGE_GAP, GeometryTable, MAX_YAW, PROFILE_STEP, PROFILE_TOLERANCE, SideTable};
use crate::geometry::{GeometryError, RailPlacement, Side, WheelPlacement, WheelsetGeometry};
use crate::profile::Profile;
use crate::regions::{Regions, regions, regions_bounded};
use crate::wheel_rail::MERGE_RIDGE;

/// The pose of a wheel section relative to its rail that the table is indexed by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativePose {
    /// Lateral position of the taping-line point along the rail's e_u (toward the field side), m.
    pub u: f64,
    /// Roll of the axle in the rail's (e_u, e_v) plane (the field side up), rad.
    pub roll: f64,
    /// Yaw of the axle relative to the rail's axis, rad.
    pub yaw: f64,
    /// Height of the taping-line point along the rail's e_v, m.
    pub v: f64,
}

/// Factor on the interpolation bound of the tabulated gaps (module docs).
pub const INTERPOLATION_SAFETY: f64 = 2.0;
/// Added to every gap bound, m (module docs).
pub const BOUND_FLOOR: f64 = 1e-6;
/// Slices under a steeper rail slope at a node get no bound (module docs).
pub const MAX_BOUND_SLOPE: f64 = 5.0;

/// The relative pose of a wheel placement on a rail placement: that of the taping-line point of
/// the wheel profile (the surface point at the nominal radius under the axle at the taping
/// line) and of the axle.
pub fn relative_pose(wp: &WheelPlacement, rp: &RailPlacement) -> RelativePose {
    let sg = wp.side.sign();
    let a: Vector3<f64> = wp.rot.column(1).into();
    let up: Vector3<f64> = wp.rot.column(2).into();
    let taping = wp.centre + a * (sg * wp.taping_half_distance) - up * wp.nominal_radius;
    let d = taping - rp.origin;
    RelativePose {
        u: rp.e_u().dot(&d),
        v: rp.e_v().dot(&d),
        roll: (sg * a.dot(&rp.e_v())).atan2(sg * a.dot(&rp.e_u())),
        yaw: a.dot(&rp.e_x()).clamp(-1.0, 1.0).asin(),
    }
}

/// The four nodes around a pose and their bilinear weights.
struct Cell {
    nodes: [usize; 4],
    weights: [f64; 4],
}

impl SideTable {
    fn cell(&self, pose: &RelativePose) -> Option<Cell> {
        if !(pose.yaw.abs() <= MAX_YAW) {
            return None;
        }
        let fi = (pose.u - self.u0) / self.du;
        let fj = (pose.roll - self.roll0) / self.droll;
        if !(fi >= 0.0 && fj >= 0.0) {
            return None;
        }
        let (i, j) = (fi as usize, fj as usize);
        if i + 1 >= self.n_u || j + 1 >= self.n_roll {
            return None;
        }
        let (ti, tj) = (fi - i as f64, fj - j as f64);
        let at = |di: usize, dj: usize| (i + di) * self.n_roll + j + dj;
        Some(Cell {
            nodes: [at(0, 0), at(1, 0), at(0, 1), at(1, 1)],
            weights: [(1.0 - ti) * (1.0 - tj), ti * (1.0 - tj), (1.0 - ti) * tj, ti * tj],
        })
    }

    /// Lower bounds of the rigid gaps of the scan slices at `samples` where `mask` is set (m,
    /// module docs; −∞ where there is none or outside the mask) at a pose inside the table,
    /// None outside it.
    pub fn lower_bounds(
        &self,
        pose: &RelativePose,
        samples: &[f64],
        mask: &[bool],
        nominal_radius: f64,
    ) -> Option<Vec<f64>> {
        let cell = self.cell(pose)?;
        let psi2 = pose.yaw * pose.yaw;
        let nodes = cell.nodes.map(|n| self.gaps.get(n));
        let mut out = vec![f64::NEG_INFINITY; samples.len()];
        for (k, (lb, s)) in out.iter_mut().zip(samples).enumerate() {
            if !mask.get(k).copied().unwrap_or(false) {
                continue;
            }
            let (mut g, mut zmin, mut zmax, mut zabs) = (0.0, f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
            let mut all = true;
            for (node, w) in nodes.iter().zip(cell.weights) {
                match node.and_then(|n| n.at(k)) {
                    Some((gk, z1)) => {
                        // Plain comparisons: `at` gives finite values only (f64::min/max
                        // pay for NaN handling in this inner loop).
                        g += w * gk;
                        if z1 < zmin {
                            zmin = z1;
                        }
                        if z1 > zmax {
                            zmax = z1;
                        }
                        if z1.abs() > zabs {
                            zabs = z1.abs();
                        }
                    }
                    None => all = false,
                }
            }
            if !all || zabs > MAX_BOUND_SLOPE {
                continue;
            }
            let reach = self.du + (s.abs() + 0.05) * self.droll;
            let interpolation = INTERPOLATION_SAFETY * reach * (zmax - zmin) / 4.0;
            let lateral = 0.5 * psi2 * (s.abs() + 0.1 * nominal_radius) * (1.0 + zabs);
            let angle = 1.5 * nominal_radius * zabs * zabs * psi2 / 2.0;
            *lb = g + pose.v - interpolation - lateral - angle - BOUND_FLOOR;
        }
        Some(out)
    }

    /// The scan-slice mask of a relative pose: the union of the windows of the four nodes
    /// around it, each run widened by one slice; None outside the table.
    pub fn window(&self, pose: &RelativePose, slices: usize) -> Option<Vec<bool>> {
        let cell = self.cell(pose)?;
        let mut mask = vec![false; slices];
        for n in cell.nodes {
            let w = self.windows.get(n)?;
            if w.is_empty() {
                return None;
            }
            for &(a, b) in w {
                let lo = (a as usize).saturating_sub(1);
                let hi = (b as usize + 1).min(slices - 1);
                mask[lo..=hi].iter_mut().for_each(|m| *m = true);
            }
        }
        Some(mask)
    }
}

/// What the contact model keeps for table mode: the table and the tabulated profiles.
#[derive(Debug, Clone)]
pub struct TableGeometry {
    pub table: Arc<GeometryTable>,
    pub wheel: Profile,
    pub rail: Profile,
    /// The scan slices ([`crate::regions::coarse_slices`] of the wheel profile).
    pub samples: Vec<f64>,
}

impl TableGeometry {
    /// The tabulated profiles of `geo` and its table, from the cache in `dir` (built and stored
    /// there when missing; a cache that cannot be written is reported on stderr and skipped).
    pub fn new(geo: &WheelsetGeometry, dir: &std::path::Path) -> TableGeometry {
        let wheel = geo.wheel.tabulated(PROFILE_STEP, PROFILE_TOLERANCE);
        let rail = geo.rail.tabulated(PROFILE_STEP, PROFILE_TOLERANCE);
        let (table, _, stored) = super::cache::load_or_build(dir, geo, &wheel, &rail);
        if let Some(e) = stored {
            eprintln!("warning: {e} (the table is used without the cache)");
        }
        let samples = crate::regions::coarse_slices(&wheel);
        TableGeometry {
            table: Arc::new(table),
            wheel,
            rail,
            samples,
        }
    }

    /// The interpenetration regions of a wheel on its rail: scanned in the table's window where
    /// the pose lies inside the table and the window's edges are clear of the rail, else over
    /// the whole wheel profile; both on the tabulated profiles. Also whether the window served.
    pub fn regions(&self, wp: &WheelPlacement, rp: &RailPlacement) -> (Result<Regions, GeometryError>, bool) {
        let side = match wp.side {
            Side::Left => &self.table.sides[0],
            Side::Right => &self.table.sides[1],
        };
        let pose = relative_pose(wp, rp);
        if let Some(mask) = side.window(&pose, self.table.slices)
            && let Some(lower) = side.lower_bounds(&pose, &self.samples, &mask, wp.nominal_radius)
            && let Some(found) = regions_bounded(&self.wheel, wp, &self.rail, rp, &mask, &lower, EDGE_GAP, MERGE_RIDGE)
        {
            return (found, true);
        }
        (regions(&self.wheel, wp, &self.rail, rp), false)
    }
}
