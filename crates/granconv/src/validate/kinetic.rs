//! Kinetic theory of mixtures and of rough disks (d = 2), for the checks
//! of `validate/mixtures.rs` (docs/MODEL.md, "Mixtures and rough disks";
//! VALIDATION.md gives the derivations).
//!
//! - contact values of the pair correlation of a mixture of disks:
//!   Jenkins & Mancini, J. Appl. Mech. 54, 27 (1987),
//!   χ_ij = 1/(1 − φ) + (9/16) φ/(1 − φ)² · σ_i σ_j M₁ / (σ_ij M₂),
//!   M_ℓ = Σ_k x_k σ_k^ℓ, σ_ij = (σ_i + σ_j)/2 (Henderson's χ for one
//!   species);
//! - Enskog's collision rates of each species pair at equilibrium;
//! - the cooling rates ζ_i of an inelastic mixture whose species are
//!   Maxwellians at their own temperatures T_i, and the temperature ratio
//!   of the homogeneous cooling state, ζ_1 = ζ_2 (Garzó & Dufty, Phys.
//!   Rev. E 60, 5706 (1999), at d = 2 and zeroth order in the Sonine
//!   cumulants);
//! - the two-temperature cooling of rough disks (the homogeneous cooling
//!   state of Huthmann & Zippelius, Phys. Rev. E 56, R6275 (1997), and
//!   Luding, Huthmann, McNamara & Zippelius, Phys. Rev. E 58, 3416 (1998),
//!   worked out here for d = 2), in collisions per particle c as the
//!   clock, where it is linear: no contact value enters;
//! - the equilibrium density profile of each species of an elastic mixture
//!   under gravity: μ_i(n(y)) + m_i g y = const per species, with the
//!   chemical potentials of scaled-particle theory for disks (Helfand,
//!   Frisch & Lebowitz, J. Chem. Phys. 34, 1037 (1961)), in the local
//!   density approximation.

use std::f64::consts::PI;

/// One species as the theory sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Component {
    /// Number fraction x_i.
    pub fraction: f64,
    pub diameter: f64,
    pub mass: f64,
}

/// Jenkins–Mancini contact value χ_ij at area fraction φ.
pub fn contact_value(phi: f64, c: &[Component], i: usize, j: usize) -> f64 {
    let m1: f64 = c.iter().map(|k| k.fraction * k.diameter).sum();
    let m2: f64 = c.iter().map(|k| k.fraction * k.diameter * k.diameter).sum();
    let sij = 0.5 * (c[i].diameter + c[j].diameter);
    1.0 / (1.0 - phi) + 9.0 / 16.0 * phi / (1.0 - phi).powi(2) * c[i].diameter * c[j].diameter * m1 / (sij * m2)
}

/// Area fraction of total number density n: n π Σ x σ² / 4.
pub fn area_fraction(n: f64, c: &[Component]) -> f64 {
    n * PI / 4.0 * c.iter().map(|k| k.fraction * k.diameter * k.diameter).sum::<f64>()
}

/// Collisions per unit time and area between species i and j at
/// equilibrium (temperature T, densities n_i): n_i n_j χ_ij σ_ij √(2πT/μ_ij),
/// halved for i = j (each pair counted once), μ_ij the reduced mass.
pub fn equilibrium_collision_rate(n: &[f64], c: &[Component], chi: f64, i: usize, j: usize, t: f64) -> f64 {
    let sij = 0.5 * (c[i].diameter + c[j].diameter);
    let mu = c[i].mass * c[j].mass / (c[i].mass + c[j].mass);
    let rate = n[i] * n[j] * chi * sij * (2.0 * PI * t / mu).sqrt();
    if i == j { 0.5 * rate } else { rate }
}

