//! `granconv plot DIR`: redraws a finished run's pictures from its files
//! (summary.json and fields.npz), or a sweep folder's figures and report
//! from its runs, e.g. after changing the plotting code.

use super::CliError;
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A run's output folder, or a sweep folder (holds plan.json, or runs made one by one under runs/).
    pub dir: PathBuf,
    /// For a sweep folder: redraw every finished run's pictures too.
    #[arg(long)]
    pub runs: bool,
    /// Cycles between the panels of windows-mass-flux (default: the paper's 12 where four fit, else spread over the run)
    #[arg(long, value_name = "CYCLES")]
    pub strip_every: Option<u64>,
}

pub fn run(args: PlotArgs) -> Result<(), CliError> {
    if args.dir.join("plan.json").exists() || args.dir.join("runs").is_dir() {
        let collected = granconv::analysis::finished_runs(&args.dir)?;
        if args.runs {
            for r in &collected.rows {
                run_pictures(&args.dir.join("runs").join(&r.name), args.strip_every)?;
            }
        }
        let (_, names) = granconv::analysis::figures(&args.dir, &collected)?;
        for name in names {
            println!("{}", args.dir.join(format!("{name}.png")).display());
        }
        return Ok(());
    }
    for name in run_pictures(&args.dir, args.strip_every)? {
        println!("{}", args.dir.join(format!("{name}.png")).display());
    }
    Ok(())
}

/// Redraws one run's pictures; returns their names.
fn run_pictures(dir: &Path, strip_every: Option<u64>) -> Result<Vec<String>, CliError> {
    let summary_path = dir.join(granconv::run_folder::SUMMARY);
    let text = std::fs::read_to_string(&summary_path).map_err(|e| {
        CliError::Input(format!("{} is not a finished run ({}: {e})", dir.display(), summary_path.display()))
    })?;
    let summary: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::Input(format!("{} is not valid JSON: {e}", summary_path.display())))?;
    let number = |key: &str| {
        summary[key]
            .as_f64()
            .ok_or_else(|| CliError::Input(format!("{} has no number `{key}`", summary_path.display())))
    };
    let (width, height, qn) = (number("width")?, number("height")?, number("qn")?);
    let periodic = summary["config"]["walls"]["sides"].as_str() == Some("periodic");
    let window_cycles = summary["config"]["measure"]["window_cycles"].as_u64().unwrap_or(1);
    if strip_every == Some(0) {
        return Err(CliError::Input("--strip-every: must be at least 1 cycle".into()));
    }
    if let Some(every) = strip_every
        && every % window_cycles != 0
    {
        return Err(CliError::Input(format!(
            "--strip-every: {every} cycles is not a whole number of windows ({window_cycles} cycles each)"
        )));
    }
    let stored = granconv::io::npz::read_fields(&dir.join(granconv::run_folder::FIELDS_NPZ), width, height)
        .map_err(CliError::Input)?;
    let written = granconv::plot::run_pictures(
        dir,
        &stored.field,
        granconv::plot::WindowSeries {
            ux: &stored.window_ux,
            uy: &stored.window_uy,
            density: &stored.window_density,
            time: &stored.window_time,
            roll_time: &stored.roll_time,
            roll_flux: &stored.roll_flux,
        },
        periodic,
        &format!("qN = {qn}"),
        granconv::plot::PictureOptions { window_cycles, strip_every_cycles: strip_every },
    )
    .map_err(|e| CliError::Failure(format!("cannot draw the pictures: {e}")))?;
    Ok(written)
}
