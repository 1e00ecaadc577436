//! Equations of motion of the coach: the right-hand side ẍ = f(t, x, ẋ) used by the integrator,
//! evaluated in the frame that moves along the track at v0 (displacements from the static
//! equilibrium, inertial axes). See the `coach` module docs for the equations.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

use super::CoachParams;
use super::flexible::{Deformation, FlexState, FlexWheelsets, MAX_MODAL};

/// Number of generalised coordinates: carbody 5, bolsters 2, bogie frames 2 × 6, wheelsets 4 × 6.
pub const NQ: usize = 43;
/// Carbody [y, z, roll, pitch, yaw].
pub const CB: usize = 0;
/// Bolster yaw relative to the carbody, bogie k at BL + k.
pub const BL: usize = 5;
/// Bogie frame k: [x, y, z, roll, pitch, yaw] at BF + 6 k.
pub const BF: usize = 7;
/// Wheelset j: [x, y, z, roll, yaw, spin angle] at WS + 6 j.
pub const WS: usize = 19;

pub type Q = SVector<f64, NQ>;

/// The integrated state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Generalised coordinates (m, rad); the wheelset spin angle is absolute.
    pub q: Q,
    /// Their rates (m/s, rad/s).
    pub v: Q,
    /// Dahl friction states of the bolsters (−1..1).
    pub z: [f64; 2],
    /// Modal coordinates of flexible wheelsets (unused, zero, for rigid ones).
    pub flex: FlexState,
}

impl State {
    /// The coach at rest in its static equilibrium (all coordinates and rates zero).
    pub fn zero() -> Self {
        Self {
            q: Q::zeros(),
            v: Q::zeros(),
            z: [0.0; 2],
            flex: FlexState::default(),
        }
    }
}

/// Linearised contact force of one wheel over a macro step (module docs of `coach`, "Coupling").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelLin {
    pub active: bool,
    /// Force on the wheel and moment about the reference point at t_n, inertial.
    pub f0: Vector3<f64>,
    pub m0: Vector3<f64>,
    /// Reference point relative to the wheelset centre, in frame A (fixed in A during the step).
    pub r_a: Vector3<f64>,
    /// Displacement of that A-fixed point from its nominal moving position at t_n, m.
    pub d0: Vector3<f64>,
    /// Material velocity of the wheel at the point and wheel angular velocity at t_n.
    pub v0: Vector3<f64>,
    pub omega0: Vector3<f64>,
    /// R_A at t_n.
    pub rot0: Matrix3<f64>,
    pub k: Matrix6<f64>,
    pub c: Matrix6<f64>,
    /// Estimated velocity of the rail's material point at the contact (partner), m/s.
    pub v_partner: Vector3<f64>,
    /// Flexible wheelsets, at t_n, frame A: deformation at the contact, rim rotation about x_A,
    /// and their material rates (zero for rigid wheelsets).
    pub def0: Vector3<f64>,
    pub rim0: f64,
    pub def_rate0: Vector3<f64>,
    pub rim_rate0: f64,
}

impl Default for WheelLin {
    fn default() -> Self {
        Self {
            active: false,
            f0: Vector3::zeros(),
            m0: Vector3::zeros(),
            r_a: Vector3::zeros(),
            d0: Vector3::zeros(),
            v0: Vector3::zeros(),
            omega0: Vector3::zeros(),
            rot0: Matrix3::identity(),
            k: Matrix6::zeros(),
            c: Matrix6::zeros(),
            v_partner: Vector3::zeros(),
            def0: Vector3::zeros(),
            rim0: 0.0,
            def_rate0: Vector3::zeros(),
            rim_rate0: 0.0,
        }
    }
}

/// Precomputed geometry of the coach: nominal points, kinematic maps, mass matrices, preloads.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// u_cb = T_cb q_c and u_bl,k = T_bl,k q_c (6-vectors of CoG displacement and small rotation)
    /// with q_c = (cb.y, cb.z, cb.roll, cb.pitch, cb.yaw, bl1.yaw, bl2.yaw).
    pub t_cb: SMatrix<f64, 6, 7>,
    pub t_bl: [SMatrix<f64, 6, 7>; 2],
    /// Inverse of the constant generalised mass matrix of carbody + bolsters.
    pub mc_inv: SMatrix<f64, 7, 7>,
    pub mc: SMatrix<f64, 7, 7>,
    /// Nominal longitudinal positions (from the carbody centre) of bogie k and wheelset j, m.
    pub bogie_x: [f64; 2],
    pub wheelset_x: [f64; 4],
    /// Static force of one secondary spring (vertical, N) and one primary spring.
    pub secondary_preload: f64,
    pub primary_preload: f64,
    /// Static vertical wheel load, N.
    pub wheel_load: f64,
    /// Upper bound of the suspension's eigenfrequencies, rad/s (for the sub-step count).
    pub omega_suspension: f64,
}

