//! The textbook results the checks compare with (m = σ = 1, k_B = 1).

use std::f64::consts::PI;

/// Henderson's equation of state of hard disks, Z = p / (n T) =
/// (1 + φ²/8) / (1 - φ)² (Mol. Phys. 30, 971 (1975)).
pub fn henderson_z(phi: f64) -> f64 {
    (1.0 + phi * phi / 8.0) / ((1.0 - phi) * (1.0 - phi))
}

/// Enskog's contact value of the pair correlation in 2D, consistent with
/// Henderson's equation (Z = 1 + 2φχ): χ = (1 - 7φ/16) / (1 - φ)².
pub fn contact_value(phi: f64) -> f64 {
    (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi))
}

/// Enskog collision frequency per disk, ω = 2 n σ χ sqrt(π T / m).
pub fn enskog_frequency(number_density: f64, temperature: f64) -> f64 {
    let phi = number_density * PI / 4.0;
    2.0 * number_density * contact_value(phi) * (PI * temperature).sqrt()
}

/// Carnahan–Starling for hard spheres: Z = P/(nT) = (1 + φ + φ² − φ³)/(1 −
/// φ)³ and the contact value g(σ) = (1 − φ/2)/(1 − φ)³.
pub fn carnahan_starling(phi: f64) -> (f64, f64) {
    let z = (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3);
    let g = (1.0 - 0.5 * phi) / (1.0 - phi).powi(3);
    (z, g)
}

/// Enskog collision frequency per sphere, ω = 4 n σ² χ sqrt(π T / m),
/// with Carnahan–Starling's contact value χ.
pub fn enskog_frequency_3d(number_density: f64, temperature: f64) -> f64 {
    let chi = carnahan_starling(number_density * PI / 6.0).1;
    4.0 * number_density * chi * (PI * temperature).sqrt()
}

/// Hydrostatic density profile of hard disks at uniform temperature T under
/// gravity g: dp/dy = -n g with p = n T Z(φ), i.e.
/// dn/dy = -n g / (T d(nZ)/dn), integrated with RK4 from `y0` to `y1`, with the
/// bottom density chosen (by bisection) so that width · ∫ n dy = N.
/// Returns (y, n) at `points` equally spaced heights.
pub fn hydrostatic_profile(
    n_disks: f64,
    width: f64,
    y0: f64,
    y1: f64,
    g: f64,
    t: f64,
    points: usize,
) -> Vec<(f64, f64)> {
    let dn_dy = |n: f64| {
        let phi = n * PI / 4.0;
        // d(nZ)/dn = Z + φ Z'(φ)
        let dz = phi / 4.0 / ((1.0 - phi) * (1.0 - phi)) + 2.0 * (1.0 + phi * phi / 8.0) / (1.0 - phi).powi(3);
        -n * g / (t * (henderson_z(phi) + phi * dz))
    };
    let steps = 4000;
    let h = (y1 - y0) / steps as f64;
    let integrate = |n_bottom: f64| -> (Vec<f64>, f64) {
        let mut n = n_bottom;
        let mut values = vec![n];
        let mut total = 0.0;
        for _ in 0..steps {
            let k1 = dn_dy(n);
            let k2 = dn_dy(n + 0.5 * h * k1);
            let k3 = dn_dy(n + 0.5 * h * k2);
            let k4 = dn_dy(n + h * k3);
            let next = n + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            total += 0.5 * (n + next) * h;
            n = next;
            values.push(n);
        }
        (values, total * width)
    };
    // the count grows with the bottom density: bisect on it, below close packing
    let (mut lo, mut hi) = (0.0, 4.0 / PI * 0.9);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if integrate(mid).1 < n_disks {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (values, _) = integrate(0.5 * (lo + hi));
    (0..points)
        .map(|k| {
            let y = y0 + (y1 - y0) * k as f64 / (points - 1).max(1) as f64;
            let idx = (((y - y0) / h).round() as usize).min(steps);
            (y, values[idx])
        })
        .collect()
}

/// The ideal-gas (barometric) profile with the same normalization.
pub fn barometric_profile(n_disks: f64, width: f64, y0: f64, y1: f64, g: f64, t: f64, y: f64) -> f64 {
    let k = g / t;
    let integral = if k > 0.0 { (1.0 - (-k * (y1 - y0)).exp()) / k } else { y1 - y0 };
    n_disks / width / integral * (-k * (y - y0)).exp()
}

/// Haff's law: T(t) = T0 / (1 + t / t0)², t0 = 4 / ((1 - r²) ω(T0)).
pub fn haff_temperature(t0_temperature: f64, omega0: f64, restitution: f64, time: f64) -> f64 {
    let t0 = 4.0 / ((1.0 - restitution * restitution) * omega0);
    t0_temperature / (1.0 + time / t0).powi(2)
}

/// Error function (Abramowitz & Stegun 7.1.26 refined by one Newton-free
/// series switch): absolute error below 1.5e-7, ample for KS tests.
pub fn erf(x: f64) -> f64 {
    let sign = if x < 0.0 { -1.0 } else { 1.0 };
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    sign * (1.0 - poly * (-x * x).exp())
}

/// CDF of a normal distribution of variance `var` about 0.
pub fn normal_cdf(x: f64, var: f64) -> f64 {
    0.5 * (1.0 + erf(x / (2.0 * var).sqrt()))
}

/// Kolmogorov-Smirnov distance of a sample to a CDF.
pub fn ks_distance(mut sample: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    sample.sort_by(f64::total_cmp);
    let n = sample.len() as f64;
    sample
        .iter()
        .enumerate()
        .map(|(k, &x)| {
            let f = cdf(x);
            (f - k as f64 / n).abs().max((f - (k + 1) as f64 / n).abs())
        })
        .fold(0.0, f64::max)
}

/// KS critical distance at significance 0.001 for n independent values.
pub fn ks_critical(n: usize) -> f64 {
    1.95 / (n as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enskog_frequency_at_the_papers_density_is_1_113() {
        let n = 0.18 * 4.0 / PI;
        assert!((enskog_frequency(n, 1.0) - 1.113).abs() < 1e-3);
        // Henderson and the contact value are consistent: Z = 1 + 2φχ
        for phi in [0.1, 0.3, 0.5] {
            assert!((henderson_z(phi) - (1.0 + 2.0 * phi * contact_value(phi))).abs() < 1e-12);
        }
    }

    #[test]
    fn hydrostatic_profile_is_normalized_and_dilute_limit_is_barometric() {
        let (w, y0, y1, g) = (50.0, 0.5, 49.5, 0.05);
        let profile = hydrostatic_profile(2.0, w, y0, y1, g, 1.0, 101);
        let total: f64 = profile.windows(2).map(|p| 0.5 * (p[0].1 + p[1].1) * (p[1].0 - p[0].0)).sum::<f64>() * w;
        assert!((total - 2.0).abs() < 1e-3 * 2.0);
        // 2 disks in 2500 σ²: ideal to well under 1%
        for &(y, n) in &profile {
            let ideal = barometric_profile(2.0, w, y0, y1, g, 1.0, y);
            assert!((n / ideal - 1.0).abs() < 0.01, "{y}: {n} vs {ideal}");
        }
    }

    #[test]
    fn erf_and_ks_behave() {
        assert!((erf(1.0) - 0.842_700_79).abs() < 2e-7);
        assert!((normal_cdf(0.0, 1.0) - 0.5).abs() < 1e-7);
        let uniform: Vec<f64> = (0..1000).map(|k| (k as f64 + 0.5) / 1000.0).collect();
        assert!(ks_distance(uniform, |x| x) <= 0.0005 + 1e-12);
    }
}
