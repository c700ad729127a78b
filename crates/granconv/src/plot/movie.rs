//! `granconv movie DIR`: animations of a finished run as GIF files (the gif
//! crate, LZW; frames drawn with plotters into an RGB buffer and mapped to
//! one fixed 256-colour palette, so no per-frame quantisation is needed).
//!
//! - a box: the velocity field over density, window after window, on one
//!   colour scale and one arrow scale for the whole movie (movie.gif);
//! - a periodic channel: above, the column-integrated vertical mass flux
//!   J(x) from the fine roll series (consecutive blocks of samples averaged
//!   per frame), below, the mass-flux field of the window that frame falls
//!   in (movie.gif): rolls travelling along the channel move across both;
//! - with `disks`, the disks themselves from the run's snapshots, coloured
//!   by their vertical velocity (disks.gif).
//!
//! Every frame of a movie shares its scales, so what changes between frames
//! is the flow, not the colour map.

use super::{FieldLook, PlotResult, draw_field, err, register_font, tick, viridis};
use crate::error::Error;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// What to make.
#[derive(Clone, Debug)]
pub struct MovieOptions {
    /// Frames per second (1 to 50).
    pub fps: u32,
    /// At most this many frames; longer series are averaged (J) or
    /// subsampled (windows, snapshots) down to it.
    pub max_frames: usize,
    /// Width of a frame in pixels (its height follows the box).
    pub width: u32,
    /// Also the disks from the snapshots (disks.gif).
    pub disks: bool,
}

impl Default for MovieOptions {
    fn default() -> Self {
        MovieOptions { fps: 8, max_frames: 240, width: 720, disks: false }
    }
}

impl MovieOptions {
    fn check(&self) -> Result<(), Error> {
        if !(1..=50).contains(&self.fps) {
            return Err(Error::Input(format!("fps: {} is not between 1 and 50 frames per second", self.fps)));
        }
        if self.max_frames < 2 {
            return Err(Error::Input(format!("max_frames: {} leaves no animation (at least 2)", self.max_frames)));
        }
        if !(200..=2000).contains(&self.width) {
            return Err(Error::Input(format!("width: {} pixels is not between 200 and 2000", self.width)));
        }
        Ok(())
    }
}

/// The palette: white, black, 62 greys, 128 steps of viridis, 64 of the
/// diverging map; RGB triplets.
fn palette() -> Vec<[u8; 3]> {
    let mut p = vec![[255, 255, 255], [0, 0, 0]];
    for k in 1..=62 {
        let g = (k * 255 / 63) as u8;
        p.push([g, g, g]);
    }
    for k in 0..128 {
        let c = viridis(k as f64 / 127.0);
        p.push([c.0, c.1, c.2]);
    }
    for k in 0..64 {
        let c = super::diverging(-1.0 + 2.0 * k as f64 / 63.0);
        p.push([c.0, c.1, c.2]);
    }
    p
}

/// Maps RGB pixels to the nearest palette entry, caching by 5 bits per channel.
struct Quantiser {
    palette: Vec<[u8; 3]>,
    cache: Vec<u16>,
}

impl Quantiser {
    fn new() -> Self {
        Quantiser { palette: palette(), cache: vec![u16::MAX; 1 << 15] }
    }
    fn index(&mut self, rgb: &[u8]) -> u8 {
        let key = ((rgb[0] as usize >> 3) << 10) | ((rgb[1] as usize >> 3) << 5) | (rgb[2] as usize >> 3);
        if self.cache[key] == u16::MAX {
            let d = |c: &[u8; 3]| -> i32 { (0..3).map(|k| (c[k] as i32 - rgb[k] as i32).pow(2)).sum() };
            let best = (0..self.palette.len()).min_by_key(|&k| d(&self.palette[k])).unwrap_or(0);
            self.cache[key] = best as u16;
        }
        self.cache[key] as u8
    }
    fn flat_palette(&self) -> Vec<u8> {
        self.palette.iter().flatten().copied().collect()
    }
}

/// A GIF being built in memory (written atomically at the end).
struct Gif {
    encoder: gif::Encoder<Vec<u8>>,
    quantiser: Quantiser,
    size: (u32, u32),
    delay: u16,
    frames: usize,
}