/// Position of a point of a small-angle body: u_t + θ × r, and velocity.
#[inline]
fn point(u: &Vector6<f64>, du: &Vector6<f64>, r: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let t = Vector3::new(u[0], u[1], u[2]);
    let th = Vector3::new(u[3], u[4], u[5]);
    let dt = Vector3::new(du[0], du[1], du[2]);
    let dth = Vector3::new(du[3], du[4], du[5]);
    (t + th.cross(r), dt + dth.cross(r))
}

/// Adds a force applied at lever r to a 6-vector of force and moment about the CoG.
#[inline]
fn apply(f: &mut Vector6<f64>, r: &Vector3<f64>, force: &Vector3<f64>) {
    let m = r.cross(force);
    f[0] += force.x;
    f[1] += force.y;
    f[2] += force.z;
    f[3] += m.x;
    f[4] += m.y;
    f[5] += m.z;
}

/// R_A = Rz(ψ) Rx(φ).
#[inline]
pub fn axle_rot(yaw: f64, roll: f64) -> Matrix3<f64> {
    let (sy, cy) = yaw.sin_cos();
    let (sr, cr) = roll.sin_cos();
    Matrix3::new(cy, -sy * cr, sy * sr, sy, cy * cr, -cy * sr, 0.0, sr, cr)
}

/// Angular velocity of frame A, inertial: ψ̇ e_z + φ̇ Rz(ψ) e_x.
#[inline]
pub fn axle_omega(yaw: f64, yaw_dot: f64, roll_dot: f64) -> Vector3<f64> {
    let (sy, cy) = yaw.sin_cos();
    Vector3::new(roll_dot * cy, roll_dot * sy, yaw_dot)
}

/// Small rotation vector of R (vee of its skew part).
#[inline]
pub fn small_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)])
}

/// Piecewise-linear bump stop force magnitude for a deflection magnitude d (m), N.
pub fn bump_force(table: &[(f64, f64)], d: f64) -> f64 {
    if table.is_empty() || d <= table[0].0 {
        return 0.0;
    }
    for w in table.windows(2) {
        let ((x0, f0), (x1, f1)) = (w[0], w[1]);
        if d <= x1 {
            return f0 + (f1 - f0) * (d - x0) / (x1 - x0);
        }
    }
    // Beyond the table: continue with the last segment's slope.
    let n = table.len();
    if n < 2 {
        return table[0].1;
    }
    let ((x0, f0), (x1, f1)) = (table[n - 2], table[n - 1]);
    f1 + (f1 - f0) / (x1 - x0) * (d - x1)
}

