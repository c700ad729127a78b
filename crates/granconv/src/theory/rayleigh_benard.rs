//! The classic Rayleigh–Bénard problem (Boussinesq fluid between two
//! plates, heated from below), solved with the same collocation and the
//! same eigenvalue routine as the granular problem: the check of the
//! machinery against numbers known to many digits (Chandrasekhar 1961:
//! Ra_c = 1707.76 at k = 3.117 between rigid plates, 657.51 at k = 2.221
//! between free ones, exactly 27π⁴/4 at π/√2).
//!
//! In units of the depth and the thermal diffusion time, with W(z) the
//! vertical velocity and Θ(z) the temperature of a mode e^{ikx + st}:
//! s (D² - k²) W = Pr (D² - k²)² W - Pr Ra k² Θ,  s Θ = (D² - k²) Θ + W.

use super::cheb::Grid;
use super::stability::leading_eigenvalue;
use faer::Mat;

/// The plates' condition on the velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plates {
    /// No slip: W = W' = 0.
    Rigid,
    /// Stress free: W = W'' = 0.
    Free,
}

/// Growth rate of the leading mode at (Ra, k), Prandtl number 1, on
/// `points` + 1 Chebyshev points.
pub fn growth_rate(ra: f64, k: f64, plates: Plates, points: usize) -> f64 {
    let g = Grid::new(points, 0.0, 1.0);
    let m = g.len();
    let d1 = &g.d;
    let eye = Mat::<f64>::identity(m, m);
    let lap = d1 * d1 - &eye * (k * k);
    let lap2 = &lap * &lap;
    let mut a = Mat::<f64>::zeros(2 * m, 2 * m);
    let mut b = Mat::<f64>::zeros(2 * m, 2 * m);
    for i in 0..m {
        for j in 0..m {
            a[(i, j)] = lap2[(i, j)];
            b[(i, j)] = lap[(i, j)];
            a[(m + i, m + j)] = lap[(i, j)];
        }
        a[(i, m + i)] = -ra * k * k;
        a[(m + i, i)] = 1.0;
        b[(m + i, m + i)] = 1.0;
    }
    let d2 = d1 * d1;
    let mut clear = |row: usize, a: &mut Mat<f64>| {
        for c in 0..2 * m {
            a[(row, c)] = 0.0;
            b[(row, c)] = 0.0;
        }
    };
    for (wall, next) in [(0, 1), (m - 1, m - 2)] {
        clear(wall, &mut a);
        a[(wall, wall)] = 1.0;
        clear(next, &mut a);
        let second = match plates {
            Plates::Rigid => d1,
            Plates::Free => &d2,
        };
        for c in 0..m {
            a[(next, c)] = second[(wall, c)];
        }
        clear(m + wall, &mut a);
        a[(m + wall, m + wall)] = 1.0;
    }
    leading_eigenvalue(&a, &b, 1e7).map(|(re, _)| re).unwrap_or(f64::NAN)
}

/// The Rayleigh number where the mode of wave number k is marginal
/// (bisection on the growth rate, relative precision 10⁻¹⁰).
pub fn marginal_rayleigh(k: f64, plates: Plates, points: usize) -> f64 {
    let (mut lo, mut hi) = (10.0f64, 1e5f64);
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if growth_rate(mid, k, plates, points) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi / lo - 1.0 < 1e-11 {
            break;
        }
    }
    (lo * hi).sqrt()
}

/// (k_c, Ra_c): the minimum of the marginal curve, by golden-section search.
pub fn critical(plates: Plates, points: usize) -> (f64, f64) {
    let f = |k: f64| marginal_rayleigh(k, plates, points);
    super::golden_minimum(f, 1.0, 5.0, 1e-6)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_benard_critical_numbers_to_four_digits() {
        // Chandrasekhar, Hydrodynamic and Hydromagnetic Stability, ch. II
        // (Reid & Harris 1958 give Ra_c = 1707.762 at k_c = 3.1163)
        let (k, ra) = critical(Plates::Rigid, 24);
        eprintln!("rigid: k_c = {k:.6}, Ra_c = {ra:.4}");
        assert!((ra - 1707.762).abs() < 0.01, "rigid Ra_c = {ra}");
        assert!((k - 3.1163).abs() < 2e-4, "rigid k_c = {k}");
        let (k, ra) = critical(Plates::Free, 24);
        eprintln!("free: k_c = {k:.6}, Ra_c = {ra:.4}");
        let exact = 27.0 * std::f64::consts::PI.powi(4) / 4.0;
        assert!((ra - exact).abs() < 0.01, "free Ra_c = {ra} vs {exact}");
        assert!((k - std::f64::consts::PI / 2f64.sqrt()).abs() < 5e-4, "free k_c = {k}");
    }

    #[test]
    fn free_plates_marginal_curve_is_the_closed_form() {
        // Ra(k) = (π² + k²)³ / k² exactly, at any k
        for k in [1.0, 2.5, 4.0] {
            let pi2 = std::f64::consts::PI.powi(2);
            let exact = (pi2 + k * k).powi(3) / (k * k);
            let ra = marginal_rayleigh(k, Plates::Free, 24);
            assert!((ra / exact - 1.0).abs() < 1e-7, "k = {k}: {ra} vs {exact}");
        }
    }
}
