//! Maps of one contact patch (PNG and SVG), like Kaiser 2012 Figs. 9–11: pressure (MPa),
//! tangential traction (arrows τ = (τx, τy) per element, subsampled and scaled, over the faded
//! pressure and the contact outline), adhesion/slip/exterior areas and frictional power
//! density (W/mm²), in the contact frame (x along the direction of travel, y lateral, mm;
//! particles enter at the leading edge, x > 0). Any patch solution — BEM
//! ([`PatchSolution`]), FASTSIM ([`FastsimSolution`], resampled on a uniform grid), or the
//! wheel–rail model's published [`Distribution`] — is first turned into a [`PatchMap`]. Text
//! uses DejaVu Sans embedded from the `dejavu` crate, so no system font library is needed.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use railcosim_contact::bem::PatchSolution;
use railcosim_contact::fastsim::FastsimSolution;
use railcosim_contact::grid::Grid;
use railcosim_contact::tangential::ElementState;
use railcosim_shared::Distribution;

use crate::plot::{AxisFormat, MAX_TICKS, draw_axes, ticks};

/// Colour of the traction arrows of elements in slip (adhesion: black).
const SLIP_ARROW: RGBColor = RGBColor(200, 40, 0);

/// A patch on a uniform grid: element (ix, iy) has its centre at (x0 + ix dx, y0 + iy dy), m;
/// per element (row-major, iy nx + ix) pressure, traction (Pa), state and power density (W/m²).
#[derive(Debug, Clone, PartialEq)]
pub struct PatchMap {
    pub grid: Grid,
    pub pressure: Vec<f64>,
    pub tx: Vec<f64>,
    pub ty: Vec<f64>,
    pub state: Vec<ElementState>,
    pub power_density: Vec<f64>,
    /// The pressure is FASTSIM's parabolic one of the simplified theory (peak 4/3 of the
    /// Hertz pmax), not a solved normal problem.
    pub parabolic_pressure: bool,
}

impl PatchMap {
    pub fn from_bem(s: &PatchSolution) -> Self {
        PatchMap {
            grid: s.grid,
            pressure: s.pressure.clone(),
            tx: s.tx.clone(),
            ty: s.ty.clone(),
            state: s.state.clone(),
            power_density: s.power_density.clone(),
            parabolic_pressure: false,
        }
    }

    /// FASTSIM cells lie on strips of varying length: sampled on a uniform grid over the
    /// ellipse's bounding box, `nx` × `ny` (nearest cell of the strip; exterior outside).
    pub fn from_fastsim(s: &FastsimSolution, nx: usize) -> Self {
        // Two exterior cells of margin around the ellipse's bounding box.
        const M: usize = 2;
        let nx = nx.max(2);
        let ymin = s.y.iter().cloned().fold(f64::INFINITY, f64::min);
        let ymax = s.y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let xmax = s.x.iter().cloned().fold(0.0f64, |m, v| m.max(v.abs()));
        let dy = if s.ny > 1 {
            (ymax - ymin) / (s.ny - 1) as f64
        } else {
            1e-3
        };
        let a = xmax + 0.5 * 2.0 * xmax / s.nx.max(1) as f64;
        let dx = 2.0 * a / nx as f64;
        let (tx_n, ty_n) = (nx + 2 * M, s.ny + 2 * M);
        let n = tx_n * ty_n;
        let mut m = PatchMap {
            grid: Grid {
                nx: tx_n,
                ny: ty_n,
                dx,
                dy,
                x0: -a + 0.5 * dx - M as f64 * dx,
                y0: ymin - M as f64 * dy,
            },
            pressure: vec![0.0; n],
            tx: vec![0.0; n],
            ty: vec![0.0; n],
            state: vec![ElementState::Exterior; n],
            power_density: vec![0.0; n],
            parabolic_pressure: true,
        };
        for iy in 0..s.ny {
            let strip = iy * s.nx..(iy + 1) * s.nx;
            let half = s.x[strip.clone()].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let cell = 2.0 * half / (s.nx as f64 - 1.0).max(1.0);
            for ix in 0..tx_n {
                let x = m.grid.x0 + ix as f64 * dx;
                if x.abs() > half + 0.5 * cell {
                    continue;
                }
                let Some(j) = strip
                    .clone()
                    .min_by(|&p, &q| (s.x[p] - x).abs().total_cmp(&(s.x[q] - x).abs()))
                else {
                    continue;
                };
                let k = (iy + M) * tx_n + ix;
                m.pressure[k] = s.pressure[j];
                m.tx[k] = s.tx[j];
                m.ty[k] = s.ty[j];
                m.state[k] = s.state[j];
                m.power_density[k] = s.power_density[j];
            }
        }
        m
    }

