//! The run folder: the one place that knows its file names, what makes a
//! run finished, resumable or half-written, and how a run is done and
//! written into it ([`run_job`], used by `granconv run`, `--resume`,
//! `--manifest` and sweeps alike).
//!
//! A run folder holds `config.toml` (first), the outputs, `checkpoint.bin`
//! while it runs, and `summary.json` last: its presence marks a finished run.
//! Every file is written whole or not at all ([`OutputDir`]), and a failed
//! fresh run removes what it wrote.

use crate::error::Error;
use crate::io::config::{Config, SnapshotFormat, SnapshotPrecision};
use crate::io::output::{OutputDir, write_atomic, write_atomic_with};
use crate::run::{Hooks, JobError, Progress, RunResult, RunState, SnapshotSink, Start, Summary, execute_start};
use granconv_engine::boundary::SideWalls;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The config the run uses, written first.
pub const CONFIG: &str = "config.toml";
/// Everything the run reports; written last, it marks a finished run.
pub const SUMMARY: &str = "summary.json";
/// The state to continue from (versioned, checksummed).
pub const CHECKPOINT: &str = "checkpoint.bin";
/// Left beside the checkpoint by an interrupted run: how far it got.
pub const PARTIAL: &str = "partial.json";
/// The mean fields and the windows' fields (numpy).
pub const FIELDS_NPZ: &str = "fields.npz";
/// The mean fields for ParaView.
pub const FIELDS_VTI: &str = "fields.vti";
/// Horizontal averages of the mean fields.
pub const PROFILES_CSV: &str = "profiles.csv";
/// A mixture's horizontal averages per species.
pub const SPECIES_PROFILES_CSV: &str = "species-profiles.csv";
/// One line per averaging window.
pub const WINDOWS_CSV: &str = "windows.csv";
/// Particle snapshots (LAMMPS dump text, read by OVITO).
pub const SNAPSHOTS: &str = "snapshots.lammpstrj";
/// Particle snapshots in GSD (`measure.snapshot_format = "gsd"`).
pub const SNAPSHOTS_GSD: &str = "snapshots.gsd";

/// The snapshot file of a config.
pub fn snapshots_file(config: &Config) -> &'static str {
    match config.measure.snapshot_format {
        SnapshotFormat::Lammps => SNAPSHOTS,
        SnapshotFormat::Gsd => SNAPSHOTS_GSD,
    }
}

/// What a run folder holds.
pub enum Slot {
    /// summary.json is there, for this config.
    Finished,
    /// An interrupted run of this config, with its checkpoint.
    Resume(Box<RunState<'static>>),
    /// Nothing usable: start from scratch.
    Fresh,
}

/// Looks at a run folder without changing it: whether it has finished, can
/// be continued, or must start from scratch.
pub fn peek(dir: &Path, config: &Config) -> Slot {
    if !dir.exists() {
        return Slot::Fresh;
    }
    let same_config = std::fs::read_to_string(dir.join(CONFIG)).ok().as_deref() == Some(config.to_toml().as_str());
    if same_config && dir.join(SUMMARY).is_file() {
        return Slot::Finished;
    }
    if same_config
        && let Ok(state) = crate::io::checkpoint::read(&dir.join(CHECKPOINT))
        && state.config == *config
    {
        return Slot::Resume(Box::new(state));
    }
    Slot::Fresh
}

/// Like [`peek`], but a folder left half-written (no summary.json and no
/// usable checkpoint, or a config that is not this one) is cleared so the run
/// starts from scratch. Call it only holding the run's [`RunLock`].
pub fn inspect(dir: &Path, config: &Config, _lock: &RunLock) -> Slot {
    let slot = peek(dir, config);
    if matches!(slot, Slot::Fresh) && dir.exists() {
        let _ = std::fs::remove_dir_all(dir);
    }
    slot
}

/// Whether the folder holds a finished run (its summary.json).
pub fn is_finished(dir: &Path) -> bool {
    dir.join(SUMMARY).exists()
}

/// The state of an interrupted run in `dir`, to continue it; a finished run
/// or a missing or damaged checkpoint is bad input.
pub fn resumable_state(dir: &Path) -> Result<RunState<'static>, Error> {
    let state = crate::io::checkpoint::read(&dir.join(CHECKPOINT)).map_err(|e| Error::Input(e.to_string()))?;
    if is_finished(dir) {
        return Err(Error::Input(format!("the run in {} has finished already ({SUMMARY} exists)", dir.display())));
    }
    Ok(state)
}

