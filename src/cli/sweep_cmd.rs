//! `granconv sweep`: expands a sweep into runs and runs them on the local
//! cores (one simulation per core), or writes a Slurm job array for them.
//! Started again, it skips finished runs, continues interrupted ones from
//! their checkpoints and redoes half-written ones.

use super::run_cmd::interrupt_flag;
use super::{CliError, collect_cmd};
use clap::{Args, ValueEnum};
use granconv::sweep::local::{self, SweepEvent};
use granconv::sweep::{Plan, SweepError, presets, slurm};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The sweep file (TOML: base, [set], [vary], [analysis]); see README.
    #[arg(required_unless_present_any = ["preset", "list_presets"], conflicts_with = "preset")]
    pub sweep: Option<PathBuf>,
    /// A built-in sweep: paper-box, paper-channel or vibrated-box.
    #[arg(long)]
    pub preset: Option<String>,
    /// List the built-in sweeps and exit.
    #[arg(long)]
    pub list_presets: bool,
    /// Simulations at once (default: the number of cores); with --emit
    /// slurm, the array's limit of tasks at once (default: all).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// The sweep folder (default: sweeps/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a config key in every run, e.g. --set run.cycles=40 (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// Start anew in a folder that holds another sweep or other files.
    #[arg(long)]
    pub force: bool,
    /// Write the manifest and a job script instead of running.
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// An extra #SBATCH line for --emit slurm, e.g. --sbatch=--partition=short (repeatable).
    #[arg(long, value_name = "OPTION")]
    pub sbatch: Vec<String>,
    /// Skip the per-run pictures.
    #[arg(long)]
    pub no_plots: bool,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Emit {
    /// A Slurm job-array script (sweep.sbatch) over the manifest.
    Slurm,
}

impl From<SweepError> for CliError {
    fn from(e: SweepError) -> Self {
        if e.is_bad_input() { CliError::Input(e.to_string()) } else { CliError::Failure(e.to_string()) }
    }
}

pub fn run(args: SweepArgs) -> Result<(), CliError> {
    if args.list_presets {
        for (name, what, _) in presets::PRESETS {
            println!("{name:16} {what}");
        }
        return Ok(());
    }
    let (plan, text) = match (&args.preset, &args.sweep) {
        (Some(name), _) => {
            let text = presets::preset(name).map_err(CliError::Input)?;
            (Plan::from_toml(text, &format!("preset {name}"), name, Path::new("."), &args.set)?, text.to_string())
        }
        (None, Some(path)) => Plan::load(path, &args.set)?,
        (None, None) => return Err(CliError::Input("give a sweep file or --preset".into())),
    };
    if args.jobs == Some(0) {
        return Err(CliError::Input("--jobs must be at least 1".into()));
    }
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("sweeps").join(&plan.name));
    plan.write(&dir, &text, args.force)?;
    match args.emit {
        Some(Emit::Slurm) => emit_slurm(&plan, &dir, &args),
        None => run_local(&plan, &dir, &args),
    }
}

fn emit_slurm(plan: &Plan, dir: &Path, args: &SweepArgs) -> Result<(), CliError> {
    let abs = std::path::absolute(dir).map_err(|e| CliError::Failure(e.to_string()))?;
    let binary = std::env::current_exe().map_err(|e| CliError::Failure(format!("cannot find granconv itself: {e}")))?;
    let options = slurm::SlurmOptions {
        max_parallel: args.jobs.unwrap_or(plan.runs.len()),
        binary: &binary,
        extra: &args.sbatch,
        time_limit: slurm::time_limit(plan),
    };
    let logs = abs.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| CliError::Failure(format!("cannot create {}: {e}", logs.display())))?;
    let script = abs.join("sweep.sbatch");
    granconv::io::output::write_atomic(&script, slurm::script(plan, &abs, &options).as_bytes())?;
    println!("{} runs planned in {}", plan.runs.len(), dir.display());
    println!("submit:   sbatch {}", script.display());
    println!(
        "or:       parallel -j {} {} run --manifest {} --index {{}} ::: $(seq 0 {})",
        args.jobs.unwrap_or_else(local::default_jobs),
        binary.display(),
        abs.join("manifest.tsv").display(),
        plan.runs.len().saturating_sub(1)
    );
    println!("then:     granconv collect {}", dir.display());
    Ok(())
}

/// Runs the sweep here, with one overall progress bar (plain lines off a
/// terminal) and a line per finished run.
fn run_local(plan: &Plan, dir: &Path, args: &SweepArgs) -> Result<(), CliError> {
    let bar: Mutex<Option<ProgressBar>> = Mutex::new(None);
    let say = |line: &str| match bar.lock().expect("no panics").as_ref() {
        Some(b) => b.println(line),
        None => eprintln!("{line}"),
    };
    let count = plan.runs.len();
    let events = |e: SweepEvent| match e {
        SweepEvent::Start { runs, finished, resuming, jobs } => {
            if !args.quiet {
                eprintln!(
                    "granconv {}: sweep `{}`, {runs} runs in {} ({finished} finished already, {resuming} to continue from checkpoints), {jobs} at once",
                    env!("CARGO_PKG_VERSION"),
                    plan.name,
                    dir.display(),
                );
            }
            if !args.quiet && std::io::stderr().is_terminal() && finished < runs {
                let b = ProgressBar::new(1000);
                b.set_style(
                    ProgressStyle::with_template("sweep [{bar:40.cyan/blue}] {percent:>3}% {msg} ETA {eta}")
                        .expect("valid template")
                        .progress_chars("=> "),
                );
                *bar.lock().expect("no panics") = Some(b);
            }
        }
        SweepEvent::Progress { cycles_done, cycles_total } => {
            if let Some(b) = bar.lock().expect("no panics").as_ref() {
                b.set_position((1000.0 * cycles_done / cycles_total.max(1e-9)) as u64);
            }
        }
        SweepEvent::Finished { name, finished, seconds, summary } => {
            if !args.quiet {
                let m = &summary.measured;
                say(&format!(
                    "[{finished}/{count}] {name} in {seconds:.0} s: Φ = {:.4} ± {:.4}, Δ = {:.4}, C_tot = {:.5}",
                    m.circulation, m.circulation_err, m.delta, m.c_tot
                ));
            }
        }
        SweepEvent::Failed { name, why } => say(&format!("run {name} failed: {why}")),
        SweepEvent::Skipped { name, why } => say(&format!("run {name} skipped: {why}")),
    };
    let interrupt = interrupt_flag()?;
    let outcome =
        local::run_local(plan, dir, args.jobs.unwrap_or_else(local::default_jobs), args.no_plots, &interrupt, &events);
    if let Some(b) = bar.lock().expect("no panics").take() {
        b.finish_and_clear();
    }
    let outcome = outcome?;
    if !args.quiet {
        eprintln!("sweep: {} of {count} runs finished, {:.0} s", outcome.finished, outcome.seconds);
    }
    collect_cmd::analyse(dir, args.quiet)?;
    if !outcome.failures.is_empty() {
        return Err(CliError::Failure(format!(
            "{} runs failed (the others are collected): {}",
            outcome.failures.len(),
            outcome.failures.join("; ")
        )));
    }
    Ok(())
}
