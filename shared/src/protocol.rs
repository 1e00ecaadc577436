//! Message types exchanged every macro step (docs/architecture.md, "The step and the protocol").
//!
//! All payloads are `#[repr(C)]`, fixed size and [`ZeroCopySend`], so they live in iceoryx2
//! shared memory without serialisation and can be mirrored field by field in other languages
//! (`examples/python/railcosim_protocol.py` mirrors them with `ctypes`).
//!
//! Frames and units: SI throughout. Positions and velocities are in the inertial frame
//! (x along the track in the direction of travel, y to the left, z up) unless a field says
//! "in frame A", the axle-fixed frame of a wheelset (yaw psi, then roll phi; the spin angle is
//! not part of A). Angles are in rad.
//!
//! Two message types never change layout, so that participants of different protocol versions
//! can still talk long enough to refuse each other politely: [`Status`] and [`Control`].
//! Every other message starts with a [`Header`] carrying the version and the layout hash.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::Mismatch;

/// Version of the step-message layouts and of their meaning. Bump it on any change of
/// [`WheelStates`], [`RailStates`], [`ContactResult`] or of the step loop's rules.
pub const PROTOCOL_VERSION: u32 = 2;

/// Step numbers of the settle phase: exchange k before Start carries step
/// `SETTLE_STEP_BASE + k`, so that a message left over from the settle phase can never be taken
/// for a step of the run (the run's steps count from 0; see [`is_settle_step`]).
pub const SETTLE_STEP_BASE: u64 = 1 << 63;

/// Whether a step number belongs to the settle phase.
pub const fn is_settle_step(step: u64) -> bool {
    step >= SETTLE_STEP_BASE
}

/// Most wheels (contacts) of one run: four wheelsets, two wheels each.
pub const MAX_WHEELS: usize = 8;

/// Most contact patches reported per wheel (tread and flange at once).
pub const MAX_PATCHES: usize = 2;

/// Reserved slots for deformation fields of flexible bodies (modal data evaluated at the
/// contact). Zero for rigid bodies.
pub const FLEX_SLOTS: usize = 12;

/// Magic number at the start of [`Status`] and [`Control`] ("RCOSIM\0\1").
pub const MAGIC: u64 = 0x5243_4f53_494d_0001;

/// Header of every step message.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("railcosim::Header")]
pub struct Header {
    pub protocol_version: u32,
    /// Role code of the sender, see [`crate::Role::code`].
    pub sender: u32,
    pub layout_hash: u64,
    pub run_id: u64,
    /// Macro step index n; the message describes the state at t_n = n h.
    pub step: u64,
    /// CLOCK_MONOTONIC time at which the message was published, ns.
    pub send_time_ns: u64,
}

/// Kinematics of one wheel at step n.
///
/// For a rigid wheelset the rim cross-section moves with frame A; for a flexible wheelset the
/// `section_*` fields add the elastic deformation of the rim cross-section at the nominal
/// contact location. All `section_*` fields are in frame A (which follows the rigid motion but
/// not the spin); the deformation is `section_origin` − `nominal_contact` and the small
/// rotation `section_rotation` about the nominal origin, so a contact model places the wheel
/// profile's surface of revolution at o + R_A (s0 + u − R_θ s0) with axes R_A R_θ
/// (s0 = `nominal_contact`, u the deformation). A state whose `nominal_contact` is all zero,
/// or whose section equals it without rotation or rates, is a rigid wheel.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("railcosim::WheelState")]
pub struct WheelState {
    /// Origin of frame A (wheelset centre), inertial, m.
    pub origin: [f64; 3],
    /// Orientation of frame A: [yaw psi, roll phi, 0] rad (rotation yaw about z, then roll
    /// about the yawed x axis).
    pub angles: [f64; 3],
    /// Velocity of the origin of A, inertial, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity of frame A, inertial, rad/s (excludes the spin).
    pub angular_velocity: [f64; 3],
    /// Spin angle chi about the axle (A's y axis), rad.
    pub spin_angle: f64,
    /// Spin rate d(chi)/dt, rad/s; positive when rolling forward (+x).
    pub spin_rate: f64,
    /// Origin of the wheel's profile coordinates (the tape circle point at radius r0 below
    /// the axle, at the wheel's lateral position), in frame A, m, including deformation.
    pub section_origin: [f64; 3],
    /// Small rotations of the rim cross-section about A's axes due to deformation, rad.
    pub section_rotation: [f64; 3],
    /// Deformation velocity of the rim cross-section origin, in frame A, m/s: the material
    /// rate of the particle passing through the contact (for a spinning wheelset it includes
    /// its motion through the axle-frame deformation pattern), added to the rigid velocity.
    pub section_velocity: [f64; 3],
    /// Deformation angular velocity of the rim cross-section, in frame A, rad/s (material
    /// rate, as `section_velocity`), added to the wheel's angular velocity.
    pub section_angular_velocity: [f64; 3],
    /// Nominal contact position, in frame A, m (where deformation was evaluated).
    pub nominal_contact: [f64; 3],
    /// Nominal rolling radius r0 of this wheel, m.
    pub nominal_radius: f64,
    /// Reserved for modal deformation data of flexible wheelsets (unused: the coach's flexible
    /// wheelsets publish their deformation in the `section_*` fields).
    pub flex: [f64; FLEX_SLOTS],
}