/// Makes the run in `dir` (finished or interrupted) one of `cycles` measured
/// cycles in all, and returns the state to continue from: the result is bit
/// for bit the run that had asked for `cycles` from the start (the
/// trajectory does not depend on where a run is cut). The folder's
/// config.toml is rewritten and a finished run's summary.json removed
/// first, so that an extension stopped half-way is an interrupted run of
/// the longer config, to be resumed like any other.
pub fn extend(dir: &Path, cycles: u64) -> Result<RunState<'static>, Error> {
    let mut state = crate::io::checkpoint::read(&dir.join(CHECKPOINT)).map_err(|e| Error::Input(e.to_string()))?;
    let old = &state.config;
    let measured = (state.next_cycle - 1).saturating_sub(old.run.warmup_cycles);
    if cycles < measured {
        return Err(Error::Input(format!(
            "--cycles {cycles}: the run in {} has measured {measured} cycles already",
            dir.display()
        )));
    }
    let config =
        Config::from_toml(&old.to_toml(), &dir.join(CONFIG).display().to_string(), &[format!("run.cycles={cycles}")])
            .map_err(|e| Error::Input(format!("--cycles {cycles}: {e}")))?;
    write_atomic(&dir.join(CONFIG), config.to_toml().as_bytes())?;
    if is_finished(dir) {
        std::fs::remove_file(dir.join(SUMMARY))
            .map_err(|e| Error::Failure(format!("cannot remove {}: {e}", dir.join(SUMMARY).display())))?;
    }
    state.config = config;
    Ok(state)
}

/// The state of the run in `dir` (its last checkpoint: the end of a
/// finished run, or where an interrupted one stopped) as the initial
/// positions and velocities of a new run of `config`, and the source's
/// config. The new run may change the dissipation, the walls' kinds and
/// temperature, gravity, the measurements and the run's length; it must
/// keep N and the box (area fraction, aspect ratio) and the side walls.
pub fn start_from(dir: &Path) -> Result<(Config, crate::run::InitialState), Error> {
    let state = crate::io::checkpoint::read(&dir.join(CHECKPOINT)).map_err(|e| Error::Input(e.to_string()))?;
    let config = state.config.clone();
    let states = state
        .engine
        .initial_state(&config)
        .map_err(|e| Error::Input(format!("the checkpoint in {} does not fit its config: {e}", dir.display())))?;
    Ok((config, states))
}

/// Checks that a run of `config` can start from the state of a run of `source`.
pub fn check_same_system(config: &Config, source: &Config, dir: &Path) -> Result<(), Error> {
    let (a, b) = (&config.system, &source.system);
    let opt = |v: Option<f64>| v.map_or("none".to_string(), |v| v.to_string());
    let differs = if a.dimensions != b.dimensions {
        Some(("system.dimensions", a.dimensions.to_string(), b.dimensions.to_string()))
    } else if a.n != b.n {
        Some(("system.n", a.n.to_string(), b.n.to_string()))
    } else if a.area_fraction() != b.area_fraction() && !a.three_d() {
        Some(("system.area_fraction", a.area_fraction().to_string(), b.area_fraction().to_string()))
    } else if a.volume_fraction != b.volume_fraction {
        Some(("system.volume_fraction", opt(a.volume_fraction), opt(b.volume_fraction)))
    } else if config.depth() != source.depth() {
        Some(("system.depth", opt(config.depth()), opt(source.depth())))
    } else if config.walls.depth != source.walls.depth {
        let w = |c: &Config| c.walls.depth.map_or("none".to_string(), |w| w.to_string());
        Some(("walls.depth", w(config), w(source)))
    } else if a.aspect_ratio != b.aspect_ratio {
        Some(("system.aspect_ratio", a.aspect_ratio.to_string(), b.aspect_ratio.to_string()))
    } else if config.walls.sides != source.walls.sides {
        Some(("walls.sides", config.walls.sides.to_string(), source.walls.sides.to_string()))
    } else if config.species != source.species {
        let names = |c: &Config| format!("{:?}", c.species.iter().map(|s| s.name.as_str()).collect::<Vec<_>>());
        Some(("species", names(config), names(source)))
    } else {
        None
    };
    match differs {
        Some((key, new, old)) => Err(Error::Input(format!(
            "`{key}` = {new}, but the run in {} has {old}: a run started from another run's state keeps N, the box, the side walls and the species",
            dir.display()
        ))),
        None => Ok(()),
    }
}

