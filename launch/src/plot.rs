//! Plots (PNG and SVG) of results: line charts with several named series, overlays of
//! profile curves with marked points, and heat maps of a 2-D grid with a colour bar.
//!
//! The output format follows the file extension (`.png` or `.svg`). Text is drawn with DejaVu
//! Sans embedded from the `dejavu` crate, so no system font library is needed.

#![allow(dead_code)]

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // DejaVu Sans is a valid TTF; a failure here would only lose the text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

/// Most labelled ticks on an axis (plotters picks steps of 1, 2 or 5 × 10^m with at most this
/// many ticks, so between about 4 and 8 are labelled).
pub const MAX_TICKS: usize = 8;

/// The tick step that plotters uses for `lo..hi` with at most `max_ticks` ticks: the smallest
/// 1, 2 or 5 × 10^m whose ticks inside the range are no more than `max_ticks`.
pub fn tick_step(lo: f64, hi: f64, max_ticks: usize) -> f64 {
    let span = (hi - lo).abs();
    if !(span > 0.0) || !span.is_finite() {
        return 1.0;
    }
    let count = |step: f64| ((hi.max(lo) / step).floor() - (hi.min(lo) / step).ceil()) as i64 + 1;
    let mut m = span.log10().ceil() as i32 + 1;
    let mut best = 10f64.powi(m);
    loop {
        m -= 1;
        for f in [5.0, 2.0, 1.0] {
            let step = f * 10f64.powi(m);
            if count(step) > max_ticks as i64 {
                return best;
            }
            best = step;
        }
        if m < -300 {
            return best;
        }
    }
}

/// The ticks of `lo..hi` at [`tick_step`].
pub fn ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    let step = tick_step(lo, hi, max_ticks);
    let (a, b) = (lo.min(hi), lo.max(hi));
    let first = (a / step).ceil() as i64;
    let last = (b / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// How the numbers of one axis are written: a power-of-ten factor taken out of very small or
/// very large values (named in the axis title), and as many decimals as the tick step needs,
/// so that neighbouring labels always differ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisFormat {
    /// Labels show v / 10^exponent.
    pub exponent: i32,
    pub decimals: usize,
}

impl AxisFormat {
    pub fn new(lo: f64, hi: f64, max_ticks: usize) -> AxisFormat {
        let amax = lo.abs().max(hi.abs());
        let exponent = if amax > 0.0 && amax.is_finite() {
            let e = amax.log10().floor() as i32;
            if (-2..=4).contains(&e) { 0 } else { e }
        } else {
            0
        };
        let step = tick_step(lo, hi, max_ticks) / 10f64.powi(exponent);
        let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
        AxisFormat { exponent, decimals }
    }

    pub fn label(&self, v: f64) -> String {
        let x = v / 10f64.powi(self.exponent);
        let m = 10f64.powi(self.decimals as i32);
        // Rounded first, so that a tick at round-off below zero is not written "-0.0"
        // (+ 0.0 turns −0 into 0).
        format!("{:.*}", self.decimals, (x * m).round() / m + 0.0)
    }

    /// The axis title with the factor, e.g. "ws1.y (mm) × 10⁻⁶".
    pub fn title(&self, title: &str) -> String {
        if self.exponent == 0 {
            return title.to_string();
        }
        const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
        let mut e = String::new();
        if self.exponent < 0 {
            e.push('⁻');
        }
        for d in self.exponent.unsigned_abs().to_string().chars() {
            e.push(SUP[d.to_digit(10).unwrap_or(0) as usize]);
        }
        format!("{title} × 10{e}")
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    Line,
    Points,
    LinePoints,
}

/// One named series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    /// Index into the palette; None = by position.
    pub colour: Option<usize>,
    /// An explicit colour, before the palette (e.g. from [`colour_map`] for a family of curves).
    pub rgb: Option<RGBColor>,
}