impl WheelState {
    /// A wheel of a rigid wheelset rolling forward at `speed` (m/s) on its nominal radius
    /// `nominal_radius` (m) without creep: frame A at `origin` with `angles`, moving along +x,
    /// spin rate speed / r0, no deformation.
    pub fn rolling(origin: [f64; 3], angles: [f64; 3], speed: f64, nominal_radius: f64) -> Self {
        WheelState {
            origin,
            angles,
            velocity: [speed, 0.0, 0.0],
            spin_rate: speed / nominal_radius,
            nominal_radius,
            ..Default::default()
        }
    }
}

/// All wheels' kinematics at step n, published by the vehicle.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("railcosim::WheelStates")]
pub struct WheelStates {
    pub header: Header,
    /// Number of valid entries of `wheels` (2 or 8).
    pub count: u32,
    pub _pad: u32,
    /// Forward speed v0 of the vehicle, m/s.
    pub speed: f64,
    pub wheels: [WheelState; MAX_WHEELS],
}

/// Kinematics of the rail head cross-section under one wheel at step n, relative to its
/// nominal position.
///
/// The nominal position of each rail (gauge, rail inclination, profile) is contact geometry
/// and belongs to the contact model; the track reports how the section under the wheel has
/// moved from there. The rail profile frame of a section is e_x along the track, e_u toward
/// the field side (+y for the left rail, −y for the right), e_v up, inclined toward the track
/// centre by the cant; a displaced section is that frame translated by `displacement` and
/// turned by the small rotation vector `rotation`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("railcosim::RailState")]
pub struct RailState {
    /// Displacement of the section's profile origin from its nominal position, inertial, m.
    pub displacement: [f64; 3],
    /// Small rotation of the section from its nominal orientation, about the inertial
    /// x (roll), y and z axes, rad.
    pub rotation: [f64; 3],
    /// Material velocity of the section's profile origin, inertial, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity of the section, inertial, rad/s.
    pub angular_velocity: [f64; 3],
    /// Longitudinal position of the section along the track, m: the wheel's nominal place, not
    /// wrapped (a ring track evaluates it modulo its length; its longitudinal motion is in
    /// `displacement`).
    pub track_x: f64,
    /// Nominal rail inclination toward the track centre as a slope (1/40 = 0.025).
    pub cant: f64,
    /// Reserved for modal deformation data of flexible rails.
    pub flex: [f64; FLEX_SLOTS],
}

impl RailState {
    /// A rail section at rest in its nominal place, inclined toward the track centre by `cant`
    /// (a slope, 1/40 = 0.025).
    pub fn at_rest(cant: f64) -> Self {
        RailState {
            cant,
            ..Default::default()
        }
    }
}

/// All rail sections' kinematics at step n, published by the track.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("railcosim::RailStates")]
pub struct RailStates {
    pub header: Header,
    pub count: u32,
    pub _pad: u32,
    pub rails: [RailState; MAX_WHEELS],
}

/// One contact patch of a wheel.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("railcosim::Patch")]
pub struct Patch {
    /// Contact reference point, inertial, m.
    pub point: [f64; 3],
    /// Unit normal of the contact plane pointing into the wheel, inertial.
    pub normal: [f64; 3],
    /// Normal force, N (>= 0).
    pub normal_force: f64,
    /// Tangential forces in the contact plane (longitudinal, lateral), N, and spin moment, N m.
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    /// Creepages: longitudinal xi, lateral eta (-), spin phi (1/m).
    pub creepage: [f64; 3],
    /// Contact angle of the patch relative to the track plane, rad.
    pub contact_angle: f64,
    /// Rolling radius at the patch, m.
    pub rolling_radius: f64,
    pub area_m2: f64,
    pub pmax_pa: f64,
    /// Half extents of the patch along rolling and lateral direction, m.
    pub half_length_m: f64,
    pub half_width_m: f64,
    /// Frictional power density max, W/m², and total frictional power, W.
    pub max_power_density_w_m2: f64,
    pub total_power_w: f64,
    pub n_contact: u32,
    pub n_slip: u32,
}

