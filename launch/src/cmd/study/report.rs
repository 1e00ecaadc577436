//! The study's report: one self-contained `report.html` (figures embedded as PNG data), the
//! table *paper vs railcosim* with the difference of every compared figure, and the figures
//! `contact_geometry.png` (profiles and patch at the end of centred running, Kaiser 2012
//! Figure 8), `phase_portraits.png` (one panel per configuration, Figure 13) and
//! `amplitudes.png` (limit-cycle amplitude against speed) beside it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{StudyResults, bracket_text, show};
use crate::plot::{Chart, Series, line_chart, panels};

/// Writes the figures and `report.html` into `root`; returns the report's path.
pub fn write(root: &Path, r: &StudyResults) -> anyhow::Result<PathBuf> {
    let portraits = root.join("phase_portraits.png");
    let charts: Vec<Chart> = r
        .configurations
        .iter()
        .map(|(name, c)| {
            let mut chart = Chart::new(format!("{name}: {}", c.description), "y_ws (mm)", "dy_ws/dt (m/s)");
            let sweep: Vec<_> = c
                .hunting
                .speeds
                .iter()
                .filter(|p| p.sweep && !p.portrait.is_empty())
                .collect();
            let n = sweep.len().max(2) - 1;
            for (k, p) in sweep.iter().enumerate() {
                let rgb = crate::plot::colour_map(0.9 * k as f64 / n as f64);
                chart = chart.with(Series::line(format!("{:.0} km/h", p.kmh), p.portrait.clone()).with_rgb(rgb));
            }
            chart
        })
        .collect();
    let cols = charts.len().clamp(1, 2);
    let have_portraits = !charts.is_empty() && panels(&portraits, &charts, cols, (640, 460)).is_ok();
    let amplitudes = root.join("amplitudes.png");
    let mut chart = Chart::new(
        "Limit-cycle amplitude of the leading wheelset",
        "speed (km/h)",
        "amplitude of y_ws (mm)",
    );
    for (k, (name, c)) in r.configurations.iter().enumerate() {
        let pts: Vec<(f64, f64)> = c
            .hunting
            .speeds
            .iter()
            .filter_map(|p| Some((p.kmh, p.amplitude_mm?)))
            .collect();
        chart = chart.with(Series::line_points(*name, pts).with_colour(k));
    }
    let have_amplitudes = line_chart(&amplitudes, &chart).is_ok();

    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>railcosim: Kaiser 2012 study</title>\
         <style>body{font-family:sans-serif;max-width:1300px;margin:2em auto;line-height:1.4}\
         table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}\
         th{background:#eee}td:first-child,th:first-child{text-align:left}img{max-width:100%}\
         code{background:#f4f4f4;padding:1px 4px}</style></head><body>",
    );
    // A resumed study's own command may take seconds; its runs' wall time is the study's.
    let runs_wall = if r.runs_reused > 0 {
        format!(
            " Every run's own wall time added up, the {} read back from earlier sittings \
             included: {:.0} s ({:.1} h).",
            r.runs_reused,
            r.runs_wall_time_s,
            r.runs_wall_time_s / 3600.0
        )
    } else {
        String::new()
    };
    let _ = write!(
        h,
        "<h1>RR, FR, RF and FF side by side (Kaiser 2012, §3)</h1>\
         <p>Made by <code>{}</code> in {:.0} s wall time.{runs_wall} Settings: <code>{}</code>. \
         Every run is a run folder beside this report (<code>&lt;config&gt;/centred</code>, \
         <code>&lt;config&gt;/hunting-&lt;v&gt;kmh</code>).</p>",
        esc(&r.command),
        r.wall_time_s,
        esc(&r.settings.to_string())
    );
    comparison(&mut h, r);
    h.push_str("<h2>Centred running at 200 km/h (leading wheelset, left wheel)</h2>");
    h.push_str(
        "<table><tr><th>configuration</th><th>rim–rail angle (mrad)</th><th>max pressure (MPa)</th>\
         <th>pressure maxima across the patch (MPa)</th><th>P<sub>F</sub>/A maxima across the patch (W/mm²)</th>\
         <th>normal force (kN)</th><th>run</th></tr>",
    );
    for (name, c) in &r.configurations {
        let m = &c.centred;
        let _ = write!(
            h,
            "<tr><td>{name}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            show(m.rim_rail_angle_mrad, 2),
            show(m.pmax_mpa, 0),
            list(&m.pressure_maxima_mpa, 0),
            list(&m.power_density_maxima_w_mm2, 1),
            show(m.normal_force_kn, 1),
            status(&m.status, &m.error)
        );
    }
    h.push_str("</table>");
    geometry_section(&mut h, root, r);
    for (name, c) in &r.configurations {
        if c.centred.figures.is_empty() {
            continue;
        }
        let _ = write!(
            h,
            "<h3>{name}: pressure, tangential stress and frictional power density</h3><p>"
        );
        for f in &c.centred.figures {
            img(&mut h, f, 420);
        }
        h.push_str("</p>");
    }
    h.push_str("<h2>Permanent hunting (3 mm initial disturbance of the leading wheelset)</h2>");
    h.push_str(
        "<table><tr><th>configuration</th><th>lowest hunting speed of the sweep</th>\
         <th>nonlinear critical speed</th><th>runs (km/h: amplitude mm, frequency Hz)</th></tr>",
    );
    for (name, c) in &r.configurations {
        let runs: Vec<String> = c
            .hunting
            .speeds
            .iter()
            .map(|p| {
                format!(
                    "{:.0}{}: {} mm, {} Hz{}",
                    p.kmh,
                    if p.hunting { " hunts" } else { " decays" },
                    show(p.amplitude_mm, 2),
                    show(p.frequency_hz, 2),
                    if p.error.is_some() { " (failed)" } else { "" }
                )
            })
            .collect();
        let _ = write!(
            h,
            "<tr><td>{name}</td><td>{}</td><td>{}</td><td style=\"text-align:left\">{}</td></tr>",
            show(c.hunting.lowest_hunting_speed_kmh, 0).replace('–', "none") + " km/h",
            bracket_text(&c.hunting.critical_speed_kmh),
            runs.join("<br>")
        );
    }
    h.push_str("</table>");
    if have_portraits {
        h.push_str("<h3>Phase portraits of y<sub>ws</sub> (last half of each sweep run; Figure 13)</h3><p>");
        img(&mut h, &portraits, 1280);
        h.push_str("</p>");
    }
    if have_amplitudes {
        h.push_str("<h3>Limit-cycle amplitude against speed</h3><p>");
        img(&mut h, &amplitudes, 900);
        h.push_str("</p>");
    }
    shift_section(&mut h, root, r);
    h.push_str("</body></html>\n");
    let path = root.join("report.html");
    std::fs::write(&path, h)?;
    Ok(path)
}

