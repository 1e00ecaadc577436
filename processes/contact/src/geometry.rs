//! Rigid contact geometry of a wheelset on a straight track: for a lateral shift y and yaw ψ
//! of the wheelset, the roll φ and vertical position at which both (rigid) wheels touch their
//! rails, every contact point on each side (tread and flange at once when both touch), the
//! contact angle and rolling radius at each, and the rolling radius difference Δr = r_L − r_R.
//!
//! Frames (docs/architecture.md, "Conventions"): inertial x along the track, y to the left, z up; the track plane is
//! z = 0 at the top of the rails. The wheelset centre is at (0, y, z) and its axle-fixed frame
//! A is R = Rz(ψ)·Rx(φ) (yaw, then roll). Left = side 0, right = side 1; the right side is the
//! mirror image of the left (the same profiles, with the lateral profile coordinates pointing
//! to the field side on each side).
//!
//! A wheel point of profile coordinate s at angle θ about the axle (θ = 0 the lowest point,
//! θ > 0 forward) is, in A, (r sinθ, σ(d_w + s), −r cosθ) with r = r0 + f(s), σ = +1 left,
//! −1 right, and d_w the distance of the taping line from the wheelset centre
//! (back-to-back/2 + 70 mm). A rail is extruded along x; its profile point (u, v) is at
//! O + u·e_u + v·e_v, with e_u toward the field side and e_v the profile's up, both tilted by
//! the cant (inclination 1/40 toward the track centre by default) minus any cant the profile
//! data already contain. The rails are placed so that the top of each is at z = 0 and the
//! gauge points, 14 mm below the top on the gauge side (EN 13848-1), are `gauge` apart.
//!
//! Method: for each wheel slice s the angle θ minimising the gap measured along the rail's
//! e_v is found by Newton (θ = 0 without yaw; with yaw the contact moves longitudinally, ahead
//! of the axle on a flange); the minima over s of that gap are the contact points. The roll φ
//! solves min gap(left) = min gap(right) (regula falsi, Illinois), and z closes both gaps.

// `!(a > b)` is meant: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{Matrix3, Vector3};
use railcosim_shared::frames::axle_rotation;
use thiserror::Error;

use crate::profile::{FLANGE_BACK_S, Profile, ProfileKind, golden_min};

/// Left (0) or right (1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left = 0,
    Right = 1,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
    /// +1 for left, −1 for right: the direction of the side's field side along y.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
    pub fn index(self) -> usize {
        self as usize
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Side::Left => "left",
            Side::Right => "right",
        })
    }
}

#[derive(Debug, Error)]
pub enum GeometryError {
    #[error("profile {name} is a {found} profile where a {expected} profile is needed")]
    WrongKind {
        name: String,
        found: ProfileKind,
        expected: ProfileKind,
    },
    #[error("track layout: {0}")]
    Layout(String),
    #[error("{side} wheel is off the rail at y = {y_mm:.3} mm: {why}")]
    OffRail { side: Side, y_mm: f64, why: String },
    #[error("{side} wheel has climbed over the rail at y = {y_mm:.3} mm (the contact lies past the flange tip)")]
    Derailed { side: Side, y_mm: f64 },
    #[error("{side} wheel is lifted: wheel and rail do not meet (smallest gap {gap_mm:.4} mm)")]
    Lifted { side: Side, gap_mm: f64 },
    #[error("contact geometry did not converge at y = {y_mm:.3} mm: {why}")]
    NoConvergence { y_mm: f64, why: String },
}

/// Track: gauge, rail inclination and the gauge measuring depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackLayout {
    /// Track gauge, m (1.435 standard gauge).
    pub gauge: f64,
    /// Rail inclination toward the track centre as a slope (1/40 = 0.025); the angle is atan.
    pub cant: f64,
    /// Depth below the top of rail at which the gauge is measured, m (14 mm, EN 13848-1).
    pub gauge_depth: f64,
}

impl Default for TrackLayout {
    fn default() -> Self {
        TrackLayout {
            gauge: 1.435,
            cant: 1.0 / 40.0,
            gauge_depth: 0.014,
        }
    }
}

/// Wheelset: flange back-to-back distance and nominal rolling radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelsetLayout {
    /// Distance between the flange backs, m (1.360 standard).
    pub back_to_back: f64,
    /// Nominal wheel radius at the taping line, m.
    pub nominal_radius: f64,
}

impl Default for WheelsetLayout {
    fn default() -> Self {
        WheelsetLayout {
            back_to_back: 1.360,
            nominal_radius: 0.46,
        }
    }
}

impl WheelsetLayout {
    /// Distance of each taping line (s = 0) from the wheelset centre, m.
    pub fn taping_half_distance(&self) -> f64 {
        0.5 * self.back_to_back - FLANGE_BACK_S
    }
}

/// Pose of a rail cross-section: the rail is extruded along `axes` column 0; columns 1 and 2
/// are the profile's e_u (toward the field side) and e_v (up), in inertial coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailPlacement {
    pub origin: Vector3<f64>,
    pub axes: Matrix3<f64>,
}