impl Series {
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
            mark: Mark::Line,
            colour: None,
            rgb: None,
        }
    }
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
            mark: Mark::Points,
            colour: None,
            rgb: None,
        }
    }
    pub fn line_points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
            mark: Mark::LinePoints,
            colour: None,
            rgb: None,
        }
    }
    pub fn with_colour(mut self, c: usize) -> Series {
        self.colour = Some(c);
        self
    }
    pub fn with_rgb(mut self, c: RGBColor) -> Series {
        self.rgb = Some(c);
        self
    }
}

/// A line chart or overlay.
#[derive(Debug, Clone)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Same scale on both axes (profile overlays).
    pub equal_aspect: bool,
    /// Logarithmic x and y axes (every value must be > 0; others are left out).
    pub log_axes: bool,
    /// Pixels.
    pub size: (u32, u32),
}

impl Chart {
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            equal_aspect: false,
            log_axes: false,
            size: (900, 600),
        }
    }

    /// The same chart with logarithmic axes.
    pub fn log_log(mut self) -> Chart {
        self.log_axes = true;
        self
    }
    pub fn with(mut self, s: Series) -> Chart {
        self.series.push(s);
        self
    }
}

/// A scalar field on a uniform grid: value of element (ix, iy) at index iy·nx + ix, centre at
/// (x0 + ix·dx, y0 + iy·dy).
#[derive(Debug, Clone)]
pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub colour_label: String,
    pub nx: usize,
    pub ny: usize,
    pub x0: f64,
    pub y0: f64,
    pub dx: f64,
    pub dy: f64,
    pub values: Vec<f64>,
    /// Colour range; None = min..max of the finite values.
    pub range: Option<(f64, f64)>,
    pub size: (u32, u32),
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// A viridis-like colour map of t in [0, 1].
pub fn colour_map(t: f64) -> RGBColor {
    let stops: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let i = stops.iter().position(|s| s.0 >= t).unwrap_or(4).max(1);
    let (a, b) = (stops[i - 1], stops[i]);
    let w = (t - a.0) / (b.0 - a.0);
    let c = |k: usize| (a.1[k] + w * (b.1[k] - a.1[k])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Draws a chart's tick labels and axis titles, each axis in the unit and scale its range asks
/// for ([`AxisFormat`]; on `log` axes, whose coordinates are log10 of the values, the labels are
/// powers of ten and the titles as given), with a light grid or none. An axis is
/// `(from, to, title)`.
pub(crate) fn draw_axes<DB: DrawingBackend>(
    cc: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x: (f64, f64, &str),
    y: (f64, f64, &str),
    grid: bool,
    log: bool,
) -> anyhow::Result<()> {
    let (fx, fy) = (
        AxisFormat::new(x.0, x.1, MAX_TICKS),
        AxisFormat::new(y.0, y.1, MAX_TICKS),
    );
    let (xt, yt) = if log {
        (x.2.to_string(), y.2.to_string())
    } else {
        (fx.title(x.2), fy.title(y.2))
    };
    let xf = |v: &f64| if log { power_label(*v) } else { fx.label(*v) };
    let yf = |v: &f64| if log { power_label(*v) } else { fy.label(*v) };
    let mut mesh = cc.configure_mesh();
    mesh.x_labels(MAX_TICKS)
        .y_labels(MAX_TICKS)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .x_desc(xt.as_str())
        .y_desc(yt.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16));
    if grid {
        mesh.light_line_style(RGBColor(235, 235, 235));
    } else {
        mesh.disable_mesh();
    }
    mesh.draw().map_err(err)
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plot: {e:?}")
}

/// Draws a chart to `path` (.png or .svg).
pub fn line_chart(path: &Path, chart: &Chart) -> anyhow::Result<()> {
    register_font();
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    match ext(path)? {
        Ext::Png => draw_chart(BitMapBackend::new(path, chart.size).into_drawing_area(), chart),
        Ext::Svg => draw_chart(SVGBackend::new(path, chart.size).into_drawing_area(), chart),
    }
    .with_context(|| format!("drawing {}", path.display()))
}

/// Draws a heat map with a colour bar to `path` (.png or .svg).
pub fn heat_map(path: &Path, map: &HeatMap) -> anyhow::Result<()> {
    register_font();
    if map.values.len() != map.nx * map.ny || map.nx == 0 || map.ny == 0 {
        anyhow::bail!(
            "heat map: {} values for a {} × {} grid",
            map.values.len(),
            map.nx,
            map.ny
        );
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    match ext(path)? {
        Ext::Png => draw_heat(BitMapBackend::new(path, map.size).into_drawing_area(), map),
        Ext::Svg => draw_heat(SVGBackend::new(path, map.size).into_drawing_area(), map),
    }
    .with_context(|| format!("drawing {}", path.display()))
}

enum Ext {
    Png,
    Svg,
}

fn ext(path: &Path) -> anyhow::Result<Ext> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("png") => Ok(Ext::Png),
        Some("svg") => Ok(Ext::Svg),
        _ => anyhow::bail!("{}: plot files must end in .png or .svg", path.display()),
    }
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> Option<(f64, f64, f64, f64)> {
    let mut b: Option<(f64, f64, f64, f64)> = None;
    for (x, y) in points.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        b = Some(match b {
            None => (x, x, y, y),
            Some((a, c, d, e)) => (a.min(x), c.max(x), d.min(y), e.max(y)),
        });
    }
    b
}

