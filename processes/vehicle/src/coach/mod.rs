//! The coach: Manchester benchmark vehicle 1 (Iwnicki 1998) with Kaiser's topology — carbody,
//! two bolsters with dry-friction yaw damping, two bogie frames, four rigid wheelsets (or
//! flexible ones: the modes of the built-in wheelset on each, [`flexible`]) — running at
//! constant speed v0 on straight track (Manchester benchmark vehicle 1, Iwnicki 1998, with Kaiser's bolsters).
//!
//! # Frames, coordinates, units
//!
//! Inertial frame: x along the track in the direction of travel, y left, z up (rail top of the
//! loaded track at z = 0). The carbody reference moves with x = v0 t; all coordinates are
//! displacements from the static equilibrium in that moving frame, with inertial axes, SI:
//!
//! | body | DOF | nominal CoG (x from carbody centre, z above rail) |
//! |---|---|---|
//! | carbody `cb` | y, z, roll, pitch, yaw (x = v0 t) | (0, 1.8) |
//! | bolster `bl1`, `bl2` | yaw relative to the carbody | (±9.5, 0.8275) (assumed at secondary height) |
//! | bogie frame `bf1`, `bf2` | x, y, z, roll, pitch, yaw | (±9.5, 0.6) |
//! | wheelset `ws1`..`ws4` | x, y, z, roll φ, yaw ψ, spin χ | (±9.5 ± 1.28, r0) |
//!
//! Bogie 1 and wheelset 1 lead. The wheel profile origins (tape circles) sit at ±0.75 m in frame
//! A (1.360 m back-to-back + 2 × 70 mm), r0 below the axle.
//!
//! # Equations of motion (Newton–Euler per body)
//!
//! **Carbody, bolsters, bogie frames** (small angles, linear kinematics): a point at lever r from a
//! CoG moves by u_t + θ × r; a force F there acts as F and moment r × F about the CoG; gyroscopic
//! terms are neglected. The bolster moves with the carbody except for its relative yaw β_k:
//! u_bl,k = T_bl,k q_c, u_cb = T_cb q_c, q_c = (cb.y, cb.z, cb.roll, cb.pitch, cb.yaw, β_1, β_2),
//! so that with the constant mass matrix M_c = T_cbᵀ M_cb T_cb + Σ_k T_bl,kᵀ M_bl T_bl,k
//!
//!   M_c q̈_c = T_cbᵀ f_cb + Σ_k T_bl,kᵀ f_bl,k + (0, 0, 0, 0, 0, M_f,1, M_f,2),
//!
//! with f the forces and moments about the CoGs (gravity, secondary springs and dampers, anti-roll
//! bar, bump stops) and M_f,k the friction moment between bolster k and carbody (it does virtual
//! work on β_k only); the bolster's roll and pitch inertias are not given and taken as zero (it
//! rolls and pitches with the carbody, its mass and I_zz count). The bogie frames: m ü = F, I_xx θ̈_x = M_x, I_yy θ̈_y = M_y, I_zz θ̈_z = M_z.
//!
//! **Wheelsets** (exact rotations): R_A = Rz(ψ) Rx(φ); the angular velocity of A expressed in A is
//! w = (φ̇, ψ̇ sin φ, ψ̇ cos φ), that of the wheelset body w + χ̇ e_y, and with the axisymmetric
//! inertia (I_xx, I_yy, I_zz) constant in A, L = (I_xx w_1, I_yy (w_2 + χ̇), I_zz w_3). Euler's
//! equation in the rotating frame A, dL/dt|_A + w × L = R_Aᵀ M_o, gives
//!
//!   φ̈ = ẇ_1,  ψ̈ = (ẇ_3 + ψ̇ φ̇ sin φ) / cos φ,  χ̈ = (M_2 − (w × L)_2) / I_yy − (ψ̈ sin φ + ψ̇ φ̇ cos φ),
//!
//! with I_xx ẇ_1 = M_1 − (w × L)_1 and I_zz ẇ_3 = M_3 − (w × L)_3, and m r̈ = F for the centre. M_o and
//! F collect gravity, the primary suspension (at the exact axlebox points o + R_A r) and the two
//! contact results (force at the reference point plus moment). The spin is driven only by the
//! contact (the longitudinal creep force's moment).
//!
//! **Suspension elements** (forces in inertial axes, from the relative displacement d and velocity
//! ḋ of the attachment points): primary per axlebox (±1.28 m, ±1.0 m, 0.46 m) F = −K d − C ḋ +
//! P_1 e_z; secondary per side (±1.0 m, 0.8275 m) between bolster and bogie frame, F = −K d − C ḋ +
//! P_2 e_z; anti-roll bar M_x = −k_φ (φ_bl − φ_bf); lateral bump stop at the bogie centre,
//! F_y = −sgn(d_y) f(|d_y|) with f interpolated piecewise-linearly in the table (25 mm, 0), (30 mm,
//! 600 N), (60 mm, 29.2 kN), (65 mm, 230 kN) and extrapolated with the last slope.
//!
//! **Dry-friction yaw damping** between bolster and carbody, regularised with Dahl's model (a
//! pre-sliding elasticity instead of a velocity smoothing, so that a bolster under a moment below
//! the friction level really sticks, with no creep):
//!
//!   M_f = −M_0 z,   ż = (β̇ / φ_c) (1 − z sgn β̇),   |z| ≤ 1,
//!
//! M_0 = 10 kN m, φ_c = 1 mrad (stick stiffness M_0/φ_c = 1e7 N m/rad, full sliding after a few φ_c).
//!
//! # Static equilibrium
//!
//! The weight distribution of the symmetric coach is statically determinate, so the spring
//! preloads are computed exactly: secondary P_2 = (m_cb + 2 m_bl) g / 4 per spring, primary
//! P_1 = (m_cb + 2 m_bl + 2 m_bf) g / 8 per axlebox, wheel load Q = m_total g / 8. With those, every
//! suspension body is in equilibrium at zero displacement whenever each wheel carries Q vertically.
//! What remains is the contact approach, which only the contact model knows: the whole vehicle is
//! lowered rigidly by `datum` = −δ_z, found by [`Coach::settle`], a quasi-static Newton solve over
//! the contact interface (wheel states → contact results → vertical residual Σ F_z − 8 Q, corrected
//! with the results' stiffness K_zz), which also sets each wheelset's spin rate χ̇ / (1 − ξ) from
//! the results' longitudinal creepage ξ so that no longitudinal creep force acts; a laterally disturbed wheelset is then seated on the rails by
//! a 2×2 Newton solve on its height and roll (both wheels carry Q). Then, if a wheelset was
//! disturbed, one more exchange evaluates the undisturbed coach: the track tares its static
//! position to the settle phase's last loads (see `railcosim_track::rigid`), so the rails start
//! at rest in the static deflection of the centred coach and the disturbance moves them.
//! Without a settle solve (a distributed run whose contact processes cannot be evaluated before
//! the start) the datum starts from the scenario's `static_approach` or the Hertzian estimate
//! 1.5 Q / k_n (k_n = `contact_stiffness`, 1e9 N/m), and the first `advance` makes one Newton step
//! on it with the step-0 results' Σ K_zz (applied to the linearised forces too) and sets the spin
//! rates; the track must then be given `static_wheel_load` = Q (a tare to the estimate's loads
//! would leave the difference to a slow settling). Remaining load error after the first step
//! < 0.5 % (test `without_a_settle_solve_the_first_step_corrects_the_approach`).
//!
//! # Coupling (explicit Jacobi, stabilised)
//!
//! Over the macro step [t_n, t_n + h] the vehicle knows only the contact results of t_n. Holding
//! the force constant, or correcting it with the stiffness against a rail frozen at t_n, are both
//! unstable for the stiff normal contact (1e9 N/m against a light track body: the partner's motion
//! pumps energy). The force on each wheel is therefore
//!
//!   F(τ) = F_n + K [Δd(τ) − v̂_r τ] + C Δv(τ),
//!
//! with K, C the result's 6×6 linearisation (the relative displacement/rotation and velocity of the
//! wheel's material point at `reference_point`; rotation columns multiply the small rotation of A
//! since t_n), Δd and Δv the wheel's own changes since t_n (in the frame moving at v0), and v̂_r the
//! rail's velocity reconstructed from the force history: the change of the normal-force vector
//! ΔF_N = Σ Fn n over the last step equals K_tt (Δd_wheel − Δd_rail), so Δd_rail = Δd_wheel − K_tt⁺
//! ΔF_N and v̂_r = Δd_rail / h (used only when the patch count did not change). K_tt⁺ is applied
//! in the span N of the current patch normals, x = N (Nᵀ K_tt N)⁻¹ Nᵀ ΔF_N ([`normal_solve`], a
//! 1×1 or 2×2 solve instead of an SVD). The rigid track does
//! the same from its side. In a two-mass model of the contact (wheel 907 kg, rail 488 kg on
//! 1e8 N/m, contact 1e9 N/m, no damping, RK4 inside) the frozen-partner scheme diverges already at
//! h = 5e-5 s, zero-order hold at 1e-4 s, while this one grows by only ~0.35 1/s at h = 1e-4 s, far
//! below the track's damping. In the coach on rigid rails at 120 m/s the flange limit cycle's
//! amplitude is 7.244 / 7.283 / 7.293 mm at h = 2e-4 / 1e-4 / 5e-5 s (test: h vs h/2 < 2 %), and
//! with the track's damping removed a wheel/track bounce decays from 2.5 µm to 0.55 µm in 1 s,
//! where without the reconstruction (rail frozen at t_n) it grows to 2.7 mm (test
//! `explicit_coupling_is_stable_without_track_damping`). The co-simulated growth rates of small
//! hunting motions on rigid rails agree within 2 % with the eigenvalues of the directly coupled
//! (monolithic) linearisation: −1.081 vs −1.066 1/s at 280 km/h, +2.014 vs +1.984 1/s at 340 km/h
//! (test `co_simulated_growth_rates_on_rigid_rails_match_the_coupled_eigenvalues`).
//! If a result carries no linearisation, or one whose normal stiffness is not restoring
//! (nᵀ K_tt n > 0 for a patch normal: another sign convention; counted in
//! `rejected_linearisations`), K_tt = −Σ k_j n_j n_jᵀ with the Hertzian
//! k_j = k_n (Fn_j / Q)^{1/3} and C = 0. Inside the step the vehicle integrates with classical RK4
//! on n_sub equal sub-steps, n_sub = ceil(h ω_max / 0.8) from the stiffest suspension and contact
//! rates (at least 1).
//!
//! # Outputs (`<run_dir>/parts/vehicle.csv`, one row per `run.output_interval`)
//!
//! `t`; `cb.{y,z,roll,pitch,yaw}`; `bl{k}.yaw` (relative to the carbody) and
//! `bl{k}.friction_moment` (N m, on the bolster); `bf{k}.{x,y,z,roll,pitch,yaw,y_dot,yaw_dot}`;
//! `ws{j}.{x,y,z,roll,yaw,spin_rate,y_dot,yaw_dot}`; per contact id i = 0..7 `c{i}.fn` (Σ patch
//! normal forces, N), `c{i}.fx|fy|fz` (resultant force on the wheel, inertial, N),
//! `c{i}.creep_fx|creep_fy` (tangential forces in the contact planes, summed), `c{i}.pmax_mpa`,
//! `c{i}.max_power_density_w_mm2` (maxima over the patches), `c{i}.contact_angle` (first patch,
//! rad), `c{i}.n_patches`; per contact `c{i}.rim_roll` (rad: roll of the rim cross-section at
//! the contact about x, the wheelset's roll plus, for flexible wheelsets, the elastic rim
//! rotation). Displacements (m, rad) are from the static equilibrium in the frame
//! moving at v0 (`ws1.x` is the deviation from v0 t + 10.78 m); `spin_rate` is absolute (rad/s).
//! The row at t_n holds the state at t_n and the contact results computed from it.
//!
//! # Divergence
//!
//! `advance` returns an error naming the time, the wheel and the cause when the state becomes
//! non-finite, a wheel carries no normal force for longer than `liftoff_time` (default 50 ms), a
//! wheelset rises by more than `climb_height` (default 10 mm: the flange climbs onto the rail), or
//! its lateral displacement exceeds `derail_lateral` (default 50 mm).