impl RailPlacement {
    pub fn e_x(&self) -> Vector3<f64> {
        self.axes.column(0).into()
    }
    pub fn e_u(&self) -> Vector3<f64> {
        self.axes.column(1).into()
    }
    pub fn e_v(&self) -> Vector3<f64> {
        self.axes.column(2).into()
    }
    /// Profile coordinates (u, v) of an inertial point.
    pub fn to_profile(&self, p: &Vector3<f64>) -> (f64, f64) {
        let d = p - self.origin;
        (self.e_u().dot(&d), self.e_v().dot(&d))
    }
    /// Inertial point of rail coordinates (x along the rail, u, v).
    pub fn point(&self, x: f64, u: f64, v: f64) -> Vector3<f64> {
        self.origin + self.e_x() * x + self.e_u() * u + self.e_v() * v
    }
    /// Unit normal of the rail surface at u (pointing out of the rail), inertial.
    pub fn normal(&self, rail: &Profile, u: f64) -> Option<Vector3<f64>> {
        let [_, d1, _] = rail.eval(u)?;
        Some((self.e_v() - self.e_u() * d1).normalize())
    }
}

/// Pose of one wheel: the wheelset centre, the axle-fixed frame A (columns = A's axes in
/// inertial coordinates), the side and the wheelset's dimensions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelPlacement {
    pub centre: Vector3<f64>,
    pub rot: Matrix3<f64>,
    pub side: Side,
    /// Distance of the taping line from the wheelset centre along the axle, m.
    pub taping_half_distance: f64,
    pub nominal_radius: f64,
}

impl WheelPlacement {
    /// Axle coordinate y_A of the wheel profile coordinate s.
    pub fn axle_y(&self, s: f64) -> f64 {
        self.side.sign() * (self.taping_half_distance + s)
    }
    /// Wheel profile coordinate s of the axle coordinate y_A.
    pub fn profile_s(&self, y_a: f64) -> f64 {
        self.side.sign() * y_a - self.taping_half_distance
    }
    /// Inertial point of the wheel surface at (s, θ); None outside the profile.
    pub fn surface_point(&self, wheel: &Profile, s: f64, theta: f64) -> Option<Vector3<f64>> {
        let r = self.nominal_radius + wheel.value(s)?;
        Some(self.centre + self.rot * Vector3::new(r * theta.sin(), self.axle_y(s), -r * theta.cos()))
    }
}

/// Wheelset pose: centre at (0, y, z), yaw ψ then roll φ.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct WheelsetPose {
    pub y: f64,
    pub z: f64,
    pub roll: f64,
    pub yaw: f64,
}

impl WheelsetPose {
    pub fn rotation(&self) -> Matrix3<f64> {
        axle_rotation(self.yaw, self.roll)
    }
}

/// One contact point (or, with `gap` > 0, a near-contact within the potential gap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    pub side: Side,
    /// Wheel profile coordinate, m.
    pub s: f64,
    /// Rail profile coordinate, m.
    pub u_rail: f64,
    /// Angular position on the wheel from the lowest point, rad (positive forward).
    pub theta: f64,
    /// Point on the rail surface, inertial, m.
    pub position: Vector3<f64>,
    /// Point on the wheel surface, inertial, m.
    pub wheel_point: Vector3<f64>,
    /// Unit normal of the rail surface there, pointing from the rail into the wheel.
    pub normal: Vector3<f64>,
    /// Angle of the normal from the vertical in the y–z plane, rad, positive leaning toward
    /// the track centre (tread ≈ 0.03, flange ≈ 1.2).
    pub contact_angle: f64,
    /// Distance of the wheel point from the axle, m.
    pub rolling_radius: f64,
    /// Separation along the rail's profile-up direction e_v, m (0 = touching, < 0 penetrating).
    pub gap: f64,
}

/// The rigid contact state of a wheelset at one lateral shift.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactState {
    pub pose: WheelsetPose,
    /// Vertical position of the centre relative to the centred wheelset (y = 0, ψ = 0), m.
    pub dz: f64,
    /// Contact points of the left (0) and right (1) wheel, the one with the smallest gap
    /// first.
    pub points: [Vec<ContactPoint>; 2],
    /// Rolling radius difference r_L − r_R of the first points, m.
    pub delta_r: f64,
}

/// Wheel and rail profiles on a track: the rigid contact geometry of a wheelset.
#[derive(Debug, Clone)]
pub struct WheelsetGeometry {
    pub wheel: Profile,
    pub rail: Profile,
    pub track: TrackLayout,
    pub wheelset: WheelsetLayout,
    rails: [RailPlacement; 2],
    /// Wheel slices at which the gap is scanned, m.
    samples: Vec<f64>,
    /// Local gap minima up to this separation are reported as (potential) contact points, m.
    pub potential_gap: f64,
    z_centred: f64,
    s_flange_tip: Option<f64>,
    /// Wheel coordinate of the steepest point of the flange face (largest flange angle), m.
    s_flange_steepest: Option<f64>,
}

