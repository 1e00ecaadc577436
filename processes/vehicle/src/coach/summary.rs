//! Summary figures of a coach run from its time-history table (`parts/vehicle.csv` columns, see
//! the `coach` module docs): static wheel loads, per-wheel maxima, and the limit-cycle amplitude
//! of the leading wheelset. SI, with the units named in the fields.

use railcosim_shared::output::Table;

/// Per-wheel figures, contact id order 0..7.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelSummary {
    /// Vertical force at t = 0, N.
    pub static_load_n: f64,
    pub max_normal_force_n: f64,
    pub max_lateral_force_n: f64,
    pub max_pmax_mpa: f64,
    pub max_power_density_w_mm2: f64,
    /// Fraction of the recorded steps with two patches (tread and flange).
    pub two_patch_fraction: f64,
}

/// Figures of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub wheels: Vec<WheelSummary>,
    /// Half peak-to-peak of ws1.y over the last `window_s` seconds, m.
    pub limit_cycle_amplitude_m: f64,
    /// The same over the window before it (as long as the run allows), m.
    pub previous_amplitude_m: f64,
    /// Whether the motion persists: amplitude above `hunting_threshold_m` (default 0.5 mm)
    /// and not shrinking (at least 0.9 of the previous window's, the rule of `railcosim sweep`).
    pub hunting: bool,
    /// Dominant frequency of ws1.y over the window (zero crossings about the window's mean), Hz.
    pub frequency_hz: f64,
    /// Periods of that frequency inside the window: a frequency from fewer than two is no
    /// frequency of the motion.
    pub periods: f64,
    pub window_s: f64,
    /// The hunting threshold the summary was made with, m.
    pub threshold_m: f64,
}

impl RunSummary {
    /// "hunting" (persisting above the threshold), "decaying" (above it but shrinking: the run
    /// ended before the motion settled) or "decays" (below it).
    pub fn motion(&self) -> &'static str {
        if self.hunting {
            "hunting"
        } else if self.limit_cycle_amplitude_m > self.threshold_m {
            "decaying"
        } else {
            "decays"
        }
    }
}

/// Computes the summary; None when a needed column is missing or the table is empty.
pub fn summarise(table: &Table, window_s: f64, hunting_threshold_m: f64) -> Option<RunSummary> {
    let t = table.series("t")?;
    let y = table.series("ws1.y")?;
    let t_end = *t.last()?;
    let start = t.iter().position(|&x| x >= t_end - window_s).unwrap_or(0);
    let before = t.iter().position(|&x| x >= t_end - 2.0 * window_s).unwrap_or(0);
    let half_range = |v: &[f64]| {
        let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
        (0.5 * (max - min), 0.5 * (max + min))
    };
    let tail = &y[start..];
    let (amplitude, mean) = half_range(tail);
    let previous = if before < start {
        half_range(&y[before..=start]).0
    } else {
        amplitude
    };
    let crossings = tail
        .windows(2)
        .filter(|w| (w[0] - mean).signum() != (w[1] - mean).signum())
        .count();
    let span = t_end - t[start];
    let frequency_hz = if span > 0.0 {
        crossings as f64 / (2.0 * span)
    } else {
        0.0
    };
    let mut wheels = Vec::with_capacity(8);
    for i in 0..8 {
        let col = |name: &str| table.series(&format!("c{i}.{name}"));
        let absmax = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let fz = col("fz")?;
        let np = col("n_patches")?;
        wheels.push(WheelSummary {
            static_load_n: *fz.first()?,
            max_normal_force_n: absmax(&col("fn")?),
            max_lateral_force_n: absmax(&col("fy")?),
            max_pmax_mpa: absmax(&col("pmax_mpa")?),
            max_power_density_w_mm2: absmax(&col("max_power_density_w_mm2")?),
            two_patch_fraction: np.iter().filter(|&&n| n >= 2.0).count() as f64 / np.len().max(1) as f64,
        });
    }
    Some(RunSummary {
        wheels,
        limit_cycle_amplitude_m: amplitude,
        previous_amplitude_m: previous,
        hunting: amplitude > hunting_threshold_m && amplitude >= 0.9 * previous,
        frequency_hz,
        periods: crossings as f64 / 2.0,
        window_s,
        threshold_m: hunting_threshold_m,
    })
}

/// Per wheel (contact id order), the mean over the last `window_s` seconds of the angle in the
/// cross-sectional plane between the rim section at the contact and the rail head section,
/// rad: α = atan(cant) + s (θ_rail − θ_rim), s = +1 left, −1 right, θ_rim = `c{i}.rim_roll`
/// (wheelset roll + elastic rim rotation), θ_rail the roll of the rail head section under the
/// wheel: `rail{i}.roll` of the flexible track (head roll at the contact incl. the section's
/// distortion, measured from the static deflection), `tb{j}.roll` of a rigid track (0 if the
/// track records none). A rigid centred wheelset on 1:40 rails gives atan(1/40) = 25.0 mrad on
/// both sides; the static camber of a flexible wheelset (top outward) adds to it. None when the
/// vehicle recorded no rim roll.
pub fn rim_rail_angles(table: &Table, window_s: f64, cant: f64) -> Option<Vec<f64>> {
    let t = table.series("t")?;
    let t_end = *t.last()?;
    let start = t.iter().position(|&x| x >= t_end - window_s).unwrap_or(0);
    let mut out = Vec::with_capacity(8);
    for i in 0..8 {
        let rim = table.series(&format!("c{i}.rim_roll"))?;
        let rail = table
            .series(&format!("rail{i}.roll"))
            .or_else(|| table.series(&format!("tb{}.roll", i / 2 + 1)));
        let side = if i % 2 == 0 { 1.0 } else { -1.0 };
        let n = (rim.len() - start.min(rim.len())).max(1) as f64;
        let mean = (start..rim.len())
            .map(|k| side * (rail.as_ref().map_or(0.0, |r| r.get(k).copied().unwrap_or(0.0)) - rim[k]))
            .sum::<f64>()
            / n;
        out.push(cant.atan() + mean);
    }
    Some(out)
}