impl Geometry {
    pub fn new(p: &CoachParams) -> Self {
        let a = p.bogie_semi_spacing;
        let bogie_x = [a, -a];
        let wheelset_x = [
            a + p.semi_wheelbase,
            a - p.semi_wheelbase,
            -a + p.semi_wheelbase,
            -a - p.semi_wheelbase,
        ];
        let mut t_cb = SMatrix::<f64, 6, 7>::zeros();
        t_cb[(1, 0)] = 1.0;
        t_cb[(2, 1)] = 1.0;
        t_cb[(3, 2)] = 1.0;
        t_cb[(4, 3)] = 1.0;
        t_cb[(5, 4)] = 1.0;
        let mut t_bl = [SMatrix::<f64, 6, 7>::zeros(); 2];
        for (k, t) in t_bl.iter_mut().enumerate() {
            // Bolster CoG relative to the carbody CoG.
            let r = Vector3::new(bogie_x[k], 0.0, p.bolster_height - p.carbody_height);
            // translation = u + θ × r = u − [r]× θ
            let s = r.cross_matrix();
            for c in 0..7 {
                let th = Vector3::new(t_cb[(3, c)], t_cb[(4, c)], t_cb[(5, c)]);
                let tr = Vector3::new(t_cb[(0, c)], t_cb[(1, c)], t_cb[(2, c)]) - s * th;
                for i in 0..3 {
                    t[(i, c)] = tr[i];
                    t[(i + 3, c)] = th[i];
                }
            }
            t[(5, 5 + k)] = 1.0;
        }
        let m_cb = SMatrix::<f64, 6, 6>::from_diagonal(&Vector6::new(
            p.carbody.mass,
            p.carbody.mass,
            p.carbody.mass,
            p.carbody.ixx,
            p.carbody.iyy,
            p.carbody.izz,
        ));
        let m_bl = SMatrix::<f64, 6, 6>::from_diagonal(&Vector6::new(
            p.bolster_mass,
            p.bolster_mass,
            p.bolster_mass,
            0.0,
            0.0,
            p.bolster_izz,
        ));
        let mut mc = t_cb.transpose() * m_cb * t_cb;
        for t in &t_bl {
            mc += t.transpose() * m_bl * t;
        }
        let mc_inv = mc.try_inverse().unwrap_or_else(SMatrix::zeros);
        let g = p.gravity;
        let upper = p.carbody.mass + 2.0 * p.bolster_mass;
        let secondary_preload = upper * g / 4.0;
        let primary_preload = (upper + 2.0 * p.bogie.mass) * g / 8.0;
        let wheel_load = (upper + 2.0 * p.bogie.mass + 4.0 * p.wheelset.mass) * g / 8.0;
        let b1 = p.primary_semi_spacing;
        let l = p.semi_wheelbase;
        let ws_half = 0.5 * p.wheelset.mass;
        let cands = [
            2.0 * p.primary.kx * b1 * b1 / p.wheelset.izz,
            2.0 * p.primary.kz * b1 * b1 / p.wheelset.ixx,
            2.0 * p.primary.kx / ws_half,
            4.0 * p.primary.kx * (b1 * b1 + l * l) / p.bogie.izz,
            4.0 * p.primary.kz * (b1 * b1 + l * l) / p.bogie.ixx.min(p.bogie.iyy),
            4.0 * p.primary.kx / p.bogie.mass,
            p.friction_moment / p.friction_angle / p.bolster_izz,
            2.0 * p.secondary.kx * p.secondary_semi_spacing.powi(2) / p.bolster_izz,
            p.antiroll / p.bogie.ixx,
        ];
        let omega_suspension = cands.iter().fold(0.0f64, |m, &c| m.max(c)).sqrt();
        Self {
            t_cb,
            t_bl,
            mc_inv,
            mc,
            bogie_x,
            wheelset_x,
            secondary_preload,
            primary_preload,
            wheel_load,
            omega_suspension,
        }
    }
}

/// Kinematics of wheelset j from the state: centre displacement (moving frame), R_A, ω_A.
#[derive(Debug, Clone, Copy)]
pub struct WsKin {
    pub u: Vector3<f64>,
    pub du: Vector3<f64>,
    pub rot: Matrix3<f64>,
    pub omega_a: Vector3<f64>,
    pub spin_rate: f64,
}

pub fn ws_kin(q: &Q, v: &Q, j: usize) -> WsKin {
    let i = WS + 6 * j;
    WsKin {
        u: Vector3::new(q[i], q[i + 1], q[i + 2]),
        du: Vector3::new(v[i], v[i + 1], v[i + 2]),
        rot: axle_rot(q[i + 4], q[i + 3]),
        omega_a: axle_omega(q[i + 4], v[i + 4], v[i + 3]),
        spin_rate: v[i + 5],
    }
}

/// Deformation of one wheel's contact section (frame A): displacement, rim rotation about x_A,
/// and their material rates (zero for a rigid wheelset).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SectionDef {
    pub u: Vector3<f64>,
    pub rim: f64,
    pub u_rate: Vector3<f64>,
    pub rim_rate: f64,
}

impl SectionDef {
    /// Side `s` (0 left, 1 right) of a wheelset's deformation.
    pub fn of(d: &Deformation, s: usize) -> Self {
        Self {
            u: d.contact[s],
            rim: d.rim[s],
            u_rate: d.contact_rate[s],
            rim_rate: d.rim_rate[s],
        }
    }
}

