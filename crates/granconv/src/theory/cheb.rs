//! Chebyshev collocation on an interval: the Gauss–Lobatto points, the
//! differentiation matrix (Trefethen, *Spectral Methods in MATLAB*, ch. 6),
//! Clenshaw–Curtis quadrature weights and barycentric interpolation.
//! Hand-written: twenty lines of textbook formulas, which no maintained
//! crate offers on a mapped interval together with the quadrature.

use faer::Mat;
use std::f64::consts::PI;

/// `n + 1` Chebyshev points mapped to [a, b], from a (j = 0) up to b (j = n),
/// with the matrix D such that (D f)_j = f'(y_j) for the polynomial
/// interpolant of f, and the weights w with Σ w_j f_j = ∫_a^b f dy.
#[derive(Clone, Debug)]
pub struct Grid {
    pub a: f64,
    pub b: f64,
    pub y: Vec<f64>,
    pub d: Mat<f64>,
    pub weights: Vec<f64>,
    /// x_j = cos(π j / n) of the reference interval (x = 1 at y = a).
    x: Vec<f64>,
}

impl Grid {
    pub fn new(n: usize, a: f64, b: f64) -> Grid {
        assert!(n >= 2 && b > a);
        let x: Vec<f64> = (0..=n).map(|j| (PI * j as f64 / n as f64).cos()).collect();
        let c = |j: usize| (if j == 0 || j == n { 2.0 } else { 1.0 }) * if j.is_multiple_of(2) { 1.0 } else { -1.0 };
        // D on the reference interval, x decreasing from 1 to -1
        let mut d = Mat::<f64>::zeros(n + 1, n + 1);
        for i in 0..=n {
            for j in 0..=n {
                if i != j {
                    d[(i, j)] = c(i) / c(j) / (x[i] - x[j]);
                }
            }
        }
        // diagonal from the negative row sums (exact for constants)
        for i in 0..=n {
            let s: f64 = (0..=n).filter(|&j| j != i).map(|j| d[(i, j)]).sum();
            d[(i, i)] = -s;
        }
        // y = a + (b - a)(1 - x)/2: dy/dx = -(b - a)/2
        let scale = -2.0 / (b - a);
        for i in 0..=n {
            for j in 0..=n {
                d[(i, j)] *= scale;
            }
        }
        let y = x.iter().map(|&xi| a + (b - a) * (1.0 - xi) / 2.0).collect();
        let weights = clenshaw_curtis(n).into_iter().map(|w| w * (b - a) / 2.0).collect();
        Grid { a, b, y, d, weights, x }
    }

    pub fn len(&self) -> usize {
        self.y.len()
    }

    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// D applied to nodal values.
    pub fn derivative(&self, f: &[f64]) -> Vec<f64> {
        let n = self.len();
        (0..n).map(|i| (0..n).map(|j| self.d[(i, j)] * f[j]).sum()).collect()
    }

    pub fn integral(&self, f: &[f64]) -> f64 {
        self.weights.iter().zip(f).map(|(w, v)| w * v).sum()
    }

    /// The interpolant of the nodal values `f` at height `y` (barycentric
    /// formula of the second kind: stable at any n).
    pub fn interpolate(&self, f: &[f64], y: f64) -> f64 {
        let n = self.len() - 1;
        let x = 1.0 - 2.0 * (y - self.a) / (self.b - self.a);
        let (mut num, mut den) = (0.0, 0.0);
        for (j, (&xj, &fj)) in self.x.iter().zip(f).enumerate() {
            let diff = x - xj;
            if diff == 0.0 {
                return fj;
            }
            let w = (if j == 0 || j == n { 0.5 } else { 1.0 }) * if j.is_multiple_of(2) { 1.0 } else { -1.0 };
            num += w / diff * fj;
            den += w / diff;
        }
        num / den
    }
}

/// Clenshaw–Curtis weights on [-1, 1] for the points cos(π j / n)
/// (Trefethen's `clencurt`).
fn clenshaw_curtis(n: usize) -> Vec<f64> {
    let theta: Vec<f64> = (0..=n).map(|j| PI * j as f64 / n as f64).collect();
    let mut w = vec![0.0; n + 1];
    let nf = n as f64;
    if n.is_multiple_of(2) {
        w[0] = 1.0 / (nf * nf - 1.0);
        w[n] = w[0];
    } else {
        w[0] = 1.0 / (nf * nf);
        w[n] = w[0];
    }
    for j in 1..n {
        let mut v = 1.0;
        if n.is_multiple_of(2) {
            v -= (nf * theta[j]).cos() / (nf * nf - 1.0);
            for k in 1..n / 2 {
                v -= 2.0 * (2.0 * k as f64 * theta[j]).cos() / (4.0 * (k * k) as f64 - 1.0);
            }
        } else {
            for k in 1..=(n - 1) / 2 {
                v -= 2.0 * (2.0 * k as f64 * theta[j]).cos() / (4.0 * (k * k) as f64 - 1.0);
            }
        }
        w[j] = 2.0 * v / nf;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_integral_and_interpolant_are_spectrally_accurate() {
        let g = Grid::new(24, 0.5, 3.0);
        let f: Vec<f64> = g.y.iter().map(|y| (1.3 * y).sin()).collect();
        let df = g.derivative(&f);
        for (y, d) in g.y.iter().zip(&df) {
            assert!((d - 1.3 * (1.3 * y).cos()).abs() < 1e-11, "{y}: {d}");
        }
        let exact = ((1.3f64 * 0.5).cos() - (1.3f64 * 3.0).cos()) / 1.3;
        assert!((g.integral(&f) - exact).abs() < 1e-13);
        for y in [0.5, 0.77, 1.9, 3.0] {
            assert!((g.interpolate(&f, y) - (1.3 * y).sin()).abs() < 1e-12);
        }
        assert_eq!((g.y[0], g.y[24]), (0.5, 3.0));
        // an odd number of intervals too
        let g = Grid::new(15, -1.0, 1.0);
        let f: Vec<f64> = g.y.iter().map(|y| y.powi(6)).collect();
        assert!((g.integral(&f) - 2.0 / 7.0).abs() < 1e-14);
    }
}