    /// The wheel–rail model's published distribution of one patch (BEM or FASTSIM).
    pub fn from_distribution(d: &Distribution) -> Self {
        let (nx, ny) = (d.nx as usize, d.ny as usize);
        let n = (nx * ny).min(d.pressure_pa.len());
        let f = |v: &[f32]| v[..n].iter().map(|&x| x as f64).collect::<Vec<f64>>();
        PatchMap {
            grid: Grid {
                nx,
                ny,
                dx: d.dx,
                dy: d.dy,
                x0: d.x0,
                y0: d.y0,
            },
            pressure: f(&d.pressure_pa),
            tx: f(&d.traction_x_pa),
            ty: f(&d.traction_y_pa),
            state: d.state[..n].iter().map(|&c| ElementState::from_code(c)).collect(),
            power_density: f(&d.power_w_m2),
            parabolic_pressure: d.pressure_model == railcosim_shared::PRESSURE_PARABOLIC,
        }
    }

    /// From the rows of a recorded distribution CSV (`x_mm, y_mm, pressure_mpa,
    /// traction_x_mpa, traction_y_mpa, slip_m_s, power_w_mm2, state`, row-major in x);
    /// None for a file without a full grid.
    pub fn from_csv(text: &str) -> Option<Self> {
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').filter_map(|v| v.trim().parse().ok()).collect::<Vec<f64>>())
            .filter(|r| r.len() >= 8)
            .collect();
        let first = rows.first()?;
        let nx = rows.iter().take_while(|r| r[1] == first[1]).count();
        if nx == 0 || !rows.len().is_multiple_of(nx) {
            return None;
        }
        let ny = rows.len() / nx;
        let dx = if nx > 1 {
            (rows[1][0] - rows[0][0]) * 1e-3
        } else {
            0.75e-3
        };
        let dy = if ny > 1 {
            (rows[nx][1] - rows[0][1]) * 1e-3
        } else {
            0.75e-3
        };
        let col = |k: usize, scale: f64| rows.iter().map(|r| r[k] * scale).collect::<Vec<f64>>();
        Some(PatchMap {
            grid: Grid {
                nx,
                ny,
                dx,
                dy,
                x0: first[0] * 1e-3,
                y0: first[1] * 1e-3,
            },
            pressure: col(2, 1e6),
            tx: col(3, 1e6),
            ty: col(4, 1e6),
            state: rows.iter().map(|r| ElementState::from_code(r[7] as u8)).collect(),
            power_density: col(6, 1e6),
            parabolic_pressure: text
                .lines()
                .next()
                .is_some_and(|l| l.starts_with("# pressure: parabolic")),
        })
    }

    fn centre(&self, ix: usize, iy: usize) -> (f64, f64) {
        let g = &self.grid;
        (g.x0 + ix as f64 * g.dx, g.y0 + iy as f64 * g.dy)
    }

    fn inside(&self, i: usize) -> bool {
        self.state[i] != ElementState::Exterior || self.pressure[i] > 0.0
    }
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plot: {e:?}")
}

/// Blue → cyan → yellow → red colour scale of t ∈ [0, 1].
fn colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (0.0, (20, 30, 140)),
        (0.35, (0, 170, 220)),
        (0.65, (250, 220, 40)),
        (1.0, (200, 20, 20)),
    ];
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            let m = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
            return RGBColor(m(c0.0, c1.0), m(c0.1, c1.1), m(c0.2, c1.2));
        }
    }
    RGBColor(200, 20, 20)
}

const ADHESION: RGBColor = RGBColor(60, 120, 220);
const SLIP: RGBColor = RGBColor(230, 90, 40);
const EXTERIOR: RGBColor = RGBColor(235, 235, 235);

