//! The contact of one wheel on its rail from the exchanged kinematics: the wheel and rail
//! profiles placed by the poses, every contact patch with its undeformed gap on the patch's
//! grid (module [`crate::interpenetration`]), and per patch either the boundary element
//! solution (module [`crate::bem`]) or Hertz + FASTSIM (modules [`crate::hertz`],
//! [`crate::fastsim`]). This is the model the contact process serves for the coach.
//!
//! # Frames and kinematics (inertial)
//!
//! The wheel: frame A from `WheelState` (origin o, R_A = Rz(ψ) Rx(φ)), a surface of revolution
//! of the wheel profile about A's y axis. The rail: its nominal placement from the track layout
//! (gauge, inclination, profile; [`crate::geometry`]) moved by the `RailState` displacement d
//! and small rotation θ: origin r = r_nom + d, axes exp(\[θ\]×) E_nom. At a patch with contact
//! frame (x rolling direction, y lateral, n from the rail into the wheel; [`crate::grid`])
//! through the rail point p, the material velocities are
//!
//!   v_w = v_o + ω_w × (p − o),  ω_w = ω_A + R_A (0, χ̇, 0);   v_r = ṙ + ω_r × (p − r),
//!
//! and the creepages, relative to the rolling speed V = v0,
//!
//!   ξ = (v_w − v_r)·x / V,   η = (v_w − v_r)·y / V,   φ = (ω_w − ω_r)·n / V  (1/m).
//!
//! A flexible wheelset's wheel is placed by its deformed rim cross-section at the contact
//! (`WheelState.section_*`, frame A): the rigid surface of revolution translated by
//! u = `section_origin` − `nominal_contact` and turned by the small rotation θ =
//! `section_rotation` about the nominal section origin s0 = `nominal_contact`, i.e. centre
//! o + R_A (s0 + u − R_θ s0) and axes R_A R_θ; its material velocity adds the section's
//! deformation rates (`section_velocity` u̇, `section_angular_velocity` θ̇):
//! v_w = v_o + ω_w × (p − o) + R_A u̇ + (R_A θ̇) × (p − o − R_A (s0 + u)), ω_w += R_A θ̇.
//! A rigid wheelset (u = 0, θ = 0, or no `nominal_contact` given) is placed by frame A alone.
//!
//! # The contact reference (`reference`, `rigid_slip`)
//!
//! A patch's frame — its reference point P (origin, the spin centre of the creepages) and its
//! contact plane (normal n, x the wheel's rolling direction projected on the plane, y = n × x)
//! — is taken per interpenetration region ([`crate::regions`]: slices k with rail points P_k,
//! rail normals n_k, normal interpenetrations e_k and trapezoid weights w_k) by one of
//! (CONTACT's digit D of DISCNS: 2 "wgt-wgt", 7 "icp-loc"; Vollebregt 2011, 2018):
//!
//! - `weighted` (default): P = Σ w_k P_k / Σ w_k, n ∝ Σ w_k n_k: the interpenetration-weighted
//!   centre and mean inclination; continuous in the pose;
//! - `contact-point`: the deepest slice k* = argmax e_k, P = P_k*, n = n_k*: the rigid contact
//!   point and local angle (what the FASTSIM model did before the regions; it jumps by mm where
//!   the gap is nearly conformal, docs/flange-contact.md);
//! - `pressure-centre`: BEM: start from `weighted`, solve, take the pressure centre
//!   c = Σ p_j (x_j, y_j) / Σ p_j of the solution in the plane, move P to the rail surface
//!   along n under P + c x + c y and n to the rail's normal there (central differences of the
//!   rail's height over the plane, ±0.25 mm), rebuild the gap field and solve again, until P
//!   moves less than [`PRESSURE_CENTRE_TOLERANCE`] (at most [`PRESSURE_CENTRE_ITERATIONS`]
//!   re-solves): 3 solves on every S1002 / 60E1 case measured (docs/contact-reference.md).
//!   FASTSIM: the Hertz pressure is symmetric about the ellipse centre, so its pressure centre
//!   is the weighted centre it starts from (same result as `weighted`).
//!
//! The creepages ξ, η, φ are those of P in that frame (below); the contact angle is
//! atan2(−σ n_y, n_z) (σ = +1 left, −1 right). FASTSIM places its ellipse at P in that plane.
//! The BEM's gap is measured along n over the plane's grid (offset `grid_offset` from P).
//!
//! The rigid slip of a BEM element at (x, y) of the plane (`rigid_slip`): `plane`:
//! w = (ξ − φ y, η + φ x̄) from P's creepages (x̄ = x + dx/2, the element's midpoint);
//! `surface` (default with the BEM): the wheel-minus-rail velocity of the material points on
//! the actual surfaces at the element, projected on the local tangent plane
//! ([`crate::surface_slip`]: the rolling radius and inclination varying across the patch).
//! FASTSIM takes the plane's (it ignores `surface`; the scenario reader refuses it).
//!
//! # Forces
//!
//! Per patch the normal force Fn along n, the creep forces Fx, Fy along x, y and the spin
//! moment Mz about n, all on the wheel. The result's reference point is the first (largest
//! normal force) patch's contact point; the moment is taken about it.
//!
//! - BEM: per interpenetration region ([`crate::regions`]) the gap field as is in the region's
//!   frame (its depth-weighted centroid and mean normal, continuous in the pose; the rigid gap
//!   minimum is not: it jumps from the flange root to the flank), grown over the region and
//!   stopped at the ridge to a neighbouring region, two regions blended into their union like
//!   FASTSIM's (the approach follows from the poses: prescribed interpenetration),
//!   Boussinesq–Cerruti elements, steady rolling with Coulomb friction.
//! - FASTSIM: per interpenetration region of the wheel over its rail ([`crate::regions`]: the
//!   runs of wheel slices with a negative gap, a pose-continuous set, unlike the gap minima,
//!   which jump by mm where the flange root is nearly conformal with the gauge corner) the
//!   equivalent Hertz ellipse at the region's depth-weighted centroid: the approach δ its
//!   largest normal interpenetration, the lateral curvature from its integrated interpenetration,
//!   the longitudinal one a secant of the exact normal gap over the ellipse's half length;
//!   F ∝ δ^{3/2}; two regions blended into their union while the ridge between them is low
//!   (`WheelRailContact::solve_fastsim`), so the force is continuous in the pose; Kalker's
//!   FASTSIM for the tangential problem. No gap grid is built.
//!
//! # Linearisation (for the coupling)
//!
//! With respect to the displacement and velocity of the wheel's material point at the
//! reference point relative to the rail (the convention of `railcosim_vehicle::coach`): per
//! patch K = −k_n n nᵀ with k_n = 3 Fn / (2 δ) (Hertz: Fn ∝ δ^{3/2}), and the creep damping
//! C = −s (G a b / V) (C11 x xᵀ + C22 y yᵀ) with Kalker's coefficients for the patch's half
//! extents a, b and the saturation s = |F_t| / |F_t,linear| (≤ 1); the moment rows carry the
//! patch's lever about the reference point; the rotation columns are zero.
//!
//! A wheel that does not touch its rail (lifted) gives zero force; a wheel off its rail
//! (nothing of it above the rail head) is an error (derailment).

