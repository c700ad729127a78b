//! Pictures, drawn in-process with plotters and an embedded DejaVu Sans
//! (no system fonts needed): each figure is written as PNG and SVG.
//!
//! - the averaged velocity field as arrows over a colour map of density or
//!   temperature (the paper's Fig. 1);
//! - a strip of windows of the mass flux field (the paper's Fig. 4);
//! - the density and temperature profiles versus height.

use crate::io::output::write_atomic;
use crate::observe::fields::{Field, ProfileRow};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
            // registration only fails on a font that does not parse: ours does
            let _ = plotters::style::register_font("sans-serif", style, bytes);
        }
    });
}

type PlotResult = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A perceptually uniform map from [0, 1] to colour (viridis, by its
/// published control points, interpolated linearly).
pub fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 9] = [
        (0.267, 0.005, 0.329),
        (0.283, 0.141, 0.458),
        (0.254, 0.265, 0.530),
        (0.207, 0.372, 0.553),
        (0.164, 0.471, 0.558),
        (0.128, 0.567, 0.551),
        (0.135, 0.659, 0.518),
        (0.267, 0.749, 0.441),
        (0.993, 0.906, 0.144),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (STOPS.len() - 1) as f64;
    let k = (x as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |p: f64, q: f64| ((p + (q - p) * f) * 255.0).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn finite_range(values: &[f64]) -> (f64, f64) {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi - lo < 1e-12 * hi.abs().max(1e-300) {
        (lo - 0.5 * lo.abs().max(1e-12), hi + 0.5 * hi.abs().max(1e-12))
    } else {
        (lo, hi)
    }
}

/// Writes `draw` as NAME.png and NAME.svg in `dir`.
fn both_formats(dir: &Path, name: &str, size: (u32, u32), draw: &dyn Fn(Backend) -> PlotResult) -> PlotResult {
    register_font();
    // PNG: drawn to a temporary name, then renamed, so it appears whole
    let tmp = dir.join(format!(".{name}.tmp.png"));
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        draw(Backend::Bitmap(root))?;
    }
    std::fs::rename(&tmp, dir.join(format!("{name}.png"))).map_err(err)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(Backend::Svg(root))?;
    }
    write_atomic(&dir.join(format!("{name}.svg")), svg.as_bytes()).map_err(err)
}

/// The two drawing areas we render to.
pub enum Backend<'a> {
    Bitmap(DrawingArea<BitMapBackend<'a>, Shift>),
    Svg(DrawingArea<SVGBackend<'a>, Shift>),
}

macro_rules! with_area {
    ($backend:expr, $area:ident => $body:expr) => {
        match $backend {
            Backend::Bitmap($area) => {
                $body?;
                $area.present().map_err(err)
            }
            Backend::Svg($area) => {
                $body?;
                $area.present().map_err(err)
            }
        }
    };
}

/// A vertical colour bar from `lo` to `hi`, `colour` mapping a value to its colour.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    lo: f64,
    hi: f64,
    colour: &dyn Fn(f64) -> RGBColor,
) -> PlotResult {
    let mut cb = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(10)
        .y_label_area_size(60)
        .caption(label, ("sans-serif", 14))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    cb.configure_mesh().disable_mesh().disable_x_axis().label_style(("sans-serif", 12)).draw().map_err(err)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|k| {
        let (a, b) = (lo + (hi - lo) * k as f64 / steps as f64, lo + (hi - lo) * (k + 1) as f64 / steps as f64);
        Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
    }))
    .map_err(err)?;
    Ok(())
}