/// The contact geometry at the end of centred running (Figure 8): per configuration the
/// leading left wheel's profile over its rail with the patch, and the vertical gap between the
/// profiles across the head, all configurations in one chart.
fn geometry_section(h: &mut String, root: &Path, r: &StudyResults) {
    let drawn: Vec<(&str, &super::profiles::ContactGeometry)> = r
        .configurations
        .iter()
        .filter_map(|(n, c)| Some((*n, c.centred.geometry.as_ref()?)))
        .collect();
    if drawn.is_empty() {
        return;
    }
    h.push_str(
        "<h3>Contact geometry at the end of centred running (leading left wheel; Figure 8)</h3>\
         <p>Track cross-section, lateral position from the rail's nominal centre line (positive to \
         the field side). The rail is moved by its recorded displacement and head roll, the wheel \
         placed by the wheelset's lateral position and roll with the rim section turned by its \
         elastic rotation (flexible wheelsets; the rim's elastic translation is not recorded) and \
         lowered onto the rail. The patch: the elements with pressure along its lateral axis.</p>\
         <table><tr><th>configuration</th><th>y<sub>ws</sub> (mm)</th><th>wheelset roll (mrad)</th>\
         <th>rim roll (mrad)</th><th>rail head roll (mrad)</th><th>contact point (mm)</th>\
         <th>patch from / to (mm)</th><th>contact angle (mrad)</th></tr>",
    );
    for (name, g) in &drawn {
        let _ = write!(
            h,
            "<tr><td>{name}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:+.2}</td>\
             <td>{:+.2} / {:+.2}</td><td>{:.2}</td></tr>",
            g.ws_y_mm,
            g.ws_roll_mrad,
            g.rim_roll_mrad,
            g.rail_roll_mrad,
            g.contact_position_mm,
            g.patch_extent_mm[0],
            g.patch_extent_mm[1],
            g.contact_angle_mrad
        );
    }
    h.push_str("</table>");
    let mut charts: Vec<Chart> = drawn
        .iter()
        .map(|(name, g)| {
            let [lo, hi] = g.patch_extent_mm;
            let patch: Vec<(f64, f64)> = g.rail.iter().copied().filter(|p| p.0 >= lo && p.0 <= hi).collect();
            let mut chart = Chart::new(format!("{name}: profiles and patch"), "y (mm)", "z (mm)")
                .with(Series::line("rail 60E1", g.rail.clone()).with_colour(5))
                .with(Series::line("wheel S1002", g.wheel.clone()).with_colour(0))
                .with(Series::points("patch", patch).with_colour(1));
            chart.equal_aspect = true;
            chart
        })
        .collect();
    let mut gap = Chart::new(
        "Vertical gap between the profiles across the head",
        "y (mm)",
        "gap (mm)",
    );
    for (k, (name, g)) in drawn.iter().enumerate() {
        let pts: Vec<(f64, f64)> = g.gap.iter().copied().filter(|p| p.1 <= 0.1).collect();
        gap = gap.with(Series::line(*name, pts).with_colour(k));
    }
    charts.push(gap);
    let fig = root.join("contact_geometry.png");
    if panels(&fig, &charts, 2, (620, 440)).is_ok() {
        h.push_str("<p>");
        img(h, &fig, 1240);
        h.push_str("</p>");
    }
}

