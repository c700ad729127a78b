//! `granconv run`: one simulation, its files, and a short human summary.

use super::{CliError, default_runs_dir, progress::Reporter};
use clap::Args;
use granconv::io::config::Config;
use granconv::io::output::next_run_dir;
use granconv::run::Summary;
use granconv::run_folder::{
    Job, RunLock, Slot, check_same_system, extend, inspect, resumable_state, run_job, start_from,
};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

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
    /// No progress display and no summary on screen.
    #[arg(long, short)]
    pub quiet: bool,
    /// Skip the pictures (faster for sweeps).
    #[arg(long)]
    pub no_plots: bool,
    /// Continue the run in this folder from its checkpoint.bin (the config
    /// comes from the checkpoint).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "set", "out", "force", "manifest"])]
    pub resume: Option<PathBuf>,
    /// Start from the state of the run in DIR (its last checkpoint) with its
    /// config, changed by CONFIG or --set (q, walls, gravity, measurements,
    /// lengths; not N, the box or the side walls).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["resume", "manifest"])]
    pub from: Option<PathBuf>,
    /// Start from the positions and velocities in a LAMMPS dump (granconv's
    /// own snapshots among them; the last frame unless --frame), a LAMMPS
    /// data file (by atom id) or a GSD file.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["resume", "manifest", "from"])]
    pub initial: Option<PathBuf>,
    /// The frame of --initial's dump to start from, from 0.
    #[arg(long, requires = "initial")]
    pub frame: Option<usize>,
    /// With --resume: make the run one of this many measured cycles in all
    /// (a finished run too), bit for bit as if it had asked for them at the start.
    #[arg(long, value_name = "N", requires = "resume")]
    pub cycles: Option<u64>,
    /// Run one line of a sweep's manifest (see `granconv sweep --emit`); a
    /// finished run is skipped, an interrupted one continued.
    #[arg(long, value_name = "FILE", requires = "index", conflicts_with_all = ["config", "set", "out", "force"])]
    pub manifest: Option<PathBuf>,
    /// The manifest line to run, from 0 (Slurm: $SLURM_ARRAY_TASK_ID).
    #[arg(long, requires = "manifest")]
    pub index: Option<usize>,
}

/// SIGINT and SIGTERM (Slurm's warning before a kill) set the flag; runs
/// stop at the next chunk with a checkpoint.
pub(crate) fn interrupt_flag() -> Result<Arc<AtomicBool>, CliError> {
    let interrupt = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&interrupt))
            .map_err(|e| CliError::Failure(format!("cannot handle signals: {e}")))?;
    }
    Ok(interrupt)
}

