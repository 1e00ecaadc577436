//! Centred running at 200 km/h (Kaiser 2012 §3.1): the coach of one configuration settled on
//! straight track and run without disturbance; the leading wheel's patch at the end.
//!
//! The figures the paper compares are read from the run: the rim–rail angle (`results.
//! rim_rail_angle_mrad` of contact 0, where the vehicle model reports it), the largest contact
//! pressure, and the maxima of the frictional power density P_F/A = |τ| |s| across the patch.
//! A patch of S1002 on 60E1 1:40 can have two pressure maxima side by side (the paper's RR
//! case): the maxima across the patch are the local maxima, along the patch's lateral
//! coordinate y, of the largest value over x, counted where they reach a tenth of the largest.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::Study;
use super::config::Config;
use crate::contact_plot::PatchMap;

/// What one centred run gave (contact 0: the left wheel of the leading wheelset).
#[derive(Debug, Clone, Serialize)]
pub struct CentredResult {
    pub status: String,
    pub error: Option<String>,
    pub run_dir: String,
    pub rim_rail_angle_mrad: Option<f64>,
    pub max_power_density_w_mm2: Option<f64>,
    /// The maxima of P_F/A across the patch, in order of its lateral coordinate y, W/mm².
    pub power_density_maxima_w_mm2: Vec<f64>,
    /// Where they are: y in the contact frame, mm.
    pub power_density_maxima_y_mm: Vec<f64>,
    /// The pressure maxima across the patch, MPa, and their y, mm.
    pub pressure_maxima_mpa: Vec<f64>,
    pub pressure_maxima_y_mm: Vec<f64>,
    pub pmax_mpa: Option<f64>,
    pub normal_force_kn: Option<f64>,
    pub wall_time_s: f64,
    /// The leading left wheel's profile over its rail with the patch (Figure 8).
    pub geometry: Option<super::profiles::ContactGeometry>,
    /// Pressure, traction and power density maps of the patch (PNG), for the report.
    #[serde(skip)]
    pub figures: Vec<PathBuf>,
}

/// Runs centred running of `config` in `dir`.
pub fn run(study: &Study, config: Config, dir: &Path) -> anyhow::Result<CentredResult> {
    let mut sets = config.sets();
    sets.push(format!("run.duration={}", study.centred_duration_s));
    sets.push(format!("contact.model={}", study.centred_contact));
    let summary = study.execute("centred-200", &sets, dir)?;
    let results = &summary.results;
    let first = |key: &str| -> Option<f64> { results.get(key)?.as_array()?.first()?.as_f64() };
    let mut out = CentredResult {
        status: summary.status.clone(),
        error: summary.error.clone(),
        run_dir: dir.display().to_string(),
        rim_rail_angle_mrad: first("rim_rail_angle_mrad"),
        max_power_density_w_mm2: first("max_power_density_w_mm2"),
        power_density_maxima_w_mm2: Vec::new(),
        power_density_maxima_y_mm: Vec::new(),
        pressure_maxima_mpa: Vec::new(),
        pressure_maxima_y_mm: Vec::new(),
        pmax_mpa: first("max_pmax_mpa"),
        normal_force_kn: first("max_normal_force_n").map(|f| f * 1e-3),
        wall_time_s: summary.wall_time_s,
        geometry: super::profiles::read(dir),
        figures: ["pressure", "traction", "power"]
            .iter()
            .map(|k| dir.join("plots").join(format!("c0_{k}.png")))
            .filter(|p| p.exists())
            .collect(),
    };
    if let Some(map) = last_patch(dir, 0) {
        let (y, p) = lateral_maxima(&map, &map.pressure);
        out.pressure_maxima_y_mm = y;
        out.pressure_maxima_mpa = p.iter().map(|v| v * 1e-6).collect();
        let (y, w) = lateral_maxima(&map, &map.power_density);
        out.power_density_maxima_y_mm = y;
        out.power_density_maxima_w_mm2 = w.iter().map(|v| v * 1e-6).collect();
    }
    Ok(out)
}

