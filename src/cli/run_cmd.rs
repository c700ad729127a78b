//! `granconv run`: one simulation, its files, and a short human summary.

use super::{CliError, default_runs_dir, progress::Reporter};
use crate::boundary::SideWalls;
use crate::engine::Simulation;
use crate::io::config::Config;
use crate::io::output::{OutputDir, next_run_dir};
use crate::run::{RunResult, SnapshotSink, Summary, execute};
use clap::Args;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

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
}

/// Snapshots go to a temporary file in the output folder, renamed into
/// place when the run ends well.
struct DumpFile {
    writer: BufWriter<tempfile::NamedTempFile>,
}

impl SnapshotSink for DumpFile {
    fn frame(&mut self, sim: &Simulation) -> std::io::Result<()> {
        crate::io::dump::write_frame(&mut self.writer, sim)
    }
}

/// The one-line provenance written at the top of text outputs.
pub fn provenance(summary: &Summary) -> String {
    format!(
        "granconv {} seed {} N {} qN {} (config in config.toml)",
        summary.version, summary.seed, summary.n, summary.qn
    )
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
    let io_err = |what: &str, e: &dyn std::fmt::Display| {
        CliError::Failure(format!("cannot write {what} in {}: {e}", out.display()))
    };
    let mut dump = if config.measure.snapshot_every > 0 {
        let file = tempfile::NamedTempFile::new_in(&out).map_err(|e| io_err("snapshots", &e))?;
        Some(DumpFile { writer: BufWriter::new(file) })
    } else {
        None
    };
    let mut reporter = Reporter::new("run", args.quiet);
    let result = execute(&config, &mut |p| reporter.update(p), dump.as_mut().map(|d| d as &mut dyn SnapshotSink))?;
    reporter.finish();
    if let Some(d) = dump {
        let file = d.writer.into_inner().map_err(|e| io_err("snapshots", &e))?;
        crate::io::output::set_readable(file.as_file()).map_err(|e| io_err("snapshots", &e))?;
        file.as_file().sync_all().map_err(|e| io_err("snapshots", &e))?;
        let path = out.join("snapshots.lammpstrj");
        file.persist(&path).map_err(|e| io_err("snapshots", &e))?;
    }
    write_results(&mut dir, &result, args.no_plots)?;
    // summary.json is written last: its presence marks a finished run
    let json = serde_json::to_string_pretty(&result.summary).map_err(|e| CliError::Failure(e.to_string()))?;
    dir.write("summary.json", json.as_bytes())?;
    dir.keep();
    if !args.quiet {
        print_summary(&result.summary, &out, !args.no_plots);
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
