//! Check 14: the conductive state of granular hydrodynamics (crate::theory)
//! against the MD below the convection onset (VALIDATION.md, check 14).

use super::checks::{figure, line, points};
use super::{Level, Outcome, Row};
use crate::Config;
use crate::theory::report::profile_table;
use crate::theory::{Coefficients, Jump, Problem, conductive};
use plotters::style::{BLACK, BLUE, RED};

/// The paper's box at qN = 1 (N = 575 quick, 2300 full): Δ and Q(0) of the
/// MD against the Navier–Stokes conductive state. The theory's own
/// uncertainty is its wall condition (the kinetic temperature jump or
/// none: they differ at order Kn); the MD must lie within that band,
/// widened by three standard errors.
pub fn conductive_state(level: Level) -> Outcome {
    let n = level.pick(575, 2300);
    let text = format!(
        "[system]\nn = {n}\n[collisions]\nqn = 1\n[walls]\nsides = \"elastic\"\n[run]\nseed = 1\nwarmup_cycles = 40\ncycles = {}\n",
        level.pick(40, 80)
    );
    let config = Config::from_toml(&text, "conductive-state", &[]).expect("a valid config");
    let result = crate::run::execute(&config, &mut |_| {}, None).expect("runs");
    let m = &result.summary.measured;
    let solve = |jump| {
        let p = Problem::from_config(&config, Coefficients::Enskog, jump).expect("covered");
        let s = conductive::solve(&p).expect("solves");
        (s.summary(&p), s)
    };
    let (kinetic, state_kinetic) = solve(Jump::Kinetic);
    let (none, state_none) = solve(Jump::None);
    let band = |err: f64, a: f64, b: f64| (a - b).abs() + 3.0 * err.max(0.0);
    let rows = vec![
        Row::new(
            "conductive-state",
            &format!("Δ at qN = 1, N = {n} (theory: kinetic jump; tolerance: the no-jump spread + 3σ)"),
            kinetic.delta,
            m.delta,
            m.delta_err,
            band(m.delta_err, kinetic.delta, none.delta),
        ),
        Row::new(
            "conductive-state",
            &format!("Q(0) at qN = 1, N = {n} (same band)"),
            kinetic.heat_flux_base,
            m.heat_flux_base,
            m.heat_flux_base_err,
            band(m.heat_flux_base_err, kinetic.heat_flux_base, none.heat_flux_base),
        ),
    ];
    let md: Vec<(f64, f64)> = result.measurements.fields.profiles().iter().map(|r| (r.height, r.temperature)).collect();
    let curve = |s: &conductive::Conductive| profile_table(s, 101).iter().map(|r| (r[0], r[3])).collect::<Vec<_>>();
    Outcome {
        rows,
        figure: figure(
            "conductive-state",
            &format!("Paper's box at qN = 1, N = {n}: temperature"),
            "height y / σ",
            "temperature T / T_base",
            vec![
                points("MD, row means", md, BLUE),
                line("Navier–Stokes, kinetic jump", curve(&state_kinetic), BLACK),
                line("Navier–Stokes, T = T_base at the base", curve(&state_none), RED),
            ],
        ),
    }
}