fn pad(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    let m = if span > 0.0 {
        0.05 * span
    } else {
        (lo.abs() * 0.05).max(1e-9)
    };
    (lo - m, hi + m)
}

/// Draws several charts as panels of one figure, `cols` per row, each panel
/// `panel_size` pixels (.png or .svg).
pub fn panels(path: &Path, charts: &[Chart], cols: usize, panel_size: (u32, u32)) -> anyhow::Result<()> {
    register_font();
    if charts.is_empty() || cols == 0 {
        anyhow::bail!("panels: nothing to draw");
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let rows = charts.len().div_ceil(cols);
    let size = (panel_size.0 * cols as u32, panel_size.1 * rows as u32);
    fn draw_all<DB: DrawingBackend>(
        root: DrawingArea<DB, Shift>,
        charts: &[Chart],
        rows: usize,
        cols: usize,
    ) -> anyhow::Result<()> {
        root.fill(&WHITE).map_err(err)?;
        for (area, chart) in root.split_evenly((rows, cols)).into_iter().zip(charts) {
            draw_chart_into(&area, chart)?;
        }
        root.present().map_err(err)
    }
    match ext(path)? {
        Ext::Png => draw_all(BitMapBackend::new(path, size).into_drawing_area(), charts, rows, cols),
        Ext::Svg => draw_all(SVGBackend::new(path, size).into_drawing_area(), charts, rows, cols),
    }
    .with_context(|| format!("drawing {}", path.display()))
}

fn draw_chart<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &Chart) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(err)?;
    draw_chart_into(&root, chart)?;
    root.present().map_err(err)
}