//! # Use
//!
//! In process (tests, benchmarks, the launcher's in-process mode):
//!
//! ```ignore
//! let doc = ScenarioDoc::parse(text, "hunting.toml")?;        // [vehicle] model = "coach", [track] model = "rigid"
//! let contacts: Vec<Box<dyn ContactModel>> = ...;             // 8, in contact id order 2 (ws − 1) + side
//! let mut run = setup::CoachRun::from_doc(&doc, contacts)?;   // builds coach + track, settles
//! run.run()?;                                                 // run_in_process over [run] duration / step
//! run.finish(run_dir)?;                                       // parts/vehicle.csv, parts/track.csv
//! ```
//!
//! As processes: `railcosim-vehicle` builds the coach from `[vehicle]` and settles it with
//! in-process copies of the `[contact]` and `[track]` models before the first step (else the
//! first step corrects the approach); `railcosim-track` builds one rigid body per wheelset (the
//! coach's offsets when there are 8 contacts). `wheel_count()` is 8 (contact ids 0..7).

pub mod dynamics;
pub mod equilibrium;
pub mod flexible;
pub mod setup;
pub mod summary;

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use railcosim_shared::frames::{arr, v3};
use railcosim_shared::output::Table;
use railcosim_shared::{ContactResult, ModelError, VehicleModel, WheelState};