/// Contact force and moment (about the wheelset centre) of one wheel at the sub-step state.
pub fn contact_force(lin: &WheelLin, kin: &WsKin, tau: f64) -> (Vector3<f64>, Vector3<f64>) {
    contact_force_def(lin, kin, tau, &SectionDef::default())
}

/// As [`contact_force`] for a wheel whose contact section is deformed by `def`: the
/// linearisation acts on the displacement and velocity of the deformed contact point.
pub fn contact_force_def(lin: &WheelLin, kin: &WsKin, tau: f64, def: &SectionDef) -> (Vector3<f64>, Vector3<f64>) {
    if !lin.active {
        return (Vector3::zeros(), Vector3::zeros());
    }
    let arm = kin.rot * lin.r_a;
    let d = kin.u + arm - lin.r_a + kin.rot * def.u;
    let omega = kin.omega_a + kin.rot * Vector3::new(0.0, kin.spin_rate, 0.0);
    let vp = kin.du + omega.cross(&arm) + kin.rot * def.u_rate;
    let dd = d - lin.d0 - lin.v_partner * tau;
    let e_x = kin.rot.column(0).into_owned();
    let dth = small_rotation(&(kin.rot * lin.rot0.transpose())) + e_x * (def.rim - lin.rim0);
    let e = Vector6::new(dd.x, dd.y, dd.z, dth.x, dth.y, dth.z);
    let dv = vp - lin.v0;
    let dw = omega - lin.omega0 + e_x * (def.rim_rate - lin.rim_rate0);
    let ed = Vector6::new(dv.x, dv.y, dv.z, dw.x, dw.y, dw.z);
    let fm = lin.k * e + lin.c * ed;
    let f = lin.f0 + Vector3::new(fm[0], fm[1], fm[2]);
    let m = lin.m0 + Vector3::new(fm[3], fm[4], fm[5]);
    (f, m + arm.cross(&f))
}

/// Accelerations of all coordinates and rates of the Dahl states at local time tau in the step
/// (rigid wheelsets: the modal coordinates of `s` are not read).
pub fn rhs(p: &CoachParams, g: &Geometry, s: &State, lins: &[WheelLin], tau: f64) -> (Q, [f64; 2]) {
    rhs_flex(p, g, None, s, lins, tau, None)
}