pub fn run(args: RunArgs) -> Result<(), CliError> {
    // a manifest run holds its run's lock until it ends
    let mut _held_lock: Option<RunLock> = None;
    let job = match (&args.resume, &args.manifest) {
        (Some(dir), _) => {
            let state = match args.cycles {
                Some(cycles) => extend(dir, cycles)?,
                None => resumable_state(dir)?,
            };
            Job {
                config: state.config.clone(),
                out: dir.clone(),
                resume: Some(state),
                initial: None,
                force: true,
                no_plots: args.no_plots,
            }
        }
        (None, Some(manifest)) => {
            let Some(index) = args.index else {
                return Err(CliError::Input("--manifest needs --index (the line to run, from 0)".into()));
            };
            let entry = granconv::sweep::manifest_entry(manifest, index).map_err(CliError::Input)?;
            let config = Config::load(Some(&entry.config), &[])?;
            let lock = RunLock::try_acquire(&entry.out)
                .map_err(|e| CliError::Failure(format!("cannot lock run {}: {e}", entry.name)))?
                .ok_or_else(|| {
                    CliError::Failure(format!("run {} is being run by another process right now", entry.name))
                })?;
            let slot = inspect(&entry.out, &config, &lock);
            _held_lock = Some(lock);
            match slot {
                Slot::Finished => {
                    if !args.quiet {
                        eprintln!("run {} in {} has finished already", entry.name, entry.out.display());
                    }
                    return Ok(());
                }
                Slot::Resume(state) => Job {
                    config,
                    out: entry.out,
                    resume: Some(*state),
                    initial: None,
                    force: true,
                    no_plots: args.no_plots,
                },
                Slot::Fresh => {
                    Job { config, out: entry.out, resume: None, initial: None, force: false, no_plots: args.no_plots }
                }
            }
        }
        (None, None) => {
            // --from: the source run's state, and its config unless a file is given
            let source = args.from.as_deref().map(start_from).transpose()?;
            let config = match (&source, &args.config) {
                (Some((source_config, _)), None) => {
                    Config::from_toml(&source_config.to_toml(), "the --from run's config", &args.set)?
                }
                _ => Config::load(args.config.as_deref(), &args.set)?,
            };
            let initial = match (source, &args.from, &args.initial) {
                (Some((source_config, states)), Some(dir), _) => {
                    check_same_system(&config, &source_config, dir)?;
                    Some(states)
                }
                (_, _, Some(file)) => {
                    Some(granconv::io::dump::read_initial(file, args.frame).map_err(CliError::Input)?)
                }
                _ => None,
            };
            if let Some(path) = &args.config
                && !args.quiet
                && std::fs::read_to_string(path).is_ok_and(|t| Config::sets_no_key(&t))
            {
                eprintln!(
                    "note: {} sets no key: every value not set with --set is the built-in default",
                    path.display()
                );
            }
            let out = args.out.clone().unwrap_or_else(|| next_run_dir(&default_runs_dir()));
            Job { config, out, resume: None, initial, force: args.force, no_plots: args.no_plots }
        }
    };
    let config = &job.config;
    let (_, qn) = config.dissipation();
    if !args.quiet {
        eprintln!(
            "granconv {}: N = {}{}, qN = {qn}, bottom {}, top {}, sides {}{}, {} + {} cycles of {} collisions per particle; {} {}",
            env!("CARGO_PKG_VERSION"),
            config.system.n,
            match config.depth() {
                Some(d) => format!(
                    " spheres in {:.2} x {:.2} x {d:.2} (phi = {})",
                    config.width(),
                    config.height(),
                    config.system.volume_fraction()
                ),
                None => String::new(),
            },
            config.walls.bottom,
            config.walls.top,
            config.walls.sides,
            config.walls.depth.map_or(String::new(), |w| format!(", depth {w}")),
            config.run.warmup_cycles,
            config.run.cycles,
            config.run.cycle,
            if job.resume.is_some() { "resuming in" } else { "output in" },
            job.out.display()
        );
    }
    for warning in config.warnings() {
        eprintln!("warning: {warning}");
    }
    let out = job.out.clone();
    let interrupt = interrupt_flag()?;
    let before = job.resume.as_ref().map_or(0, |s| s.engine.counters().pair_collisions);
    let mut reporter = Reporter::new("run", args.quiet).resumed_from(before);
    let outcome = run_job(job, &interrupt, &mut |p| reporter.update(p));
    reporter.finish();
    let summary = outcome?;
    if !args.quiet {
        print_summary(&summary, &out, !args.no_plots);
    }
    Ok(())
}

fn pm(value: f64, err: f64) -> String {
    if err.is_finite() { format!("{value:.5} ± {err:.5}") } else { format!("{value:.5}") }
}

fn print_summary(s: &Summary, out: &Path, plots: bool) {
    let m = &s.measured;
    let mut o = std::io::stdout().lock();
    let _ = writeln!(
        o,
        "Δ = T(0) - T(L)    {}   (T bottom {}, T top {})",
        pm(m.delta, m.delta_err),
        pm(m.t_bottom, m.t_bottom_err),
        pm(m.t_top, m.t_top_err)
    );
    let _ = writeln!(
        o,
        "Q(0) heat flux     {}   dissipation rate {}",
        pm(m.heat_flux_base, m.heat_flux_base_err),
        pm(m.dissipation_rate, m.dissipation_rate_err)
    );
    let _ = writeln!(
        o,
        "Φ circulation      {}   (of the mean field {:.5})",
        pm(m.circulation, m.circulation_err),
        m.circulation_of_mean_field
    );
    let _ = writeln!(
        o,
        "C_tot correlation  {}   C_tot/T {}",
        pm(m.c_tot, m.c_tot_err),
        pm(m.c_tot_over_t, m.c_tot_over_t_err)
    );
    if let (Some(v), Some(e), Some(a)) = (m.roll_speed, m.roll_speed_err, m.roll_mode_amplitude) {
        let _ = writeln!(o, "roll travel speed  {}   (first-mode amplitude of the column flux {a:.5})", pm(v, e));
    }
    let _ = writeln!(o, "mean temperature   {:.5} over {} windows, {} samples", s.temperature, m.windows, m.samples);
    let _ = writeln!(
        o,
        "speed              {:.3e} pair collisions per CPU second ({} collisions, {:.1} s)",
        s.collisions_per_second, s.pair_collisions, s.cpu_seconds
    );
    let _ = writeln!(
        o,
        "checks             energy ledger error {:.1e}, min distance {:.12} σ",
        s.energy.ledger_error, s.min_distance
    );
    let _ = writeln!(
        o,
        "results            {}/  (summary.json, fields.npz, fields.vti, profiles.csv, windows.csv)",
        out.display()
    );
    if plots {
        let _ = writeln!(
            o,
            "pictures           {}/velocity-density.png, velocity-temperature.png, profiles.png",
            out.display()
        );
    }
}