/// The file of the first patch of `contact` at the last recorded step
/// (`distributions/c<i>-p0-n<step>.csv`).
pub fn last_patch_file(dir: &Path, contact: u32) -> Option<PathBuf> {
    let prefix = format!("c{contact}-p0-n");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("distributions"))
        .ok()?
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".csv"))
        })
        .collect();
    files.sort();
    files.pop()
}

/// The first patch of `contact` at the last recorded step.
fn last_patch(dir: &Path, contact: u32) -> Option<PatchMap> {
    PatchMap::from_csv(&std::fs::read_to_string(last_patch_file(dir, contact)?).ok()?)
}

/// Local maxima across the patch of `values` (per element): for each lateral column the
/// largest value over x, then the columns that exceed both neighbours (a plateau counts once,
/// at its middle), reach a tenth of the largest and stand out by their prominence — the drop
/// to the higher of the two lowest points that separate them from a higher value (or the
/// patch's edge) — of at least `PROMINENCE` of the largest (ripples of the element grid do
/// not count). Returns (y in mm, value), in order of y.
pub fn lateral_maxima(map: &PatchMap, values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    const PROMINENCE: f64 = 0.15;
    let g = map.grid;
    let column: Vec<f64> = (0..g.ny)
        .map(|iy| (0..g.nx).map(|ix| values[g.index(ix, iy)]).fold(0.0, f64::max))
        .collect();
    let top = column.iter().copied().fold(0.0, f64::max);
    let (mut ys, mut vs) = (Vec::new(), Vec::new());
    if !(top > 0.0) {
        return (ys, vs);
    }
    // The lowest value between `from` and the first value above `v` in direction `step`
    // (0 past the edge of the patch).
    let floor = |from: usize, v: f64, step: isize| -> f64 {
        let mut low = v;
        let mut i = from as isize + step;
        while i >= 0 && (i as usize) < g.ny {
            let c = column[i as usize];
            if c > v {
                return low;
            }
            low = low.min(c);
            i += step;
        }
        0.0
    };
    let mut iy = 0;
    while iy < g.ny {
        // The run of equal values starting at iy.
        let mut end = iy;
        while end + 1 < g.ny && column[end + 1] == column[iy] {
            end += 1;
        }
        let left = if iy == 0 { 0.0 } else { column[iy - 1] };
        let right = if end + 1 == g.ny { 0.0 } else { column[end + 1] };
        let v = column[iy];
        if v > left && v > right && v >= 0.1 * top {
            let prominence = v - floor(iy, v, -1).max(floor(end, v, 1));
            if prominence >= PROMINENCE * top {
                let mid = (iy + end) / 2;
                ys.push(g.centre(0, mid).1 * 1e3);
                vs.push(v);
            }
        }
        iy = end + 1;
    }
    (ys, vs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_contact::grid::Grid;
    use railcosim_contact::tangential::ElementState;

    #[test]
    fn two_humps_give_two_maxima_in_order_of_y() {
        let grid = Grid {
            nx: 3,
            ny: 9,
            dx: 1e-3,
            dy: 1e-3,
            x0: 0.0,
            y0: -4e-3,
        };
        // Columns: a large hump at y = -2 mm, a smaller one at +1.5 mm, a ripple at +4 mm
        // (below a tenth of the largest) and a shoulder at -4 mm (too little prominence).
        let col = [0.6, 0.5, 5.0, 1.0, 0.5, 2.0, 2.0, 0.3, 0.4];
        let mut v = vec![0.0; grid.len()];
        for iy in 0..9 {
            v[grid.index(1, iy)] = col[iy];
        }
        let map = PatchMap {
            grid,
            pressure: v.clone(),
            tx: vec![0.0; grid.len()],
            ty: vec![0.0; grid.len()],
            state: vec![ElementState::Exterior; grid.len()],
            power_density: v.clone(),
            parabolic_pressure: false,
        };
        let (y, m) = lateral_maxima(&map, &v);
        assert_eq!(m, [5.0, 2.0]);
        assert!((y[0] + 2.0).abs() < 1e-9 && (y[1] - 1.0).abs() < 1e-9, "{y:?}");
    }
}
