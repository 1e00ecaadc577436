//! A simple, physically sensible stand-in wheel–rail contact for the coach's tests: a conical
//! wheel with a steep flange on a knife-edge rail, Hertzian normal force, linear creep with
//! Johnson–Vermeulen saturation. It only talks through the [`ContactModel`] interface, so the
//! coach can be exercised before the real profiles, geometry and FASTSIM/BEM are merged; they
//! plug in the same way.
//!
//! # Geometry (frame A of the wheelset, inertial output)
//!
//! The rail has two knife edges, both lines along x: the rail top at the rail profile origin
//! (nominally at y = ±`rail_half_spacing`, z = 0, moved by `RailState.displacement`, tread
//! contact) and the gauge corner, `corner_offset` towards the track
//! centre and `corner_depth` below the top in the rail's canted section frame (flange contact).
//! The wheel is a surface of revolution about A's y axis. With q a rail point in A, s = +1 left,
//! −1 right, y_0 the lateral offset of the wheel's profile origin (`WheelState.section_origin`,
//! tape circle) and u = s q_y − y_0 the lateral profile coordinate (positive towards the field
//! side), ρ = sqrt(q_x² + q_z²):
//!
//! - tread: a cone r(u) = r0 − λ u, approach along the normal δ_t = (r(u_top) − ρ_top) cos γ_t
//!   (γ_t = atan λ), normal into the wheel n = R_A (cos γ_t e_in − s sin γ_t ŷ), e_in the unit
//!   vector from the point towards the axle in the meridional plane (so that a normal force has
//!   no moment about the axle, also when the wheelset yaws);
//! - flange: a straight face at the flange angle γ_f in the profile plane, passing
//!   `flange_clearance` u_f inside the gauge corner when the wheelset is centred:
//!   u_face(ρ) = −w_c − u_f − (ρ − r0 − h_c) / tan γ_f; approach δ_f = (u_face(ρ_c) − u_c) sin γ_f,
//!   normal n = R_A (cos γ_f e_in − s sin γ_f ŷ). Flange contact starts at a lateral shift of u_f.
//!
//! Tread and flange may touch at once (two patches). The resultant is given about the tread point.
//!
//! # Forces on the wheel (inertial, about the contact point)
//!
//! - normal: Fn = c_H δ^{3/2}, c_H chosen so that the linearised stiffness dFn/dδ = 1.5 Fn / δ equals
//!   `k_nominal` at the nominal load `q_nominal` (1e9 N/m at 56 kN: δ0 = 84 µm);
//! - creepages ξ = (v_w − v_r)·t1 / v0, η = (v_w − v_r)·t2 / v0 with the material velocities of the
//!   wheel (including spin) and the rail at the contact point, t1 = the wheel's rolling direction
//!   projected into the contact plane, t2 = n × t1;
//! - linear creep F = −f11 ξ t1 − f22 η t2 with f11, f22 ∝ (Fn/Q)^{2/3} (spin creep neglected),
//!   saturated after Johnson–Vermeulen: |F| = μ Fn (w − w²/3 + w³/27) for w = |F_lin|/(μ Fn) < 3,
//!   μ Fn beyond.
//!
//! # Linearisation (`has_linearisation = 1`)
//!
//! With respect to the translation and velocity of the wheel's material point at the reference
//! point relative to the rail (the convention of `coach`): per patch K = −(dFn/dδ) n nᵀ and
//! C = −s_f (f11/v0 t1 t1ᵀ + f22/v0 t2 t2ᵀ) with s_f the saturation's secant factor, summed; the
//! moment rows carry the patch's lever about the reference point; the rotation columns are zero.

//!
//! # With the coach
//!
//! Its stability with the coach (time-domain onset of hunting, linear stability on fixed and
//! rigid rails) is measured by `examples/coach_sweep.rs` and `examples/coach_eigen.rs`; the
//! figures are in docs/standin-contact.md.

use nalgebra::{Matrix3, Vector3};
use railcosim_shared::frames::{arr, axle_rotation, section_rotation, v3};
use railcosim_shared::{ContactModel, ContactResult, ModelError, Patch, RailState, WheelState};

