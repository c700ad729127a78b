//! The command line: argument parsing, progress display, exit codes.
//! Exit codes: 0 success, 2 bad input (config, flags, output folder),
//! 1 any other failure; each failure prints one line saying what to do.

mod bench;
mod collect_cmd;
mod config_cmd;
mod movie_cmd;
mod plot_cmd;
mod progress;
mod run_cmd;
mod soak;
mod sweep_cmd;
mod theory_cmd;
mod validate_cmd;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "granconv",
    version,
    about = "Event-driven simulation of convection in granular gases of inelastic hard disks"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one simulation (the paper's case unless a config or --set says otherwise).
    Run(run_cmd::RunArgs),
    /// Measure pair collisions per CPU second at several system sizes.
    Bench(bench::BenchArgs),
    /// Redraw the pictures of a finished run from its files.
    Plot(plot_cmd::PlotArgs),
    /// Animate a finished run: its windows' velocity fields (box), J(x) and the mass flux (channel), the disks.
    Movie(movie_cmd::MovieArgs),
    /// A long run with the numerical invariants checked along the way.
    Soak(soak::SoakArgs),
    /// Run the physics checks against theory, with a table and figures.
    Validate(validate_cmd::ValidateArgs),
    /// Run a sweep over config values (in parallel here, or as a Slurm array).
    Sweep(sweep_cmd::SweepArgs),
    /// Tables, onset fits, figures and report of a sweep folder.
    Collect(collect_cmd::CollectArgs),
    /// What granular hydrodynamics predicts for a config: the conductive state, the growth rates, the onset.
    Theory(theory_cmd::TheoryArgs),
    /// Print the full config with a comment on every key (the default, a run's, or a file's).
    Config(config_cmd::ConfigArgs),
}

/// A failure, sorted by whose it is.
#[derive(Debug)]
pub enum CliError {
    /// The user's input: exit code 2.
    Input(String),
    /// Anything else: exit code 1.
    Failure(String),
}

impl CliError {
    fn code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Failure(_) => 1,
        }
    }
}

impl From<granconv::Error> for CliError {
    fn from(e: granconv::Error) -> Self {
        if e.is_bad_input() { CliError::Input(e.to_string()) } else { CliError::Failure(e.to_string()) }
    }
}

impl From<granconv::io::config::ConfigError> for CliError {
    fn from(e: granconv::io::config::ConfigError) -> Self {
        granconv::Error::from(e).into()
    }
}

impl From<granconv::io::output::OutputError> for CliError {
    fn from(e: granconv::io::output::OutputError) -> Self {
        granconv::Error::from(e).into()
    }
}

/// Parses the arguments, runs the command, and returns the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Run(args) => run_cmd::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Plot(args) => plot_cmd::run(args),
        Command::Movie(args) => movie_cmd::run(args),
        Command::Validate(args) => validate_cmd::run(args),
        Command::Soak(args) => soak::run(args),
        Command::Sweep(args) => sweep_cmd::run(args),
        Command::Collect(args) => collect_cmd::run(args),
        Command::Config(args) => config_cmd::run(args),
        Command::Theory(args) => theory_cmd::run(args),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            let (CliError::Input(m) | CliError::Failure(m)) = &e;
            eprintln!("error: {m}");
            e.code()
        }
    }
}

pub(crate) fn default_runs_dir() -> PathBuf {
    PathBuf::from("runs")
}
