//! Wall kinds and their collision rules (MODEL.md, "Walls").
//!
//! The bottom wall sits at y = 0 and the top at y = L, so a disk's centre
//! meets them at σ/2 and L - σ/2; elastic side walls likewise at σ/2 and
//! W - σ/2. Periodic sides have no wall: x wraps with period W.

use rand::RngExt;
use serde::{Deserialize, Serialize};

/// What the bottom or the top wall does to a disk that reaches it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HorizontalWall {
    /// Shear-free thermalizing wall: a new normal velocity from the
    /// flux-weighted Maxwellian, the tangential velocity unchanged.
    Thermal,
    /// Specular reflection: the normal velocity is reversed.
    Elastic,
}

/// What the lateral boundaries are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SideWalls {
    Elastic,
    Periodic,
}

/// Normal speed leaving a thermal wall at temperature `temperature` (m = 1),
/// drawn from the flux-weighted Maxwellian P(v) = (v/T) exp(-v²/2T):
/// v = sqrt(-2 T ln U) with U uniform in (0, 1]. Sampling a half-Gaussian
/// instead is the classic bug: an elastic gas then settles at T/2.
#[inline]
pub fn thermal_normal_speed<R: rand::Rng>(temperature: f64, rng: &mut R) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    (-2.0 * temperature * u.ln()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn thermal_speeds_have_the_flux_weighted_moments() {
        // flux-weighted Maxwellian at T: <v²> = 2T, <v> = sqrt(πT/2)
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let t = 1.7;
        let n = 200_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let v = thermal_normal_speed(t, &mut rng);
            assert!(v >= 0.0);
            s1 += v;
            s2 += v * v;
        }
        let (m1, m2) = (s1 / n as f64, s2 / n as f64);
        assert!((m2 - 2.0 * t).abs() < 0.02 * 2.0 * t, "{m2}");
        assert!((m1 - (std::f64::consts::PI * t / 2.0).sqrt()).abs() < 0.01, "{m1}");
    }
}
