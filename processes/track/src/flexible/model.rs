//! The flexible track as a [`TrackModel`] of a run (RF; FF with flexible wheelsets): the ring
//! ([`super::ring`]) integrated in time ([`super::integrate`]) under the wheels, which move
//! round the ring at v0 and pass its sleepers.
//!
//! # Frames and the rail state
//!
//! Track frame = the run's inertial frame (x along the track, y left, z up). Wheel i runs on
//! rail i mod 2 (0 = left, the ring's rail at +b) at x_i(t) = x_ws + v0 t (its wheelset's offset
//! from the vehicle reference; on the ring taken modulo l_R = n_S a). The rail's profile origin
//! (the crown of the head, where the contact's rail profile is anchored) is taken at (x_i, ±b, 0)
//! nominally. Its state under wheel i is the modal superposition at x_i:
//!
//!   p_i = Σ_m q_m P_m e^{iκ_m x_i} / √l_R   (real part over the Bloch blocks),
//!
//! P_m = the crown's displacement (x, y, z) and the head's rotation (about x: the
//! least-squares rigid rotation of the head's nodes, so the section's distortion is in it;
//! about y and z: the slopes −∂u_z/∂x and ∂u_y/∂x). `RailState::displacement` = p[0..3],
//! `rotation` = p[3..6], minus the tare (below); `velocity` and `angular_velocity` = ṗ at the
//! same material section (∂/∂t at fixed x, the material velocity the creepages need);
//! `track_x` = x_i unwrapped (the ring evaluates it modulo l_R); `cant` the nominal 1:40.
//!
//! # Contact forces
//!
//! Contact i's force F and moment M on the wheel at its reference point p act on the rail as
//! −F at p, −M. With the head moving rigidly at the contact (the contact's rail placement moves
//! the profile rigidly by p_i), their work-conjugate on the pose is the load
//! Q = (−F, −M − r × F), r = p − crown (the crown displaced by p_i), entering mode m as
//! P̄_m e^{−iκ_m x_i} · Q / √l_R.
//!
//! # Coupling over a step (explicit Jacobi, implicit in the track's own response)
//!
//! The step n → n+1 uses the trapezoidal rule, i.e. the loads at t_n and t_{n+1}:
//! - at t_n the load of step n's contact result: the accelerations z̈_n are corrected by
//!   M⁻¹ H (Q_n − Q_used) for the difference to the load the last step ended with;
//! - at t_{n+1} the contact's linearisation (as in [`crate::rigid`]): the force on the wheel
//!   W + K e + C ė with the relative motion e = (v̂_w h, 0) − T Δp, ė = −T Δṗ, where Δp is the
//!   change of the rail's pose under the wheel (from x_n at t_n to x_{n+1} at t_{n+1}), T maps the
//!   crown's pose to the motion at p (T Δp = (Δd − r × Δθ, Δθ)), v̂_w the wheel's velocity
//!   reconstructed from the change of the normal force. Hence Q_{n+1} = Q₀ + K̃ Δp + C̃ Δṗ with
//!   K̃ = Tᵀ K T, C̃ = Tᵀ C T, Q₀ = −Tᵀ (W + K (v̂_w h, 0)).
//!
//! The contact stiffness (≈ 1e9 N/m) is far above the rail's, so Q_{n+1} is solved with the
//! track's response: p_{n+1} = p_free + G Q_{n+1}, ṗ_{n+1} = a₂ p_{n+1} − Hᵀ(a₂ z_n + ż_n), with
//! G the step's compliance of the head (Hᵀ S⁻¹ H̄, 6 × 6; by the ring's periodicity a function of
//! x mod a only, tabulated over the bay at construction and interpolated linearly). The
//! compliance between different wheels within one step is neglected for this solve (it is
//! ≈ 0: over h = 0.1 ms the rail's response is local), the loads found then enter the step
//! exactly: (I − (K̃ + a₂ C̃) G) Q = Q₀ + K̃ (p_free − p_n) + C̃ (a₂ p_free − Hᵀ(a₂ z_n + ż_n) − ṗ_n).
//! Results without a (restoring) linearisation get the Hertzian fallback K_tt = −Σ k_j n_j n_jᵀ
//! of [`railcosim_shared::coupling::linearise`].
//!
//! # Settle and tare
//!
//! The settle phase runs with the track as it is: zero displacement. The vehicle settles
//! against the rails in place; the track keeps the head loads of every settle exchange
//! ([`TrackModel::settle`]), and at step 0 it tares itself as the rigid track does: it takes the
//! static deflection under the loads of the settle phase's last exchange (the coach's
//! undisturbed static equilibrium; the loads of step 0 if there was no settle phase) at the
//! wheels' positions (K z = f per Bloch block, ż = z̈ = 0) and measures the published pose from
//! there (the offsets p_i(x_i(0)), one per wheel). The loads of step 0 differ from those when
//! the run starts disturbed (the hunting scenario's 3 mm): the difference starts the motion.
//! Taring to the disturbed loads instead would make the disturbed state the track's zero for
//! the whole run: once the disturbance has died out the heads under the leading wheelset would
//! sit rolled by the difference (≈ 0.8 mrad, left and right the same way: rim–rail angles 24.1
//! and 25.7 mrad instead of 25.0, measured at 250 km/h), which biases the contact geometry. Why this and not an iteration of
//! track deflection and vehicle seating: the track is linear, so its static deflection under
//! given loads is one solve, and the vehicle's equilibrium on rails moved rigidly by that
//! deflection is its equilibrium on the rails in place moved by the same amount — the wheel
//! loads are those of the settle phase. An iteration exchanging deflections and re-seated
//! wheels is a fixed point whose factor is the ratio of contact to track stiffness (≈ 10): it
//! diverges without relaxation. The tare is exact for what it neglects: the wheelsets' small
//! differences of static deflection (their positions over the sleepers, ±1 % of 1 mm) do not
//! reach the suspension. After step 0 the wheels move on and pass the sleepers: the deflection
//! under them varies with the sleeper spacing (the parametric excitation at v0 / a), measured
//! from the same offsets.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use railcosim_shared::frames::v3;
use railcosim_shared::output::Table;
use railcosim_shared::{ContactResult, ModelError, RailState, TrackModel};

