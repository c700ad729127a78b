//! How fast the rolls of a periodic channel travel.
//!
//! The vertical mass flux n·u_y is integrated over each column,
//! J(x) = Σ_rows n u_y dy, and projected on the first horizontal Fourier
//! mode, F = Σ_columns J(x) e^{-ikx} dx with k = 2π/W. A pattern
//! J ∝ cos(k(x - x₀)) gives arg F = -k x₀, so the pattern's position is
//! x₀ = -arg F / k. The phase steps between successive times, unwrapped to
//! (-π, π], give the displacement per step; their mean over the run, with
//! a block-averaged error, is the travel speed. The column integral uses
//! every row, so one noisy row cannot fake a motion.
//!
//! The steps must be short: a pattern that moves more than half a wavelength
//! between two looks is read the short way round, which undersamples fast
//! rolls (at one-cycle windows, ~1,000 time units in a cold channel, the
//! rolls of the paper's channel move tens of σ). So the speed comes from a
//! finer series, F over blocks of [`SUBWINDOW_SAMPLES`] uniform-time samples
//! (10 time units at the default `measure.sample_interval`), accumulated by
//! the field sampler from the same samples as the fields; the strength of
//! the mode is taken from the windows.

use super::grid::Grid;
use super::stats::block_mean_error;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The fine series of the first mode of J, fed one sample at a time: Σ v_y
/// per column over the current block of [`SUBWINDOW_SAMPLES`] samples, and
/// the time and first mode of every finished block.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RollSeries {
    column_vy: Vec<f64>,
    block_samples: u64,
    times: Vec<f64>,
    modes: Vec<(f64, f64)>,
    /// J(x) of every finished block, one value per column (the space-time
    /// picture and the movie are drawn from it).
    fluxes: Vec<Vec<f64>>,
}

impl RollSeries {
    pub fn new(grid: &Grid) -> Self {
        RollSeries {
            column_vy: vec![0.0; grid.nx],
            block_samples: 0,
            times: Vec::new(),
            modes: Vec::new(),
            fluxes: Vec::new(),
        }
    }

    /// One disk's vertical velocity, in column `column`, at this sample.
    #[inline(always)]
    pub fn add(&mut self, column: usize, vy: f64) {
        self.column_vy[column] += vy;
    }

    /// The sample at `time` is complete; a full block becomes one point of
    /// the series.
    pub fn end_sample(&mut self, grid: &Grid, time: f64) {
        self.block_samples += 1;
        if self.block_samples == SUBWINDOW_SAMPLES {
            // J(x) = Σ v_y in the column / (samples · column width)
            let scale = 1.0 / (self.block_samples as f64 * grid.dx());
            let j: Vec<f64> = self.column_vy.iter().map(|v| v * scale).collect();
            self.modes.push(first_mode(grid, &j));
            self.fluxes.push(j);
            self.times.push(time);
            self.column_vy.iter_mut().for_each(|v| *v = 0.0);
            self.block_samples = 0;
        }
    }

    /// End times of the finished blocks.
    pub fn times(&self) -> &[f64] {
        &self.times
    }
    /// First mode (re, im) of J of each finished block.
    pub fn modes(&self) -> &[(f64, f64)] {
        &self.modes
    }
    /// J(x) of each finished block, `[block][column]`.
    pub fn fluxes(&self) -> &[Vec<f64>] {
        &self.fluxes
    }
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct RollTravel {
    /// Mean velocity of the pattern along x (σ per unit time; + is to the right).
    pub speed: f64,
    pub speed_err: f64,
    /// Mean |F| / W: the strength of the first mode of J (mass flux × height).
    pub mode_amplitude: f64,
}

/// Column-integrated vertical mass flux J(x) of one window, one value per column.
pub fn column_flux(grid: &Grid, uy: &[f64], density: &[f64]) -> Vec<f64> {
    let mut j = vec![0.0; grid.nx];
    for c in 0..grid.cells() {
        let flux = uy[c] * density[c];
        if flux.is_finite() {
            j[c % grid.nx] += flux * grid.dy();
        }
    }
    j
}

/// Samples per block of the fine series the travel speed comes from.
pub const SUBWINDOW_SAMPLES: u64 = 20;

/// The first Fourier mode (re, im) of J over the channel's width.
pub fn first_mode(grid: &Grid, j: &[f64]) -> (f64, f64) {
    let k = 2.0 * PI / grid.width;
    j.iter().enumerate().fold((0.0, 0.0), |(re, im), (i, &v)| {
        let x = (i as f64 + 0.5) * grid.dx();
        (re + v * (k * x).cos() * grid.dx(), im - v * (k * x).sin() * grid.dx())
    })
}

/// The travel of the pattern: its speed from the fine series `modes`
/// (first modes F at uniform `times`), its strength from the per-window
/// `uy` and `density` fields on `grid`.
pub fn roll_travel(
    grid: &Grid,
    times: &[f64],
    modes: &[(f64, f64)],
    uy: &[Vec<f64>],
    density: &[Vec<f64>],
) -> RollTravel {
    let k = 2.0 * PI / grid.width;
    let window_modes: Vec<(f64, f64)> =
        uy.iter().zip(density).map(|(u, n)| first_mode(grid, &column_flux(grid, u, n))).collect();
    let mode_amplitude = window_modes.iter().map(|(re, im)| re.hypot(*im)).sum::<f64>()
        / (window_modes.len().max(1) as f64 * grid.width);
    let velocities: Vec<f64> = modes
        .windows(2)
        .zip(times.windows(2))
        .map(|(m, t)| {
            let step = m[1].1.atan2(m[1].0) - m[0].1.atan2(m[0].0);
            let step = step - 2.0 * PI * (step / (2.0 * PI)).round();
            -step / k / (t[1] - t[0])
        })
        .collect();
    let (speed, speed_err) = block_mean_error(&velocities);
    RollTravel { speed, speed_err, mode_amplitude }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid { nx: 20, ny: 10, width: 100.0, height: 50.0 }
    }