enum Map<'a> {
    /// A field with its colour bar unit and a note under the title ("" for none).
    Scalar {
        values: &'a [f64],
        unit: &'a str,
        note: &'a str,
    },
    States,
    Traction,
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, m: &PatchMap, title: &str, map: &Map) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1) = (
        (m.grid.x0 - 0.5 * m.grid.dx) * 1e3,
        (m.grid.x0 + (m.grid.nx as f64 - 0.5) * m.grid.dx) * 1e3,
    );
    let (y0, y1) = (
        (m.grid.y0 - 0.5 * m.grid.dy) * 1e3,
        (m.grid.y0 + (m.grid.ny as f64 - 0.5) * m.grid.dy) * 1e3,
    );
    let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 110);
    // The title and one line of notes above the plot area.
    let centre = main.dim_in_pixel().0 as i32 / 2;
    let title_style = TextStyle::from(("sans-serif", 18).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    main.draw(&Text::new(title.to_string(), (centre, 6), title_style))
        .map_err(err)?;
    let mut ch = ChartBuilder::on(&main)
        .margin(10)
        .margin_top(52)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    draw_axes(
        &mut ch,
        (x0, x1, "x, rolling direction (mm)"),
        (y0, y1, "y, lateral (mm)"),
        false,
        false,
    )?;
    let rect = |ix: usize, iy: usize| {
        let (x, y) = m.centre(ix, iy);
        [
            ((x - 0.5 * m.grid.dx) * 1e3, (y - 0.5 * m.grid.dy) * 1e3),
            ((x + 0.5 * m.grid.dx) * 1e3, (y + 0.5 * m.grid.dy) * 1e3),
        ]
    };
    let fill = |ch: &mut ChartContext<'_, DB, _>, ix: usize, iy: usize, c: ShapeStyle| -> anyhow::Result<()> {
        ch.draw_series(std::iter::once(Rectangle::new(rect(ix, iy), c)))
            .map_err(err)?;
        Ok(())
    };
    let pmax = m.pressure.iter().cloned().fold(0.0, f64::max);
    let mut legend_max = 0.0f64;
    let mut legend_unit = "";
    match map {
        Map::Scalar { values, unit, note } => {
            if !note.is_empty() {
                main.draw(&Text::new(note.to_string(), (60, 32), ("sans-serif", 12)))
                    .map_err(err)?;
            }
            let vmax = values.iter().cloned().fold(0.0, f64::max) * 1e-6;
            (legend_max, legend_unit) = (vmax, unit);
            for iy in 0..m.grid.ny {
                for ix in 0..m.grid.nx {
                    let i = iy * m.grid.nx + ix;
                    if m.inside(i) {
                        let v = values[i] * 1e-6;
                        let c = colour(if vmax > 0.0 { v / vmax } else { 0.0 });
                        fill(&mut ch, ix, iy, c.filled())?;
                    }
                }
            }
        }
        Map::States => {
            for iy in 0..m.grid.ny {
                for ix in 0..m.grid.nx {
                    let c = match m.state[iy * m.grid.nx + ix] {
                        ElementState::Exterior => EXTERIOR,
                        ElementState::Adhesion => ADHESION,
                        ElementState::Slip => SLIP,
                    };
                    fill(&mut ch, ix, iy, c.filled())?;
                }
            }
        }
        Map::Traction => {
            // Faded pressure underneath, the contact outline, then the arrows.
            (legend_max, legend_unit) = (pmax * 1e-6, "p, MPa");
            for iy in 0..m.grid.ny {
                for ix in 0..m.grid.nx {
                    let i = iy * m.grid.nx + ix;
                    if m.inside(i) {
                        let c = colour(if pmax > 0.0 { m.pressure[i] / pmax } else { 0.0 });
                        fill(&mut ch, ix, iy, c.mix(0.3).filled())?;
                    }
                }
            }
            draw_outline(&mut ch, m)?;
            let mags: Vec<f64> = m.tx.iter().zip(&m.ty).map(|(a, b)| a.hypot(*b)).collect();
            let tmax = mags.iter().cloned().fold(0.0, f64::max);
            // About 24 arrows along the longer side; the longest 0.9 of the arrow spacing.
            let step = ((m.grid.nx.max(m.grid.ny) as f64 / 24.0).ceil() as usize).max(1);
            let len = 0.9 * m.grid.dx.min(m.grid.dy) * step as f64 * 1e3;
            for iy in (step / 2..m.grid.ny).step_by(step) {
                for ix in (step / 2..m.grid.nx).step_by(step) {
                    let i = iy * m.grid.nx + ix;
                    if !m.inside(i) || tmax <= 0.0 || mags[i] < 1e-3 * tmax {
                        continue;
                    }
                    let (x, y) = m.centre(ix, iy);
                    let (x, y) = (x * 1e3, y * 1e3);
                    let (ux, uy) = (m.tx[i] / tmax * len, m.ty[i] / tmax * len);
                    let tip = (x + ux, y + uy);
                    let (hx, hy) = (-0.3 * ux, -0.3 * uy);
                    let left = (tip.0 + hx - 0.5 * hy, tip.1 + hy + 0.5 * hx);
                    let right = (tip.0 + hx + 0.5 * hy, tip.1 + hy - 0.5 * hx);
                    let c = match m.state[i] {
                        ElementState::Slip => SLIP_ARROW,
                        _ => BLACK,
                    };
                    ch.draw_series(std::iter::once(PathElement::new(vec![(x, y), tip], c.stroke_width(1))))
                        .map_err(err)?;
                    ch.draw_series(std::iter::once(PathElement::new(
                        vec![left, tip, right],
                        c.stroke_width(1),
                    )))
                    .map_err(err)?;
                }
            }
            let bar_txt = format!("longest arrow: |τ| = {:.1} MPa", tmax * 1e-6);
            main.draw(&Text::new(bar_txt, (60, 32), ("sans-serif", 12)))
                .map_err(err)?;
            // Legend of the arrow colours.
            for (k, (c, name)) in [(BLACK, "adhesion"), (SLIP_ARROW, "slip")].into_iter().enumerate() {
                let x = 280 + 100 * k as i32;
                main.draw(&PathElement::new(vec![(x, 39), (x + 24, 39)], c.stroke_width(2)))
                    .map_err(err)?;
                main.draw(&PathElement::new(
                    vec![(x + 18, 35), (x + 24, 39), (x + 18, 43)],
                    c.stroke_width(2),
                ))
                .map_err(err)?;
                main.draw(&Text::new(name, (x + 30, 32), ("sans-serif", 12)))
                    .map_err(err)?;
            }
        }
    }
    if !matches!(map, Map::Traction) {
        draw_outline(&mut ch, m)?;
    }
    // Colour bar / legend.
    let bar = bar.margin(62, 40, 10, 30);
    match map {
        Map::States => {
            for (k, (c, name)) in [(ADHESION, "adhesion"), (SLIP, "slip"), (EXTERIOR, "exterior")]
                .into_iter()
                .enumerate()
            {
                let y = 60 * k as i32;
                bar.draw(&Rectangle::new([(0, y), (20, y + 20)], c.filled()))
                    .map_err(err)?;
                bar.draw(&Rectangle::new([(0, y), (20, y + 20)], BLACK.stroke_width(1)))
                    .map_err(err)?;
                bar.draw(&Text::new(name, (0, y + 25), ("sans-serif", 14)))
                    .map_err(err)?;
            }
        }
        _ => {
            // The bar from 0 (bottom) to legend_max (top), with labelled ticks at round values.
            let (_, h) = bar.dim_in_pixel();
            let h = (h as i32 - 40).max(1);
            for k in 0..h {
                let t = 1.0 - k as f64 / h as f64;
                bar.draw(&Rectangle::new([(0, 20 + k), (20, 21 + k)], colour(t).filled()))
                    .map_err(err)?;
            }
            let top = if legend_max > 0.0 { legend_max } else { 1.0 };
            let fmt = AxisFormat::new(0.0, top, MAX_TICKS);
            for v in ticks(0.0, top, MAX_TICKS) {
                let y = 20 + h - (v / top * h as f64).round() as i32;
                bar.draw(&PathElement::new(vec![(20, y), (25, y)], BLACK.stroke_width(1)))
                    .map_err(err)?;
                bar.draw(&Text::new(fmt.label(v), (28, y - 7), ("sans-serif", 13)))
                    .map_err(err)?;
            }
            bar.draw(&Text::new(fmt.title(legend_unit), (0, h + 26), ("sans-serif", 12)))
                .map_err(err)?;
            bar.draw(&Text::new(
                format!("max {}", short(legend_max)),
                (0, 2),
                ("sans-serif", 12),
            ))
            .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// A number with three significant digits or so.
fn short(v: f64) -> String {
    match v.abs() {
        a if a >= 100.0 => format!("{v:.0}"),
        a if a >= 10.0 => format!("{v:.1}"),
        a if a >= 1.0 => format!("{v:.2}"),
        _ => format!("{v:.3}"),
    }
}

/// The contact outline: element edges between the contact and the exterior.
fn draw_outline<DB: DrawingBackend>(
    ch: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    m: &PatchMap,
) -> anyhow::Result<()> {
    let inside = |ix: isize, iy: isize| {
        ix >= 0
            && iy >= 0
            && (ix as usize) < m.grid.nx
            && (iy as usize) < m.grid.ny
            && m.inside(iy as usize * m.grid.nx + ix as usize)
    };
    let mut segs = Vec::new();
    for iy in 0..m.grid.ny as isize {
        for ix in 0..m.grid.nx as isize {
            if !inside(ix, iy) {
                continue;
            }
            let (x, y) = m.centre(ix as usize, iy as usize);
            let (l, r) = ((x - 0.5 * m.grid.dx) * 1e3, (x + 0.5 * m.grid.dx) * 1e3);
            let (b, t) = ((y - 0.5 * m.grid.dy) * 1e3, (y + 0.5 * m.grid.dy) * 1e3);
            if !inside(ix - 1, iy) {
                segs.push(vec![(l, b), (l, t)]);
            }
            if !inside(ix + 1, iy) {
                segs.push(vec![(r, b), (r, t)]);
            }
            if !inside(ix, iy - 1) {
                segs.push(vec![(l, b), (r, b)]);
            }
            if !inside(ix, iy + 1) {
                segs.push(vec![(l, t), (r, t)]);
            }
        }
    }
    ch.draw_series(segs.into_iter().map(|s| PathElement::new(s, BLACK.stroke_width(1))))
        .map_err(err)?;
    Ok(())
}

/// Writes `<stem>_pressure`, `_traction`, `_slip`, `_power` as PNG and SVG into `dir`;
/// returns the files written.
pub fn patch_maps(dir: &Path, stem: &str, m: &PatchMap) -> anyhow::Result<Vec<PathBuf>> {
    register_font();
    std::fs::create_dir_all(dir)?;
    if m.grid.nx == 0 || m.grid.ny == 0 {
        anyhow::bail!("plot: empty patch grid");
    }
    let pmax = m.pressure.iter().cloned().fold(0.0, f64::max) * 1e-6;
    let pdmax = m.power_density.iter().cloned().fold(0.0, f64::max) * 1e-6;
    let (pressure_title, pressure_note) = if m.parabolic_pressure {
        (
            format!("Pressure p (MPa), FASTSIM, max {pmax:.0} MPa"),
            format!(
                "parabolic pressure of the simplified theory: peak 4/3 of the Hertz pmax ({:.0} MPa)",
                0.75 * pmax
            ),
        )
    } else {
        (format!("Pressure p (MPa), max {pmax:.0} MPa"), String::new())
    };
    let maps: [(&str, String, Map); 4] = [
        (
            "pressure",
            pressure_title,
            Map::Scalar {
                values: &m.pressure,
                unit: "p, MPa",
                note: &pressure_note,
            },
        ),
        (
            "traction",
            "Tangential traction τ (arrows, MPa)".to_string(),
            Map::Traction,
        ),
        ("slip", "Adhesion and slip areas".to_string(), Map::States),
        (
            "power",
            format!("Frictional power density (W/mm²), max {pdmax:.2} W/mm²"),
            Map::Scalar {
                values: &m.power_density,
                unit: "W/mm²",
                note: "",
            },
        ),
    ];
    // Equal scales in x and y where the patch's shape allows (plot area 300–1100 px wide,
    // 220–1100 px high; margins, axes and the colour bar around it).
    let aspect = (m.grid.ny as f64 * m.grid.dy) / (m.grid.nx as f64 * m.grid.dx);
    let (mut pw, mut ph) = (600.0, 600.0 * aspect);
    if ph > 1100.0 {
        (pw, ph) = ((1100.0 / aspect).max(300.0), 1100.0);
    } else if ph < 220.0 {
        (pw, ph) = ((220.0 / aspect).min(1100.0), 220.0);
    }
    let (w, h) = ((pw + 190.0) as u32, (ph + 125.0) as u32);
    let mut files = Vec::new();
    for (name, title, map) in &maps {
        let png = dir.join(format!("{stem}_{name}.png"));
        draw(BitMapBackend::new(&png, (w, h)).into_drawing_area(), m, title, map)?;
        let svg = dir.join(format!("{stem}_{name}.svg"));
        draw(SVGBackend::new(&svg, (w, h)).into_drawing_area(), m, title, map)?;
        files.push(png);
        files.push(svg);
    }
    Ok(files)
}