use nalgebra::{Matrix3, Rotation3, Vector3};
use railcosim_shared::frames::{arr, axle_rotation, v3};
use railcosim_shared::{
    ContactModel, ContactResult, Distribution, MAX_CELLS, MAX_PATCHES, ModelError, Patch, RailState, WheelState,
};

use crate::bem::{BemContact, BemSettings};
use crate::error::{ContactError, PatchError};
use crate::fastsim::{fastsim, fastsim_totals};
use crate::geometry::{GeometryError, RailPlacement, Side, WheelPlacement, WheelsetGeometry};
use crate::geometry_table::TableGeometry;
use crate::grid::{ContactFrame, GapField, Grid};
use crate::hertz::{Hertz, KalkerCoefficients};
use crate::interpenetration::{FieldStarts, PatchOptions, field_around_from};
use crate::normal::NormalSpec;
use crate::regions::{Region, Regions, regions};
use crate::surface_slip::slip_offsets_from_heights;
use crate::tangential::{Creepage, ElementState};

/// Patch slots of the BEM warm starts: the two regions' own patches and their merged patch.
const SLOTS: usize = MAX_PATCHES + 1;

/// The slot of the merged patch of two regions (its own warm start: the merged patch is
/// solved in the same step as the first region's own patch).
const MERGED_SLOT: usize = MAX_PATCHES;

/// Smallest half width of the differences that give the FASTSIM patch's curvatures, m.
pub const CURVATURE_STENCIL: f64 = 1.0e-3;

/// Passes that refit the equivalent ellipse's curvatures over its own half axes (at most).
pub const ELLIPSE_ITERATIONS: usize = 3;

/// The refits stop once the half length moved by less than this share of itself: the
/// stencil then moves by less than a micrometre and the curvature by far less than the
/// interpolation error of the profiles.
pub const ELLIPSE_TOLERANCE: f64 = 1e-4;

/// Ridge (relative to the deeper region's vertical depth) below which two interpenetration
/// regions of a FASTSIM wheel are blended into their union (0 at a ridge of zero gap).
pub const MERGE_RIDGE: f64 = 0.5;

/// Largest ratio of the two curvature sums of a FASTSIM patch (a/b up to about 75). A guard
/// against a vanishing or negative longitudinal curvature only: the flange flank of S1002 on
/// 60E1 has B/A ≈ 150 (a/b ≈ 24, the BEM's shape too), and a cap of 40 there (the former
/// value) shortened the ellipse and cost 35–40 % of the normal force at a given approach.
pub const MAX_CURVATURE_RATIO: f64 = 1000.0;

/// Which solution each patch gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchModel {
    Bem,
    Fastsim,
}

/// Where a patch's reference point and contact plane are taken (module docs, "The contact
/// reference"; CONTACT's digit D of DISCNS: 2 "wgt-wgt", 7 "icp-loc").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reference {
    /// Interpenetration-weighted centre and mean normal of the region.
    Weighted,
    /// The region's rigid contact point (its deepest slice) and the local normal there.
    ContactPoint,
    /// The pressure centre of the solved patch (BEM: iterated; FASTSIM: the Hertz pressure is
    /// symmetric about the ellipse centre, so it is the weighted centre).
    PressureCentre,
}

impl Reference {
    /// The scenario / case names, in the order of [`Reference::code`] 1, 2, 3.
    pub const NAMES: [&'static str; 3] = ["weighted", "contact-point", "pressure-centre"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self.code() as usize - 1]
    }

    /// Code in `Distribution::reference`: 1 weighted, 2 contact-point, 3 pressure-centre.
    pub fn code(self) -> u32 {
        match self {
            Reference::Weighted => 1,
            Reference::ContactPoint => 2,
            Reference::PressureCentre => 3,
        }
    }

    /// The reference of a name of [`Reference::NAMES`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "weighted" => Some(Reference::Weighted),
            "contact-point" => Some(Reference::ContactPoint),
            "pressure-centre" => Some(Reference::PressureCentre),
            _ => None,
        }
    }
}

/// The rigid slip of the BEM's elements (module [`crate::surface_slip`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigidSlip {
    /// From the creepages on the reference plane: (ξ − φ y, η + φ x).
    Plane,
    /// From the wheel and rail material velocities on the actual surfaces at each element.
    Surface,
}

impl RigidSlip {
    pub const NAMES: [&'static str; 2] = ["plane", "surface"];

    pub fn name(self) -> &'static str {
        match self {
            RigidSlip::Plane => "plane",
            RigidSlip::Surface => "surface",
        }
    }
}

/// Largest number of re-solves of the `pressure-centre` reference.
pub const PRESSURE_CENTRE_ITERATIONS: usize = 8;

/// The `pressure-centre` iteration stops when the reference moves less than this, m.
pub const PRESSURE_CENTRE_TOLERANCE: f64 = 1e-6;

/// Where the interpenetration regions come from (`[contact] geometry`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeometryMode {
    /// The whole wheel profile scanned at every solve on the exact profiles.
    Online,
    /// The scan windows of [`crate::geometry_table`] on the tabulated profiles (FASTSIM: the
    /// ellipse's curvatures too; the BEM's gap field stays on the exact profiles).
    Table,
}

impl GeometryMode {
    pub const NAMES: [&'static str; 2] = ["table", "online"];

    pub fn name(self) -> &'static str {
        match self {
            GeometryMode::Online => "online",
            GeometryMode::Table => "table",
        }
    }
}

/// Parameters of the wheel–rail contact of one wheel.
#[derive(Debug, Clone)]
pub struct WheelRailSettings {
    pub model: PatchModel,
    /// Combined shear modulus G, Pa, and Poisson's ratio ν.
    pub shear_modulus: f64,
    pub poisson: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
    /// Patch grids (element size da, potential area).
    pub patch: PatchOptions,
    /// FASTSIM cells along x and strips along y.
    pub fastsim_cells: (usize, usize),
    /// Steps between recorded distributions (0: only the last step).
    pub record_every: u64,
    /// Creepages prescribed instead of those of the wheelset motion (each independently).
    pub creep_override: CreepOverride,
    /// The patch's reference point and contact plane.
    pub reference: Reference,
    /// The BEM's rigid slip (FASTSIM: the plane's only, whatever this says).
    pub rigid_slip: RigidSlip,
    /// On-line geometry or the geometry tables.
    pub geometry: GeometryMode,
    /// The BEM's convergence tolerances (normal, tangential; [`crate::bem::BemSettings`]).
    pub bem_tolerances: (f64, f64),
}

