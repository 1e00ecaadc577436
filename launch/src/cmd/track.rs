//! CLI of the flexible track: `railcosim track rail-modes` (the 60E1 section and its 2.5-D
//! modes). Frequencies in Hz, section properties in cm² / cm⁴ where the field says so, SI
//! otherwise. Computed ring modes are cached (bincode) in `crate::cache::cache_dir()`: `$RAILCOSIM_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/railcosim`, else `~/.cache/railcosim`.

// `!(a > b)` is meant: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use railcosim_track::flexible::{At, Loading, RingTrack, TrackParams};
use railcosim_track::rail_modes::{self, ModesParams, Phases, RailModes, SectionMode, cache};
use railcosim_track::rail_section::properties::{AREA_60E1, IY_60E1, IZ_60E1};
use serde_json::{Value, json};

use crate::plot::{Chart, Series, panels};

#[cfg(not(test))]
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

#[derive(Debug, Subcommand)]
pub enum TrackCmd {
    /// The 60E1 cross-section and its rail modes by 2.5-D finite elements.
    RailModes(RailModesArgs),
    /// Static deflection of the flexible track under a wheelset (both rails loaded).
    Static(StaticArgs),
    /// Receptance of the flexible track (both rails loaded at the same x).
    Frf(FrfArgs),
}

pub fn dispatch(cmd: &TrackCmd) -> anyhow::Result<()> {
    match cmd {
        TrackCmd::RailModes(a) => rail_modes_cmd(a),
        TrackCmd::Static(a) => static_cmd(a),
        TrackCmd::Frf(a) => frf_cmd(a),
    }
}

/// The section mesh and the output format, common to the track commands.
#[derive(Debug, Args)]
pub struct MeshAndOutput {
    /// Target element size of the section mesh, mm (3 to 40)
    #[arg(long, default_value_t = 10.0)]
    pub mesh_mm: f64,
    /// Print the results as JSON on stdout instead of the summary
    #[arg(long)]
    pub json: bool,
}

impl MeshAndOutput {
    /// The target element size in m, refused outside 3 to 40 mm.
    fn mesh_size(&self) -> anyhow::Result<f64> {
        let mm = self.mesh_mm;
        if !(3.0..=40.0).contains(&mm) {
            bail!("--mesh-mm {mm} is out of range (expected 3 to 40 mm)");
        }
        Ok(mm * 1e-3)
    }
}

/// `railcosim track static [--load N] [--at above|between] [--json]`
#[derive(Debug, Args)]
pub struct StaticArgs {
    /// Vertical load on each rail, N (downward)
    #[arg(long, default_value_t = 100e3)]
    pub load: f64,
    /// Load above a sleeper or between two
    #[arg(long, default_value = "above", value_parser = ["above", "between"])]
    pub at: String,
    /// Sleepers on the ring
    #[arg(long, default_value_t = 128)]
    pub sleepers: usize,
    #[command(flatten)]
    pub out: MeshAndOutput,
}

