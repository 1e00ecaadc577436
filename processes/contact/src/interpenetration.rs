//! The undeformed gap (and interpenetration δ = −gap) between a wheel and a rail on a uniform
//! grid in a patch's contact plane, computed from the 3-D surfaces: the wheel is the surface
//! of revolution of its profile about the axle of its pose, the rail its profile extruded
//! along the rail's axis. Any wheel and rail poses are accepted (the rigid ones of
//! [`crate::geometry`], or the deformed rim and rail-head poses of the vehicle and track).
//!
//! Frame: the [`ContactFrame`] of [`crate::grid`]: origin on the rail surface at the patch's
//! reference point, n the rail's outward normal there (rail → wheel), x the wheel's rolling
//! direction (A's x axis) projected on the contact plane, y = n × x. The gap at an element
//! centre q is measured along n: gap = t_wheel − t_rail where q + t n meets the wheel and the
//! rail surfaces (each found by Newton: from t = 0, the neighbour's value along a row, or the
//! patch's former field at the same place, stopped at the same tolerance from any start). With yaw the wheel surface is not
//! symmetric about x = 0, so the gap minimum moves along x (ahead of the axle on a flange).

// `!(a > b)` is meant: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::Vector3;

use crate::geometry::{
    ContactPoint, GeometryError, RailPlacement, Side, WheelPlacement, WheelsetGeometry, WheelsetPose,
    contact_points_between,
};
use crate::grid::{ContactFrame, GapField, Grid};
use crate::profile::Profile;

/// Gap value (m) written where the normal line misses a profile (beyond its lateral ends).
pub const NO_SURFACE_GAP: f64 = 1.0;

/// How a potential contact area is sized.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchOptions {
    /// Element size (square elements), m. 0.75 mm by default (the spacing of Kaiser 2012).
    pub da: f64,
    /// The potential contact area holds every element whose gap is below this, m.
    pub max_gap: f64,
    /// Elements added around that area on each side.
    pub margin: usize,
    /// Largest half size of the area along x or y, m.
    pub max_half_size: f64,
    /// Offset of the element centres from the frame origin along x and y, m (0: an element
    /// centred on the reference point; da/2 moves the grid by half an element, a check that
    /// the result does not depend on where the grid happens to lie).
    pub grid_offset: (f64, f64),
}

impl Default for PatchOptions {
    fn default() -> Self {
        PatchOptions {
            da: 0.75e-3,
            max_gap: 0.1e-3,
            margin: 2,
            max_half_size: 0.04,
            grid_offset: (0.0, 0.0),
        }
    }
}

/// Parameter t at which q + t n meets the rail surface.
pub fn rail_intersection(rail: &Profile, rp: &RailPlacement, q: &Vector3<f64>, n: &Vector3<f64>) -> Option<f64> {
    rail_hit(rail, rp, q, n, 0.0)
}

/// Newton iterations accept a step this small (m) as converged; after the iteration limit a
/// last step below `LOOSE` is still accepted (round-off can keep the step above `TIGHT`).
const TIGHT: f64 = 1e-14;
const LOOSE: f64 = 1e-11;

/// Newton also stops after a step dt whose predicted remaining error, the quadratic
/// convergence term |f''/(2 f')| dt² taken with a safety factor [`NEWTON_SAFETY`], is below
/// this (m), for steps below [`NEWTON_QUADRATIC_STEP`]: the iterate is then as close to the
/// root as the `TIGHT` test leaves it (round-off of the surface coordinates, ≈ 1e-16 m), one
/// evaluation earlier.
const NEWTON_ERROR: f64 = 1e-15;
const NEWTON_SAFETY: f64 = 50.0;
const NEWTON_QUADRATIC_STEP: f64 = 1e-7;

/// A Newton start from the last field's intersection at the same place is kept only if its
/// first step is below this (m); otherwise the element starts as before from its neighbour (or
/// t = 0), so that a stale start cannot pick another root.
const WARM_FIRST_STEP: f64 = 1e-6;

/// Whether the Newton step `dt` of a function with derivatives `fp`, `fpp` leaves an error
/// below [`NEWTON_ERROR`].
#[inline]
fn converged_quadratically(dt: f64, fp: f64, fpp: f64) -> bool {
    dt.abs() < NEWTON_QUADRATIC_STEP && 0.5 * NEWTON_SAFETY * (fpp / fp).abs() * dt * dt < NEWTON_ERROR
}