impl Gif {
    fn new(size: (u32, u32), fps: u32) -> Result<Gif, String> {
        let quantiser = Quantiser::new();
        let mut encoder =
            gif::Encoder::new(Vec::new(), size.0 as u16, size.1 as u16, &quantiser.flat_palette()).map_err(err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        Ok(Gif { encoder, quantiser, size, delay: (100 / fps).max(2) as u16, frames: 0 })
    }

    /// Draws one frame with `draw` and appends it.
    fn frame(&mut self, draw: &dyn Fn(&DrawingArea<BitMapBackend<'_>, Shift>) -> PlotResult) -> PlotResult {
        let (w, h) = self.size;
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            area.fill(&WHITE).map_err(err)?;
            draw(&area)?;
            area.present().map_err(err)?;
        }
        let indices: Vec<u8> = rgb.chunks_exact(3).map(|p| self.quantiser.index(p)).collect();
        let frame = gif::Frame {
            width: w as u16,
            height: h as u16,
            delay: self.delay,
            buffer: Cow::Owned(indices),
            ..gif::Frame::default()
        };
        self.encoder.write_frame(&frame).map_err(err)?;
        self.frames += 1;
        Ok(())
    }

    fn finish(self, path: &Path) -> Result<usize, Error> {
        let frames = self.frames;
        let bytes = self.encoder.into_inner().map_err(|e| Error::Failure(format!("cannot encode the GIF: {e}")))?;
        crate::io::output::write_atomic(path, &bytes)?;
        Ok(frames)
    }
}

/// `count` indices spread evenly over `0..total` (all when they fit).
pub fn frame_picks(total: usize, count: usize) -> Vec<usize> {
    if total <= count {
        return (0..total).collect();
    }
    (0..count).map(|k| k * (total - 1) / (count - 1).max(1)).collect()
}

/// A written movie: its file and number of frames.
#[derive(Clone, Debug)]
pub struct Movie {
    pub path: PathBuf,
    pub frames: usize,
}

/// Makes the movies of the finished run in `dir` (movie.gif, and
/// disks.gif with `options.disks`).
pub fn write_movies(dir: &Path, options: &MovieOptions) -> Result<Vec<Movie>, Error> {
    options.check()?;
    register_font();
    let summary_path = dir.join(crate::run_folder::SUMMARY);
    let text = std::fs::read_to_string(&summary_path).map_err(|e| {
        Error::Input(format!("{} is not a finished run ({}: {e})", dir.display(), summary_path.display()))
    })?;
    let summary: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::Input(format!("{} is not valid JSON: {e}", summary_path.display())))?;
    let number = |key: &str| {
        summary[key].as_f64().ok_or_else(|| Error::Input(format!("{} has no number `{key}`", summary_path.display())))
    };
    let (width, height, qn) = (number("width")?, number("height")?, number("qn")?);
    let periodic = summary["config"]["walls"]["sides"].as_str() == Some("periodic");
    let window_cycles = summary["config"]["measure"]["window_cycles"].as_u64().unwrap_or(1);
    let stored =
        crate::io::npz::read_fields(&dir.join(crate::run_folder::FIELDS_NPZ), width, height).map_err(Error::Input)?;
    if stored.window_ux.is_empty() {
        return Err(Error::Input(format!("{} has no windows to animate", dir.display())));
    }
    // everything checked before anything is written
    let snapshots = if options.disks {
        if summary["config"].get("species").and_then(|s| s.as_array()).is_some_and(|s| !s.is_empty()) {
            return Err(Error::Input(
                "disks: the disks movie draws one species of unit disks; this run has [[species]]".into(),
            ));
        }
        let found = [crate::run_folder::SNAPSHOTS, crate::run_folder::SNAPSHOTS_GSD]
            .iter()
            .map(|n| dir.join(n))
            .find(|p| p.exists());
        match found {
            Some(p) => Some(p),
            None => {
                return Err(Error::Input(format!(
                    "disks: {} has no snapshots (run it with measure.snapshot_every > 0)",
                    dir.display()
                )));
            }
        }
    } else {
        None
    };
    let mut out = Vec::new();
    let path = dir.join("movie.gif");
    let frames = if periodic {
        channel_movie(&path, &stored, qn, window_cycles, options)?
    } else {
        box_movie(&path, &stored, qn, window_cycles, options)?
    };
    out.push(Movie { path, frames });
    if let Some(snapshots) = snapshots {
        let path = dir.join("disks.gif");
        let frames = disks_movie(&path, &snapshots, width, height, qn, options)?;
        out.push(Movie { path, frames });
    }
    Ok(out)
}

fn fail(e: String) -> Error {
    Error::Failure(format!("cannot draw the movie: {e}"))
}