/// Cooling rate ζ_i = −d ln T_i / dt of species i (from its collisions with
/// every species) when each species is a Maxwellian at T_k:
/// ζ_i = Σ_j 2√(2π) n_j χ_ij σ_ij s_ij (1 + α_ij) μ_ji [1 − ½ μ_ji (1 + α_ij)(1 + m_i T_j/(m_j T_i))],
/// s_ij² = T_i/m_i + T_j/m_j, μ_ji = m_j/(m_i + m_j). `alpha[i][j]`: the
/// restitution of the pair; `chi[i][j]` its contact value.
pub fn cooling_rate(
    i: usize,
    n: &[f64],
    temperatures: &[f64],
    c: &[Component],
    chi: &[Vec<f64>],
    alpha: &[Vec<f64>],
) -> f64 {
    (0..c.len())
        .map(|j| {
            let sij = 0.5 * (c[i].diameter + c[j].diameter);
            let s = (temperatures[i] / c[i].mass + temperatures[j] / c[j].mass).sqrt();
            let mu_ji = c[j].mass / (c[i].mass + c[j].mass);
            let a = alpha[i][j];
            let bracket =
                1.0 - 0.5 * mu_ji * (1.0 + a) * (1.0 + c[i].mass * temperatures[j] / (c[j].mass * temperatures[i]));
            2.0 * (2.0 * PI).sqrt() * n[j] * chi[i][j] * sij * s * (1.0 + a) * mu_ji * bracket
        })
        .sum()
}

