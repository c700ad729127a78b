//! Constitutive relations of a granular gas of inelastic hard disks (d = 2,
//! m = σ = 1, k_B = 1): pressure, cooling, and the Navier–Stokes transport
//! coefficients from the Chapman–Enskog solution of the Enskog equation in
//! the first Sonine approximation (Garzó & Dufty, PRE 59, 5895 (1999), for
//! general d, set to d = 2), or its dilute limit (Brey, Dufty, Kim & Santos,
//! PRE 58, 4638 (1998)). The contact value is the one consistent with
//! Henderson's equation of state. The formulas are written out, term by
//! term, in docs/MODEL.md ("Granular hydrodynamics").

use serde::Serialize;
use std::f64::consts::PI;

/// Which set of transport coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Coefficients {
    /// Enskog theory (Garzó & Dufty 1999): the contact value χ(φ) in every
    /// collision frequency and the collisional transfer of momentum and
    /// energy; the default (the paper's gas is at φ = 0.18, χ = 1.5).
    Enskog,
    /// The Boltzmann (dilute) limit: χ = 1, no collisional transfer, p = nT.
    Dilute,
}

impl std::str::FromStr for Coefficients {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "enskog" => Ok(Coefficients::Enskog),
            "dilute" => Ok(Coefficients::Dilute),
            _ => Err(format!("unknown coefficients `{s}` (expected `enskog` or `dilute`)")),
        }
    }
}

/// The local constitutive quantities at (n, T).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Local {
    /// Pressure p = nT [1 + (1 + α) φ χ].
    pub p: f64,
    /// Energy dissipated per unit area and time, n T ζ.
    pub dissipation: f64,
    /// Thermal conductivity κ (q = -κ ∇T - μ ∇n).
    pub kappa: f64,
    /// The density-gradient coefficient μ of the heat flux.
    pub mu: f64,
    /// Shear viscosity η.
    pub eta: f64,
    /// Bulk viscosity λ.
    pub lambda: f64,
    /// Number density at contact with a hard wall, p / T (the contact theorem).
    pub wall_density: f64,
}

/// The fourth cumulant a₂ of the homogeneous cooling state in the first
/// Sonine approximation (van Noije & Ernst 1998), d = 2.
pub fn a2(alpha: f64) -> f64 {
    16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha) / (57.0 - 25.0 * alpha + 30.0 * alpha * alpha * (1.0 - alpha))
}

/// Enskog's contact value consistent with Henderson's equation of state.
pub fn chi(phi: f64) -> f64 {
    (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi))
}

/// φ ∂ ln χ / ∂φ.
fn phi_dlnchi(phi: f64) -> f64 {
    phi * (-7.0 / 16.0 / (1.0 - 7.0 * phi / 16.0) + 2.0 / (1.0 - phi))
}

/// Everything at (n, T) for restitution α.
pub fn local(n: f64, t: f64, alpha: f64, set: Coefficients) -> Local {
    let phi = PI * n / 4.0;
    let (c, transfer) = match set {
        Coefficients::Enskog => (chi(phi), 1.0),
        Coefficients::Dilute => (1.0, 0.0),
    };
    let a2 = a2(alpha);
    let pc = transfer * phi * c; // φχ where collisional transfer counts
    let sqrt_t = t.sqrt();
    // the dilute (elastic) coefficients: η₀ = √(mT)/(2√π σ), κ₀ = 2√(T/m)/(√π σ)
    let eta0 = sqrt_t / (2.0 * PI.sqrt());
    let kappa0 = 2.0 * sqrt_t / PI.sqrt();
    // reduced cooling rate ζ* = ζ / ν₀, ν₀ = nT/η₀
    let zeta = 0.5 * c * (1.0 - alpha * alpha) * (1.0 + 3.0 * a2 / 16.0);
    let nu_eta = 3.0 / 8.0 * c * (1.0 - alpha + 4.0 / 3.0) * (1.0 + alpha) * (1.0 - a2 / 32.0);
    let eta_k = (1.0 - 0.25 * (1.0 + alpha) * (1.0 - 3.0 * alpha) * pc) / (nu_eta - zeta / 2.0);
    let gamma = transfer * 8.0 / PI * phi * phi * c * (1.0 + alpha) * (1.0 - a2 / 16.0);
    let eta = eta_k * (1.0 + 0.5 * pc * (1.0 + alpha)) + 0.5 * gamma;
    let nu_kappa = (1.0 + alpha) * c / 2.0 * (0.5 + 30.0 / 16.0 * (1.0 - alpha) + (14.0 - 6.0 * alpha) / 512.0 * a2);
    let kappa_k = 0.5
        * (1.0 + 2.0 * a2 + 3.0 / 8.0 * pc * (1.0 + alpha).powi(2) * (2.0 * alpha - 1.0 + a2 * (1.0 + alpha)))
        / (nu_kappa - 2.0 * zeta);
    let transfer_factor = 1.0 + 0.75 * pc * (1.0 + alpha);
    let kappa =
        kappa_k * transfer_factor + transfer * 2.0 / PI * phi * phi * c * (1.0 + alpha) * (1.0 + 7.0 * a2 / 16.0);
    let dlnchi = transfer * phi_dlnchi(phi);
    let mu_k = 2.0 * ((1.0 + dlnchi) * zeta * kappa_k + a2 / 4.0) / (2.0 * nu_kappa - 3.0 * zeta);
    let mu = mu_k * transfer_factor;
    let p = n * t * (1.0 + (1.0 + alpha) * pc);
    Local {
        p,
        dissipation: n * n * t * sqrt_t * 2.0 * PI.sqrt() * zeta,
        kappa: kappa0 * kappa,
        mu: t * kappa0 / n * mu,
        eta: eta0 * eta,
        lambda: eta0 * gamma,
        wall_density: p / t,
    }
}