use super::integrate::{HeadLoad, HeadSet, TimeTrack};
use super::params::TrackParams;
use super::ring::RingTrack;
use crate::error::TrackError;
use crate::rail_modes::{ModesParams, cache};

/// Points per sleeper bay of the tabulated step compliance.
const TABLE_POINTS: usize = 32;

/// What a scenario chooses of the flexible track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlexibleConfig {
    pub track: TrackParams,
    /// Highest kept rail mode frequency (Hz).
    pub max_freq: f64,
    /// Target element size of the section mesh (m).
    pub mesh_size: f64,
}

impl Default for FlexibleConfig {
    fn default() -> Self {
        FlexibleConfig {
            track: TrackParams::default(),
            max_freq: 3000.0,
            mesh_size: 0.010,
        }
    }
}

impl FlexibleConfig {
    pub fn modes_params(&self) -> ModesParams {
        ModesParams {
            mesh_size: self.mesh_size,
            sleepers: self.track.sleepers,
            spacing: self.track.spacing,
            max_freq: self.max_freq,
            ..Default::default()
        }
    }

    /// The ring of this configuration: built once per process (kept for later builds of the
    /// same inputs), its rail modes from the cache in `railcosim_shared::cache::cache_dir()`
    /// or computed and stored there.
    pub fn ring(&self) -> Result<Arc<RingTrack>, TrackError> {
        type Rings = Mutex<HashMap<String, Arc<RingTrack>>>;
        static RINGS: OnceLock<Rings> = OnceLock::new();
        self.track.validate()?;
        let key = format!("{self:?}");
        let rings = RINGS.get_or_init(|| Mutex::new(HashMap::new()));
        if let Some(r) = rings.lock().ok().and_then(|g| g.get(&key).cloned()) {
            return Ok(r);
        }
        let mp = self.modes_params();
        let model = mp.section()?;
        let (modes, _) = cache::load_or_compute(&railcosim_shared::cache::cache_dir(), &model, &mp)?;
        let ring = Arc::new(RingTrack::new(&model, &modes, self.track)?);
        if let Ok(mut g) = rings.lock() {
            g.insert(key, ring.clone());
        }
        Ok(ring)
    }
}