fn rail_hit(rail: &Profile, rp: &RailPlacement, q: &Vector3<f64>, n: &Vector3<f64>, t0: f64) -> Option<f64> {
    rail_newton(rail, rp, q, n, t0, f64::INFINITY)
}

/// Newton on the rail's height along q + t n from `t0`; None also where the first step
/// exceeds `first_step` m.
fn rail_newton(
    rail: &Profile,
    rp: &RailPlacement,
    q: &Vector3<f64>,
    n: &Vector3<f64>,
    t0: f64,
    first_step: f64,
) -> Option<f64> {
    let (eu, ev) = (rp.e_u(), rp.e_v());
    let (u0, w0) = rp.to_profile(q);
    rail_newton_at(rail, u0, w0, eu.dot(n), ev.dot(n), t0, first_step)
}

/// [`rail_newton`] for the line through the profile point (u0, w0) with the direction
/// (du, dw) in the rail's profile plane.
#[inline]
fn rail_newton_at(rail: &Profile, u0: f64, w0: f64, du: f64, dw: f64, t0: f64, first_step: f64) -> Option<f64> {
    let mut t = t0;
    let mut last = f64::INFINITY;
    for k in 0..50 {
        let u = u0 + t * du;
        let [z, z1, z2] = rail.eval(u)?;
        let f = w0 + t * dw - z;
        let fp = dw - z1 * du;
        if fp.abs() < 1e-12 {
            return None;
        }
        let dt = f / fp;
        if k == 0 && !(dt.abs() <= first_step) {
            return None;
        }
        t -= dt;
        last = dt.abs();
        if last < TIGHT {
            break;
        }
        if converged_quadratically(dt, fp, z2 * du * du) {
            last = 0.0;
            break;
        }
    }
    (last < LOOSE).then_some(t).filter(|&t| in_domain(rail, u0 + t * du))
}

/// Whether `u` is in the domain of `profile` (where [`Profile::eval`] is `Some`), without
/// evaluating it.
#[inline]
fn in_domain(profile: &Profile, u: f64) -> bool {
    let (lo, hi) = profile.domain();
    u >= lo && u <= hi
}

/// Parameter t at which q + t n meets the wheel surface (the part below the axle).
pub fn wheel_intersection(wheel: &Profile, wp: &WheelPlacement, q: &Vector3<f64>, n: &Vector3<f64>) -> Option<f64> {
    wheel_hit(wheel, wp, q, n, 0.0)
}

fn wheel_hit(wheel: &Profile, wp: &WheelPlacement, q: &Vector3<f64>, n: &Vector3<f64>, t0: f64) -> Option<f64> {
    wheel_newton(wheel, wp, q, n, t0, f64::INFINITY)
}

/// Newton on the wheel's radius along q + t n from `t0` (g = ρ − r(s), ρ the distance from
/// the axle, s the profile coordinate); None also where the first step exceeds `first_step` m.
fn wheel_newton(
    wheel: &Profile,
    wp: &WheelPlacement,
    q: &Vector3<f64>,
    n: &Vector3<f64>,
    t0: f64,
    first_step: f64,
) -> Option<f64> {
    let a = wp.rot.transpose() * (q - wp.centre);
    let d = wp.rot.transpose() * n;
    wheel_newton_at(wheel, wp, &a, &d, t0, first_step)
}

