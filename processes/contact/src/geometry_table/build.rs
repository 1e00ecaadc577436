//! Building the window table of one wheelset geometry: per side, per node of the relative pose
//! (lateral shift u_t of the taping-line point along the rail's e_u, roll φ of the axle in the
//! rail's (e_u, e_v) plane, zero yaw) the runs of scan slices ([`crate::regions::coarse_slices`])
//! whose rigid gap lies within [`super::WINDOW_HEIGHT`] of the smallest, and over the span of
//! those runs (widened by [`SPAN_MARGIN`] slices) every slice's rigid gap and the rail slope
//! under it ([`NodeGaps`]): the run-time prediction and bound of the gaps
//! ([`super::lookup`]).

use nalgebra::{Matrix3, Vector3};

use super::relative_pose;
use super::{ROLL_RANGE, ROLL_STEP, U_RANGE, U_STEP, WINDOW_HEIGHT};
use crate::geometry::{RailPlacement, Side, WheelPlacement, WheelsetGeometry, WheelsetPose, gap_slices};
use crate::profile::Profile;
use crate::regions::coarse_slices;

/// The windows of one side: `windows[i * n_roll + j]` are the inclusive runs of scan-slice
/// indices at u_t = u0 + i du, φ = roll0 + j droll (empty: no slice above the rail).
#[derive(Debug, Clone, PartialEq, bincode::Encode, bincode::Decode)]
pub struct SideTable {
    pub u0: f64,
    pub du: f64,
    pub n_u: usize,
    pub roll0: f64,
    pub droll: f64,
    pub n_roll: usize,
    pub windows: Vec<Vec<(u16, u16)>>,
    /// Per node (as `windows`): the rigid gaps of the slices of its span.
    pub gaps: Vec<NodeGaps>,
}

/// Slices beyond the first and last window run whose gaps a node keeps.
pub const SPAN_MARGIN: usize = 3;

/// The rigid gaps of one node over a contiguous span of scan slices: slice `first + k` has the
/// vertical gap `gap[k]` (m, along e_v, the taping-line point of the wheel profile at v = 0 in
/// the rail's profile frame, no yaw) and the rail slope dz/du `slope[k]` under its lowest point;
/// both +∞ where the slice misses the rail (not NaN, so that a table read back compares equal).
#[derive(Debug, Clone, PartialEq, bincode::Encode, bincode::Decode)]
pub struct NodeGaps {
    pub first: u16,
    pub gap: Vec<f32>,
    pub slope: Vec<f32>,
}

impl NodeGaps {
    /// Gap and slope of scan slice k, None outside the span or off the rail.
    #[inline]
    pub fn at(&self, k: usize) -> Option<(f64, f64)> {
        let i = k.checked_sub(self.first as usize)?;
        let (g, z1) = (*self.gap.get(i)? as f64, *self.slope.get(i)? as f64);
        (g.is_finite() && z1.is_finite()).then_some((g, z1))
    }
}

/// The window tables of both sides of one wheelset geometry.
#[derive(Debug, Clone, PartialEq, bincode::Encode, bincode::Decode)]
pub struct GeometryTable {
    /// Hash of the inputs ([`super::cache::key`]).
    pub key: u64,
    /// Number of scan slices (the windows index them).
    pub slices: usize,
    /// Left (0) and right (1).
    pub sides: [SideTable; 2],
}

/// The wheel placement whose taping-line point of the wheel profile (the surface point at the
/// nominal radius under the axle) lies at (u, 0) in the rail's profile frame with the axle
/// rolled by φ in the (e_u, e_v) plane and no yaw relative to the rail.
pub fn placement_at(geo: &WheelsetGeometry, side: Side, rp: &RailPlacement, u: f64, roll: f64) -> WheelPlacement {
    let sg = side.sign();
    let r0 = geo.wheelset.nominal_radius;
    let d = geo.wheelset.taping_half_distance();
    let eu = rp.e_u();
    let ex = if rp.e_x().x >= 0.0 { rp.e_x() } else { -rp.e_x() };
    let a: Vector3<f64> = (eu * roll.cos() + rp.e_v() * roll.sin()) * sg;
    let up = ex.cross(&a);
    let rot = Matrix3::from_columns(&[ex, a, up]);
    let taping = rp.origin + eu * u + up * r0;
    WheelPlacement {
        centre: taping - a * (sg * d),
        rot,
        side,
        taping_half_distance: d,
        nominal_radius: r0,
    }
}

