//! The conductive (static) state: n(y) and T(y) of the gas at rest between
//! the thermal base and the elastic lid, from the granular Navier–Stokes
//! equations without flow,
//!
//!   dp/dy = -n g,   dq/dy = -n T ζ,   q = -κ dT/dy - μ dn/dy,
//!
//! with T = T_base at the base (or the kinetic temperature jump), q = 0 at
//! the lid and W ∫ n dy = N. Chebyshev collocation of ln n and ln T (they
//! stay positive), solved by damped Newton with continuation in q from the
//! elastic gas (isothermal: Henderson's hydrostatic profile).

use super::cheb::Grid;
use super::transport::{Coefficients, Local, local};
use super::{Jump, Problem, TheoryError};
use faer::Mat;
use faer::linalg::solvers::Solve;
use serde::Serialize;

/// The solved static state on the collocation grid.
#[derive(Clone, Debug)]
pub struct Conductive {
    pub grid: Grid,
    pub n: Vec<f64>,
    pub t: Vec<f64>,
    /// Upward heat flux q(y).
    pub q: Vec<f64>,
    pub alpha: f64,
    pub coefficients: Coefficients,
}

/// The numbers a run's summary also reports, from the theory.
#[derive(Clone, Debug, Serialize)]
pub struct ConductiveSummary {
    pub qn: f64,
    /// T of the bottom row of cells minus T of the top row (cells as in the
    /// run's grid: density-weighted means over each row's height).
    pub delta: f64,
    pub t_bottom_row: f64,
    pub t_top_row: f64,
    /// Heat flux through the base per unit length, Q(0).
    pub heat_flux_base: f64,
    /// The gas temperature at the base (T_base where no jump is allowed).
    pub t_at_base: f64,
    pub t_at_lid: f64,
    /// Area fraction at the base and at the lid.
    pub phi_at_base: f64,
    pub phi_at_lid: f64,
    /// Knudsen number λ/L with λ = 1/(2√2 n̄ σ χ(φ̄)) at the mean density.
    pub knudsen: f64,
}

impl Conductive {
    pub fn local(&self, j: usize) -> Local {
        local(self.n[j], self.t[j], self.alpha, self.coefficients)
    }

    /// Density-weighted mean temperature over heights [y0, y1] (the MD's
    /// cell temperature averages over the disks in the cells).
    pub fn mean_temperature(&self, y0: f64, y1: f64) -> f64 {
        let steps = 400;
        let (mut nt, mut nn) = (0.0, 0.0);
        for k in 0..steps {
            let y = (y0 + (y1 - y0) * (k as f64 + 0.5) / steps as f64).clamp(self.grid.a, self.grid.b);
            let n = self.grid.interpolate(&self.n, y);
            nt += n * self.grid.interpolate(&self.t, y);
            nn += n;
        }
        nt / nn
    }

    pub fn summary(&self, problem: &Problem) -> ConductiveSummary {
        let last = self.n.len() - 1;
        let row = problem.height / problem.rows as f64;
        let t_bottom_row = self.mean_temperature(0.0, row);
        let t_top_row = self.mean_temperature(problem.height - row, problem.height);
        let nbar = problem.n_disks / (problem.width * (self.grid.b - self.grid.a));
        let phibar = std::f64::consts::PI * nbar / 4.0;
        let chi = match self.coefficients {
            Coefficients::Enskog => super::transport::chi(phibar),
            Coefficients::Dilute => 1.0,
        };
        ConductiveSummary {
            qn: problem.qn,
            delta: t_bottom_row - t_top_row,
            t_bottom_row,
            t_top_row,
            heat_flux_base: self.q[0],
            t_at_base: self.t[0],
            t_at_lid: self.t[last],
            phi_at_base: std::f64::consts::PI * self.n[0] / 4.0,
            phi_at_lid: std::f64::consts::PI * self.n[last] / 4.0,
            knudsen: 1.0 / (2.0 * 2f64.sqrt() * nbar * chi) / problem.height,
        }
    }
}