/// Result of one contact process at step n.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("railcosim::ContactResult")]
pub struct ContactResult {
    pub header: Header,
    /// Contact id 0..7 = 2 (ws - 1) + side, L = 0, R = 1.
    pub contact: u32,
    pub n_patches: u32,
    /// Resultant force on the wheel, inertial, N. The rail gets the opposite.
    pub force: [f64; 3],
    /// Resultant moment on the wheel about `reference_point`, inertial, N m.
    pub moment: [f64; 3],
    /// Point about which `moment` is given, inertial, m.
    pub reference_point: [f64; 3],
    pub patches: [Patch; MAX_PATCHES],
    /// Solver effort and accuracy of this step.
    pub iterations: u32,
    /// 1 when `stiffness` and `damping` are valid.
    pub has_linearisation: u32,
    pub residual: f64,
    /// d(force, moment)/d(wheel displacement, rotation relative to the rail), 6x6 (row = force or moment component),
    /// inertial, N/m and N m/rad.
    pub stiffness: [[f64; 6]; 6],
    /// d(force, moment)/d(relative velocity, angular velocity), 6x6 row-major.
    pub damping: [[f64; 6]; 6],
}

/// Most grid elements of one distribution slice (e.g. 64 x 64 at 0.75 mm = 48 x 48 mm).
pub const MAX_CELLS: usize = 4096;

/// [`Distribution::pressure_model`]: the pressure of a solved normal problem (BEM).
pub const PRESSURE_SOLVED: u32 = 1;
/// [`Distribution::pressure_model`]: FASTSIM's parabolic pressure of the simplified theory,
/// p = 2 Fn / (π a b) (1 − x²/a² − y²/b²), whose peak is 4/3 of the Hertz pmax.
pub const PRESSURE_PARABOLIC: u32 = 2;

/// Contact distributions of one patch at one recorded step, for the recorder (never on the
/// step's path): pressure, traction, slip velocity and frictional power density on the
/// patch's grid (see `railcosim_contact::grid` for the frame and indexing).
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("railcosim::Distribution")]
pub struct Distribution {
    pub header: Header,
    pub contact: u32,
    pub patch: u32,
    /// How the pressure was found: [`PRESSURE_SOLVED`] (a normal contact problem solved on
    /// the grid, e.g. the BEM), [`PRESSURE_PARABOLIC`] (the simplified theory's parabolic
    /// pressure of FASTSIM, peak 4/3 of the Hertz pmax), 0 unknown.
    pub pressure_model: u32,
    pub nx: u32,
    pub ny: u32,
    /// Element sizes and centre of element (0, 0) in the contact frame, m.
    pub dx: f64,
    pub dy: f64,
    pub x0: f64,
    pub y0: f64,
    /// Contact frame: origin, rolling direction x, lateral y, normal n (rail → wheel), inertial.
    pub origin: [f64; 3],
    pub ex: [f64; 3],
    pub ey: [f64; 3],
    pub en: [f64; 3],
    /// Per element, row-major (iy nx + ix): pressure, Pa.
    pub pressure_pa: [f32; MAX_CELLS],
    /// Tangential traction on the wheel along x and y, Pa.
    pub traction_x_pa: [f32; MAX_CELLS],
    pub traction_y_pa: [f32; MAX_CELLS],
    /// Slip velocity magnitude, m/s.
    pub slip_m_s: [f32; MAX_CELLS],
    /// Frictional power density |tau| |s|, W/m².
    pub power_w_m2: [f32; MAX_CELLS],
    /// 0 outside the contact, 1 adhesion, 2 slip.
    pub state: [u8; MAX_CELLS],
    /// The patch's contact reference (where its creepages, spin and contact plane are
    /// taken): 1 weighted, 2 contact-point, 3 pressure-centre, 0 unknown
    /// (`railcosim_contact::wheel_rail::Reference`).
    pub reference: u32,
    /// Solves the reference took (pressure-centre: 1 + the re-solves).
    pub reference_iterations: u32,
    /// The reference point (the spin centre), inertial, m, and the contact angle of the
    /// reference plane relative to the track plane, rad.
    pub reference_point: [f64; 3],
    pub contact_angle_rad: f64,
}