/// Creepages that replace the kinematic ones, each independently (None: from the motion).
/// A prescribed component is the same for every patch; the BEM takes it at the patch frame's
/// origin (its spin lever still acts across the patch), FASTSIM at the ellipse centre, so the
/// reported creepage of the patch equals the prescribed value. With `rigid_slip = "surface"`
/// the surfaces' deviation from the plane's rigid slip ([`crate::surface_slip`]) stays that of
/// the motion and is added to the prescribed creepages' rigid slip.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CreepOverride {
    pub xi: Option<f64>,
    /// Lateral creepage η.
    pub eta: Option<f64>,
    /// Spin φ, 1/m.
    pub phi: Option<f64>,
}

impl CreepOverride {
    /// The kinematic creepage with the prescribed components replaced.
    pub fn apply(&self, c: Creepage) -> Creepage {
        Creepage {
            xi: self.xi.unwrap_or(c.xi),
            eta: self.eta.unwrap_or(c.eta),
            phi: self.phi.unwrap_or(c.phi),
        }
    }
}

impl Default for WheelRailSettings {
    fn default() -> Self {
        Self {
            model: PatchModel::Bem,
            shear_modulus: 210e9 / (2.0 * 1.3),
            poisson: 0.3,
            mu: 0.3,
            patch: PatchOptions::default(),
            fastsim_cells: (30, 30),
            record_every: 0,
            bem_tolerances: {
                let b = BemSettings::default();
                (b.normal_control.tol, b.tangential_control.tol)
            },
            creep_override: CreepOverride::default(),
            reference: Reference::Weighted,
            rigid_slip: RigidSlip::Surface,
            geometry: GeometryMode::Online,
        }
    }
}

/// What a patch's solution looked like (for the recorder).
#[derive(Debug, Clone)]
enum Solved {
    Bem {
        field: GapField,
        sol: crate::bem::PatchSolution,
    },
    /// FASTSIM: its ellipse and creepages; the cell arrays are marched again only when a
    /// distribution is recorded ([`crate::fastsim::fastsim`], the same march as the totals).
    Fastsim {
        frame: ContactFrame,
        hertz: Hertz,
        creep: Creepage,
        speed: f64,
    },
}

/// The wheel–rail contact model of one wheel, with warm starts per patch slot.
pub struct WheelRailContact {
    pub settings: WheelRailSettings,
    pub geometry: WheelsetGeometry,
    /// BEM solvers (warm starts) per patch slot: 0 and 1 the regions' own patches, 2 the merged
    /// patch of two regions ([`MERGED_SLOT`]).
    bem: Vec<BemContact>,
    /// Per slot as `bem`, the intersections of the slot's last gap field (Newton starts of the
    /// next one, [`crate::interpenetration::field_around_from`]).
    starts: Vec<Option<FieldStarts>>,
    last: Vec<Solved>,
    /// Per patch of the last solve (as `last`): the reference frame, contact angle and the
    /// solves the reference took (pressure-centre: 1 + re-solves).
    refs: Vec<(ContactFrame, f64, usize)>,
    /// The geometry tables and tabulated profiles (`geometry = "table"`).
    table: Option<TableGeometry>,
    /// Solves whose regions came from a table window, and from the whole-profile scan.
    table_served: (u64, u64),
}

/// Per-patch result in inertial vectors.
#[derive(Clone)]
struct PatchOut {
    patch: Patch,
    force: Vector3<f64>,
    moment: Vector3<f64>,
    k: Matrix3<f64>,
    c: Matrix3<f64>,
    /// The reference frame, its contact angle and the solves it took.
    reference: (ContactFrame, f64, usize),
}

impl WheelRailContact {
    pub fn new(settings: WheelRailSettings, geometry: WheelsetGeometry) -> Result<Self, ContactError> {
        crate::hertz::check_material(settings.shear_modulus, settings.poisson)?;
        if !(settings.mu >= 0.0) {
            return Err(ContactError::BadInput(format!(
                "friction coefficient mu must be >= 0, got {}",
                settings.mu
            )));
        }
        let d = BemSettings::default();
        let bem_settings = BemSettings {
            shear_modulus: settings.shear_modulus,
            poisson: settings.poisson,
            normal_control: crate::normal::SolverControl {
                tol: settings.bem_tolerances.0,
                ..d.normal_control
            },
            tangential_control: crate::normal::SolverControl {
                tol: settings.bem_tolerances.1,
                ..d.tangential_control
            },
            ..d
        };
        let bem = (0..SLOTS)
            .map(|_| BemContact::new(bem_settings))
            .collect::<Result<Vec<_>, _>>();
        let table = (settings.geometry == GeometryMode::Table)
            .then(|| TableGeometry::new(&geometry, &railcosim_shared::cache::cache_dir()));
        Ok(Self {
            settings,
            geometry,
            bem: bem?,
            starts: vec![None; SLOTS],
            last: Vec::new(),
            refs: Vec::new(),
            table,
            table_served: (0, 0),
        })
    }

    /// Solver iterations of patch `k` of the last solve (BEM: normal + tangential; FASTSIM,
    /// a single pass: 1), in the order of the result's patches.
    pub fn patch_iterations(&self, k: usize) -> Option<usize> {
        match self.last.get(k)? {
            Solved::Bem { sol, .. } => Some(sol.normal_iterations + sol.tangential_iterations),
            Solved::Fastsim { .. } => Some(1),
        }
    }

    /// The reference of patch `k` of the last solve (result order): its frame (origin = the
    /// reference point, n the contact plane's normal), contact angle (rad) and the solves the
    /// reference took (1, or 1 + the re-solves of `pressure-centre`).
    pub fn patch_reference(&self, k: usize) -> Option<(ContactFrame, f64, usize)> {
        self.refs.get(k).copied()
    }

    /// Solves whose regions came from a table window and from the whole-profile scan (table
    /// mode; both 0 on-line).
    pub fn table_served(&self) -> (u64, u64) {
        self.table_served
    }

    /// BEM tangential solves kept at a residual above the tolerance (within
    /// [`crate::bem::LOOSE_FACTOR`] of it) so far, all patches.
    pub fn loose_solves(&self) -> usize {
        self.bem.iter().map(|b| b.loose).sum()
    }

    /// The profiles the FASTSIM ellipse is measured on: the tabulated ones in table mode.
    fn ellipse_profiles(&self) -> (&crate::profile::Profile, &crate::profile::Profile) {
        match &self.table {
            Some(t) => (&t.wheel, &t.rail),
            None => (&self.geometry.wheel, &self.geometry.rail),
        }
    }