/// Newton steps over the angle θ of a wheel slice below this (rad) are taken on the quadratic
/// model of the gap instead of evaluating again: the model is off by the cubic term,
/// about r δθ³ / 6 < 2e-16 m (and, across a jump Δz'' of the rail's curvature, Δz'' (r δθ)² / 2
/// < 1e-9 m), the point by r δθ² / 2 < 3e-11 m.
const QUADRATIC_STEP: f64 = 1e-5;

/// sin θ and cos θ; Taylor polynomials for |θ| <= 0.1 rad (the angles of the wheel slices over
/// the rail; the first omitted terms θ¹³/13! and θ¹²/12! are below 3e-21), libm beyond.
fn small_sin_cos(theta: f64) -> (f64, f64) {
    if theta.abs() > 0.1 {
        return theta.sin_cos();
    }
    let t2 = theta * theta;
    let sin = theta * (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0)))));
    let cos = 1.0 - t2 / 2.0 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0))));
    (sin, cos)
}

/// Minimum of the gap over θ for one wheel slice.
#[derive(Debug, Clone, Copy)]
struct Slice {
    gap: f64,
    theta: f64,
    u: f64,
    point: Vector3<f64>,
    /// Rail height and slope at u (profile frame).
    rail_z: f64,
    rail_slope: f64,
}

impl WheelsetGeometry {
    /// Scan step over the wheel profile, m.
    pub const SCAN_STEP: f64 = 0.25e-3;
    /// Default potential gap for reporting near-contacts, m.
    pub const POTENTIAL_GAP: f64 = 0.05e-3;

    /// The reference pair of this project: new S1002 wheels on 60E1 rails, cant 1:40, gauge
    /// 1435 mm, back-to-back 1360 mm, r0 = 0.46 m (the default layouts).
    pub fn standard() -> Result<WheelsetGeometry, GeometryError> {
        WheelsetGeometry::new(
            Profile::s1002(),
            Profile::rail_60e1(),
            TrackLayout::default(),
            WheelsetLayout::default(),
        )
    }

    pub fn new(
        wheel: Profile,
        rail: Profile,
        track: TrackLayout,
        wheelset: WheelsetLayout,
    ) -> Result<WheelsetGeometry, GeometryError> {
        for (p, k) in [(&wheel, ProfileKind::Wheel), (&rail, ProfileKind::Rail)] {
            if p.kind != k {
                return Err(GeometryError::WrongKind {
                    name: p.name.clone(),
                    found: p.kind,
                    expected: k,
                });
            }
        }
        if !(track.gauge > 0.5 && track.gauge < 3.0) {
            return Err(GeometryError::Layout(format!(
                "gauge {} m is not plausible",
                track.gauge
            )));
        }
        if !(wheelset.back_to_back > 0.5 && wheelset.back_to_back < track.gauge) {
            return Err(GeometryError::Layout(format!(
                "back-to-back {} m must be positive and below the gauge",
                wheelset.back_to_back
            )));
        }
        if !(wheelset.nominal_radius > 0.1 && wheelset.nominal_radius < 2.0) {
            return Err(GeometryError::Layout(format!(
                "wheel radius {} m is not plausible",
                wheelset.nominal_radius
            )));
        }
        let rails = [
            place_rail(&rail, &track, Side::Left)?,
            place_rail(&rail, &track, Side::Right)?,
        ];
        let (a, _) = wheel.domain();
        let samples = scan_samples(&wheel, Self::SCAN_STEP);
        let s_flange_tip = wheel
            .flange_tip()
            .ok()
            .map(|t| t.0)
            .filter(|&s| s > a + 1e-4 && s < 0.0);
        let s_flange_steepest = s_flange_tip.and_then(|tip| steepest_flange_point(&wheel, tip));
        let mut g = WheelsetGeometry {
            wheel,
            rail,
            track,
            wheelset,
            rails,
            samples,
            potential_gap: Self::POTENTIAL_GAP,
            z_centred: 0.0,
            s_flange_tip,
            s_flange_steepest,
        };
        let c = g.solve(0.0, 0.0)?;
        g.z_centred = c.pose.z;
        Ok(g)
    }

    /// Whether a contact point lies on the flange between its steepest point and its tip: the
    /// rigid wheel is then climbing its rail (the contact angle falls as the wheel moves
    /// further out, Nadal's limit falls with it).
    pub fn is_flange_climbing(&self, p: &ContactPoint) -> bool {
        match (self.s_flange_tip, self.s_flange_steepest) {
            (Some(tip), Some(steep)) => p.s > tip && p.s < steep - 0.1e-3,
            _ => false,
        }
    }

    /// Largest contact angle the wheel's flange offers, rad (the flange angle), if it has one.
    pub fn flange_angle(&self) -> Option<f64> {
        let s = self.s_flange_steepest?;
        self.wheel.eval(s).map(|e| e[1].abs().atan())
    }

    pub fn rail_placement(&self, side: Side) -> &RailPlacement {
        &self.rails[side.index()]
    }

    pub fn wheel_placement(&self, pose: &WheelsetPose, side: Side) -> WheelPlacement {
        WheelPlacement {
            centre: Vector3::new(0.0, pose.y, pose.z),
            rot: pose.rotation(),
            side,
            taping_half_distance: self.wheelset.taping_half_distance(),
            nominal_radius: self.wheelset.nominal_radius,
        }
    }

