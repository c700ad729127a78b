//! Pictures, drawn in-process with plotters and an embedded DejaVu Sans
//! (no system fonts needed): each figure is written as PNG and SVG.
//!
//! - the averaged velocity field as arrows over a colour map of density or
//!   temperature (the paper's Fig. 1);
//! - a strip of windows of the mass flux field (the paper's Fig. 4);
//! - the density and temperature profiles versus height.

pub mod movie;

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

/// A tick or colour-bar label of `v` on an axis spanning `span`: the
/// fewest decimals that tell ticks about a tenth of the span apart, no
/// trailing zeros or dot, never `-0`; powers of ten written out as
/// `1.5e-5` only where decimals would need more than five places.
pub fn tick(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let span = if span.is_finite() && span > 0.0 { span } else { v.abs().max(1.0) };
    let step = span / 10.0;
    // a value a hundredth of a step from zero is the zero tick
    if v.abs() < 1e-2 * step {
        return "0".into();
    }
    let decimals = (-(step.log10().floor()) as i64).max(0);
    let text = if decimals > 5 || v.abs() >= 1e6 {
        let digits = ((v.abs().log10().floor() - step.log10().floor()) as i64).clamp(0, 4) as usize;
        let t = format!("{v:.digits$e}");
        let (mantissa, exponent) = t.split_once('e').unwrap_or((&t, "0"));
        format!("{}e{exponent}", trim_zeros(mantissa))
    } else {
        trim_zeros(&format!("{v:.*}", decimals as usize))
    };
    if text == "-0" { "0".into() } else { text }
}

fn trim_zeros(text: &str) -> String {
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text.to_string() }
}

/// A round value (1, 2 or 5 times a power of ten) no larger than `v`.
fn round_down(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 0.0;
    }
    let p = 10f64.powf(v.log10().floor());
    let m = v / p;
    p * if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    }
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
    // one number format for the whole bar: decimals from its span
    let span = hi - lo;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_label_formatter(&|v| tick(*v, span))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|k| {
        let (a, b) = (lo + (hi - lo) * k as f64 / steps as f64, lo + (hi - lo) * (k + 1) as f64 / steps as f64);
        Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
    }))
    .map_err(err)?;
    Ok(())
}

/// How a field picture is scaled: the colour range of the background, the
/// arrows' length per unit of the arrow quantity (σ per unit), and what the
/// arrow-scale key says. Pictures drawn side by side share one.
#[derive(Clone, Debug)]
pub struct FieldLook {
    pub range: (f64, f64),
    pub arrow_scale: f64,
    /// The key's quantity and unit, e.g. "u in √(T_base/m)".
    pub arrow_label: String,
    /// The largest arrow quantity, for the key's round value.
    pub arrow_max: f64,
}

impl FieldLook {
    /// The colour range of `backgrounds` and arrows that make the fastest
    /// cell of any of `arrows` span 0.9 cells.
    pub fn fitting(
        grid: &crate::observe::grid::Grid,
        backgrounds: &[&[f64]],
        arrows: &[(&[f64], &[f64])],
        arrow_label: &str,
    ) -> FieldLook {
        let all: Vec<f64> = backgrounds.iter().flat_map(|b| b.iter().copied()).collect();
        let umax = arrows
            .iter()
            .flat_map(|(ux, uy)| ux.iter().zip(uy.iter()).map(|(a, b)| a.hypot(*b)))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        FieldLook {
            range: finite_range(&all),
            arrow_scale: if umax > 0.0 { 0.9 * grid.dx().min(grid.dy()) / umax } else { 0.0 },
            arrow_label: arrow_label.to_string(),
            arrow_max: umax,
        }
    }
}

/// An arrow from (x0, y0) to (x1, y1) in the chart's coordinates, with a
/// head of two strokes at ±25° back from the tip.
fn arrow_path(x0: f64, y0: f64, x1: f64, y1: f64) -> [Vec<(f64, f64)>; 2] {
    let (ax, ay) = (x1 - x0, y1 - y0);
    let len = ax.hypot(ay);
    let shaft = vec![(x0, y0), (x1, y1)];
    if len <= 1e-12 {
        return [shaft, vec![]];
    }
    let (ux, uy) = (ax / len, ay / len);
    let h = 0.3 * len;
    let (c25, s25) = (0.906, 0.423);
    let left = (x1 - h * (ux * c25 - uy * s25), y1 - h * (uy * c25 + ux * s25));
    let right = (x1 - h * (ux * c25 + uy * s25), y1 - h * (uy * c25 - ux * s25));
    [shaft, vec![left, (x1, y1), right]]
}