/// Contact position and pressure against y_ws (Figure 14).
fn shift_section(h: &mut String, root: &Path, r: &StudyResults) {
    if r.contact_vs_shift.is_empty() {
        return;
    }
    h.push_str(
        "<h2>Contact position and pressure against y<sub>ws</sub> (Figure 14)</h2>\
         <p>Leading left wheel, quasi-static: rigid contact geometry at the shift (yaw 0), lowered \
         to the static wheel load, BEM on every patch.</p><table><tr><th>y<sub>ws</sub> (mm)</th>\
         <th>patches: position on the rail (mm), pmax (MPa), normal force (kN), contact angle (rad)</th></tr>",
    );
    let mut position = Vec::new();
    let mut pressure = Vec::new();
    for s in &r.contact_vs_shift {
        let cells: Vec<String> = s
            .patches
            .iter()
            .map(|p| {
                format!(
                    "{:+.1} mm, {:.0} MPa, {:.1} kN, {:.3} rad",
                    p.position_on_rail_mm, p.pmax_mpa, p.normal_force_kn, p.contact_angle_rad
                )
            })
            .collect();
        let text = match &s.error {
            Some(e) => esc(e),
            None => cells.join("<br>"),
        };
        let _ = write!(
            h,
            "<tr><td>{:.0}</td><td style=\"text-align:left\">{text}</td></tr>",
            s.y_ws_mm
        );
        for p in &s.patches {
            position.push((s.y_ws_mm, p.position_on_rail_mm));
            pressure.push((s.y_ws_mm, p.pmax_mpa));
        }
    }
    h.push_str("</table>");
    let fig = root.join("contact_vs_shift.png");
    let charts = [
        Chart::new(
            "Contact position on the rail head",
            "y_ws (mm)",
            "contact point from the rail centre line (mm)",
        )
        .with(Series::points("patches", position)),
        Chart::new("Largest pressure of each patch", "y_ws (mm)", "pmax (MPa)")
            .with(Series::points("patches", pressure)),
    ];
    if panels(&fig, &charts, 2, (600, 420)).is_ok() {
        h.push_str("<p>");
        img(h, &fig, 1200);
        h.push_str("</p>");
    }
    h.push_str("<p>");
    for s in &r.contact_vs_shift {
        for f in &s.figures {
            img(h, f, 300);
        }
    }
    h.push_str("</p>");
}