    /// The wheel placement of a wheel state: frame A, moved with the deformed rim section of a
    /// flexible wheelset (module docs, "Frames and kinematics").
    pub fn wheel_placement(&self, side: Side, wheel: &WheelState) -> WheelPlacement {
        let rot = axle_rotation(wheel.angles[0], wheel.angles[1]);
        let mut wp = WheelPlacement {
            centre: v3(wheel.origin),
            rot,
            side,
            taping_half_distance: self.geometry.wheelset.taping_half_distance(),
            nominal_radius: self.geometry.wheelset.nominal_radius,
        };
        if let Some((u, turn)) = section_deformation(wheel) {
            let s0 = v3(wheel.nominal_contact);
            wp.centre += rot * (s0 + u - turn * s0);
            wp.rot = rot * turn;
        }
        wp
    }

    /// The rail placement: nominal, moved by the rail state, at the wheel's x.
    pub fn rail_placement(&self, side: Side, rail: &RailState, x: f64) -> RailPlacement {
        let nominal = self.geometry.rail_placement(side);
        let turn = Rotation3::from_scaled_axis(v3(rail.rotation)).into_inner();
        let mut origin = nominal.origin + v3(rail.displacement);
        origin.x += x;
        RailPlacement {
            origin,
            axes: turn * nominal.axes,
        }
    }

    /// The boundary element solution of one patch's gap field.
    fn solve_bem_patch(
        &mut self,
        slot: usize,
        field: GapField,
        ctx: &Kin,
        contact_angle: f64,
        rolling_radius: f64,
    ) -> Result<Option<(PatchOut, Solved)>, PatchError> {
        let delta = -field.gap.iter().cloned().fold(f64::INFINITY, f64::min);
        if !(delta > 0.0) {
            return Ok(None);
        }
        let f = field.frame;
        let speed = ctx.speed;
        // Creepages at the frame origin; the BEM carries the spin lever itself. Prescribed
        // components replace the kinematic ones.
        let ov = self.settings.creep_override;
        let creep = ov.apply(ctx.creepage(&f, f.origin));
        let loose = self.bem[slot].loose;
        let sol = self.bem[slot].solve(&field, NormalSpec::Approach(0.0), creep, speed, self.settings.mu)?;
        if self.bem[slot].loose > loose {
            // The process's log (stderr): the first ten, then every hundredth.
            let k = self.loose_solves() as u64;
            if k <= 10 || k.is_multiple_of(100) {
                eprintln!(
                    "warning: BEM patch {slot}: tangential solve kept within {} tolerances after its budget (fallback march), {k} so far",
                    crate::bem::LOOSE_FACTOR
                );
            }
        }
        if !(sol.fn_ > 0.0) {
            return Ok(None);
        }
        let c = sol.contact_point(&field);
        // Spin moment about the pressure centroid instead of the frame origin.
        let mz = sol.mz - (sol.centre.0 * sol.fy - sol.centre.1 * sol.fx);
        let scalars = Scalars {
            fn_: sol.fn_,
            fx: sol.fx,
            fy: sol.fy,
            mz,
            delta,
            creep: ov.apply(ctx.creepage(&f, c)),
            area: sol.area,
            pmax: sol.pmax,
            half: (sol.half_x, sol.half_y),
            power: sol.power,
            max_power: sol.max_power_density,
            n_contact: sol.n_contact as u32,
            n_slip: sol.n_slip as u32,
            speed,
        };
        let out = self.patch_out(&f, c, scalars, contact_angle, rolling_radius);
        Ok(Some((out, Solved::Bem { field, sol })))
    }

    /// Hertz + FASTSIM on the interpenetration regions of the wheel over its rail
    /// ([`crate::regions`]): one equivalent ellipse per region, two regions blended into their
    /// union while the ridge between them is low.
    ///
    /// Per region: the contact frame at its depth-weighted centroid with its depth-weighted
    /// mean normal; Hertz from the approach δ (the region's largest normal interpenetration),
    /// the lateral curvature B = 16 δ³ / (9 W²) of the parabola δ − B y² that has the region's
    /// integrated interpenetration W = ∫ e ds (exact for a quadratic gap; where the gap is not
    /// quadratic — a wide region across the tread and the flange root, peaked or flat-bottomed —
    /// it keeps the interpenetrated volume per unit length, which for a patch long across the
    /// rail is what carries the load, unlike the width w, which gave B = δ / (w/2)² and up to
    /// 1.6 × the BEM's force there), the longitudinal curvature A from central differences of the exact
    /// normal gap over the ellipse's own half length (refitted [`ELLIPSE_ITERATIONS`] times);
    /// F ∝ δ^{3/2}; FASTSIM on that ellipse.
    ///
    /// Two regions i, j with the ridge r (the highest vertical gap between them) below
    /// r0 = [`MERGE_RIDGE`] · max(depth_i, depth_j) (vertical depths) count as
    /// w (P_i, P_j) + (1 − w) (s_i M, s_j M), w = smoothstep(r / r0): P the regions' own
    /// patches, M the patch of their union ([`crate::regions::Regions::merged`]), shared by
    /// s_i = W_i / (W_i + W_j) of the regions' integrated interpenetrations. At r = 0 that is
    /// exactly the single region the two become when the ridge goes below zero, so the force
    /// and moment are continuous in the pose through every birth, merge and split of a patch.
    /// More than [`MAX_PATCHES`] regions: the ones with the largest integrated interpenetration.
    fn solve_regions(&mut self, ctx: &Kin, found: &Regions) -> Result<Vec<PatchOut>, PatchError> {
        let mut idx: Vec<usize> = (0..found.regions.len()).collect();
        if idx.len() > MAX_PATCHES {
            idx.sort_by(|&a, &b| found.regions[b].weight.total_cmp(&found.regions[a].weight));
            idx.truncate(MAX_PATCHES);
            idx.sort_unstable();
        }
        let mut outs = Vec::new();
        match idx[..] {
            [i] => {
                if let Some((out, solved)) = self.patch_of(ctx, &found.regions[i], 0, None)? {
                    outs.push(out);
                    self.last.push(solved);
                }
            }
            [i, j] => {
                let (ri, rj) = (&found.regions[i], &found.regions[j]);
                let (ridge, at) = (i..j)
                    .map(|k| (found.ridges[k], found.ridge_points[k]))
                    .fold((f64::NEG_INFINITY, ri.point), |m, r| if r.0 > m.0 { r } else { m });
                let r0 = MERGE_RIDGE * ri.vertical_depth.max(rj.vertical_depth);
                let t = if r0 > 0.0 { (ridge / r0).clamp(0.0, 1.0) } else { 1.0 };
                let w = t * t * (3.0 - 2.0 * t);
                // Each region's own patch stops at the ridge to the other.
                let toward = (rj.point - ri.point).try_normalize(1e-12).unwrap_or(Vector3::zeros());
                let pi = self.patch_of(ctx, ri, 0, Some((at, toward)))?;
                let pj = self.patch_of(ctx, rj, 1, Some((at, -toward)))?;
                let merged = match (w < 1.0).then(|| found.merged(i, j)).flatten() {
                    Some(m) => self.patch_of(ctx, &m, MERGED_SLOT, None)?,
                    None => None,
                };
                let share = ri.weight / (ri.weight + rj.weight);
                for (own, s) in [(pi, share), (pj, 1.0 - share)] {
                    let slot = match (own, &merged) {
                        (Some(o), Some(m)) => Some(blend(o, w, m.clone(), (1.0 - w) * s)),
                        (Some(o), None) => Some((scale(o.0, w), o.1)),
                        (None, Some(m)) => Some((scale(m.0.clone(), (1.0 - w) * s), m.1.clone())),
                        (None, None) => None,
                    };
                    if let Some((out, solved)) = slot.filter(|(o, _)| o.patch.normal_force > 0.0) {
                        outs.push(out);
                        self.last.push(solved);
                    }
                }
            }
            _ => {}
        }
        // The patch with the largest normal force first (the result's reference point).
        if outs.len() == 2 && outs[1].patch.normal_force > outs[0].patch.normal_force {
            outs.swap(0, 1);
            let n = self.last.len();
            self.last.swap(n - 2, n - 1);
        }
        Ok(outs)
    }

