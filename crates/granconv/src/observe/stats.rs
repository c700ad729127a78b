//! Means and standard errors of per-window series by block averaging: the
//! windows are grouped into (at most) ten blocks of equal length, and the
//! error is the standard deviation of the block means over sqrt(blocks).
//! Blocks longer than the correlation time of the rolls make the error
//! honest even when successive windows are correlated.

/// (mean, standard error); the error is NaN with fewer than two blocks.
pub fn block_mean_error(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let blocks = n.min(10);
    let size = n / blocks;
    if blocks < 2 {
        return (mean, f64::NAN);
    }
    let means: Vec<f64> =
        (0..blocks).map(|b| values[b * size..(b + 1) * size].iter().sum::<f64>() / size as f64).collect();
    let m = means.iter().sum::<f64>() / blocks as f64;
    let var = means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (blocks - 1) as f64;
    (mean, (var / blocks as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_of_independent_values_is_sigma_over_sqrt_n() {
        // alternating ±1: blocks of 10 have mean 0 exactly
        let v: Vec<f64> = (0..100).map(|k| if k % 2 == 0 { 1.0 } else { -1.0 }).collect();
        assert_eq!(block_mean_error(&v), (0.0, 0.0));
        let v = [1.0, 3.0];
        let (m, e) = block_mean_error(&v);
        assert_eq!(m, 2.0);
        assert!((e - 1.0).abs() < 1e-12);
        assert!(block_mean_error(&[5.0]).1.is_nan());
    }
}