    /// Vertical position of the wheelset centre when centred, m.
    pub fn z_centred(&self) -> f64 {
        self.z_centred
    }

    fn scan(&self) -> Scan<'_> {
        Scan {
            wheel: &self.wheel,
            rail: &self.rail,
            samples: &self.samples,
            potential_gap: self.potential_gap,
        }
    }

    /// Smallest gap on one side for a pose: (gap, s).
    fn min_gap(&self, pose: &WheelsetPose, side: Side) -> (f64, f64) {
        self.scan()
            .min(&self.wheel_placement(pose, side), &self.rails[side.index()])
    }

    /// All local gap minima on one side up to the potential gap, smallest first. Unlike
    /// [`solve`](Self::solve) this takes any pose (e.g. a penetrating one from the vehicle).
    pub fn contact_points(&self, pose: &WheelsetPose, side: Side) -> Vec<ContactPoint> {
        self.scan()
            .points(&self.wheel_placement(pose, side), &self.rails[side.index()])
    }

    /// Rigid contact at lateral shift `y` (m) and yaw `yaw` (rad): roll and height such that
    /// both wheels touch, with all contact points and Δr.
    pub fn solve(&self, y: f64, yaw: f64) -> Result<ContactState, GeometryError> {
        let y_mm = y * 1e3;
        // Gaps are evaluated near the touching height: a vertical move of the wheelset shifts
        // it along the canted rail's e_u as well, so z is iterated with the roll.
        let mut z = if self.z_centred != 0.0 {
            self.z_centred
        } else {
            self.wheelset.nominal_radius
        };
        let mut roll = 0.0;
        let cosc = self.rails[0].e_v().z;
        let mut converged = false;
        for _ in 0..30 {
            let (r, gl, gr) = self.solve_roll(y, z, yaw, roll)?;
            roll = r;
            let mean = 0.5 * (gl + gr);
            z -= mean / cosc;
            if mean.abs() < 1e-13 {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(GeometryError::NoConvergence {
                y_mm,
                why: "height of the wheelset".into(),
            });
        }
        let pose = WheelsetPose { y, z, roll, yaw };
        let points = [
            self.contact_points(&pose, Side::Left),
            self.contact_points(&pose, Side::Right),
        ];
        for (k, pts) in points.iter().enumerate() {
            let side = Side::BOTH[k];
            let Some(p) = pts.first() else {
                return Err(GeometryError::NoConvergence {
                    y_mm,
                    why: format!("no contact point found on the {side} wheel"),
                });
            };
            let (ua, ub) = self.rail.domain();
            if p.u_rail - ua < 0.5e-3 || ub - p.u_rail < 0.5e-3 {
                return Err(GeometryError::OffRail {
                    side,
                    y_mm,
                    why: "the contact lies at the edge of the rail profile".into(),
                });
            }
            let (sa, sb) = self.wheel.domain();
            if p.s - sa < 0.5e-3 || sb - p.s < 0.5e-3 {
                return Err(GeometryError::OffRail {
                    side,
                    y_mm,
                    why: "the contact lies at the edge of the wheel profile".into(),
                });
            }
            if let Some(tip) = self.s_flange_tip
                && p.s < tip - 0.1e-3
            {
                return Err(GeometryError::Derailed { side, y_mm });
            }
        }
        let delta_r = points[0][0].rolling_radius - points[1][0].rolling_radius;
        Ok(ContactState {
            pose,
            dz: pose.z - self.z_centred,
            points,
            delta_r,
        })
    }
}

