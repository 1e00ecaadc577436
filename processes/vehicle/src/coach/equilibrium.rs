//! Static equilibrium of the coach on the track: the quasi-static settle solve (see the `coach`
//! module docs, "Static equilibrium"). Forces inertial, N; the datum is a vertical offset, m.

use railcosim_shared::{
    ContactModel, ContactOracle, ContactResult, LocalOracle, OracleError, RailState, SettleReport, VehicleModel,
    WheelState,
};

use nalgebra::Vector3;

use super::Coach;
use super::dynamics::{Q, WS, ws_kin};
use super::flexible::MAX_MODAL;

/// Outcome of [`Coach::settle`].
#[derive(Debug, Clone, PartialEq)]
pub struct Settled {
    /// Vertical offset of the vehicle (−contact approach), m.
    pub datum: f64,
    /// Vertical force on each wheel at the solution, N.
    pub wheel_loads: Vec<f64>,
    /// Rolling radius of each wheel at the solution, m.
    pub rolling_radii: Vec<f64>,
    pub iterations: usize,
    /// Newton iterations of the seating of the wheelsets (all four).
    pub seat_iterations: usize,
    /// Largest remaining wheel-load residual |F_z − Q| over the eight wheels, N.
    pub residual: f64,
    /// The largest wheel-load residual the seating accepts, N (1e-4 Q; it aims at 1e-6 Q, and
    /// the common height at 1e-6 of the coach's weight on the rails).
    pub tolerance: f64,
    /// Contact evaluations used.
    pub exchanges: u64,
    /// Wheelsets (1..4) whose disturbed position could not be seated on the rails (they start
    /// where the disturbance put them).
    pub unseated: Vec<usize>,
}

impl Settled {
    /// The report of the settle phase (`summary.json`).
    pub fn report(&self) -> SettleReport {
        SettleReport {
            iterations: (self.iterations + self.seat_iterations) as u64,
            exchanges: self.exchanges,
            residual_n: self.residual,
            tolerance_n: self.tolerance,
        }
    }
}

/// Errors of the settle solve.
#[derive(Debug, thiserror::Error)]
pub enum SettleError {
    #[error("static equilibrium: contact forces")]
    Contact(#[from] OracleError),
    #[error("static equilibrium: no convergence after {iterations} iterations (vertical residual {residual:.3e} N)")]
    NoConvergence { iterations: usize, residual: f64 },
    #[error("static equilibrium: {0} contacts for 8 wheels")]
    Rails(usize),
}

impl Coach {
    /// Finds the vertical contact approach at which each wheel carries the static load Q on the
    /// given rails (the track at its static position), by Newton iterations on the common
    /// vertical offset of all bodies, with the contact results' K_zz (or the Hertzian fallback).
    /// The suspension is in equilibrium by its preloads; disturbances are removed during the
    /// solve and restored after it. Also sets every wheelset's spin rate for zero longitudinal creepage.
    pub fn settle(
        &mut self,
        rails: &[RailState],
        contacts: &mut [Box<dyn ContactModel>],
    ) -> Result<Settled, SettleError> {
        let speed = self.p.speed;
        self.settle_with(&mut LocalOracle::new(rails, contacts, speed))
    }