/// A chart of the box, x and y in σ from 0 to `width` and `height`, axes
/// drawn (field pictures and the disks movie).
fn box_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    width: f64,
    height: f64,
) -> Result<
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>,
    String,
> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .margin_right(18)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..width, 0.0..height)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(5)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v, width))
        .y_label_formatter(&|v| tick(*v, height))
        .x_desc("x / σ")
        .y_desc("y / σ")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// Arrows of a vector field over a colour map of `background` on the plot
/// part of `area`; the colour bar and the arrow key go to `bar` when given.
#[allow(clippy::too_many_arguments)]
fn draw_field<DB: DrawingBackend>(
    main: &DrawingArea<DB, Shift>,
    bar: Option<&DrawingArea<DB, Shift>>,
    field: &Field,
    ux: &[f64],
    uy: &[f64],
    background: &[f64],
    label: &str,
    title: &str,
    look: &FieldLook,
) -> PlotResult {
    let g = field.grid;
    let mut chart = box_chart(main, title, g.width, g.height)?;
    let (lo, hi) = look.range;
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
    let style = WHITE.stroke_width(2);
    for c in 0..g.cells() {
        let (i, j) = (c % g.nx, c / g.nx);
        let (cx, cy) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dy);
        let (ax, ay) = (ux[c] * look.arrow_scale, uy[c] * look.arrow_scale);
        if !(ax.is_finite() && ay.is_finite()) || look.arrow_scale == 0.0 {
            continue;
        }
        let paths = arrow_path(cx - 0.5 * ax, cy - 0.5 * ay, cx + 0.5 * ax, cy + 0.5 * ay);
        chart
            .draw_series(paths.into_iter().filter(|p| !p.is_empty()).map(|p| PathElement::new(p, style)))
            .map_err(err)?;
    }
    if let Some(bar) = bar {
        colour_bar(bar, label, lo, hi, &|t| viridis((t - lo) / (hi - lo)))?;
        // the arrow-scale key under the bar: a round value's arrow at the
        // plot's scale (pixels per σ from the plotting area)
        let px_per_sigma = chart.plotting_area().dim_in_pixel().0 as f64 / g.width;
        let key = round_down(look.arrow_max);
        let length = key * look.arrow_scale * px_per_sigma;
        if key > 0.0 && length >= 4.0 {
            let (bw, bh) = bar.dim_in_pixel();
            let y = bh as f64 - 18.0;
            let x0 = ((bw as f64 - length) / 2.0).max(2.0);
            let [shaft, head] = arrow_path(x0, y, x0 + length, y);
            let to_px = |p: Vec<(f64, f64)>| {
                p.into_iter().map(|(x, y)| (x.round() as i32, y.round() as i32)).collect::<Vec<_>>()
            };
            bar.draw(&PathElement::new(to_px(shaft), BLACK.stroke_width(2))).map_err(err)?;
            bar.draw(&PathElement::new(to_px(head), BLACK.stroke_width(2))).map_err(err)?;
            let font = ("sans-serif", 11).into_font().color(&BLACK);
            bar.draw(&Text::new(tick(key, key), (x0 as i32, y as i32 - 16), font.clone())).map_err(err)?;
            bar.draw(&Text::new(look.arrow_label.clone(), (2, y as i32 + 5), font)).map_err(err)?;
        }
    }
    Ok(())
}

/// A field picture with its colour bar and arrow key on the right.
#[allow(clippy::too_many_arguments)]
fn draw_field_with_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    field: &Field,
    ux: &[f64],
    uy: &[f64],
    background: &[f64],
    label: &str,
    title: &str,
    look: &FieldLook,
) -> PlotResult {
    area.fill(&WHITE).map_err(err)?;
    let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 120);
    draw_field(&main, Some(&bar), field, ux, uy, background, label, title, look)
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
    let look = FieldLook::fitting(&field.grid, &[background], &[(&field.ux, &field.uy)], "u in √(T_base/m)");
    both_formats(
        dir,
        name,
        (900, 780),
        &|backend| with_area!(backend, area => draw_field_with_bar(&area, field, &field.ux, &field.uy, background, label, title, &look)),
    )
}