impl WheelsetGeometry {
    /// Roll angle at which the smallest gaps of both wheels are equal, for a wheelset height z:
    /// (roll, gap_L, gap_R).
    fn solve_roll(&self, y: f64, z: f64, yaw: f64, roll0: f64) -> Result<(f64, f64, f64), GeometryError> {
        let y_mm = y * 1e3;
        let f = |roll: f64| -> Result<(f64, f64, f64), GeometryError> {
            let pose = WheelsetPose { y, z, roll, yaw };
            let (gl, _) = self.min_gap(&pose, Side::Left);
            let (gr, _) = self.min_gap(&pose, Side::Right);
            for (g, side) in [(gl, Side::Left), (gr, Side::Right)] {
                if !g.is_finite() {
                    return Err(GeometryError::OffRail {
                        side,
                        y_mm,
                        why: "no part of the wheel is above the rail".into(),
                    });
                }
            }
            Ok((gl - gr, gl, gr))
        };
        // F(φ) = gap_L − gap_R increases with φ (the left wheel rises); slope ≈ 2 d_w.
        let slope = 2.0 * self.wheelset.taping_half_distance();
        let (f0, gl0, gr0) = f(roll0)?;
        if f0 == 0.0 {
            return Ok((roll0, gl0, gr0));
        }
        let mut a = roll0;
        let mut fa = f0;
        let mut step = -f0 / slope;
        let mut b = a + step;
        let mut fb = f(b)?.0;
        let mut tries = 0;
        while fa.signum() == fb.signum() && fb != 0.0 {
            step *= 2.0;
            a = b;
            fa = fb;
            b = a + step;
            fb = f(b)?.0;
            tries += 1;
            if tries > 40 || b.abs() > 0.5 {
                return Err(GeometryError::NoConvergence {
                    y_mm,
                    why: "no roll angle brings both wheels onto their rails".into(),
                });
            }
        }
        // Regula falsi (Illinois).
        let mut side = 0i32;
        let mut roll = if fb == 0.0 { b } else { 0.5 * (a + b) };
        for _ in 0..200 {
            if fb == 0.0 || (b - a).abs() < 1e-15 {
                break;
            }
            let c = (a * fb - b * fa) / (fb - fa);
            let fc = f(c)?.0;
            roll = c;
            if fc.abs() < 1e-15 {
                break;
            }
            if fc.signum() == fb.signum() {
                b = c;
                fb = fc;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                a = c;
                fa = fc;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        f(roll).map(|(_, gl, gr)| (roll, gl, gr))
    }
}

/// Scan of the gap of one wheel over one rail at the wheel slices `samples`.
struct Scan<'a> {
    wheel: &'a Profile,
    rail: &'a Profile,
    samples: &'a [f64],
    potential_gap: f64,
}

impl Scan<'_> {
    /// Gap of one wheel slice, minimised over θ (Newton).
    fn slice(&self, wp: &WheelPlacement, rp: &RailPlacement, s: f64) -> Option<Slice> {
        self.slice_from(wp, rp, s, 0.0).map(|(sl, _)| sl)
    }

    /// [`Scan::slice`] with Newton started at θ0 (a neighbouring slice's angle); also whether
    /// Newton converged (false: stopped where the gap is not convex in θ).
    fn slice_from(&self, wp: &WheelPlacement, rp: &RailPlacement, s: f64, theta0: f64) -> Option<(Slice, bool)> {
        let [f, _, _] = self.wheel.eval(s)?;
        let r = wp.nominal_radius + f;
        let ya = wp.axle_y(s);
        let (eu, ev) = (rp.e_u(), rp.e_v());
        let yawed = wp.rot[(0, 1)] != 0.0 || wp.rot[(1, 0)] != 0.0;
        let mut theta = if yawed { theta0 } else { 0.0 };
        let mut out = None;
        let mut converged = !yawed;
        for _ in 0..12 {
            let (st, ct) = small_sin_cos(theta);
            let p = wp.centre + wp.rot * Vector3::new(r * st, ya, -r * ct);
            let (u, w) = rp.to_profile(&p);
            let [z, z1, z2] = self.rail.eval(u)?;
            let here = Slice {
                gap: w - z,
                theta,
                u,
                point: p,
                rail_z: z,
                rail_slope: z1,
            };
            out = Some(here);
            if !yawed {
                break;
            }
            // First and second derivatives of the point and of the gap g(θ) = w − z(u).
            let p1 = wp.rot * Vector3::new(r * ct, 0.0, r * st);
            let p2 = wp.rot * Vector3::new(-r * st, 0.0, r * ct);
            let u1 = eu.dot(&p1);
            let g1 = ev.dot(&p1) - z1 * u1;
            let g2 = ev.dot(&p2) - z2 * u1 * u1 - z1 * eu.dot(&p2);
            if !(g2 > 0.0) {
                break;
            }
            let step = (g1 / g2).clamp(-0.2, 0.2);
            if step.abs() < QUADRATIC_STEP {
                // The last step on the quadratic model of the gap, point and rail height
                // (module constant: its error is far below a nanometre).
                let d = -step;
                let dp = p1 * d + p2 * (0.5 * d * d);
                let du = eu.dot(&dp);
                let gap = here.gap + d * (g1 + 0.5 * g2 * d);
                out = Some(Slice {
                    gap,
                    theta: theta + d,
                    u: u + du,
                    point: p + dp,
                    rail_z: w + ev.dot(&dp) - gap,
                    rail_slope: z1 + z2 * du,
                });
                converged = true;
                break;
            }
            theta -= step;
        }
        out.map(|o| (o, converged))
    }

    fn slice_gap(&self, wp: &WheelPlacement, rp: &RailPlacement, s: f64) -> f64 {
        self.slice(wp, rp, s).map_or(f64::INFINITY, |sl| sl.gap)
    }

    /// Refines a sampled minimum at sample i: (s, gap).
    fn refine(&self, wp: &WheelPlacement, rp: &RailPlacement, i: usize) -> (f64, f64) {
        let n = self.samples.len();
        let a = self.samples[i.saturating_sub(1)];
        let b = self.samples[(i + 1).min(n - 1)];
        let s = golden_min(|s| self.slice_gap(wp, rp, s), a, b, 1e-11);
        let g = self.slice_gap(wp, rp, s);
        let gi = self.slice_gap(wp, rp, self.samples[i]);
        if gi < g { (self.samples[i], gi) } else { (s, g) }
    }