/// [`wheel_newton`] for the line a + t d in the wheel's frame A.
#[inline]
fn wheel_newton_at(
    wheel: &Profile,
    wp: &WheelPlacement,
    a: &Vector3<f64>,
    d: &Vector3<f64>,
    t0: f64,
    first_step: f64,
) -> Option<f64> {
    let sg = wp.side.sign();
    let mut t = t0;
    let mut last = f64::INFINITY;
    for k in 0..50 {
        let w = a + d * t;
        let s = wp.profile_s(w.y);
        let [f, f1, f2] = wheel.eval(s)?;
        let rho = (w.x * w.x + w.z * w.z).sqrt();
        if !(rho > 0.0) || w.z >= 0.0 {
            return None;
        }
        let g = rho - (wp.nominal_radius + f);
        let rho_t = (w.x * d.x + w.z * d.z) / rho;
        let gp = rho_t - f1 * sg * d.y;
        if gp.abs() < 1e-12 {
            return None;
        }
        let dt = g / gp;
        if k == 0 && !(dt.abs() <= first_step) {
            return None;
        }
        t -= dt;
        last = dt.abs();
        if last < TIGHT {
            break;
        }
        // g'' = (d_x² + d_z² − ρ'²)/ρ − f'' d_y² (ds/dt = ±d_y).
        let gpp = (d.x * d.x + d.z * d.z - rho_t * rho_t) / rho - f2 * d.y * d.y;
        if converged_quadratically(dt, gp, gpp) {
            last = 0.0;
            break;
        }
    }
    let w = a + d * t;
    (last < LOOSE && w.z < 0.0)
        .then_some(t)
        .filter(|_| in_domain(wheel, wp.profile_s(w.y)))
}

/// Normal gap at q along n, m; None where the line misses a surface.
pub fn gap_at(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    q: &Vector3<f64>,
    n: &Vector3<f64>,
) -> Option<f64> {
    Some(wheel_intersection(wheel, wp, q, n)? - rail_intersection(rail, rp, q, n)?)
}

/// Contact frame at a point of the rail surface with rail coordinate `u_rail`: n the rail
/// normal, x the wheel's rolling direction projected on the plane.
pub fn contact_frame(
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    origin: Vector3<f64>,
    u_rail: f64,
) -> Option<ContactFrame> {
    let n = rp.normal(rail, u_rail)?;
    let ax: Vector3<f64> = wp.rot.column(0).into();
    let x = (ax - n * ax.dot(&n)).try_normalize(1e-12)?;
    let y = n.cross(&x);
    Some(ContactFrame { origin, x, y, n })
}

/// The intersection parameters t_w, t_r (m along the frame normal from the element centre; NaN
/// where the normal line misses a surface) of every element of a gap field, with its frame and
/// grid: the mid-surface heights of [`crate::surface_slip`] and the Newton starts of the next
/// field of the same patch (`*_from` functions).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldStarts {
    pub frame: ContactFrame,
    pub grid: Grid,
    pub tw: Vec<f64>,
    pub tr: Vec<f64>,
}

impl FieldStarts {
    /// Mid-surface heights h = (t_w + t_r)/2 per element (NaN where a surface is missed).
    pub fn mid_heights(&self) -> Vec<f64> {
        self.tw.iter().zip(&self.tr).map(|(w, r)| 0.5 * (w + r)).collect()
    }

    /// The stored (t_w, t_r) of element (ix, iy), if both were found.
    #[inline]
    fn at(&self, ix: usize, iy: usize) -> Option<(f64, f64)> {
        let i = self.grid.index(ix, iy);
        let (w, r) = (self.tw[i], self.tr[i]);
        (w.is_finite() && r.is_finite()).then_some((w, r))
    }

    /// The map from (x, y) of `frame`'s plane to the fractional element indices of this
    /// field (the projection on this field's plane): (c0, cx, cy) per index, index = c0 + cx x
    /// + cy y.
    fn index_map(&self, frame: &ContactFrame) -> [[f64; 3]; 2] {
        let (g, f) = (&self.grid, &self.frame);
        let o = frame.origin - f.origin;
        [
            [
                (o.dot(&f.x) - g.x0) / g.dx,
                frame.x.dot(&f.x) / g.dx,
                frame.y.dot(&f.x) / g.dx,
            ],
            [
                (o.dot(&f.y) - g.y0) / g.dy,
                frame.x.dot(&f.y) / g.dy,
                frame.y.dot(&f.y) / g.dy,
            ],
        ]
    }

    /// The stored (t_w, t_r) of the element nearest to (x, y) of a plane with the
    /// [`FieldStarts::index_map`] `map`, if on the grid and both were found.
    #[inline]
    fn near(&self, map: &[[f64; 3]; 2], x: f64, y: f64) -> Option<(f64, f64)> {
        let fx = map[0][0] + map[0][1] * x + map[0][2] * y + 0.5;
        let fy = map[1][0] + map[1][1] * x + map[1][2] * y + 0.5;
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.grid.nx as f64 && fy < self.grid.ny as f64) {
            return None;
        }
        // Truncation of a non-negative value: the nearest element.
        self.at(fx as usize, fy as usize)
    }
}