/// Residuals of the collocation equations for the unknowns
/// x = (ln n_0 .. ln n_m, ln T_0 .. ln T_m).
fn residual(problem: &Problem, grid: &Grid, alpha: f64, x: &[f64]) -> Vec<f64> {
    let m = grid.len();
    let n: Vec<f64> = x[..m].iter().map(|v| v.exp()).collect();
    let t: Vec<f64> = x[m..].iter().map(|v| v.exp()).collect();
    let loc: Vec<Local> = (0..m).map(|j| local(n[j], t[j], alpha, problem.coefficients)).collect();
    let p: Vec<f64> = loc.iter().map(|l| l.p).collect();
    let dp = grid.derivative(&p);
    let dn = grid.derivative(&n);
    let dt = grid.derivative(&t);
    let q: Vec<f64> = (0..m).map(|j| -loc[j].kappa * dt[j] - loc[j].mu * dn[j]).collect();
    let dq = grid.derivative(&q);
    let mut r = vec![0.0; 2 * m];
    // momentum balance, scaled by the base's weight g n̄ (rows of order one)
    let scale_p = problem.gravity.max(1e-12) * problem.n_disks / (problem.width * (grid.b - grid.a));
    for j in 0..m - 1 {
        r[j] = (dp[j] + n[j] * problem.gravity) / scale_p;
    }
    // the last momentum row is the number of disks
    r[m - 1] = problem.width * grid.integral(&n) / problem.n_disks - 1.0;
    // energy rows, scaled by conduction across the layer, κ(n̄, T_base) T_base / L²
    let tb = problem.t_base;
    let nbar = problem.n_disks / (problem.width * (grid.b - grid.a));
    let depth = grid.b - grid.a;
    let scale_q = local(nbar, tb, 1.0, problem.coefficients).kappa * tb / depth;
    let scale_e = scale_q / depth;
    for j in 1..m - 1 {
        r[m + j] = (dq[j] + loc[j].dissipation) / scale_e;
    }
    r[m] = match problem.jump {
        Jump::None => t[0] / tb - 1.0,
        // the flux the wall hands over: per hit T_base - T in the normal
        // degree of freedom, hits at the rate n_c √(T/2π) (n_c = p/T)
        Jump::Kinetic => {
            (q[0] - loc[0].wall_density * (t[0] / (2.0 * std::f64::consts::PI)).sqrt() * (tb - t[0])) / scale_q
        }
    };
    r[2 * m - 1] = q[m - 1] / scale_q;
    r
}