    /// The contact frame at a point with a normal: x the wheel's rolling direction projected
    /// on the plane.
    fn frame_at(ctx: &Kin, origin: Vector3<f64>, n: Vector3<f64>) -> Option<ContactFrame> {
        let ax: Vector3<f64> = ctx.wp.rot.column(0).into();
        let x = (ax - n * ax.dot(&n)).try_normalize(1e-12)?;
        Some(ContactFrame {
            origin,
            x,
            y: n.cross(&x),
            n,
        })
    }

    /// The first reference frame of a region: `weighted` and `pressure-centre` (its starting
    /// point) at the depth-weighted centroid with the mean normal, `contact-point` at the
    /// deepest slice with its rail normal.
    fn reference_frame(&self, ctx: &Kin, region: &Region) -> Option<ContactFrame> {
        match self.settings.reference {
            Reference::Weighted | Reference::PressureCentre => Self::frame_at(ctx, region.point, region.normal),
            Reference::ContactPoint => Self::frame_at(ctx, region.deepest_point, region.deepest_normal),
        }
    }

    /// The contact angle of a plane normal and the rolling radius of a region.
    fn region_angles(&self, ctx: &Kin, normal: &Vector3<f64>, region: &Region) -> (f64, f64) {
        let sg = ctx.wp.side.sign();
        let contact_angle = (-sg * normal.y).atan2(normal.z);
        let rolling_radius = ctx.wp.nominal_radius + self.geometry.wheel.value(region.s).unwrap_or(0.0);
        (contact_angle, rolling_radius)
    }

    /// The BEM gap field of a region in a frame (covering the region, stopped at `walls`),
    /// with the surface rigid slip offsets where `rigid_slip = "surface"`.
    fn region_field(
        &self,
        ctx: &Kin,
        region: &Region,
        frame: &ContactFrame,
        walls: &[(Vector3<f64>, Vector3<f64>)],
        starts: Option<&FieldStarts>,
    ) -> (GapField, FieldStarts) {
        let geo = &self.geometry;
        let (mut field, found) = field_around_from(
            &geo.wheel,
            &ctx.wp,
            &geo.rail,
            &ctx.rp,
            frame,
            &self.settings.patch,
            &[region.ends.0, region.ends.1],
            walls,
            starts,
        );
        if self.settings.rigid_slip == RigidSlip::Surface {
            // The mid-surface heights from the field's own intersections.
            let heights = found.mid_heights();
            field.slip_offset =
                slip_offsets_from_heights(&field, &heights, self.settings.patch.max_gap, ctx.speed, |p| {
                    ctx.relative_velocity(p)
                });
        }
        (field, found)
    }

