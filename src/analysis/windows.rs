//! How C_tot depends on the averaging window, from a run's stored windows.
//!
//! Within one window the cells' mean velocities carry noise that is
//! correlated between neighbours, which gives C_tot a positive floor that
//! shrinks as windows grow (MODEL.md); a convective pattern that lives longer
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