/// The gap field on a given grid in a given frame.
pub fn gap_field(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    frame: &ContactFrame,
    grid: Grid,
) -> GapField {
    gap_field_from(wheel, wp, rail, rp, frame, grid, None).0
}

/// [`gap_field`] with its intersection parameters; each element's Newton iterations start
/// from `starts` (a former field of the patch) at the same place where that start is within
/// a small first step of the root, else from the neighbour's intersections along the row (as
/// [`gap_field`]), else from t = 0. Each intersection converges to the same tolerance from
/// any start: the field differs from [`gap_field`]'s by round-off.
pub fn gap_field_from(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    frame: &ContactFrame,
    grid: Grid,
    starts: Option<&FieldStarts>,
) -> (GapField, FieldStarts) {
    let n = grid.len();
    let mut gap = Vec::with_capacity(n);
    let (mut tws, mut trs) = (Vec::with_capacity(n), Vec::with_capacity(n));
    // The lines q + t n of the elements in the wheel's frame A (a + t d, a affine in the
    // element's x, y) and in the rail's profile plane.
    let rt = wp.rot.transpose();
    let (a0, ax, ay, d) = (
        rt * (frame.origin - wp.centre),
        rt * frame.x,
        rt * frame.y,
        rt * frame.n,
    );
    let (eu, ev) = (rp.e_u(), rp.e_v());
    let (u0, w0) = rp.to_profile(&frame.origin);
    let (ux, uy, wx, wy) = (eu.dot(&frame.x), eu.dot(&frame.y), ev.dot(&frame.x), ev.dot(&frame.y));
    let (du, dw) = (eu.dot(&frame.n), ev.dot(&frame.n));
    let map = starts.map(|s| (s, s.index_map(frame)));
    for iy in 0..grid.ny {
        // Newton starts from the neighbour's intersections along each row.
        let (mut tw, mut tr) = (0.0, 0.0);
        for ix in 0..grid.nx {
            let (x, y) = grid.centre(ix, iy);
            let a = a0 + ax * x + ay * y;
            let (u, v) = (u0 + ux * x + uy * y, w0 + wx * x + wy * y);
            let warm = map.as_ref().and_then(|(s, m)| s.near(m, x, y));
            let wheel_from = |t0: f64, first: f64| wheel_newton_at(wheel, wp, &a, &d, t0, first);
            let rail_from = |t0: f64, first: f64| rail_newton_at(rail, u, v, du, dw, t0, first);
            let w = warm
                .and_then(|(w0, _)| wheel_from(w0, WARM_FIRST_STEP))
                .or_else(|| wheel_from(tw, f64::INFINITY))
                .or_else(|| wheel_from(0.0, f64::INFINITY));
            let r = warm
                .and_then(|(_, r0)| rail_from(r0, WARM_FIRST_STEP))
                .or_else(|| rail_from(tr, f64::INFINITY))
                .or_else(|| rail_from(0.0, f64::INFINITY));
            match (w, r) {
                (Some(w), Some(r)) => {
                    gap.push(w - r);
                    tws.push(w);
                    trs.push(r);
                    (tw, tr) = (w, r);
                }
                _ => {
                    gap.push(NO_SURFACE_GAP);
                    tws.push(f64::NAN);
                    trs.push(f64::NAN);
                }
            }
        }
    }
    let field = GapField {
        grid,
        frame: *frame,
        gap,
        slip_offset: Vec::new(),
    };
    let starts = FieldStarts {
        frame: *frame,
        grid,
        tw: tws,
        tr: trs,
    };
    (field, starts)
}

/// Gap field of the potential contact area around one contact point: the grid is grown until
/// no element on its border (less the margin) has a gap below `opts.max_gap`.
pub fn patch_field(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    point: &ContactPoint,
    opts: &PatchOptions,
) -> Result<GapField, GeometryError> {
    let frame = contact_frame(wp, rail, rp, point.position, point.u_rail).ok_or_else(|| GeometryError::OffRail {
        side: wp.side,
        y_mm: f64::NAN,
        why: "no contact plane at the contact point".into(),
    })?;
    Ok(field_around(wheel, wp, rail, rp, &frame, opts, &[], &[]))
}