use crate::error::VehicleError;

use dynamics::{BF, BL, CB, Geometry, NQ, Q, SectionDef, State, WS, WheelLin, rhs, rhs_flex, ws_kin};
use flexible::{Deformation, FlexWheelsets, MAX_MODAL};

/// Mass and principal inertias of a body, kg and kg m².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub ixx: f64,
    pub iyy: f64,
    pub izz: f64,
}

/// Stiffness (N/m) and damping (N s/m) of a suspension element in x, y, z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring3 {
    pub kx: f64,
    pub ky: f64,
    pub kz: f64,
    pub cx: f64,
    pub cy: f64,
    pub cz: f64,
}

/// Parameters of the coach, SI (defaults: the Manchester benchmark vehicle 1, Iwnicki 1998).
#[derive(Debug, Clone, PartialEq)]
pub struct CoachParams {
    /// Forward speed v0, m/s.
    pub speed: f64,
    /// Initial lateral displacement of the leading wheelset, m.
    pub initial_lateral: f64,
    pub carbody: Inertia,
    pub carbody_height: f64,
    pub bogie: Inertia,
    pub bogie_height: f64,
    pub wheelset: Inertia,
    pub bolster_mass: f64,
    pub bolster_izz: f64,
    pub bolster_height: f64,
    /// Half distance of the bogie centres, m.
    pub bogie_semi_spacing: f64,
    pub semi_wheelbase: f64,
    /// Nominal rolling radius r0, m.
    pub rolling_radius: f64,
    /// Lateral position of the wheel profile origins in frame A, m.
    pub wheel_half_spacing: f64,
    pub primary: Spring3,
    pub primary_semi_spacing: f64,
    pub primary_height: f64,
    pub secondary: Spring3,
    pub secondary_semi_spacing: f64,
    pub secondary_height: f64,
    /// Anti-roll bar stiffness per bogie, N m/rad.
    pub antiroll: f64,
    /// Lateral bump stop: (deflection m, force N), increasing; zero force up to the first entry.
    pub bump_stop: Vec<(f64, f64)>,
    /// Dry-friction moment between bolster and carbody M_0, N m, and Dahl angle φ_c, rad.
    pub friction_moment: f64,
    pub friction_angle: f64,
    pub gravity: f64,
    /// Vertical contact approach used when no settle solve is done, m (None: Hertz estimate).
    pub static_approach: Option<f64>,
    /// Linearised normal stiffness at Q for the fallback linearisation and the default approach, N/m.
    pub contact_stiffness: f64,
    /// Divergence limits: lift-off duration (s), wheelset rise (m), lateral displacement (m).
    pub liftoff_time: f64,
    pub climb_height: f64,
    pub derail_lateral: f64,
    /// Hold the wheelsets fixed (suspension-only runs on rigid supports, for tests).
    pub hold_wheelsets: bool,
    /// Rigid or flexible wheelsets (`vehicle.wheelsets`).
    pub wheelsets: Wheelsets,
}

/// The coach's wheelsets: rigid, or the built-in flexible wheelset ([`flexible`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wheelsets {
    Rigid,
    Flexible {
        /// Modes up to this frequency, Hz (`vehicle.wheelset_max_freq`).
        max_freq_hz: f64,
        /// Harmonics k = 0..=K (`vehicle.wheelset_harmonics`).
        harmonics: usize,
        /// Modal damping ratio (`vehicle.wheelset_damping`).
        damping: f64,
    },
}