/// As [`rhs`], with flexible wheelsets when `flex` is given: their modal accelerations go to
/// `modal_acc` (the `coach::flexible` module docs).
pub fn rhs_flex(
    p: &CoachParams,
    g: &Geometry,
    flex: Option<&FlexWheelsets>,
    s: &State,
    lins: &[WheelLin],
    tau: f64,
    mut modal_acc: Option<&mut [[f64; MAX_MODAL]; 4]>,
) -> (Q, [f64; 2]) {
    let (q, v) = (&s.q, &s.v);
    let qc = q.fixed_rows::<7>(0).into_owned();
    let vc = v.fixed_rows::<7>(0).into_owned();
    let grav = p.gravity;
    let mut acc = Q::zeros();
    // Carbody and bolsters (small-angle), generalised force on q_c.
    let mut f_cb = Vector6::zeros();
    f_cb[2] -= p.carbody.mass * grav;
    let mut f_bl = [Vector6::zeros(); 2];
    let mut f_bf = [Vector6::zeros(); 2];
    let mut f_ws = [Vector3::zeros(); 4];
    let mut m_ws = [Vector3::zeros(); 4];
    let mut qc_extra = SVector::<f64, 7>::zeros();
    let mut zdot = [0.0; 2];
    let kin: [WsKin; 4] = std::array::from_fn(|j| ws_kin(q, v, j));
    let defs: [Deformation; 4] = match flex {
        Some(fw) => std::array::from_fn(|j| fw.deformation(&s.flex.q[j], &s.flex.v[j], v[WS + 6 * j + 5])),
        None => [Deformation::default(); 4],
    };
    // Primary-suspension forces on each wheelset's journals (frame A), left and right.
    let mut journal_force = [[Vector3::zeros(); 2]; 4];
    for k in 0..2 {
        let u_bl = g.t_bl[k] * qc;
        let du_bl = g.t_bl[k] * vc;
        let i = BF + 6 * k;
        let u_bf = Vector6::from_iterator(q.rows(i, 6).iter().copied());
        let du_bf = Vector6::from_iterator(v.rows(i, 6).iter().copied());
        f_bl[k][2] -= p.bolster_mass * grav;
        f_bf[k][2] -= p.bogie.mass * grav;
        let h_rel = p.secondary_height - p.bogie_height;
        // Secondary suspension, per side.
        for side in [1.0, -1.0] {
            let r_bl = Vector3::new(
                0.0,
                side * p.secondary_semi_spacing,
                p.secondary_height - p.bolster_height,
            );
            let r_bf = Vector3::new(0.0, side * p.secondary_semi_spacing, h_rel);
            let (x_bl, dx_bl) = point(&u_bl, &du_bl, &r_bl);
            let (x_bf, dx_bf) = point(&u_bf, &du_bf, &r_bf);
            let d = x_bl - x_bf;
            let dd = dx_bl - dx_bf;
            let s = &p.secondary;
            let f = Vector3::new(
                -s.kx * d.x - s.cx * dd.x,
                -s.ky * d.y - s.cy * dd.y,
                -s.kz * d.z - s.cz * dd.z + g.secondary_preload,
            );
            apply(&mut f_bl[k], &r_bl, &f);
            apply(&mut f_bf[k], &r_bf, &(-f));
        }
        // Lateral bump stop at the bogie centre, secondary height.
        {
            let r_bl = Vector3::new(0.0, 0.0, p.secondary_height - p.bolster_height);
            let r_bf = Vector3::new(0.0, 0.0, h_rel);
            let (x_bl, _) = point(&u_bl, &du_bl, &r_bl);
            let (x_bf, _) = point(&u_bf, &du_bf, &r_bf);
            let d = x_bl.y - x_bf.y;
            let fy = -d.signum() * bump_force(&p.bump_stop, d.abs());
            if fy != 0.0 {
                let f = Vector3::new(0.0, fy, 0.0);
                apply(&mut f_bl[k], &r_bl, &f);
                apply(&mut f_bf[k], &r_bf, &(-f));
            }
        }
        // Anti-roll bar between bolster (carbody) and bogie frame.
        let mx = -p.antiroll * (u_bl[3] - u_bf[3]);
        f_bl[k][3] += mx;
        f_bf[k][3] -= mx;
        // Dry-friction yaw damping (Dahl), a moment between bolster and carbody on bl.yaw.
        let beta_dot = v[BL + k];
        let z = s.z[k];
        qc_extra[5 + k] -= p.friction_moment * z;
        zdot[k] = if p.friction_moment > 0.0 {
            beta_dot / p.friction_angle * (1.0 - z * beta_dot.signum())
        } else {
            0.0
        };
        // Primary suspension: two wheelsets per bogie, two axleboxes each.
        for a in 0..2 {
            let j = 2 * k + a;
            let lx = if a == 0 { p.semi_wheelbase } else { -p.semi_wheelbase };
            let w = &kin[j];
            for (si, side) in [1.0, -1.0].into_iter().enumerate() {
                let r_bf = Vector3::new(lx, side * p.primary_semi_spacing, p.primary_height - p.bogie_height);
                let r_a = Vector3::new(0.0, side * p.primary_semi_spacing, p.primary_height - p.rolling_radius);
                let (x_bf, dx_bf) = point(&u_bf, &du_bf, &r_bf);
                let arm = w.rot * r_a;
                let mut x_ws = w.u + arm - r_a;
                let mut dx_ws = w.du + w.omega_a.cross(&arm);
                if let Some(fw) = flex {
                    x_ws += w.rot * (defs[j].journal[si] - fw.journal_ref[j][si]);
                    dx_ws += w.rot * defs[j].journal_rate[si];
                }
                let d = x_bf - x_ws;
                let dd = dx_bf - dx_ws;
                let s = &p.primary;
                let f = Vector3::new(
                    -s.kx * d.x - s.cx * dd.x,
                    -s.ky * d.y - s.cy * dd.y,
                    -s.kz * d.z - s.cz * dd.z + g.primary_preload,
                );
                apply(&mut f_bf[k], &r_bf, &f);
                f_ws[j] -= f;
                m_ws[j] -= arm.cross(&f);
                if flex.is_some() {
                    journal_force[j][si] = -(w.rot.transpose() * f);
                }
            }
        }
    }
    // Carbody + bolsters.
    let mut qgen = g.t_cb.transpose() * f_cb + qc_extra;
    for k in 0..2 {
        qgen += g.t_bl[k].transpose() * f_bl[k];
    }
    let ac = g.mc_inv * qgen;
    for i in 0..7 {
        acc[i] = ac[i];
    }
    // Bogie frames.
    for k in 0..2 {
        let i = BF + 6 * k;
        let inv = [
            p.bogie.mass,
            p.bogie.mass,
            p.bogie.mass,
            p.bogie.ixx,
            p.bogie.iyy,
            p.bogie.izz,
        ];
        for c in 0..6 {
            acc[i + c] = f_bf[k][c] / inv[c];
        }
    }
    // Wheelsets: Newton for the centre, Euler in frame A for roll, yaw and spin.
    if !p.hold_wheelsets {
        for j in 0..4 {
            let w = &kin[j];
            let mut f = f_ws[j];
            let mut m = m_ws[j];
            f.z -= p.wheelset.mass * grav;
            let mut contact_a = [Vector3::zeros(); 2];
            for side in 0..2 {
                if let Some(lin) = lins.get(2 * j + side) {
                    let (fc, mc) = contact_force_def(lin, w, tau, &SectionDef::of(&defs[j], side));
                    f += fc;
                    m += mc;
                    if flex.is_some() {
                        contact_a[side] = w.rot.transpose() * fc;
                    }
                }
            }
            if let (Some(fw), Some(acc_m)) = (flex, modal_acc.as_deref_mut()) {
                let mut wgen = [0.0; MAX_MODAL];
                fw.forces(&contact_a, &journal_force[j], &mut wgen);
                fw.accelerations(&s.flex.q[j], &s.flex.v[j], v[WS + 6 * j + 5], &wgen, &mut acc_m[j]);
            }
            let i = WS + 6 * j;
            let roll = q[i + 3];
            let (roll_dot, yaw_dot, spin) = (v[i + 3], v[i + 4], v[i + 5]);
            acc[i] = f.x / p.wheelset.mass;
            acc[i + 1] = f.y / p.wheelset.mass;
            acc[i + 2] = f.z / p.wheelset.mass;
            let (sr, cr) = roll.sin_cos();
            let m_a = w.rot.transpose() * m;
            let wv = Vector3::new(roll_dot, yaw_dot * sr, yaw_dot * cr);
            let (ix, iy, iz) = (p.wheelset.ixx, p.wheelset.iyy, p.wheelset.izz);
            let l = Vector3::new(ix * wv.x, iy * (wv.y + spin), iz * wv.z);
            let gyro = wv.cross(&l);
            let dw1 = (m_a.x - gyro.x) / ix;
            let dw3 = (m_a.z - gyro.z) / iz;
            let roll_dd = dw1;
            let yaw_dd = (dw3 + yaw_dot * roll_dot * sr) / cr;
            let dw2 = yaw_dd * sr + yaw_dot * roll_dot * cr;
            let spin_dd = (m_a.y - gyro.y) / iy - dw2;
            acc[i + 3] = roll_dd;
            acc[i + 4] = yaw_dd;
            acc[i + 5] = spin_dd;
        }
    }
    (acc, zdot)
}

