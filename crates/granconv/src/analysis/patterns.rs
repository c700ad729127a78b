//! What a run's stored windows say about its convection pattern, computed
//! by `granconv collect` from fields.npz and windows.csv (no rerun):
//!
//! - the number of rolls in a box: the column-integrated vertical mass flux
//!   J(x) projected on cos(πx/W) (one roll: up along one wall, down along
//!   the other) and cos(2πx/W) (two rolls: up in the middle and down along
//!   both walls, or the reverse); the larger projection names the state when
//!   its mode holds at least half of J's variance over x, and a window whose
//!   J is spread over many modes (noise, no convection) is in neither;
//! - reversals of the roll's sense: Φ of successive windows crossing from
//!   above +θ to below −θ or back, θ = ½⟨|Φ|⟩ (a Schmitt trigger, so noise
//!   around zero does not count each crossing);
//! - Φ on the main grid (finer cells than the circulation grid) and on
//!   circles around the box's centre (the field interpolated bilinearly),
//!   to tell the measure from the flow;
//! - C_tot for windows k times longer (windows merged, [`super::windows`])
//!   and its extrapolation to infinitely long windows: the fluctuation floor
//!   of a mean over k windows falls as 1/k, so C(k) = C_∞ + a/k.

use super::windows::c_tot_merged;
use crate::observe::circulation::circulation;
use crate::observe::grid::Grid;
use crate::observe::rolls::column_flux;
use crate::observe::stats::block_mean_error;
use std::f64::consts::PI;

/// The projections (a₁, a₂) of J(x) minus its mean on cos(πx/W) and
/// cos(2πx/W), and the variance of J over x; a mode a cos(mπx/W) alone
/// has variance a²/2.
pub fn roll_modes(grid: &Grid, uy: &[f64], density: &[f64]) -> (f64, f64, f64) {
    let j = column_flux(grid, uy, density);
    let mean = j.iter().sum::<f64>() / j.len().max(1) as f64;
    let variance = j.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / j.len().max(1) as f64;
    let project = |m: f64| {
        j.iter().enumerate().map(|(i, v)| (v - mean) * (m * PI * (i as f64 + 0.5) / grid.nx as f64).cos()).sum::<f64>()
            * 2.0
            / grid.nx as f64
    };
    (project(1.0), project(2.0), variance)
}

/// 1 or 2 rolls when that mode is the stronger and holds at least half of
/// J's variance (a²/2 ≥ var/2), else 0 (no clear roll: noise spreads over
/// every mode).
pub fn roll_count(grid: &Grid, uy: &[f64], density: &[f64]) -> u32 {
    let (a1, a2, variance) = roll_modes(grid, uy, density);
    let (m, a) = if a2.abs() > a1.abs() { (2, a2) } else { (1, a1) };
    if variance > 0.0 && a * a >= variance { m } else { 0 }
}

/// Reversals of the sign of `phi` (successive windows) with the trigger at
/// ±θ, θ = ½ mean |Φ|.
pub fn reversals(phi: &[f64]) -> usize {
    let finite: Vec<f64> = phi.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return 0;
    }
    let theta = 0.5 * finite.iter().map(|v| v.abs()).sum::<f64>() / finite.len() as f64;
    let mut state = 0i8;
    let mut count = 0;
    for v in finite {
        let now = if v > theta {
            1
        } else if v < -theta {
            -1
        } else {
            0
        };
        if now != 0 {
            if state != 0 && now != state {
                count += 1;
            }
            state = now;
        }
    }
    count
}

/// The mean tangential (counter-clockwise) velocity on `circles` circles
/// around the box's centre, radii evenly spread up to 0.45 of the smaller
/// side, the field interpolated bilinearly between cell centres; the mean
/// over circles.
pub fn circulation_on_circles(grid: &Grid, ux: &[f64], uy: &[f64], circles: usize) -> f64 {
    let (cx, cy) = (grid.width / 2.0, grid.height / 2.0);
    let rmax = 0.45 * grid.width.min(grid.height);
    let at = |x: f64, y: f64, f: &[f64]| {
        // cell-centre coordinates, clamped to the outermost centres
        let fx = (x / grid.dx() - 0.5).clamp(0.0, (grid.nx - 1) as f64);
        let fy = (y / grid.dy() - 0.5).clamp(0.0, (grid.ny - 1) as f64);
        let (i, j) = ((fx as usize).min(grid.nx.saturating_sub(2)), (fy as usize).min(grid.ny.saturating_sub(2)));
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let v = |i: usize, j: usize| f[j * grid.nx + i];
        let (i1, j1) = ((i + 1).min(grid.nx - 1), (j + 1).min(grid.ny - 1));
        (1.0 - tx) * (1.0 - ty) * v(i, j)
            + tx * (1.0 - ty) * v(i1, j)
            + (1.0 - tx) * ty * v(i, j1)
            + tx * ty * v(i1, j1)
    };
    let points = 128;
    let mut total = 0.0;
    for c in 0..circles {
        let r = rmax * (c as f64 + 1.0) / circles as f64;
        let mut sum = 0.0;
        for k in 0..points {
            let a = 2.0 * PI * (k as f64 + 0.5) / points as f64;
            let (x, y) = (cx + r * a.cos(), cy + r * a.sin());
            sum += -a.sin() * at(x, y, ux) + a.cos() * at(x, y, uy);
        }
        total += sum / points as f64;
    }
    total / circles.max(1) as f64
}

