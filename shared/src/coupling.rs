//! Small linear algebra of the explicit coupling that vehicle and track share: recovering the
//! relative normal displacement of a wheel–rail contact from a change of its normal force and
//! the contact's linearised stiffness (inertial frame, SI), and the contact damping each side
//! integrates against.
//!
//! # The damping of the relative motion, shared by two sides that step at once
//!
//! Vehicle and track advance the same step in parallel, each with the contact force
//! F_n + K e + C ė linearised about step n, where ė is the change of *its own* velocity: it
//! cannot know the partner's. For the creep damping C (the contact's ∂F/∂v, about f/V) this
//! is an implicit step against a partner held at constant velocity. Two bodies of masses m₁,
//! m₂ on a damper c, each side implicit with a coefficient c_s: m_i Δv_i = ±h (F_n − c_s Δv_i),
//! F_n = −c v_rel, so the relative velocity changes per step by the factor
//!
//!   f = 1 − r₁/(1 + σ r₁) − r₂/(1 + σ r₂),  r_i = h c / m_i,  σ = c_s / c.
//!
//! With σ = 1 (each side takes the whole damping) f tends to −1 when both bodies are light
//! (r_i ≫ 1): an undamped period-2 oscillation. That is what the FF configuration showed with
//! the BEM at 1e-4 s — the rim section and the rail head alternating their lateral velocities
//! every step, the lateral creep force ±2.06 kN at 5 kHz about its mean of −0.37 kN, and the
//! BEM's warm starts useless (19–20 tangential iterations every step instead of 2–6). The
//! exact coefficient is c (1 + m_own/m_partner): the partner's velocity change is −m_own/
//! m_partner times one's own. Neither side knows the other's mobility at the contact, so each
//! assumes an equal one, σ = [`PARTNER_DAMPING_FACTOR`] = 2: then each term lies in [0, 1/2)
//! and f in (0, 1] for every pair of masses — the relative velocity decays and never changes
//! sign. For a heavy body (r ≪ 1) σ enters only at O(r²): the RR limit cycle at 1e-4 s
//! moves by 0.08 % in amplitude and its peak flange force by 0.24 % (docs/coupling.md), the
//! stand-in coach's at 432 km/h lies 0.65 % off its h/4 value at h = 1e-4 s (σ = 1: 0.47 %),
//! and at the `hunting` scenario's 5e-4 s the step's artefact of a critical speed near
//! 200 km/h is gone. The stiffness K is not scaled (the normal direction has its partner's
//! motion from the change of the normal force, [`normal_solve`]).

