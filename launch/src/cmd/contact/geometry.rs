//! `railcosim contact geometry`: contact points, angles and rolling radii of a wheelset versus
//! its lateral shift, and the profiles and track layout (`TrackArgs`) that `conicity` and
//! `bench geometry` share. Options and JSON fields carry mm where named `_mm`, SI otherwise;
//! the JSON is documented in docs/geometry.md.

use std::path::{Path, PathBuf};

use clap::Args;
use railcosim_contact::geometry::{
    ContactPoint, ContactState, GeometryError, Side, TrackLayout, WheelsetGeometry, WheelsetLayout,
};
use railcosim_contact::profile::{Profile, ProfileKind};
use serde_json::{Value, json};

use crate::plot::{Chart, Series, line_chart, panels};

/// Profiles and track layout shared by `contact geometry` and `conicity`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    /// Wheel profile: s1002 or a file (.prw or two columns s, f in mm)
    #[arg(long, default_value = "s1002")]
    pub wheel: String,
    /// Rail profile: 60e1 or a file (.prr or two columns y, z in mm)
    #[arg(long, default_value = "60e1")]
    pub rail: String,
    /// Rail inclination toward the track centre, as a slope (1/40 = 0.025)
    #[arg(long, default_value_t = 0.025)]
    pub cant: f64,
    /// Inclination already contained in the rail file's data, as a slope (0.025 for the
    /// Manchester benchmark's MBench_UIC60_v3.prr)
    #[arg(long, default_value_t = 0.0)]
    pub rail_data_cant: f64,
    /// Track gauge, m (measured 14 mm below the top of rail)
    #[arg(long, default_value_t = 1.435)]
    pub gauge: f64,
    /// Flange back-to-back distance, m
    #[arg(long, default_value_t = 1.360)]
    pub b2b: f64,
    /// Nominal wheel radius, m
    #[arg(long, default_value_t = 0.46)]
    pub radius: f64,
}

/// `railcosim contact geometry ...`
#[derive(Debug, Args)]
pub struct GeometryArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    /// Lateral shifts FROM:TO:STEP, mm
    #[arg(long, default_value = "-8:8:1", allow_hyphen_values = true)]
    pub y: String,
    /// Yaw per lateral shift K: yaw = K·y, rad per m
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub yaw_per_y: f64,
    /// Write PNG and SVG plots into this directory
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn load_profile(spec: &str, kind: ProfileKind, data_cant: f64) -> anyhow::Result<Profile> {
    let mut p = Profile::by_name_or_path(spec, Some(kind))?;
    if kind == ProfileKind::Rail {
        p.cant_in_data = data_cant.atan();
        if data_cant == 0.0 && p.comment.to_ascii_lowercase().contains("canted") {
            eprintln!(
                "note: {} says {:?}; if its data are already canted, pass --rail-data-cant (e.g. 0.025)",
                p.name, p.comment
            );
        }
    }
    Ok(p)
}

pub(crate) fn build_geometry(t: &TrackArgs) -> anyhow::Result<WheelsetGeometry> {
    let wheel = load_profile(&t.wheel, ProfileKind::Wheel, 0.0)?;
    let rail = load_profile(&t.rail, ProfileKind::Rail, t.rail_data_cant)?;
    let track = TrackLayout {
        gauge: t.gauge,
        cant: t.cant,
        gauge_depth: 0.014,
    };
    let ws = WheelsetLayout {
        back_to_back: t.b2b,
        nominal_radius: t.radius,
    };
    Ok(WheelsetGeometry::new(wheel, rail, track, ws)?)
}

pub(crate) fn track_json(g: &WheelsetGeometry) -> Value {
    json!({
        "wheel": g.wheel.name, "rail": g.rail.name, "cant_rad": round(g.track.cant.atan(), 12),
        "rail_data_cant_rad": round(g.rail.cant_in_data, 12), "gauge_mm": round(g.track.gauge * 1e3, 9),
        "back_to_back_mm": round(g.wheelset.back_to_back * 1e3, 9),
        "nominal_radius_mm": round(g.wheelset.nominal_radius * 1e3, 9),
        "flange_angle_rad": g.flange_angle().map(|a| round(a, 12)),
    })
}

/// FROM:TO:STEP (mm) → shifts in m.
/// The summary's first line: the profile pair and the track, then `extra` inside the brackets.
pub(crate) fn pair_line(g: &WheelsetGeometry, extra: &str) -> String {
    format!(
        "{} on {} (cant {:.4} rad, gauge {:.1} mm, back-to-back {:.1} mm, {extra})",
        g.wheel.name,
        g.rail.name,
        g.track.cant.atan(),
        g.track.gauge * 1e3,
        g.wheelset.back_to_back * 1e3,
    )
}

