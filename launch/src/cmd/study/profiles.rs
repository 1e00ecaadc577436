//! Contact geometry at the end of centred running (Kaiser 2012, Figure 8): the leading left
//! wheel's profile over its rail in the track's cross-section (x = 0), with the patch's
//! position and lateral extent, per configuration.
//!
//! Read from one centred run: the last row of `timeseries.csv` and the last recorded patch of
//! contact 0 (`distributions/c0-p0-n<step>.csv`, whose header holds the reference point in
//! track coordinates and the contact angle). Track frame: y to the left, z up, origin at the
//! track centre; rail profile coordinate u positive to the field side.
//!
//! - The rail: 60E1 at its nominal placement (`WheelsetGeometry::standard`, inclined 1:40),
//!   moved by the recorded displacement of the rail under the wheel (`rail0.y`, `rail0.z` of
//!   the flexible track, `tb1.y`, `tb1.z` of the rigid one) and turned about its profile origin
//!   by the recorded head roll (`rail0.roll` / `tb1.roll`), as the contact model places it.
//! - The wheel: S1002 on the wheelset at `ws1.y`, rolled by `ws1.roll`, its rim section turned
//!   further about the nominal contact point (the tape circle point) by the elastic rim
//!   rotation `c0.rim_roll − ws1.roll` (0 for a rigid wheelset), as the contact model places a
//!   flexible wheel. The rim's elastic *translation* is not recorded, so it is left out; the
//!   wheel is then lowered onto the rail (its smallest vertical gap 0): the drawn profiles
//!   touch, the run's interpenetration (a tenth of a millimetre) is not drawn.
//! - The patch: the recorded reference point, and the lateral extent of the elements with
//!   pressure, along the patch's lateral axis t = n × x = (0, cos δ, sin δ) (left wheel,
//!   contact angle δ).
//!
//! The vertical gap between the drawn profiles across the rail head shows how conformal the
//! contact is: the rim–rail angle tilts it.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};
use railcosim_contact::geometry::{Side, WheelsetGeometry, WheelsetPose};
use railcosim_shared::output::Table;
use serde::Serialize;

use crate::contact_plot::PatchMap;

/// What the figure shows, in numbers (mm, mrad; positions from the rail's nominal centre line,
/// track y).
#[derive(Debug, Clone, Serialize)]
pub struct ContactGeometry {
    pub ws_y_mm: f64,
    pub ws_roll_mrad: f64,
    /// Roll of the rim section at the contact (wheelset roll + elastic rotation), mrad.
    pub rim_roll_mrad: f64,
    /// Roll of the rail head under the wheel, mrad.
    pub rail_roll_mrad: f64,
    /// The patch's reference point, lateral position on the rail, mm.
    pub contact_position_mm: f64,
    /// The lateral extent of the elements with pressure, mm, [gauge side, field side].
    pub patch_extent_mm: [f64; 2],
    pub contact_angle_mrad: f64,
    /// The drawn wheel profile (y from the rail centre line, z), mm.
    #[serde(skip)]
    pub wheel: Vec<(f64, f64)>,
    /// The drawn rail profile, mm.
    #[serde(skip)]
    pub rail: Vec<(f64, f64)>,
    /// Vertical gap between the drawn profiles across the head (y, gap), mm.
    #[serde(skip)]
    pub gap: Vec<(f64, f64)>,
}

/// Lateral range of the drawing around the rail's centre line, m.
const VIEW: (f64, f64) = (-60e-3, 40e-3);
/// Vertical range of the drawing above and below the rail's top, m.
const DEPTH: f64 = 40e-3;

/// The reference point (track coordinates, m) and the contact angle (rad) from a distribution
/// file's header line `# reference: ..., point X Y Z mm, contact angle A rad`.
pub fn reference_point(text: &str) -> Option<(Vector3<f64>, f64)> {
    let line = text.lines().find(|l| l.starts_with("# reference:"))?;
    let after = line.split("point ").nth(1)?;
    let nums: Vec<f64> = after
        .split_whitespace()
        .take(3)
        .map(|t| t.parse::<f64>().ok())
        .collect::<Option<_>>()?;
    if nums.len() != 3 {
        return None;
    }
    let angle = line
        .split("contact angle ")
        .nth(1)?
        .split_whitespace()
        .next()?
        .parse::<f64>()
        .ok()?;
    Some((Vector3::new(nums[0], nums[1], nums[2]) * 1e-3, angle))
}