/// Parameters of the stand-in contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandinContact {
    /// Tread conicity λ (-).
    pub conicity: f64,
    /// Flange clearance u_f: lateral gap between flange face and gauge corner when centred, m.
    pub flange_clearance: f64,
    /// Gauge corner of the rail: lateral offset towards the track centre and depth below the
    /// rail top, in the rail's (canted) section frame, m.
    pub corner_offset: f64,
    pub corner_depth: f64,
    /// Flange contact angle γ_f, rad.
    pub flange_angle: f64,
    /// Nominal wheel load Q for the Hertz constant and the creep coefficients, N.
    pub q_nominal: f64,
    /// Linearised normal stiffness at the nominal load, N/m.
    pub k_nominal: f64,
    /// Creep coefficients at the nominal load, N.
    pub f11: f64,
    pub f22: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Lateral position of the rail tops (knife edges) at rest, ±m.
    pub rail_half_spacing: f64,
}

impl Default for StandinContact {
    fn default() -> Self {
        Self {
            conicity: 0.15,
            flange_clearance: 0.007,
            corner_offset: 0.035,
            corner_depth: 0.014,
            flange_angle: 70f64.to_radians(),
            q_nominal: 56.0e3,
            rail_half_spacing: 0.75,
            k_nominal: 1.0e9,
            f11: 9.0e6,
            f22: 8.0e6,
            mu: 0.3,
        }
    }
}

impl StandinContact {
    /// Approach δ0 at the nominal load, m.
    pub fn nominal_approach(&self) -> f64 {
        1.5 * self.q_nominal / self.k_nominal
    }

    /// Hertz constant c_H of Fn = c_H δ^{3/2}, N/m^{3/2}.
    pub fn hertz_constant(&self) -> f64 {
        self.q_nominal / self.nominal_approach().powf(1.5)
    }

    /// The rail profile origin (inertial) and the rail section's rotation: nominal position
    /// and inclination toward the track centre, moved by the published displacement and
    /// rotation.
    pub fn rail_frame(&self, side: f64, rail: &RailState) -> (Vector3<f64>, Matrix3<f64>) {
        let d = v3(rail.displacement);
        let origin = Vector3::new(rail.track_x, side * self.rail_half_spacing, 0.0) + d;
        let roll = rail.rotation[0] + side * rail.cant.atan();
        (origin, section_rotation([rail.rotation[2], roll, rail.rotation[1]]))
    }

    /// Solves one wheel's contact.
    pub fn evaluate(&self, contact: u8, wheel: &WheelState, rail: &RailState, speed: f64) -> ContactResult {
        let side = if contact.is_multiple_of(2) { 1.0 } else { -1.0 };
        let r_a = axle_rotation(wheel.angles[0], wheel.angles[1]);
        let o = v3(wheel.origin);
        let r0 = wheel.nominal_radius;
        let y0 = side * wheel.section_origin[1];
        let (rail_origin, r_rail) = self.rail_frame(side, rail);
        // Tread: knife edge on the rail top at the wheel's longitudinal position.
        let p_top = Vector3::new(o.x, rail_origin.y, rail_origin.z);
        // Flange: the gauge corner, inside the rail head (towards the track centre).
        let p_corner = p_top + r_rail * Vector3::new(0.0, -side * self.corner_offset, -self.corner_depth);
        let mut result = ContactResult {
            contact: contact as u32,
            reference_point: arr(&p_top),
            has_linearisation: 1,
            ..Default::default()
        };
        let ctx = Ctx {
            side,
            r_a,
            o,
            omega: v3(wheel.angular_velocity) + r_a * Vector3::new(0.0, wheel.spin_rate, 0.0),
            v_o: v3(wheel.velocity),
            rail,
            rail_origin,
            v0: speed.max(1e-3),
            r0,
        };
        let mut sums = Sums::default();
        let mut n_patches = 0usize;
        // Tread patch.
        {
            let q = r_a.transpose() * (p_top - o);
            let u = side * q.y - y0;
            let radius = r0 - self.conicity * u;
            // Approach along the normal: the radial gap times cos γ.
            let gamma = self.conicity.atan();
            let delta = (radius - (q.x * q.x + q.z * q.z).sqrt()) * gamma.cos();
            let n = r_a * meridional_normal(&q, side, gamma);
            if delta > 0.0 {
                let pa = self.patch(&ctx, p_top, n, delta, radius, self.conicity.atan());
                sums.add(&pa, p_top);
                result.patches[n_patches] = pa.patch;
                n_patches += 1;
            }
        }
        // Flange patch: overlap of the gauge corner with the flange face (a line at the flange
        // angle in the wheel's profile plane, `flange_clearance` inside the corner when centred).
        {
            let q = r_a.transpose() * (p_corner - o);
            let u = side * q.y - y0;
            let rho = (q.x * q.x + q.z * q.z).sqrt();
            let t = self.flange_angle.tan();
            let u_face = -self.corner_offset - self.flange_clearance - (rho - (r0 + self.corner_depth)) / t;
            let delta = (u_face - u) * self.flange_angle.sin();
            let n = r_a * meridional_normal(&q, side, self.flange_angle);
            if delta > 0.0 {
                let radius = rho;
                let pa = self.patch(&ctx, p_corner, n, delta, radius, self.flange_angle);
                sums.add(&pa, p_top);
                result.patches[n_patches] = pa.patch;
                n_patches += 1;
            }
        }
        for r in 0..3 {
            for c in 0..3 {
                result.stiffness[r][c] = sums.k_tt[(r, c)];
                result.damping[r][c] = sums.c_tt[(r, c)];
                result.stiffness[r + 3][c] = sums.k_rt[(r, c)];
                result.damping[r + 3][c] = sums.c_rt[(r, c)];
            }
        }
        result.n_patches = n_patches as u32;
        result.force = arr(&sums.force);
        result.moment = arr(&sums.moment);
        result
    }