/// The table paper vs railcosim, with differences and their likely causes.
fn comparison(h: &mut String, r: &StudyResults) {
    let p = &r.paper;
    let cfg = |n: &str| r.configurations.get(n);
    h.push_str(
        "<h2>Paper vs railcosim</h2><table><tr><th>quantity</th><th>paper</th><th>railcosim</th>\
         <th>difference</th></tr>",
    );
    let mut row = |q: &str, paper: String, ours: String, diff: String| {
        let _ = write!(h, "<tr><td>{q}</td><td>{paper}</td><td>{ours}</td><td>{diff}</td></tr>");
    };
    for (name, want) in [("RR", p.rim_rail_angle_mrad.rr), ("FF", p.rim_rail_angle_mrad.ff)] {
        let ours = cfg(name).and_then(|c| c.centred.rim_rail_angle_mrad);
        row(
            &format!("rim–rail angle {name}, centred 200 km/h (mrad)"),
            format!("{want:.0}"),
            show(ours, 2),
            ours.map_or("not measured".into(), |v| format!("{:+.2} mrad", v - want)),
        );
    }
    for (name, want) in [
        ("RR", p.power_density_maxima_w_mm2.rr),
        ("FF", p.power_density_maxima_w_mm2.ff),
    ] {
        let ours = cfg(name).map(|c| c.centred.power_density_maxima_w_mm2.clone());
        let largest = ours.as_ref().and_then(|v| v.iter().copied().reduce(f64::max));
        row(
            &format!("P<sub>F</sub>/A maxima {name} (W/mm², left / right of the patch)"),
            format!("{:.0} / {:.0}", want[0], want[1]),
            ours.as_ref().map_or("not measured".into(), |v| list(v, 1)),
            largest.map_or("–".into(), |v| {
                format!("largest {:.0} % of the paper's", 100.0 * v / want[0].max(want[1]))
            }),
        );
    }
    for &v in &p.only_ff_hunts_kmh {
        let hunting: Vec<&str> = r
            .configurations
            .iter()
            .filter(|(_, c)| c.hunting.speeds.iter().any(|s| s.kmh == v && s.hunting))
            .map(|(n, _)| *n)
            .collect();
        let run = r
            .configurations
            .values()
            .any(|c| c.hunting.speeds.iter().any(|s| s.kmh == v));
        row(
            &format!("configurations hunting at {v:.0} km/h"),
            "FF only".into(),
            if run { names(&hunting) } else { "not run".into() },
            if !run {
                "–".into()
            } else if hunting == ["FF"] {
                "same".into()
            } else {
                "differs".into()
            },
        );
    }
    let [a, b] = p.rr_no_hunting_kmh;
    if let Some(rr) = cfg("RR") {
        let hunts: Vec<String> = rr
            .hunting
            .speeds
            .iter()
            .filter(|s| s.kmh >= a && s.kmh <= b && s.hunting)
            .map(|s| format!("{:.0}", s.kmh))
            .collect();
        row(
            &format!("RR hunting between {a:.0} and {b:.0} km/h"),
            "none".into(),
            if hunts.is_empty() {
                "none".into()
            } else {
                format!("at {} km/h", hunts.join(", "))
            },
            if hunts.is_empty() {
                "same".into()
            } else {
                "RR hunts where the paper's does not".into()
            },
        );
        let top = rr
            .hunting
            .speeds
            .iter()
            .filter(|s| s.hunting)
            .max_by(|x, y| x.kmh.total_cmp(&y.kmh));
        row(
            "RR flange impact: turning points of the phase portrait (mm)",
            format!("sharp bends at ±{:.0}", p.rr_sharp_bends_mm),
            top.map_or("no hunting".into(), |s| {
                format!("±{} at {:.0} km/h", show(s.amplitude_mm, 1), s.kmh)
            }),
            top.and_then(|s| s.amplitude_mm)
                .map_or("–".into(), |v| format!("{:+.1} mm", v - p.rr_sharp_bends_mm)),
        );
    }
    // The orderings of the nonlinear critical speeds against RR's, where both are bracketed.
    let rr_bracket = cfg("RR").map(|c| c.hunting.critical_speed_kmh);
    for name in ["FR", "RF", "FF"] {
        let Some(b) = cfg(name).map(|c| c.hunting.critical_speed_kmh) else {
            continue;
        };
        let order = match rr_bracket.map(|r| below(&b, &r)) {
            Some(Some(true)) => format!("{name} lower"),
            Some(Some(false)) if rr_bracket.is_some_and(|r| below(&r, &b) == Some(true)) => format!("{name} higher"),
            Some(Some(false)) => "brackets overlap".into(),
            _ => "not bracketed".into(),
        };
        row(
            &format!("nonlinear critical speed {name} vs RR"),
            format!("{name} lower (flexible configurations hunt at lower speeds)"),
            format!(
                "{name} {} / RR {}",
                bracket_text(&b),
                rr_bracket.map_or("not run".into(), |r| bracket_text(&r))
            ),
            if order == format!("{name} lower") {
                "same ordering".into()
            } else {
                order
            },
        );
    }
    // The hunting run of each with its largest lateral force: (kN, amplitude mm, km/h).
    let peak_run = |n: &str| {
        cfg(n).and_then(|c| {
            c.hunting
                .speeds
                .iter()
                .filter(|s| s.hunting)
                .filter_map(|s| Some((s.max_lateral_force_kn?, s.amplitude_mm, s.kmh)))
                .reduce(|a, b| if b.0 > a.0 { b } else { a })
        })
    };
    let (rr, ff) = (peak_run("RR").map(|r| r.0), peak_run("FF").map(|r| r.0));
    let cushion = match (peak_run("RR"), peak_run("FF")) {
        (Some((f_rr, Some(a_rr), v_rr)), Some((f_ff, Some(a_ff), v_ff))) if f_ff > f_rr => format!(
            "<p><b>Peak flange force.</b> FF's largest lateral force in hunting, {f_ff:.1} kN at \
             {v_ff:.0} km/h, is {:.0} % above RR's, {f_rr:.1} kN at {v_rr:.0} km/h: the \
             flexibilities do not cushion the impact here. The likely cause: they let the \
             wheelset swing further (FF's limit cycle {a_ff:.1} mm against RR's {a_rr:.1} mm), \
             and the larger swing meets the flange harder than the flexible rail head and rim \
             give way; at equal amplitude the configurations were not compared.</p>",
            100.0 * (f_ff / f_rr - 1.0)
        ),
        _ => String::new(),
    };
    row(
        "peak lateral (flange) force in hunting, RR vs FF (kN)",
        "FF lower: the flexibilities cushion the impact".into(),
        format!("RR {} / FF {}", show(rr, 1), show(ff, 1)),
        match (rr, ff) {
            (Some(rr), Some(ff)) => format!("FF {:+.0} % of RR", 100.0 * (ff / rr - 1.0)),
            _ => "–".into(),
        },
    );
    h.push_str("</table>");
    // RR's absolute critical speed, as this study measured it (it depends on the contact
    // model and the run length: FASTSIM in 3 s runs and the BEM in 10 s runs differ by
    // 17–30 km/h, docs/study.md).
    let rr_critical = match rr_bracket {
        Some(b @ [Some(_), Some(_)]) => format!(
            "our RR coach's nonlinear critical speed in this study is {}",
            bracket_text(&b)
        ),
        Some(b @ [None, Some(_)]) => {
            format!(
                "our RR coach already hunts at {}",
                bracket_text(&b).trim_start_matches("≤ ")
            )
        }
        _ => "our RR coach's critical speed was not bracketed in this study".into(),
    };
    let _ = write!(
        h,
        "<p><b>Why the figures differ.</b> (1) Vehicle parameters: ours are the Manchester \
         benchmark coach's, the paper's come from its references [1, 2]; absolute critical speeds \
         and hunting amplitudes differ for that reason alone ({rr_critical}, the paper's RR does \
         not hunt below 390 km/h), so the comparison is of orderings between configurations. \
         (2) Creepage state: our centred \
         runs roll freely (the creepages follow from the motion), the paper's patches have a \
         prescribed spin; the power density maxima scale with the slip. (3) Contact model: the \
         runs' contact model is in the settings above (FASTSIM's parabolic pressure on one \
         equivalent ellipse has no two pressure maxima). (4) Where FR hunts above RR: the wheel \
         load cambers the flexible wheel's rim (about 0.8 mrad, the rim–rail angles above), which \
         moves the centred contact toward the field side (Figure 8) and lowers the small-amplitude \
         equivalent conicity of S1002 on 60E1 1:40 (0.59 to 0.35 at 0.5 mm); a rigid coach on rails \
         inclined 0.8 mrad more also decays where RR hunts (docs/study.md). (5) Steps: FF's hunting runs take 5e-5 s, the others \
         1e-4 s. The rim section and the rail head, both light, meet in the stiff flange contact, \
         whose coupled mode (near 2 kHz) the explicit coupling resolves at 5e-5 s but not at \
         1e-4 s: at 400 km/h (FASTSIM, 3 s) the leading wheels' peak normal force is 446–459 kN \
         at 1e-4 s against 123–127 kN at 5e-5 s and at 2.5e-5 s, the limit cycle 13.16 against \
         13.39 mm (RR, FR and RF within 5 % at both steps).</p>",
    );
    h.push_str(&cushion);
}