#[derive(Debug, Clone, Copy)]
struct Previous {
    /// The rail surface's displacement at the contact's reference point.
    surface: Vector3<f64>,
    normal_force: Vector3<f64>,
    n_patches: u32,
}

/// One wheel's place on the ring and its rail's state under it.
#[derive(Debug, Clone)]
struct Wheel {
    rail: usize,
    x0: f64,
    /// Pose and rate of the head under the wheel (absolute, before the tare's offset).
    pose: Vector6<f64>,
    rate: Vector6<f64>,
    offset: Vector6<f64>,
    /// The load the last step ended with (at the wheel's present position).
    used: Vector6<f64>,
    prev: Option<Previous>,
}

/// The flexible track of a run.
pub struct FlexibleTrack {
    time: TimeTrack<Arc<RingTrack>>,
    speed: f64,
    rail_half_spacing: f64,
    cant: f64,
    /// Hertzian fallback for results without linearisation (as the rigid track's).
    contact_stiffness: f64,
    contact_load: f64,
    /// Step compliance per rail over the bay, TABLE_POINTS + 1 points (the last = the first).
    compliance: [Vec<Matrix6<f64>>; 2],
    wheels: Vec<Wheel>,
    /// The wheels' head shapes at their present positions, for the batched passes
    /// ([`HeadSet`]: each wave's shape and state read once for all wheels of a rail).
    heads: HeadSet,
    tared: bool,
    /// The head loads of the settle phase's last exchange: the tare's loads.
    settle_loads: Option<Vec<Vector6<f64>>>,
    step: u64,
    output_every: u64,
    pub table: Table,
}

fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    r.cross_matrix()
}

/// T of the module docs: the crown's pose change to the motion at the point r from the crown.
fn t_matrix(r: &Vector3<f64>) -> Matrix6<f64> {
    let mut t = Matrix6::identity();
    t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(r)));
    t
}

/// Shortest distance along the ring between two wheelsets (m): the rail carries a load
/// e^{−βx} of the way (β ≈ 1.27 /m), 0.2 % at 5 m.
pub const MIN_WHEELSET_DISTANCE: f64 = 5.0;

/// The ring must hold the vehicle: wrapped onto it, no two wheelsets may come closer than
/// [`MIN_WHEELSET_DISTANCE`] unless they are that close on the vehicle.
fn check_ring_length(ring: &RingTrack, wheelset_x: &[f64]) -> Result<(), TrackError> {
    let l = ring.ring_length;
    let mut worst: Option<(usize, usize, f64)> = None;
    for (i, a) in wheelset_x.iter().enumerate() {
        for (j, b) in wheelset_x.iter().enumerate().skip(i + 1) {
            let true_distance = (a - b).abs();
            let d = (a - b).rem_euclid(l);
            let ring_distance = d.min(l - d);
            if ring_distance + 1e-9 < true_distance.min(MIN_WHEELSET_DISTANCE)
                && worst.is_none_or(|w| ring_distance < w.2)
            {
                worst = Some((i + 1, j + 1, ring_distance));
            }
        }
    }
    match worst {
        None => Ok(()),
        Some((a, b, d)) => {
            let span = wheelset_x.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - wheelset_x.iter().cloned().fold(f64::INFINITY, f64::min);
            Err(TrackError::RingTooShort {
                sleepers: ring.params.sleepers,
                ring_m: l,
                wheelsets: (a, b),
                distance_m: d,
                needed_m: span + 2.0 * MIN_WHEELSET_DISTANCE,
            })
        }
    }
}

