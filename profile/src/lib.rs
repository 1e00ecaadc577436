//! Wheel and rail profiles as smooth plane curves v(u) with exact first and second
//! derivatives: the built-in S1002 wheel (EN 13715) and 60E1 rail (EN 13674-1), readers for
//! SIMPACK `.prw`/`.prr` files and for plain two-column files in mm, and the characteristic
//! dimensions (flange height and thickness, head width).
//!
//! Coordinates (docs/architecture.md, "Conventions"), SI at the API (m):
//! - **wheel**: u = s, the lateral coordinate along the axle, 0 at the taping line (70 mm from
//!   the flange back, so the flange back is at s = −0.070 m), positive toward the field side;
//!   v = f, positive downward = radius increase: the wheel radius at s is r0 + f(s).
//! - **rail**: u = lateral coordinate, positive toward the field side (gauge side negative);
//!   v = z, up; origin at the top of the head. Cant is applied by the track geometry; a profile
//!   whose data are already canted carries that cant in [`Profile::cant_in_data`].
//!
//! The published definitions are in mm and are evaluated in mm inside this module only.

// `!(a > b)` is meant: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

/// Errors of profile construction and reading. File errors name the file and, where there is
/// one, the line.
#[derive(Debug, Error)]
pub enum ProfileError {
    #[error("{file}: cannot read")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}: {problem}")]
    Line {
        file: PathBuf,
        line: usize,
        problem: String,
    },
    #[error("{file}: {problem}")]
    File { file: PathBuf, problem: String },
    #[error("profile {name}: {problem}")]
    Shape { name: String, problem: String },
    #[error(
        "{file}: a two-column profile file does not say whether it is a wheel or a rail \
         (extensions .wheel/.whe or .rail/.rai do)"
    )]
    KindUnknown { file: PathBuf },
    #[error(
        "profile '{name}': no such file, and no built-in profile of that name (built in: s1002 wheel; 60e1, uic60 rail)"
    )]
    Unknown { name: String },
}

/// The built-in profiles by name (lower case) and kind.
pub const BUILT_IN: [(&str, ProfileKind); 3] = [
    ("s1002", ProfileKind::Wheel),
    ("60e1", ProfileKind::Rail),
    ("uic60", ProfileKind::Rail),
];

/// Wheel or rail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProfileKind {
    Wheel,
    Rail,
}

impl fmt::Display for ProfileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProfileKind::Wheel => write!(f, "wheel"),
            ProfileKind::Rail => write!(f, "rail"),
        }
    }
}

/// Lateral position of the flange back in wheel profile coordinates, m: the taping line is
/// 70 mm from the flange back (EN 13715 S1002 definition).
pub const FLANGE_BACK_S: f64 = -0.070;

#[derive(Debug, Clone)]
enum Shape {
    Pieces(Vec<Piece>),
    Spline(Spline),
    /// A uniform-grid resampling of another shape ([`Profile::tabulated`]).
    Table(Box<table::Table>),
}

/// A wheel or rail profile: a smooth curve v(u) over [u_min, u_max] (see the module doc for the
/// meaning of u and v).
#[derive(Debug, Clone)]
pub struct Profile {
    pub name: String,
    pub kind: ProfileKind,
    /// Rail cant already contained in the data, rad (0 for an upright profile). The track
    /// geometry rotates the rail by (track cant − this).
    pub cant_in_data: f64,
    /// Free text from the file (a SIMPACK `comment`), empty for built-in profiles.
    pub comment: String,
    shape: Shape,
    /// Domain in mm.
    umin: f64,
    umax: f64,
}

mod builtin;
mod curve;
mod dimensions;
mod readers;
mod table;

use curve::{Piece, Spline};

/// Golden-section minimisation of a unimodal f on [a, b].
pub fn golden_min(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    let g = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while (b - a).abs() > tol {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}