/// Whether bracket `a` lies wholly at or below bracket `b` (None: either has an open end).
fn below(a: &super::hunting::Bracket, b: &super::hunting::Bracket) -> Option<bool> {
    match (a, b) {
        ([Some(_), Some(a_hi)], [Some(b_lo), Some(_)]) => Some(a_hi <= b_lo),
        _ => None,
    }
}

fn names(v: &[&str]) -> String {
    if v.is_empty() { "none".into() } else { v.join(", ") }
}

fn list(v: &[f64], digits: usize) -> String {
    if v.is_empty() {
        return "–".into();
    }
    v.iter()
        .map(|x| format!("{x:.digits$}"))
        .collect::<Vec<_>>()
        .join(" / ")
}

fn status(s: &str, e: &Option<String>) -> String {
    match e {
        Some(e) => format!("{} ({})", esc(s), esc(e)),
        None => esc(s),
    }
}

/// An embedded PNG.
fn img(h: &mut String, path: &Path, width: u32) {
    if let Ok(bytes) = std::fs::read(path) {
        let _ = write!(
            h,
            "<img width=\"{width}\" alt=\"{}\" src=\"data:image/png;base64,{}\"> ",
            esc(&path.display().to_string()),
            base64(&bytes)
        );
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::base64;

    #[test]
    fn base64_matches_the_rfc_examples() {
        // RFC 4648 §10.
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