/// Partial derivatives of the fields of [`Local`] by n and by T (central
/// differences on the closed forms, relative step 10⁻⁶: errors ~10⁻¹¹).
pub fn partials(n: f64, t: f64, alpha: f64, set: Coefficients) -> (Local, Local) {
    let f = |n, t| local(n, t, alpha, set);
    let (hn, ht) = (1e-6 * n, 1e-6 * t);
    let diff = |a: Local, b: Local, h: f64| Local {
        p: (a.p - b.p) / (2.0 * h),
        dissipation: (a.dissipation - b.dissipation) / (2.0 * h),
        kappa: (a.kappa - b.kappa) / (2.0 * h),
        mu: (a.mu - b.mu) / (2.0 * h),
        eta: (a.eta - b.eta) / (2.0 * h),
        lambda: (a.lambda - b.lambda) / (2.0 * h),
        wall_density: (a.wall_density - b.wall_density) / (2.0 * h),
    };
    (diff(f(n + hn, t), f(n - hn, t), hn), diff(f(n, t + ht), f(n, t - ht), ht))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elastic_limits_are_the_enskog_theory_of_hard_disks() {
        // α = 1: no cooling, no μ; Gass's Enskog results for disks (the
        // first Sonine approximation): η/η₀ = 1/χ + 2φ + (1 + 8/π) φ²χ,
        // κ/κ₀ = 1/χ + 3φ + (9/4 + 4/π) φ²χ; p = nT(1 + 2φχ) = Henderson's
        for phi in [0.01, 0.18, 0.4] {
            let n = 4.0 * phi / PI;
            let l = local(n, 2.0, 1.0, Coefficients::Enskog);
            let c = chi(phi);
            let eta0 = 2f64.sqrt() / (2.0 * PI.sqrt());
            let kappa0 = 2.0 * 2f64.sqrt() / PI.sqrt();
            let eta = eta0 * (1.0 / c + 2.0 * phi + (1.0 + 8.0 / PI) * phi * phi * c);
            let kappa = kappa0 * (1.0 / c + 3.0 * phi + (9.0 / 4.0 + 4.0 / PI) * phi * phi * c);
            assert!((l.eta / eta - 1.0).abs() < 1e-12, "η at φ = {phi}");
            assert!((l.kappa / kappa - 1.0).abs() < 1e-12, "κ at φ = {phi}");
            let henderson = n * 2.0 * (1.0 + phi * phi / 8.0) / ((1.0 - phi) * (1.0 - phi));
            assert!((l.p / henderson - 1.0).abs() < 1e-12);
            assert_eq!((l.dissipation, l.mu), (0.0, 0.0));
        }
        // the dilute set at α = 1 is the Boltzmann gas of disks
        let l = local(0.3, 1.0, 1.0, Coefficients::Dilute);
        assert!((l.eta - 1.0 / (2.0 * PI.sqrt())).abs() < 1e-14);
        assert!((l.kappa - 2.0 / PI.sqrt()).abs() < 1e-14);
        assert!((l.p - 0.3).abs() < 1e-15);
    }

    #[test]
    fn cooling_is_haffs_rate_times_the_sonine_correction() {
        // n T ζ = n T (1 - α²) ω / 2 (1 + 3a₂/16), ω = 2nσχ√(πT): the
        // per-collision loss of the simulation's own Haff check
        let (n, t, alpha) = (0.23, 0.7, 0.9);
        let phi = PI * n / 4.0;
        let omega = 2.0 * n * chi(phi) * (PI * t).sqrt();
        let expect = n * t * (1.0 - alpha * alpha) * omega / 2.0 * (1.0 + 3.0 * a2(alpha) / 16.0);
        let l = local(n, t, alpha, Coefficients::Enskog);
        assert!((l.dissipation / expect - 1.0).abs() < 1e-13);
        // all coefficients scale as √T at fixed n; μ n / T as √T too
        let l4 = local(n, 4.0 * t, alpha, Coefficients::Enskog);
        assert!((l4.kappa / l.kappa - 2.0).abs() < 1e-13 && (l4.eta / l.eta - 2.0).abs() < 1e-13);
        assert!((l4.mu / l.mu - 8.0).abs() < 1e-12);
        assert!(l.mu > 0.0 && l.kappa > 0.0);
        let (dn, dt) = partials(n, t, alpha, Coefficients::Enskog);
        assert!((dt.kappa - l.kappa / (2.0 * t)).abs() < 1e-8 * l.kappa);
        assert!((dt.p - l.p / t).abs() < 1e-8 * l.p && dn.p > 0.0);
    }
}
