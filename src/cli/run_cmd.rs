//! `granconv run`: one simulation, its files, and a short human summary.

use super::{CliError, default_runs_dir, progress::Reporter};
use crate::boundary::SideWalls;
use crate::engine::Simulation;
use crate::io::config::Config;
use crate::io::output::{OutputDir, next_run_dir};
use crate::run::{Hooks, JobError, RunResult, RunState, SnapshotSink, Summary, execute_with};
use clap::Args;
use std::io::{BufWriter, Write};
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
    /// Run one line of a sweep's manifest (see `granconv sweep --emit`); a
    /// finished run is skipped, an interrupted one continued.
    #[arg(long, value_name = "FILE", requires = "index", conflicts_with_all = ["config", "set", "out", "force"])]
    pub manifest: Option<PathBuf>,
    /// The manifest line to run, from 0 (Slurm: $SLURM_ARRAY_TASK_ID).
    #[arg(long, requires = "manifest")]
    pub index: Option<usize>,
}

/// Snapshots are appended to snapshots.lammpstrj as the run goes.
struct DumpFile {
    writer: BufWriter<std::fs::File>,
}

impl SnapshotSink for DumpFile {
    fn frame(&mut self, sim: &Simulation) -> std::io::Result<()> {
        crate::io::dump::write_frame(&mut self.writer, sim)?;
        // a frame is on disk before any later checkpoint says it was written
        self.writer.flush()?;
        self.writer.get_ref().sync_all()
    }
}

/// The one-line provenance written at the top of text outputs.
pub fn provenance(summary: &Summary) -> String {
    format!(
        "granconv {} seed {} N {} qN {} (config in config.toml)",
        summary.version, summary.seed, summary.n, summary.qn
    )
}

/// One run to do: the config, its folder, and where it starts from.
pub(crate) struct Job {
    pub config: Config,
    pub out: PathBuf,
    pub resume: Option<RunState>,
    /// Write into a non-empty folder.
    pub force: bool,
    pub no_plots: bool,
}

/// Runs `job` to its end and writes its files; summary.json is written
/// last, atomically, so its presence marks a finished run.
pub(crate) fn run_job(
    job: Job,
    interrupt: &Arc<AtomicBool>,
    progress: &mut dyn FnMut(crate::run::Progress),
) -> Result<Summary, CliError> {
    let Job { config, out, resume, force, no_plots } = job;
    let mut dir = OutputDir::open(&out, force || resume.is_some())?;
    if resume.is_none() {
        dir.write("config.toml", config.to_toml().as_bytes())?;
    }
    let io_err = |what: &str, e: &dyn std::fmt::Display| {
        CliError::Failure(format!("cannot write {what} in {}: {e}", out.display()))
    };
    // snapshots: appended to the existing file when resuming, truncated to
    // the frames the checkpoint has seen (later ones are written again)
    let mut dump = if config.measure.snapshot_every > 0 {
        let path = out.join("snapshots.lammpstrj");
        let file = match &resume {
            Some(state) => open_dump_for_resume(&path, state).map_err(|e| io_err("snapshots", &e))?,
            None => {
                dir.track("snapshots.lammpstrj");
                std::fs::File::create(&path).map_err(|e| io_err("snapshots", &e))?
            }
        };
        Some(DumpFile { writer: BufWriter::new(file) })
    } else {
        None
    };
    let checkpoint_path = out.join(CHECKPOINT);
    let mut last_state: Option<RunState> = None;
    let mut save = |state: &RunState| -> std::io::Result<()> {
        crate::io::output::write_atomic(&checkpoint_path, &crate::io::checkpoint::encode(state))
            .map_err(std::io::Error::other)?;
        last_state = Some(state.clone());
        Ok(())
    };
    let outcome = {
        let hooks = Hooks {
            progress,
            snapshots: dump.as_mut().map(|d| d as &mut dyn SnapshotSink),
            checkpoint: Some(&mut save),
            interrupt: Some(interrupt),
        };
        execute_with(&config, resume, hooks)
    };
    let result = match outcome {
        Ok(r) => r,
        Err(JobError::Interrupted) => {
            if let Some(state) = &last_state {
                write_partial(&mut dir, state)?;
            }
            dir.keep();
            return Err(CliError::Failure(format!(
                "interrupted: checkpoint written; continue with `granconv run --resume {}`",
                out.display()
            )));
        }
        Err(e) => {
            // keep what a resumable run has written so far
            if last_state.is_some() {
                dir.keep();
            }
            return Err(e.into());
        }
    };
    if let Some(d) = dump {
        let file = d.writer.into_inner().map_err(|e| io_err("snapshots", &e))?;
        file.sync_all().map_err(|e| io_err("snapshots", &e))?;
    }
    write_results(&mut dir, &result, no_plots)?;
    let json = serde_json::to_string_pretty(&result.summary).map_err(|e| CliError::Failure(e.to_string()))?;
    dir.write("summary.json", json.as_bytes())?;
    dir.keep();
    Ok(result.summary)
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
    let mut _held_lock: Option<crate::sweep::RunLock> = None;
    let job = match (&args.resume, &args.manifest) {
        (Some(dir), _) => {
            let state =
                crate::io::checkpoint::read(&dir.join(CHECKPOINT)).map_err(|e| CliError::Input(e.to_string()))?;
            if dir.join("summary.json").exists() {
                return Err(CliError::Input(format!(
                    "the run in {} has finished already (summary.json exists)",
                    dir.display()
                )));
            }
            Job {
                config: state.config.clone(),
                out: dir.clone(),
                resume: Some(state),
                force: true,
                no_plots: args.no_plots,
            }
        }
        (None, Some(manifest)) => {
            let Some(index) = args.index else {
                return Err(CliError::Input("--manifest needs --index (the line to run, from 0)".into()));
            };
            let entry = crate::sweep::manifest_entry(manifest, index).map_err(CliError::Input)?;
            let config = Config::load(Some(&entry.config), &[])?;
            let lock = crate::sweep::RunLock::try_acquire(&entry.out)
                .map_err(|e| CliError::Failure(format!("cannot lock run {}: {e}", entry.name)))?
                .ok_or_else(|| {
                    CliError::Failure(format!("run {} is being run by another process right now", entry.name))
                })?;
            let slot = crate::sweep::inspect(&entry.out, &config, &lock);
            _held_lock = Some(lock);
            match slot {
                crate::sweep::Slot::Finished => {
                    if !args.quiet {
                        eprintln!("run {} in {} has finished already", entry.name, entry.out.display());
                    }
                    return Ok(());
                }
                crate::sweep::Slot::Resume(state) => {
                    Job { config, out: entry.out, resume: Some(*state), force: true, no_plots: args.no_plots }
                }
                crate::sweep::Slot::Fresh => {
                    Job { config, out: entry.out, resume: None, force: false, no_plots: args.no_plots }
                }
            }
        }
        (None, None) => {
            let config = Config::load(args.config.as_deref(), &args.set)?;
            let out = args.out.clone().unwrap_or_else(|| next_run_dir(&default_runs_dir()));
            Job { config, out, resume: None, force: args.force, no_plots: args.no_plots }
        }
    };
    let config = &job.config;
    let (_, qn) = config.dissipation();
    if !args.quiet {
        eprintln!(
            "granconv {}: N = {}, qN = {qn}, sides {:?}, {} + {} cycles of {} collisions per particle; {} {}",
            env!("CARGO_PKG_VERSION"),
            config.system.n,
            config.walls.sides,
            config.run.warmup_cycles,
            config.run.cycles,
            config.run.cycle,
            if job.resume.is_some() { "resuming in" } else { "output in" },
            job.out.display()
        );
    }
    let out = job.out.clone();
    let interrupt = interrupt_flag()?;
    let mut reporter = Reporter::new("run", args.quiet);
    let outcome = run_job(job, &interrupt, &mut |p| reporter.update(p));
    reporter.finish();
    let summary = outcome?;
    if !args.quiet {
        print_summary(&summary, &out, !args.no_plots);
    }
    Ok(())
}