impl Wheelsets {
    /// Default highest modal frequency of the flexible wheelsets, Hz.
    pub const MAX_FREQ_HZ: f64 = 1500.0;
    /// Default number of harmonics of the flexible wheelsets.
    pub const HARMONICS: usize = 6;

    /// The modes of the built-in flexible wheelset these wheelsets need (None: rigid), from
    /// the mode cache in `cache` or computed and stored there (the launcher calls this before
    /// the processes start, so that the vehicle process finds them cached).
    pub fn modes(
        &self,
        cache: Option<&Path>,
    ) -> Result<Option<crate::wheelset::model::ModeSet>, crate::wheelset::WheelsetError> {
        let Wheelsets::Flexible {
            max_freq_hz, harmonics, ..
        } = *self
        else {
            return Ok(None);
        };
        let section = crate::wheelset::builtin::section(crate::wheelset::builtin::MESH_SIZE);
        Ok(Some(
            crate::wheelset::cache::modes(cache, &section, harmonics, max_freq_hz)?.0,
        ))
    }
}

impl Default for CoachParams {
    fn default() -> Self {
        Self {
            speed: 400.0 / 3.6,
            initial_lateral: 3e-3,
            carbody: Inertia {
                mass: 32_000.0,
                ixx: 56_800.0,
                iyy: 1_970_000.0,
                izz: 1_970_000.0,
            },
            carbody_height: 1.8,
            bogie: Inertia {
                mass: 2_615.0,
                ixx: 1_722.0,
                iyy: 1_476.0,
                izz: 3_067.0,
            },
            bogie_height: 0.6,
            wheelset: Inertia {
                mass: 1_813.0,
                ixx: 1_120.0,
                iyy: 112.0,
                izz: 1_120.0,
            },
            bolster_mass: 600.0,
            bolster_izz: 600.0,
            bolster_height: 0.8275,
            bogie_semi_spacing: 9.5,
            semi_wheelbase: 1.28,
            rolling_radius: 0.46,
            wheel_half_spacing: 0.75,
            primary: Spring3 {
                kx: 31.391e6,
                ky: 3.884e6,
                kz: 1.220e6,
                cx: 15e3,
                cy: 2e3,
                cz: 4e3,
            },
            primary_semi_spacing: 1.0,
            primary_height: 0.46,
            secondary: Spring3 {
                kx: 160e3,
                ky: 160e3,
                kz: 430e3,
                cx: 0.0,
                cy: 32e3,
                cz: 20e3,
            },
            secondary_semi_spacing: 1.0,
            secondary_height: 0.8275,
            antiroll: 940e3,
            bump_stop: vec![(0.025, 0.0), (0.030, 600.0), (0.060, 29.2e3), (0.065, 230e3)],
            friction_moment: 10e3,
            friction_angle: 1e-3,
            gravity: 9.81,
            static_approach: None,
            contact_stiffness: 1e9,
            liftoff_time: 0.05,
            climb_height: 0.01,
            derail_lateral: 0.05,
            hold_wheelsets: false,
            wheelsets: Wheelsets::Rigid,
        }
    }
}

impl CoachParams {
    /// Total mass of all bodies, kg.
    pub fn total_mass(&self) -> f64 {
        self.carbody.mass + 2.0 * (self.bolster_mass + self.bogie.mass) + 4.0 * self.wheelset.mass
    }

    /// Static vertical wheel load Q = m_total g / 8, N.
    pub fn wheel_load(&self) -> f64 {
        self.total_mass() * self.gravity / 8.0
    }

    /// Parameters with all damping and friction removed (energy tests).
    pub fn undamped(&self) -> Self {
        let mut p = self.clone();
        for s in [&mut p.primary, &mut p.secondary] {
            s.cx = 0.0;
            s.cy = 0.0;
            s.cz = 0.0;
        }
        p.friction_moment = 0.0;
        p
    }
}

pub use railcosim_shared::coupling::normal_solve;

/// Output name of generalised coordinate i (e.g. `ws1.y`).
pub fn coordinate_name(i: usize) -> String {
    const CB_N: [&str; 5] = ["y", "z", "roll", "pitch", "yaw"];
    const BF_N: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
    const WS_N: [&str; 6] = ["x", "y", "z", "roll", "yaw", "spin_angle"];
    match i {
        i if i < BL => format!("cb.{}", CB_N[i - CB]),
        i if i < BF => format!("bl{}.yaw", i - BL + 1),
        i if i < WS => format!("bf{}.{}", (i - BF) / 6 + 1, BF_N[(i - BF) % 6]),
        i if i < NQ => format!("ws{}.{}", (i - WS) / 6 + 1, WS_N[(i - WS) % 6]),
        _ => format!("coordinate {i}"),
    }
}

/// Names of the wheels, `ws<j>.<L|R>`, by contact id.
pub fn wheel_name(i: usize) -> String {
    format!(
        "wheelset {} {}",
        i / 2 + 1,
        if i.is_multiple_of(2) { "left" } else { "right" }
    )
}

/// Per-wheel memory of the previous step for the partner reconstruction.
#[derive(Debug, Clone, Copy)]
struct Previous {
    u: Vector3<f64>,
    rot: Matrix3<f64>,
    /// Deformation of the contact section (frame A; zero for rigid wheelsets).
    def: Vector3<f64>,
    normal_force: Vector3<f64>,
    n_patches: u32,
}

