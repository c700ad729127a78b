//! `granconv sweep`: expands a sweep into runs and runs them on the local
//! cores (one simulation per core), or writes a Slurm job array for them.
//! Started again, it skips finished runs, continues interrupted ones from
//! their checkpoints and redoes half-written ones.

use super::run_cmd::interrupt_flag;
use super::{CliError, collect_cmd};
use clap::{Args, ValueEnum};
use granconv::run::Progress;
use granconv::run_folder::{Job, RunLock, Slot, inspect, peek, run_job};
use granconv::sweep::{Plan, SweepError, presets, slurm};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The sweep file (TOML: base, [set], [vary], [analysis]); see README.
    #[arg(required_unless_present_any = ["preset", "list_presets"], conflicts_with = "preset")]
    pub sweep: Option<PathBuf>,
    /// A built-in sweep: paper-box or paper-channel.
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
        args.jobs.unwrap_or_else(default_jobs),
        binary.display(),
        abs.join("manifest.tsv").display(),
        plan.runs.len().saturating_sub(1)
    );
    println!("then:     granconv collect {}", dir.display());
    Ok(())
}

fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Overall progress of the runs in flight.
struct Overall {
    bar: Option<ProgressBar>,
    /// Cycles of the runs done, and of each worker's current run.
    done: f64,
    current: Vec<f64>,
    total: f64,
}

impl Overall {
    fn update(&mut self) {
        if let Some(bar) = &self.bar {
            let cycles = self.done + self.current.iter().sum::<f64>();
            bar.set_position((1000.0 * cycles / self.total.max(1e-9)) as u64);
        }
    }

    fn say(&self, line: &str) {
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }
}

fn run_local(plan: &Plan, dir: &Path, args: &SweepArgs) -> Result<(), CliError> {
    // a first look, to report; each worker looks again under the run's lock
    let mut todo = Vec::new();
    let (mut finished, mut resuming) = (0, 0);
    for r in &plan.runs {
        match peek(&dir.join("runs").join(&r.name), &r.config) {
            Slot::Finished => finished += 1,
            Slot::Resume(_) => {
                resuming += 1;
                todo.push(r);
            }
            Slot::Fresh => todo.push(r),
        }
    }
    let jobs = args.jobs.unwrap_or_else(default_jobs).min(todo.len().max(1));
    let cycles = |r: &granconv::sweep::PlannedRun| (r.config.run.warmup_cycles + r.config.run.cycles) as f64;
    let total: f64 = todo.iter().map(|r| cycles(r)).sum();
    if !args.quiet {
        eprintln!(
            "granconv {}: sweep `{}`, {} runs in {} ({} finished already, {} to continue from checkpoints), {} at once",
            env!("CARGO_PKG_VERSION"),
            plan.name,
            plan.runs.len(),
            dir.display(),
            finished,
            resuming,
            jobs
        );
    }
    let bar = (!args.quiet && std::io::stderr().is_terminal() && !todo.is_empty()).then(|| {
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template("sweep [{bar:40.cyan/blue}] {percent:>3}% {msg} ETA {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar
    });
    let overall = Mutex::new(Overall { bar, done: 0.0, current: vec![0.0; jobs], total });
    let interrupt = interrupt_flag()?;
    let next = AtomicUsize::new(0);
    let completed = AtomicUsize::new(finished);
    let failures = Mutex::new(Vec::<String>::new());
    let count = plan.runs.len();
    let start = Instant::now();
    std::thread::scope(|scope| {
        for worker in 0..jobs {
            let (overall, next, completed, failures, todo, interrupt) =
                (&overall, &next, &completed, &failures, &todo, &interrupt);
            scope.spawn(move || {
                loop {
                    if interrupt.load(Ordering::Relaxed) {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = todo.get(k) else { break };
                    let out = dir.join("runs").join(&run.name);
                    let lock = match RunLock::try_acquire(&out) {
                        Ok(Some(lock)) => lock,
                        outcome => {
                            let why = match outcome {
                                Err(e) => format!("cannot lock it: {e}"),
                                _ => "another process is running it right now".to_string(),
                            };
                            overall.lock().expect("no panics").say(&format!("run {} skipped: {why}", run.name));
                            failures.lock().expect("no panics").push(format!("{}: {why}", run.name));
                            continue;
                        }
                    };
                    let resume = match inspect(&out, &run.config, &lock) {
                        Slot::Finished => continue,
                        Slot::Resume(state) => Some(*state),
                        Slot::Fresh => None,
                    };
                    let job = Job { config: run.config.clone(), out, resume, force: false, no_plots: args.no_plots };
                    let t0 = Instant::now();
                    let mut progress = |p: Progress| {
                        let mut o = overall.lock().expect("no panics");
                        o.current[worker] = p.cycles_done;
                        o.update();
                    };
                    let outcome = run_job(job, interrupt, &mut progress);
                    let mut o = overall.lock().expect("no panics");
                    o.current[worker] = 0.0;
                    o.done += cycles(run);
                    o.update();
                    match outcome {
                        Ok(s) => {
                            let n = completed.fetch_add(1, Ordering::Relaxed) + 1;
                            if !args.quiet {
                                let m = &s.measured;
                                o.say(&format!(
                                    "[{n}/{count}] {} in {:.0} s: Φ = {:.4} ± {:.4}, Δ = {:.4}, C_tot = {:.5}",
                                    run.name,
                                    t0.elapsed().as_secs_f64(),
                                    m.circulation,
                                    m.circulation_err,
                                    m.delta,
                                    m.c_tot
                                ));
                            }
                        }
                        Err(_) if interrupt.load(Ordering::Relaxed) => {}
                        Err(e) => {
                            let m = e.to_string();
                            o.say(&format!("run {} failed: {m}", run.name));
                            failures.lock().expect("no panics").push(format!("{}: {m}", run.name));
                        }
                    }
                }
            });
        }
    });
    let overall = overall.into_inner().expect("no panics");
    if let Some(bar) = &overall.bar {
        bar.finish_and_clear();
    }
    if interrupt.load(Ordering::Relaxed) {
        return Err(CliError::Failure(format!(
            "interrupted: the runs in flight wrote checkpoints; run the same command again to continue ({} of {count} runs finished)",
            completed.load(Ordering::Relaxed)
        )));
    }
    if !args.quiet {
        eprintln!(
            "sweep: {} of {count} runs finished, {:.0} s",
            completed.load(Ordering::Relaxed),
            start.elapsed().as_secs_f64()
        );
    }
    let failures = failures.into_inner().expect("no panics");
    collect_cmd::analyse(dir, args.quiet)?;
    if !failures.is_empty() {
        return Err(CliError::Failure(format!(
            "{} runs failed (the others are collected): {}",
            failures.len(),
            failures.join("; ")
        )));
    }
    Ok(())
}
