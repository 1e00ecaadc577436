//! The profile as a plane curve: exact arcs and lines, or a natural cubic spline through
//! points; evaluation of v, dv/du and d²v/du² (in mm inside, SI at the API).

use super::*;
use crate::table::Table;

/// One analytic piece of a curve, in mm: v(u) for u in [u0, u1].
#[derive(Debug, Clone)]
pub(super) enum Piece {
    /// v = Σ c_k u^k.
    Poly { u0: f64, u1: f64, c: Vec<f64> },
    /// v = cv + sign·sqrt(r² − (u − cu)²): sign +1 the upper half of the circle, −1 the lower.
    Arc {
        u0: f64,
        u1: f64,
        cu: f64,
        cv: f64,
        r: f64,
        sign: f64,
    },
}

impl Piece {
    fn range(&self) -> (f64, f64) {
        match self {
            Piece::Poly { u0, u1, .. } | Piece::Arc { u0, u1, .. } => (u0.min(*u1), u0.max(*u1)),
        }
    }
    /// Value, first and second derivative at u (mm).
    fn eval(&self, u: f64) -> [f64; 3] {
        match self {
            Piece::Poly { c, .. } => {
                let (mut v, mut d1, mut d2) = (0.0, 0.0, 0.0);
                // Horner for v, d1 and d2 together.
                for ck in c.iter().rev() {
                    d2 = d2 * u + 2.0 * d1;
                    d1 = d1 * u + v;
                    v = v * u + ck;
                }
                [v, d1, d2]
            }
            Piece::Arc { cu, cv, r, sign, .. } => {
                let du = u - cu;
                // Clamp at the end of a quarter circle (vertical tangent).
                let q = (r * r - du * du).max(1e-18);
                let sq = q.sqrt();
                [cv + sign * sq, -sign * du / sq, -sign * r * r / (q * sq)]
            }
        }
    }
}

/// Natural cubic spline through points (mm), u strictly increasing.
#[derive(Debug, Clone)]
pub(super) struct Spline {
    u: Vec<f64>,
    v: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl Spline {
    fn new(u: Vec<f64>, v: Vec<f64>) -> Spline {
        let n = u.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            // Tridiagonal system for the interior second derivatives (Thomas algorithm).
            let mut cp = vec![0.0; n];
            let mut dp = vec![0.0; n];
            for i in 1..n - 1 {
                let h0 = u[i] - u[i - 1];
                let h1 = u[i + 1] - u[i];
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let c = h1 / 6.0;
                let d = (v[i + 1] - v[i]) / h1 - (v[i] - v[i - 1]) / h0;
                let denom = b - a * cp[i - 1];
                cp[i] = c / denom;
                dp[i] = (d - a * dp[i - 1]) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = dp[i] - cp[i] * m[i + 1];
            }
        }
        Spline { u, v, m }
    }
    fn eval(&self, x: f64) -> [f64; 3] {
        let n = self.u.len();
        let i = match self.u.partition_point(|&ui| ui <= x) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        };
        let h = self.u[i + 1] - self.u[i];
        let a = (self.u[i + 1] - x) / h;
        let b = (x - self.u[i]) / h;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let v = a * self.v[i] + b * self.v[i + 1] + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d1 = (self.v[i + 1] - self.v[i]) / h + (-(3.0 * a * a - 1.0) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let d2 = a * m0 + b * m1;
        [v, d1, d2]
    }
}

impl Profile {
    /// Domain [u_min, u_max], m.
    pub fn domain(&self) -> (f64, f64) {
        (self.umin * 1e-3, self.umax * 1e-3)
    }

    /// Value, slope dv/du and second derivative at u (all SI: m, 1, 1/m); None outside the
    /// domain.
    pub fn eval(&self, u: f64) -> Option<[f64; 3]> {
        let umm = u * 1e3;
        if !(umm >= self.umin && umm <= self.umax) {
            return None;
        }
        let [v, d1, d2] = self.eval_mm(umm);
        Some([v * 1e-3, d1, d2 * 1e3])
    }