/// The coach model with its recorded history.
pub struct Coach {
    pub p: CoachParams,
    pub geo: Geometry,
    pub state: State,
    /// Vertical offset of the whole vehicle from its nominal geometry (−approach), m.
    pub datum: f64,
    h: f64,
    output_every: u64,
    t: f64,
    prev: [Option<Previous>; 8],
    liftoff_since: [Option<f64>; 8],
    /// Sub-steps used in the last macro step.
    pub last_substeps: usize,
    /// Whether [`Coach::settle`] found the equilibrium (else the first step corrects the datum).
    pub settled: bool,
    /// Contact results whose linearisation was refused (normal stiffness not restoring).
    pub rejected_linearisations: u64,
    pub table: Table,
    /// The modes of flexible wheelsets (None: rigid).
    pub flex: Option<FlexWheelsets>,
}

impl Coach {
    /// A coach at static equilibrium (preloaded springs, datum from `static_approach` or the
    /// Hertz estimate) with the initial disturbance applied; call [`Coach::settle`] to find the
    /// exact contact approach when the contact models can be evaluated before the run.
    pub fn new(p: CoachParams, step: f64, output_every: u64) -> Self {
        let geo = Geometry::new(&p);
        let datum = -p.static_approach.unwrap_or(1.5 * geo.wheel_load / p.contact_stiffness);
        let mut state = State::zero();
        for j in 0..4 {
            state.v[WS + 6 * j + 5] = p.speed / p.rolling_radius;
        }
        state.q[WS + 1] = p.initial_lateral;
        let table = Table::new(columns());
        Self {
            p,
            geo,
            state,
            datum,
            h: step,
            output_every: output_every.max(1),
            t: 0.0,
            prev: [None; 8],
            liftoff_since: [None; 8],
            last_substeps: 0,
            settled: false,
            rejected_linearisations: 0,
            table,
            flex: None,
        }
    }

    /// The coach of `p`, its flexible wheelsets' modes computed, or read from the mode cache in
    /// `cache` (`railcosim_shared::cache::cache_dir()` in a run), when `p.wheelsets` asks for them.
    pub fn build(p: CoachParams, step: f64, output_every: u64, cache: Option<&Path>) -> Result<Self, VehicleError> {
        let wheelsets = p.wheelsets;
        let mut coach = Self::new(p, step, output_every);
        if let (Some(set), Wheelsets::Flexible { damping, .. }) = (wheelsets.modes(cache)?, wheelsets) {
            let modal = crate::wheelset::modal::ModalWheelset::builtin(&set, damping);
            coach.flex = Some(FlexWheelsets::new(&modal)?);
        }
        Ok(coach)
    }

