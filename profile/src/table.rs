//! A profile resampled on a uniform grid for O(1) evaluation: cubic Hermite interpolation of
//! the exact value and slope at the nodes (C¹; the second derivative is that of the cubic,
//! linear across a cell). The contact geometry evaluates the profiles a few thousand times per
//! wheel and step; the exact shapes search their pieces (or spline knots) on every call.
//!
//! Accuracy: per cell the interpolant is compared with the exact curve at the cell's quarter,
//! middle and three-quarter points; a cell where the difference exceeds the tolerance (a
//! vertical tangent, a kink of a measured profile) keeps the exact evaluation. On a smooth cell
//! the error is h⁴ max|v''''| / 384 (h the node spacing); across a junction of an arc and a
//! line (a jump Δ of v'') about h² Δ / 64.

use super::Shape;

/// The uniform-grid cubic Hermite form of a shape (all lengths in mm, as inside [`super::Profile`]).
#[derive(Debug, Clone)]
pub(super) struct Table {
    u0: f64,
    h: f64,
    /// Value and slope at the nodes u0 + k h.
    v: Vec<f64>,
    d: Vec<f64>,
    /// Cells evaluated by the exact shape.
    exact: Vec<bool>,
    inner: Box<Shape>,
    /// Number of cells that kept the exact evaluation.
    pub(super) exact_cells: usize,
}

impl Table {
    /// Resamples `inner` over [umin, umax] (mm) at about `step` mm; cells whose interpolation
    /// error exceeds `tol` mm keep the exact shape.
    pub(super) fn new(inner: Shape, umin: f64, umax: f64, step: f64, tol: f64) -> Table {
        let n = (((umax - umin) / step).ceil() as usize).max(1);
        let h = (umax - umin) / n as f64;
        let (mut v, mut d) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
        for k in 0..=n {
            let [a, b, _] = inner.eval_mm((umin + k as f64 * h).min(umax));
            v.push(a);
            d.push(b);
        }
        let mut t = Table {
            u0: umin,
            h,
            v,
            d,
            exact: vec![false; n],
            inner: Box::new(inner),
            exact_cells: 0,
        };
        for k in 0..n {
            let bad = [0.25, 0.5, 0.75].iter().any(|&f| {
                let u = umin + (k as f64 + f) * h;
                let e = t.inner.eval_mm(u)[0];
                let i = t.hermite(k, u)[0];
                !((e - i).abs() <= tol)
            }) || !(t.d[k].abs() < 1e3 && t.d[k + 1].abs() < 1e3);
            t.exact[k] = bad;
        }
        t.exact_cells = t.exact.iter().filter(|&&b| b).count();
        t
    }

    fn hermite(&self, k: usize, u: f64) -> [f64; 3] {
        let h = self.h;
        let t = (u - (self.u0 + k as f64 * h)) / h;
        let (p0, p1, m0, m1) = (self.v[k], self.v[k + 1], self.d[k] * h, self.d[k + 1] * h);
        let (t2, t3) = (t * t, t * t * t);
        let v =
            (2.0 * t3 - 3.0 * t2 + 1.0) * p0 + (t3 - 2.0 * t2 + t) * m0 + (-2.0 * t3 + 3.0 * t2) * p1 + (t3 - t2) * m1;
        let d1 = (6.0 * t2 - 6.0 * t) * p0
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (-6.0 * t2 + 6.0 * t) * p1
            + (3.0 * t2 - 2.0 * t) * m1;
        let d2 = (12.0 * t - 6.0) * p0 + (6.0 * t - 4.0) * m0 + (-12.0 * t + 6.0) * p1 + (6.0 * t - 2.0) * m1;
        [v, d1 / h, d2 / (h * h)]
    }

    /// Value, slope and second derivative at u (mm), u inside the domain.
    pub(super) fn eval_mm(&self, u: f64) -> [f64; 3] {
        let n = self.exact.len();
        let k = (((u - self.u0) / self.h) as usize).min(n - 1);
        if self.exact[k] {
            self.inner.eval_mm(u)
        } else {
            self.hermite(k, u)
        }
    }
}
