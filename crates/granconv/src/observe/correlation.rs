//! The velocity correlation C_tot of the periodic channel (docs/MODEL.md, and
//! Eq. (2) of the paper): C(i, j) is the mean of u(i,j)·u(i',j') over the
//! (up to) eight neighbour cells, x wrapping when the sides are periodic and
//! only existing neighbours counted at the other edges; C_tot is the mean of
//! C over the cells. It ignores where the pattern is, so travelling rolls
//! count.

/// Field stored row-major (index j * nx + i, row 0 at the bottom).
pub fn correlation(ux: &[f64], uy: &[f64], nx: usize, ny: usize, periodic_x: bool) -> f64 {
    let mut total = 0.0;
    for j in 0..ny {
        for i in 0..nx {
            let (a, b) = (ux[j * nx + i], uy[j * nx + i]);
            let (mut sum, mut count) = (0.0, 0usize);
            let mut seen = [usize::MAX; 8];
            for dj in -1i64..=1 {
                let jj = j as i64 + dj;
                if jj < 0 || jj >= ny as i64 {
                    continue;
                }
                for di in -1i64..=1 {
                    if di == 0 && dj == 0 {
                        continue;
                    }
                    let mut ii = i as i64 + di;
                    if periodic_x {
                        ii = ii.rem_euclid(nx as i64);
                    } else if ii < 0 || ii >= nx as i64 {
                        continue;
                    }
                    let k = jj as usize * nx + ii as usize;
                    // a channel one or two cells wide would see a cell twice
                    if k == j * nx + i || seen[..count].contains(&k) {
                        continue;
                    }
                    seen[count] = k;
                    sum += a * ux[k] + b * uy[k];
                    count += 1;
                }
            }
            if count > 0 {
                total += sum / count as f64;
            }
        }
    }
    total / (nx * ny) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_flow_correlates_to_its_squared_speed() {
        let (nx, ny) = (8, 6);
        let ux = vec![0.3; nx * ny];
        let uy = vec![-0.4; nx * ny];
        for periodic in [true, false] {
            assert!((correlation(&ux, &uy, nx, ny, periodic) - 0.25).abs() < 1e-14);
        }
    }

    #[test]
    fn uncorrelated_noise_averages_to_zero() {
        let (nx, ny) = (20, 20);
        let mut state = 99u64;
        let mut noise = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let trials = 400;
        let mut values = Vec::new();
        for _ in 0..trials {
            let ux: Vec<f64> = (0..nx * ny).map(|_| noise()).collect();
            let uy: Vec<f64> = (0..nx * ny).map(|_| noise()).collect();
            values.push(correlation(&ux, &uy, nx, ny, true));
        }
        let mean = values.iter().sum::<f64>() / trials as f64;
        // each C(i,j) term has variance (2 · var(u)²) / 8 with var(u) = 1/12;
        // terms share cells, so allow 5× the naive error of the mean
        let naive = (2.0 / 144.0 / 8.0 / (nx * ny) as f64 / trials as f64).sqrt();
        assert!(mean.abs() < 5.0 * naive, "mean {mean}, naive error {naive}");
        // while one field alone is not zero: this is the fluctuation floor
        assert!(values.iter().any(|v| v.abs() > naive));
    }

    #[test]
    fn a_pattern_travelling_along_a_periodic_channel_keeps_its_correlation() {
        let (nx, ny) = (10, 5);
        let field = |shift: usize| {
            let mut ux = vec![0.0; nx * ny];
            let uy = vec![0.0; nx * ny];
            for j in 0..ny {
                for i in 0..nx {
                    ux[j * nx + i] = (2.0 * std::f64::consts::PI * ((i + shift) % nx) as f64 / nx as f64).sin();
                }
            }
            (ux, uy)
        };
        let (a, b) = field(0);
        let (c, d) = field(3);
        assert!((correlation(&a, &b, nx, ny, true) - correlation(&c, &d, nx, ny, true)).abs() < 1e-12);
    }
}