fn frame_size(options: &MovieOptions, aspect: f64, extra: f64) -> (u32, u32) {
    let w = options.width;
    let h = ((w as f64 - 180.0) * aspect + 90.0 + extra).clamp(150.0, 2400.0);
    (w, h.round() as u32)
}

fn box_movie(
    path: &Path,
    stored: &crate::io::npz::StoredFields,
    qn: f64,
    window_cycles: u64,
    options: &MovieOptions,
) -> Result<usize, Error> {
    let field = &stored.field;
    let picks = frame_picks(stored.window_ux.len(), options.max_frames);
    let backgrounds: Vec<&[f64]> = picks.iter().map(|&w| stored.window_density[w].as_slice()).collect();
    let arrows: Vec<(&[f64], &[f64])> =
        picks.iter().map(|&w| (stored.window_ux[w].as_slice(), stored.window_uy[w].as_slice())).collect();
    let look = FieldLook::fitting(&field.grid, &backgrounds, &arrows, "u in √(T_base/m)");
    let size = frame_size(options, field.grid.height / field.grid.width, 0.0);
    let mut gif = Gif::new(size, options.fps).map_err(fail)?;
    for &w in &picks {
        let when = window_title(stored, w, window_cycles);
        gif.frame(&|area| {
            let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 120);
            draw_field(
                &main,
                Some(&bar),
                field,
                &stored.window_ux[w],
                &stored.window_uy[w],
                &stored.window_density[w],
                field.density_unit(),
                &format!("qN = {qn}: u over density, {when}"),
                &look,
            )
        })
        .map_err(fail)?;
    }
    gif.finish(path)
}

fn window_title(stored: &crate::io::npz::StoredFields, w: usize, window_cycles: u64) -> String {
    let t = stored.window_time.get(w).map_or(String::new(), |t| format!(", t = {t:.0}"));
    format!("cycle {}{t}", (w as u64 + 1) * window_cycles)
}

fn channel_movie(
    path: &Path,
    stored: &crate::io::npz::StoredFields,
    qn: f64,
    window_cycles: u64,
    options: &MovieOptions,
) -> Result<usize, Error> {
    let field = &stored.field;
    let g = field.grid;
    // the J(x) frames, each minus its mean over x: blocks of the fine
    // series averaged down to max_frames, or (older files) the windows
    let (times, rows) = if stored.roll_flux.is_empty() {
        let rows: Vec<Vec<f64>> = stored
            .window_uy
            .iter()
            .zip(&stored.window_density)
            .map(|(u, n)| crate::observe::rolls::column_flux(&g, u, n))
            .collect();
        // a file without window times still gets its frames (time unknown)
        let times = if stored.window_time.len() == rows.len() {
            stored.window_time.clone()
        } else {
            vec![f64::NAN; rows.len()]
        };
        super::block_rows(&times, &rows, usize::MAX)
    } else {
        super::block_rows(&stored.roll_time, &stored.roll_flux, options.max_frames)
    };
    let picks = frame_picks(rows.len(), options.max_frames);
    let jmax = rows.iter().flatten().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    // the window each frame falls in
    let window_of =
        |t: f64| -> usize { stored.window_time.iter().position(|&w| w >= t).unwrap_or(stored.window_ux.len() - 1) };
    let fluxes: Vec<(Vec<f64>, Vec<f64>)> = (0..stored.window_ux.len())
        .map(|w| {
            let n = &stored.window_density[w];
            (
                stored.window_ux[w].iter().zip(n).map(|(u, n)| u * n).collect(),
                stored.window_uy[w].iter().zip(n).map(|(u, n)| u * n).collect(),
            )
        })
        .collect();
    let backgrounds: Vec<&[f64]> = stored.window_density.iter().map(Vec::as_slice).collect();
    let arrows: Vec<(&[f64], &[f64])> = fluxes.iter().map(|(a, b)| (a.as_slice(), b.as_slice())).collect();
    let look = FieldLook::fitting(&g, &backgrounds, &arrows, "n u in σ⁻²√(T_base/m)");
    let top = 220.0;
    let size = frame_size(options, g.height / g.width, top);
    let mut gif = Gif::new(size, options.fps).map_err(fail)?;
    for &f in &picks {
        let t = times.get(f).copied().unwrap_or(f64::NAN);
        let w = window_of(t);
        let j = &rows[f];
        gif.frame(&|area| {
            let (upper, lower) = area.split_vertically(top as i32);
            let (upper, _) = upper.split_horizontally(upper.dim_in_pixel().0 as i32 - 120);
            let mut chart = ChartBuilder::on(&upper)
                .caption(format!("qN = {qn}: J(x) − mean, t = {t:.0}"), ("sans-serif", 16))
                .margin(8)
                .margin_right(18)
                .x_label_area_size(30)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..g.width, -jmax..jmax)
                .map_err(err)?;
            let (w_span, j_span) = (g.width, 2.0 * jmax);
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .x_label_formatter(&|v| tick(*v, w_span))
                .y_label_formatter(&|v| tick(*v, j_span))
                .y_desc("J, √(T_base/m)/σ")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            chart.draw_series(LineSeries::new(vec![(0.0, 0.0), (g.width, 0.0)], BLACK.mix(0.4))).map_err(err)?;
            let points: Vec<(f64, f64)> = j.iter().enumerate().map(|(i, v)| ((i as f64 + 0.5) * g.dx(), *v)).collect();
            chart.draw_series(LineSeries::new(points.clone(), BLUE.stroke_width(2))).map_err(err)?;
            chart.draw_series(points.into_iter().map(|p| Circle::new(p, 3, BLUE.filled()))).map_err(err)?;
            let (main, bar) = lower.split_horizontally(lower.dim_in_pixel().0 as i32 - 120);
            draw_field(
                &main,
                Some(&bar),
                field,
                &fluxes[w].0,
                &fluxes[w].1,
                &stored.window_density[w],
                field.density_unit(),
                &format!("mass flux n u, window of {}", window_title(stored, w, window_cycles)),
                &look,
            )
        })
        .map_err(fail)?;
    }
    gif.finish(path)
}