/// Arrows of the velocity field over a colour map of `background`, with a
/// colour bar. Arrows are scaled so that the fastest cell's spans 0.9 cells.
fn draw_field<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    field: &Field,
    ux: &[f64],
    uy: &[f64],
    background: &[f64],
    label: &str,
    title: &str,
) -> PlotResult {
    area.fill(&WHITE).map_err(err)?;
    let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 110);
    let g = field.grid;
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..g.width, 0.0..g.height)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x / σ")
        .y_desc("y / σ")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let (lo, hi) = finite_range(background);
    let (dx, dy) = (g.dx(), g.dy());
    chart
        .draw_series((0..g.cells()).map(|c| {
            let (i, j) = (c % g.nx, c / g.nx);
            let t = (background[c] - lo) / (hi - lo);
            let x0 = i as f64 * dx;
            let y0 = j as f64 * dy;
            Rectangle::new([(x0, y0), (x0 + dx, y0 + dy)], viridis(t).filled())
        }))
        .map_err(err)?;
    let umax = ux.iter().zip(uy).map(|(a, b)| (a * a + b * b).sqrt()).filter(|v| v.is_finite()).fold(0.0, f64::max);
    if umax > 0.0 {
        let scale = 0.9 * dx.min(dy) / umax;
        for c in 0..g.cells() {
            let (i, j) = (c % g.nx, c / g.nx);
            let (cx, cy) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dy);
            let (ax, ay) = (ux[c] * scale, uy[c] * scale);
            if !(ax.is_finite() && ay.is_finite()) {
                continue;
            }
            let (x0, y0, x1, y1) = (cx - 0.5 * ax, cy - 0.5 * ay, cx + 0.5 * ax, cy + 0.5 * ay);
            let len = (ax * ax + ay * ay).sqrt();
            let style = WHITE.stroke_width(2);
            chart.draw_series(std::iter::once(PathElement::new(vec![(x0, y0), (x1, y1)], style))).map_err(err)?;
            if len > 1e-12 {
                // arrow head: two strokes at ±25° back from the tip
                let (ux_, uy_) = (ax / len, ay / len);
                let h = 0.3 * len;
                let (c25, s25) = (0.906, 0.423);
                let left = (x1 - h * (ux_ * c25 - uy_ * s25), y1 - h * (uy_ * c25 + ux_ * s25));
                let right = (x1 - h * (ux_ * c25 + uy_ * s25), y1 - h * (uy_ * c25 - ux_ * s25));
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![left, (x1, y1), right], style)))
                    .map_err(err)?;
            }
        }
    }
    colour_bar(&bar, label, lo, hi, &|t| viridis((t - lo) / (hi - lo)))?;
    Ok(())
}

/// The run-averaged velocity field over `background` (fields-velocity-*).
pub fn velocity_field(
    dir: &Path,
    name: &str,
    field: &Field,
    background: &[f64],
    label: &str,
    title: &str,
) -> PlotResult {
    both_formats(
        dir,
        name,
        (900, 780),
        &|backend| with_area!(backend, area => draw_field(&area, field, &field.ux, &field.uy, background, label, title)),
    )
}

/// One averaging window's fields on the main grid.
#[derive(Clone, Copy)]
pub struct WindowFields<'a> {
    pub index: usize,
    pub ux: &'a [f64],
    pub uy: &'a [f64],
    pub density: &'a [f64],
}

/// The per-window fields of a run, `[window][cell]`.
#[derive(Clone, Copy)]
pub struct WindowSeries<'a> {
    pub ux: &'a [Vec<f64>],
    pub uy: &'a [Vec<f64>],
    pub density: &'a [Vec<f64>],
}

/// Mass flux fields of several windows side by side (the paper's Fig. 4).
pub fn window_strip(dir: &Path, name: &str, field: &Field, windows: &[WindowFields], title: &str) -> PlotResult {
    let panels = windows.len().max(1) as u32;
    both_formats(dir, name, (520 * panels, 520), &|backend| {
        with_area!(backend, area => {
            area.fill(&WHITE).map_err(err)?;
            let cells = area.split_evenly((1, windows.len().max(1)));
            for (panel, w) in cells.iter().zip(windows) {
                let flux_x: Vec<f64> = w.ux.iter().zip(w.density).map(|(u, n)| u * n).collect();
                let flux_y: Vec<f64> = w.uy.iter().zip(w.density).map(|(u, n)| u * n).collect();
                draw_field(panel, field, &flux_x, &flux_y, w.density, "n", &format!("{title}: window {}", w.index))?;
            }
            Ok::<(), String>(())
        })
    })
}

