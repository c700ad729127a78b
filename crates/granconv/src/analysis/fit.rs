//! Onset fits: y = b w + A sqrt(x - x_c) above the onset x_c and y = b w
//! below (b = 0 when the model has no baseline), by least squares. The
//! baseline's regressor w is 1 for a constant floor, or a quantity the
//! floor is proportional to (the temperature, for C_tot's fluctuation
//! floor). A model needs more distinct x than parameters: with fewer there
//! is no fit ([`min_distinct_x`]).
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
    /// The onset sits at the lower end of the search (min(0, lowest x)):
    /// the data rise from their lowest x and do not place an onset.
    pub at_edge: bool,
}

/// The best (x_c, A, b, residual sum) for fixed data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    pub onset: f64,
    pub amplitude: f64,
    pub baseline: f64,
    pub rss: f64,
}

/// Best A and b, and the residual sum, at onset `xc`; `w` is the
/// baseline's regressor per point (None: no baseline).
fn solve_at(x: &[f64], y: &[f64], w: Option<&[f64]>, xc: f64) -> Solution {
    let s: Vec<f64> = x.iter().map(|&x| (x - xc).max(0.0).sqrt()).collect();
    let (ss, sy) = s.iter().zip(y).fold((0.0, 0.0), |(ss, sy), (&s, &y)| (ss + s * s, sy + s * y));
    let floor_only = |w: &[f64]| {
        let (wy, ww) = w.iter().zip(y).fold((0.0, 0.0), |(wy, ww), (&w, &y)| (wy + w * y, ww + w * w));
        if ww > 0.0 { wy / ww } else { 0.0 }
    };
    let (mut a, mut b) = match w {
        Some(w) => {
            // normal equations of y = b w + A s
            let (mut sw, mut ww, mut wy) = (0.0, 0.0, 0.0);
            for k in 0..x.len() {
                sw += s[k] * w[k];
                ww += w[k] * w[k];
                wy += w[k] * y[k];
            }
            let det = ww * ss - sw * sw;
            if det.abs() <= 1e-12 * (ww * ss).max(1e-300) {
                (0.0, floor_only(w))
            } else {
                ((ww * sy - sw * wy) / det, (ss * wy - sw * sy) / det)
            }
        }
        None if ss > 0.0 => (sy / ss, 0.0),
        None => (0.0, 0.0),
    };
    // the onset of a rising curve: a negative amplitude means no onset here
    if a < 0.0 {
        a = 0.0;
        b = w.map_or(0.0, floor_only);
    }
    let rss = (0..x.len()).map(|k| (y[k] - b * w.map_or(0.0, |w| w[k]) - a * s[k]).powi(2)).sum();
    Solution { onset: xc, amplitude: a, baseline: b, rss }
}

/// The distinct x a model needs: one more than its parameters (x_c, A and
/// the baseline's b when it has one), so that the residual says something.
pub fn min_distinct_x(baseline: bool) -> usize {
    if baseline { 4 } else { 3 }
}

/// Least-squares fit of the onset model with a constant baseline (or none).
pub fn fit_onset(x: &[f64], y: &[f64], baseline: bool) -> Option<Solution> {
    let ones = vec![1.0; x.len()];
    fit_onset_scaled(x, y, baseline.then_some(ones.as_slice()))
}

