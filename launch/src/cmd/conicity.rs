//! `railcosim conicity`: equivalent conicity after EN 15302 and the rolling radius difference.

use std::path::PathBuf;

use anyhow::bail;
use clap::Args;
use railcosim_contact::conicity::{DeltaRTable, equivalent_conicity, klingel_constants};
use serde_json::{Value, json};

use crate::plot::{Chart, Series, line_chart};

use super::contact::geometry::*;

/// `railcosim conicity ...`
#[derive(Debug, Args)]
pub struct ConicityArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    /// Amplitude of the kinematic oscillation, mm (EN 15302 reference: 3 mm)
    #[arg(long, default_value_t = 3.0)]
    pub amplitude: f64,
    /// Step of the Δr table used for the integration, mm
    #[arg(long, default_value_t = 0.05)]
    pub step: f64,
    /// Take the Δr function from this file (two columns: y mm, Δr mm, at increasing y, e.g.
    /// a measurement) instead of computing it from the profiles
    #[arg(long)]
    pub delta_r: Option<PathBuf>,
    /// Write PNG and SVG plots into this directory
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Prints (or writes as JSON) the equivalent conicity and the Δr table; returns tan γe at
/// `--amplitude`.
pub fn conicity(args: &ConicityArgs) -> anyhow::Result<f64> {
    let g = build_geometry(&args.track)?;
    if !(args.step > 0.0 && args.step <= 1.0) {
        bail!("--step must be in (0, 1] mm");
    }
    if !(args.amplitude > 0.0 && args.amplitude <= 10.0) {
        bail!("--amplitude must be in (0, 10] mm");
    }
    let amps: Vec<f64> = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let mut limits = Vec::new();
    let table = match &args.delta_r {
        Some(path) => DeltaRTable::read(path)?,
        None => {
            // Δr table out to 2 mm beyond the largest amplitude (the opposite turning point of
            // an asymmetric Δr can lie beyond it); stop outward at the first shift without
            // contact.
            let y_max = (args.amplitude.max(6.0) + 2.0) * 1e-3;
            let step = args.step * 1e-3;
            let n = (y_max / step).round() as i64;
            let mut neg = Vec::new();
            let mut pos = Vec::new();
            for (dir, out) in [(-1i64, &mut neg), (1i64, &mut pos)] {
                for i in 0..=n {
                    let y = (dir * i) as f64 * step;
                    match g.solve(y, 0.0) {
                        Ok(c) => out.push((y, c.delta_r)),
                        Err(e) => {
                            limits.push(e.to_string());
                            break;
                        }
                    }
                }
            }
            neg.reverse();
            neg.pop();
            let all: Vec<(f64, f64)> = neg.into_iter().chain(pos).collect();
            DeltaRTable {
                y: all.iter().map(|p| p.0).collect(),
                delta_r: all.iter().map(|p| p.1).collect(),
            }
        }
    };
    let all: Vec<(f64, f64)> = table.y.iter().copied().zip(table.delta_r.iter().copied()).collect();
    let source = match &args.delta_r {
        Some(p) => format!("Δr from {}", p.display()),
        None => format!("{} on {} 1:{:.0}", g.wheel.name, g.rail.name, 1.0 / g.track.cant),
    };
    let (e0, r0) = klingel_constants(&g);
    let at = |a: f64| equivalent_conicity(&table, a * 1e-3, e0, r0);
    let main = at(args.amplitude);
    let per_amp: Vec<Value> = amps
        .iter()
        .map(|&a| match at(a) {
            Ok(v) => json!({ "amplitude_mm": a, "tan_gamma_e": round(v, 6) }),
            Err(e) => json!({ "amplitude_mm": a, "error": e.to_string() }),
        })
        .collect();
    if let Some(dir) = &args.plot {
        let c = Chart::new(format!("Δr(y), {source}"), "y (mm)", "Δr (mm)").with(Series::line(
            "Δr",
            all.iter().map(|&(y, d)| (y * 1e3, d * 1e3)).collect(),
        ));
        let ce = Chart::new("Equivalent conicity (EN 15302)", "amplitude (mm)", "tan γe").with(Series::line_points(
            "tan γe",
            amps.iter().filter_map(|&a| at(a).ok().map(|v| (a, v))).collect(),
        ));
        for ext in ["png", "svg"] {
            line_chart(&dir.join(format!("conicity_delta_r.{ext}")), &c)?;
            line_chart(&dir.join(format!("conicity_amplitude.{ext}")), &ce)?;
        }
    }
    if args.json {
        let mut out = json!({
            "track": track_json(&g), "method": "EN 15302, integration of Klingel's equation",
            "delta_r_source": source,
            "e0_mm": round(e0 * 1e3, 9), "r0_mm": round(r0 * 1e3, 9), "amplitude_mm": args.amplitude,
            "conicity": per_amp,
            "delta_r_table": all.iter().map(|&(y, d)| json!({"y_mm": round(y * 1e3, 9), "delta_r_mm": round(d * 1e3, 9)})).collect::<Vec<_>>(),
            "table_limits": limits,
        });
        match &main {
            Ok(v) => out["equivalent_conicity"] = json!(round(*v, 6)),
            Err(e) => out["error"] = json!(e.to_string()),
        }
        println!("{}", serde_json::to_string_pretty(&out)?);
        return main.map_err(Into::into);
    }
    if args.delta_r.is_some() {
        println!(
            "{source} (r0 {:.1} mm, e0 {:.1} mm; tan γe does not depend on them)",
            r0 * 1e3,
            e0 * 1e3
        );
    } else {
        println!(
            "{}",
            pair_line(&g, &format!("r0 {:.1} mm, e0 {:.1} mm", r0 * 1e3, e0 * 1e3))
        );
    }
    match &main {
        Ok(v) => println!(
            "equivalent conicity (EN 15302) at {} mm: tan γe = {:.4}",
            args.amplitude, v
        ),
        Err(e) => println!("equivalent conicity at {} mm: {e}", args.amplitude),
    }
    for a in &amps {
        match at(*a) {
            Ok(v) => println!("  amplitude {a:.0} mm: {v:.4}"),
            Err(e) => println!("  amplitude {a:.0} mm: {e}"),
        }
    }
    for l in &limits {
        println!("  Δr table ends: {l}");
    }
    println!("{:>8} {:>12}", "y_mm", "delta_r_mm");
    let every = ((0.5 / args.step).round() as usize).max(1);
    for (k, (y, d)) in all.iter().enumerate() {
        if k % every == 0 || k + 1 == all.len() {
            println!("{:>8.2} {:>12.5}", y * 1e3, d * 1e3);
        }
    }
    main.map_err(Into::into)
}
