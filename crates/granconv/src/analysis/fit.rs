//! Onset fits: y = b + A sqrt(x - x_c) above the onset x_c and y = b below
//! (b = 0 when the model has no baseline), by least squares.
//!
//! For a fixed x_c the model is linear in (b, A), so the best b and A follow
//! from the normal equations; the residual sum over x_c is then minimised by
//! a scan followed by golden-section refinement. Uncertainties come from a
//! bootstrap over seeds: at each x, the runs are drawn again with
//! replacement, each drawn value is moved by a normal deviate of its own
//! standard error (so two seeds alone do not understate the spread), the
//! transform (|·| for the circulation, whose sign is random) is applied, and
//! the fit is redone.

use rand::rngs::Xoshiro256PlusPlus as Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

/// A fitted onset with bootstrap errors.
#[derive(Clone, Debug, Serialize)]
pub struct OnsetFit {
    pub onset: f64,
    pub onset_err: f64,
    pub amplitude: f64,
    pub amplitude_err: f64,
    /// 0 (and error 0) when the model has no baseline.
    pub baseline: f64,
    pub baseline_err: f64,
    /// Root-mean-square residual of the fit.
    pub rms_residual: f64,
    pub points: usize,
    pub resamples: usize,
}

/// The best (x_c, A, b, residual sum) for fixed data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    pub onset: f64,
    pub amplitude: f64,
    pub baseline: f64,
    pub rss: f64,
}

/// Best A and b, and the residual sum, at onset `xc`.
fn solve_at(x: &[f64], y: &[f64], xc: f64, baseline: bool) -> Solution {
    let s: Vec<f64> = x.iter().map(|&x| (x - xc).max(0.0).sqrt()).collect();
    let n = x.len() as f64;
    let (ss, sy, s1, y1) = s
        .iter()
        .zip(y)
        .fold((0.0, 0.0, 0.0, 0.0), |(ss, sy, s1, y1), (&s, &y)| (ss + s * s, sy + s * y, s1 + s, y1 + y));
    let (mut a, mut b) = if baseline {
        let det = n * ss - s1 * s1;
        if det.abs() <= 1e-12 * (n * ss).max(1e-300) {
            (0.0, y1 / n)
        } else {
            ((n * sy - s1 * y1) / det, (ss * y1 - s1 * sy) / det)
        }
    } else if ss > 0.0 {
        (sy / ss, 0.0)
    } else {
        (0.0, 0.0)
    };
    // the onset of a rising curve: a negative amplitude means no onset here
    if a < 0.0 {
        a = 0.0;
        b = if baseline { y1 / n } else { 0.0 };
    }
    let rss = s.iter().zip(y).map(|(&s, &y)| (y - b - a * s).powi(2)).sum();
    Solution { onset: xc, amplitude: a, baseline: b, rss }
}

