//! `granconv bench`: pair collisions per CPU second on the paper's case and
//! at larger N (same area fraction, square box, same Froude number), timed
//! after a warm-up that brings the gas to its steady state.

use super::CliError;
use clap::Args;
use granconv::engine::{Simulation, Stop};
use granconv::io::config::Config;
use granconv::run::thread_cpu_seconds;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// System sizes to measure.
    #[arg(long, value_delimiter = ',', default_values_t = vec![2300usize, 10_000, 100_000, 1_000_000])]
    pub n: Vec<usize>,
    /// Collisions per particle of warm-up before timing (default: 5000, the
    /// paper's 20 cycles, up to N = 10⁴, where it reaches the steady state;
    /// 200 above, where a steady state takes days).
    #[arg(long)]
    pub warmup: Option<f64>,
    /// Collisions per particle timed.
    #[arg(long, default_value_t = 200.0)]
    pub measure: f64,
    /// Override a config key for all sizes (e.g. --set engine.shell=0.6).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// A config file as the base of every size (e.g. a mixture's
    /// `[[species]]` or rough disks): its system.n is replaced by --n.
    #[arg(long, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
}

/// Times one simulation: warm-up, then `measure` collisions per particle;
/// prints a row.
fn time_one<K: granconv::engine::ParticleKind>(
    mut sim: Simulation<K>,
    n: usize,
    warmup: f64,
    measure: f64,
) -> Result<(), CliError> {
    let per_particle = |c: f64| (c * n as f64 / 2.0).round() as u64;
    sim.run(Stop::PairCollisions(per_particle(warmup)), &mut ()).map_err(|e| CliError::Failure(e.to_string()))?;
    let before = *sim.counters();
    let cpu = thread_cpu_seconds();
    sim.run(Stop::PairCollisions(per_particle(warmup + measure)), &mut ())
        .map_err(|e| CliError::Failure(e.to_string()))?;
    let cpu = thread_cpu_seconds() - cpu;
    let after = sim.counters();
    let pairs = after.pair_collisions - before.pair_collisions;
    let events = after.events - before.events;
    println!(
        "{n:>9} {pairs:>14} {cpu:>14.3} {:>10.3e} {:>9.2} {:>12.2}",
        pairs as f64 / cpu,
        events as f64 / pairs as f64,
        sim.mean_neighbors()
    );
    Ok(())
}

pub fn run(args: BenchArgs) -> Result<(), CliError> {
    println!(
        "{:>9} {:>14} {:>14} {:>10} {:>9} {:>12}",
        "N", "collisions", "cpu_seconds", "coll/s", "events/c", "neighbours"
    );
    for &n in &args.n {
        let mut sets = args.set.clone();
        sets.push(format!("system.n={n}"));
        let config = Config::load(args.config.as_deref(), &sets)?;
        let params = config.resolve().params;
        let warmup = args.warmup.unwrap_or(if n <= 10_000 { 5000.0 } else { 200.0 });
        let bad = |e: granconv::engine::InitError| CliError::Input(e.to_string());
        // the same dispatch as a run: one smooth unit species on the
        // zero-sized kind, anything else on the mixture kind
        match granconv::species::Table::of(&config) {
            None => time_one(Simulation::new(params).map_err(bad)?, n, warmup, args.measure)?,
            Some(t) => time_one(Simulation::with_kind(params, t.mixture()).map_err(bad)?, n, warmup, args.measure)?,
        }
    }
    Ok(())
}
