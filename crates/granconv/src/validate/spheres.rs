//! The checks of hard spheres (3D, the engine's `Simulation<K, Three>`):
//! equilibrium in a periodic cube against Carnahan–Starling and Enskog, and
//! Haff's law (VALIDATION.md §20–21, docs/MODEL.md "Spheres").

use super::checks::{figure, line, points};
use super::theory::carnahan_starling;
use super::{Level, Outcome, Row};
use crate::engine::{Monodisperse, Observer, Params, Simulation, Stop, Three};
use crate::observe::stats::block_mean_error;
use plotters::style::{BLACK, BLUE};
use std::f64::consts::PI;

/// How far Carnahan–Starling's Z and contact value may lie from the hard
/// spheres' true ones at φ ≤ 0.45 (0.26% below at 0.3, 0.3–0.4% at 0.45:
/// VALIDATION.md §20).
const CS_MODEL_ERROR: f64 = 0.004;

/// N unit spheres in a periodic cube at volume fraction φ, restitution r.
fn cube(n: usize, phi: f64, restitution: f64, seed: u64) -> Params {
    Params { restitution, seed, ..Params::periodic_cube(n, phi) }
}

fn spheres(p: Params) -> Simulation<Monodisperse, Three> {
    Simulation::<Monodisperse, Three>::build(p, Monodisperse).expect("validation systems can be placed")
}

/// Σ r_ij · J_i over pair collisions.
#[derive(Default)]
struct Virial(f64);

impl Observer<Monodisperse, Three> for Virial {
    fn pair_collision(&mut self, _time: f64, virial: f64) {
        self.0 += virial;
    }
}

/// Independent realisations (seeds) of each equilibrium system: their
/// spread is the error of the mean. Block errors of one run were tried
/// first and are too small at φ = 0.45 (six seeds of 10 blocks of 10⁵
/// collisions scattered 2.3 times their block errors: slow hydrodynamic
/// modes of the dense fluid correlate the blocks; VALIDATION.md §20).
const REPLICAS: u64 = 8;
/// Student's t for REPLICAS − 1 = 7 degrees of freedom at the two-sided
/// 0.27% of a normal 3σ (so a correct engine fails one row in 370).
const T_QUANTILE: f64 = 4.53;

/// Check 20: elastic spheres in a periodic cube at φ = 0.1, 0.3, 0.45,
/// eight independent realisations each: the virial pressure against CS,
/// the pair rate against Enskog with the CS contact value (tolerance CS's
/// model error plus 4.53 standard errors of the mean over the
/// realisations, Student's 3σ for 7 degrees of freedom), the identity Z −
/// 1 = ν σ √(π m/T)/6 that holds for any contact value (4.53 standard
/// errors), the energy to 10⁻¹⁰ and no overlap by the all-pairs audit.
pub fn equilibrium(level: Level) -> Outcome {
    let n = level.pick(1000, 4000);
    let measured_collisions = level.pick(100_000u64, 1_000_000);
    let name = "spheres-equilibrium";
    let (mut rows, mut measured, mut theory) = (Vec::new(), Vec::new(), Vec::new());
    let (mut worst_energy, mut closest) = (0.0f64, f64::INFINITY);
    for (k, phi) in [0.1, 0.3, 0.45].into_iter().enumerate() {
        let (mut zs, mut rates, mut enskogs, mut gaps) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for replica in 0..REPLICAS {
            let mut s = spheres(cube(n, phi, 1.0, 31 + k as u64 + 100 * replica));
            s.run(Stop::PairCollisions(100 * n as u64), &mut ()).expect("runs");
            let temperature = s.kinetic_temperature();
            let (t0, c0) = (s.time(), s.counters().pair_collisions);
            let mut v = Virial::default();
            s.run(Stop::PairCollisions(c0 + measured_collisions), &mut v).expect("runs");
            let duration = s.time() - t0;
            let z = 1.0 + v.0 / (3.0 * n as f64 * temperature * duration);
            let rate = (s.counters().pair_collisions - c0) as f64 / (n as f64 * duration);
            let density = n as f64 / s.params().volume();
            zs.push(z);
            rates.push(rate);
            enskogs.push(2.0 * density * carnahan_starling(phi).1 * (PI * temperature).sqrt());
            gaps.push(z - 1.0 - 2.0 * rate * (PI / temperature).sqrt() / 6.0);
            worst_energy = worst_energy.max(s.ledger_error());
            closest = closest.min(s.min_distance_all_pairs());
        }
        let (z, z_error) = block_mean_error(&zs);
        // each realisation's T differs (N Maxwellian draws): the rate is
        // compared as its ratio to that realisation's Enskog rate, scaled
        // by the mean Enskog rate
        let enskog = enskogs.iter().sum::<f64>() / enskogs.len() as f64;
        let ratios: Vec<f64> = rates.iter().zip(&enskogs).map(|(r, e)| r / e * enskog).collect();
        let (rate, rate_error) = block_mean_error(&ratios);
        let (gap, gap_error) = block_mean_error(&gaps);
        let z_cs = carnahan_starling(phi).0;
        rows.push(Row::new(
            name,
            &format!("Z at φ = {phi}"),
            z_cs,
            z,
            z_error,
            CS_MODEL_ERROR * z_cs + T_QUANTILE * z_error,
        ));
        rows.push(Row::new(
            name,
            &format!("pair rate per sphere at φ = {phi}"),
            enskog,
            rate,
            rate_error,
            CS_MODEL_ERROR * enskog + T_QUANTILE * rate_error,
        ));
        rows.push(Row::new(
            name,
            &format!("Z − 1 − ν σ √(π/T)/6 at φ = {phi}"),
            0.0,
            gap,
            gap_error,
            T_QUANTILE * gap_error,
        ));
        measured.push((phi, z));
    }
    for k in 0..=45 {
        let phi = 0.01 * k as f64;
        theory.push((phi, carnahan_starling(phi).0));
    }
    rows.push(Row::new(name, "|E − E₀| / E₀ (largest of the 24 runs)", 0.0, worst_energy, f64::NAN, 1e-10));
    rows.push(Row::at_least(name, "closest pair / σ (all pairs)", 1.0 - 1e-9, closest));
    Outcome {
        rows,
        figure: figure(
            name,
            "Elastic spheres: the pressure from the collisional virial",
            "volume fraction φ",
            "Z = P / nT",
            vec![points("MD", measured, BLUE), line("Carnahan–Starling", theory, BLACK)],
        ),
    }
}