/// An exclusive lock on one run folder (`flock` on `PARENT/.NAME.lock`), so
/// that two processes (a sweep started twice, a Slurm array resubmitted
/// while the first still runs) never work on the same run. It is released
/// when dropped, or when the process dies.
pub struct RunLock {
    _file: std::fs::File,
}

impl RunLock {
    /// The lock of the run in `dir`, or None when another process holds it.
    pub fn try_acquire(dir: &Path) -> std::io::Result<Option<RunLock>> {
        use std::os::fd::AsRawFd;
        let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let parent = dir.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(parent.join(format!(".{name}.lock")))?;
        // SAFETY: flock on a descriptor we own; it does not touch memory.
        let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if rc == 0 {
            return Ok(Some(RunLock { _file: file }));
        }
        let err = std::io::Error::last_os_error();
        if err.raw_os_error() == Some(libc::EWOULDBLOCK) { Ok(None) } else { Err(err) }
    }
}

/// One run to do: the config, its folder, and where it starts from.
pub struct Job {
    pub config: Config,
    pub out: PathBuf,
    pub resume: Option<RunState<'static>>,
    /// Start from these positions and velocities (disk k is element k)
    /// instead of the config's initial state ([`start_from`]).
    pub initial: Option<crate::run::InitialState>,
    /// Write into a non-empty folder.
    pub force: bool,
    pub no_plots: bool,
}

/// The one-line provenance written at the top of text outputs.
pub fn provenance(summary: &Summary) -> String {
    format!("granconv {} seed {} N {} qN {} (config in {CONFIG})", summary.version, summary.seed, summary.n, summary.qn)
}

/// Snapshots are appended to the snapshot file as the run goes.
enum DumpFile {
    Lammps { writer: BufWriter<std::fs::File>, single: bool },
    Gsd(crate::io::gsd::GsdWriter),
}

impl SnapshotSink for DumpFile {
    fn frame(&mut self, frame: &crate::io::frame::Frame) -> std::io::Result<()> {
        match self {
            DumpFile::Lammps { writer, single } => {
                crate::io::dump::write(writer, frame, *single)?;
                // a frame is on disk before any later checkpoint says it was written
                writer.flush()?;
                writer.get_ref().sync_all()
            }
            DumpFile::Gsd(w) => w.write(frame),
        }
    }
}