/// `railcosim track frf [--sleepers N|all] [--at above|between] [--direction vertical|lateral]
/// [--fmin HZ] [--fmax HZ] [--points N] [--json] [--plot DIR]`
#[derive(Debug, Args)]
pub struct FrfArgs {
    /// Sleepers on the ring (16 to 1024), or `all` for 16, 32, 64 and 128
    #[arg(long, default_value = "128")]
    pub sleepers: String,
    /// Load above a sleeper or between two
    #[arg(long, default_value = "between", value_parser = ["above", "between"])]
    pub at: String,
    /// vertical: both rails pushed down in phase; lateral: both pushed the same way (antimetric)
    #[arg(long, default_value = "vertical", value_parser = ["vertical", "lateral"])]
    pub direction: String,
    /// Lowest frequency, Hz
    #[arg(long, default_value_t = 20.0)]
    pub fmin: f64,
    /// Highest frequency, Hz
    #[arg(long, default_value_t = 2000.0)]
    pub fmax: f64,
    /// Number of frequencies (logarithmically spaced)
    #[arg(long, default_value_t = 200)]
    pub points: usize,
    #[command(flatten)]
    pub out: MeshAndOutput,
    /// Draw the receptance (PNG and SVG) into this directory
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

fn parse_at(s: &str) -> At {
    if s == "above" {
        At::AboveSleeper
    } else {
        At::BetweenSleepers
    }
}

/// The flexible track of `sleepers` with its modes (3 kHz) from the cache.
/// `mesh_size` is the section mesh's target element size, m.
pub(crate) fn ring_track(sleepers: usize, mesh_size: f64) -> anyhow::Result<(RingTrack, rail_modes::SectionModel)> {
    if !(16..=1024).contains(&sleepers) {
        bail!("--sleepers {sleepers} is out of range (expected 16 to 1024)");
    }
    let params = ModesParams {
        mesh_size,
        sleepers,
        ..Default::default()
    };
    let model = params.section()?;
    let (modes, _) = cache::load_or_compute(&crate::cache::cache_dir(), &model, &params)?;
    let track = RingTrack::new(
        &model,
        &modes,
        TrackParams {
            sleepers,
            ..Default::default()
        },
    )?;
    Ok((track, model))
}

pub fn static_cmd(a: &StaticArgs) -> anyhow::Result<()> {
    if !(a.load > 0.0 && a.load <= 1e6) {
        bail!("--load {} N is out of range (expected > 0 and <= 1e6 N)", a.load);
    }
    let (track, model) = ring_track(a.sleepers, a.out.mesh_size()?)?;
    let at = parse_at(&a.at);
    let s = track.statics(a.load, at);
    let lateral = track.static_lateral(a.load, at);
    // The Winkler beam of crate::rigid (pad in series with half the ballast, smeared).
    let p = track.params;
    let ks = 1.0 / (1.0 / p.pad_kz + 2.0 / p.ballast_k);
    let kf = ks / p.spacing;
    let beta = (kf / (4.0 * model.material.e * model.props.iy)).powf(0.25);
    let w_beam = a.load * beta / (2.0 * kf);
    let out = json!({
        "load_n": a.load,
        "at": a.at,
        "sleepers": a.sleepers,
        "deflection_m": s.deflection,
        "sleeper_deflection_m": s.sleeper_deflection,
        "rail_roll_rad": s.rail_roll,
        "stiffness_n_per_m": a.load / s.deflection,
        "winkler_deflection_m": w_beam,
        "lateral_deflection_m": lateral,
        "lateral_stiffness_n_per_m": a.load / lateral,
    });
    if a.out.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "Flexible track, {} sleepers, {:.0} kN on each rail {}:",
        a.sleepers,
        a.load / 1e3,
        if at == At::AboveSleeper {
            "above a sleeper"
        } else {
            "between sleepers"
        }
    );
    println!(
        "  rail head deflection {:.3} mm (stiffness {:.1} MN/m per rail; Winkler beam {:.3} mm)",
        s.deflection * 1e3,
        a.load / s.deflection / 1e6,
        w_beam * 1e3
    );
    println!(
        "  sleeper deflection {:.3} mm, rail roll {:.3} mrad",
        s.sleeper_deflection * 1e3,
        s.rail_roll * 1e3
    );
    println!(
        "  the same load laterally (both heads the same way): {:.3} mm ({:.1} MN/m per rail)",
        lateral * 1e3,
        a.load / lateral / 1e6
    );
    Ok(())
}

