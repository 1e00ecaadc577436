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
    /// 1 / node spacing, 1/mm.
    inv_h: f64,
    /// Per cell k the cubic c0 + c1 t + c2 t² + c3 t³ in t = (u − u0)/h − k ∈ [0, 1]: the
    /// Hermite interpolant of the exact value and slope at its two nodes.
    coef: Vec<[f64; 4]>,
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
        let coef = (0..n)
            .map(|k| {
                let (p0, p1, m0, m1) = (v[k], v[k + 1], d[k] * h, d[k + 1] * h);
                [p0, m0, 3.0 * (p1 - p0) - 2.0 * m0 - m1, 2.0 * (p0 - p1) + m0 + m1]
            })
            .collect();
        let mut t = Table {
            u0: umin,
            inv_h: 1.0 / h,
            coef,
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
            }) || !(d[k].abs() < 1e3 && d[k + 1].abs() < 1e3);
            t.exact[k] = bad;
        }
        t.exact_cells = t.exact.iter().filter(|&&b| b).count();
        t
    }

    fn hermite(&self, k: usize, u: f64) -> [f64; 3] {
        let t = (u - self.u0) * self.inv_h - k as f64;
        let [c0, c1, c2, c3] = self.coef[k];
        let v = c0 + t * (c1 + t * (c2 + t * c3));
        let d1 = c1 + t * (2.0 * c2 + t * (3.0 * c3));
        let d2 = 2.0 * c2 + t * (6.0 * c3);
        [v, d1 * self.inv_h, d2 * (self.inv_h * self.inv_h)]
    }

    /// Value, slope and second derivative at u (mm), u inside the domain.
    pub(super) fn eval_mm(&self, u: f64) -> [f64; 3] {
        let n = self.exact.len();
        let k = (((u - self.u0) * self.inv_h) as usize).min(n - 1);
        if self.exact[k] {
            self.inner.eval_mm(u)
        } else {
            self.hermite(k, u)
        }
    }
}