impl FlexibleTrack {
    /// The track under wheelsets at `wheelset_x` (m from the vehicle reference, two wheels each)
    /// moving at `speed`, integrated with the step `h`.
    pub fn new(
        ring: Arc<RingTrack>,
        speed: f64,
        wheelset_x: &[f64],
        h: f64,
        output_every: u64,
    ) -> Result<FlexibleTrack, TrackError> {
        let p = ring.params;
        check_ring_length(&ring, wheelset_x)?;
        let time = TimeTrack::new(ring, h, true)?;
        let a = p.spacing;
        let compliance = [0, 1].map(|r| {
            (0..=TABLE_POINTS)
                .map(|k| {
                    let g = time.step_compliance(r, a * k as f64 / TABLE_POINTS as f64);
                    Matrix6::from_fn(|i, j| g[i][j])
                })
                .collect()
        });
        let mut wheels = vec![];
        for &x0 in wheelset_x {
            for rail in 0..2 {
                wheels.push(Wheel {
                    rail,
                    x0,
                    pose: Vector6::zeros(),
                    rate: Vector6::zeros(),
                    offset: Vector6::zeros(),
                    used: Vector6::zeros(),
                    prev: None,
                });
            }
        }
        let rails: Vec<usize> = wheels.iter().map(|w| w.rail).collect();
        let mut heads = time.head_set(&rails);
        for (i, w) in wheels.iter().enumerate() {
            time.place(&mut heads, i, w.x0);
        }
        let mut columns = vec!["t".to_string()];
        for i in 0..wheels.len() {
            for d in ["y", "z", "roll"] {
                columns.push(format!("rail{i}.{d}"));
            }
        }
        Ok(FlexibleTrack {
            time,
            speed,
            rail_half_spacing: p.rail_half_spacing,
            cant: p.cant,
            contact_stiffness: 1e9,
            contact_load: 56e3,
            compliance,
            wheels,
            heads,
            tared: false,
            settle_loads: None,
            step: 0,
            output_every: output_every.max(1),
            table: Table::new(columns),
        })
    }

    /// The generalised loads on the rail heads (force and moment about the crown under each
    /// wheel, from the contact results of step n), and the arms from the crowns to the
    /// contacts' reference points.
    fn head_loads(&self, n: u64, contacts: &[ContactResult]) -> (Vec<Vector6<f64>>, Vec<Vector3<f64>>) {
        let nw = self.wheels.len();
        let mut q_now = Vec::with_capacity(nw);
        let mut arms = Vec::with_capacity(nw);
        for (i, c) in contacts.iter().enumerate().take(nw) {
            let w = &self.wheels[i];
            let side = if w.rail == 0 { 1.0 } else { -1.0 };
            let d = self.published(w);
            let crown = Vector3::new(self.x_at(i, n) + d[0], side * self.rail_half_spacing + d[1], d[2]);
            let r = v3(c.reference_point) - crown;
            let (f, m) = (v3(c.force), v3(c.moment));
            let mc = -m - r.cross(&f);
            q_now.push(Vector6::new(-f.x, -f.y, -f.z, mc.x, mc.y, mc.z));
            arms.push(r);
        }
        (q_now, arms)
    }

    fn x_at(&self, w: usize, step: u64) -> f64 {
        self.wheels[w].x0 + self.speed * step as f64 * self.time.h
    }

    /// The step compliance of a rail at x (interpolated over the bay).
    fn compliance_at(&self, rail: usize, x: f64) -> Matrix6<f64> {
        let a = self.time.track().params.spacing;
        let s = x.rem_euclid(a) / a * TABLE_POINTS as f64;
        let k = (s.floor() as usize).min(TABLE_POINTS - 1);
        let f = s - k as f64;
        let t = &self.compliance[rail];
        t[k] * (1.0 - f) + t[k + 1] * f
    }

