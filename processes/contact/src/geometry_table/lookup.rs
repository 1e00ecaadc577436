//! Run-time use of the tables: the relative pose of a wheel section on its rail, the scan
//! window around it, and the regions scanned in that window (the on-line scan where the window
//! cannot be trusted).

use std::sync::Arc;

use nalgebra::Vector3;

use super::{EDGE_GAP, GeometryTable, MAX_YAW, PROFILE_STEP, PROFILE_TOLERANCE, SideTable};
use crate::geometry::{GeometryError, RailPlacement, Side, WheelPlacement, WheelsetGeometry};
use crate::profile::Profile;
use crate::regions::{Regions, regions, regions_windowed};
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
}

/// The relative pose of a wheel placement on a rail placement.
pub fn relative_pose(wp: &WheelPlacement, rp: &RailPlacement) -> RelativePose {
    let sg = wp.side.sign();
    let a: Vector3<f64> = wp.rot.column(1).into();
    let taping = wp.centre + a * (sg * wp.taping_half_distance);
    let d = taping - rp.origin;
    RelativePose {
        u: rp.e_u().dot(&d),
        roll: (sg * a.dot(&rp.e_v())).atan2(sg * a.dot(&rp.e_u())),
        yaw: a.dot(&rp.e_x()).clamp(-1.0, 1.0).asin(),
    }
}

impl SideTable {
    /// The scan-slice mask of a relative pose: the union of the windows of the four nodes
    /// around it, each run widened by one slice; None outside the table.
    pub fn window(&self, pose: &RelativePose, slices: usize) -> Option<Vec<bool>> {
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
        let mut mask = vec![false; slices];
        for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let w = &self.windows[(i + di) * self.n_roll + j + dj];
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
        TableGeometry {
            table: Arc::new(table),
            wheel,
            rail,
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
            && let Some(found) = regions_windowed(&self.wheel, wp, &self.rail, rp, &mask, EDGE_GAP, MERGE_RIDGE)
        {
            return (found, true);
        }
        (regions(&self.wheel, wp, &self.rail, rp), false)
    }
}
