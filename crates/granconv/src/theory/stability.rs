//! Linear stability of the conductive state: perturbations
//! (δn, u_x, u_y, δT) ∝ e^{ikx + st} of the granular Navier–Stokes
//! equations around the static n(y), T(y), written as the real generalised
//! eigenproblem A v = s B v on the Chebyshev grid (u_x = i U(y) e^{ikx}
//! makes every coefficient real), solved by the QZ algorithm of faer.
//! Boundary conditions replace the rows of the boundary nodes (their B rows
//! are zero: those eigenvalues are infinite and dropped): u_y = 0 and no
//! shear stress (∂u_x/∂y = 0) at both walls, δT = 0 (or the linearised
//! temperature jump) at the base, no heat flux through the lid.

use super::conductive::Conductive;
use super::transport::partials;
use super::{Jump, Problem};
use faer::Mat;

/// The leading eigenvalue at one wave number.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Mode {
    pub k: f64,
    /// Re s: growth rate (negative: the perturbation decays).
    pub growth_rate: f64,
    /// Im s: angular frequency (0 for a stationary instability).
    pub frequency: f64,
}

/// Largest real part among the finite eigenvalues of A v = s B v, with its
/// imaginary part. Eigenvalues with |β| ≤ 10⁻¹⁰ |α| (the boundary rows) or
/// |s| > `cap` (unresolved: the top of the discrete spectrum) are dropped.
pub fn leading_eigenvalue(a: &Mat<f64>, b: &Mat<f64>, cap: f64) -> Option<(f64, f64)> {
    let eig = a.generalized_eigen(b).ok()?;
    let (sa, sb) = (eig.S_a(), eig.S_b());
    let mut best: Option<(f64, f64)> = None;
    for i in 0..a.nrows() {
        let (num, den) = (sa[i], sb[i]);
        let den_abs = (den.re * den.re + den.im * den.im).sqrt();
        let num_abs = (num.re * num.re + num.im * num.im).sqrt();
        if den_abs <= 1e-10 * num_abs || den_abs == 0.0 {
            continue;
        }
        let d2 = den.re * den.re + den.im * den.im;
        let re = (num.re * den.re + num.im * den.im) / d2;
        let im = (num.im * den.re - num.re * den.im) / d2;
        if !(re.is_finite() && im.is_finite()) || (re * re + im * im).sqrt() > cap {
            continue;
        }
        if best.is_none_or(|(r, _)| re > r) {
            best = Some((re, im.abs()));
        }
    }
    best
}

fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