/// The contact geometry at the end of the centred run in `dir` (None if the run recorded too
/// little).
pub fn read(dir: &Path) -> Option<ContactGeometry> {
    let table = Table::read_csv(&dir.join("timeseries.csv")).ok()?;
    let last = |k: &str| table.series(k).and_then(|s| s.last().copied());
    let ws_y = last("ws1.y")?;
    let ws_roll = last("ws1.roll")?;
    let rim_roll = last("c0.rim_roll").unwrap_or(ws_roll);
    let rail = |k: &str| last(&format!("rail0.{k}")).or_else(|| last(&format!("tb1.{k}")));
    let rail_state = [
        rail("y").unwrap_or(0.0),
        rail("z").unwrap_or(0.0),
        rail("roll").unwrap_or(0.0),
    ];
    let text = std::fs::read_to_string(super::centred::last_patch_file(dir, 0)?).ok()?;
    let (point, angle) = reference_point(&text)?;
    let map = PatchMap::from_csv(&text)?;
    let g = WheelsetGeometry::standard().ok()?;
    draw(&g, ws_y, ws_roll, rim_roll, rail_state, point, angle, &map)
}

/// The drawing of one state (see the module doc); `rail_state` = [y, z, roll] of the rail head.
#[allow(clippy::too_many_arguments)]
pub fn draw(
    g: &WheelsetGeometry,
    ws_y: f64,
    ws_roll: f64,
    rim_roll: f64,
    rail_state: [f64; 3],
    point: Vector3<f64>,
    contact_angle: f64,
    map: &PatchMap,
) -> Option<ContactGeometry> {
    let nominal = g.rail_placement(Side::Left);
    let centre_y = nominal.origin.y;
    let turn_rail = Rotation3::from_axis_angle(&Vector3::x_axis(), rail_state[2]).into_inner();
    let rail_origin = nominal.origin + Vector3::new(0.0, rail_state[0], rail_state[1]);
    let rail_axes = turn_rail * nominal.axes;
    let (e_u, e_v): (Vector3<f64>, Vector3<f64>) = (rail_axes.column(1).into(), rail_axes.column(2).into());
    let rail_pts: Vec<Vector3<f64>> = g
        .rail
        .sample(0.1e-3)
        .into_iter()
        .map(|(u, v)| rail_origin + e_u * u + e_v * v)
        .collect();
    // The wheel's cross-section below the axle (θ = 0), rim turned about the tape circle point.
    let pose = WheelsetPose {
        y: ws_y,
        z: g.z_centred(),
        roll: ws_roll,
        yaw: 0.0,
    };
    let wp = g.wheel_placement(&pose, Side::Left);
    let s0 = Vector3::new(0.0, wp.taping_half_distance, -wp.nominal_radius);
    let turn = Rotation3::from_axis_angle(&Vector3::x_axis(), rim_roll - ws_roll).into_inner();
    let centre = wp.centre + wp.rot * (s0 - turn * s0);
    let rot = wp.rot * turn;
    let (a, b) = g.wheel.domain();
    let n = ((b - a) / 0.1e-3).ceil() as usize;
    let mut wheel_pts: Vec<Vector3<f64>> = (0..=n)
        .filter_map(|i| {
            let s = a + (b - a) * i as f64 / n as f64;
            let r = wp.nominal_radius + g.wheel.value(s.clamp(a, b))?;
            Some(centre + rot * Vector3::new(0.0, wp.axle_y(s), -r))
        })
        .collect();
    // The rail's top surface as z(y) over the head: the part of the profile where y rises with
    // u and the surface is flatter than 45°.
    let head: Vec<(f64, f64)> = rail_pts
        .windows(2)
        .filter(|w| w[1].y > w[0].y && (w[1].z - w[0].z).abs() < (w[1].y - w[0].y))
        .map(|w| (w[0].y, w[0].z))
        .collect();
    let rail_z = |y: f64| -> Option<f64> {
        let k = head.partition_point(|p| p.0 < y);
        if k == 0 || k >= head.len() {
            return None;
        }
        let (p, q) = (head[k - 1], head[k]);
        if q.0 - p.0 > 1e-3 {
            return None;
        }
        Some(p.1 + (q.1 - p.1) * (y - p.0) / (q.0 - p.0))
    };
    let drop = wheel_pts
        .iter()
        .filter_map(|w| Some(w.z - rail_z(w.y)?))
        .fold(f64::INFINITY, f64::min);
    if !drop.is_finite() {
        return None;
    }
    for w in &mut wheel_pts {
        w.z -= drop;
    }
    let in_view = |y: f64| y - centre_y >= VIEW.0 && y - centre_y <= VIEW.1;
    let in_box = |p: &&Vector3<f64>| in_view(p.y) && p.z.abs() <= DEPTH;
    let mm = |p: &Vector3<f64>| ((p.y - centre_y) * 1e3, p.z * 1e3);
    let gap: Vec<(f64, f64)> = wheel_pts
        .iter()
        .filter(|w| in_view(w.y))
        .filter_map(|w| Some(((w.y - centre_y) * 1e3, (w.z - rail_z(w.y)?) * 1e3)))
        .collect();
    // The patch's lateral extent: elements with pressure, along t = (0, cos δ, sin δ).
    let grid = map.grid;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for iy in 0..grid.ny {
        if (0..grid.nx).any(|ix| map.pressure[grid.index(ix, iy)] > 0.0) {
            let y = grid.centre(0, iy).1;
            lo = lo.min(y - 0.5 * grid.dy);
            hi = hi.max(y + 0.5 * grid.dy);
        }
    }
    if !(lo <= hi) {
        return None;
    }
    let cos = contact_angle.cos();
    Some(ContactGeometry {
        ws_y_mm: ws_y * 1e3,
        ws_roll_mrad: ws_roll * 1e3,
        rim_roll_mrad: rim_roll * 1e3,
        rail_roll_mrad: rail_state[2] * 1e3,
        contact_position_mm: (point.y - centre_y) * 1e3,
        patch_extent_mm: [
            (point.y + lo * cos - centre_y) * 1e3,
            (point.y + hi * cos - centre_y) * 1e3,
        ],
        contact_angle_mrad: contact_angle * 1e3,
        wheel: wheel_pts.iter().filter(in_box).map(mm).collect(),
        rail: rail_pts.iter().filter(in_box).map(mm).collect(),
        gap,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_contact::grid::Grid;
    use railcosim_contact::tangential::ElementState;

    fn patch(half_width: f64) -> PatchMap {
        let grid = Grid {
            nx: 1,
            ny: 5,
            dx: 1e-3,
            dy: half_width / 2.5,
            x0: 0.0,
            y0: -2.0 * half_width / 2.5,
        };
        PatchMap {
            grid,
            pressure: vec![1.0; 5],
            tx: vec![0.0; 5],
            ty: vec![0.0; 5],
            state: vec![ElementState::Exterior; 5],
            power_density: vec![0.0; 5],
            parabolic_pressure: false,
        }
    }

    #[test]
    fn the_header_gives_point_and_angle() {
        let text = "# pressure: solved\n# reference: weighted (1 solves), point 13543.9037 750.4513 -0.2233 mm, \
                    contact angle 0.03496 rad\nx_mm,y_mm\n";
        let (p, a) = reference_point(text).unwrap();
        assert!((p.y - 0.7504513).abs() < 1e-12 && (p.z + 0.0002233).abs() < 1e-12);
        assert_eq!(a, 0.03496);
    }

    /// A centred rigid wheelset: the drawn profiles touch near the rigid contact point, the
    /// gap is 0 at its minimum and grows away from it; a rim turned by 2 mrad tilts the gap
    /// across the head by about 2 mrad (the gap's slope difference between the two sides).
    #[test]
    fn a_centred_wheel_touches_its_rail_and_a_turned_rim_tilts_the_gap() {
        let g = WheelsetGeometry::standard().unwrap();
        let c = g.solve(0.0, 0.0).unwrap();
        let p = c.points[Side::Left.index()][0];
        let rigid = draw(
            &g,
            0.0,
            c.pose.roll,
            c.pose.roll,
            [0.0; 3],
            p.position,
            p.contact_angle,
            &patch(5e-3),
        )
        .unwrap();
        let min = rigid
            .gap
            .iter()
            .copied()
            .fold((0.0, f64::INFINITY), |m, q| if q.1 < m.1 { q } else { m });
        assert!(min.1.abs() < 1e-9, "{min:?}");
        assert!(
            (min.0 - rigid.contact_position_mm).abs() < 1.0,
            "{min:?} vs {}",
            rigid.contact_position_mm
        );
        let [lo, hi] = rigid.patch_extent_mm;
        assert!((hi - lo - 10.0).abs() < 0.1, "{lo} {hi}");
        // Slope of the gap (mm/mm = rad) between two points 10 mm apart on either side.
        let slope = |d: &ContactGeometry, y: f64| {
            let at = |y: f64| {
                d.gap
                    .iter()
                    .min_by(|a, b| (a.0 - y).abs().total_cmp(&(b.0 - y).abs()))
                    .unwrap()
                    .1
            };
            at(y + 5.0) - at(y - 5.0)
        };
        let turned = draw(
            &g,
            0.0,
            c.pose.roll,
            c.pose.roll + 2e-3,
            [0.0; 3],
            p.position,
            p.contact_angle,
            &patch(5e-3),
        )
        .unwrap();
        let y = rigid.contact_position_mm;
        let tilt = (slope(&turned, y) - slope(&rigid, y)) / 10.0;
        assert!((tilt.abs() - 2e-3).abs() < 0.3e-3, "tilt {tilt}");
    }
}