/// Relative displacement x in the span of the patch normals with K_tt x = ΔF in that span:
/// a = (Nᵀ K N)⁻¹ Nᵀ ΔF, x = N a (the pseudo-inverse of K_tt = −Σ k_j n_j n_jᵀ, at the cost of a
/// 2×2 solve). None when the restricted stiffness is singular.
pub fn normal_solve(
    normals: &[nalgebra::Vector3<f64>],
    k_tt: &nalgebra::Matrix3<f64>,
    df: &nalgebra::Vector3<f64>,
) -> Option<nalgebra::Vector3<f64>> {
    match normals {
        [n] => {
            let k = n.dot(&(k_tt * n));
            (k.abs() > 1e-6 * k_tt.norm() && k != 0.0).then(|| n * (n.dot(df) / k))
        }
        [a, b] => {
            let m = nalgebra::Matrix2::new(
                a.dot(&(k_tt * a)),
                a.dot(&(k_tt * b)),
                b.dot(&(k_tt * a)),
                b.dot(&(k_tt * b)),
            );
            let det = m.determinant();
            if det.abs() <= 1e-12 * m.norm_squared() || det == 0.0 {
                return None;
            }
            let c = m.try_inverse()? * nalgebra::Vector2::new(a.dot(df), b.dot(df));
            Some(a * c[0] + b * c[1])
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    /// Two masses on a damper c, stepped as vehicle and track step them: each side implicit
    /// in its own velocity with the coefficient σ c, the partner held. The relative velocity
    /// against the exact decay exp(−h c (1/m₁ + 1/m₂)) per step.
    fn relative_velocity_factor(m1: f64, m2: f64, sigma: f64) -> (f64, f64) {
        let (c, h) = (1.2e5, 1e-4);
        let (mut v1, mut v2) = (1.0, 0.0);
        let f = -c * (v1 - v2);
        v1 += h * f / (m1 + h * sigma * c);
        v2 -= h * f / (m2 + h * sigma * c);
        (v1 - v2, (-h * c * (1.0 / m1 + 1.0 / m2)).exp())
    }

    #[test]
    fn the_shared_damping_never_turns_the_relative_velocity_round() {
        // Light against light (rim section and rail head, a few kg): with the whole damping
        // on each side the relative velocity flips sign every step, undamped in the limit.
        let (f1, _) = relative_velocity_factor(1.0, 1.0, 1.0);
        assert!(f1 < -0.8, "sigma = 1: factor {f1}");
        // With the partner assumed equal and opposite it decays without a change of sign, for
        // every pair of masses from 0.01 kg to 100 t.
        let masses = [1e-2, 0.1, 1.0, 6.0, 30.0, 89.0, 1.5e3, 1e5];
        for &m1 in &masses {
            for &m2 in &masses {
                let (f, exact) = relative_velocity_factor(m1, m2, PARTNER_DAMPING_FACTOR);
                assert!(f > 0.0 && f <= 1.0, "m1 = {m1}, m2 = {m2}: factor {f}");
                // Heavy bodies (h c / m small): first-order accurate, like the exact decay.
                if 1.2e5 * 1e-4 * (1.0 / m1 + 1.0 / m2) < 0.05 {
                    assert!((f - exact).abs() < 2e-3, "m1 = {m1}, m2 = {m2}: {f} vs {exact}");
                }
            }
        }
    }

    #[test]
    fn recovers_the_displacement_of_one_and_two_patches() {
        let n1 = Vector3::new(0.0, -0.025, 1.0).normalize();
        let n2 = Vector3::new(0.0, -0.94, 0.34).normalize();
        let k: Matrix3<f64> = -(n1 * n1.transpose() * 2e9 + n2 * n2.transpose() * 1e9);
        let x = n1 * 3e-6 + n2 * -1e-6;
        let df = k * x;
        let got = normal_solve(&[n1, n2], &k, &df).unwrap();
        assert!((got - x).norm() < 1e-15, "{got:?}");
        let k1: Matrix3<f64> = n1 * n1.transpose() * -2e9;
        let got = normal_solve(&[n1], &k1, &(k1 * n1 * 2e-6)).unwrap();
        assert!((got - n1 * 2e-6).norm() < 1e-15);
        assert!(normal_solve(&[n1], &Matrix3::zeros(), &df).is_none());
    }
}

/// The coefficient of the contact damping with which each side integrates its own velocity
/// change, relative to the contact's damping: the partner is assumed to move equally and
/// oppositely (module docs).
pub const PARTNER_DAMPING_FACTOR: f64 = 2.0;

/// What the explicit coupling takes from one contact result (inertial, about the result's
/// reference point `p_ref`): the patch normals, the total normal force vector, and the 6×6
/// stiffness and damping of the force and moment on the wheel with respect to the wheel's
/// displacement and rotation relative to the rail.
#[derive(Debug, Clone)]
pub struct ContactLinearisation {
    pub normals: Vec<nalgebra::Vector3<f64>>,
    pub normal_force: nalgebra::Vector3<f64>,
    pub stiffness: nalgebra::Matrix6<f64>,
    pub damping: nalgebra::Matrix6<f64>,
    /// The result carried a linearisation whose normal stiffness is not restoring
    /// (nᵀ K n > 0 for a patch normal, e.g. another sign convention); the fallback was used.
    pub rejected: bool,
}

/// The contact model's own linearisation when it sent a usable one; otherwise the Hertzian
/// fallback: per patch −k_n n nᵀ with k_n = `contact_stiffness` (N/m at `contact_load` N)
/// scaled by (F_n / contact_load)^{1/3} (Hertz: F ∝ δ^{3/2}), its moment rows carrying the
/// patch lever about `p_ref`, no damping. A sent damping is scaled by
/// [`PARTNER_DAMPING_FACTOR`] (module docs).
pub fn linearise(
    c: &crate::ContactResult,
    p_ref: nalgebra::Vector3<f64>,
    contact_stiffness: f64,
    contact_load: f64,
) -> ContactLinearisation {
    use crate::frames::v3;
    use nalgebra::{Matrix3, Matrix6, Vector3};
    let patches = &c.patches[..(c.n_patches as usize).min(c.patches.len())];
    let normals: Vec<Vector3<f64>> = patches.iter().map(|pa| v3(pa.normal)).collect();
    let normal_force = patches
        .iter()
        .fold(Vector3::zeros(), |f, pa| f + v3(pa.normal) * pa.normal_force);
    let k_tt = Matrix3::from_fn(|r, q| c.stiffness[r][q]);
    let restoring = normals.iter().all(|n| n.dot(&(k_tt * n)) <= 0.0);
    let sent = c.has_linearisation == 1;
    let (stiffness, damping) = if sent && restoring {
        (
            Matrix6::from_fn(|r, q| c.stiffness[r][q]),
            Matrix6::from_fn(|r, q| c.damping[r][q]) * PARTNER_DAMPING_FACTOR,
        )
    } else {
        let mut k = Matrix6::zeros();
        for pa in patches {
            let n = v3(pa.normal);
            let kn = contact_stiffness * (pa.normal_force.max(0.0) / contact_load).cbrt();
            let b = -kn * n * n.transpose();
            let lever = (v3(pa.point) - p_ref).cross_matrix();
            let mut top = k.fixed_view_mut::<3, 3>(0, 0);
            top += b;
            let mut bottom = k.fixed_view_mut::<3, 3>(3, 0);
            bottom += lever * b;
        }
        (k, Matrix6::zeros())
    };
    ContactLinearisation {
        normals,
        normal_force,
        stiffness,
        damping,
        rejected: sent && !restoring,
    }
}