/// One averaging window's fields on the main grid.
#[derive(Clone, Copy)]
pub struct WindowFields<'a> {
    pub index: usize,
    /// What the panel's title says of its time, e.g. "cycle 12".
    pub when: &'a str,
    pub ux: &'a [f64],
    pub uy: &'a [f64],
    pub density: &'a [f64],
}

/// The per-window fields of a run, `[window][cell]`, the windows' end
/// times, and the fine roll series (J(x) per block of samples; empty in a
/// box).
#[derive(Clone, Copy)]
pub struct WindowSeries<'a> {
    pub ux: &'a [Vec<f64>],
    pub uy: &'a [Vec<f64>],
    pub density: &'a [Vec<f64>],
    pub time: &'a [f64],
    pub roll_time: &'a [f64],
    pub roll_flux: &'a [Vec<f64>],
}

/// Mass flux fields n u of several windows side by side (the paper's
/// Fig. 4), on one colour scale of density and one arrow scale, with one
/// colour bar and arrow key.
pub fn window_strip(dir: &Path, name: &str, field: &Field, windows: &[WindowFields], title: &str) -> PlotResult {
    let panels = windows.len().max(1) as u32;
    let fluxes: Vec<(Vec<f64>, Vec<f64>)> = windows
        .iter()
        .map(|w| {
            (
                w.ux.iter().zip(w.density).map(|(u, n)| u * n).collect(),
                w.uy.iter().zip(w.density).map(|(u, n)| u * n).collect(),
            )
        })
        .collect();
    let backgrounds: Vec<&[f64]> = windows.iter().map(|w| w.density).collect();
    let arrows: Vec<(&[f64], &[f64])> = fluxes.iter().map(|(a, b)| (a.as_slice(), b.as_slice())).collect();
    let look = FieldLook::fitting(&field.grid, &backgrounds, &arrows, "n u in √(T_base/m)/σ²");
    let aspect = field.grid.height / field.grid.width;
    let panel_width = 430u32;
    let height = ((panel_width as f64 - 60.0) * aspect + 110.0).clamp(250.0, 900.0) as u32;
    both_formats(dir, name, (panel_width * panels + 130, height), &|backend| {
        with_area!(backend, area => {
            area.fill(&WHITE).map_err(err)?;
            let (strip, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 130);
            let (header, strip) = strip.split_vertically(28);
            header
                .draw(&Text::new(title.to_string(), (10, 6), ("sans-serif", 18).into_font().color(&BLACK)))
                .map_err(err)?;
            let cells = strip.split_evenly((1, windows.len().max(1)));
            for (k, ((panel, w), (fx, fy))) in cells.iter().zip(windows).zip(&fluxes).enumerate() {
                // the bar and key once, beside the last panel
                let last = k + 1 == windows.len();
                let bar = if last { Some(&bar) } else { None };
                draw_field(panel, bar, field, fx, fy, w.density, field.density_unit(), w.when, &look)?;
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
                let look = FieldLook::fitting(&field.grid, &[&s.area_fraction], &[(&field.ux, &field.uy)], "u in √(T_base/m)");
                draw_field_with_bar(panel, field, &field.ux, &field.uy, &s.area_fraction, &format!("φ {name}"), &format!("{title}: {name}"), &look)?;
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
            .build_cartesian_2d(-0.02 * top..top * 1.02, (lo * 0.95).min(0.0)..hi * 1.05)
            .map_err(err)?;
        let (xs, ys) = (top, hi * 1.05 - (lo * 0.95).min(0.0));
        chart
            .configure_mesh()
            .x_desc("height y / σ")
            .y_desc(y_desc)
            .x_label_formatter(&|v| tick(*v, xs))
            .y_label_formatter(&|v| tick(*v, ys))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        Ok::<_, String>(chart)
    };
    let n = series(|r| r.density);
    let unit = if rows.iter().any(|r| r.temperature_z.is_some()) { "n σ³" } else { "n σ²" };
    let mut chart =
        panel(&left, "density", &format!("number density {unit}"), &n.iter().map(|p| p.1).collect::<Vec<_>>())?;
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

/// Choices for the pictures of one run.
#[derive(Clone, Copy, Debug)]
pub struct PictureOptions {
    /// Cycles per averaging window of the run.
    pub window_cycles: u64,
    /// Cycles between the panels of windows-mass-flux; None: the paper's
    /// 12 where four panels fit, else spread over the run.
    pub strip_every_cycles: Option<u64>,
}

impl Default for PictureOptions {
    fn default() -> Self {
        PictureOptions { window_cycles: 1, strip_every_cycles: None }
    }
}

/// The windows of the strip: four (or fewer) ending with the last,
/// `every` windows apart, or spread evenly when they do not fit.
pub fn strip_windows(total: usize, every: Option<usize>) -> Vec<usize> {
    if total == 0 {
        return vec![];
    }
    let count = total.min(4);
    match every.filter(|&e| e > 0 && (count - 1) * e < total) {
        Some(e) => (0..count).rev().map(|k| total - 1 - k * e).collect(),
        None => (0..count).map(|k| k * (total - 1) / (count - 1).max(1)).collect(),
    }
}

/// Every picture of one run: the velocity field over density and over
/// temperature, the profiles, and (periodic channel) a strip of four windows
/// of the mass flux and the space-time picture of J(x).
pub fn run_pictures(
    dir: &Path,
    field: &Field,
    windows: WindowSeries,
    periodic: bool,
    title: &str,
    options: PictureOptions,
) -> Result<Vec<String>, String> {
    let mut written = vec![];
    velocity_field(
        dir,
        "velocity-density",
        field,
        &field.number_density,
        field.density_unit(),
        &format!("{title}: u over density"),
    )?;
    written.push("velocity-density".to_string());
    velocity_field(
        dir,
        "velocity-temperature",
        field,
        &field.temperature,
        "T / T_base",
        &format!("{title}: u over temperature"),
    )?;
    written.push("velocity-temperature".to_string());
    profiles(dir, "profiles", &field.profiles(), title)?;
    written.push("profiles".to_string());
    let total = windows.ux.len();
    if periodic && total > 0 {
        let wc = options.window_cycles.max(1);
        let every_cycles = options.strip_every_cycles.unwrap_or(12);
        let every = every_cycles.is_multiple_of(wc).then_some((every_cycles / wc) as usize);
        let picks = strip_windows(total, every);
        let labels: Vec<String> = picks
            .iter()
            .map(|&w| {
                let t = windows.time.get(w).map_or(String::new(), |t| format!(", t = {t:.0}"));
                format!("cycle {}{t}", (w as u64 + 1) * wc)
            })
            .collect();
        let panels: Vec<WindowFields> = picks
            .iter()
            .zip(&labels)
            .map(|(&w, when)| WindowFields {
                index: w,
                when,
                ux: &windows.ux[w],
                uy: &windows.uy[w],
                density: &windows.density[w],
            })
            .collect();
        let spacing = if picks.len() > 1 { (picks[1] - picks[0]) as u64 * wc } else { 0 };
        window_strip(
            dir,
            "windows-mass-flux",
            field,
            &panels,
            &format!("{title}: mass flux n u in windows of {wc} cycle(s), {spacing} cycles apart"),
        )?;
        written.push("windows-mass-flux".to_string());
        let (times, flux): (Vec<f64>, Vec<Vec<f64>>) = if windows.roll_flux.is_empty() {
            // files from before the fine series: the windows
            let rows = windows
                .uy
                .iter()
                .zip(windows.density)
                .map(|(u, n)| crate::observe::rolls::column_flux(&field.grid, u, n))
                .collect();
            (windows.time.to_vec(), rows)
        } else {
            (windows.roll_time.to_vec(), windows.roll_flux.to_vec())
        };
        space_time(dir, "space-time", field.grid.width, &times, &flux, title)?;
        written.push("space-time".to_string());
    }
    Ok(written)
}

/// Blue (negative) through white to red (positive), for signed fields.
pub fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let mix = |a: f64, b: f64, f: f64| (a + (b - a) * f).round() as u8;
    if t < 0.0 {
        RGBColor(mix(255.0, 33.0, -t), mix(255.0, 102.0, -t), mix(255.0, 172.0, -t))
    } else {
        RGBColor(mix(255.0, 178.0, t), mix(255.0, 24.0, t), mix(255.0, 43.0, t))
    }
}

/// Rows of the space-time picture at most.
pub const SPACE_TIME_ROWS: usize = 400;

/// Consecutive blocks of the fine series averaged `k` at a time so that at
/// most `max_rows` rows remain (a last partial group is dropped), each minus
/// its mean over x; the times are each group's last. The space-time picture
/// and the channel's movie both draw these.
pub fn block_rows(times: &[f64], rows: &[Vec<f64>], max_rows: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = rows.len().min(times.len());
    let k = n.div_ceil(max_rows.max(1)).max(1);
    let groups = n / k;
    let mut out_t = Vec::with_capacity(groups);
    let mut out = Vec::with_capacity(groups);
    for g in 0..groups {
        let block = &rows[g * k..(g + 1) * k];
        let columns = block[0].len();
        let mean: Vec<f64> = (0..columns).map(|c| block.iter().map(|r| r[c]).sum::<f64>() / k as f64).collect();
        let level = mean.iter().sum::<f64>() / columns.max(1) as f64;
        out.push(mean.iter().map(|v| v - level).collect());
        out_t.push(times[(g + 1) * k - 1]);
    }
    (out_t, out)
}

/// A space-time diagram of J(x) minus its mean over x (the whole gas
/// bouncing on the base would hide the rolls): time upwards, consecutive
/// blocks of the fine series at `times` averaged into at most
/// [`SPACE_TIME_ROWS`] rows ([`block_rows`]), one column per grid
/// column, on a symmetric colour scale. Travelling rolls draw slanted
/// stripes.
pub fn space_time(dir: &Path, name: &str, width: f64, times: &[f64], rows: &[Vec<f64>], title: &str) -> PlotResult {
    let (times, rows) = block_rows(times, rows, SPACE_TIME_ROWS);
    let times = times.as_slice();
    let columns = rows.first().map_or(0, Vec::len);
    let scale = rows.iter().flatten().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    // each row spans from the previous row's time to its own
    let step = if times.len() > 1 { (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64 } else { 1.0 };
    let (t0, t1) = match (times.first(), times.last()) {
        (Some(&a), Some(&b)) if b > a => (a - step, b),
        _ => (0.0, rows.len().max(1) as f64),
    };
    let full_title = format!("{title}: J(x) − mean, column vertical mass flux");
    both_formats(dir, name, (780, 680), &|backend| {
        with_area!(backend, area => {
            area.fill(&WHITE).map_err(err)?;
            let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 110);
            let mut chart = ChartBuilder::on(&main)
                .caption(&full_title, ("sans-serif", 16))
                .margin(10)
                .margin_right(18)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(0.0..width, t0..t1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(6)
                .y_labels(8)
                .x_label_formatter(&|v| tick(*v, width))
                .y_label_formatter(&|v| tick(*v, t1 - t0))
                .x_desc("x / σ")
                .y_desc("time t / (σ √(m/T_base))")
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(err)?;
            let dx = width / columns.max(1) as f64;
            chart
                .draw_series(rows.iter().enumerate().flat_map(|(w, row)| {
                    let top = times.get(w).copied().unwrap_or(w as f64 + 1.0);
                    row.iter().enumerate().map(move |(i, v)| {
                        let colour = if v.is_finite() { diverging(v / scale) } else { WHITE };
                        Rectangle::new([(i as f64 * dx, top - step), ((i + 1) as f64 * dx, top)], colour.filled())
                    })
                }))
                .map_err(err)?;
            colour_bar(&bar, "J, √(T_base/m)/σ", -scale, scale, &|v| diverging(v / scale))?;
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
#[derive(Clone)]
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
    // room around the data: no marker cut in half at an edge
    let (xpad, pad) = (0.03 * (x1 - x0), 0.05 * (y1 - y0));
    let (x0, x1) = (x0 - xpad, x1 + xpad);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(14)
        .margin_right(24)
        // room under the axis for the note on error bars
        .margin_bottom(30)
        .x_label_area_size(42)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(err)?;
    let (xs_span, ys_span) = (x1 - x0, y1 - y0 + 2.0 * pad);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|v| tick(*v, xs_span))
        .y_label_formatter(&|v| tick(*v, ys_span))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    // error bars shorter than a marker's radius are not seen: say so
    let plot_height = chart.plotting_area().dim_in_pixel().1 as f64;
    let note = error_bar_note(series, ys_span / plot_height.max(1.0));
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
    if let Some(note) = note {
        let (_, h) = area.dim_in_pixel();
        area.draw(&Text::new(note, (90, h as i32 - 22), ("sans-serif", 12).into_font().color(&BLACK))).map_err(err)?;
    }
    Ok(())
}

/// Marker radius of measured points, in pixels.
const MARKER: f64 = 3.0;

/// What the figure must say about its error bars: measured series whose
/// bars are all within the markers, or that have none.
pub fn error_bar_note(series: &[Series], units_per_pixel: f64) -> Option<String> {
    let measured: Vec<&Series> = series.iter().filter(|s| s.style == Style::Points && !s.points.is_empty()).collect();
    let hidden: Vec<&str> = measured
        .iter()
        .filter(|s| {
            !s.errors.is_empty() && s.errors.iter().filter(|e| e.is_finite()).all(|e| e / units_per_pixel <= MARKER)
        })
        .map(|s| s.label.as_str())
        .collect();
    let none: Vec<&str> = measured.iter().filter(|s| s.errors.is_empty()).map(|s| s.label.as_str()).collect();
    let mut parts = Vec::new();
    let list = |v: &[&str]| v.iter().filter(|l| !l.is_empty()).map(|l| format!("“{l}”")).collect::<Vec<_>>().join(", ");
    if !hidden.is_empty() {
        let all = hidden.len() == measured.len();
        parts.push(if all {
            "error bars (one standard error) are smaller than the markers".to_string()
        } else {
            format!("error bars of {} are smaller than the markers", list(&hidden))
        });
    }
    if !none.is_empty() {
        parts.push(format!("no error bars on {}", list(&none)));
    }
    (!parts.is_empty()).then(|| parts.join("; "))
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
    fn ticks_have_no_negative_zero_no_needless_decimals_and_one_format_per_span() {
        assert_eq!(tick(-0.0, 1.0), "0");
        assert_eq!(tick(-1e-17, 0.2), "0");
        assert_eq!(tick(10.0, 50.0), "10");
        assert_eq!(tick(0.30000000000000004, 1.0), "0.3");
        assert_eq!(tick(1.0, 1.0), "1");
        assert_eq!(tick(-0.25, 0.5), "-0.25");
        assert_eq!(tick(0.0012, 0.004), "0.0012");
        assert_eq!(tick(1.5e-6, 4e-6), "1.5e-6");
        assert_eq!(tick(38000.0, 10000.0), "38000");
        for v in [-3.0, -1.0, 0.0, 2.0] {
            let t = tick(v * 0.1, 0.6);
            assert!(!t.contains("·") && !t.ends_with(".0") && t != "-0", "{t}");
        }
    }

    #[test]
    fn the_strip_takes_four_windows_twelve_apart_ending_with_the_last_or_spreads_them() {
        assert_eq!(strip_windows(80, Some(12)), vec![43, 55, 67, 79]);
        assert_eq!(strip_windows(30, Some(12)), vec![0, 9, 19, 29]);
        assert_eq!(strip_windows(3, Some(1)), vec![0, 1, 2]);
        assert_eq!(strip_windows(0, None), Vec::<usize>::new());
    }

    #[test]
    fn space_time_rows_average_blocks_and_remove_the_mean_over_x() {
        let times: Vec<f64> = (0..1000).map(|k| k as f64).collect();
        let rows: Vec<Vec<f64>> = (0..1000).map(|k| vec![k as f64, k as f64 + 2.0]).collect();
        let (t, r) = block_rows(&times, &rows, SPACE_TIME_ROWS);
        // 1000 blocks, 3 per row: 333 rows, the last block dropped
        assert_eq!(r.len(), 333);
        assert_eq!(t[0], 2.0);
        assert_eq!(r[0], vec![-1.0, 1.0]);
        let (t, r) = block_rows(&times[..10], &rows[..10], SPACE_TIME_ROWS);
        assert_eq!((t.len(), r.len()), (10, 10));
    }

    #[test]
    fn the_error_bar_note_names_bars_within_the_markers_and_series_without_bars() {
        let points = vec![(0.0, 1.0), (1.0, 2.0)];
        let small = Series::new("Δ", points.clone(), Style::Points, BLUE).with_errors(vec![0.001, 0.002]);
        let big = Series::new("Φ", points.clone(), Style::Points, RED).with_errors(vec![0.5, 0.5]);
        let bare = Series::new("MD", points.clone(), Style::Points, BLACK);
        let theory = Series::new("theory", points, Style::Line, BLACK);
        // 0.01 units per pixel: 0.002 is 0.2 px, 0.5 is 50 px
        assert_eq!(
            error_bar_note(&[small.clone(), theory], 0.01).as_deref(),
            Some("error bars (one standard error) are smaller than the markers")
        );
        assert_eq!(error_bar_note(std::slice::from_ref(&big), 0.01), None);
        let note = error_bar_note(&[small, big, bare], 0.01).unwrap();
        assert!(note.contains("“Δ”") && note.contains("no error bars on “MD”"), "{note}");
    }

    #[test]
    fn viridis_runs_from_purple_to_yellow() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
    }
}