    /// Value at u, m; None outside the domain.
    pub fn value(&self, u: f64) -> Option<f64> {
        self.eval(u).map(|e| e[0])
    }

    pub(super) fn eval_mm(&self, u: f64) -> [f64; 3] {
        self.shape.eval_mm(u)
    }

    /// This profile resampled on a uniform grid of about `step` m for O(1) evaluation (cubic
    /// Hermite of the exact value and slope at the nodes, module `table`); cells whose
    /// interpolation error exceeds `tol` m keep the exact evaluation. Same name, kind and domain.
    pub fn tabulated(&self, step: f64, tol: f64) -> Profile {
        let table = Table::new(self.shape.clone(), self.umin, self.umax, step * 1e3, tol * 1e3);
        Profile {
            shape: Shape::Table(Box::new(table)),
            ..self.clone()
        }
    }

    /// Cells of a [`Profile::tabulated`] profile that keep the exact evaluation (0 otherwise).
    pub fn exact_cells(&self) -> usize {
        match &self.shape {
            Shape::Table(t) => t.exact_cells,
            _ => 0,
        }
    }

    /// Points (u, v) in m, spaced about `step` m along u.
    pub fn sample(&self, step: f64) -> Vec<(f64, f64)> {
        let (a, b) = self.domain();
        let n = (((b - a) / step).ceil() as usize).max(1);
        (0..=n)
            .filter_map(|i| {
                let u = a + (b - a) * i as f64 / n as f64;
                self.value(u.clamp(a, b)).map(|v| (u, v))
            })
            .collect()
    }

    pub(super) fn from_pieces(name: &str, kind: ProfileKind, mut pieces: Vec<Piece>) -> Profile {
        pieces.sort_by(|a, b| a.range().0.total_cmp(&b.range().0));
        let umin = pieces.iter().map(|p| p.range().0).fold(f64::INFINITY, f64::min);
        let umax = pieces.iter().map(|p| p.range().1).fold(f64::NEG_INFINITY, f64::max);
        Profile {
            name: name.to_string(),
            kind,
            cant_in_data: 0.0,
            comment: String::new(),
            shape: Shape::Pieces(pieces),
            umin,
            umax,
        }
    }

    /// A profile from points (u, v) in m, interpolated by a natural cubic spline. u must be
    /// strictly monotonic (either direction).
    pub fn from_points(name: &str, kind: ProfileKind, points: &[(f64, f64)]) -> Result<Profile, ProfileError> {
        let shape_err = |problem: String| ProfileError::Shape {
            name: name.to_string(),
            problem,
        };
        if points.len() < 3 {
            return Err(shape_err(format!("{} points, need at least 3", points.len())));
        }
        let mut pts: Vec<(f64, f64)> = points.iter().map(|&(u, v)| (u * 1e3, v * 1e3)).collect();
        if pts[0].0 > pts[pts.len() - 1].0 {
            pts.reverse();
        }
        for (i, w) in pts.windows(2).enumerate() {
            if !(w[1].0 > w[0].0) {
                return Err(shape_err(format!(
                    "lateral coordinate not increasing at point {}",
                    i + 2
                )));
            }
        }
        let umin = pts[0].0;
        let umax = pts[pts.len() - 1].0;
        let (u, v): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        Ok(Profile {
            name: name.to_string(),
            kind,
            cant_in_data: 0.0,
            comment: String::new(),
            shape: Shape::Spline(Spline::new(u, v)),
            umin,
            umax,
        })
    }
}

impl Shape {
    pub(super) fn eval_mm(&self, u: f64) -> [f64; 3] {
        match self {
            Shape::Table(t) => t.eval_mm(u),
            Shape::Spline(sp) => sp.eval(u),
            Shape::Pieces(pieces) => {
                // Pieces are sorted by u; pick the first whose range contains u.
                let mut best = &pieces[0];
                for p in pieces {
                    let (a, b) = p.range();
                    if u >= a && u <= b {
                        best = p;
                        break;
                    }
                    if u > b {
                        best = p;
                    }
                }
                best.eval(u)
            }
        }
    }
}