    /// Smallest gap on one side for a pose: (gap, s).
    fn min(&self, wp: &WheelPlacement, rp: &RailPlacement) -> (f64, f64) {
        let mut best = (f64::INFINITY, 0usize);
        for (i, &s) in self.samples.iter().enumerate() {
            let g = self.slice_gap(wp, rp, s);
            if g < best.0 {
                best = (g, i);
            }
        }
        if !best.0.is_finite() {
            return (f64::INFINITY, 0.0);
        }
        let (s, g) = self.refine(wp, rp, best.1);
        (g, s)
    }

    /// All local gap minima up to the potential gap, smallest first.
    fn points(&self, wp: &WheelPlacement, rp: &RailPlacement) -> Vec<ContactPoint> {
        let gaps: Vec<f64> = self.samples.iter().map(|&s| self.slice_gap(wp, rp, s)).collect();
        let gmin = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
        let mut pts: Vec<ContactPoint> = Vec::new();
        for i in 0..gaps.len() {
            let left = if i > 0 { gaps[i - 1] } else { f64::INFINITY };
            let right = if i + 1 < gaps.len() { gaps[i + 1] } else { f64::INFINITY };
            // Cheap prune: only sampled minima near the smallest gap are refined.
            if !(gaps[i].is_finite() && gaps[i] <= left && gaps[i] < right)
                || gaps[i] > gmin.max(0.0) + self.potential_gap + 1e-3
            {
                continue;
            }
            let (s, _) = self.refine(wp, rp, i);
            if let Some(cp) = self.make_point(wp, rp, s) {
                // Merge minima closer than 1 mm (a flat stretch sampled twice).
                if let Some(q) = pts.iter_mut().find(|q| (q.s - cp.s).abs() < 1e-3) {
                    if cp.gap < q.gap {
                        *q = cp;
                    }
                } else {
                    pts.push(cp);
                }
            }
        }
        let best = pts.iter().map(|p| p.gap).fold(f64::INFINITY, f64::min);
        pts.retain(|p| p.gap <= best.max(0.0) + self.potential_gap);
        pts.sort_by(|a, b| a.gap.total_cmp(&b.gap));
        pts
    }

    fn make_point(&self, wp: &WheelPlacement, rp: &RailPlacement, s: f64) -> Option<ContactPoint> {
        let sl = self.slice(wp, rp, s)?;
        let [z, _, _] = self.rail.eval(sl.u)?;
        let normal = rp.normal(self.rail, sl.u)?;
        let position = rp.point(sl.point.x, sl.u, z);
        let sg = wp.side.sign();
        let contact_angle = (-sg * normal.y).atan2(normal.z);
        Some(ContactPoint {
            side: wp.side,
            s,
            u_rail: sl.u,
            theta: sl.theta,
            position,
            wheel_point: sl.point,
            normal,
            contact_angle,
            rolling_radius: wp.nominal_radius + self.wheel.value(s)?,
            gap: sl.gap,
        })
    }
}

/// Wheel slices at which the gap is scanned: the wheel's domain at about `step`.
fn scan_samples(wheel: &Profile, step: f64) -> Vec<f64> {
    let (a, b) = wheel.domain();
    let n = (((b - a) / step).ceil() as usize).max(2);
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect()
}

/// Contact points (all local gap minima up to `potential_gap` above the smallest, smallest
/// first) between any wheel and rail poses, e.g. the deformed rim and rail-head sections of
/// the vehicle and track. The gap is measured along the rail's profile-up direction e_v.
pub fn contact_points_between(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    potential_gap: f64,
) -> Vec<ContactPoint> {
    contact_points_scanned(wheel, wp, rail, rp, potential_gap, WheelsetGeometry::SCAN_STEP)
}

/// [`contact_points_between`] with the wheel slices scanned at about `scan_step` (m) before
/// each minimum is refined; minima closer than 1 mm are merged in any case, so a step up to
/// 0.5 mm finds the same points.
pub fn contact_points_scanned(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    potential_gap: f64,
    scan_step: f64,
) -> Vec<ContactPoint> {
    let samples = scan_samples(wheel, scan_step);
    Scan {
        wheel,
        rail,
        samples: &samples,
        potential_gap,
    }
    .points(wp, rp)
}

/// One wheel slice of the gap scan: the gap along the rail's e_v of the wheel profile
/// coordinate `s`, minimised over the angle θ about the axle, and where it is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapSlice {
    /// Wheel profile coordinate, m.
    pub s: f64,
    /// Gap along e_v (negative: interpenetration), m.
    pub gap: f64,
    /// Angle about the axle of the slice's lowest point (θ > 0 forward), rad.
    pub theta: f64,
    /// Rail profile coordinate under that point, m.
    pub u_rail: f64,
    /// The rail surface point under it, inertial, m.
    pub rail_point: Vector3<f64>,
    /// The rail's outward unit normal there, inertial.
    pub normal: Vector3<f64>,
}

/// The gap of the wheel slices `samples` (wheel profile coordinates, m) over the rail: None
/// where a slice misses the rail (or lies outside the wheel profile).
pub fn gap_slices(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    samples: &[f64],
) -> Vec<Option<GapSlice>> {
    let mut out = Vec::with_capacity(samples.len());
    gap_slices_into(wheel, wp, rail, rp, None, samples.iter().copied(), &mut out);
    out
}