/// The pair (A, B) of the granular problem at wave number k.
pub fn operators(problem: &Problem, base: &Conductive, k: f64) -> (Mat<f64>, Mat<f64>) {
    let g = &base.grid;
    let m = g.len();
    let d = &g.d;
    let (n0, t0) = (&base.n, &base.t);
    let dn0 = g.derivative(n0);
    let dt0 = g.derivative(t0);
    let mut l = Vec::with_capacity(m);
    let mut ln = Vec::with_capacity(m);
    let mut lt = Vec::with_capacity(m);
    for j in 0..m {
        l.push(base.local(j));
        let (pn, pt) = partials(n0[j], t0[j], base.alpha, base.coefficients);
        ln.push(pn);
        lt.push(pt);
    }
    let col = |f: &dyn Fn(usize) -> f64| (0..m).map(f).collect::<Vec<f64>>();
    let p_n = diag(&col(&|j| ln[j].p));
    let p_t = diag(&col(&|j| lt[j].p));
    let eta = diag(&col(&|j| l[j].eta));
    let lam = diag(&col(&|j| l[j].lambda));
    let kap = diag(&col(&|j| l[j].kappa));
    let mu = diag(&col(&|j| l[j].mu));
    let nd = diag(n0);
    let p0 = diag(&col(&|j| l[j].p));
    let eye = diag(&vec![1.0; m]);
    // heat-flux perturbation -δq_y = F_n δn + F_T δT (as operators)
    let f_n = diag(&col(&|j| ln[j].kappa * dt0[j] + ln[j].mu * dn0[j])) + &mu * d;
    let f_t = &kap * d + diag(&col(&|j| lt[j].kappa * dt0[j] + lt[j].mu * dn0[j]));
    let diss_n = diag(&col(&|j| ln[j].dissipation));
    let diss_t = diag(&col(&|j| lt[j].dissipation));

    let size = 4 * m;
    let mut a = Mat::<f64>::zeros(size, size);
    let mut b = Mat::<f64>::zeros(size, size);
    let (cn, cu, cw, ct) = (0, m, 2 * m, 3 * m);
    let put = |target: &mut Mat<f64>, row: usize, colv: usize, block: &Mat<f64>| {
        for i in 0..m {
            for j in 0..m {
                target[(row + i, colv + j)] += block[(i, j)];
            }
        }
    };
    let k2 = k * k;
    // continuity: s δn = -(n₀ W)' + k n₀ U
    put(&mut a, cn, cw, &(-(d * &nd)));
    put(&mut a, cn, cu, &(&nd * k));
    put(&mut b, cn, cn, &eye);
    // x momentum: s n₀ U = -k δp + k[η(-kU - W') + λ(W' - kU)] + (η(U' + kW))'
    put(&mut a, cu, cn, &(&p_n * (-k)));
    put(&mut a, cu, ct, &(&p_t * (-k)));
    put(&mut a, cu, cu, &((&eta + &lam) * (-k2) + d * &eta * d));
    put(&mut a, cu, cw, &((&lam - &eta) * d * k + d * &eta * k));
    put(&mut b, cu, cu, &nd);
    // y momentum: s n₀ W = -δp' - kη(U' + kW) + (η(W' + kU) + λ(W' - kU))' - g δn
    put(&mut a, cw, cn, &(-(d * &p_n) - &eye * problem.gravity));
    put(&mut a, cw, ct, &(-(d * &p_t)));
    put(&mut a, cw, cu, &(&eta * d * (-k) + d * (&eta - &lam) * k));
    put(&mut a, cw, cw, &(&eta * (-k2) + d * (&eta + &lam) * d));
    put(&mut b, cw, cw, &nd);
    // energy: s n₀ δT = -n₀ T₀' W - k²(κ δT + μ δn) - δq_y' - p₀(W' - kU) - δ(nTζ)
    put(&mut a, ct, cn, &(&mu * (-k2) + d * &f_n - &diss_n));
    put(&mut a, ct, ct, &(&kap * (-k2) + d * &f_t - &diss_t));
    put(&mut a, ct, cw, &(-diag(&col(&|j| n0[j] * dt0[j])) - &p0 * d));
    put(&mut a, ct, cu, &(&p0 * k));
    put(&mut b, ct, ct, &nd);

    // boundary rows
    let clear = |a: &mut Mat<f64>, b: &mut Mat<f64>, row: usize| {
        for c in 0..size {
            a[(row, c)] = 0.0;
            b[(row, c)] = 0.0;
        }
    };
    for j in [0, m - 1] {
        clear(&mut a, &mut b, cu + j);
        for c in 0..m {
            a[(cu + j, cu + c)] = d[(j, c)];
        }
        clear(&mut a, &mut b, cw + j);
        a[(cw + j, cw + j)] = 1.0;
        clear(&mut a, &mut b, ct + j);
    }
    // the lid: no heat flux, F_n δn + F_T δT = 0
    let top = m - 1;
    for c in 0..m {
        a[(ct + top, cn + c)] = f_n[(top, c)];
        a[(ct + top, ct + c)] = f_t[(top, c)];
    }
    match problem.jump {
        Jump::None => a[(ct, ct)] = 1.0,
        Jump::Kinetic => {
            // δq = δ[n_c √(T/2π) (T_b - T)] at the base, -δq = F_n δn + F_T δT
            let two_pi = 2.0 * std::f64::consts::PI;
            let (nc, tb, tw) = (l[0].wall_density, problem.t_base, t0[0]);
            let flux = (tw / two_pi).sqrt();
            let dflux_dt = 0.5 / (two_pi * tw).sqrt();
            for c in 0..m {
                a[(ct, cn + c)] = f_n[(0, c)];
                a[(ct, ct + c)] = f_t[(0, c)];
            }
            a[(ct, cn)] += ln[0].wall_density * flux * (tb - tw);
            a[(ct, ct)] += lt[0].wall_density * flux * (tb - tw) + nc * dflux_dt * (tb - tw) - nc * flux;
        }
    }
    (a, b)
}

/// The cap on |s| for eigenvalues to count: a hundred times the largest
/// collision frequency of the state (no hydrodynamic rate is near it).
pub fn rate_cap(base: &Conductive) -> f64 {
    let mut cap: f64 = 0.0;
    for j in 0..base.n.len() {
        let phi = std::f64::consts::PI * base.n[j] / 4.0;
        let omega = 2.0 * base.n[j] * super::transport::chi(phi) * (std::f64::consts::PI * base.t[j]).sqrt();
        cap = cap.max(omega);
    }
    100.0 * cap
}

/// The leading mode at wave number k.
pub fn mode(problem: &Problem, base: &Conductive, k: f64) -> Option<Mode> {
    let (a, b) = operators(problem, base, k);
    leading_eigenvalue(&a, &b, rate_cap(base)).map(|(re, im)| Mode { k, growth_rate: re, frequency: im })
}