impl Default for Distribution {
    fn default() -> Self {
        Self {
            header: Header::default(),
            contact: 0,
            patch: 0,
            pressure_model: 0,
            nx: 0,
            ny: 0,
            dx: 0.0,
            dy: 0.0,
            x0: 0.0,
            y0: 0.0,
            origin: [0.0; 3],
            ex: [0.0; 3],
            ey: [0.0; 3],
            en: [0.0; 3],
            pressure_pa: [0.0; MAX_CELLS],
            traction_x_pa: [0.0; MAX_CELLS],
            traction_y_pa: [0.0; MAX_CELLS],
            slip_m_s: [0.0; MAX_CELLS],
            power_w_m2: [0.0; MAX_CELLS],
            state: [0; MAX_CELLS],
            reference: 0,
            reference_iterations: 0,
            reference_point: [0.0; 3],
            contact_angle_rad: 0.0,
        }
    }
}

/// Kind of a [`Status`] message.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    /// The participant has created all its ports and is ready to start.
    Hello = 1,
    /// The participant has finished the run and written its outputs.
    Done = 2,
    /// The participant stops with an error; `message` says why.
    Error = 3,
    /// All ports are created; the participant waits for Start.
    Ready = 4,
    /// The vehicle has found its static equilibrium (or needs none); `step` is the number of
    /// settle exchanges, `message` a JSON object with `iterations`, `exchanges`, `residual_n`,
    /// `tolerance_n` (or `{}` for a vehicle that needs no settling).
    Settled = 5,
}

/// Lifecycle message from a participant to the launcher. Its layout never changes.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("railcosim::Status")]
pub struct Status {
    pub magic: u64,
    pub protocol_version: u32,
    /// [`StatusKind`] as u32.
    pub kind: u32,
    pub layout_hash: u64,
    pub run_id: u64,
    /// Role code, see [`crate::Role::code`].
    pub role: u32,
    pub pid: u32,
    /// Last step completed.
    pub step: u64,
    /// UTF-8 text, zero padded.
    pub message: [u8; 240],
}

/// Command of a [`Control`] message.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Start stepping: all participants are connected.
    Start = 1,
    /// Stop now (another participant failed or the user interrupted).
    Stop = 2,
    /// Find the static equilibrium before Start: the vehicle proposes wheel states, the track
    /// answers with its rail states, every contact with its result, exchange after exchange
    /// with steps `SETTLE_STEP_BASE + k`, until the vehicle reports Settled; `steps` is the
    /// most exchanges allowed.
    Settle = 3,
}

/// Command from the launcher to all participants. Its layout never changes.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("railcosim::Control")]
pub struct Control {
    pub magic: u64,
    pub protocol_version: u32,
    /// [`Command`] as u32.
    pub command: u32,
    pub layout_hash: u64,
    pub run_id: u64,
    /// Number of macro steps to run (the last published state is step `steps`).
    pub steps: u64,
}

impl Status {
    pub fn new(kind: StatusKind, run_id: u64, role: u32, step: u64, message: &str) -> Self {
        let mut text = [0u8; 240];
        let bytes = message.as_bytes();
        let n = bytes.len().min(text.len());
        text[..n].copy_from_slice(&bytes[..n]);
        Self {
            magic: MAGIC,
            protocol_version: PROTOCOL_VERSION,
            kind: kind as u32,
            layout_hash: layout_hash(),
            run_id,
            role,
            pid: std::process::id(),
            step,
            message: text,
        }
    }

    pub fn kind(&self) -> Option<StatusKind> {
        match self.kind {
            1 => Some(StatusKind::Hello),
            2 => Some(StatusKind::Done),
            3 => Some(StatusKind::Error),
            4 => Some(StatusKind::Ready),
            5 => Some(StatusKind::Settled),
            _ => None,
        }
    }

    pub fn text(&self) -> String {
        let end = self.message.iter().position(|&b| b == 0).unwrap_or(self.message.len());
        String::from_utf8_lossy(&self.message[..end]).into_owned()
    }
}

impl Control {
    pub fn new(command: Command, run_id: u64, steps: u64) -> Self {
        Self {
            magic: MAGIC,
            protocol_version: PROTOCOL_VERSION,
            command: command as u32,
            layout_hash: layout_hash(),
            run_id,
            steps,
        }
    }
}