/// Least-squares fit of the onset model; None with fewer than three points.
/// The onset is searched between min(0, min x) and the second-largest x.
pub fn fit_onset(x: &[f64], y: &[f64], baseline: bool) -> Option<Solution> {
    let mut distinct: Vec<f64> = x.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if x.len() < 3 || distinct.len() < 2 {
        return None;
    }
    let lo = distinct[0].min(0.0);
    let hi = distinct[distinct.len() - 2];
    let steps = 400;
    let at = |k: usize| lo + (hi - lo) * k as f64 / steps as f64;
    let (best_k, _) = (0..=steps)
        .map(|k| (k, solve_at(x, y, at(k), baseline).rss))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("steps > 0");
    // golden section on the bracket around the best grid point
    let (mut a, mut b) = (at(best_k.saturating_sub(1)), at((best_k + 1).min(steps)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if solve_at(x, y, c, baseline).rss <= solve_at(x, y, d, baseline).rss {
            b = d;
        } else {
            a = c;
        }
    }
    let refined = solve_at(x, y, 0.5 * (a + b), baseline);
    let grid = solve_at(x, y, at(best_k), baseline);
    Some(if refined.rss <= grid.rss { refined } else { grid })
}

/// Measurements at one x: each run's value and standard error.
#[derive(Clone, Debug)]
pub struct Group {
    pub x: f64,
    pub runs: Vec<(f64, f64)>,
}

/// Fits the onset to every run of `groups` after `transform`, with errors
/// from `resamples` bootstrap fits (seeded: the same data give the same
/// errors).
pub fn fit_with_bootstrap(
    groups: &[Group],
    transform: fn(f64) -> f64,
    baseline: bool,
    resamples: usize,
    seed: u64,
) -> Option<OnsetFit> {
    let flatten = |pick: &mut dyn FnMut(&Group) -> Vec<f64>| -> (Vec<f64>, Vec<f64>) {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for g in groups {
            for v in pick(g) {
                xs.push(g.x);
                ys.push(v);
            }
        }
        (xs, ys)
    };
    let (x, y) = flatten(&mut |g| g.runs.iter().map(|r| transform(r.0)).filter(|v| v.is_finite()).collect());
    let best = fit_onset(&x, &y, baseline)?;
    let mut rng = Rng::seed_from_u64(seed);
    let mut samples = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        let (bx, by) = flatten(&mut |g| {
            let runs: Vec<&(f64, f64)> = g.runs.iter().filter(|r| r.0.is_finite()).collect();
            (0..runs.len())
                .map(|_| {
                    let (v, e) = *runs[rng.random_range(0..runs.len())];
                    let jitter: f64 = StandardNormal.sample(&mut rng);
                    transform(v + if e.is_finite() { e * jitter } else { 0.0 })
                })
                .collect()
        });
        if let Some(s) = fit_onset(&bx, &by, baseline) {
            samples.push(s);
        }
    }
    let sd = |f: fn(&Solution) -> f64| {
        let n = samples.len() as f64;
        let m = samples.iter().map(f).sum::<f64>() / n;
        (samples.iter().map(|s| (f(s) - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    Some(OnsetFit {
        onset: best.onset,
        onset_err: sd(|s| s.onset),
        amplitude: best.amplitude,
        amplitude_err: sd(|s| s.amplitude),
        baseline: best.baseline,
        baseline_err: if baseline { sd(|s| s.baseline) } else { 0.0 },
        rms_residual: (best.rss / x.len() as f64).sqrt(),
        points: x.len(),
        resamples: samples.len(),
    })
}

/// The model's value at x.
pub fn model(fit: &OnsetFit, x: f64) -> f64 {
    fit.baseline + fit.amplitude * (x - fit.onset).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(xc: f64, a: f64, b: f64, noise: f64, seeds: usize, signed: bool) -> Vec<Group> {
        let mut rng = Rng::seed_from_u64(7);
        (0..=25)
            .map(|k| {
                let x = 2.0 * k as f64;
                let runs = (0..seeds)
                    .map(|s| {
                        let sign = if signed && s % 2 == 1 { -1.0 } else { 1.0 };
                        let e: f64 = StandardNormal.sample(&mut rng);
                        (sign * (b + a * (x - xc).max(0.0).sqrt()) + noise * e, noise)
                    })
                    .collect();
                Group { x, runs }
            })
            .collect()
    }

    #[test]
    fn exact_data_are_fitted_exactly() {
        let x: Vec<f64> = (0..30).map(|k| k as f64 * 1.7).collect();
        let y: Vec<f64> = x.iter().map(|&x| 0.04 * (x - 3.8f64).max(0.0).sqrt()).collect();
        let s = fit_onset(&x, &y, false).unwrap();
        assert!((s.onset - 3.8).abs() < 1e-6, "{s:?}");
        assert!((s.amplitude - 0.04).abs() < 1e-8, "{s:?}");
        let y: Vec<f64> = x.iter().map(|&x| 0.002 + 0.0013 * (x - 18.0f64).max(0.0).sqrt()).collect();
        let s = fit_onset(&x, &y, true).unwrap();
        assert!((s.onset - 18.0).abs() < 1e-5 && (s.baseline - 0.002).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn the_bootstrap_recovers_a_noisy_onset_of_random_sign() {
        // Φ = ±0.04 sqrt(qN - 3.8) with noise 0.004, three seeds, alternating sign
        let groups = synthetic(3.8, 0.04, 0.0, 0.004, 3, true);
        let f = fit_with_bootstrap(&groups, f64::abs, false, 400, 1).unwrap();
        assert!(f.onset_err > 0.0 && f.onset_err < 2.0, "{f:?}");
        assert!((f.onset - 3.8).abs() < 3.0 * f.onset_err, "{f:?}");
        assert!((f.amplitude - 0.04).abs() < 3.0 * f.amplitude_err, "{f:?}");
        assert!(f.amplitude_err < 0.005, "{f:?}");
        // the same data and seed: the same errors
        let g = fit_with_bootstrap(&groups, f64::abs, false, 400, 1).unwrap();
        assert_eq!(f.onset_err, g.onset_err);
    }

    #[test]
    fn an_onset_above_a_baseline_is_recovered_and_told_from_another() {
        let groups = synthetic(18.0, 0.0013, 0.003, 0.0003, 3, false);
        let f = fit_with_bootstrap(&groups, |v| v, true, 400, 2).unwrap();
        assert!((f.onset - 18.0).abs() < 3.0 * f.onset_err, "{f:?}");
        assert!((f.amplitude - 0.0013).abs() < 3.0 * f.amplitude_err, "{f:?}");
        assert!((f.baseline - 0.003).abs() < 3.0 * f.baseline_err, "{f:?}");
        // the fit has the power to tell 3.8 from 18
        assert!((f.onset - 3.8).abs() > 5.0 * f.onset_err, "{f:?}");
    }
}