/// Least-squares fit of y = b w + A sqrt(x - x_c) (`w` None: no baseline);
/// None with fewer distinct x than [`min_distinct_x`]. The onset is
/// searched between min(0, min x) and the second-largest x.
pub fn fit_onset_scaled(x: &[f64], y: &[f64], w: Option<&[f64]>) -> Option<Solution> {
    let mut distinct: Vec<f64> = x.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() < min_distinct_x(w.is_some()) || w.is_some_and(|w| w.iter().any(|v| !v.is_finite())) {
        return None;
    }
    let lo = distinct[0].min(0.0);
    let hi = distinct[distinct.len() - 2];
    let steps = 400;
    let at = |k: usize| lo + (hi - lo) * k as f64 / steps as f64;
    let (best_k, _) =
        (0..=steps).map(|k| (k, solve_at(x, y, w, at(k)).rss)).min_by(|a, b| a.1.total_cmp(&b.1)).expect("steps > 0");
    // golden section on the bracket around the best grid point
    let (mut a, mut b) = (at(best_k.saturating_sub(1)), at((best_k + 1).min(steps)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if solve_at(x, y, w, c).rss <= solve_at(x, y, w, d).rss {
            b = d;
        } else {
            a = c;
        }
    }
    let refined = solve_at(x, y, w, 0.5 * (a + b));
    let grid = solve_at(x, y, w, at(best_k));
    Some(if refined.rss <= grid.rss { refined } else { grid })
}

/// Measurements at one x: each run's value and standard error, and the
/// baseline's regressor of each run (empty: 1 for every run).
#[derive(Clone, Debug)]
pub struct Group {
    pub x: f64,
    pub runs: Vec<(f64, f64)>,
    pub scale: Vec<f64>,
}

impl Group {
    fn scale_of(&self, k: usize) -> f64 {
        self.scale.get(k).copied().unwrap_or(1.0)
    }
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
    // (x, y, baseline regressor) of each point
    let flatten = |pick: &mut dyn FnMut(&Group) -> Vec<(f64, f64)>| -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut xs, mut ys, mut ws) = (Vec::new(), Vec::new(), Vec::new());
        for g in groups {
            for (v, w) in pick(g) {
                xs.push(g.x);
                ys.push(v);
                ws.push(w);
            }
        }
        (xs, ys, ws)
    };
    let fit = |x: &[f64], y: &[f64], w: &[f64]| fit_onset_scaled(x, y, baseline.then_some(w));
    let (x, y, w) = flatten(&mut |g| {
        (0..g.runs.len()).map(|k| (transform(g.runs[k].0), g.scale_of(k))).filter(|p| p.0.is_finite()).collect()
    });
    let best = fit(&x, &y, &w)?;
    let mut rng = Rng::seed_from_u64(seed);
    let mut samples = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        let (bx, by, bw) = flatten(&mut |g| {
            let runs: Vec<usize> = (0..g.runs.len()).filter(|&k| g.runs[k].0.is_finite()).collect();
            (0..runs.len())
                .map(|_| {
                    let k = runs[rng.random_range(0..runs.len())];
                    let (v, e) = g.runs[k];
                    let jitter: f64 = StandardNormal.sample(&mut rng);
                    (transform(v + if e.is_finite() { e * jitter } else { 0.0 }), g.scale_of(k))
                })
                .collect()
        });
        if let Some(s) = fit(&bx, &by, &bw) {
            samples.push(s);
        }
    }
    // errors need a spread: without two resampled fits there is none to give
    if samples.len() < 2 {
        return None;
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
        at_edge: best.onset <= x.iter().copied().fold(0.0, f64::min) + 1e-9,
    })
}

/// The model's value at x (a constant baseline, or none).
pub fn model(fit: &OnsetFit, x: f64) -> f64 {
    model_scaled(fit, x, 1.0)
}

/// The model's value at x with the baseline's regressor `w` there.
pub fn model_scaled(fit: &OnsetFit, x: f64, w: f64) -> f64 {
    fit.baseline * w + fit.amplitude * (x - fit.onset).max(0.0).sqrt()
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
                Group { x, runs, scale: vec![] }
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
    fn a_baseline_proportional_to_the_temperature_is_recovered_where_a_constant_one_fails() {
        // y = 0.005 T(x) + 0.0013 sqrt(x - 18), with T falling from 1 to 0.1
        let x: Vec<f64> = (0..=20).map(|k| 2.0 * k as f64).collect();
        let t: Vec<f64> = x.iter().map(|&x| 1.0 / (1.0 + 0.225 * x)).collect();
        let y: Vec<f64> = x.iter().zip(&t).map(|(&x, &t)| 0.005 * t + 0.0013 * (x - 18.0f64).max(0.0).sqrt()).collect();
        let s = fit_onset_scaled(&x, &y, Some(&t)).unwrap();
        assert!((s.onset - 18.0).abs() < 1e-4 && (s.baseline - 0.005).abs() < 1e-9, "{s:?}");
        assert!(s.rss < 1e-20, "{s:?}");
        // a constant floor cannot follow it: the residual stays
        let c = fit_onset(&x, &y, true).unwrap();
        assert!(c.rss > 1e-8, "{c:?}");
    }

    #[test]
    fn too_few_distinct_x_give_no_fit() {
        // two qN values: no onset can be told (it was qN_c = 0 ± 0)
        let x = [0.0, 0.0, 4.0, 4.0];
        let y = [0.001, 0.002, 0.01, 0.012];
        assert!(fit_onset(&x, &y, false).is_none());
        assert!(fit_onset(&x, &y, true).is_none());
        let x = [0.0, 4.0, 8.0];
        assert!(fit_onset(&x, &y[..3], false).is_some());
        assert!(fit_onset(&x, &y[..3], true).is_none(), "three parameters need four qN");
        let groups: Vec<Group> = [0.0, 4.0]
            .iter()
            .map(|&x| Group { x, runs: vec![(0.01 * x, 0.001), (0.011 * x, 0.001)], scale: vec![] })
            .collect();
        assert!(fit_with_bootstrap(&groups, f64::abs, false, 100, 1).is_none());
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