/// Kinetic energy plus the elastic energy of the suspension relative to the static state
/// (gravity and preloads cancel to first order at equilibrium and exactly for the linear
/// small-angle bodies), J. Used by the energy test with held wheelsets.
pub fn energy(p: &CoachParams, g: &Geometry, s: &State) -> f64 {
    let (q, v) = (&s.q, &s.v);
    let qc = q.fixed_rows::<7>(0).into_owned();
    let vc = v.fixed_rows::<7>(0).into_owned();
    let mut e = 0.5 * (vc.transpose() * g.mc * vc)[0];
    let kin: [WsKin; 4] = std::array::from_fn(|j| ws_kin(q, v, j));
    for k in 0..2 {
        let i = BF + 6 * k;
        let m = [
            p.bogie.mass,
            p.bogie.mass,
            p.bogie.mass,
            p.bogie.ixx,
            p.bogie.iyy,
            p.bogie.izz,
        ];
        for c in 0..6 {
            e += 0.5 * m[c] * v[i + c] * v[i + c];
        }
        let u_bl = g.t_bl[k] * qc;
        let u_bf = Vector6::from_iterator(q.rows(i, 6).iter().copied());
        let zero = Vector6::zeros();
        for side in [1.0, -1.0] {
            let r_bl = Vector3::new(
                0.0,
                side * p.secondary_semi_spacing,
                p.secondary_height - p.bolster_height,
            );
            let r_bf = Vector3::new(
                0.0,
                side * p.secondary_semi_spacing,
                p.secondary_height - p.bogie_height,
            );
            let d = point(&u_bl, &zero, &r_bl).0 - point(&u_bf, &zero, &r_bf).0;
            let s = &p.secondary;
            e += 0.5 * (s.kx * d.x * d.x + s.ky * d.y * d.y + s.kz * d.z * d.z);
        }
        e += 0.5 * p.antiroll * (u_bl[3] - u_bf[3]).powi(2);
        for a in 0..2 {
            let j = 2 * k + a;
            let lx = if a == 0 { p.semi_wheelbase } else { -p.semi_wheelbase };
            let w = &kin[j];
            for side in [1.0, -1.0] {
                let r_bf = Vector3::new(lx, side * p.primary_semi_spacing, p.primary_height - p.bogie_height);
                let r_a = Vector3::new(0.0, side * p.primary_semi_spacing, p.primary_height - p.rolling_radius);
                let x_ws = w.u + w.rot * r_a - r_a;
                let d = point(&u_bf, &zero, &r_bf).0 - x_ws;
                let s = &p.primary;
                e += 0.5 * (s.kx * d.x * d.x + s.ky * d.y * d.y + s.kz * d.z * d.z);
            }
        }
    }
    // Gravity and preload work: zero at q = 0 and linear in the small-angle coordinates, so
    // their sum is identically zero for the suspension bodies (equilibrium).
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bump_stop_table_is_interpolated_and_extrapolated() {
        let t = CoachParams::default().bump_stop;
        assert_eq!(bump_force(&t, 0.020), 0.0);
        assert_eq!(bump_force(&t, 0.025), 0.0);
        assert!((bump_force(&t, 0.030) - 600.0).abs() < 1e-9);
        assert!((bump_force(&t, 0.045) - 14_900.0).abs() < 1e-6);
        assert!((bump_force(&t, 0.065) - 230e3).abs() < 1e-6);
        assert!((bump_force(&t, 0.070) - 430.8e3).abs() < 1e-6);
    }

    #[test]
    fn wheelset_gyroscopic_roll_and_exact_kinematics() {
        // Undamped, centred, only wheelset 1 yawing while spinning: no suspension moment acts
        // at this instant, so I_xx φ̈ = ψ̇ I_yy χ̇ (the rate of change of the spin momentum).
        let p = CoachParams::default().undamped();
        let g = Geometry::new(&p);
        let mut s = State::zero();
        let (yaw_rate, spin) = (0.2, 240.0);
        s.v[WS + 4] = yaw_rate;
        s.v[WS + 5] = spin;
        let (acc, _) = rhs(&p, &g, &s, &[], 0.0);
        let expect = yaw_rate * p.wheelset.iyy * spin / p.wheelset.ixx;
        assert!(
            (acc[WS + 3] - expect).abs() < 1e-9 * expect,
            "{} vs {expect}",
            acc[WS + 3]
        );
        assert!(acc[WS + 4].abs() < 1e-9 && acc[WS + 5].abs() < 1e-9);
        // R_A = Rz(ψ) Rx(φ) agrees with the shared frames.
        let r = axle_rot(0.1, -0.03);
        let f = railcosim_shared::frames::axle_rotation(0.1, -0.03);
        assert!((r - f).norm() < 1e-15);
        let w = axle_omega(0.1, 0.5, 0.2);
        assert!((w - Vector3::new(0.2 * 0.1f64.cos(), 0.2 * 0.1f64.sin(), 0.5)).norm() < 1e-15);
    }

    #[test]
    fn preloads_hold_every_body_at_rest() {
        let p = CoachParams::default();
        let g = Geometry::new(&p);
        let s = State::zero();
        // Each wheel carries Q straight up at its tape circle.
        let lins: Vec<WheelLin> = (0..8)
            .map(|i| {
                let side = if i % 2 == 0 { 1.0 } else { -1.0 };
                WheelLin {
                    active: true,
                    f0: Vector3::new(0.0, 0.0, g.wheel_load),
                    r_a: Vector3::new(0.0, side * 0.75, -0.46),
                    ..Default::default()
                }
            })
            .collect();
        let (acc, _) = rhs(&p, &g, &s, &lins, 0.0);
        assert!(acc.amax() < 1e-9, "{acc}");
    }
}