    /// The plane of the rail surface under the point q of a frame's plane: the rail point
    /// along n and the rail normal there (central differences of the rail's height over the
    /// plane, ±0.25 mm), for the `pressure-centre` reference.
    fn rail_plane_under(&self, ctx: &Kin, f: &ContactFrame, q: Vector3<f64>) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let geo = &self.geometry;
        let t = |p: Vector3<f64>| crate::interpenetration::rail_intersection(&geo.rail, &ctx.rp, &p, &f.n);
        let e = 0.25e-3;
        let t0 = t(q)?;
        let ty = (t(q + f.y * e)? - t(q - f.y * e)?) / (2.0 * e);
        let tx = (t(q + f.x * e)? - t(q - f.x * e)?) / (2.0 * e);
        let n = (f.n - f.x * tx - f.y * ty).try_normalize(1e-12)?;
        Some((q + f.n * t0, n))
    }

    /// The patch of one region by the model in use (BEM: its gap field in the region's frame,
    /// covering the region and stopped at `wall`, a ridge point and the direction past it).
    fn patch_of(
        &mut self,
        ctx: &Kin,
        region: &Region,
        slot: usize,
        wall: Option<(Vector3<f64>, Vector3<f64>)>,
    ) -> Result<Option<(PatchOut, Solved)>, PatchError> {
        match self.settings.model {
            PatchModel::Fastsim => Ok(self.region_patch(ctx, region)?),
            PatchModel::Bem => {
                let Some(mut frame) = self.reference_frame(ctx, region) else {
                    return Ok(None);
                };
                let walls: Vec<_> = wall.into_iter().collect();
                let mut solves = 0;
                loop {
                    let (field, found) = self.region_field(ctx, region, &frame, &walls, self.starts[slot].as_ref());
                    self.starts[slot] = Some(found);
                    let (angle, radius) = self.region_angles(ctx, &frame.n, region);
                    solves += 1;
                    let Some((mut out, solved)) = self.solve_bem_patch(slot, field, ctx, angle, radius)? else {
                        return Ok(None);
                    };
                    out.reference.2 = solves;
                    if self.settings.reference != Reference::PressureCentre || solves > PRESSURE_CENTRE_ITERATIONS {
                        return Ok(Some((out, solved)));
                    }
                    // Move the reference to the rail surface under the pressure centre, its
                    // plane to the rail's tangent plane there, and solve again.
                    let Solved::Bem { sol, .. } = &solved else {
                        return Ok(Some((out, solved)));
                    };
                    let q = frame.origin + frame.x * sol.centre.0 + frame.y * sol.centre.1;
                    let next = self
                        .rail_plane_under(ctx, &frame, q)
                        .and_then(|(p, n)| Self::frame_at(ctx, p, n));
                    match next {
                        Some(f) if (f.origin - frame.origin).norm() > PRESSURE_CENTRE_TOLERANCE => frame = f,
                        _ => return Ok(Some((out, solved))),
                    }
                }
            }
        }
    }

    /// The Hertz + FASTSIM patch of one interpenetration region (None where it has no ellipse).
    fn region_patch(&self, ctx: &Kin, region: &Region) -> Result<Option<(PatchOut, Solved)>, GeometryError> {
        let (g, nu, mu) = (self.settings.shear_modulus, self.settings.poisson, self.settings.mu);
        let Some(frame) = self.reference_frame(ctx, region) else {
            return Ok(None);
        };
        let delta = region.depth;
        if !(delta > 0.0 && region.width > 0.0 && region.weight > 0.0) {
            return Ok(None);
        }
        // The parabola δ − B y² with the region's integrated interpenetration W = ∫ e ds:
        // W = (4/3) δ^{3/2} / √B, so B = 16 δ³ / (9 W²).
        let b_curv = 16.0 * delta.powi(3) / (9.0 * region.weight * region.weight);
        let h0 = self.gap_along(&frame, ctx, 0.0);
        let hertz_for = |sx: f64| -> Option<Hertz> {
            let a_curv = self.longitudinal_curvature(&frame, ctx, sx, h0?)?;
            let floor = (a_curv.abs() + b_curv) / MAX_CURVATURE_RATIO;
            Hertz::from_approach(a_curv.max(floor), b_curv.max(floor), delta, g, nu).ok()
        };
        let Some(mut h) = hertz_for(CURVATURE_STENCIL) else {
            return Ok(None);
        };
        for _ in 0..ELLIPSE_ITERATIONS {
            let stencil = h.a.clamp(CURVATURE_STENCIL, 0.02);
            match hertz_for(stencil) {
                Some(next) => {
                    let moved = (next.a.clamp(CURVATURE_STENCIL, 0.02) - stencil).abs();
                    h = next;
                    if moved <= ELLIPSE_TOLERANCE * stencil {
                        break;
                    }
                }
                None => break,
            }
        }
        let creep = self.settings.creep_override.apply(ctx.creepage(&frame, frame.origin));
        let (nx, ny) = self.settings.fastsim_cells;
        let sol = fastsim_totals(&h, g, nu, creep, ctx.speed, mu, nx, ny)
            .map_err(|e| GeometryError::Layout(e.to_string()))?;
        let max_power = sol.max_power_density;
        let scalars = Scalars {
            fn_: h.force,
            fx: sol.fx,
            fy: sol.fy,
            mz: sol.mz,
            delta,
            creep,
            area: std::f64::consts::PI * h.a * h.b,
            pmax: h.p0,
            half: (h.a, h.b),
            power: sol.power,
            max_power,
            n_contact: sol.n_contact as u32,
            n_slip: sol.n_slip as u32,
            speed: ctx.speed,
        };
        let (contact_angle, rolling_radius) = self.region_angles(ctx, &frame.n, region);
        let out = self.patch_out(&frame, frame.origin, scalars, contact_angle, rolling_radius);
        let solved = Solved::Fastsim {
            frame,
            hertz: h,
            creep,
            speed: ctx.speed,
        };
        Ok(Some((out, solved)))
    }

    /// The undeformed normal gap at x along the frame's x axis from its origin, m.
    fn gap_along(&self, f: &ContactFrame, ctx: &Kin, x: f64) -> Option<f64> {
        let (wheel, rail) = self.ellipse_profiles();
        let q = f.origin + f.x * x;
        crate::interpenetration::gap_at(wheel, &ctx.wp, rail, &ctx.rp, &q, &f.n)
    }

    /// Curvature A (1/m) of the undeformed normal gap along the frame's x about its origin, from
    /// central differences ±sx of the exact surfaces (`h0` the gap at the origin, the same for
    /// every stencil).
    fn longitudinal_curvature(&self, f: &ContactFrame, ctx: &Kin, sx: f64, h0: f64) -> Option<f64> {
        let h = |x: f64| self.gap_along(f, ctx, x);
        let a = (h(sx)? + h(-sx)? - 2.0 * h0) / (2.0 * sx * sx);
        a.is_finite().then_some(a)
    }

    /// Inertial force, moment and linearisation of one solved patch.
    fn patch_out(
        &self,
        f: &ContactFrame,
        c: Vector3<f64>,
        s: Scalars,
        contact_angle: f64,
        rolling_radius: f64,
    ) -> PatchOut {
        let (g, nu) = (self.settings.shear_modulus, self.settings.poisson);
        let force = f.n * s.fn_ + f.x * s.fx + f.y * s.fy;
        let moment = f.n * s.mz;
        // Hertzian normal stiffness and saturated linear creep damping.
        let kn = 1.5 * s.fn_ / s.delta;
        let k = -kn * f.n * f.n.transpose();
        let (a, b) = (s.half.0.max(1e-5), s.half.1.max(1e-5));
        let kc = KalkerCoefficients::new(a, b, nu);
        // The secant factor compares the actual force with Kalker's linear theory at the same
        // creepages, spin included (Fy = −G a b (C22 η + sqrt(a b) C23 φ)): a spin-loaded patch
        // is partly saturated even at η = 0.
        let (lx, ly) = (
            g * a * b * kc.c11 * s.creep.xi,
            g * a * b * (kc.c22 * s.creep.eta + (a * b).sqrt() * kc.c23 * s.creep.phi),
        );
        let linear = lx.hypot(ly);
        let actual = s.fx.hypot(s.fy);
        let sat = if linear > 1e-9 { (actual / linear).min(1.0) } else { 1.0 };
        let damping = -(sat * g * a * b / s.speed) * (kc.c11 * f.x * f.x.transpose() + kc.c22 * f.y * f.y.transpose());
        let patch = Patch {
            point: arr(&c),
            normal: arr(&f.n),
            normal_force: s.fn_,
            fx: s.fx,
            fy: s.fy,
            mz: s.mz,
            creepage: [s.creep.xi, s.creep.eta, s.creep.phi],
            contact_angle,
            rolling_radius,
            area_m2: s.area,
            pmax_pa: s.pmax,
            half_length_m: s.half.0,
            half_width_m: s.half.1,
            max_power_density_w_m2: s.max_power,
            total_power_w: s.power,
            n_contact: s.n_contact,
            n_slip: s.n_slip,
        };
        PatchOut {
            patch,
            force,
            moment,
            k,
            c: damping,
            reference: (*f, contact_angle, 1),
        }
    }
}

/// The patch out · w (force, moment, linearisation and the force-like scalars).
fn scale(mut o: PatchOut, w: f64) -> PatchOut {
    o.force *= w;
    o.moment *= w;
    o.k *= w;
    o.c *= w;
    let p = &mut o.patch;
    p.normal_force *= w;
    p.fx *= w;
    p.fy *= w;
    p.mz *= w;
    p.total_power_w *= w;
    o
}

