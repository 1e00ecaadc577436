//! railcosim-contact: wheel–rail contact models of one wheel.
//!
//! - [`grid`]: uniform grids in the contact plane and the undeformed gap (geometry → BEM);
//! - [`influence`]: Boussinesq–Cerruti influence coefficients (constant / bilinear elements);
//! - [`fftconv`]: Toeplitz matrix–vector products by FFT;
//! - [`normal`]: the normal contact problem (Gauss–Seidel baseline, FFT + constrained CG);
//! - [`tangential`]: steady-rolling tangential problem, slip, frictional power;
//! - [`error`]: the errors of the contact solvers;
//! - [`bem`]: the boundary element contact of one patch (normal + tangential, warm starts);
//! - [`hertz`]: Hertz ellipse and Kalker's linear creep coefficients;
//! - [`fastsim`]: Kalker's FASTSIM on the Hertz ellipse;
//! - [`linear`]: linear Kalker creep forces for conical wheels (Wickens' single wheelset);
//! - [`null`]: zero forces, for measuring the protocol alone;
//! - [`profile`]: S1002 and 60E1 profiles and profile file readers;
//! - [`geometry`]: rigid wheelset-on-track contact geometry (roll, contact points, Δr);
//! - [`geometry_table`]: contact geometry tables (scan windows in the relative pose, tabulated
//!   profiles; bincode cache) for the FASTSIM model's regions;
//! - [`interpenetration`]: the undeformed gap field of a patch from the 3-D surfaces;
//! - [`regions`]: the interpenetration regions of a wheel on its rail (patches continuous in the pose);
//! - [`surface_slip`]: the rigid slip on the actual surfaces (`rigid_slip = "surface"`);
//! - [`conicity`]: equivalent conicity after EN 15302;
//! - [`standin`]: a cone-and-flange knife-edge contact with Hertzian normal force and saturated
//!   linear creep (tests and first runs of the coach);
//! - [`wheel_rail`]: the contact of one wheel from the exchanged kinematics (geometry + BEM or
//!   Hertz/FASTSIM per patch);
//! - [`model`]: the scenario's `[contact]` section and the model behind the contact process.

// `!(x > 0.0)` is deliberate throughout: it refuses NaN together with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bem;
pub mod conicity;
pub mod creep_coefficients;
pub mod error;
pub mod fastsim;
pub mod fftconv;
pub mod geometry;
pub mod geometry_table;
pub mod grid;
pub mod hertz;
pub mod influence;
pub mod interpenetration;
pub mod linear;
pub mod model;
pub mod normal;
pub mod null;
pub mod process;
/// The profiles live in their own crate (the flexible wheelset and rail use them too).
pub use railcosim_profile as profile;
pub mod regions;
pub mod standin;
pub mod surface_slip;
pub mod tangential;
pub mod wheel_rail;