/// Gap field of the potential contact area around a frame's origin, grown as in
/// [`patch_field`]; the grid covers at least the points `cover`, and the elements beyond any of
/// the `walls` (a point and the direction away from the patch: (q − p)·d > 0) are left out
/// (gap [`NO_SURFACE_GAP`]), so that a patch's field stops at the ridge to its neighbour.
#[allow(clippy::too_many_arguments)]
pub fn field_around(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    frame: &ContactFrame,
    opts: &PatchOptions,
    cover: &[Vector3<f64>],
    walls: &[(Vector3<f64>, Vector3<f64>)],
) -> GapField {
    field_around_from(wheel, wp, rail, rp, frame, opts, cover, walls, None).0
}

/// [`field_around`] with the intersection parameters of the field's elements, the Newton
/// iterations started from `starts` where they are close ([`gap_field_from`]); a grid grown
/// again starts from the one before it. Same field as [`field_around`] up to round-off.
#[allow(clippy::too_many_arguments)]
pub fn field_around_from(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    frame: &ContactFrame,
    opts: &PatchOptions,
    cover: &[Vector3<f64>],
    walls: &[(Vector3<f64>, Vector3<f64>)],
    starts: Option<&FieldStarts>,
) -> (GapField, FieldStarts) {
    let frame = *frame;
    let outside = |q: &Vector3<f64>| walls.iter().any(|(p, d)| (q - p).dot(d) > 0.0);
    let map = starts.map(|s| (s, s.index_map(&frame)));
    let da = opts.da;
    let g = |x: f64, y: f64| {
        let q = frame.origin + frame.x * x + frame.y * y;
        if outside(&q) {
            return NO_SURFACE_GAP;
        }
        let warm = map.as_ref().and_then(|(s, m)| s.near(m, x, y)).and_then(|(w0, r0)| {
            Some(
                wheel_newton(wheel, wp, &q, &frame.n, w0, WARM_FIRST_STEP)?
                    - rail_newton(rail, rp, &q, &frame.n, r0, WARM_FIRST_STEP)?,
            )
        });
        warm.or_else(|| gap_at(wheel, wp, rail, rp, &q, &frame.n))
            .unwrap_or(NO_SURFACE_GAP)
    };
    let g0 = g(0.0, 0.0);
    let limit = opts.max_gap.max(g0 + 0.01e-3);
    let kmax = (opts.max_half_size / da).ceil() as i64;
    // First guess from scans along the frame axes, in elements.
    let reach = |dir: (f64, f64)| -> i64 {
        let mut k = 0;
        while k < kmax && g(dir.0 * (k + 1) as f64 * da, dir.1 * (k + 1) as f64 * da) < limit {
            k += 1;
        }
        k + 1
    };
    let (mut xlo, mut xhi, mut ylo, mut yhi) = (
        -reach((-1.0, 0.0)),
        reach((1.0, 0.0)),
        -reach((0.0, -1.0)),
        reach((0.0, 1.0)),
    );
    for q in cover {
        let d = q - frame.origin;
        let (x, y) = (d.dot(&frame.x) / da, d.dot(&frame.y) / da);
        xlo = xlo.min(x.floor() as i64 - 1).max(-kmax);
        xhi = xhi.max(x.ceil() as i64 + 1).min(kmax);
        ylo = ylo.min(y.floor() as i64 - 1).max(-kmax);
        yhi = yhi.max(y.ceil() as i64 + 1).min(kmax);
    }
    let m = opts.margin as i64;
    let mut grown: Option<FieldStarts> = None;
    loop {
        let grid = Grid {
            nx: (xhi - xlo + 1 + 2 * m) as usize,
            ny: (yhi - ylo + 1 + 2 * m) as usize,
            dx: da,
            dy: da,
            x0: (xlo - m) as f64 * da + opts.grid_offset.0,
            y0: (ylo - m) as f64 * da + opts.grid_offset.1,
        };
        let (mut field, found) = gap_field_from(wheel, wp, rail, rp, &frame, grid, grown.as_ref().or(starts));
        if !walls.is_empty() {
            for iy in 0..grid.ny {
                for ix in 0..grid.nx {
                    let (x, y) = grid.centre(ix, iy);
                    if outside(&(frame.origin + frame.x * x + frame.y * y)) {
                        field.gap[grid.index(ix, iy)] = NO_SURFACE_GAP;
                    }
                }
            }
        }
        // Grow where the area (without margin) touches its border.
        let inner = |ix: i64, iy: i64| field.gap[grid.index((ix + m) as usize, (iy + m) as usize)] < limit;
        let (w, h) = (xhi - xlo, yhi - ylo);
        let grow_xlo = (0..=h).any(|iy| inner(0, iy)) && -xlo < kmax;
        let grow_xhi = (0..=h).any(|iy| inner(w, iy)) && xhi < kmax;
        let grow_ylo = (0..=w).any(|ix| inner(ix, 0)) && -ylo < kmax;
        let grow_yhi = (0..=w).any(|ix| inner(ix, h)) && yhi < kmax;
        if !(grow_xlo || grow_xhi || grow_ylo || grow_yhi) {
            return (field, found);
        }
        grown = Some(found);
        let step = |k: i64| (k.abs() / 4).max(2);
        if grow_xlo {
            xlo -= step(xlo);
        }
        if grow_xhi {
            xhi += step(xhi);
        }
        if grow_ylo {
            ylo -= step(ylo);
        }
        if grow_yhi {
            yhi += step(yhi);
        }
        xlo = xlo.max(-kmax);
        xhi = xhi.min(kmax);
        ylo = ylo.max(-kmax);
        yhi = yhi.min(kmax);
    }
}