    /// The static deflection the tare took under each wheel (the offsets: crown displacement
    /// x, y, z in m, head rotation about x, y, z in rad), zero before step 0.
    pub fn static_pose(&self) -> Vec<[f64; 6]> {
        self.wheels
            .iter()
            .map(|w| std::array::from_fn(|k| w.offset[k]))
            .collect()
    }

    /// The ring being integrated.
    pub fn ring(&self) -> &RingTrack {
        self.time.track()
    }

    fn published(&self, w: &Wheel) -> Vector6<f64> {
        w.pose - w.offset
    }
}

impl TrackModel for FlexibleTrack {
    fn rail_states(&self, out: &mut [RailState]) {
        for (i, (r, w)) in out.iter_mut().zip(&self.wheels).enumerate() {
            let d = self.published(w);
            *r = RailState {
                displacement: [d[0], d[1], d[2]],
                rotation: [d[3], d[4], d[5]],
                velocity: [w.rate[0], w.rate[1], w.rate[2]],
                angular_velocity: [w.rate[3], w.rate[4], w.rate[5]],
                track_x: self.x_at(i, self.step),
                cant: self.cant,
                ..Default::default()
            };
        }
    }

    fn record(&mut self, n: u64, _contacts: &[ContactResult]) {
        if n.is_multiple_of(self.output_every) {
            let mut row = vec![n as f64 * self.time.h];
            for w in &self.wheels {
                let d = self.published(w);
                row.extend([d[1], d[2], d[3]]);
            }
            self.table.push(row);
        }
    }