/// A mixture's pictures: each species' area fraction under the mixture's
/// velocity field, side by side (species-density), and each species'
/// number density over its mean versus height (species-profiles), where
/// segregation shows as curves that part.
pub fn species_pictures(
    dir: &Path,
    field: &Field,
    species: &crate::observe::species::SpeciesMeasurements,
    names: &[String],
    rows: &[crate::observe::species::SpeciesProfileRow],
    title: &str,
) -> PlotResult {
    let panels = names.len().max(1) as u32;
    both_formats(dir, "species-density", (620 * panels, 560), &|backend| {
        with_area!(backend, area => {
            area.fill(&WHITE).map_err(err)?;
            let cells = area.split_evenly((1, names.len().max(1)));
            for ((panel, name), s) in cells.iter().zip(names).zip(&species.fields) {
                draw_field(panel, field, &field.ux, &field.uy, &s.area_fraction, &format!("φ {name}"), &format!("{title}: {name}"))?;
            }
            Ok::<(), String>(())
        })
    })?;
    const PALETTE: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(23, 190, 207),
    ];
    let series: Vec<Series> = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let mine: Vec<&crate::observe::species::SpeciesProfileRow> =
                rows.iter().filter(|r| &r.species == name).collect();
            let mean = mine.iter().map(|r| r.density).sum::<f64>() / mine.len().max(1) as f64;
            let points =
                if mean > 0.0 { mine.iter().map(|r| (r.height, r.density / mean)).collect() } else { Vec::new() };
            Series::new(name.clone(), points, Style::Line, PALETTE[k % PALETTE.len()])
        })
        .collect();
    xy_plot(
        dir,
        "species-profiles",
        &format!("{title}: species density over its mean"),
        "y / σ",
        "n_s(y) / ⟨n_s⟩",
        &series,
    )
}

/// Density and temperature versus height (profiles.png / .svg).
pub fn profiles(dir: &Path, name: &str, rows: &[ProfileRow], title: &str) -> PlotResult {
    both_formats(dir, name, (1000, 480), &|backend| with_area!(backend, area => draw_profiles(&area, rows, title)))
}