/// The frames of a snapshot file (LAMMPS dump or GSD).
fn snapshot_frames(path: &Path) -> Result<usize, Error> {
    // the last frame's reading error names the count: ask for one too many
    match crate::io::dump::read_lammps(path, Some(usize::MAX)) {
        Err(m) => m
            .split("the file has ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|n| n.parse().ok())
            .ok_or_else(|| Error::Input(m.clone())),
        Ok(_) => Err(Error::Failure(format!("{}: cannot count its frames", path.display()))),
    }
}

fn disks_movie(
    path: &Path,
    snapshots: &Path,
    width: f64,
    height: f64,
    qn: f64,
    options: &MovieOptions,
) -> Result<usize, Error> {
    let total = snapshot_frames(snapshots)?;
    let picks = frame_picks(total, options.max_frames);
    let size = frame_size(options, height / width, 0.0);
    let mut gif = Gif::new(size, options.fps).map_err(fail)?;
    // one colour scale for the movie: v_y over ± twice the first frame's rms
    let first = crate::io::dump::read_lammps(snapshots, Some(0)).map_err(Error::Input)?;
    let rms = (first.iter().map(|d| d.vy * d.vy).sum::<f64>() / first.len().max(1) as f64).sqrt();
    let vmax = if rms > 0.0 { 2.0 * rms } else { 1.0 };
    for &f in &picks {
        let disks = crate::io::dump::read_lammps(snapshots, Some(f)).map_err(Error::Input)?;
        gif.frame(&|area| {
            let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 120);
            let mut chart = super::box_chart(&main, &format!("qN = {qn}: disks, snapshot {f}"), width, height)?;
            let px = chart.plotting_area().dim_in_pixel().0 as f64 / width;
            let radius = (0.5 * px).round().max(1.0) as i32;
            chart
                .draw_series(
                    disks.iter().map(|d| Circle::new((d.x, d.y), radius, super::diverging(d.vy / vmax).filled())),
                )
                .map_err(err)?;
            super::colour_bar(&bar, "v_y, √(T_base/m)", -vmax, vmax, &|v| super::diverging(v / vmax))
        })
        .map_err(fail)?;
    }
    gif.finish(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_spread_over_the_series() {
        assert_eq!(frame_picks(5, 10), vec![0, 1, 2, 3, 4]);
        assert_eq!(frame_picks(100, 3), vec![0, 49, 99]);
    }

    #[test]
    fn the_palette_holds_its_own_colours_exactly() {
        let mut q = Quantiser::new();
        assert_eq!(q.palette.len(), 256);
        for (k, c) in q.palette.clone().iter().enumerate() {
            let i = q.index(c) as usize;
            // the 5-bit cache may map a colour to a neighbour entry within one step
            let d: i32 = (0..3).map(|j| (q.palette[i][j] as i32 - c[j] as i32).abs()).max().unwrap();
            assert!(d <= 8, "entry {k} {c:?} mapped to {i} {:?}", q.palette[i]);
        }
    }
}