    /// As [`Coach::settle`], with the contact results of `oracle` (over the protocol: the run's
    /// own contact processes, see `railcosim_shared::settle`).
    pub fn settle_with(&mut self, oracle: &mut dyn ContactOracle) -> Result<Settled, SettleError> {
        if oracle.wheel_count() < 8 {
            return Err(SettleError::Rails(oracle.wheel_count()));
        }
        let saved = self.state;
        let saved_datum = self.datum;
        self.state.q = Q::zeros();
        self.state.v = Q::zeros();
        for j in 0..4 {
            self.state.v[WS + 6 * j + 5] = self.p.speed / self.p.rolling_radius;
        }
        let q_load = self.geo.wheel_load;
        let mut wheels = vec![WheelState::default(); 8];
        let mut results = vec![ContactResult::default(); 8];
        let mut residual = f64::INFINITY;
        let tolerance = 1e-6 * 8.0 * q_load;
        for it in 0..50 {
            self.wheel_states(&mut wheels);
            if let Err(e) = oracle.evaluate(&wheels, &mut results) {
                self.state = saved;
                self.datum = saved_datum;
                return Err(e.into());
            }
            // Flexible wheelsets: the static deflection under the wheel loads aimed at (the
            // results' forces scaled to the vertical load Q), so that the height solve sees a
            // fixed wheelset and both converge together.
            let flex_change = self.seat_flex(&results, Some(q_load));
            let fz: f64 = results.iter().map(|r| r.force[2]).sum();
            residual = fz - 8.0 * q_load;
            let mut kzz: f64 = results
                .iter()
                .map(|r| {
                    if r.has_linearisation == 1 {
                        r.stiffness[2][2]
                    } else {
                        -self.p.contact_stiffness * (r.force[2].max(0.0) / q_load).cbrt()
                    }
                })
                .sum();
            if kzz > -1e3 {
                // No contact yet: step down by the Hertz estimate.
                kzz = -8.0 * self.p.contact_stiffness;
            }
            // 1e-6 of the weight: the contact geometry resolves the approach to ~1e-11 m, i.e.
            // ~0.1 N of a 2e9 N/m contact; a tighter test would chase that noise.
            if residual.abs() < tolerance && flex_change < FLEX_TOLERANCE {
                // Spin rates for zero longitudinal creepage: ξ = (v0 − χ̇ ρ) / v0 at the contact, so
                // χ̇ / (1 − ξ) rolls freely (ρ the distance from the axle to the contact point).
                for j in 0..4 {
                    let xi: Vec<f64> = (0..2)
                        .map(|s| &results[2 * j + s])
                        .filter(|r| r.n_patches > 0)
                        .map(|r| r.patches[0].creepage[0])
                        .collect();
                    if xi.len() == 2 {
                        let xi = 0.5 * (xi[0] + xi[1]);
                        let rate = self.state.v[WS + 6 * j + 5] / (1.0 - xi);
                        saved_spin(&mut self.state.v, j, rate);
                    }
                }
                let spins: Vec<f64> = (0..4).map(|j| self.state.v[WS + 6 * j + 5]).collect();
                let flex = self.state.flex;
                let centred = self.state;
                self.state = saved;
                self.state.flex = flex;
                for (j, s) in spins.iter().enumerate() {
                    saved_spin(&mut self.state.v, j, *s);
                }
                let mut unseated = Vec::new();
                let mut seat_iterations = 0;
                // Flexible wheelsets: the spin rates and the seating change the force directions
                // a little (the creep forces vanish); their deflection follows (still scaled to
                // Q: a fixed point on the loads themselves diverges, the contact being ~40 times
                // stiffer than the wheelset) and the wheelsets are seated again.
                for round in 0..4 {
                    unseated.clear();
                    for j in 0..4 {
                        let (seated, its) = self.seat_wheelset(j, oracle)?;
                        seat_iterations += its;
                        if !seated {
                            unseated.push(j + 1);
                        }
                    }
                    self.wheel_states(&mut wheels);
                    oracle.evaluate(&wheels, &mut results)?;
                    if self.flex.is_none() || round == 3 || self.seat_flex(&results, Some(q_load)) < FLEX_TOLERANCE {
                        break;
                    }
                }
                self.settled = true;
                let residual = results.iter().map(|r| (r.force[2] - q_load).abs()).fold(0.0, f64::max);
                let wheel_loads = results.iter().map(|r| r.force[2]).collect();
                let rolling_radii = results.iter().map(|r| r.patches[0].rolling_radius).collect();
                if saved.q.iter().any(|v| *v != 0.0) {
                    // A disturbed start: the last exchange of the settle phase is the undisturbed
                    // coach in its static equilibrium, the loads the track tares its static
                    // position to (`TrackModel::settle`); the disturbance then moves it. The
                    // undisturbed coach: every disturbed coordinate back at zero, a disturbed
                    // wheelset also at the centred seat; the seats of the others (which differ
                    // from zero when their two contacts differ) stay.
                    let mut reference = self.state;
                    for k in 0..reference.q.len() {
                        if saved.q[k] != 0.0 {
                            reference.q[k] = centred.q[k];
                        }
                    }
                    for j in 0..4 {
                        let i = WS + 6 * j;
                        if (0..6).any(|k| saved.q[i + k] != 0.0) {
                            reference.q[i + 2] = centred.q[i + 2];
                            reference.q[i + 3] = centred.q[i + 3];
                        }
                    }
                    let disturbed = std::mem::replace(&mut self.state, reference);
                    self.wheel_states(&mut wheels);
                    self.state = disturbed;
                    oracle.evaluate(&wheels, &mut results)?;
                }
                return Ok(Settled {
                    datum: self.datum,
                    wheel_loads,
                    rolling_radii,
                    iterations: it,
                    seat_iterations,
                    residual,
                    tolerance: 1e-4 * q_load,
                    exchanges: oracle.exchanges(),
                    unseated,
                });
            }
            // F_z(datum + dz) ≈ F_z + K_zz dz = 8 Q.
            let dz = (-residual / kzz).clamp(-1e-3, 1e-3);
            self.datum += dz;
        }
        self.state = saved;
        self.datum = saved_datum;
        Err(SettleError::NoConvergence {
            iterations: 50,
            residual,
        })
    }
}

/// Largest change of a contact section's static deflection between two settle iterations at
/// which the flexible wheelsets count as seated, m (1 nm: 0.002 N on a 2e9 N/m contact).
const FLEX_TOLERANCE: f64 = 1e-9;

impl Coach {
    /// Sets the flexible wheelsets' modal coordinates to their static deflection (rates zero)
    /// under the contact forces of `results` (scaled to the vertical load `aim` when given) and
    /// the primary preloads at the journals, and fits the primary springs to the deflected
    /// journals (`flexible` module docs, "Statics"). Returns the largest change of a contact
    /// section's displacement, m (0 for rigid wheelsets).
    pub fn seat_flex(&mut self, results: &[ContactResult], aim: Option<f64>) -> f64 {
        let Some(f) = self.flex.as_mut() else {
            return 0.0;
        };
        let preload = self.geo.primary_preload;
        let mut change: f64 = 0.0;
        for j in 0..4 {
            let kin = ws_kin(&self.state.q, &self.state.v, j);
            let rt = kin.rot.transpose();
            let spin = kin.spin_rate;
            let before = f.deformation(&self.state.flex.q[j], &self.state.flex.v[j], spin);
            let force = |s: usize| {
                let c = results
                    .get(2 * j + s)
                    .map(|r| Vector3::from(r.force))
                    .unwrap_or_default();
                match aim {
                    Some(q) if c.z > 0.0 => c * (q / c.z),
                    Some(q) => Vector3::new(0.0, 0.0, q),
                    None => c,
                }
            };
            let fa = [rt * force(0), rt * force(1)];
            let pa = [rt * Vector3::new(0.0, 0.0, -preload); 2];
            let mut w = [0.0; MAX_MODAL];
            f.forces(&fa, &pa, &mut w);
            f.static_coordinates(spin, &w, &mut self.state.flex.q[j]);
            self.state.flex.v[j] = [0.0; MAX_MODAL];
            let after = f.deformation(&self.state.flex.q[j], &self.state.flex.v[j], spin);
            for s in 0..2 {
                change = change.max((after.contact[s] - before.contact[s]).amax());
                f.journal_ref[j][s] = after.journal[s];
            }
        }
        change
    }

