//! `granconv soak`: a long run (10⁹ pair collisions by default) on the
//! paper's case with the numerical invariants checked along the way: no
//! overlap beyond round-off, the energy ledger closed, and, in a periodic
//! channel, P_x exactly zero. Exits 1 at the first violation.

use super::CliError;
use clap::Args;
use granconv::boundary::SideWalls;
use granconv::engine::{Simulation, Stop};
use granconv::io::config::Config;
use granconv::run::thread_cpu_seconds;

#[derive(Args, Debug)]
pub struct SoakArgs {
    /// Pair collisions in all.
    #[arg(long, default_value_t = 1_000_000_000)]
    pub collisions: u64,
    /// Check the invariants this often (pair collisions).
    #[arg(long, default_value_t = 20_000_000)]
    pub every: u64,
    /// Override a config key (e.g. --set walls.sides=periodic).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

/// Largest overlap accepted: round-off on positions of order 100σ.
const OVERLAP_TOLERANCE: f64 = 1e-9;
const LEDGER_TOLERANCE: f64 = 1e-9;

pub fn run(args: SoakArgs) -> Result<(), CliError> {
    let config = Config::load(None, &args.set)?;
    let params = config.resolve().params;
    let periodic = params.sides == SideWalls::Periodic;
    let mut sim = Simulation::new(params).map_err(|e| CliError::Input(e.to_string()))?;
    let cpu0 = thread_cpu_seconds();
    println!("pair_collisions,sim_time,cpu_seconds,collisions_per_second,ledger_error,min_distance,momentum_x_exact");
    let mut done = 0;
    while done < args.collisions {
        done = (done + args.every).min(args.collisions);
        sim.run(Stop::PairCollisions(done), &mut ()).map_err(|e| CliError::Failure(e.to_string()))?;
        let cpu = thread_cpu_seconds() - cpu0;
        let (ledger, distance, px) = (sim.ledger_error(), sim.min_distance(), sim.momentum_x_exact());
        println!("{done},{},{cpu:.1},{:.4e},{ledger:.3e},{distance:.15},{px}", sim.time(), done as f64 / cpu);
        if distance < 1.0 - OVERLAP_TOLERANCE {
            return Err(CliError::Failure(format!("overlap after {done} collisions: min distance {distance}")));
        }
        if ledger > LEDGER_TOLERANCE {
            return Err(CliError::Failure(format!("energy ledger open after {done} collisions: {ledger:e}")));
        }
        if periodic && px != 0 {
            return Err(CliError::Failure(format!("P_x = {px} (fixed-point units) after {done} collisions")));
        }
    }
    println!("soak passed: {} pair collisions", args.collisions);
    Ok(())
}
