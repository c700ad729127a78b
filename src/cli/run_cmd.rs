//! `granconv run`: one simulation, its files, and a short human summary.

use super::{CliError, default_runs_dir, progress::Reporter};
use crate::io::config::Config;
use crate::io::output::{OutputDir, next_run_dir};
use crate::run::execute;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RunArgs {
    /// TOML config file; the built-in default is the paper's case.
    pub config: Option<PathBuf>,
    /// Override a config key, e.g. --set collisions.qn=8 (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// Output folder (default: the next free runs/run-NNNN).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite a non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(args: RunArgs) -> Result<(), CliError> {
    let config = Config::load(args.config.as_deref(), &args.set)?;
    let out = args.out.clone().unwrap_or_else(|| next_run_dir(&default_runs_dir()));
    let mut dir = OutputDir::open(&out, args.force)?;
    let (_, qn) = config.dissipation();
    if !args.quiet {
        eprintln!(
            "granconv {}: N = {}, qN = {qn}, sides {:?}, {} + {} cycles of {} collisions per particle; output in {}",
            env!("CARGO_PKG_VERSION"),
            config.system.n,
            config.walls.sides,
            config.run.warmup_cycles,
            config.run.cycles,
            config.run.cycle,
            out.display()
        );
    }
    dir.write("config.toml", config.to_toml().as_bytes())?;
    let mut reporter = Reporter::new("run", args.quiet);
    let summary = execute(&config, &mut |p| reporter.update(p))?;
    reporter.finish();
    let json = serde_json::to_string_pretty(&summary).map_err(|e| CliError::Failure(e.to_string()))?;
    // summary.json is written last: its presence marks a finished run
    dir.write("summary.json", json.as_bytes())?;
    dir.keep();
    if !args.quiet {
        println!(
            "pair collisions   {} ({:.1} per particle) in {:.1} s CPU: {:.3e} collisions/s",
            summary.pair_collisions,
            summary.collisions_per_particle,
            summary.cpu_seconds,
            summary.collisions_per_second
        );
        println!("temperature       {:.5} (mean kinetic, measured cycles)", summary.temperature);
        println!(
            "energy ledger     relative error {:.2e}; min distance {:.12} σ",
            summary.energy.ledger_error, summary.min_distance
        );
        println!("results           {}", out.display());
    }
    Ok(())
}