/// wa · a + wb · b as one patch: force, moment about its point, linearisation and forces add;
/// the point is the normal-force-weighted mean (the moment carries the levers to it exactly);
/// the other scalars are normal-force-weighted means; the recorded solution is the larger one's.
fn blend(a: (PatchOut, Solved), wa: f64, b: (PatchOut, Solved), wb: f64) -> (PatchOut, Solved) {
    let (pa, pb) = (&a.0.patch, &b.0.patch);
    let (fa, fb) = (wa * pa.normal_force, wb * pb.normal_force);
    let total = fa + fb;
    if !(total > 0.0) {
        return (scale(a.0, wa), a.1);
    }
    let (qa, qb) = (fa / total, fb / total);
    let mix = |x: f64, y: f64| qa * x + qb * y;
    let mix3 = |x: [f64; 3], y: [f64; 3]| [mix(x[0], y[0]), mix(x[1], y[1]), mix(x[2], y[2])];
    let point = v3(mix3(pa.point, pb.point));
    let force_a = a.0.force * wa;
    let force_b = b.0.force * wb;
    let moment = a.0.moment * wa
        + b.0.moment * wb
        + (v3(pa.point) - point).cross(&force_a)
        + (v3(pb.point) - point).cross(&force_b);
    let normal = v3(mix3(pa.normal, pb.normal))
        .try_normalize(1e-12)
        .unwrap_or(v3(pa.normal));
    let patch = Patch {
        point: arr(&point),
        normal: arr(&normal),
        normal_force: total,
        fx: wa * pa.fx + wb * pb.fx,
        fy: wa * pa.fy + wb * pb.fy,
        mz: wa * pa.mz + wb * pb.mz,
        creepage: mix3(pa.creepage, pb.creepage),
        contact_angle: mix(pa.contact_angle, pb.contact_angle),
        rolling_radius: mix(pa.rolling_radius, pb.rolling_radius),
        area_m2: mix(pa.area_m2, pb.area_m2),
        pmax_pa: mix(pa.pmax_pa, pb.pmax_pa),
        half_length_m: mix(pa.half_length_m, pb.half_length_m),
        half_width_m: mix(pa.half_width_m, pb.half_width_m),
        max_power_density_w_m2: mix(pa.max_power_density_w_m2, pb.max_power_density_w_m2),
        total_power_w: wa * pa.total_power_w + wb * pb.total_power_w,
        n_contact: if qa >= qb { pa.n_contact } else { pb.n_contact },
        n_slip: if qa >= qb { pa.n_slip } else { pb.n_slip },
    };
    let out = PatchOut {
        patch,
        force: force_a + force_b,
        moment,
        k: a.0.k * wa + b.0.k * wb,
        c: a.0.c * wa + b.0.c * wb,
        reference: if qa >= qb { a.0.reference } else { b.0.reference },
    };
    (out, if qa >= qb { a.1 } else { b.1 })
}

/// Scalar results of one patch in its contact frame.
struct Scalars {
    fn_: f64,
    fx: f64,
    fy: f64,
    mz: f64,
    delta: f64,
    creep: Creepage,
    area: f64,
    pmax: f64,
    half: (f64, f64),
    power: f64,
    max_power: f64,
    n_contact: u32,
    n_slip: u32,
    /// Rolling speed, m/s.
    speed: f64,
}

/// The deformation of a wheel's rim section (frame A): translation u and rotation R_θ, None
/// for a rigid wheel (no deformation and no deformation rate, or no `nominal_contact` to
/// measure it from).
fn section_deformation(wheel: &WheelState) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    if wheel.nominal_contact == [0.0; 3] {
        return None;
    }
    let u = v3(wheel.section_origin) - v3(wheel.nominal_contact);
    let theta = v3(wheel.section_rotation);
    let still = wheel.section_velocity == [0.0; 3] && wheel.section_angular_velocity == [0.0; 3];
    if u == Vector3::zeros() && theta == Vector3::zeros() && still {
        return None;
    }
    Some((u, Rotation3::from_scaled_axis(theta).into_inner()))
}

/// Kinematic context of one wheel and its rail.
struct Kin {
    o: Vector3<f64>,
    v_o: Vector3<f64>,
    omega_w: Vector3<f64>,
    r: Vector3<f64>,
    v_r: Vector3<f64>,
    omega_r: Vector3<f64>,
    speed: f64,
    wp: WheelPlacement,
    rp: RailPlacement,
}

impl Kin {
    /// Rigid velocity of the wheel minus that of the rail at a point p, m/s.
    fn relative_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let v_w = self.v_o + self.omega_w.cross(&(p - self.o));
        let v_r = self.v_r + self.omega_r.cross(&(p - self.r));
        v_w - v_r
    }

    /// Creepages at a point q of the contact plane of frame f.
    fn creepage(&self, f: &ContactFrame, q: Vector3<f64>) -> Creepage {
        let slip = self.relative_velocity(&q);
        Creepage {
            xi: slip.dot(&f.x) / self.speed,
            eta: slip.dot(&f.y) / self.speed,
            phi: (self.omega_w - self.omega_r).dot(&f.n) / self.speed,
        }
    }
}

impl ContactModel for WheelRailContact {
    fn solve(
        &mut self,
        _n: u64,
        contact: u8,
        wheel: &WheelState,
        rail: &RailState,
        speed: f64,
    ) -> Result<ContactResult, ModelError> {
        crate::error::check_speed("wheel–rail", speed)?;
        let side = if contact.is_multiple_of(2) {
            Side::Left
        } else {
            Side::Right
        };
        // The contact is solved with the wheel centre at x = 0 (the rail is extruded along x,
        // so only relative positions matter) and shifted back to the wheel's x at the end.
        let x_w = wheel.origin[0];
        let mut wp = self.wheel_placement(side, wheel);
        wp.centre.x -= x_w;
        let mut o = v3(wheel.origin);
        o.x = 0.0;
        let rp = self.rail_placement(side, rail, 0.0);
        self.last.clear();
        self.refs.clear();
        let mut result = ContactResult {
            contact: contact as u32,
            ..Default::default()
        };
        let r_a = axle_rotation(wheel.angles[0], wheel.angles[1]);
        let mut v_o = v3(wheel.velocity);
        let mut omega_w = v3(wheel.angular_velocity) + r_a * Vector3::new(0.0, wheel.spin_rate, 0.0);
        if section_deformation(wheel).is_some() {
            // The section's deformation rates as a rigid motion about o (module docs).
            let w_s = r_a * v3(wheel.section_angular_velocity);
            v_o += r_a * v3(wheel.section_velocity) - w_s.cross(&(r_a * v3(wheel.section_origin)));
            omega_w += w_s;
        }
        let kin = Kin {
            o,
            v_o,
            omega_w,
            r: rp.origin,
            v_r: v3(rail.velocity),
            omega_r: v3(rail.angular_velocity),
            speed,
            wp,
            rp,
        };
        let found = {
            let geo = &self.geometry;
            let scanned = match &self.table {
                Some(t) => {
                    let (found, windowed) = t.regions(&kin.wp, &kin.rp);
                    if windowed {
                        self.table_served.0 += 1;
                    } else {
                        self.table_served.1 += 1;
                    }
                    found
                }
                None => regions(&geo.wheel, &kin.wp, &geo.rail, &kin.rp),
            };
            match scanned {
                Ok(found) => found,
                Err(GeometryError::Lifted { .. }) => return Ok(result),
                Err(e) => return Err(Box::new(e)),
            }
        };
        let mut outs = self
            .solve_regions(&kin, &found)
            .map_err(|source| PatchError::AtContact {
                contact,
                source: Box::new(source),
            })?;
        for out in &mut outs {
            out.patch.point[0] += x_w;
        }
        for solved in &mut self.last {
            match solved {
                Solved::Bem { field, .. } => field.frame.origin.x += x_w,
                Solved::Fastsim { frame, .. } => frame.origin.x += x_w,
            }
        }
        self.refs = outs
            .iter()
            .map(|o| {
                let mut r = o.reference;
                r.0.origin.x += x_w;
                r
            })
            .collect();
        let Some(first) = outs.first() else { return Ok(result) };
        let reference = v3(first.patch.point);
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        let mut k6 = [[0.0; 6]; 6];
        let mut c6 = [[0.0; 6]; 6];
        outs.truncate(MAX_PATCHES);
        for (i, out) in outs.iter().enumerate() {
            let lever = v3(out.patch.point) - reference;
            force += out.force;
            moment += out.moment + lever.cross(&out.force);
            let skew = lever.cross_matrix();
            let (km, cm) = (skew * out.k, skew * out.c);
            for row in 0..3 {
                for col in 0..3 {
                    k6[row][col] += out.k[(row, col)];
                    c6[row][col] += out.c[(row, col)];
                    k6[row + 3][col] += km[(row, col)];
                    c6[row + 3][col] += cm[(row, col)];
                }
            }
            result.patches[i] = out.patch;
        }
        result.n_patches = outs.len() as u32;
        result.force = arr(&force);
        result.moment = arr(&moment);
        result.reference_point = arr(&reference);
        result.stiffness = k6;
        result.damping = c6;
        result.has_linearisation = 1;
        Ok(result)
    }