/// Window lengths (in windows) C_tot is computed for.
pub const WINDOW_LENGTHS: [usize; 5] = [1, 2, 4, 8, 16];

/// C_∞ and a of C(k) = C_∞ + a/k, least squares over the lengths with a
/// value; None with fewer than three (two points fix a line and test
/// nothing).
pub fn extrapolate_floor(lengths: &[usize], values: &[f64]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> =
        lengths.iter().zip(values).filter(|(_, v)| v.is_finite()).map(|(&k, &v)| (1.0 / k as f64, v)).collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let a = sxy / sxx;
    Some((my - a * mx, a))
}

/// What one run's windows give (NaN where it does not apply).
#[derive(Clone, Debug, Default)]
pub struct Derived {
    pub columns: Vec<(String, f64)>,
}

/// The run's pattern measures: `main` and `corr` grids (cells), the
/// per-window fields, the per-window Φ (windows.csv) and whether x is
/// periodic.
pub fn derive(
    grid: &Grid,
    corr: [usize; 2],
    periodic: bool,
    ux: &[Vec<f64>],
    uy: &[Vec<f64>],
    density: &[Vec<f64>],
    phi: &[f64],
) -> Derived {
    let mut out = Vec::new();
    let windows = ux.len();
    let per_window = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..windows).map(f).collect() };
    let estimate = |values: &[f64]| block_mean_error(values);
    if !periodic {
        let counts = per_window(&|w| f64::from(roll_count(grid, &uy[w], &density[w])));
        let two = counts.iter().filter(|&&c| c == 2.0).count() as f64 / windows.max(1) as f64;
        out.push(("two_roll_fraction".into(), if windows > 0 { two } else { f64::NAN }));
        let abs: Vec<f64> = phi.iter().map(|v| v.abs()).collect();
        let (m, e) = estimate(&abs);
        out.push(("mean_abs_circulation".into(), m));
        out.push(("mean_abs_circulation_err".into(), e));
        out.push(("reversals".into(), reversals(phi) as f64));
        let fine = per_window(&|w| circulation(&ux[w], &uy[w], grid.nx, grid.ny, grid.dx(), grid.dy()));
        let (m, e) = estimate(&fine);
        out.push(("circulation_main_grid".into(), m));
        out.push(("circulation_main_grid_err".into(), e));
        let circles = per_window(&|w| circulation_on_circles(grid, &ux[w], &uy[w], 8));
        let (m, e) = estimate(&circles);
        out.push(("circulation_circles".into(), m));
        out.push(("circulation_circles_err".into(), e));
    } else {
        let main = [grid.nx, grid.ny];
        let one = |w: usize| {
            c_tot_merged(main, main, true, &ux[w..w + 1], &uy[w..w + 1], &density[w..w + 1], 1).unwrap_or(f64::NAN)
        };
        let fine = per_window(&one);
        let (m, e) = estimate(&fine);
        out.push(("c_tot_main_grid".into(), m));
        out.push(("c_tot_main_grid_err".into(), e));
        for (name, cells) in [("c_tot_extrapolated", corr), ("c_tot_main_grid_extrapolated", main)] {
            let values: Vec<f64> = WINDOW_LENGTHS
                .iter()
                .map(|&k| {
                    if 2 * k > windows {
                        f64::NAN
                    } else {
                        c_tot_merged(main, cells, true, ux, uy, density, k).unwrap_or(f64::NAN)
                    }
                })
                .collect();
            out.push((name.into(), extrapolate_floor(&WINDOW_LENGTHS, &values).map_or(f64::NAN, |f| f.0)));
        }
    }
    Derived { columns: out }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid { nx: 20, ny: 20, width: 100.0, height: 100.0 }
    }

    /// u_y = cos(mπx/W) sin(πy/H) on uniform density: m = 1 one roll, m = 2 two.
    fn rolls(m: f64, sign: f64) -> (Vec<f64>, Vec<f64>) {
        let g = grid();
        let uy = (0..g.cells())
            .map(|c| {
                let (x, y) = (((c % g.nx) as f64 + 0.5) * g.dx(), ((c / g.nx) as f64 + 0.5) * g.dy());
                sign * (m * PI * x / g.width).cos() * (PI * y / g.height).sin()
            })
            .collect();
        (uy, vec![0.2; g.cells()])
    }

    #[test]
    fn one_and_two_rolls_are_told_apart_whatever_their_sense() {
        for sign in [1.0, -1.0] {
            let (uy, n) = rolls(1.0, sign);
            assert_eq!(roll_count(&grid(), &uy, &n), 1);
            let (uy, n) = rolls(2.0, sign);
            assert_eq!(roll_count(&grid(), &uy, &n), 2);
        }
    }

    #[test]
    fn noise_is_neither_one_nor_two_rolls() {
        let g = grid();
        let mut state = 7u64;
        let mut noise = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let uy: Vec<f64> = (0..g.cells()).map(|_| noise()).collect();
        assert_eq!(roll_count(&g, &uy, &vec![0.2; g.cells()]), 0);
        // a roll under noise of a tenth of its amplitude is still one roll
        let (mut uy, n) = rolls(1.0, 1.0);
        uy.iter_mut().for_each(|v| *v += 0.1 * noise());
        assert_eq!(roll_count(&g, &uy, &n), 1);
    }

    #[test]
    fn reversals_count_sign_changes_beyond_the_trigger_only() {
        assert_eq!(reversals(&[0.1, 0.1, -0.1, -0.1, 0.1]), 2);
        // noise within ±θ around a steady roll is no reversal
        assert_eq!(reversals(&[0.1, 0.02, -0.01, 0.1, 0.09, 0.11]), 0);
        assert_eq!(reversals(&[]), 0);
    }

    #[test]
    fn a_solid_rotation_has_the_same_circulation_on_circles_as_its_angular_velocity_says() {
        // u = ω ẑ × (r − c): tangential speed ω r on a circle of radius r;
        // bilinear interpolation of a linear field is exact
        let g = grid();
        let omega = 0.002;
        let (mut ux, mut uy) = (vec![0.0; g.cells()], vec![0.0; g.cells()]);
        for c in 0..g.cells() {
            let (x, y) = (((c % g.nx) as f64 + 0.5) * g.dx() - 50.0, ((c / g.nx) as f64 + 0.5) * g.dy() - 50.0);
            ux[c] = -omega * y;
            uy[c] = omega * x;
        }
        let expected = omega * 45.0 * (1..=8).map(|k| k as f64).sum::<f64>() / 8.0 / 8.0;
        let got = circulation_on_circles(&g, &ux, &uy, 8);
        assert!((got - expected).abs() < 1e-12, "{got} vs {expected}");
        let neg: Vec<f64> = ux.iter().map(|v| -v).collect();
        let negy: Vec<f64> = uy.iter().map(|v| -v).collect();
        assert!((circulation_on_circles(&g, &neg, &negy, 8) + expected).abs() < 1e-12);
    }

    #[test]
    fn the_floor_extrapolates_to_the_pattern_part() {
        let values: Vec<f64> = WINDOW_LENGTHS.iter().map(|&k| 0.002 + 0.004 / k as f64).collect();
        let (c, a) = extrapolate_floor(&WINDOW_LENGTHS, &values).unwrap();
        assert!((c - 0.002).abs() < 1e-15 && (a - 0.004).abs() < 1e-15);
        assert!(extrapolate_floor(&[1, 2, 4], &[0.1, 0.05, f64::NAN]).is_none());
    }

    #[test]
    fn derived_columns_of_a_steady_two_roll_box() {
        let (uy, n) = rolls(2.0, 1.0);
        let ux = vec![0.0; grid().cells()];
        let d = derive(&grid(), [10, 10], false, &[ux.clone(), ux], &[uy.clone(), uy], &[n.clone(), n], &[0.0, 0.0]);
        let get = |k: &str| d.columns.iter().find(|c| c.0 == k).unwrap().1;
        assert_eq!(get("two_roll_fraction"), 1.0);
        assert_eq!(get("reversals"), 0.0);
        // symmetric rolls: no net circulation on any path
        assert!(get("circulation_main_grid").abs() < 1e-12 && get("circulation_circles").abs() < 1e-12);
    }
}