/// The homogeneous cooling state's temperature ratio γ = T_1/T_2 of a
/// binary mixture: the root of ζ_1(γ) = ζ_2(γ) (T_2 = 1; the ratio does not
/// depend on the temperature scale), by bisection on [10⁻³, 10³].
pub fn hcs_temperature_ratio(n: &[f64], c: &[Component], chi: &[Vec<f64>], alpha: &[Vec<f64>]) -> f64 {
    let f = |g: f64| {
        let t = [g, 1.0];
        cooling_rate(0, n, &t, c, chi, alpha) - cooling_rate(1, n, &t, c, chi, alpha)
    };
    let (mut lo, mut hi) = (1e-3f64, 1e3f64);
    let flo = f(lo);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if (f(mid) > 0.0) == (flo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// The two-temperature cooling of rough disks and spheres, derived in
/// VALIDATION.md §16 (d = 2) and §22 (d = 3) for Maxwellian velocities
/// and Gaussian spins without correlations (Huthmann & Zippelius's
/// assumptions): with η = κ(1 + β)/(2(1 + κ)), in collisions per particle
/// c, d translational and r rotational degrees of freedom (r = 1 for
/// disks, 3 for spheres),
/// dT_tr/dc = −[(1 − r²)/d + 2(d − 1)η(1 − η)/d] T_tr + (2(d − 1)η²/(dκ)) T_rot,
/// dT_rot/dc = (2(d − 1)η²/(rκ)) T_tr − (2(d − 1)η/(rκ))(1 − η/κ) T_rot,
/// i.e. dT/dc = M T. In 2D: −[(1 − r²)/2 + η(1 − η)], η²/κ, 2η²/κ,
/// −(2η/κ)(1 − η/κ); in 3D the four rates share the factor 4/3 of
/// Luding, Huthmann, McNamara & Zippelius (PRE 58, 3416 (1998)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughCooling {
    /// The matrix M, row-major.
    pub m: [[f64; 2]; 2],
}

impl RoughCooling {
    /// Rough disks (d = 2).
    pub fn new(restitution: f64, tangential: f64, inertia: f64) -> Self {
        Self::in_dimensions(restitution, tangential, inertia, 2)
    }

    /// Rough disks (`dimensions` = 2) or spheres (3).
    pub fn in_dimensions(restitution: f64, tangential: f64, inertia: f64, dimensions: usize) -> Self {
        let eta = inertia * (1.0 + tangential) / (2.0 * (1.0 + inertia));
        let d = dimensions as f64;
        let rot = if dimensions == 3 { 3.0 } else { 1.0 };
        // 2(d − 1): twice the tangential directions of a contact
        let t = 2.0 * (d - 1.0);
        RoughCooling {
            m: [
                [-((1.0 - restitution * restitution) / d + t * eta * (1.0 - eta) / d), t * eta * eta / (d * inertia)],
                [t * eta * eta / (rot * inertia), -t * eta / (rot * inertia) * (1.0 - eta / inertia)],
            ],
        }
    }

    /// The long-time ratio R = T_rot/T_tr, where both decay at one rate:
    /// the positive root of M₁₂ R² + (M₁₁ − M₂₂) R − M₂₁ = 0.
    pub fn ratio(&self) -> f64 {
        let [[a, b], [c, d]] = self.m;
        if b == 0.0 {
            return 0.0;
        }
        let e = a - d;
        (-e + (e * e + 4.0 * b * c).sqrt()) / (2.0 * b)
    }

    /// The common decay rate d ln T / dc of the long-time state, M₁₁ + M₁₂ R.
    pub fn rate(&self) -> f64 {
        self.m[0][0] + self.m[0][1] * self.ratio()
    }

    /// (T_tr, T_rot) after `dc` collisions per particle from (t_tr, t_rot):
    /// exp(M dc) applied by its eigenvalues (real: M₁₂ M₂₁ ≥ 0).
    pub fn evolve(&self, t_tr: f64, t_rot: f64, dc: f64) -> (f64, f64) {
        let [[a, b], [c, d]] = self.m;
        if b == 0.0 {
            // uncoupled (smooth): T_rot keeps its own rate, T_tr Haff's
            return (t_tr * (a * dc).exp(), t_rot * (d * dc).exp());
        }
        let mean = 0.5 * (a + d);
        let root = (0.25 * (a - d) * (a - d) + b * c).sqrt();
        let (l1, l2) = (mean + root, mean - root);
        // eigenvectors (b, λ − a)
        let (v1, v2) = ([b, l1 - a], [b, l2 - a]);
        let det = v1[0] * v2[1] - v2[0] * v1[1];
        let a1 = (t_tr * v2[1] - v2[0] * t_rot) / det;
        let a2 = (v1[0] * t_rot - t_tr * v1[1]) / det;
        let (e1, e2) = ((l1 * dc).exp(), (l2 * dc).exp());
        (a1 * e1 * v1[0] + a2 * e2 * v2[0], a1 * e1 * v1[1] + a2 * e2 * v2[1])
    }
}

/// Scaled-particle theory of a disk mixture at densities n_k: the excess
/// chemical potential of species i over T,
/// βμ_i^ex = −ln(1 − η) + [n π σ_i²/4 + (π/2) σ_i S₁]/(1 − η) + (π/4)² S₁² σ_i²/(1 − η)²,
/// with η = Σ n_k π σ_k²/4 and S₁ = Σ n_k σ_k, from
/// βF_ex/A = −n ln(1 − η) + (π/4) S₁²/(1 − η).
pub fn spt_excess_chemical_potential(n: &[f64], c: &[Component], i: usize) -> f64 {
    let eta: f64 = n.iter().zip(c).map(|(n, k)| n * PI * k.diameter * k.diameter / 4.0).sum();
    let s1: f64 = n.iter().zip(c).map(|(n, k)| n * k.diameter).sum();
    let total: f64 = n.iter().sum();
    let d = c[i].diameter;
    -(1.0 - eta).ln()
        + (total * PI * d * d / 4.0 + PI / 2.0 * d * s1) / (1.0 - eta)
        + (PI / 4.0) * (PI / 4.0) * s1 * s1 * d * d / (1.0 - eta).powi(2)
}

/// The pressure of scaled-particle theory, βp = n/(1 − η) + (π/4) S₁²/(1 − η)².
pub fn spt_pressure(n: &[f64], c: &[Component], t: f64) -> f64 {
    let eta: f64 = n.iter().zip(c).map(|(n, k)| n * PI * k.diameter * k.diameter / 4.0).sum();
    let s1: f64 = n.iter().zip(c).map(|(n, k)| n * k.diameter).sum();
    let total: f64 = n.iter().sum();
    t * (total / (1.0 - eta) + PI / 4.0 * s1 * s1 / (1.0 - eta).powi(2))
}

/// Equilibrium number densities of each species versus height in a box of
/// width `width` holding `counts[k]` disks of each species between y = 0
/// and `height`, at temperature T under gravity g, in the local density
/// approximation: ln n_i + βμ_i^ex(n) + m_i g y / T = λ_i, the λ_i fixed by
/// the counts. Centres are confined to [r_i, L − r_i]. Returns n_i at
/// `points` heights (cell centres of `points` equal slices); the λ_i are
/// found by Newton iteration on the counts, n(y) at each height by Newton
/// on the local equations.
pub fn equilibrium_profiles(
    c: &[Component],
    counts: &[f64],
    width: f64,
    height: f64,
    gravity: f64,
    t: f64,
    points: usize,
) -> Vec<Vec<f64>> {
    let s = c.len();
    let dy = height / points as f64;
    let heights: Vec<f64> = (0..points).map(|k| (k as f64 + 0.5) * dy).collect();
    // the local densities at height y for chemical potentials λ
    let local = |lambda: &[f64], y: f64, start: &[f64]| -> Vec<f64> {
        let allowed: Vec<bool> =
            (0..s).map(|i| y >= 0.5 * c[i].diameter && y <= height - 0.5 * c[i].diameter).collect();
        // Newton on u_i = ln n_i: F_i = u_i + βμ_i^ex(n) + m_i g y/T − λ_i = 0
        let mut u: Vec<f64> = start.iter().map(|n| n.max(1e-300).ln()).collect();
        // a start inside SPT's range (η < 1/2)
        let packing = |u: &[f64]| -> f64 {
            (0..s).filter(|&i| allowed[i]).map(|i| u[i].exp() * PI * c[i].diameter.powi(2) / 4.0).sum()
        };
        while packing(&u) >= 0.5 {
            u.iter_mut().for_each(|v| *v -= 0.5);
        }
        let residual = |u: &[f64]| -> Vec<f64> {
            let n: Vec<f64> = (0..s).map(|i| if allowed[i] { u[i].exp() } else { 0.0 }).collect();
            (0..s)
                .map(|i| {
                    if allowed[i] {
                        u[i] + spt_excess_chemical_potential(&n, c, i) + c[i].mass * gravity * y / t - lambda[i]
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        for _ in 0..100 {
            let f = residual(&u);
            if f.iter().all(|v| v.abs() < 1e-13) {
                break;
            }
            // the Jacobian by central differences, solved by elimination
            let mut jac = vec![vec![0.0; s + 1]; s];
            for k in 0..s {
                let h = 1e-6;
                let (mut up, mut down) = (u.clone(), u.clone());
                up[k] += h;
                down[k] -= h;
                let (fu, fd) = (residual(&up), residual(&down));
                for i in 0..s {
                    jac[i][k] = if allowed[i] {
                        (fu[i] - fd[i]) / (2.0 * h)
                    } else if i == k {
                        1.0
                    } else {
                        0.0
                    };
                }
            }
            for i in 0..s {
                jac[i][s] = -f[i];
            }
            for col in 0..s {
                let pivot = (col..s).max_by(|&a, &b| jac[a][col].abs().total_cmp(&jac[b][col].abs())).expect("rows");
                jac.swap(col, pivot);
                let pivot_row = jac[col].clone();
                for row in jac.iter_mut().skip(col + 1) {
                    let factor = row[col] / pivot_row[col];
                    for (v, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                        *v -= factor * p;
                    }
                }
            }
            let mut step = vec![0.0; s];
            for i in (0..s).rev() {
                let tail: f64 = (i + 1..s).map(|k| jac[i][k] * step[k]).sum();
                step[i] = (jac[i][s] - tail) / jac[i][i];
            }
            // at most a factor e per step, and back off while the step
            // would pack the disks beyond η = 0.9 (SPT diverges at η = 1)
            let mut scale = 1.0;
            loop {
                let trial: Vec<f64> = (0..s).map(|i| u[i] + scale * step[i].clamp(-1.0, 1.0)).collect();
                if packing(&trial) < 0.9 || scale < 1e-6 {
                    u = trial;
                    break;
                }
                scale *= 0.5;
            }
        }
        (0..s).map(|i| if allowed[i] { u[i].exp() } else { 0.0 }).collect()
    };
    let number = |lambda: &[f64]| -> (Vec<f64>, Vec<Vec<f64>>) {
        let mut profile = Vec::with_capacity(points);
        let mut prev = vec![0.0; s];
        for &y in &heights {
            let guess: Vec<f64> = (0..s)
                .map(|i| if prev[i] > 0.0 { prev[i] } else { (lambda[i] - c[i].mass * gravity * y / t).exp() })
                .collect();
            let n = local(lambda, y, &guess);
            prev = n.clone();
            profile.push(n);
        }
        let totals = (0..s).map(|i| profile.iter().map(|n| n[i]).sum::<f64>() * dy * width).collect();
        (totals, profile)
    };
    // ideal-gas start for λ
    let mut lambda: Vec<f64> = (0..s)
        .map(|i| {
            let h = t / (c[i].mass * gravity.max(1e-300));
            let z = if gravity > 0.0 { h * (1.0 - (-height / h).exp()) } else { height };
            // below the ideal gas's (the excluded area only raises n):
            // the local solver then starts in its range
            (counts[i] / (width * z)).ln() - 2.0
        })
        .collect();
    for _ in 0..200 {
        let (totals, _) = number(&lambda);
        let mut worst: f64 = 0.0;
        for i in 0..s {
            // d ln N_i / d λ_i ≈ 1 (the excess terms are a small correction)
            let step = (counts[i] / totals[i]).ln();
            worst = worst.max(step.abs());
            lambda[i] += 0.8 * step;
        }
        if worst < 1e-12 {
            break;
        }
    }
    number(&lambda).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_species_gives_henderson_haff_and_the_one_component_rates() {
        let c = [Component { fraction: 1.0, diameter: 1.0, mass: 1.0 }];
        let phi = 0.2;
        assert!((contact_value(phi, &c, 0, 0) - (1.0 - 7.0 * phi / 16.0) / (1.0 - phi).powi(2)).abs() < 1e-14);
        // ζ = (1 − α²) n σ χ √(πT/m) (Haff in 2D)
        let (n, chi, a, t) = (0.25, 1.3, 0.9, 2.0);
        let z = cooling_rate(0, &[n], &[t], &c, &[vec![chi]], &[vec![a]]);
        assert!((z - (1.0 - a * a) * n * chi * (PI * t).sqrt()).abs() < 1e-14);
        // ω = 2 n σ χ √(πT/m) per particle: the pair rate is n ω / 2
        let rate = equilibrium_collision_rate(&[n], &c, chi, 0, 0, t);
        assert!((rate - 0.5 * n * 2.0 * n * chi * (PI * t).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn equal_species_have_equal_temperatures_and_heavier_ones_are_hotter() {
        let c = [Component { fraction: 0.5, diameter: 1.0, mass: 1.0 }; 2];
        let chi = vec![vec![1.1; 2]; 2];
        let alpha = vec![vec![0.8; 2]; 2];
        assert!((hcs_temperature_ratio(&[0.1, 0.1], &c, &chi, &alpha) - 1.0).abs() < 1e-10);
        let heavy = [c[0], Component { mass: 4.0, ..c[1] }];
        assert!(hcs_temperature_ratio(&[0.1, 0.1], &heavy, &chi, &alpha) < 1.0);
    }

    #[test]
    fn rough_cooling_conserves_energy_when_elastic_and_rough_and_its_ratio_is_stationary() {
        // r = 1, β = 1: E per disk = T_tr + T_rot/2 is conserved from any start
        let h = RoughCooling::new(1.0, 1.0, 0.5);
        let (a, b) = h.evolve(1.0, 0.2, 3.0);
        assert!((a + 0.5 * b - 1.1).abs() < 1e-12, "{a} {b}");
        // and relaxes to equipartition T_rot = T_tr
        assert!((h.ratio() - 1.0).abs() < 1e-12);
        // β = −1: no coupling, Haff's rate −(1 − r²)/2, no spin change
        let smooth = RoughCooling::new(0.9, -1.0, 0.5);
        assert_eq!(smooth.m[0][1], 0.0);
        let (a, b) = smooth.evolve(1.0, 0.3, 10.0);
        assert!((a - (-(1.0 - 0.81) / 2.0 * 10.0f64).exp()).abs() < 1e-12 && (b - 0.3).abs() < 1e-12);
        // started at the ratio, it stays there and decays at `rate`
        let h = RoughCooling::new(0.9, 0.0, 0.5);
        let r = h.ratio();
        let (a, b) = h.evolve(1.0, r, 7.0);
        assert!((b / a - r).abs() < 1e-12 && (a.ln() / 7.0 - h.rate()).abs() < 1e-12);
        // the energy lost per collision per disk: ⟨ΔE⟩/2 with
        // ⟨ΔE⟩ = −(1 − r²) T_tr − η(1 − β)(T_tr + T_rot/κ)
        let (r0, beta, kappa) = (0.8, 0.3, 0.4);
        let h = RoughCooling::new(r0, beta, kappa);
        let eta = kappa * (1.0 + beta) / (2.0 * (1.0 + kappa));
        let (t, w) = (1.3, 0.7);
        let de = (h.m[0][0] * t + h.m[0][1] * w) + 0.5 * (h.m[1][0] * t + h.m[1][1] * w);
        let want = 0.5 * (-(1.0 - r0 * r0) * t - eta * (1.0 - beta) * (t + w / kappa));
        assert!((de - want).abs() < 1e-14, "{de} {want}");
    }

    #[test]
    fn rough_sphere_cooling_keeps_its_identities_in_three_dimensions() {
        // r = 1, β = 1: E per sphere = (3/2)(T_tr + T_rot) is conserved and
        // relaxes to equipartition
        let h = RoughCooling::in_dimensions(1.0, 1.0, 0.4, 3);
        let (a, b) = h.evolve(1.0, 0.2, 3.0);
        assert!((a + b - 1.2).abs() < 1e-12, "{a} {b}");
        assert!((h.ratio() - 1.0).abs() < 1e-12);
        // β = −1: Haff's rate in 3D, −(1 − r²)/3 per collision per particle
        let smooth = RoughCooling::in_dimensions(0.9, -1.0, 0.4, 3);
        assert_eq!(smooth.m[0][1], 0.0);
        assert!((smooth.m[0][0] + 0.19 / 3.0).abs() < 1e-15);
        // the energy lost per collision per sphere, ⟨ΔE⟩/2, with
        // ⟨ΔE⟩ = −(1 − r²) T_tr − 2η(1 − β)(T_tr + T_rot/κ) (two tangential
        // directions)
        let (r0, beta, kappa) = (0.8, 0.3, 0.4);
        let h = RoughCooling::in_dimensions(r0, beta, kappa, 3);
        let eta = kappa * (1.0 + beta) / (2.0 * (1.0 + kappa));
        let (t, w) = (1.3, 0.7);
        let de = 1.5 * ((h.m[0][0] * t + h.m[0][1] * w) + (h.m[1][0] * t + h.m[1][1] * w));
        let want = 0.5 * (-(1.0 - r0 * r0) * t - 2.0 * eta * (1.0 - beta) * (t + w / kappa));
        assert!((de - want).abs() < 1e-14, "{de} {want}");
        // Luding et al.'s form: every rate is 4/3 of A, B, C with
        // A = (1 − r²)/4 + η(1 − η), B = η²/κ, C = (η/κ)(1 − η/κ)
        let (a, b, c) =
            ((1.0 - r0 * r0) / 4.0 + eta * (1.0 - eta), eta * eta / kappa, eta / kappa * (1.0 - eta / kappa));
        let want = [[-a, b], [b, -c]].map(|row| row.map(|x| 4.0 / 3.0 * x));
        for (got, want) in h.m.iter().flatten().zip(want.iter().flatten()) {
            assert!((got - want).abs() < 1e-15, "{got} {want}");
        }
    }

    #[test]
    fn spt_is_consistent_gibbs_duhem_and_its_profiles_hold_the_counts() {
        // dp = Σ n_i dμ_i at fixed T, by finite differences
        let c = [
            Component { fraction: 0.7, diameter: 1.0, mass: 1.0 },
            Component { fraction: 0.3, diameter: 2.0, mass: 4.0 },
        ];
        let n = [0.1, 0.03];
        let h = 1e-6;
        let dn = [h, 0.5 * h];
        // central differences about n: the error is O(h²)
        let up = [n[0] + 0.5 * dn[0], n[1] + 0.5 * dn[1]];
        let down = [n[0] - 0.5 * dn[0], n[1] - 0.5 * dn[1]];
        let mu = |n: &[f64], i: usize| n[i].ln() + spt_excess_chemical_potential(n, &c, i);
        let dp = spt_pressure(&up, &c, 1.0) - spt_pressure(&down, &c, 1.0);
        let sum: f64 = (0..2).map(|i| n[i] * (mu(&up, i) - mu(&down, i))).sum();
        assert!((dp - sum).abs() < 1e-6 * dp.abs(), "{dp} vs {sum}");
        // φ = 0.18 on average, the heavy species' scale height 12.5 σ
        let profiles = equilibrium_profiles(&c, &[300.0, 100.0], 50.0, 60.0, 0.02, 1.0, 120);
        let dy = 60.0 / 120.0;
        for (i, want) in [300.0, 100.0].iter().enumerate() {
            let got: f64 = profiles.iter().map(|p| p[i]).sum::<f64>() * dy * 50.0;
            assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
        }
    }
}