    /// Deformation of wheelset j's contacts and journals (zero for rigid wheelsets).
    pub fn deformation(&self, j: usize) -> Deformation {
        match &self.flex {
            Some(f) => f.deformation(
                &self.state.flex.q[j],
                &self.state.flex.v[j],
                self.state.v[WS + 6 * j + 5],
            ),
            None => Deformation::default(),
        }
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Static vertical wheel load Q, N.
    pub fn wheel_load(&self) -> f64 {
        self.geo.wheel_load
    }

    /// Absolute position of wheelset j's centre, inertial, m.
    pub fn wheelset_centre(&self, j: usize) -> Vector3<f64> {
        let i = WS + 6 * j;
        let q = &self.state.q;
        Vector3::new(
            self.p.speed * self.t + self.geo.wheelset_x[j] + q[i],
            q[i + 1],
            self.p.rolling_radius + self.datum + q[i + 2],
        )
    }

    /// Value of a named DOF (output column name), if it exists.
    pub fn dof(&self, name: &str) -> Option<f64> {
        let cols = columns();
        let row = self.row(&[]);
        cols.iter().position(|c| c == name).and_then(|i| row.get(i).copied())
    }

    fn row(&self, contacts: &[ContactResult]) -> Vec<f64> {
        let (q, v) = (&self.state.q, &self.state.v);
        let mut row = Vec::with_capacity(128);
        row.push(self.t);
        for c in 0..5 {
            row.push(q[CB + c]);
        }
        for k in 0..2 {
            row.push(q[BL + k]);
            row.push(-self.p.friction_moment * self.state.z[k]);
        }
        for k in 0..2 {
            let i = BF + 6 * k;
            for c in 0..6 {
                row.push(q[i + c]);
            }
            row.push(v[i + 1]);
            row.push(v[i + 5]);
        }
        for j in 0..4 {
            let i = WS + 6 * j;
            for c in 0..5 {
                row.push(q[i + c]);
            }
            row.push(v[i + 5]);
            row.push(v[i + 1]);
            row.push(v[i + 4]);
        }
        for i in 0..8 {
            match contacts.get(i) {
                Some(c) => {
                    let np = (c.n_patches as usize).min(c.patches.len());
                    let pa = &c.patches[..np];
                    row.push(pa.iter().map(|p| p.normal_force).sum());
                    row.extend(c.force);
                    row.push(pa.iter().map(|p| p.fx).sum());
                    row.push(pa.iter().map(|p| p.fy).sum());
                    row.push(pa.iter().map(|p| p.pmax_pa).fold(0.0, f64::max) * 1e-6);
                    row.push(pa.iter().map(|p| p.max_power_density_w_m2).fold(0.0, f64::max) * 1e-6);
                    row.push(pa.first().map(|p| p.contact_angle).unwrap_or(0.0));
                    row.push(c.n_patches as f64);
                }
                None => row.extend([0.0; 10]),
            }
        }
        for i in 0..8 {
            let j = i / 2;
            let rim = match &self.flex {
                Some(_) => self.deformation(j).rim[i % 2],
                None => 0.0,
            };
            row.push(q[WS + 6 * j + 3] + rim);
        }
        row
    }

    /// Accelerations and Dahl rates of the current state with the given contact results applied
    /// as they are (the right-hand side at the start of a step): for linear (eigenvalue) analyses
    /// of the coupled vehicle and contact.
    pub fn acceleration(&self, contacts: &[ContactResult]) -> (Q, [f64; 2]) {
        let lins: [WheelLin; 8] = std::array::from_fn(|i| match contacts.get(i) {
            Some(c) => {
                let j = i / 2;
                let kin = ws_kin(&self.state.q, &self.state.v, j);
                let arm = v3(c.reference_point) - self.wheelset_centre(j);
                let r_a = kin.rot.transpose() * arm;
                let omega = kin.omega_a + kin.rot * Vector3::new(0.0, kin.spin_rate, 0.0);
                WheelLin {
                    active: true,
                    f0: v3(c.force),
                    m0: v3(c.moment),
                    r_a,
                    d0: kin.u + arm - r_a,
                    v0: kin.du + omega.cross(&arm),
                    omega0: omega,
                    rot0: kin.rot,
                    ..Default::default()
                }
            }
            None => WheelLin::default(),
        });
        rhs(&self.p, &self.geo, &self.state, &lins, 0.0)
    }

    /// Linearised contact of every wheel for this step (module docs, "Coupling").
    fn linearise(&mut self, contacts: &[ContactResult]) -> [WheelLin; 8] {
        let mut lins = [WheelLin::default(); 8];
        let q_load = self.geo.wheel_load;
        let defs: [Deformation; 4] = std::array::from_fn(|j| self.deformation(j));
        for (i, c) in contacts.iter().enumerate().take(8) {
            let j = i / 2;
            let kin = ws_kin(&self.state.q, &self.state.v, j);
            let def = SectionDef::of(&defs[j], i % 2);
            let o = self.wheelset_centre(j);
            let p_ref = v3(c.reference_point);
            let arm = p_ref - o;
            let r_a = kin.rot.transpose() * arm;
            let omega = kin.omega_a + kin.rot * Vector3::new(0.0, kin.spin_rate, 0.0);
            // A linearisation whose normal stiffness is not restoring is not used: the
            // Hertzian fallback is (railcosim_shared::coupling::linearise).
            let lin = railcosim_shared::coupling::linearise(c, p_ref, self.p.contact_stiffness, q_load);
            if lin.rejected {
                self.rejected_linearisations += 1;
            }
            let (normals, normal_force, k, cm) = (lin.normals, lin.normal_force, lin.stiffness, lin.damping);
            let d0 = kin.u + arm - r_a + kin.rot * def.u;
            let mut v_partner = Vector3::zeros();
            if let Some(prev) = &self.prev[i]
                && prev.n_patches == c.n_patches
                && c.n_patches > 0
            {
                let d_prev = prev.u + prev.rot * (r_a + prev.def) - r_a;
                let k_tt = k.fixed_view::<3, 3>(0, 0).into_owned();
                if let Some(x) = normal_solve(&normals, &k_tt, &(normal_force - prev.normal_force)) {
                    let d_rail = (d0 - d_prev) - x;
                    v_partner = d_rail / self.h;
                }
            }
            self.prev[i] = Some(Previous {
                u: kin.u,
                rot: kin.rot,
                def: def.u,
                normal_force,
                n_patches: c.n_patches,
            });
            lins[i] = WheelLin {
                active: true,
                f0: v3(c.force),
                m0: v3(c.moment),
                r_a,
                d0,
                v0: kin.du + omega.cross(&arm) + kin.rot * def.u_rate,
                omega0: omega,
                rot0: kin.rot,
                k,
                c: cm,
                v_partner,
                def0: def.u,
                rim0: def.rim,
                def_rate0: def.u_rate,
                rim_rate0: def.rim_rate,
            };
        }
        lins
    }

    /// First-step equilibrium correction when no settle solve was possible: one Newton step on
    /// the vertical datum from the step-0 results (Σ F_z → 8 Q with Σ K_zz), applied to the
    /// linearised forces as well, and spin rates set for zero longitudinal creepage.
    fn correct_datum(&mut self, contacts: &[ContactResult], lins: &mut [WheelLin; 8]) {
        let q_load = self.geo.wheel_load;
        let fz: f64 = contacts.iter().map(|c| c.force[2]).sum();
        let kzz: f64 = lins.iter().map(|l| l.k[(2, 2)]).sum();
        if kzz >= -1e3 {
            return;
        }
        let dz = ((8.0 * q_load - fz) / kzz).clamp(-1e-3, 1e-3);
        self.datum += dz;
        let shift = nalgebra::Vector6::new(0.0, 0.0, dz, 0.0, 0.0, 0.0);
        for l in lins.iter_mut() {
            let df = l.k * shift;
            l.f0 += Vector3::new(df[0], df[1], df[2]);
            l.m0 += Vector3::new(df[3], df[4], df[5]);
        }
        // Spin for zero longitudinal creepage (see `Coach::settle`).
        for j in 0..4 {
            let xi: Vec<f64> = (0..2)
                .filter_map(|s| contacts.get(2 * j + s))
                .filter(|c| c.n_patches > 0)
                .map(|c| c.patches[0].creepage[0])
                .collect();
            if xi.len() == 2 {
                self.state.v[WS + 6 * j + 5] /= 1.0 - 0.5 * (xi[0] + xi[1]);
            }
        }
        self.settled = true;
    }

    /// Number of RK4 sub-steps for this macro step.
    fn substeps(&self, lins: &[WheelLin]) -> usize {
        let half = 0.5 * self.p.wheelset.mass;
        let mut rate = self.geo.omega_suspension;
        let mut modal_rate: f64 = 0.0;
        let r0 = self.p.rolling_radius;
        let b = self.p.wheel_half_spacing;
        let spin = (0..4).map(|j| self.state.v[WS + 6 * j + 5].abs()).fold(0.0, f64::max);
        for l in lins.iter().filter(|l| l.active) {
            let kn = l.k.fixed_view::<3, 3>(0, 0).norm();
            let cn = l.c.fixed_view::<3, 3>(0, 0).norm();
            rate = rate
                .max((kn / half).sqrt())
                .max((kn * b * b / self.p.wheelset.ixx).sqrt())
                .max(cn / half)
                .max(cn * b * b / self.p.wheelset.izz)
                .max(cn * r0 * r0 / self.p.wheelset.iyy);
            if let Some(f) = &self.flex {
                modal_rate = modal_rate.max(f.rate(spin, kn).hypot(cn * f.contact_weight));
            }
        }
        if let Some(f) = &self.flex {
            modal_rate = modal_rate.max(f.rate(spin, 0.0));
        }
        // The modal rates to RK4's stability (|h λ| <= 2.8 on both axes, here 2), not to its
        // accuracy: the highest modes are the truncation's edge (`flexible` module docs,
        // "Time step").
        let n = (self.h * rate / 0.8).ceil().max((self.h * modal_rate / 2.0).ceil());
        (n as usize).clamp(1, 10_000)
    }

    /// Errs naming the first non-finite coordinate and how many there are.
    fn check_finite(&self) -> Result<(), VehicleError> {
        let bad: Vec<usize> = (0..2 * NQ)
            .filter(|&i| {
                let x = if i < NQ { self.state.q[i] } else { self.state.v[i - NQ] };
                !x.is_finite()
            })
            .collect();
        match bad.first() {
            None => Ok(()),
            Some(&i) => Err(VehicleError::NotFinite {
                t: self.t,
                coordinate: format!("{}{}", coordinate_name(i % NQ), if i >= NQ { " rate" } else { "" }),
                count: bad.len(),
                total: 2 * NQ,
            }),
        }
    }

    fn check(&mut self, contacts: &[ContactResult]) -> Result<(), VehicleError> {
        let t = self.t;
        self.check_finite()?;
        if let Some((i, _)) = contacts
            .iter()
            .enumerate()
            .find(|(_, c)| c.force.iter().chain(c.moment.iter()).any(|x| !x.is_finite()))
        {
            return Err(VehicleError::ContactNotFinite {
                t,
                contact: i,
                wheel: wheel_name(i).to_string(),
            });
        }
        for (i, c) in contacts.iter().enumerate().take(8) {
            let np = (c.n_patches as usize).min(c.patches.len());
            let fn_: f64 = c.patches[..np].iter().map(|p| p.normal_force).sum();
            if fn_ > 0.0 {
                self.liftoff_since[i] = None;
            } else {
                let since = *self.liftoff_since[i].get_or_insert(t - self.h);
                if t - since > self.p.liftoff_time {
                    return Err(VehicleError::LiftOff {
                        t,
                        contact: i,
                        wheel: wheel_name(i).to_string(),
                        since,
                        limit: self.p.liftoff_time,
                    });
                }
            }
        }
        for j in 0..4 {
            let i = WS + 6 * j;
            let (y, z) = (self.state.q[i + 1], self.state.q[i + 2]);
            if z > self.p.climb_height {
                return Err(VehicleError::FlangeClimb {
                    t,
                    wheelset: j + 1,
                    rise_mm: z * 1e3,
                    limit_mm: self.p.climb_height * 1e3,
                    y_mm: y * 1e3,
                });
            }
            if y.abs() > self.p.derail_lateral {
                return Err(VehicleError::Derailed {
                    t,
                    wheelset: j + 1,
                    y_mm: y * 1e3,
                    limit_mm: self.p.derail_lateral * 1e3,
                });
            }
        }
        Ok(())
    }

    /// Integrates one macro step with the given linearised contacts.
    fn integrate(&mut self, lins: &[WheelLin]) {
        let n_sub = self.substeps(lins);
        self.last_substeps = n_sub;
        let hs = self.h / n_sub as f64;
        let p = &self.p;
        let g = &self.geo;
        let flex = self.flex.as_ref();
        let nm = flex.map_or(0, |f| f.n);
        type Modal = [[f64; MAX_MODAL]; 4];
        let add = |s: &State, dq: &Q, dv: &Q, dz: &[f64; 2], fq: &Modal, fv: &Modal, f: f64| {
            let mut out = State {
                q: s.q + dq * f,
                v: s.v + dv * f,
                z: [s.z[0] + f * dz[0], s.z[1] + f * dz[1]],
                flex: s.flex,
            };
            for j in 0..4 {
                for m in 0..nm {
                    out.flex.q[j][m] += f * fq[j][m];
                    out.flex.v[j][m] += f * fv[j][m];
                }
            }
            out
        };
        let mut s = self.state;
        let mut a = [[[0.0; MAX_MODAL]; 4]; 4];
        for m in 0..n_sub {
            let tau = m as f64 * hs;
            let (a1, z1) = rhs_flex(p, g, flex, &s, lins, tau, Some(&mut a[0]));
            let s2 = add(&s, &s.v, &a1, &z1, &s.flex.v, &a[0], hs / 2.0);
            let (a2, z2) = rhs_flex(p, g, flex, &s2, lins, tau + hs / 2.0, Some(&mut a[1]));
            let s3 = add(&s, &s2.v, &a2, &z2, &s2.flex.v, &a[1], hs / 2.0);
            let (a3, z3) = rhs_flex(p, g, flex, &s3, lins, tau + hs / 2.0, Some(&mut a[2]));
            let s4 = add(&s, &s3.v, &a3, &z3, &s3.flex.v, &a[2], hs);
            let (a4, z4) = rhs_flex(p, g, flex, &s4, lins, tau + hs, Some(&mut a[3]));
            s.q += (s.v + (s2.v + s3.v) * 2.0 + s4.v) * (hs / 6.0);
            s.v += (a1 + (a2 + a3) * 2.0 + a4) * (hs / 6.0);
            for k in 0..2 {
                s.z[k] = (s.z[k] + hs / 6.0 * (z1[k] + 2.0 * (z2[k] + z3[k]) + z4[k])).clamp(-1.0, 1.0);
            }
            for j in 0..4 {
                for i in 0..nm {
                    let vq = s.flex.v[j][i] + 2.0 * (s2.flex.v[j][i] + s3.flex.v[j][i]) + s4.flex.v[j][i];
                    let va = a[0][j][i] + 2.0 * (a[1][j][i] + a[2][j][i]) + a[3][j][i];
                    s.flex.q[j][i] += hs / 6.0 * vq;
                    s.flex.v[j][i] += hs / 6.0 * va;
                }
            }
        }
        self.state = s;
    }
}

/// Output column names (vehicle.csv), SI: m, rad, m/s, rad/s, N, N m; `_mpa`, `_w_mm2` as named.
pub fn columns() -> Vec<String> {
    let mut c = vec!["t".to_string()];
    for d in ["y", "z", "roll", "pitch", "yaw"] {
        c.push(format!("cb.{d}"));
    }
    for k in 1..=2 {
        c.push(format!("bl{k}.yaw"));
        c.push(format!("bl{k}.friction_moment"));
    }
    for k in 1..=2 {
        for d in ["x", "y", "z", "roll", "pitch", "yaw", "y_dot", "yaw_dot"] {
            c.push(format!("bf{k}.{d}"));
        }
    }
    for j in 1..=4 {
        for d in ["x", "y", "z", "roll", "yaw", "spin_rate", "y_dot", "yaw_dot"] {
            c.push(format!("ws{j}.{d}"));
        }
    }
    for i in 0..8 {
        for d in [
            "fn",
            "fx",
            "fy",
            "fz",
            "creep_fx",
            "creep_fy",
            "pmax_mpa",
            "max_power_density_w_mm2",
            "contact_angle",
            "n_patches",
        ] {
            c.push(format!("c{i}.{d}"));
        }
    }
    for i in 0..8 {
        c.push(format!("c{i}.rim_roll"));
    }
    c
}

impl VehicleModel for Coach {
    fn wheel_count(&self) -> usize {
        8
    }