/// A value of a logarithmic axis (drawn at its log10) as a label, 3 significant digits.
fn power_label(v: f64) -> String {
    let x = 10f64.powf(v);
    if !(1e-3..1e5).contains(&x) {
        return format!("{x:.1e}");
    }
    let decimals = (2 - x.log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

fn draw_chart_into<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, chart: &Chart) -> anyhow::Result<()> {
    // Log axes: every point is drawn at its log10 and labelled with its value.
    let place = |p: (f64, f64)| {
        if chart.log_axes { (p.0.log10(), p.1.log10()) } else { p }
    };
    let (x0, x1, y0, y1) = bounds(
        chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied().map(place))
            .filter(|p| p.0.is_finite() && p.1.is_finite()),
    )
    .unwrap_or((0.0, 1.0, 0.0, 1.0));
    let (mut x0, mut x1) = pad(x0, x1);
    let (mut y0, mut y1) = pad(y0, y1);
    if chart.equal_aspect {
        // Approximate plotting area (less labels and margins).
        let (pw, ph) = root.dim_in_pixel();
        let (w, h) = (pw as f64 - 110.0, ph as f64 - 110.0);
        let sx = (x1 - x0) / w;
        let sy = (y1 - y0) / h;
        if sx > sy {
            let c = 0.5 * (y0 + y1);
            let half = 0.5 * sx * h;
            (y0, y1) = (c - half, c + half);
        } else {
            let c = 0.5 * (x0 + x1);
            let half = 0.5 * sy * w;
            (x0, x1) = (c - half, c + half);
        }
    }
    let mut cc = ChartBuilder::on(root)
        .caption(&chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    draw_axes(
        &mut cc,
        (x0, x1, &chart.x_label),
        (y0, y1, &chart.y_label),
        true,
        chart.log_axes,
    )?;
    for (i, s) in chart.series.iter().enumerate() {
        let colour = s.rgb.unwrap_or(PALETTE[s.colour.unwrap_or(i) % PALETTE.len()]);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .map(place)
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let style = ShapeStyle {
            color: colour.to_rgba(),
            filled: true,
            stroke_width: 2,
        };
        match s.mark {
            Mark::Line | Mark::LinePoints => {
                let a = cc.draw_series(LineSeries::new(pts.clone(), style)).map_err(err)?;
                if !s.name.is_empty() {
                    a.label(s.name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                }
                if s.mark == Mark::LinePoints {
                    cc.draw_series(pts.iter().map(|&p| Circle::new(p, 3, style)))
                        .map_err(err)?;
                }
            }
            Mark::Points => {
                let a = cc
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, style)))
                    .map_err(err)?;
                if !s.name.is_empty() {
                    a.label(s.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
                }
            }
        }
    }
    if chart.series.iter().any(|s| !s.name.is_empty()) {
        cc.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

fn draw_heat<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, map: &HeatMap) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let (vmin, vmax) = map.range.unwrap_or_else(|| {
        let f = map.values.iter().copied().filter(|v| v.is_finite());
        let lo = f.clone().fold(f64::INFINITY, f64::min);
        let hi = f.fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() {
            (lo, if hi > lo { hi } else { lo + 1.0 })
        } else {
            (0.0, 1.0)
        }
    });
    let (main, bar) = root.split_horizontally(map.size.0.saturating_sub(130));
    let (xa, xb) = (map.x0 - 0.5 * map.dx, map.x0 + (map.nx as f64 - 0.5) * map.dx);
    let (ya, yb) = (map.y0 - 0.5 * map.dy, map.y0 + (map.ny as f64 - 0.5) * map.dy);
    let mut cc = ChartBuilder::on(&main)
        .caption(&map.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(xa..xb, ya..yb)
        .map_err(err)?;
    draw_axes(&mut cc, (xa, xb, &map.x_label), (ya, yb, &map.y_label), false, false)?;
    let t = |v: f64| (v - vmin) / (vmax - vmin);
    cc.draw_series((0..map.ny).flat_map(|iy| {
        (0..map.nx).map(move |ix| {
            let v = map.values[iy * map.nx + ix];
            let (x, y) = (map.x0 + ix as f64 * map.dx, map.y0 + iy as f64 * map.dy);
            Rectangle::new(
                [
                    (x - 0.5 * map.dx, y - 0.5 * map.dy),
                    (x + 0.5 * map.dx, y + 0.5 * map.dy),
                ],
                colour_map(t(v)).filled(),
            )
        })
    }))
    .map_err(err)?;
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(45)
        .margin_bottom(57)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(err)?;
    let fc = AxisFormat::new(vmin, vmax, MAX_TICKS);
    let ct = fc.title(&map.colour_label);
    let cf = |v: &f64| fc.label(*v);
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(MAX_TICKS)
        .y_label_formatter(&cf)
        .y_desc(ct.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    let n = 100;
    cb.draw_series((0..n).map(|i| {
        let a = vmin + (vmax - vmin) * i as f64 / n as f64;
        let b = vmin + (vmax - vmin) * (i + 1) as f64 / n as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour_map((i as f64 + 0.5) / n as f64).filled())
    }))
    .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{AxisFormat, MAX_TICKS, tick_step, ticks};

    #[test]
    fn tick_labels_read_right_at_any_magnitude() {
        // Every pair of neighbouring ticks has different labels, at least four are labelled,
        // and the factor is taken out of very small and very large values.
        for (lo, hi) in [
            (-1.5e-8, 0.1e-8),
            (0.0, 1025.0),
            (0.0, 0.9),
            (-3.0, 3.2),
            (2.4e6, 2.5e6),
            (0.0, 1.0),
        ] {
            let f = AxisFormat::new(lo, hi, MAX_TICKS);
            let t = ticks(lo, hi, MAX_TICKS);
            assert!(t.len() >= 4 && t.len() <= MAX_TICKS, "{lo}..{hi}: {t:?}");
            let labels: Vec<String> = t.iter().map(|v| f.label(*v)).collect();
            for w in labels.windows(2) {
                assert_ne!(w[0], w[1], "{lo}..{hi}: {labels:?}");
            }
        }
        assert_eq!(AxisFormat::new(-1.5e-8, 0.1e-8, MAX_TICKS).exponent, -8);
        assert_eq!(
            AxisFormat::new(-1.5e-8, 0.1e-8, MAX_TICKS).title("y (mm)"),
            "y (mm) × 10⁻⁸"
        );
        assert_eq!(AxisFormat::new(0.0, 1025.0, MAX_TICKS).exponent, 0);
        assert_eq!(AxisFormat::new(-1e-17, 1.0, MAX_TICKS).label(-1e-17), "0.0");
        assert_eq!(tick_step(0.0, 1025.0, 8), 200.0);
    }

    use super::*;

    #[test]
    fn charts_and_heat_maps_render() {
        let dir = std::env::temp_dir().join(format!("railcosim-plot-{}", std::process::id()));
        let c = Chart::new("Test chart", "x (mm)", "y (mm)")
            .with(Series::line(
                "sine",
                (0..50).map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin())).collect(),
            ))
            .with(Series::points("marks", vec![(1.0, 0.5), (2.0, -0.5)]));
        for ext in ["png", "svg"] {
            line_chart(&dir.join(format!("c.{ext}")), &c).unwrap();
        }
        let png = std::fs::read(dir.join("c.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(dir.join("c.svg")).unwrap();
        assert!(svg.contains("Test chart") && svg.contains("sine"));
        let map = HeatMap {
            title: "Map".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            colour_label: "v".into(),
            nx: 4,
            ny: 3,
            x0: 0.0,
            y0: 0.0,
            dx: 1.0,
            dy: 1.0,
            values: (0..12).map(|i| i as f64).collect(),
            range: None,
            size: (600, 400),
        };
        heat_map(&dir.join("m.png"), &map).unwrap();
        panels(&dir.join("p.svg"), &[c.clone(), c.clone(), c], 2, (400, 300)).unwrap();
        assert!(
            std::fs::read_to_string(dir.join("p.svg"))
                .unwrap()
                .matches("Test chart")
                .count()
                == 3
        );
        assert!(heat_map(&dir.join("m.jpg"), &map).is_err());
        assert!(heat_map(&dir.join("m.png"), &HeatMap { nx: 5, ..map }).is_err());
        assert_eq!(colour_map(0.0), RGBColor(68, 1, 84));
        assert_eq!(colour_map(1.0), RGBColor(253, 231, 37));
        std::fs::remove_dir_all(&dir).ok();
    }
}