/// Check 21: Haff's law of inelastic spheres (α = 0.9, φ = 0.1): T(t) =
/// T₀/(1 + ζ₀t/2)² with ζ₀ = (4√π/3) n σ² g(σ) √T₀ (1 − α²)(1 + 3a₂/16)
/// and van Noije & Ernst's a₂ for d = 3, followed to T₀/4. Tolerance: 2%
/// of theory (molecular chaos and the higher Sonine terms) plus 3 standard
/// errors of T (√(2/3N)).
pub fn haff(level: Level) -> Outcome {
    let name = "spheres-haff";
    let (n, phi, alpha) = (level.pick(4000, 16000), 0.1, 0.9);
    let mut s = spheres(cube(n, phi, 1.0, 41));
    s.run(Stop::PairCollisions(20 * n as u64), &mut ()).expect("runs");
    s.set_restitution(alpha).expect("a restitution in [0, 1]");
    let (t0, temperature0) = (s.time(), s.kinetic_temperature());
    let density = n as f64 / s.params().volume();
    let (_, g) = carnahan_starling(phi);
    let a2 = 16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha)
        / (81.0 - 17.0 * alpha + 30.0 * alpha * alpha * (1.0 - alpha));
    let zeta0 =
        4.0 * PI.sqrt() / 3.0 * density * g * temperature0.sqrt() * (1.0 - alpha * alpha) * (1.0 + 3.0 * a2 / 16.0);
    let duration = 2.0 / zeta0;
    let (mut worst, mut measured, mut theory) = (0.0f64, Vec::new(), Vec::new());
    for k in 1..=20 {
        let t = t0 + duration * k as f64 / 20.0;
        s.run(Stop::Time(t), &mut ()).expect("runs");
        let haff = temperature0 / (1.0 + zeta0 * (t - t0) / 2.0).powi(2);
        let temperature = s.kinetic_temperature_at(t);
        worst = worst.max((temperature / haff - 1.0).abs());
        measured.push((t - t0, temperature));
        theory.push((t - t0, haff));
    }
    let tolerance = 0.02 + 3.0 * (2.0 / (3.0 * n as f64)).sqrt();
    Outcome {
        rows: vec![
            Row::new(name, "max |T(t)/T_Haff(t) − 1| to T₀/4", 0.0, worst, f64::NAN, tolerance),
            Row::new(name, "ledger error", 0.0, s.ledger_error(), f64::NAN, 1e-10),
        ],
        figure: figure(
            name,
            &format!("Free cooling of spheres, α = {alpha}, φ = {phi}"),
            "time",
            "T",
            vec![points("measured", measured, BLUE), line("Haff (Sonine-corrected)", theory, BLACK)],
        ),
    }
}