    fn settle(
        &mut self,
        oracle: &mut dyn railcosim_shared::ContactOracle,
    ) -> Result<Option<railcosim_shared::SettleReport>, railcosim_shared::ModelError> {
        if self.p.hold_wheelsets {
            return Ok(None);
        }
        let settled = self.settle_with(oracle)?;
        if !settled.unseated.is_empty() {
            eprintln!(
                "railcosim-vehicle: wheelsets {:?} could not be seated on the rails; they start where the disturbance put them",
                settled.unseated
            );
        }
        Ok(Some(settled.report()))
    }

    fn speed(&self) -> f64 {
        self.p.speed
    }

    fn wheel_states(&self, out: &mut [WheelState]) {
        let r0 = self.p.rolling_radius;
        for (i, w) in out.iter_mut().enumerate().take(8) {
            let j = i / 2;
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            let kin = ws_kin(&self.state.q, &self.state.v, j);
            let o = self.wheelset_centre(j);
            let vel = kin.du + Vector3::new(self.p.speed, 0.0, 0.0);
            let q = &self.state.q;
            let section = [0.0, side * self.p.wheel_half_spacing, -r0];
            let def = match &self.flex {
                Some(_) => SectionDef::of(&self.deformation(j), i % 2),
                None => SectionDef::default(),
            };
            *w = WheelState {
                origin: arr(&o),
                angles: [q[WS + 6 * j + 4], q[WS + 6 * j + 3], 0.0],
                velocity: arr(&vel),
                angular_velocity: arr(&kin.omega_a),
                spin_angle: q[WS + 6 * j + 5],
                spin_rate: kin.spin_rate,
                section_origin: arr(&(Vector3::from(section) + def.u)),
                section_rotation: [def.rim, 0.0, 0.0],
                section_velocity: arr(&def.u_rate),
                section_angular_velocity: [def.rim_rate, 0.0, 0.0],
                nominal_contact: section,
                nominal_radius: r0,
                ..Default::default()
            };
        }
    }