pub(crate) fn parse_range(s: &str) -> anyhow::Result<Vec<f64>> {
    Ok(crate::range::parse(s, "--y", 100_001)?
        .into_iter()
        .map(|y| y * 1e-3)
        .collect())
}

pub(crate) fn round(v: f64, digits: i32) -> f64 {
    let m = 10f64.powi(digits);
    // + 0.0 turns −0 into 0.
    (v * m).round() / m + 0.0
}

pub(crate) fn point_json(g: &WheelsetGeometry, p: &ContactPoint) -> Value {
    json!({
        "flange_climbing": g.is_flange_climbing(p),
        "wheel_s_mm": round(p.s * 1e3, 6), "rail_u_mm": round(p.u_rail * 1e3, 6),
        "x_mm": round(p.position.x * 1e3, 6), "contact_angle_rad": round(p.contact_angle, 9),
        "rolling_radius_mm": round(p.rolling_radius * 1e3, 6), "gap_mm": round(p.gap * 1e3, 9),
    })
}

pub(crate) fn state_json(g: &WheelsetGeometry, c: &ContactState) -> Value {
    json!({
        "y_mm": round(c.pose.y * 1e3, 9), "yaw_rad": c.pose.yaw, "roll_rad": round(c.pose.roll, 12),
        "dz_mm": round(c.dz * 1e3, 9), "delta_r_mm": round(c.delta_r * 1e3, 9),
        "left": c.points[0].iter().map(|p| point_json(g, p)).collect::<Vec<_>>(),
        "right": c.points[1].iter().map(|p| point_json(g, p)).collect::<Vec<_>>(),
    })
}

pub(crate) fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