    fn wants_distributions(&self, n: u64, steps: u64) -> bool {
        n + 1 == steps || (self.settings.record_every > 0 && n.is_multiple_of(self.settings.record_every))
    }

    fn patch_count(&self) -> usize {
        self.last.len()
    }

    fn fill_distribution(&self, patch: usize, out: &mut Distribution) -> bool {
        let Some(solved) = self.last.get(patch) else {
            return false;
        };
        if let Some((frame, angle, solves)) = self.refs.get(patch) {
            out.reference = self.settings.reference.code();
            out.reference_iterations = *solves as u32;
            out.reference_point = arr(&frame.origin);
            out.contact_angle_rad = *angle;
        }
        match solved {
            Solved::Bem { field, sol } => {
                let g = &field.grid;
                if g.len() > MAX_CELLS {
                    return false;
                }
                fill_frame(out, &field.frame, g);
                out.pressure_model = railcosim_shared::PRESSURE_SOLVED;
                for k in 0..g.len() {
                    out.pressure_pa[k] = sol.pressure[k] as f32;
                    out.traction_x_pa[k] = sol.tx[k] as f32;
                    out.traction_y_pa[k] = sol.ty[k] as f32;
                    out.slip_m_s[k] = (sol.sx[k].hypot(sol.sy[k])) as f32;
                    out.power_w_m2[k] = sol.power_density[k] as f32;
                    out.state[k] = sol.state[k].code();
                }
                true
            }
            Solved::Fastsim {
                frame,
                hertz,
                creep,
                speed,
            } => {
                let (g, nu, mu) = (self.settings.shear_modulus, self.settings.poisson, self.settings.mu);
                let (nx, ny) = self.settings.fastsim_cells;
                let Ok(sol) = fastsim(hertz, g, nu, *creep, *speed, mu, nx, ny) else {
                    return false;
                };
                let sol = &sol;
                out.pressure_model = railcosim_shared::PRESSURE_PARABOLIC;
                // FASTSIM cells lie on strips of varying length: sample them on a uniform grid
                // over the ellipse's bounding box (nearest cell of the strip).
                let (nx, ny) = (sol.nx, sol.ny);
                if nx * ny > MAX_CELLS {
                    return false;
                }
                let ymin = sol.y.iter().cloned().fold(f64::INFINITY, f64::min);
                let ymax = sol.y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let xmax = sol.x.iter().cloned().fold(0.0f64, |m, v| m.max(v.abs()));
                let dy = if ny > 1 { (ymax - ymin) / (ny - 1) as f64 } else { 1e-3 };
                let dx = if nx > 1 { 2.0 * xmax / (nx - 1) as f64 } else { 1e-3 };
                fill_frame(
                    out,
                    frame,
                    &Grid {
                        nx,
                        ny,
                        dx,
                        dy,
                        x0: -xmax,
                        y0: ymin,
                    },
                );
                for iy in 0..ny {
                    for ix in 0..nx {
                        let x = -xmax + ix as f64 * dx;
                        let strip = iy * nx..(iy + 1) * nx;
                        let nearest = strip
                            .clone()
                            .min_by(|&a, &b| (sol.x[a] - x).abs().total_cmp(&(sol.x[b] - x).abs()));
                        let k = iy * nx + ix;
                        match nearest {
                            Some(j)
                                if sol.state[j] != ElementState::Exterior
                                    && x.abs()
                                        <= sol.x[strip.clone()].iter().fold(0.0f64, |m, v| m.max(v.abs()))
                                            + 0.5 * dx =>
                            {
                                out.pressure_pa[k] = sol.pressure[j] as f32;
                                out.traction_x_pa[k] = sol.tx[j] as f32;
                                out.traction_y_pa[k] = sol.ty[j] as f32;
                                out.power_w_m2[k] = sol.power_density[j] as f32;
                                let tau = sol.tx[j].hypot(sol.ty[j]);
                                out.slip_m_s[k] = if tau > 0.0 {
                                    (sol.power_density[j] / tau) as f32
                                } else {
                                    0.0
                                };
                                out.state[k] = sol.state[j].code();
                            }
                            _ => {}
                        }
                    }
                }
                true
            }
        }
    }
}

fn fill_frame(out: &mut Distribution, frame: &ContactFrame, grid: &Grid) {
    let (nx, ny) = (grid.nx, grid.ny);
    out.nx = nx as u32;
    out.ny = ny as u32;
    out.dx = grid.dx;
    out.dy = grid.dy;
    out.x0 = grid.x0;
    out.y0 = grid.y0;
    out.origin = arr(&frame.origin);
    out.ex = arr(&frame.x);
    out.ey = arr(&frame.y);
    out.en = arr(&frame.n);
    let n = (nx * ny).min(MAX_CELLS);
    out.pressure_pa[..n].fill(0.0);
    out.traction_x_pa[..n].fill(0.0);
    out.traction_y_pa[..n].fill(0.0);
    out.slip_m_s[..n].fill(0.0);
    out.power_w_m2[..n].fill(0.0);
    out.state[..n].fill(0);
}