/// Runs `job` to its end and writes its files; summary.json is written
/// last, atomically, so its presence marks a finished run. `interrupt` (set
/// by a signal handler, or by Python's Ctrl-C) stops the run at the next
/// chunk with a checkpoint and [`Error::Interrupted`].
pub fn run_job(job: Job, interrupt: &AtomicBool, progress: &mut dyn FnMut(Progress)) -> Result<Summary, Error> {
    let Job { config, out, resume, initial, force, no_plots } = job;
    let resumed = resume.is_some();
    // refused before anything is allocated or written
    crate::memory::check(&config)?;
    let mut dir = OutputDir::open(&out, force || resume.is_some())?;
    if resume.is_none() {
        dir.write(CONFIG, config.to_toml().as_bytes())?;
    }
    let io_err = |what: &str, e: &dyn std::fmt::Display| {
        Error::Failure(format!("cannot write {what} in {}: {e}", out.display()))
    };
    // snapshots: appended to the existing file when resuming, truncated to
    // the frames the checkpoint has seen (later ones are written again)
    let mut dump = if config.measure.snapshot_every > 0 {
        let name = snapshots_file(&config);
        let path = out.join(name);
        if resume.is_none() {
            dir.track(name);
        }
        let dump = match (config.measure.snapshot_format, &resume) {
            (SnapshotFormat::Lammps, resume) => {
                let file = match resume {
                    Some(state) => open_dump_for_resume(&path, state),
                    None => std::fs::File::create(&path),
                }
                .map_err(|e| io_err("snapshots", &e))?;
                let single = config.measure.snapshot_precision == SnapshotPrecision::Single;
                DumpFile::Lammps { writer: BufWriter::new(file), single }
            }
            (SnapshotFormat::Gsd, Some(state)) => DumpFile::Gsd(
                crate::io::gsd::GsdWriter::reopen(&path, frames_before(state) as u64)
                    .map_err(|e| io_err("snapshots", &e))?,
            ),
            (SnapshotFormat::Gsd, None) => {
                DumpFile::Gsd(crate::io::gsd::GsdWriter::create(&path).map_err(|e| io_err("snapshots", &e))?)
            }
        };
        Some(dump)
    } else {
        None
    };
    let checkpoint_path = out.join(CHECKPOINT);
    // what an interruption reports of the last checkpoint (not its disks:
    // a second copy of the state would cost about 100 bytes a disk)
    let mut last_state: Option<Checkpointed> = None;
    let mut save = |state: &RunState<'_>| -> std::io::Result<()> {
        // streamed into the file: no encoded copy of the state in memory
        write_atomic_with(&checkpoint_path, |file| crate::io::checkpoint::write_to(state, file))
            .map_err(std::io::Error::other)?;
        last_state = Some(Checkpointed::of(state));
        Ok(())
    };
    let outcome = {
        let hooks = Hooks {
            progress,
            snapshots: dump.as_mut().map(|d| d as &mut dyn SnapshotSink),
            checkpoint: Some(&mut save),
            interrupt: Some(interrupt),
        };
        let start = match (resume, initial) {
            (Some(r), _) => Start::Resume(Box::new(r)),
            (None, Some(states)) => Start::From(states),
            (None, None) => Start::Fresh,
        };
        execute_start(&config, start, hooks, &mut ())
    };
    let result = match outcome {
        Ok(r) => r,
        Err(JobError::Interrupted) => {
            if let Some(state) = &last_state {
                write_partial(&mut dir, state)?;
            }
            dir.keep();
            return Err(Error::Interrupted(out));
        }
        Err(e) => {
            // keep what a resumable run has written so far
            if last_state.is_some() {
                dir.keep();
            }
            return Err(e.into());
        }
    };
    if let Some(DumpFile::Lammps { writer, .. }) = dump {
        let file = writer.into_inner().map_err(|e| io_err("snapshots", &e))?;
        file.sync_all().map_err(|e| io_err("snapshots", &e))?;
    }
    write_results(&mut dir, &result, no_plots)?;
    let json = serde_json::to_string_pretty(&result.summary).map_err(|e| Error::Failure(e.to_string()))?;
    dir.write(SUMMARY, json.as_bytes())?;
    dir.keep();
    if resumed {
        // the run is finished: nothing tells the user to resume it any more
        let _ = std::fs::remove_file(out.join(PARTIAL));
    }
    Ok(result.summary)
}

/// Snapshot frames written before the checkpoint `state` was taken.
fn frames_before(state: &RunState<'_>) -> usize {
    let c = &state.config;
    let measured_done = (state.next_cycle - 1).saturating_sub(c.run.warmup_cycles);
    (measured_done / c.measure.snapshot_every as u64) as usize
}

/// Reopens the snapshot file of an interrupted run, keeping only the frames
/// written before the checkpoint (a frame is one per `snapshot_every`
/// measured cycles completed).
fn open_dump_for_resume(path: &Path, state: &RunState<'_>) -> std::io::Result<std::fs::File> {
    let frames = frames_before(state);
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let keep =
        if frames == 0 { 0 } else { text.match_indices("ITEM: TIMESTEP").nth(frames).map_or(text.len(), |(k, _)| k) };
    let file = std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(path)?;
    file.set_len(keep as u64)?;
    let mut file = file;
    std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0))?;
    Ok(file)
}

/// Of a checkpoint just written, what [`write_partial`] reports.
struct Checkpointed {
    config: Config,
    next_cycle: u64,
    cpu_seconds: f64,
    sampler: Option<crate::observe::fields::FieldSampler>,
}