/// Newton's method on the collocation equations from the guess `x`.
fn newton(problem: &Problem, grid: &Grid, alpha: f64, x: &mut [f64]) -> Result<(), String> {
    let size = x.len();
    let norm = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut r = residual(problem, grid, alpha, x);
    for _ in 0..30 {
        let mut jac = Mat::<f64>::zeros(size, size);
        for k in 0..size {
            let h = 1e-7;
            let keep = x[k];
            x[k] = keep + h;
            let rp = residual(problem, grid, alpha, x);
            x[k] = keep - h;
            let rm = residual(problem, grid, alpha, x);
            x[k] = keep;
            for i in 0..size {
                jac[(i, k)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let mut rhs = Mat::<f64>::zeros(size, 1);
        for i in 0..size {
            rhs[(i, 0)] = -r[i];
        }
        let step = jac.partial_piv_lu().solve(&rhs);
        let dx: Vec<f64> = (0..size).map(|i| step[(i, 0)]).collect();
        if dx.iter().any(|v| !v.is_finite()) {
            return Err("singular Newton step".into());
        }
        // damped: halve the step until the residual falls
        let r0 = norm(&r);
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + lambda * b).collect();
            let rt = residual(problem, grid, alpha, &trial);
            // (a step into the round-off floor of the residual is taken)
            if rt.iter().all(|v| v.is_finite()) && (norm(&rt) < r0 || norm(&rt) < 1e-10) {
                x.copy_from_slice(&trial);
                r = rt;
                break;
            }
            lambda /= 2.0;
            if lambda < 1e-3 {
                return Err("Newton's step does not reduce the residual".into());
            }
        }
        // converged when a full step changes no ln n, ln T by 10⁻¹⁰ (the
        // residual's round-off floor is near 10⁻¹²)
        let big = dx.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if big < 1e-10 || norm(&r) < 1e-10 {
            return Ok(());
        }
    }
    // the rows are of order one: a residual of 10⁻⁸ is converged for any use
    if norm(&r) < 1e-8 {
        return Ok(());
    }
    Err(format!("Newton did not converge in 30 steps (residual {:.1e})", norm(&r)))
}

/// Solves the static state of `problem` at its q (continuation from q = 0).
pub fn solve(problem: &Problem) -> Result<Conductive, TheoryError> {
    solve_from(problem, None)
}

/// As [`solve`], starting the continuation from an already solved state of
/// the same geometry (at a smaller or larger q).
pub fn solve_from(problem: &Problem, start: Option<&Conductive>) -> Result<Conductive, TheoryError> {
    let a = 0.5;
    let b = problem.height - 0.5;
    let grid = Grid::new(problem.points, a, b);
    let m = grid.len();
    let alpha_target = 1.0 - 2.0 * problem.q;
    let (mut x, mut alpha) = match start {
        Some(s) if s.n.len() == m && s.coefficients == problem.coefficients => {
            let mut x: Vec<f64> = s.n.iter().map(|v| v.ln()).collect();
            x.extend(s.t.iter().map(|v| v.ln()));
            (x, s.alpha)
        }
        _ => {
            // the elastic gas: isothermal at T_base, hydrostatic with
            // Henderson's equation (RK4; Newton then polishes it, and takes the
            // dilute set to its ideal-gas profile)
            let tb = problem.t_base;
            let profile = crate::validate::theory::hydrostatic_profile(
                problem.n_disks,
                problem.width,
                a,
                b,
                problem.gravity,
                tb,
                4001,
            );
            let at = |y: f64| {
                let k = (((y - a) / (b - a)) * 4000.0).round().clamp(0.0, 4000.0) as usize;
                profile[k].1
            };
            let mut x: Vec<f64> = grid.y.iter().map(|&y| at(y).ln()).collect();
            x.extend(std::iter::repeat_n(tb.ln(), m));
            newton(&problem.at_qn(0.0), &grid, 1.0, &mut x)
                .map_err(|e| TheoryError::NoSolution(format!("elastic gas: {e}")))?;
            (x, 1.0)
        }
    };
    // continuation in α towards the target, the step halved on failure
    let mut step = (alpha_target - alpha) / 4.0;
    let mut tries = 0;
    while alpha != alpha_target {
        let next = if (alpha_target - alpha).abs() <= step.abs() * 1.000001 { alpha_target } else { alpha + step };
        let mut trial = x.clone();
        match newton(problem, &grid, next, &mut trial) {
            Ok(()) => {
                x = trial;
                alpha = next;
                step *= 1.5;
            }
            Err(e) => {
                step /= 2.0;
                tries += 1;
                if tries > 30 {
                    let phi_lid = std::f64::consts::PI * x[m - 1].exp() / 4.0;
                    let dense = if phi_lid > 0.6 {
                        format!(
                            "; the gas under the lid has reached area fraction {phi_lid:.2}, where the fluid's \
                             equation of state and transport coefficients end (the disks would freeze there)"
                        )
                    } else {
                        String::new()
                    };
                    return Err(TheoryError::NoSolution(format!(
                        "the static state does not continue past qN = {:.3} ({e}){dense}; a smaller \
                         collisions.qn has one",
                        (1.0 - alpha) / 2.0 * problem.n_disks
                    )));
                }
            }
        }
    }
    let n: Vec<f64> = x[..m].iter().map(|v| v.exp()).collect();
    let t: Vec<f64> = x[m..].iter().map(|v| v.exp()).collect();
    let dn = grid.derivative(&n);
    let dt = grid.derivative(&t);
    let q = (0..m)
        .map(|j| {
            let l = local(n[j], t[j], alpha, problem.coefficients);
            -l.kappa * dt[j] - l.mu * dn[j]
        })
        .collect();
    Ok(Conductive { grid, n, t, q, alpha, coefficients: problem.coefficients })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;
    use crate::validate::theory::hydrostatic_profile;

    fn problem(sets: &[&str], jump: Jump, points: usize) -> Problem {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let c = Config::from_toml("", "test", &sets).unwrap();
        let mut p = Problem::from_config(&c, Coefficients::Enskog, jump).unwrap();
        p.points = points;
        p
    }

    #[test]
    fn the_elastic_limit_is_isothermal_and_hydrostatic_with_hendersons_equation() {
        // q = 0 under strong gravity (Fr = 2.5): T = T_base everywhere and
        // n(y) the Henderson hydrostatic profile `granconv validate` checks
        // the MD against (RK4 with 4000 steps: accurate to ~1e-9)
        for jump in [Jump::None, Jump::Kinetic] {
            let p = problem(&["collisions.q=0", "system.froude=2.5"], jump, 40);
            let s = solve(&p).unwrap();
            let reference = hydrostatic_profile(p.n_disks, p.width, 0.5, p.height - 0.5, p.gravity, 1.0, 4001);
            for (y, n) in reference.iter().step_by(100) {
                let theory = s.grid.interpolate(&s.n, *y);
                assert!((theory / n - 1.0).abs() < 1e-7, "{jump:?} y = {y}: {theory} vs {n}");
            }
            assert!(s.t.iter().all(|t| (t - 1.0).abs() < 1e-10));
            assert!(s.q.iter().all(|q| q.abs() < 1e-10));
        }
    }

    #[test]
    fn heat_through_the_base_is_dissipated_in_the_bulk_and_the_count_is_n() {
        for jump in [Jump::None, Jump::Kinetic] {
            let p = problem(&["collisions.qn=4"], jump, 48);
            let s = solve(&p).unwrap();
            let dissipation: Vec<f64> = (0..s.n.len()).map(|j| s.local(j).dissipation).collect();
            let total = s.grid.integral(&dissipation);
            assert!((total / s.q[0] - 1.0).abs() < 1e-6, "{jump:?}: {total} vs {}", s.q[0]);
            assert!((p.width * s.grid.integral(&s.n) / p.n_disks - 1.0).abs() < 1e-12);
            assert!(s.q[s.q.len() - 1].abs() < 1e-9 * s.q[0]);
            // hotter and thinner at the base than at the lid
            assert!(s.t[0] > s.t[s.t.len() - 1] && s.n[0] < s.n[s.n.len() - 1]);
        }
        // the jump's flux balance: q(0) = n_c √(T/2π) (T_base - T(0))
        let p = problem(&["collisions.qn=4"], Jump::Kinetic, 48);
        let s = solve(&p).unwrap();
        let l = s.local(0);
        let expect = l.wall_density * (s.t[0] / (2.0 * std::f64::consts::PI)).sqrt() * (1.0 - s.t[0]);
        assert!((s.q[0] / expect - 1.0).abs() < 1e-9);
    }

    #[test]
    fn delta_and_heat_flux_converge_with_the_grid() {
        let at = |points| {
            let p = problem(&["collisions.qn=20"], Jump::Kinetic, points);
            solve(&p).unwrap().summary(&p)
        };
        let (a, b, c) = (at(24), at(36), at(64));
        let d1 = (a.delta - c.delta).abs() + (a.heat_flux_base - c.heat_flux_base).abs();
        let d2 = (b.delta - c.delta).abs() + (b.heat_flux_base - c.heat_flux_base).abs();
        assert!(d2 < 1e-6 && d2 <= d1, "{d1:e} {d2:e}");
    }
}