    fn advance(&mut self, n: u64, contacts: &[ContactResult]) -> Result<(), ModelError> {
        let nw = self.wheels.len();
        if contacts.len() < nw {
            return Err(TrackError::ContactCount {
                bodies: nw / 2,
                expected: nw,
                got: contacts.len(),
            }
            .into());
        }
        let h = self.time.h;
        let a2 = 2.0 / h;
        // The loads of step n at the wheels' present positions.
        let (q_now, arms) = self.head_loads(n, contacts);
        if !self.tared {
            // The tare: at rest in the static deflection under the loads of the settle phase's
            // last exchange (the undisturbed static equilibrium), or of step 0 without one.
            let tare = self.settle_loads.take().unwrap_or_else(|| q_now.clone());
            let loads: Vec<HeadLoad> = (0..nw)
                .map(|i| HeadLoad {
                    rail: self.wheels[i].rail,
                    x: self.x_at(i, n),
                    load: std::array::from_fn(|k| tare[i][k]),
                })
                .collect();
            self.time.rest_under(&loads);
            for (i, q) in tare.iter().enumerate() {
                let x = self.x_at(i, n);
                let (p, _) = self.time.pose(self.wheels[i].rail, x);
                let w = &mut self.wheels[i];
                w.pose = Vector6::from_column_slice(&p);
                w.offset = w.pose;
                w.rate = Vector6::zeros();
                w.used = *q;
            }
            self.tared = true;
        }
        // Loads that differ from those the state was computed with (at step 0: a disturbed
        // start against the tare) start the step from the corrected state.
        let delta: Vec<[f64; 6]> = self
            .wheels
            .iter()
            .zip(&q_now)
            .map(|(w, q)| std::array::from_fn(|k| q[k] - w.used[k]))
            .collect();
        // The contacts' linearisations and the wheels' reconstructed motion over the step.
        let mut lins = Vec::with_capacity(nw);
        for (i, c) in contacts.iter().enumerate().take(nw) {
            let p_ref = v3(c.reference_point);
            let lin = railcosim_shared::coupling::linearise(c, p_ref, self.contact_stiffness, self.contact_load);
            let w = &self.wheels[i];
            let d = self.published(w);
            let theta = Vector3::new(d[3], d[4], d[5]);
            let surface = Vector3::new(d[0], d[1], d[2]) + theta.cross(&arms[i]);
            let mut v_wheel = Vector3::zeros();
            if let Some(prev) = &w.prev
                && prev.n_patches == c.n_patches
                && c.n_patches > 0
            {
                let k_tt = lin.stiffness.fixed_view::<3, 3>(0, 0).into_owned();
                if let Some(x) = railcosim_shared::coupling::normal_solve(
                    &lin.normals,
                    &k_tt,
                    &(lin.normal_force - prev.normal_force),
                ) {
                    v_wheel = (surface - prev.surface + x) / h;
                }
            }
            self.wheels[i].prev = Some(Previous {
                surface,
                normal_force: lin.normal_force,
                n_patches: c.n_patches,
            });
            lins.push((lin.stiffness, lin.damping, v_wheel));
        }
        // The step: the loads' correction at t_n, the free response, the loads at t_{n+1} with
        // the track's response, the rest.
        let x_next: Vec<f64> = (0..nw).map(|i| self.x_at(i, n + 1)).collect();
        let mut frees = vec![([0.0; 6], [0.0; 6]); nw];
        self.time.begin_step_set(&mut self.heads, &delta, &x_next, &mut frees);
        let mut loads: Vec<[f64; 6]> = Vec::with_capacity(nw);
        for (i, (pf, hz)) in frees.iter().enumerate() {
            let x1 = self.x_at(i, n + 1);
            let rail = self.wheels[i].rail;
            let (pf, hz) = (Vector6::from_column_slice(pf), Vector6::from_column_slice(hz));
            let (k6, c6, v_wheel) = &lins[i];
            let c = &contacts[i];
            let t = t_matrix(&arms[i]);
            let tt = t.transpose();
            let kt = tt * k6 * t;
            let ct = tt * c6 * t;
            let wrench = Vector6::new(
                c.force[0],
                c.force[1],
                c.force[2],
                c.moment[0],
                c.moment[1],
                c.moment[2],
            );
            let e_w = Vector6::new(v_wheel.x * h, v_wheel.y * h, v_wheel.z * h, 0.0, 0.0, 0.0);
            let q0 = -(tt * (wrench + k6 * e_w));
            let w = &self.wheels[i];
            let g = self.compliance_at(rail, x1);
            let a = Matrix6::identity() - (kt + ct * a2) * g;
            let rhs = q0 + kt * (pf - w.pose) + ct * (pf * a2 - hz - w.rate);
            let q = a.lu().solve(&rhs).unwrap_or(q0);
            loads.push(std::array::from_fn(|k| q[k]));
            self.wheels[i].used = q;
        }
        let mut poses = vec![[0.0; 6]; nw];
        self.time.end_step_set(&self.heads, &loads, &mut poses);
        for ((w, p), (_, hz)) in self.wheels.iter_mut().zip(&poses).zip(&frees) {
            let p = Vector6::from_column_slice(p);
            w.rate = p * a2 - Vector6::from_column_slice(hz);
            w.pose = p;
        }
        if self
            .wheels
            .iter()
            .any(|w| w.pose.iter().chain(w.rate.iter()).any(|v| !v.is_finite()))
        {
            return Err(TrackError::FlexibleDiverged { t: (n + 1) as f64 * h }.into());
        }
        self.step = n + 1;
        Ok(())
    }

    /// Keeps the head loads of every settle exchange: the last one (the vehicle's undisturbed
    /// static equilibrium) is the tare's. The track stays where it is meanwhile.
    fn settle(&mut self, contacts: &[ContactResult]) -> Result<(), ModelError> {
        if contacts.len() >= self.wheels.len() {
            self.settle_loads = Some(self.head_loads(0, contacts).0);
        }
        Ok(())
    }

    fn stream_parts(&mut self, run_dir: &Path) -> Result<(), ModelError> {
        Ok(self.table.stream_part(run_dir, "track")?)
    }

    fn finish(&mut self, run_dir: &Path) -> Result<(), ModelError> {
        Ok(self.table.write_part(run_dir, "track")?)
    }
}
