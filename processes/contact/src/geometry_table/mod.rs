//! Contact geometry tables for the FASTSIM wheel–rail model: built once per profile pair,
//! gauge, back-to-back distance, nominal radius and cant, cached as a bincode file keyed by a
//! hash of those inputs ([`cache`]), looked up at run time ([`lookup`]).
//!
//! # What the FASTSIM model needs, and what is tabulated
//!
//! The FASTSIM patches are built on the interpenetration regions of the wheel over its rail
//! ([`crate::regions`]): the vertical gap g_k of the wheel slices s_k (a fixed grid of the wheel
//! profile), minimised over the angle about the axle. Per slice, given the pose, that gap costs
//! one wheel and a few rail evaluations; what makes the on-line geometry slow is (1) scanning
//! the whole wheel profile (≈ 280 slices at 0.5 mm, [`crate::regions::COARSE_STEP`]) to find the
//! few tens of millimetres where the wheel can touch, and (2) the profile evaluations
//! themselves (a search of the profile's analytic pieces on every call). The tables remove
//! both:
//!
//! 1. **Windows in the relative pose** ([`build`]): for the wheel section relative to its rail
//!    at zero yaw — the lateral shift u_t of the taping-line point of the wheel profile (the
//!    surface point at the nominal radius under the axle) along the rail's e_u and the roll φ
//!    of the axle in the rail's (e_u, e_v) plane — the runs of scan slices whose rigid gap
//!    lies within [`WINDOW_HEIGHT`] of the smallest (all contact points, tread and flange, and
//!    the slices between them when they are close), on a grid of [`U_STEP`] × [`ROLL_STEP`]
//!    centred on the centred wheelset at its touching height. (The surface point, not the axle
//!    point: a roll step moves the surface under the axle by r0 dφ ≈ 0.9 mm across the rail,
//!    but the slices' offsets from the surface point only by their lever, a tenth of that.)
//!    The vertical position needs no table dimension: it shifts every slice's vertical gap by
//!    the same amount (exact, yaw included: the minimisation over the angle does not depend on
//!    it). Yaw is not a dimension either: it lowers a slice's gap by about r tan²γ ψ² / 2
//!    (≤ 0.1 mm on the flange at 7 mrad), far inside the window height, and the gaps inside
//!    the window are evaluated at the actual pose, yaw included. The tabulated pose is that of
//!    the rim section relative to the rail (from the `WheelPlacement`, whatever placed it:
//!    frame A of a rigid wheelset or the deformed rim section of a flexible one).
//! 2. **Tabulated gaps and their bounds** ([`build::NodeGaps`], [`lookup`]): per node, over
//!    the span of its window runs (± [`build::SPAN_MARGIN`] slices), every slice's rigid gap
//!    (taping-line point at v = 0) and the rail slope under it, f32. At run time a slice's gap
//!    is predicted by bilinear interpolation plus the actual height v of the taping-line point,
//!    less a bound of the interpolation error (from the spread of the rail slope at the four
//!    nodes) and of the yaw's effect (the lowest point of a yawed slice lies lower by about
//!    r z'² ψ² / 2): a lower bound of its exact gap ([`lookup`] derives it;
//!    `tests/geometry_table.rs` checks it on 1440 poses). The scan ([`crate::regions::regions_bounded`])
//!    evaluates exactly only the slices whose bound does not clear the refinement threshold
//!    (and the other ends of the refined cells, and the window edges whose bound does not clear
//!    [`EDGE_GAP`]); the others lie above the threshold, where the window scan uses them only
//!    to leave their cells unrefined, so the regions are the same.
//! 3. **Profiles on a uniform grid** ([`crate::profile::Profile::tabulated`], [`PROFILE_STEP`]):
//!    O(1) cubic Hermite evaluation of the exact value and slope, exact evaluation kept where
//!    the interpolation error exceeds [`PROFILE_TOLERANCE`].
//!
//! At run time ([`lookup`]) the union of the windows of the four table nodes around the pose
//! (widened by one slice) is scanned as the on-line geometry scans the whole profile (same
//! slices, same refinement, same regions; the slices the bounds prove clear are not evaluated); a window whose edge slice comes within
//! [`crate::geometry_table::EDGE_GAP`] of the rail, a pose outside the table (|u_t| or |φ|
//! beyond the grid, |ψ| > [`MAX_YAW`]) or a missing slice falls back to the on-line scan. So the
//! regions are those of the on-line geometry on the tabulated profiles; the remaining
//! difference is the profiles' interpolation error (measured in the tests of
//! `tests/geometry_table.rs` and in docs/geometry-tables.md: FASTSIM forces within 2e-7
//! relative along a hunting cycle).
//!
//! Everything downstream of the regions (the ellipse's curvatures from the exact normal gap,
//! Hertz, FASTSIM) is unchanged and runs on the tabulated profiles.

pub mod build;
pub mod cache;
pub mod error;
pub mod lookup;

pub use build::{GeometryTable, SideTable};
pub use error::TableError;
pub use lookup::{RelativePose, TableGeometry, relative_pose};

/// Node spacing of the lateral shift, m.
pub const U_STEP: f64 = 0.2e-3;
/// Half range of the lateral shift of the taping-line point relative to the rail, m.
pub const U_RANGE: f64 = 20e-3;
/// Node spacing of the roll, rad.
pub const ROLL_STEP: f64 = 2e-3;
/// Half range of the relative roll, rad.
pub const ROLL_RANGE: f64 = 30e-3;
/// Largest |yaw| of the wheel relative to the rail served from the table, rad.
pub const MAX_YAW: f64 = 20e-3;
/// A window holds the slices whose rigid gap is within this of the smallest, m.
pub const WINDOW_HEIGHT: f64 = 1.0e-3;
/// A window whose edge slice has a gap below this at run time falls back to the on-line scan, m.
pub const EDGE_GAP: f64 = 0.3e-3;
/// Node spacing of the tabulated profiles, m.
pub const PROFILE_STEP: f64 = 0.02e-3;
/// Largest interpolation error of a tabulated profile cell, m (else the cell stays exact).
pub const PROFILE_TOLERANCE: f64 = 1e-9;