/// [`gap_slices`] appended to `out`, continuing from a slice already computed just before the
/// first sample (its angle starts Newton there).
pub fn gap_slices_into(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    before: Option<&GapSlice>,
    samples: impl IntoIterator<Item = f64>,
    out: &mut Vec<Option<GapSlice>>,
) {
    let scan = Scan {
        wheel,
        rail,
        samples: &[],
        potential_gap: 0.0,
    };
    let (eu, ev) = (rp.e_u(), rp.e_v());
    // Newton starts from the angle extrapolated linearly from the two previous slices (the
    // slices are neighbours on the profile), or the previous one's; from θ = 0 where that did
    // not converge.
    let mut last: [Option<(f64, f64)>; 2] = [before.map(|b| (b.s, b.theta)), None];
    out.extend(samples.into_iter().map(|s| {
        let theta0 = match last {
            [Some((s1, t1)), Some((s2, t2))] if s1 != s2 && ((s - s1) / (s1 - s2)).abs() <= 2.0 => {
                t1 + (t1 - t2) * (s - s1) / (s1 - s2)
            }
            [Some((_, t1)), _] => t1,
            _ => 0.0,
        };
        let sl = match scan.slice_from(wp, rp, s, theta0) {
            Some((sl, true)) => sl,
            _ => scan.slice(wp, rp, s)?,
        };
        last = [Some((s, sl.theta)), last[0]];
        let (z, z1) = (sl.rail_z, sl.rail_slope);
        Some(GapSlice {
            s,
            gap: sl.gap,
            theta: sl.theta,
            u_rail: sl.u,
            rail_point: rp.point(sl.point.x, sl.u, z),
            normal: (ev - eu * z1).normalize(),
        })
    }));
}

/// The highest vertical gap (along e_v, m) of the wheel slices between the wheel profile
/// coordinates `s1` and `s2`: the ridge between two contact points. Negative when the wheel
/// interpenetrates the rail all the way from one point to the other (one patch, not two);
/// infinite when some slice in between misses the rail.
pub fn ridge_gap_between(
    wheel: &Profile,
    wp: &WheelPlacement,
    rail: &Profile,
    rp: &RailPlacement,
    s1: f64,
    s2: f64,
) -> f64 {
    let scan = Scan {
        wheel,
        rail,
        samples: &[],
        potential_gap: 0.0,
    };
    let (a, b) = if s1 <= s2 { (s1, s2) } else { (s2, s1) };
    let n = (((b - a) / (2.0 * WheelsetGeometry::SCAN_STEP)).ceil() as usize).max(2);
    let mut best = (f64::NEG_INFINITY, a);
    for i in 0..=n {
        let s = a + (b - a) * i as f64 / n as f64;
        let g = scan.slice_gap(wp, rp, s);
        if g > best.0 {
            best = (g, s);
        }
    }
    if !best.0.is_finite() {
        return best.0;
    }
    let h = (b - a) / n as f64;
    let s = golden_min(
        |s| -scan.slice_gap(wp, rp, s),
        (best.1 - h).max(a),
        (best.1 + h).min(b),
        1e-9,
    );
    scan.slice_gap(wp, rp, s).max(best.0)
}