pub fn frf_cmd(a: &FrfArgs) -> anyhow::Result<()> {
    let counts: Vec<usize> = if a.sleepers == "all" {
        vec![16, 32, 64, 128]
    } else {
        vec![
            a.sleepers
                .parse()
                .with_context(|| format!("--sleepers {}: expected a count (16 to 1024) or `all`", a.sleepers))?,
        ]
    };
    if !(a.fmin > 0.0 && a.fmax > a.fmin && a.fmax <= 3000.0) {
        bail!(
            "--fmin {} / --fmax {} Hz are out of range (expected 0 < fmin < fmax <= 3000 Hz, the kept modes' range)",
            a.fmin,
            a.fmax
        );
    }
    if !(2..=5000).contains(&a.points) {
        bail!("--points {} is out of range (expected 2 to 5000)", a.points);
    }
    let at = parse_at(&a.at);
    let loading = if a.direction == "lateral" {
        Loading::Lateral
    } else {
        Loading::Vertical
    };
    let freqs: Vec<f64> = (0..a.points)
        .map(|i| a.fmin * (a.fmax / a.fmin).powf(i as f64 / (a.points - 1) as f64))
        .collect();
    let mut results = vec![];
    for &n in &counts {
        let (track, _) = ring_track(n, a.out.mesh_size()?)?;
        let h: Vec<_> = freqs.iter().map(|&f| track.receptance(loading, at, f)).collect();
        results.push((n, h));
    }
    if let Some(dir) = &a.plot {
        let mut c = Chart::new(
            format!("Receptance, {} load {} sleepers", a.direction, a.at),
            "frequency (Hz)",
            "log10 receptance (m/N)",
        );
        for (n, h) in &results {
            let pts = freqs.iter().zip(h).map(|(f, v)| (*f, v.norm().log10())).collect();
            c = c.with(Series::line(format!("{n} sleepers"), pts));
        }
        for ext in ["png", "svg"] {
            crate::plot::line_chart(&dir.join(format!("frf_{}_{}.{ext}", a.direction, a.at)), &c)?;
        }
    }
    if a.out.json {
        let mut arr = vec![];
        for (n, h) in &results {
            arr.push(json!({
                "sleepers": n,
                "frequency_hz": freqs,
                "receptance_m_per_n": h.iter().map(|v| v.norm()).collect::<Vec<_>>(),
                "phase_rad": h.iter().map(|v| v.arg()).collect::<Vec<_>>(),
            }));
        }
        let out = if arr.len() == 1 {
            let mut o = arr.remove(0);
            o["direction"] = json!(a.direction);
            o["at"] = json!(a.at);
            o
        } else {
            json!({ "direction": a.direction, "at": a.at, "rings": arr })
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    for (n, h) in &results {
        let (imax, vmax) = h
            .iter()
            .enumerate()
            .map(|(i, v)| (i, v.norm()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        println!(
            "{} receptance, {} sleepers, load {}: {:.3e} m/N at {:.0} Hz, largest {:.3e} m/N at {:.0} Hz",
            a.direction,
            n,
            a.at,
            h[0].norm(),
            freqs[0],
            vmax,
            freqs[imax]
        );
    }
    if let Some(dir) = &a.plot {
        println!(
            "Plot: {}",
            dir.join(format!("frf_{}_{}.png", a.direction, a.at)).display()
        );
    }
    Ok(())
}

/// `railcosim track rail-modes [--wavelength M] [--max-freq HZ] [--json] [--plot DIR]`
#[derive(Debug, Args)]
pub struct RailModesArgs {
    /// Modes of this one wavelength (m); without it, the modes of the whole ring
    #[arg(long)]
    pub wavelength: Option<f64>,
    /// Highest kept frequency, Hz
    #[arg(long, default_value_t = 3000.0)]
    pub max_freq: f64,
    /// Sleepers on the ring (ring length = sleepers × 0.6 m)
    #[arg(long, default_value_t = 128)]
    pub sleepers: usize,
    #[command(flatten)]
    pub out: MeshAndOutput,
    /// Draw the mode shapes (PNG and SVG) into this directory (default wavelength 2.4 m)
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

fn mode_json(m: &SectionMode) -> Value {
    let f = m.fractions;
    json!({
        "frequency_hz": m.omega / (2.0 * std::f64::consts::PI),
        "vertical": f.vertical,
        "lateral": f.lateral,
        "axial": f.axial,
        "roll": f.roll,
        "distortion": f.distortion,
    })
}

/// The dominant family of a mode, for the summary.
fn family(m: &SectionMode) -> &'static str {
    let f = m.fractions;
    let v = [
        (f.vertical, "vertical"),
        (f.lateral, "lateral"),
        (f.axial, "axial"),
        (f.roll, "roll"),
        (f.distortion, "distortion"),
    ];
    v.iter().max_by(|a, b| a.0.total_cmp(&b.0)).map(|x| x.1).unwrap_or("")
}

pub fn rail_modes_cmd(a: &RailModesArgs) -> anyhow::Result<()> {
    if !(a.max_freq >= 10.0 && a.max_freq <= 10000.0) {
        bail!("--max-freq {} Hz is out of range (expected 10 to 10000 Hz)", a.max_freq);
    }
    let mesh_size = a.out.mesh_size()?;
    if let Some(w) = a.wavelength
        && !(w > 0.05 && w <= 1000.0)
    {
        bail!("--wavelength {w} m is out of range (expected 0.05 to 1000 m)");
    }
    let params = ModesParams {
        mesh_size,
        sleepers: a.sleepers,
        max_freq: a.max_freq,
        ..Default::default()
    };
    params.validate().context("track rail-modes")?;
    let model = params.section().context("meshing the 60E1 section")?;
    let p = model.props;
    let j = railcosim_track::rail_section::torsion::torsion_constant(&model.mesh);
    let section = json!({
        "area_cm2": p.area * 1e4,
        "iy_cm4": p.iy * 1e8,
        "iz_cm4": p.iz * 1e8,
        "centroid_height_mm": p.centroid[1] * 1e3,
        "torsion_constant_cm4": j * 1e8,
        "nodes": model.mesh.nodes.len(),
        "elements": model.mesh.elements.len(),
    });
    let t0 = Instant::now();
    let mut out = json!({ "section": section });
    let mut listed: Vec<(Option<usize>, f64, &SectionMode)> = vec![];
    let ring: Option<(RailModes, bool)>;
    let single: Vec<SectionMode> = match a.wavelength {
        Some(w) => rail_modes::modes_at_wavelength(&model, w, a.max_freq)?,
        None => vec![],
    };
    if let Some(w) = a.wavelength {
        for m in &single {
            listed.push((None, w, m));
        }
        ring = None;
        out["wavelength_m"] = json!(w);
        out["modes"] = Value::Array(single.iter().map(mode_json).collect());
    } else {
        let dir = crate::cache::cache_dir();
        let (modes, cached) = cache::load_or_compute(&dir, &model, &params)?;
        ring = Some((modes, cached));
        let (modes, _) = ring.as_ref().map(|(m, c)| (m, *c)).unwrap_or_else(|| unreachable!());
        let mut arr = vec![];
        for w in &modes.waves {
            let wl = if w.c == 0 {
                f64::INFINITY
            } else {
                modes.ring_length / w.c as f64
            };
            for m in &w.modes {
                let mut v = mode_json(m);
                v["c"] = json!(w.c);
                v["wavenumber_rad_per_m"] = json!(w.kappa);
                v["phases"] = json!(match m.phases {
                    Phases::Both => "both",
                    Phases::InPlane => "in-plane",
                    Phases::Axial => "axial",
                });
                arr.push(v);
                listed.push((Some(w.c), wl, m));
            }
        }
        out["ring"] = json!({
            "sleepers": params.sleepers,
            "ring_length_m": modes.ring_length,
            "wavenumbers": modes.waves.len(),
            "highest_c": modes.waves.last().map(|w| w.c),
            "coordinates": modes.coordinates(),
            "max_freq_hz": modes.max_freq,
            "from_cache": cached,
        });
        out["modes"] = Value::Array(arr);
    }
    let elapsed = t0.elapsed();
    if let Some(dir) = &a.plot {
        plot_shapes(dir, &model, a.wavelength.unwrap_or(2.4), a.max_freq)?;
    }
    if a.out.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("60E1 section (EN 13674-1 outline, six-node triangles):");
    println!(
        "  area {:.2} cm² (standard 76.70, {:+.2} %), I_y {:.1} cm⁴ (3038.3, {:+.2} %), I_z {:.1} cm⁴ (512.3, {:+.2} %)",
        p.area * 1e4,
        (p.area / AREA_60E1 - 1.0) * 100.0,
        p.iy * 1e8,
        (p.iy / IY_60E1 - 1.0) * 100.0,
        p.iz * 1e8,
        (p.iz / IZ_60E1 - 1.0) * 100.0
    );
    println!(
        "  centroid {:.1} mm above the foot, torsion constant {:.1} cm⁴; {} nodes, {} elements",
        p.centroid[1] * 1e3,
        j * 1e8,
        model.mesh.nodes.len(),
        model.mesh.elements.len()
    );
    if let Some((modes, cached)) = &ring {
        println!(
            "Ring of {} sleepers ({:.1} m): {} wavenumbers (c = 0..{}), {} modes, {} modal coordinates up to {:.0} Hz ({} in {:.1} s)",
            params.sleepers,
            modes.ring_length,
            modes.waves.len(),
            modes.waves.last().map(|w| w.c).unwrap_or(0),
            listed.len(),
            modes.coordinates(),
            modes.max_freq,
            if *cached { "from the cache" } else { "computed" },
            elapsed.as_secs_f64()
        );
        println!("  lowest modes per branch at the shortest kept wavelengths:");
        for (c, wl, m) in listed.iter().rev().take(6) {
            println!(
                "  c {:>4}  λ {:>7.3} m  {:>7.1} Hz  {}",
                c.unwrap_or(0),
                wl,
                m.omega / (2.0 * std::f64::consts::PI),
                family(m)
            );
        }
    } else {
        println!(
            "Modes at wavelength {:.3} m up to {:.0} Hz:",
            a.wavelength.unwrap_or(0.0),
            a.max_freq
        );
        println!(
            "  {:>8}  {:>6} {:>6} {:>6} {:>6} {:>6}  family",
            "f Hz", "vert", "lat", "axial", "roll", "dist"
        );
        for (_, _, m) in &listed {
            let f = m.fractions;
            println!(
                "  {:>8.1}  {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3}  {}",
                m.omega / (2.0 * std::f64::consts::PI),
                f.vertical,
                f.lateral,
                f.axial,
                f.roll,
                f.distortion,
                family(m)
            );
        }
    }
    if let Some(dir) = &a.plot {
        println!("Plots: {}", dir.join("rail_modes.png").display());
    }
    Ok(())
}

/// Mode shapes like Kaiser 2012's Figure 5: the undeformed and the deformed outline of each
/// mode at one wavelength (in-plane displacements V, W scaled to 15 mm at the largest).
fn plot_shapes(
    dir: &std::path::Path,
    model: &rail_modes::SectionModel,
    wavelength: f64,
    max_freq: f64,
) -> anyhow::Result<()> {
    let modes = rail_modes::modes_at_wavelength(model, wavelength, max_freq)?;
    let outline = railcosim_track::rail_section::Outline::rail_60e1().closed();
    let mut charts = vec![];
    for m in &modes {
        let def = rail_modes::shape::deformed_outline(model, &m.shape, &outline, 0.015);
        let mm = |v: &[[f64; 2]]| v.iter().map(|p| (p[0] * 1e3, p[1] * 1e3)).collect::<Vec<_>>();
        let mut c = Chart::new(
            format!("{:.0} Hz ({})", m.omega / (2.0 * std::f64::consts::PI), family(m)),
            "y (mm)",
            "z (mm)",
        )
        .with(Series::line("undeformed", mm(&outline)).with_colour(7))
        .with(Series::line("mode", mm(&def)).with_colour(0));
        c.equal_aspect = true;
        charts.push(c);
    }
    if charts.is_empty() {
        bail!("no mode below {max_freq} Hz at wavelength {wavelength} m");
    }
    for ext in ["png", "svg"] {
        panels(&dir.join(format!("rail_modes.{ext}")), &charts, 4, (360, 420))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_max_freq_is_refused_naming_the_option() {
        let a = RailModesArgs {
            wavelength: Some(2.4),
            max_freq: 1e6,
            sleepers: 16,
            out: MeshAndOutput {
                mesh_mm: 20.0,
                json: true,
            },
            plot: None,
        };
        let e = rail_modes_cmd(&a).unwrap_err().to_string();
        assert!(e.contains("--max-freq"), "{e}");
    }
}