/// The checkpoint's file name in a run folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Reopens the snapshot file of an interrupted run, keeping only the frames
/// written before the checkpoint (a frame is one per `snapshot_every`
/// measured cycles completed).
fn open_dump_for_resume(path: &Path, state: &RunState) -> std::io::Result<std::fs::File> {
    let c = &state.config;
    let measured_done = (state.next_cycle - 1).saturating_sub(c.run.warmup_cycles);
    let frames = (measured_done / c.measure.snapshot_every as u64) as usize;
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let keep =
        if frames == 0 { 0 } else { text.match_indices("ITEM: TIMESTEP").nth(frames).map_or(text.len(), |(k, _)| k) };
    let file = std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(path)?;
    file.set_len(keep as u64)?;
    let mut file = file;
    std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0))?;
    Ok(file)
}

/// What an interrupted run leaves beside its checkpoint: its progress and
/// the windows measured so far.
fn write_partial(dir: &mut OutputDir, state: &RunState) -> Result<(), CliError> {
    let c = &state.config;
    let progress = serde_json::json!({
        "next_cycle": state.next_cycle,
        "cycles_total": c.run.warmup_cycles + c.run.cycles,
        "warmup_cycles": c.run.warmup_cycles,
        "cpu_seconds": state.cpu_seconds,
        "resume": format!("granconv run --resume {}", dir.path().display()),
    });
    dir.write("partial.json", serde_json::to_string_pretty(&progress).unwrap_or_default().as_bytes())?;
    if let Some(sampler) = &state.sampler {
        let m = sampler.finish();
        let comment = format!(
            "granconv {} seed {} PARTIAL: interrupted run, resume to finish",
            env!("CARGO_PKG_VERSION"),
            c.run.seed
        );
        dir.write("windows.csv", crate::io::csv::windows_csv(&m.windows, &comment).as_bytes())?;
    }
    Ok(())
}

/// fields.npz, fields.vti, profiles.csv, windows.csv and the pictures.
pub fn write_results(dir: &mut OutputDir, result: &RunResult, no_plots: bool) -> Result<(), CliError> {
    let s = &result.summary;
    let m = &result.measurements;
    let comment = provenance(s);
    let metadata = serde_json::to_string(s).map_err(|e| CliError::Failure(e.to_string()))?;
    let npz = crate::io::npz::fields_npz(m, &metadata)
        .map_err(|e| CliError::Failure(format!("cannot encode fields.npz: {e}")))?;
    dir.write("fields.npz", &npz)?;
    dir.write("fields.vti", crate::io::vti::fields_vti(&m.fields, &comment).as_bytes())?;
    dir.write("profiles.csv", crate::io::csv::profiles_csv(&m.fields.profiles(), &comment).as_bytes())?;
    dir.write("windows.csv", crate::io::csv::windows_csv(&m.windows, &comment).as_bytes())?;
    if !no_plots {
        let title = format!("qN = {}", s.qn);
        let periodic = s.config.walls.sides == SideWalls::Periodic;
        crate::plot::run_pictures(
            dir.path(),
            &m.fields,
            crate::plot::WindowSeries { ux: &m.window_ux, uy: &m.window_uy, density: &m.window_density },
            periodic,
            &title,
        )
        .map_err(|e| CliError::Failure(format!("cannot draw the pictures: {e}")))?;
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