/// Places one rail: tilts it by the track cant less the cant in the data, puts its top at
/// z = 0 and its gauge point (gauge_depth below the top, gauge side) at y = ±gauge/2.
fn place_rail(rail: &Profile, track: &TrackLayout, side: Side) -> Result<RailPlacement, GeometryError> {
    let sg = side.sign();
    let c = track.cant.atan() - rail.cant_in_data;
    let (sc, cc) = c.sin_cos();
    let e_u = Vector3::new(0.0, sg * cc, sc);
    let e_v = Vector3::new(0.0, -sg * sc, cc);
    let height = |u: f64| rail.value(u).map(|v| u * sc + v * cc);
    let (a, b) = rail.domain();
    let n = 2000;
    let mut top = (a, f64::NEG_INFINITY);
    for i in 0..=n {
        let u = a + (b - a) * i as f64 / n as f64;
        if let Some(h) = height(u)
            && h > top.1
        {
            top = (u, h);
        }
    }
    let h = (b - a) / n as f64;
    let ut = golden_min(
        |u| -height(u.clamp(a, b)).unwrap_or(f64::NEG_INFINITY),
        (top.0 - h).max(a),
        (top.0 + h).min(b),
        1e-12,
    );
    let zt = height(ut).unwrap_or(top.1);
    let level = zt - track.gauge_depth;
    let err = || {
        GeometryError::Layout(format!(
            "rail {} does not reach {} mm below its top on the gauge side",
            rail.name,
            track.gauge_depth * 1e3
        ))
    };
    let (mut lo, mut hi) = (a, ut);
    if !(height(lo).ok_or_else(err)? < level) {
        return Err(err());
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if height(mid).ok_or_else(err)? < level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let ug = 0.5 * (lo + hi);
    let vg = rail.value(ug).ok_or_else(err)?;
    let yg = sg * (ug * cc - vg * sc);
    let origin = Vector3::new(0.0, sg * 0.5 * track.gauge - yg, -zt);
    Ok(RailPlacement {
        origin,
        axes: Matrix3::from_columns(&[Vector3::x(), e_u, e_v]),
    })
}

/// The point of largest slope |df/ds| on the flange face between the flange tip and the
/// taping line, m (scanned at 0.05 mm, refined by golden section).
fn steepest_flange_point(wheel: &Profile, tip: f64) -> Option<f64> {
    let slope = |s: f64| wheel.eval(s).map(|e| e[1].abs());
    let step = 0.05e-3;
    let n = ((-tip) / step) as usize;
    let mut best: Option<(f64, f64)> = None;
    for i in 1..n {
        let s = tip + i as f64 * step;
        if let Some(k) = slope(s)
            && best.is_none_or(|b| k > b.1)
        {
            best = Some((s, k));
        }
    }
    let (s0, _) = best?;
    Some(golden_min(
        |s| -slope(s).unwrap_or(0.0),
        (s0 - step).max(tip),
        (s0 + step).min(0.0),
        1e-9,
    ))
}

#[cfg(test)]
mod tests {
    use super::{Side, WheelsetGeometry, gap_slices, small_sin_cos};
    use crate::wheel_rail::{WheelRailContact, WheelRailSettings};
    use railcosim_shared::{RailState, WheelState};

    /// The slice gaps of a yawed wheel (Newton ended on the quadratic model) are the minima over
    /// θ of the exact gap w(θ) − z(u(θ)): a golden-section search over θ never finds a gap
    /// lower by more than 1e-12 m, and the slice's own θ gives back its gap to 1e-12 m. Slices
    /// within 1 mm of the rail (where regions are scanned; far off it, where the rail falls
    /// away, the gap need not be convex in θ and the scan only needs that it is large).
    #[test]
    fn slice_gaps_are_the_minima_over_the_angle() {
        let geo = WheelsetGeometry::standard().expect("geometry");
        let contact = WheelRailContact::new(WheelRailSettings::default(), geo.clone()).expect("contact");
        let rail = RailState {
            cant: 0.025,
            ..Default::default()
        };
        let (mut checked, mut worst) = (0, 0.0f64);
        for (y, yaw) in [(2e-3, 4e-3), (7e-3, -4e-3), (-5e-3, 6e-3)] {
            let st = geo.solve(y, yaw).expect("pose");
            let w = WheelState {
                origin: [0.0, y, st.pose.z],
                angles: [yaw, st.pose.roll, 0.0],
                nominal_radius: 0.46,
                ..Default::default()
            };
            for side in [Side::Left, Side::Right] {
                let wp = contact.wheel_placement(side, &w);
                let rp = contact.rail_placement(side, &rail, 0.0);
                let gap_at = |s: f64, theta: f64| -> Option<f64> {
                    let p = wp.surface_point(&geo.wheel, s, theta)?;
                    let (u, v) = rp.to_profile(&p);
                    Some(v - geo.rail.value(u)?)
                };
                let (a, b) = geo.wheel.domain();
                let samples: Vec<f64> = (0..=120).map(|k| a + (b - a) * k as f64 / 120.0).collect();
                for sl in gap_slices(&geo.wheel, &wp, &geo.rail, &rp, &samples)
                    .into_iter()
                    .flatten()
                    .filter(|sl| sl.gap < 1e-3)
                {
                    let Some(own) = gap_at(sl.s, sl.theta) else { continue };
                    let best = railcosim_profile::golden_min(
                        |t| gap_at(sl.s, t).unwrap_or(f64::INFINITY),
                        sl.theta - 0.05,
                        sl.theta + 0.05,
                        1e-12,
                    );
                    let lowest = gap_at(sl.s, best).unwrap_or(f64::INFINITY);
                    assert!(
                        (own - sl.gap).abs() < 1e-12,
                        "s {}: slice gap {} vs {own} at its θ",
                        sl.s,
                        sl.gap
                    );
                    assert!(
                        lowest > sl.gap - 1e-12,
                        "s {}: gap {} but {lowest} at θ {best}",
                        sl.s,
                        sl.gap
                    );
                    worst = worst.max(sl.gap - lowest);
                    checked += 1;
                }
            }
        }
        assert!(checked > 30, "only {checked} slices checked");
        assert!(worst < 1e-12, "worst {worst}");
    }

    #[test]
    fn the_small_angle_sine_and_cosine_are_libm_s_to_the_last_bits() {
        for k in -2000..=2000 {
            let theta = k as f64 * 1e-4 + 1.234e-7;
            let (s, c) = small_sin_cos(theta);
            let (se, ce) = theta.sin_cos();
            assert!(
                (s - se).abs() <= 4.0 * f64::EPSILON * se.abs().max(1e-300),
                "sin {theta}: {s} vs {se}"
            );
            assert!((c - ce).abs() <= 2.0 * f64::EPSILON, "cos {theta}: {c} vs {ce}");
        }
    }
}
