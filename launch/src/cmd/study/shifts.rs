//! Contact position and pressure against the wheelset's lateral displacement (Kaiser 2012,
//! Figure 14): the leading left wheel of S1002 on 60E1 1:40 at y_ws = 0, 3, 6, 9, 11 mm,
//! quasi-statically — the rigid contact geometry gives the wheelset's height and roll at the
//! shift (yaw 0), the wheelset is lowered until the wheel carries the static wheel load, and
//! the BEM solves every patch (`railcosim contact solve` with `kind = "wheel-rail"`). This is
//! the kinematic part of the figure: the same for every configuration on rigid profiles; the
//! dynamic patches of each configuration are in the centred section of the report.

use std::path::{Path, PathBuf};

use railcosim_contact::geometry::{Side, WheelsetGeometry};
use railcosim_shared::ScenarioDoc;
use serde::Serialize;

/// The shifts of the paper's Figure 14, m.
pub const SHIFTS_M: [f64; 5] = [0.0, 3e-3, 6e-3, 9e-3, 11e-3];

/// One patch at one shift.
#[derive(Debug, Clone, Serialize)]
pub struct ShiftPatch {
    /// Lateral position of the contact point relative to the rail profile's origin (the head's
    /// centre line), mm, track y (positive to the left: the field side of the left rail).
    pub position_on_rail_mm: f64,
    pub pmax_mpa: f64,
    pub normal_force_kn: f64,
    pub contact_angle_rad: f64,
    pub half_width_mm: f64,
}

/// One shift.
#[derive(Debug, Clone, Serialize)]
pub struct Shift {
    pub y_ws_mm: f64,
    pub patches: Vec<ShiftPatch>,
    /// Why there is no solution (e.g. the wheel cannot carry the load at that shift).
    pub error: Option<String>,
    /// Pressure maps of the patches (PNG), for the report.
    #[serde(skip)]
    pub figures: Vec<PathBuf>,
}

/// Solves the shifts with the BEM at `load` (N) and `speed` (m/s); maps into `dir/<y>mm/`.
pub fn solve(dir: &Path, load: f64, speed: f64) -> Vec<Shift> {
    // The left rail profile's origin (the head's centre line), m from the track centre.
    let rail_centre = WheelsetGeometry::standard().map_or(f64::NAN, |g| g.rail_placement(Side::Left).origin.y);
    SHIFTS_M
        .iter()
        .map(|&y| {
            let sub = dir.join(format!("{:.0}mm", y * 1e3));
            let text = format!(
                "kind = \"wheel-rail\"\nlateral_shift = {y}\nside = \"left\"\nnormal_force = {load}\n\
                 speed = {speed}\nmodel = \"bem\"\nda = 0.00075\nmu = 0.3\n"
            );
            let solved = ScenarioDoc::parse_flat(&text, "shift case", "case")
                .map_err(anyhow::Error::from)
                .and_then(|doc| crate::wheel_rail_case::solve(&doc.root(), Some(&sub)));
            match solved {
                Ok(v) => {
                    let patches = v["patches"]
                        .as_array()
                        .map(|ps| {
                            ps.iter()
                                .map(|p| ShiftPatch {
                                    position_on_rail_mm: (p["contact_point"][1].as_f64().unwrap_or(f64::NAN)
                                        - rail_centre)
                                        * 1e3,
                                    pmax_mpa: p["pmax_mpa"].as_f64().unwrap_or(f64::NAN),
                                    normal_force_kn: p["fn"].as_f64().unwrap_or(f64::NAN) * 1e-3,
                                    contact_angle_rad: p["contact_angle_rad"].as_f64().unwrap_or(f64::NAN),
                                    half_width_mm: p["b_mm"].as_f64().unwrap_or(f64::NAN),
                                })
                                .collect()
                        })
                        .unwrap_or_default();
                    let figures = (0..4)
                        .map(|k| sub.join(format!("patch{k}_pressure.png")))
                        .filter(|p| p.exists())
                        .collect();
                    Shift {
                        y_ws_mm: y * 1e3,
                        patches,
                        error: None,
                        figures,
                    }
                }
                Err(e) => Shift {
                    y_ws_mm: y * 1e3,
                    patches: Vec::new(),
                    error: Some(format!("{e:#}")),
                    figures: Vec::new(),
                },
            }
        })
        .collect()
}