fn draw_profiles<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, rows: &[ProfileRow], title: &str) -> PlotResult {
    area.fill(&WHITE).map_err(err)?;
    let (left, right) = area.split_horizontally(area.dim_in_pixel().0 as i32 / 2);
    let top = rows.last().map_or(1.0, |r| r.height + rows[0].height);
    let series = |f: fn(&ProfileRow) -> f64| -> Vec<(f64, f64)> {
        rows.iter().filter(|r| f(r).is_finite()).map(|r| (r.height, f(r))).collect()
    };
    // one panel versus height: the caption, the y axis, its range
    let panel = |area: &DrawingArea<DB, Shift>, caption: &str, y_desc: &str, values: &[f64]| {
        let (lo, hi) = finite_range(values);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{title}: {caption}"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..top, (lo * 0.95).min(0.0)..hi * 1.05)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("height y / σ")
            .y_desc(y_desc)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        Ok::<_, String>(chart)
    };
    let n = series(|r| r.density);
    let mut chart = panel(&left, "density", "number density n σ²", &n.iter().map(|p| p.1).collect::<Vec<_>>())?;
    chart.draw_series(LineSeries::new(n.clone(), BLUE.stroke_width(2))).map_err(err)?;
    chart.draw_series(n.iter().map(|&p| Circle::new(p, 3, BLUE.filled()))).map_err(err)?;
    let t = series(|r| r.temperature);
    let tx = series(|r| r.temperature_x);
    let ty = series(|r| r.temperature_y);
    let all: Vec<f64> = t.iter().chain(&tx).chain(&ty).map(|p| p.1).collect();
    let mut chart = panel(&right, "temperature", "granular temperature / T_base", &all)?;
    for (data, colour, name) in [(t, BLACK, "T"), (tx, RED, "T_x"), (ty, BLUE, "T_y")] {
        chart
            .draw_series(LineSeries::new(data, colour.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Every picture of one run: the velocity field over density and over
/// temperature, the profiles, and (periodic channel) a strip of four windows
/// spread over the run.
pub fn run_pictures(
    dir: &Path,
    field: &Field,
    windows: WindowSeries,
    periodic: bool,
    title: &str,
) -> Result<Vec<String>, String> {
    let mut written = vec![];
    velocity_field(dir, "velocity-density", field, &field.number_density, "n σ²", &format!("{title}: u over density"))?;
    written.push("velocity-density".to_string());
    velocity_field(
        dir,
        "velocity-temperature",
        field,
        &field.temperature,
        "T",
        &format!("{title}: u over temperature"),
    )?;
    written.push("velocity-temperature".to_string());
    profiles(dir, "profiles", &field.profiles(), title)?;
    written.push("profiles".to_string());
    let total = windows.ux.len();
    if periodic && total > 0 {
        let count = total.min(4);
        let panels: Vec<WindowFields> = (0..count)
            .map(|k| k * (total - 1) / (count - 1).max(1))
            .map(|w| WindowFields { index: w, ux: &windows.ux[w], uy: &windows.uy[w], density: &windows.density[w] })
            .collect();
        window_strip(dir, "windows-mass-flux", field, &panels, title)?;
        written.push("windows-mass-flux".to_string());
        let flux: Vec<Vec<f64>> = windows
            .uy
            .iter()
            .zip(windows.density)
            .map(|(u, n)| {
                // without its mean over x: the whole gas bouncing on the base would hide the rolls
                let j = crate::observe::rolls::column_flux(&field.grid, u, n);
                let mean = j.iter().sum::<f64>() / j.len().max(1) as f64;
                j.iter().map(|v| v - mean).collect()
            })
            .collect();
        space_time(dir, "space-time", field.grid.width, &flux, &format!("{title}: J(x) - mean, column vertical flux"))?;
        written.push("space-time".to_string());
    }
    Ok(written)
}

/// Blue (negative) through white to red (positive), for signed fields.
fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let mix = |a: f64, b: f64, f: f64| (a + (b - a) * f).round() as u8;
    if t < 0.0 {
        RGBColor(mix(255.0, 33.0, -t), mix(255.0, 102.0, -t), mix(255.0, 172.0, -t))
    } else {
        RGBColor(mix(255.0, 178.0, t), mix(255.0, 24.0, t), mix(255.0, 43.0, t))
    }
}

/// A space-time diagram: one row per window (time upwards), one column per
/// grid column, coloured by `rows[window][column]` on a symmetric scale.
pub fn space_time(dir: &Path, name: &str, width: f64, rows: &[Vec<f64>], title: &str) -> PlotResult {
    let windows = rows.len();
    let columns = rows.first().map_or(0, Vec::len);
    let scale = rows.iter().flatten().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    both_formats(dir, name, (760, 640), &|backend| {
        with_area!(backend, area => {
            area.fill(&WHITE).map_err(err)?;
            let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 110);
            let mut chart = ChartBuilder::on(&main)
                .caption(title, ("sans-serif", 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(56)
                .build_cartesian_2d(0.0..width, 0.0..windows.max(1) as f64)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x / σ")
                .y_desc("window")
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(err)?;
            let dx = width / columns.max(1) as f64;
            chart
                .draw_series(rows.iter().enumerate().flat_map(|(w, row)| {
                    row.iter().enumerate().map(move |(i, v)| {
                        let colour = if v.is_finite() { diverging(v / scale) } else { WHITE };
                        Rectangle::new([(i as f64 * dx, w as f64), ((i + 1) as f64 * dx, w as f64 + 1.0)], colour.filled())
                    })
                }))
                .map_err(err)?;
            colour_bar(&bar, "J", -scale, scale, &|v| diverging(v / scale))?;
            Ok::<(), String>(())
        })
    })
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Measured points (with error bars when the series has errors).
    Points,
    /// A solid line (theory).
    Line,
    /// A dashed line (a fit).
    Dashed,
}

/// One curve of a line plot.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    pub colour: RGBColor,
    /// One standard error per point, or empty for none.
    pub errors: Vec<f64>,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style, colour: RGBColor) -> Series {
        Series { label: label.into(), points, style, colour, errors: Vec::new() }
    }

    pub fn with_errors(mut self, errors: Vec<f64>) -> Series {
        self.errors = errors;
        self
    }
}

/// A plain x-y plot of measured points against theory curves.
pub fn xy_plot(dir: &Path, name: &str, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> PlotResult {
    both_formats(
        dir,
        name,
        (800, 560),
        &|backend| with_area!(backend, area => draw_xy(&area, title, x_label, y_label, series)),
    )
}

fn draw_xy<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> PlotResult {
    area.fill(&WHITE).map_err(err)?;
    let xs: Vec<f64> = series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).collect();
    let ys: Vec<f64> = series
        .iter()
        .flat_map(|s| {
            s.points.iter().enumerate().flat_map(|(k, p)| {
                let e = s.errors.get(k).copied().filter(|e| e.is_finite()).unwrap_or(0.0);
                [p.1 - e, p.1 + e]
            })
        })
        .collect();
    let (x0, x1) = finite_range(&xs);
    let (y0, y1) = finite_range(&ys);
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(14)
        .x_label_area_size(42)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(err)?;
    chart.configure_mesh().x_desc(x_label).y_desc(y_label).label_style(("sans-serif", 13)).draw().map_err(err)?;
    for s in series {
        let colour = s.colour;
        let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let points: Vec<(f64, f64)> = s.points.iter().copied().filter(finite).collect();
        match s.style {
            Style::Line => {
                let drawn = chart.draw_series(LineSeries::new(points, colour.stroke_width(2))).map_err(err)?;
                if !s.label.is_empty() {
                    drawn
                        .label(s.label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
                }
            }
            Style::Dashed => {
                let drawn =
                    chart.draw_series(DashedLineSeries::new(points, 8, 5, colour.stroke_width(2))).map_err(err)?;
                if !s.label.is_empty() {
                    drawn.label(s.label.clone()).legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 20, y)], 6, 3, colour.stroke_width(2))
                    });
                }
            }
            Style::Points => {
                let bars: Vec<_> = s
                    .points
                    .iter()
                    .zip(&s.errors)
                    .filter(|(p, e)| finite(p) && e.is_finite() && **e > 0.0)
                    .map(|(p, e)| ErrorBar::new_vertical(p.0, p.1 - e, p.1, p.1 + e, colour.stroke_width(1), 6))
                    .collect();
                chart.draw_series(bars).map_err(err)?;
                let drawn =
                    chart.draw_series(points.into_iter().map(|p| Circle::new(p, 3, colour.filled()))).map_err(err)?;
                if !s.label.is_empty() {
                    drawn.label(s.label.clone()).legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .position(emptiest_corner(series, (x0, x1), (y0 - pad, y1 + pad)))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// The corner of the plot with the fewest points of `series` in it, for the legend.
fn emptiest_corner(series: &[Series], (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let mut counts = [0usize; 4];
    for p in series.iter().flat_map(|s| &s.points) {
        let (u, v) = ((p.0 - x0) / (x1 - x0), (p.1 - y0) / (y1 - y0));
        if !(u.is_finite() && v.is_finite()) {
            continue;
        }
        let (left, right, low, high) = (u < 0.45, u > 0.55, v < 0.4, v > 0.6);
        counts[0] += usize::from(left && high);
        counts[1] += usize::from(right && high);
        counts[2] += usize::from(left && low);
        counts[3] += usize::from(right && low);
    }
    let corners = [
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::LowerRight,
    ];
    // ties go to the upper right, plotters' usual place
    let order = [1, 0, 3, 2];
    let best = order.iter().min_by_key(|&&k| counts[k]).copied().unwrap_or(1);
    corners[best].clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_runs_from_purple_to_yellow() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
    }
}