    /// Windows of a pattern u_y = cos(k(x - x0 - v t)) on uniform density.
    fn travelling(v: f64, times: &[f64]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let g = grid();
        let k = 2.0 * PI / g.width;
        let uy = times
            .iter()
            .map(|t| {
                (0..g.cells()).map(|c| (k * ((c % g.nx) as f64 + 0.5) * g.dx() - k * (10.0 + v * t)).cos()).collect()
            })
            .collect();
        (uy, vec![vec![0.5; g.cells()]; times.len()])
    }

    fn modes(uy: &[Vec<f64>], n: &[Vec<f64>]) -> Vec<(f64, f64)> {
        uy.iter().zip(n).map(|(u, n)| first_mode(&grid(), &column_flux(&grid(), u, n))).collect()
    }

    #[test]
    fn a_travelling_wave_moves_at_its_speed() {
        let times: Vec<f64> = (0..40).map(|k| 200.0 * k as f64 + 100.0).collect();
        for v in [0.01, -0.03, 0.0] {
            let (uy, n) = travelling(v, &times);
            let r = roll_travel(&grid(), &times, &modes(&uy, &n), &uy, &n);
            assert!((r.speed - v).abs() < 1e-12, "{v}: {r:?}");
            // J = 0.5 · 50 · cos: |F| = 25 · W/2
            assert!((r.mode_amplitude - 12.5).abs() < 1e-9, "{r:?}");
        }
    }

    #[test]
    fn the_fine_series_keeps_each_blocks_column_flux_and_its_first_mode() {
        let g = grid();
        let mut series = RollSeries::new(&g);
        let k = 2.0 * PI / g.width;
        let blocks = 3;
        for s in 0..blocks * SUBWINDOW_SAMPLES {
            // one disk per column, v_y = cos(k x - phase) with the phase moving per block
            let phase = 0.4 * (s / SUBWINDOW_SAMPLES) as f64;
            for c in 0..g.nx {
                series.add(c, (k * (c as f64 + 0.5) * g.dx() - phase).cos());
            }
            series.end_sample(&g, s as f64);
        }
        assert_eq!(series.fluxes().len(), blocks as usize);
        assert_eq!(series.times().len(), blocks as usize);
        for (b, (j, m)) in series.fluxes().iter().zip(series.modes()).enumerate() {
            assert_eq!(j.len(), g.nx);
            // J = Σ v_y / (samples · dx): every sample of the block alike
            let expected = (k * 0.5 * g.dx() - 0.4 * b as f64).cos() / g.dx();
            assert!((j[0] - expected).abs() < 1e-12, "block {b}: {} vs {expected}", j[0]);
            assert_eq!(first_mode(&g, j), *m);
        }
    }

    #[test]
    fn a_jump_of_more_than_half_a_wavelength_is_read_as_the_short_way_back() {
        // 0.6 W per window forward is the same picture as 0.4 W backward
        let times = [0.0, 1.0, 2.0];
        let (uy, n) = travelling(60.0, &times);
        let r = roll_travel(&grid(), &times, &modes(&uy, &n), &uy, &n);
        assert!((r.speed + 40.0).abs() < 1e-9, "{r:?}");
    }
}
