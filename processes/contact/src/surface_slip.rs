//! The rigid slip of a patch's elements on the actual wheel and rail surfaces
//! (`contact.rigid_slip = "surface"`), as an offset to the contact plane's rigid slip.
//!
//! # Contract
//!
//! The boundary element tangential problem ([`crate::tangential`]) takes per element the rigid
//! slip (non-dimensional, divided by the rolling speed V) from the creepages of the contact
//! plane, w = (ξ − φ y, η + φ x̄) at the element's midpoint x̄ = x + dx/2 of the plane: the
//! velocity difference of wheel and rail material points *in the plane*. With
//! `rigid_slip = "surface"` it takes instead the velocity difference of the material points on
//! the actual surfaces. This module gives, for every element of a gap field, the difference
//! of the two (what [`crate::grid::GapField::slip_offset`] holds); it is zero for a flat patch
//! (both surfaces in the plane).
//!
//! # Equations (frame of the field: origin o, axes x, y, n; inertial vectors)
//!
//! For the element's plane point q = o + x̄ x + y y, the normal line q + t n meets the wheel at
//! t_w and the rail at t_r ([`crate::interpenetration`]); the deformed surface of two bodies of
//! one material lies midway, at h = (t_w + t_r)/2, so the material point is m = q + h n. The
//! local tangent plane there has the normal n_e ∝ n − (∂h/∂x) x − (∂h/∂y) y (central
//! differences of h over the neighbouring elements). With Δv(p) = v_w(p) − v_r(p) the rigid-body velocity
//! difference of wheel and rail at p (module [`crate::wheel_rail`]),
//!
//!   s = Δv(m) − n_e (n_e · Δv(m)),      w_surface = (s · x, s · y) / V,
//!   w_plane = (Δv(q) · x, Δv(q) · y) / V,   offset = w_surface − w_plane.
//!
//! The surface rigid slip carries what the plane's creepages cannot: the rolling radius that
//! varies across the patch (m lies at a different distance from the axle than q: the rolling
//! velocity ω × (m − q)) and the local inclination (n_e turns the spin's share of Δω and the
//! tangential plane). Elements whose normal line misses a surface, or with a gap above
//! `max_gap` (never in contact), get a zero offset.

use nalgebra::Vector3;

use crate::geometry::{RailPlacement, WheelPlacement};
use crate::grid::GapField;
use crate::interpenetration::{rail_intersection, wheel_intersection};
use crate::profile::Profile;

/// The surfaces of one wheel and its rail, placed.
pub struct Surfaces<'a> {
    pub wheel: &'a Profile,
    pub wp: &'a WheelPlacement,
    pub rail: &'a Profile,
    pub rp: &'a RailPlacement,
}

impl Surfaces<'_> {
    /// Mid-surface height h = (t_w + t_r)/2 along n over the plane point q.
    fn mid_height(&self, q: &Vector3<f64>, n: &Vector3<f64>) -> Option<f64> {
        let tw = wheel_intersection(self.wheel, self.wp, q, n)?;
        let tr = rail_intersection(self.rail, self.rp, q, n)?;
        Some(0.5 * (tw + tr))
    }
}

/// The offsets of every element of `field` (grid order): surface minus plane rigid slip, with
/// `dv(p)` the wheel-minus-rail rigid velocity at p and `speed` the rolling speed V. The mid
/// heights are found once per element centre (the height at the midpoint x̄ = x + dx/2 is the
/// mean with the downstream neighbour); the slopes are central differences of the neighbours
/// (one-sided at the edge of the grid).
pub fn slip_offsets(
    s: &Surfaces<'_>,
    field: &GapField,
    max_gap: f64,
    speed: f64,
    dv: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> Vec<[f64; 2]> {
    let g = field.grid;
    let f = field.frame;
    let n = g.len();
    let near = |i: usize| field.gap[i] < max_gap;
    // Mid heights at the element centres of the elements near contact and their neighbours.
    let mut h = vec![f64::NAN; n];
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let wanted = (iy.saturating_sub(1)..=(iy + 1).min(g.ny - 1))
                .any(|jy| (ix.saturating_sub(1)..=(ix + 1).min(g.nx - 1)).any(|jx| near(g.index(jx, jy))));
            if wanted {
                let (x, y) = g.centre(ix, iy);
                h[g.index(ix, iy)] = s.mid_height(&(f.origin + f.x * x + f.y * y), &f.n).unwrap_or(f64::NAN);
            }
        }
    }
    slip_offsets_from_heights(field, &h, max_gap, speed, dv)
}

/// [`slip_offsets`] from given mid heights h = (t_w + t_r)/2 of the element centres (grid
/// order, NaN where a surface is missed; e.g. [`crate::interpenetration::FieldStarts::mid_heights`]
/// of the field's own intersections, so that no surface is intersected again). Only the
/// heights of the elements near contact and of their neighbours are read.
pub fn slip_offsets_from_heights(
    field: &GapField,
    heights: &[f64],
    max_gap: f64,
    speed: f64,
    dv: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> Vec<[f64; 2]> {
    let g = field.grid;
    let f = field.frame;
    let n = g.len();
    let mut out = vec![[0.0; 2]; n];
    let near = |i: usize| field.gap[i] < max_gap;
    let h = |i: usize| heights.get(i).copied().filter(|v| v.is_finite());
    let at = |ix: isize, iy: isize| -> Option<f64> {
        if ix < 0 || iy < 0 || ix as usize >= g.nx || iy as usize >= g.ny {
            return None;
        }
        h(g.index(ix as usize, iy as usize))
    };
    // Central difference, one-sided where a neighbour is missing.
    let slope = |m: Option<f64>, c: f64, p: Option<f64>, d: f64| match (m, p) {
        (Some(m), Some(p)) => Some((p - m) / (2.0 * d)),
        (None, Some(p)) => Some((p - c) / d),
        (Some(m), None) => Some((c - m) / d),
        (None, None) => None,
    };
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let i = g.index(ix, iy);
            if !near(i) {
                continue;
            }
            let (jx, jy) = (ix as isize, iy as isize);
            let Some(hc) = at(jx, jy) else { continue };
            let (Some(hx), Some(hy)) = (
                slope(at(jx - 1, jy), hc, at(jx + 1, jy), g.dx),
                slope(at(jx, jy - 1), hc, at(jx, jy + 1), g.dy),
            ) else {
                continue;
            };
            let (x, y) = g.centre(ix, iy);
            let xb = x + 0.5 * g.dx;
            let q = f.origin + f.x * xb + f.y * y;
            // Height at the midpoint x̄: the mean with the downstream neighbour (or the slope).
            let hb = match at(jx + 1, jy) {
                Some(hn) => 0.5 * (hc + hn),
                None => hc + 0.5 * g.dx * hx,
            };
            let Some(ne) = (f.n - f.x * hx - f.y * hy).try_normalize(1e-12) else {
                continue;
            };
            let m = q + f.n * hb;
            let dm = dv(&m);
            let sv = dm - ne * ne.dot(&dm);
            let dq = dv(&q);
            out[i] = [
                (sv.dot(&f.x) - dq.dot(&f.x)) / speed,
                (sv.dot(&f.y) - dq.dot(&f.y)) / speed,
            ];
        }
    }
    out
}
