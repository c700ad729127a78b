//! How C_tot depends on the averaging window, from a run's stored windows.
//!
//! Within one window the cells' mean velocities carry noise that is
//! correlated between neighbours, which gives C_tot a positive floor that
//! shrinks as windows grow (docs/MODEL.md); a convective pattern that lives longer
//! than the window keeps its C_tot. Merging k successive windows of
//! fields.npz (mass-weighted, on the correlation grid obtained by merging
//! blocks of main-grid cells) gives C_tot for windows k times longer without
//! running again. With k = 1 it reproduces the run's own C_tot.

use crate::observe::correlation::correlation;

/// C_tot averaged over blocks of `k` successive windows; None when the main
/// grid (nx × ny) does not divide into the correlation grid or there is not
/// one whole block.
#[allow(clippy::too_many_arguments)]
pub fn c_tot_merged(
    main: [usize; 2],
    corr: [usize; 2],
    periodic_x: bool,
    ux: &[Vec<f64>],
    uy: &[Vec<f64>],
    density: &[Vec<f64>],
    k: usize,
) -> Option<f64> {
    let ([nx, ny], [cx, cy]) = (main, corr);
    if k == 0 || cx == 0 || cy == 0 || nx % cx != 0 || ny % cy != 0 || ux.len() < k {
        return None;
    }
    let (bx, by) = (nx / cx, ny / cy);
    let blocks = ux.len() / k;
    let mut total = 0.0;
    for b in 0..blocks {
        let mut mass = vec![0.0; cx * cy];
        let mut px = vec![0.0; cx * cy];
        let mut py = vec![0.0; cx * cy];
        for w in b * k..(b + 1) * k {
            for c in 0..nx * ny {
                let (i, j) = (c % nx, c / nx);
                let coarse = (j / by) * cx + i / bx;
                let n = density[w][c];
                mass[coarse] += n;
                px[coarse] += n * ux[w][c];
                py[coarse] += n * uy[w][c];
            }
        }
        let u =
            |p: &[f64]| -> Vec<f64> { p.iter().zip(&mass).map(|(p, m)| if *m > 0.0 { p / m } else { 0.0 }).collect() };
        total += correlation(&u(&px), &u(&py), cx, cy, periodic_x);
    }
    Some(total / blocks as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;
    use rand_distr::{Distribution, StandardNormal};

    /// Per-window fields, [window][cell].
    type Windows = Vec<Vec<f64>>;

    /// Windows of a fixed pattern plus independent noise on a 4×4 grid of
    /// uniform density, merged onto 2×2.
    fn windows(pattern: f64, noise: f64, count: usize) -> (Windows, Windows, Windows) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut draw = || -> f64 { StandardNormal.sample(&mut rng) };
        let mut ux = Vec::new();
        let mut uy = Vec::new();
        for _ in 0..count {
            ux.push((0..16).map(|_| pattern + noise * draw()).collect());
            uy.push((0..16).map(|_| noise * draw()).collect());
        }
        (ux, uy, vec![vec![0.3; 16]; count])
    }

    #[test]
    fn a_steady_pattern_keeps_its_c_tot_and_noise_falls_as_one_over_the_window() {
        let (ux, uy, n) = windows(0.2, 0.0, 64);
        for k in [1, 2, 8] {
            let c = c_tot_merged([4, 4], [2, 2], true, &ux, &uy, &n, k).unwrap();
            assert!((c - 0.04).abs() < 1e-12, "uniform flow: C_tot = |u|² at any window, got {c}");
        }
        // pure noise: C_tot averages to 0 per window, and |C_tot| shrinks like
        // the variance of a mean over k windows, 1/k
        let (ux, uy, n) = windows(0.0, 1.0, 4096);
        let spread = |k: usize| {
            let blocks: Vec<f64> = (0..ux.len() / k / 8)
                .map(|b| {
                    let r = b * k * 8..(b + 1) * k * 8;
                    c_tot_merged([4, 4], [2, 2], true, &ux[r.clone()], &uy[r.clone()], &n[r], k).unwrap().abs()
                })
                .collect();
            blocks.iter().sum::<f64>() / blocks.len() as f64
        };
        let ratio = spread(1) / spread(4);
        assert!((ratio - 4.0).abs() < 1.2, "noise floor ratio {ratio} for windows 4 times longer");
        assert!(c_tot_merged([5, 4], [2, 2], true, &ux, &uy, &n, 1).is_none(), "grids that do not divide");
    }
}