/// Inclusive runs of the slices whose gap is within `height` of the smallest.
fn runs(gaps: &[f64], height: f64) -> Vec<(u16, u16)> {
    let min = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut out = Vec::new();
    if !min.is_finite() {
        return out;
    }
    let mut start = None;
    for (k, &g) in gaps.iter().enumerate() {
        match (g <= min + height, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                out.push((s as u16, (k - 1) as u16));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s as u16, (gaps.len() - 1) as u16));
    }
    out
}

impl SideTable {
    fn build(geo: &WheelsetGeometry, wheel: &Profile, rail: &Profile, side: Side, samples: &[f64]) -> SideTable {
        let rp = *geo.rail_placement(side);
        // The grid is centred on the relative pose of the centred wheelset at its touching
        // height (the rail's inclination makes its relative roll −atan(cant)).
        let centred = geo.wheel_placement(
            &WheelsetPose {
                z: geo.z_centred(),
                ..WheelsetPose::default()
            },
            side,
        );
        let nominal = relative_pose(&centred, &rp);
        let (u0, roll0) = (nominal.u - U_RANGE, nominal.roll - ROLL_RANGE);
        let n_u = (2.0 * U_RANGE / U_STEP).round() as usize + 1;
        let n_roll = (2.0 * ROLL_RANGE / ROLL_STEP).round() as usize + 1;
        let mut windows = Vec::with_capacity(n_u * n_roll);
        let mut node_gaps = Vec::with_capacity(n_u * n_roll);
        for i in 0..n_u {
            let u = u0 + i as f64 * U_STEP;
            for j in 0..n_roll {
                let roll = roll0 + j as f64 * ROLL_STEP;
                let wp = placement_at(geo, side, &rp, u, roll);
                let slices = gap_slices(wheel, &wp, rail, &rp, samples);
                let gaps: Vec<f64> = slices.iter().map(|s| s.map_or(f64::INFINITY, |s| s.gap)).collect();
                let w = runs(&gaps, WINDOW_HEIGHT);
                // No window: an empty span (the node stores no slices).
                #[allow(clippy::reversed_empty_ranges)]
                let span = match (w.first(), w.last()) {
                    (Some(a), Some(b)) => {
                        (a.0 as usize).saturating_sub(SPAN_MARGIN)..=(b.1 as usize + SPAN_MARGIN).min(gaps.len() - 1)
                    }
                    _ => 1..=0,
                };
                let first = *span.start() as u16;
                let (mut gap, mut slope) = (Vec::new(), Vec::new());
                for sl in &slices[span] {
                    let z1 = sl.and_then(|sl| rail.eval(sl.u_rail)).map_or(f64::INFINITY, |e| e[1]);
                    gap.push(sl.map_or(f32::INFINITY, |sl| sl.gap as f32));
                    slope.push(z1 as f32);
                }
                node_gaps.push(NodeGaps { first, gap, slope });
                windows.push(w);
            }
        }
        SideTable {
            u0,
            du: U_STEP,
            n_u,
            roll0,
            droll: ROLL_STEP,
            n_roll,
            windows,
            gaps: node_gaps,
        }
    }
}

impl GeometryTable {
    /// Builds the tables of both sides on the (tabulated) profiles `wheel`, `rail` placed by `geo`.
    pub fn build(geo: &WheelsetGeometry, wheel: &Profile, rail: &Profile, key: u64) -> GeometryTable {
        let samples = coarse_slices(wheel);
        GeometryTable {
            key,
            slices: samples.len(),
            sides: [Side::Left, Side::Right].map(|side| SideTable::build(geo, wheel, rail, side, &samples)),
        }
    }
}
