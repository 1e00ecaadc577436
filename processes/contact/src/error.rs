//! Errors of the contact solvers (BEM normal and tangential, Hertz, FASTSIM), in a module of
//! their own so that every solver imports them from here and no solver imports another.

/// Errors of the contact solvers.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ContactError {
    #[error("bad contact input: {0}")]
    BadInput(String),
    /// Every model refuses a rolling speed that is not positive (creepages divide by it).
    #[error("the {model} contact model needs a forward speed > 0 m/s, got {speed}")]
    NoSpeed { model: &'static str, speed: f64 },
    #[error(
        "grid too small for the contact patch: pressure reaches the grid edge along {axis} \
         (grid half-width {grid_half_mm:.3} mm, {n} elements); enlarge the grid along {axis} by at least \
         {short_mm:.3} mm ({short_elements} elements per side) and retry"
    )]
    GridTooSmall {
        axis: &'static str,
        grid_half_mm: f64,
        n: usize,
        short_mm: f64,
        short_elements: usize,
    },
    #[error("{solver} did not converge: relative residual {residual:.3e} after {iterations} iterations")]
    NotConverged {
        solver: &'static str,
        iterations: usize,
        residual: f64,
    },
}

/// The refusal every contact model shares: a rolling speed that is not positive (or NaN).
pub fn check_speed(model: &'static str, speed: f64) -> Result<(), ContactError> {
    if speed > 0.0 {
        Ok(())
    } else {
        Err(ContactError::NoSpeed { model, speed })
    }
}

/// Errors of one wheel–rail solve ([`crate::wheel_rail`]): a solver's or the geometry's, and
/// the contact they happened at.
#[derive(Debug, thiserror::Error)]
pub enum PatchError {
    #[error(transparent)]
    Solver(#[from] ContactError),
    #[error(transparent)]
    Geometry(#[from] crate::geometry::GeometryError),
    #[error("contact {contact}: {source}")]
    AtContact { contact: u8, source: Box<PatchError> },
}