    fn record(&mut self, n: u64, contacts: &[ContactResult]) {
        if n.is_multiple_of(self.output_every) {
            let row = self.row(contacts);
            self.table.push(row);
        }
    }

    fn advance(&mut self, n: u64, contacts: &[ContactResult]) -> Result<(), ModelError> {
        if contacts.len() != 8 {
            return Err(VehicleError::ContactCount {
                model: "coach",
                expected: 8,
                got: contacts.len(),
            }
            .into());
        }
        // A state that is already broken is reported where it is, before it spreads.
        self.check_finite()?;
        let mut lins = if self.p.hold_wheelsets {
            [WheelLin::default(); 8]
        } else {
            self.linearise(contacts)
        };
        if n == 0 && !self.settled && !self.p.hold_wheelsets {
            self.correct_datum(contacts, &mut lins);
        }
        self.integrate(&lins);
        self.t = (n + 1) as f64 * self.h;
        if self.p.hold_wheelsets {
            return Ok(());
        }
        Ok(self.check(contacts)?)
    }

    fn stream_parts(&mut self, run_dir: &Path) -> Result<(), ModelError> {
        Ok(self.table.stream_part(run_dir, "vehicle")?)
    }

    fn finish(&mut self, run_dir: &Path) -> Result<(), ModelError> {
        Ok(self.table.write_part(run_dir, "vehicle")?)
    }
}