/// FNV-1a over the protocol version and the sizes of the step messages. Two builds whose
/// messages differ in size disagree here even if someone forgot to bump the version.
pub const fn layout_hash() -> u64 {
    let items: [u64; 7] = [
        PROTOCOL_VERSION as u64,
        std::mem::size_of::<Header>() as u64,
        std::mem::size_of::<WheelState>() as u64,
        std::mem::size_of::<WheelStates>() as u64,
        std::mem::size_of::<RailStates>() as u64,
        std::mem::size_of::<Patch>() as u64,
        std::mem::size_of::<ContactResult>() as u64,
    ];
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < items.len() {
        let bytes = items[i].to_le_bytes();
        let mut j = 0;
        while j < 8 {
            hash ^= bytes[j] as u64;
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
            j += 1;
        }
        i += 1;
    }
    hash
}

impl Header {
    /// The header of a step message from `sender` (a role code) of run `run_id`, step `step`;
    /// the send time is set when it is sent.
    pub fn new(sender: u32, run_id: u64, step: u64) -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION,
            sender,
            layout_hash: layout_hash(),
            run_id,
            step,
            send_time_ns: 0,
        }
    }

    /// Checks a received header against this build's version and layout and the expected run
    /// and step; the error names what differs (`what` says which message), the value expected
    /// and the value received.
    pub fn check(&self, run_id: u64, step: u64, what: &str) -> Result<(), Mismatch> {
        let mismatch = |field: &str, expected: String, found: String| Mismatch {
            what: format!("{what}: {field}"),
            expected,
            found,
        };
        if self.protocol_version != PROTOCOL_VERSION {
            return Err(mismatch(
                "protocol version",
                PROTOCOL_VERSION.to_string(),
                self.protocol_version.to_string(),
            ));
        }
        if self.layout_hash != layout_hash() {
            return Err(mismatch(
                "layout hash",
                format!("{:016x}", layout_hash()),
                format!("{:016x}", self.layout_hash),
            ));
        }
        if self.run_id != run_id {
            return Err(mismatch(
                "run id",
                format!("{run_id:016x}"),
                format!("{:016x}", self.run_id),
            ));
        }
        if self.step != step {
            return Err(mismatch("step", step.to_string(), self.step.to_string()));
        }
        Ok(())
    }
}

/// CLOCK_MONOTONIC now, ns (comparable across processes on one machine).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_stable_multiples_of_eight() {
        // The Python mirror checks the same numbers; a change here must bump the version.
        assert_eq!(std::mem::size_of::<Header>(), 40);
        assert_eq!(std::mem::size_of::<Status>(), 8 + 4 + 4 + 8 + 8 + 4 + 4 + 8 + 240);
        assert_eq!(std::mem::size_of::<Control>(), 40);
        for size in [
            std::mem::size_of::<WheelStates>(),
            std::mem::size_of::<RailStates>(),
            std::mem::size_of::<ContactResult>(),
        ] {
            assert_eq!(size % 8, 0);
        }
    }

    /// A step message of another version, layout, run or step is refused, the error naming
    /// what differs, the value expected and the value received.
    #[test]
    fn step_headers_of_another_version_layout_run_or_step_are_refused_naming_both() {
        let good = Header::new(1, 0x1234, 7);
        assert!(good.check(0x1234, 7, "wheel states").is_ok());
        let cases: [(Header, &str, String, String); 4] = [
            (
                Header {
                    protocol_version: 99,
                    ..good
                },
                "wheel states: protocol version",
                PROTOCOL_VERSION.to_string(),
                "99".into(),
            ),
            (
                Header {
                    layout_hash: layout_hash() ^ 0xff,
                    ..good
                },
                "wheel states: layout hash",
                format!("{:016x}", layout_hash()),
                format!("{:016x}", layout_hash() ^ 0xff),
            ),
            (
                Header { run_id: 0x9999, ..good },
                "wheel states: run id",
                format!("{:016x}", 0x1234),
                format!("{:016x}", 0x9999),
            ),
            (Header { step: 8, ..good }, "wheel states: step", "7".into(), "8".into()),
        ];
        for (h, what, expected, found) in cases {
            let e = h.check(0x1234, 7, "wheel states").expect_err(what).to_string();
            assert_eq!(e, format!("{what}: expected {expected}, received {found}"));
        }
    }

    #[test]
    fn status_text_round_trips_and_truncates() {
        let s = Status::new(StatusKind::Error, 7, 3, 11, "contact failed");
        assert_eq!(s.text(), "contact failed");
        assert_eq!(s.kind(), Some(StatusKind::Error));
        let long = "x".repeat(500);
        assert_eq!(Status::new(StatusKind::Error, 7, 3, 11, &long).text().len(), 240);
    }
}