    /// Vertical wheel forces of wheelset j at the current state (one evaluation of all wheels).
    fn wheelset_loads(&self, j: usize, oracle: &mut dyn ContactOracle) -> Result<[f64; 2], SettleError> {
        let mut wheels = vec![WheelState::default(); 8];
        let mut results = vec![ContactResult::default(); 8];
        self.wheel_states(&mut wheels);
        oracle.evaluate(&wheels, &mut results)?;
        Ok([results[2 * j].force[2], results[2 * j + 1].force[2]])
    }

    /// Seats a wheelset on the rails: damped Newton (finite-difference Jacobian, halving line
    /// search on the residual) on its height and roll so that both wheels carry the static load
    /// Q — a laterally disturbed wheelset, and also a centred one whose two contacts differ (a
    /// replaced contact process on one wheel). Returns whether a seat was found (if not, the
    /// wheelset is left as it was, e.g. for a disturbance deep in the flange) and the Newton
    /// iterations used.
    fn seat_wheelset(&mut self, j: usize, oracle: &mut dyn ContactOracle) -> Result<(bool, usize), SettleError> {
        let i = WS + 6 * j;
        let start = (self.state.q[i + 2], self.state.q[i + 3]);
        let q_load = self.geo.wheel_load;
        let norm = |f: [f64; 2]| (f[0] - q_load).abs().max((f[1] - q_load).abs());
        let mut f = self.wheelset_loads(j, oracle)?;
        let mut its = 0;
        for _ in 0..60 {
            let r = [f[0] - q_load, f[1] - q_load];
            let res = norm(f);
            if res < 1e-6 * q_load {
                return Ok((true, its));
            }
            its += 1;
            let mut jac = nalgebra::Matrix2::zeros();
            for (c, (idx, e)) in [(i + 2, 1e-7), (i + 3, 1e-7)].into_iter().enumerate() {
                self.state.q[idx] += e;
                let fp = self.wheelset_loads(j, oracle)?;
                self.state.q[idx] -= e;
                jac[(0, c)] = (fp[0] - f[0]) / e;
                jac[(1, c)] = (fp[1] - f[1]) / e;
            }
            // A wheel out of contact has a flat response: use the Hertzian estimate instead
            // (lowering the wheel, z, or rolling towards it, ±b φ, loads it).
            let b = self.p.wheel_half_spacing;
            let lost = f[0] <= 0.0 || f[1] <= 0.0;
            for (s, side) in [(0, 1.0), (1, -1.0)] {
                if f[s] <= 0.0 {
                    jac[(s, 0)] = -self.p.contact_stiffness;
                    jac[(s, 1)] = -self.p.contact_stiffness * side * b;
                }
            }
            let Some(inv) = jac.try_inverse() else {
                break;
            };
            let dx = -(inv * nalgebra::Vector2::new(r[0], r[1]));
            // Limit the step, then halve it until the residual decreases (a wheel out of
            // contact: accept the step that moves it towards the rail).
            let mut alpha = (1e-3 / dx.amax()).min(1.0);
            let (z0, p0) = (self.state.q[i + 2], self.state.q[i + 3]);
            let mut accepted = false;
            for _ in 0..20 {
                self.state.q[i + 2] = z0 + alpha * dx[0];
                self.state.q[i + 3] = p0 + alpha * dx[1];
                let ft = self.wheelset_loads(j, oracle)?;
                if lost || norm(ft) < res {
                    f = ft;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                // No further decrease: accept a residual at the resolution of the contact
                // geometry (~0.1 N on a 2e9 N/m contact, see `settle`).
                if res < 1e-4 * q_load {
                    return Ok((true, its));
                }
                break;
            }
        }
        // Real profiles: the loads are only piecewise smooth in (z, roll) where the contact
        // jumps between points of the tread, and the 2-D Newton can stall. Fall back to the
        // height alone at the roll reached: the wheelset carries its total static load 2 Q
        // (its roll moment is then out of balance by the difference of the wheel loads, a
        // small extra disturbance that the run's damping removes).
        let mut z = self.state.q[i + 2];
        let mut f = self.wheelset_loads(j, oracle)?;
        for _ in 0..40 {
            let r = f[0] + f[1] - 2.0 * q_load;
            if r.abs() < 1e-5 * q_load && f[0] > 0.0 && f[1] > 0.0 {
                return Ok((true, its));
            }
            its += 1;
            let e = 1e-7;
            self.state.q[i + 2] = z + e;
            let fp = self.wheelset_loads(j, oracle)?;
            let mut slope = (fp[0] + fp[1] - f[0] - f[1]) / e;
            if slope > -1e3 {
                slope = -2.0 * self.p.contact_stiffness;
            }
            z -= (r / slope).clamp(-1e-4, 1e-4);
            self.state.q[i + 2] = z;
            f = self.wheelset_loads(j, oracle)?;
        }
        self.state.q[i + 2] = start.0;
        self.state.q[i + 3] = start.1;
        Ok((false, its))
    }
}

fn saved_spin(v: &mut Q, j: usize, rate: f64) {
    v[WS + 6 * j + 5] = rate;
}