    /// Forces and linearisation of one patch at point p with normal n and approach delta.
    fn patch(&self, c: &Ctx, p: Vector3<f64>, n: Vector3<f64>, delta: f64, radius: f64, angle: f64) -> PatchOut {
        let c_h = self.hertz_constant();
        let fn_ = c_h * delta.powf(1.5);
        let kn = 1.5 * c_h * delta.sqrt();
        let ex = c.r_a * Vector3::x();
        let t1 = (ex - n * ex.dot(&n)).normalize();
        let t2 = n.cross(&t1);
        let v_w = c.v_o + c.omega.cross(&(p - c.o));
        let v_r = v3(c.rail.velocity) + v3(c.rail.angular_velocity).cross(&(p - c.rail_origin));
        let slip = v_w - v_r;
        let xi = slip.dot(&t1) / c.v0;
        let eta = slip.dot(&t2) / c.v0;
        let scale = (fn_ / self.q_nominal).powf(2.0 / 3.0);
        let (f11, f22) = (self.f11 * scale, self.f22 * scale);
        let fx_lin = -f11 * xi;
        let fy_lin = -f22 * eta;
        let f_lin = (fx_lin * fx_lin + fy_lin * fy_lin).sqrt();
        let cap = self.mu * fn_;
        let w = f_lin / cap;
        let factor = if f_lin < 1e-12 {
            1.0
        } else if w < 3.0 {
            cap * (w - w * w / 3.0 + w * w * w / 27.0) / f_lin
        } else {
            cap / f_lin
        };
        let (fx, fy) = (fx_lin * factor, fy_lin * factor);
        let force = n * fn_ + t1 * fx + t2 * fy;
        let k: Matrix3<f64> = -kn * n * n.transpose();
        let d: Matrix3<f64> = -factor * (f11 / c.v0 * t1 * t1.transpose() + f22 / c.v0 * t2 * t2.transpose());
        // Hertz patch, circular equivalent: a² = R δ with R ≈ sqrt(r0 · 0.3 m).
        let a = ((c.r0 * 0.3f64).sqrt() * delta).sqrt();
        let area = std::f64::consts::PI * a * a;
        let pmax = 1.5 * fn_ / area;
        let slip_speed = (slip - n * slip.dot(&n)).norm();
        let tau = (fx * fx + fy * fy).sqrt();
        let _ = c.side;
        PatchOut {
            force,
            k,
            d,
            patch: Patch {
                point: arr(&p),
                normal: arr(&n),
                normal_force: fn_,
                fx,
                fy,
                mz: 0.0,
                creepage: [xi, eta, 0.0],
                contact_angle: angle,
                rolling_radius: radius,
                area_m2: area,
                pmax_pa: pmax,
                half_length_m: a,
                half_width_m: a,
                // Peak traction (Hertzian 1.5 × mean) times the rigid slip speed: an upper bound.
                max_power_density_w_m2: 1.5 * tau / area * slip_speed,
                total_power_w: tau * slip_speed,
                n_contact: 1,
                n_slip: 0,
            },
        }
    }
}

/// The patches' forces summed about the reference point, with their linearisation: force and
/// moment, and the translational (tt) and rotational-from-translational (rt) blocks of the
/// stiffness and damping.
#[derive(Default)]
struct Sums {
    force: Vector3<f64>,
    moment: Vector3<f64>,
    k_tt: Matrix3<f64>,
    c_tt: Matrix3<f64>,
    k_rt: Matrix3<f64>,
    c_rt: Matrix3<f64>,
}