/// Total mechanical energy in the frame moving at v0, J: kinetic energy of all bodies (wheelset
/// rotation with the spin, exact), elastic energy of the springs with their preloads
/// (½ dᵀK d − Pᵀd per element, anti-roll bar), and gravity (m g Δz of every CoG). The bump stops
/// and contact potentials are not included (add the contact's own). Unlike [`energy`] this needs
/// no cancellation argument, so it also holds for the free, exactly rotating wheelsets.
pub fn total_energy(p: &CoachParams, g: &Geometry, s: &State) -> f64 {
    let (q, v) = (&s.q, &s.v);
    let qc = q.fixed_rows::<7>(0).into_owned();
    let vc = v.fixed_rows::<7>(0).into_owned();
    let grav = p.gravity;
    let mut e = 0.5 * (vc.transpose() * g.mc * vc)[0];
    e += p.carbody.mass * grav * q[CB + 1];
    let kin: [WsKin; 4] = std::array::from_fn(|j| ws_kin(q, v, j));
    let zero = Vector6::zeros();
    for k in 0..2 {
        let i = BF + 6 * k;
        let m = [
            p.bogie.mass,
            p.bogie.mass,
            p.bogie.mass,
            p.bogie.ixx,
            p.bogie.iyy,
            p.bogie.izz,
        ];
        for c in 0..6 {
            e += 0.5 * m[c] * v[i + c] * v[i + c];
        }
        let u_bl = g.t_bl[k] * qc;
        let u_bf = Vector6::from_iterator(q.rows(i, 6).iter().copied());
        e += p.bolster_mass * grav * u_bl[2] + p.bogie.mass * grav * u_bf[2];
        for side in [1.0, -1.0] {
            let r_bl = Vector3::new(
                0.0,
                side * p.secondary_semi_spacing,
                p.secondary_height - p.bolster_height,
            );
            let r_bf = Vector3::new(
                0.0,
                side * p.secondary_semi_spacing,
                p.secondary_height - p.bogie_height,
            );
            let d = point(&u_bl, &zero, &r_bl).0 - point(&u_bf, &zero, &r_bf).0;
            let s2 = &p.secondary;
            e += 0.5 * (s2.kx * d.x * d.x + s2.ky * d.y * d.y + s2.kz * d.z * d.z) - g.secondary_preload * d.z;
        }
        e += 0.5 * p.antiroll * (u_bl[3] - u_bf[3]).powi(2);
        for a in 0..2 {
            let j = 2 * k + a;
            let lx = if a == 0 { p.semi_wheelbase } else { -p.semi_wheelbase };
            let w = &kin[j];
            for side in [1.0, -1.0] {
                let r_bf = Vector3::new(lx, side * p.primary_semi_spacing, p.primary_height - p.bogie_height);
                let r_a = Vector3::new(0.0, side * p.primary_semi_spacing, p.primary_height - p.rolling_radius);
                let x_ws = w.u + w.rot * r_a - r_a;
                let d = point(&u_bf, &zero, &r_bf).0 - x_ws;
                let s1 = &p.primary;
                e += 0.5 * (s1.kx * d.x * d.x + s1.ky * d.y * d.y + s1.kz * d.z * d.z) - g.primary_preload * d.z;
            }
        }
    }
    for (j, w) in kin.iter().enumerate() {
        let i = WS + 6 * j;
        let roll = q[i + 3];
        let (yaw_dot, roll_dot, spin) = (v[i + 4], v[i + 3], v[i + 5]);
        let (sr, cr) = roll.sin_cos();
        let wv = Vector3::new(roll_dot, yaw_dot * sr, yaw_dot * cr);
        e += 0.5 * p.wheelset.mass * w.du.norm_squared();
        e += 0.5
            * (p.wheelset.ixx * wv.x * wv.x + p.wheelset.iyy * (wv.y + spin).powi(2) + p.wheelset.izz * wv.z * wv.z);
        e += p.wheelset.mass * grav * w.u.z;
    }
    e
}