impl Checkpointed {
    fn of(state: &RunState<'_>) -> Self {
        Checkpointed {
            config: state.config.clone(),
            next_cycle: state.next_cycle,
            cpu_seconds: state.cpu_seconds,
            sampler: state.sampler.clone(),
        }
    }
}

/// What an interrupted run leaves beside its checkpoint: its progress and
/// the windows measured so far.
fn write_partial(dir: &mut OutputDir, state: &Checkpointed) -> Result<(), Error> {
    let c = &state.config;
    let progress = serde_json::json!({
        "next_cycle": state.next_cycle,
        "cycles_total": c.run.warmup_cycles + c.run.cycles,
        "warmup_cycles": c.run.warmup_cycles,
        "cpu_seconds": state.cpu_seconds,
        "resume": format!("granconv run --resume {}", dir.path().display()),
    });
    dir.write(PARTIAL, serde_json::to_string_pretty(&progress).unwrap_or_default().as_bytes())?;
    if let Some(sampler) = &state.sampler {
        let m = sampler.finish();
        let comment = format!(
            "granconv {} seed {} PARTIAL: interrupted run, resume to finish",
            env!("CARGO_PKG_VERSION"),
            c.run.seed
        );
        dir.write(WINDOWS_CSV, crate::io::csv::windows_csv(&m.windows, &comment).as_bytes())?;
    }
    Ok(())
}

/// fields.npz, fields.vti, profiles.csv, windows.csv and the pictures.
pub fn write_results(dir: &mut OutputDir, result: &RunResult, no_plots: bool) -> Result<(), Error> {
    let s = &result.summary;
    let m = &result.measurements;
    let comment = provenance(s);
    let metadata = serde_json::to_string(s).map_err(|e| Error::Failure(e.to_string()))?;
    let names = crate::species::Table::of(&s.config).map(|t| t.names()).unwrap_or_default();
    let npz = crate::io::npz::fields_npz(m, &names, &metadata)
        .map_err(|e| Error::Failure(format!("cannot encode {FIELDS_NPZ}: {e}")))?;
    dir.write(FIELDS_NPZ, &npz)?;
    let species = m.species.as_ref().map(|sp| (names.as_slice(), sp));
    let vti = match &m.volume {
        // 3D: the fields on the 3D grid (the depth averages are in fields.npz)
        Some(v) => crate::io::vti::volume_vti(v, &comment),
        None => crate::io::vti::fields_vti(&m.fields, species, &comment),
    };
    dir.write(FIELDS_VTI, vti.as_bytes())?;
    dir.write(PROFILES_CSV, crate::io::csv::profiles_csv(&m.fields.profiles(), &comment).as_bytes())?;
    if let Some(sp) = &m.species {
        let rows = sp.profiles(&names);
        dir.write(SPECIES_PROFILES_CSV, crate::io::csv::species_profiles_csv(&rows, &comment).as_bytes())?;
        if !no_plots {
            crate::plot::species_pictures(dir.path(), &m.fields, sp, &names, &rows, &format!("qN = {}", s.qn))
                .map_err(|e| Error::Failure(format!("cannot draw the pictures: {e}")))?;
        }
    }
    dir.write(WINDOWS_CSV, crate::io::csv::windows_csv(&m.windows, &comment).as_bytes())?;
    if !no_plots {
        let title = format!("qN = {}", s.qn);
        let periodic = s.config.walls.sides == SideWalls::Periodic;
        let times: Vec<f64> = m.windows.iter().map(|w| w.time).collect();
        crate::plot::run_pictures(
            dir.path(),
            &m.fields,
            crate::plot::WindowSeries {
                ux: &m.window_ux,
                uy: &m.window_uy,
                density: &m.window_density,
                time: &times,
                roll_time: &m.roll_times,
                roll_flux: &m.roll_flux,
            },
            periodic,
            &title,
            crate::plot::PictureOptions {
                window_cycles: s.config.measure.window_cycles.max(1) as u64,
                strip_every_cycles: None,
            },
        )
        .map_err(|e| Error::Failure(format!("cannot draw the pictures: {e}")))?;
    }
    Ok(())
}