impl Sums {
    /// Adds one patch, its force acting at its point, about `reference`.
    fn add(&mut self, pa: &PatchOut, reference: Vector3<f64>) {
        let arm = v3(pa.patch.point) - reference;
        self.force += pa.force;
        self.moment += arm.cross(&pa.force);
        self.k_tt += pa.k;
        self.c_tt += pa.d;
        let s = arm.cross_matrix();
        self.k_rt += s * pa.k;
        self.c_rt += s * pa.d;
    }
}

/// Normal into the wheel at the point q (frame A) of a surface of revolution about A's y axis
/// whose profile has the contact angle γ there: cos γ (radially towards the axle) − s sin γ ŷ.
/// It lies in the meridional plane through q, so a normal force has no moment about the axle.
fn meridional_normal(q: &Vector3<f64>, side: f64, gamma: f64) -> Vector3<f64> {
    let rho = (q.x * q.x + q.z * q.z).sqrt().max(1e-12);
    let inward = Vector3::new(-q.x / rho, 0.0, -q.z / rho);
    inward * gamma.cos() + Vector3::new(0.0, -side * gamma.sin(), 0.0)
}

struct Ctx<'a> {
    side: f64,
    r_a: Matrix3<f64>,
    o: Vector3<f64>,
    omega: Vector3<f64>,
    v_o: Vector3<f64>,
    rail: &'a RailState,
    rail_origin: Vector3<f64>,
    v0: f64,
    r0: f64,
}

struct PatchOut {
    force: Vector3<f64>,
    k: Matrix3<f64>,
    d: Matrix3<f64>,
    patch: Patch,
}

impl ContactModel for StandinContact {
    fn solve(
        &mut self,
        _n: u64,
        contact: u8,
        wheel: &WheelState,
        rail: &RailState,
        speed: f64,
    ) -> Result<ContactResult, ModelError> {
        crate::error::check_speed("stand-in", speed)?;
        Ok(self.evaluate(contact, wheel, rail, speed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wheel(y: f64, z: f64, side: f64) -> WheelState {
        WheelState {
            origin: [0.0, y, z],
            velocity: [30.0, 0.0, 0.0],
            spin_rate: 30.0 / 0.46,
            section_origin: [0.0, side * 0.75, -0.46],
            nominal_radius: 0.46,
            ..Default::default()
        }
    }

    fn rail(_side: f64) -> RailState {
        RailState::default()
    }

    #[test]
    fn nominal_load_at_nominal_approach_and_stiffness() {
        let c = StandinContact::default();
        let cos_t = 0.15f64.atan().cos();
        let d0 = c.nominal_approach() / cos_t;
        let r = c.evaluate(0, &wheel(0.0, 0.46 - d0, 1.0), &rail(1.0), 30.0);
        assert!((r.patches[0].normal_force - 56e3).abs() < 1e-6 * 56e3);
        // dFn/dz of the wheel = K_zz ≈ −k_nominal (normal tilted by the conicity).
        let kzz = r.stiffness[2][2];
        assert!((kzz + 1e9 / (1.0 + 0.15f64.powi(2))).abs() < 1e5, "{kzz}");
        // Finite difference check of the stiffness.
        let e = 1e-8;
        let r2 = c.evaluate(0, &wheel(0.0, 0.46 - d0 + e, 1.0), &rail(1.0), 30.0);
        let fd = (r2.force[2] - r.force[2]) / e;
        assert!((fd - kzz).abs() < 1e-3 * kzz.abs(), "{fd} vs {kzz}");
    }

    #[test]
    fn flange_pushes_back_towards_the_centre() {
        let c = StandinContact::default();
        let d0 = c.nominal_approach();
        // Left wheel, wheelset shifted 8 mm to the left: flange contact, force towards −y.
        // (raised by the cone's radius increase so that the tread carries about Q)
        let r = c.evaluate(0, &wheel(0.008, 0.46 - d0 + 0.15 * 0.008, 1.0), &rail(1.0), 30.0);
        assert_eq!(r.n_patches, 2, "tread and flange");
        assert!(r.patches[1].contact_angle > 1.0);
        assert!(r.force[1] < -0.5 * r.force[2], "{:?}", r.force);
        // Right wheel, shifted 8 mm to the right: force towards +y.
        let r = c.evaluate(1, &wheel(-0.008, 0.46 - d0 + 0.15 * 0.008, -1.0), &rail(-1.0), 30.0);
        assert!(r.force[1] > 0.5 * r.force[2], "{:?}", r.force);
    }
}