/// Gap fields of every potential contact patch of one wheel of a wheelset in a pose (rigid
/// or penetrating); see [`patches`].
pub fn wheelset_patches(
    geom: &WheelsetGeometry,
    pose: &WheelsetPose,
    side: Side,
    opts: &PatchOptions,
) -> Result<Vec<(ContactPoint, GapField)>, GeometryError> {
    let wp = geom.wheel_placement(pose, side);
    patches(&geom.wheel, &wp, &geom.rail, geom.rail_placement(side), opts)
}

/// The contact points (smallest gap first) of a wheel that touches its rail: an error for a
/// wheel with nothing above the rail (off the rail: derailment) or whose smallest gap exceeds
/// `lift_gap` m (lifted).
pub fn check_touching(pts: &[ContactPoint], wp: &WheelPlacement, lift_gap: f64) -> Result<(), GeometryError> {
    match pts.first() {
        None => Err(GeometryError::OffRail {
            side: wp.side,
            y_mm: wp.centre.y * 1e3,
            why: "no part of the wheel is above the rail".into(),
        }),
        Some(p) if p.gap > lift_gap => Err(GeometryError::Lifted {
            side: wp.side,
            gap_mm: p.gap * 1e3,
        }),
        _ => Ok(()),
    }
}

/// Gap fields of every potential contact patch between a wheel and a rail in any poses: one
/// field per contact point of [`contact_points_between`] with a gap up to `opts.max_gap`,
/// except that a point inside an earlier (smaller-gap) patch's grid shares that field (one
/// non-elliptic patch). A wheel whose smallest gap exceeds `opts.max_gap` is reported as
/// lifted, one with no part above the rail as off the rail.
pub fn patches(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    opts: &PatchOptions,
) -> Result<Vec<(ContactPoint, GapField)>, GeometryError> {
    let pts = contact_points_between(wheel, wp, rail, rp, opts.max_gap);
    check_touching(&pts, wp, opts.max_gap)?;
    // Points are in increasing gap.
    let mut out: Vec<(ContactPoint, GapField)> = Vec::new();
    for p in pts.iter().filter(|p| p.gap <= opts.max_gap) {
        let covered = out.iter().any(|(_, f)| {
            let d = p.position - f.frame.origin;
            let (x, y) = (d.dot(&f.frame.x), d.dot(&f.frame.y));
            let g = &f.grid;
            let (x1, y1) = (g.x0 + (g.nx - 1) as f64 * g.dx, g.y0 + (g.ny - 1) as f64 * g.dy);
            x >= g.x0 && x <= x1 && y >= g.y0 && y <= y1
        });
        if !covered {
            out.push((*p, patch_field(wheel, wp, rail, rp, p, opts)?));
        }
    }
    Ok(out)
}
