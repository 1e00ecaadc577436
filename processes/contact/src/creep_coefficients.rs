//! Kalker's linear creep coefficients of any patch, measured with the BEM.
//!
//! Contract: for a gap field and a normal load, three steady-rolling solves with one small
//! creepage each (ξ = ε, η = ε, φ = ε / c, ε = 1e-6: far from saturation, every element in
//! adhesion) give the coefficients of Kalker's linear theory referred to the length scale c
//! (for a Hertzian patch c = √(ab)):
//!
//! ```text
//! Fx = −G c² C11 ξ,   Fy = −G c² (C22 η + c C23 φ),   Mz = G c³ (C32 η − c C33 φ)
//! ```
//!
//! in the contact frame of [`crate::grid`]. Kalker's table gives one value for C23 and C32
//! (reciprocity); both are measured so that the solver's symmetry can be checked. Patches that
//! are not Hertzian have no table: this is how their coefficients are obtained.

use crate::bem::{BemContact, PatchSolution};
use crate::error::ContactError;
use crate::grid::GapField;
use crate::normal::NormalSpec;
use crate::tangential::Creepage;

/// The creepage of each probing solve.
const EPSILON: f64 = 1e-6;

/// Kalker's coefficients of one patch and whether the probes stayed in full adhesion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepCoefficients {
    pub c11: f64,
    pub c22: f64,
    /// Lateral force from spin.
    pub c23: f64,
    /// Spin moment from lateral creep.
    pub c32: f64,
    pub c33: f64,
    /// Slipping elements summed over the three probes (0 for a valid linear measurement).
    pub n_slip: usize,
}

impl CreepCoefficients {
    /// Measures the coefficients of the patch of `gap` under `normal`, referred to `c` (m), at
    /// rolling speed `speed` (m/s) and friction coefficient `mu`.
    pub fn measure(
        bem: &mut BemContact,
        gap: &GapField,
        normal: NormalSpec,
        c: f64,
        speed: f64,
        mu: f64,
    ) -> Result<Self, ContactError> {
        let mut run =
            |creep: Creepage| -> Result<PatchSolution, ContactError> { bem.solve(gap, normal, creep, speed, mu) };
        let sx = run(Creepage {
            xi: EPSILON,
            ..Default::default()
        })?;
        let sy = run(Creepage {
            eta: EPSILON,
            ..Default::default()
        })?;
        let phi = EPSILON / c;
        let sp = run(Creepage {
            phi,
            ..Default::default()
        })?;
        let gcc = bem.settings.shear_modulus * c * c;
        Ok(CreepCoefficients {
            c11: -sx.fx / (gcc * EPSILON),
            c22: -sy.fy / (gcc * EPSILON),
            c23: -sp.fy / (gcc * c * phi),
            c32: sy.mz / (gcc * c * EPSILON),
            c33: -sp.mz / (gcc * c * c * phi),
            n_slip: sx.n_slip + sy.n_slip + sp.n_slip,
        })
    }
}