pub fn contact_geometry(args: &GeometryArgs) -> anyhow::Result<()> {
    let g = build_geometry(&args.track)?;
    let ys = parse_range(&args.y)?;
    let mut rows = Vec::new();
    let mut states: Vec<Result<ContactState, GeometryError>> = Vec::new();
    for &y in &ys {
        let r = g.solve(y, args.yaw_per_y * y);
        rows.push(match &r {
            Ok(c) => state_json(&g, c),
            Err(e) => json!({ "y_mm": round(y * 1e3, 9), "error": e.to_string() }),
        });
        states.push(r);
    }
    if let Some(dir) = &args.plot {
        plot_geometry(&g, &states, dir)?;
    }
    if args.json {
        let out = json!({ "track": track_json(&g), "yaw_per_y_rad_per_m": args.yaw_per_y, "rows": rows });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{}, yaw = {} rad/m · y",
        pair_line(&g, &format!("r0 {:.1} mm", g.wheelset.nominal_radius * 1e3)),
        args.yaw_per_y
    );
    if let Some(a) = g.flange_angle() {
        println!("flange angle {a:.4} rad ({:.2}°)", a.to_degrees());
    }
    println!(
        "{:>8} {:>11} {:>9} {:>10}  {:<5} {:>9} {:>9} {:>9} {:>10}",
        "y_mm", "roll_rad", "dz_mm", "delta_r_mm", "side", "s_mm", "u_mm", "angle_rad", "radius_mm"
    );
    for (y, r) in ys.iter().zip(&states) {
        match r {
            Err(e) => println!("{:>8.3} {e}", y * 1e3),
            Ok(c) => {
                let mut first = true;
                for side in Side::BOTH {
                    for p in &c.points[side.index()] {
                        if first {
                            print!(
                                "{:>8.3} {:>11.3e} {:>9.4} {:>10.4}",
                                y * 1e3,
                                c.pose.roll,
                                c.dz * 1e3,
                                c.delta_r * 1e3
                            );
                            first = false;
                        } else {
                            print!("{:>8} {:>11} {:>9} {:>10}", "", "", "", "");
                        }
                        let mut gap = if p.gap > 1e-9 {
                            format!(" (gap {:.4} mm)", p.gap * 1e3)
                        } else {
                            String::new()
                        };
                        if g.is_flange_climbing(p) {
                            gap.push_str(" (flange climbing: past the steepest flange point)");
                        }
                        println!(
                            "  {:<5} {:>9.3} {:>9.3} {:>9.5} {:>10.3}{gap}",
                            side.to_string(),
                            p.s * 1e3,
                            p.u_rail * 1e3,
                            p.contact_angle,
                            p.rolling_radius * 1e3
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

/// Wheel and rail cross-sections (x = 0 plane, track coordinates in mm) of one side.
type Curve = Vec<(f64, f64)>;

fn section_curves(g: &WheelsetGeometry, c: &ContactState, side: Side) -> (Curve, Curve) {
    let wp = g.wheel_placement(&c.pose, side);
    let wheel: Vec<(f64, f64)> = g
        .wheel
        .sample(0.25e-3)
        .iter()
        .filter_map(|&(s, _)| wp.surface_point(&g.wheel, s, 0.0))
        .map(|p| (p.y * 1e3, p.z * 1e3))
        .collect();
    let rp = g.rail_placement(side);
    let rail = g
        .rail
        .sample(0.25e-3)
        .iter()
        .map(|&(u, v)| rp.point(0.0, u, v))
        .map(|p| (p.y * 1e3, p.z * 1e3))
        .collect();
    (wheel, rail)
}

fn plot_geometry(
    g: &WheelsetGeometry,
    states: &[Result<ContactState, GeometryError>],
    dir: &Path,
) -> anyhow::Result<()> {
    let ok: Vec<&ContactState> = states.iter().filter_map(|r| r.as_ref().ok()).collect();
    if ok.is_empty() {
        return Ok(());
    }
    // Profiles in contact for up to four shifts (as Kaiser 2012, Figure 14, top row).
    let n = ok.len();
    let picks: Vec<usize> = if n <= 4 {
        (0..n).collect()
    } else {
        (0..4).map(|k| k * (n - 1) / 3).collect()
    };
    let mut figure = Vec::new();
    for side in Side::BOTH {
        for &i in &picks {
            let c = ok[i];
            let (w, r) = section_curves(g, c, side);
            let rp = g.rail_placement(side);
            let centre = rp.origin.y * 1e3;
            // From the flange back to the field side, mirrored on the right.
            let sg = side.sign();
            let keep = |pts: Vec<(f64, f64)>| {
                pts.into_iter()
                    .filter(|p| (-85.0..=50.0).contains(&(sg * (p.0 - centre))) && p.1 > -40.0)
                    .collect::<Vec<_>>()
            };
            let marks: Vec<(f64, f64)> = c.points[side.index()]
                .iter()
                .map(|p| (p.position.y * 1e3, p.position.z * 1e3))
                .collect();
            let mut chart = Chart::new(
                format!(
                    "{} wheel, y = {:.2} mm, roll {:.2e} rad",
                    side,
                    c.pose.y * 1e3,
                    c.pose.roll
                ),
                "y (mm, track)",
                "z (mm, track)",
            )
            .with(Series::line(format!("{} wheel", g.wheel.name), keep(w)))
            .with(Series::line(format!("{} rail", g.rail.name), keep(r)))
            .with(Series::points("contact points", marks));
            chart.equal_aspect = true;
            let stem = format!("contact_{}_y{:+.2}mm", side, c.pose.y * 1e3);
            for ext in ["png", "svg"] {
                line_chart(&dir.join(format!("{stem}.{ext}")), &chart)?;
            }
            figure.push(chart);
        }
    }
    // All of them in one figure: a row per wheel, a column per shift.
    for ext in ["png", "svg"] {
        panels(
            &dir.join(format!("contact_profiles.{ext}")),
            &figure,
            picks.len(),
            (600, 450),
        )?;
    }
    let ymm = |c: &ContactState| c.pose.y * 1e3;
    let dr: Vec<(f64, f64)> = ok.iter().map(|c| (ymm(c), c.delta_r * 1e3)).collect();
    let per_side = |f: &dyn Fn(&ContactPoint) -> f64, side: Side| -> Vec<(f64, f64)> {
        ok.iter()
            .filter_map(|c| c.points[side.index()].first().map(|p| (ymm(c), f(p))))
            .collect()
    };
    let charts = [
        (
            "delta_r",
            Chart::new("Rolling radius difference", "y (mm)", "Δr = r_L − r_R (mm)")
                .with(Series::line_points("Δr", dr)),
        ),
        (
            "contact_angle",
            Chart::new("Contact angle", "y (mm)", "contact angle (rad)")
                .with(Series::line_points("left", per_side(&|p| p.contact_angle, Side::Left)))
                .with(Series::line_points(
                    "right",
                    per_side(&|p| p.contact_angle, Side::Right),
                )),
        ),
        (
            "contact_position",
            Chart::new("Contact position", "y (mm)", "profile coordinate (mm)")
                .with(Series::line_points(
                    "left wheel s",
                    per_side(&|p| p.s * 1e3, Side::Left),
                ))
                .with(Series::line_points(
                    "right wheel s",
                    per_side(&|p| p.s * 1e3, Side::Right),
                ))
                .with(Series::line_points(
                    "left rail u",
                    per_side(&|p| p.u_rail * 1e3, Side::Left),
                ))
                .with(Series::line_points(
                    "right rail u",
                    per_side(&|p| p.u_rail * 1e3, Side::Right),
                )),
        ),
    ];
    for (stem, c) in &charts {
        for ext in ["png", "svg"] {
            line_chart(&dir.join(format!("{stem}.{ext}")), c)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd::conicity::{ConicityArgs, conicity};
    use crate::cmd::profile::{ProfileShowArgs, profile_show};

    fn track() -> TrackArgs {
        TrackArgs {
            wheel: "s1002".into(),
            rail: "60e1".into(),
            cant: 0.025,
            rail_data_cant: 0.0,
            gauge: 1.435,
            b2b: 1.360,
            radius: 0.46,
        }
    }

    #[test]
    fn range_option() {
        let v = parse_range("-8:8:1").unwrap();
        assert_eq!(v.len(), 17);
        assert!((v[0] + 0.008).abs() < 1e-15 && (v[16] - 0.008).abs() < 1e-15);
        assert_eq!(parse_range("2").unwrap(), vec![0.002]);
        assert!(parse_range("1:0:1").is_err());
        assert!(parse_range("0:1:0").is_err());
        assert!(parse_range("a:b").is_err());
    }

    #[test]
    fn commands_run_and_plot() {
        let dir = std::env::temp_dir().join(format!("railcosim-geometry-cli-{}", std::process::id()));
        contact_geometry(&GeometryArgs {
            track: track(),
            y: "-7:7:3.5".into(),
            yaw_per_y: 0.5,
            plot: Some(dir.clone()),
            json: true,
        })
        .unwrap();
        // Plots with content, not only present.
        for f in [
            "delta_r.png",
            "contact_angle.png",
            "contact_position.png",
            "contact_left_y+7.00mm.png",
        ] {
            let len = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
            assert!(len > 5_000, "{f}: {len} bytes");
        }
        let svg = std::fs::read_to_string(dir.join("delta_r.svg")).unwrap_or_default();
        assert!(svg.contains("Δr") && svg.contains("y (mm)"), "delta_r.svg has no axes");
        // S1002 / 60E1 1:40 at 3 mm: the README's tan γe = 0.177 (the independent cross-check
        // against a brute-force Δr is in railcosim-contact's tests/geometry.rs).
        let ge = conicity(&ConicityArgs {
            track: track(),
            amplitude: 3.0,
            step: 0.2,
            delta_r: None,
            plot: None,
            json: true,
        })
        .unwrap();
        assert!((ge - 0.177).abs() < 0.003, "S1002/60E1 tan γe(3 mm) = {ge}");
        // A Δr function from a file: a cone of conicity 0.15 (Δr = 2 · 0.15 · y) gives 0.15,
        // at every amplitude.
        let cone = dir.join("cone_delta_r.txt");
        let text: String = (-80..=80)
            .map(|i| format!("{} {}\n", i as f64 * 0.1, 0.3 * i as f64 * 0.1))
            .collect();
        std::fs::write(&cone, text).unwrap();
        for amplitude in [1.0, 3.0, 6.0] {
            let ge = conicity(&ConicityArgs {
                track: track(),
                amplitude,
                step: 0.2,
                delta_r: Some(cone.clone()),
                plot: Some(dir.clone()),
                json: false,
            })
            .unwrap();
            assert!((ge - 0.15).abs() < 1e-6, "cone at {amplitude} mm: tan γe = {ge}");
        }
        let len = std::fs::metadata(dir.join("conicity_amplitude.png"))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 5_000, "conicity_amplitude.png: {len} bytes");
        profile_show(&ProfileShowArgs {
            profile: "60e1".into(),
            kind: None,
            step: 2.0,
            plot: Some(dir.clone()),
            json: false,
        })
        .unwrap();
        let len = std::fs::metadata(dir.join("profile_60E1.svg"))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 1_000, "profile_60E1.svg: {len} bytes");
        let bad = GeometryArgs {
            track: TrackArgs {
                wheel: dir.join("missing.prw").display().to_string(),
                ..track()
            },
            y: "0".into(),
            yaw_per_y: 0.0,
            plot: None,
            json: false,
        };
        let e = contact_geometry(&bad).unwrap_err().to_string();
        assert!(e.contains("missing.prw"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
