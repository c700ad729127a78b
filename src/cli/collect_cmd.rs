//! `granconv collect DIR`: the tables, onset fits, figures and report of a
//! sweep folder (also done at the end of `granconv sweep`).

use super::CliError;
use clap::Args;
use granconv::analysis::{Collected, SeriesFit, collect, report};
use granconv::io::output::write_atomic;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct CollectArgs {
    /// The sweep folder (holds plan.json and runs/).
    pub dir: PathBuf,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(args: CollectArgs) -> Result<(), CliError> {
    analyse(&args.dir, args.quiet)
}

/// The finished runs of the sweep in `dir`; an error when there is none.
pub fn finished_runs(dir: &Path) -> Result<Collected, CliError> {
    let collected = collect(dir).map_err(CliError::Input)?;
    if collected.rows.is_empty() {
        return Err(CliError::Failure(format!(
            "no run in {} has finished yet (none has a summary.json)",
            dir.display()
        )));
    }
    Ok(collected)
}

/// Fits the onsets and draws the figures and report.md; returns the fits
/// and the figures' names.
pub fn figures(dir: &Path, collected: &Collected) -> Result<(Vec<SeriesFit>, Vec<String>), CliError> {
    let fits = collected.fits();
    let names = report::write(dir, collected, &fits).map_err(|e| CliError::Failure(format!("cannot draw: {e}")))?;
    Ok((fits, names))
}

/// Collects the finished runs of `dir` and writes runs.csv, aggregated.csv,
/// fits.json, the figures and report.md.
pub fn analyse(dir: &Path, quiet: bool) -> Result<(), CliError> {
    let collected = finished_runs(dir)?;
    let write = |name: &str, text: &str| write_atomic(&dir.join(name), text.as_bytes()).map_err(CliError::from);
    write("runs.csv", &collected.runs_csv())?;
    write("aggregated.csv", &collected.aggregated_csv())?;
    let (fits, figures) = figures(dir, &collected)?;
    let record = serde_json::json!({
        "granconv": env!("CARGO_PKG_VERSION"),
        "sweep": collected.plan.name,
        "runs_collected": collected.rows.len(),
        "analysis": collected.plan.analysis,
        "fits": fits,
    });
    write("fits.json", &serde_json::to_string_pretty(&record).map_err(|e| CliError::Failure(e.to_string()))?)?;
    if !quiet {
        println!(
            "collected {} of {} runs from {}{}",
            collected.rows.len(),
            collected.plan.runs.len(),
            dir.display(),
            if collected.missing.is_empty() {
                String::new()
            } else {
                format!(" ({} not finished)", collected.missing.len())
            }
        );
        for f in &fits {
            match &f.fit {
                Some(fit) => println!(
                    "fit {:14} qN_c = {:.2} ± {:.2}, A = {:.5} ± {:.5}, baseline {:.5} ± {:.5} ({} runs)",
                    f.observable,
                    fit.onset,
                    fit.onset_err,
                    fit.amplitude,
                    fit.amplitude_err,
                    fit.baseline,
                    fit.baseline_err,
                    fit.points
                ),
                None => println!("fit {:14} too few runs in the fit range", f.observable),
            }
        }
        println!("tables   {0}/runs.csv, {0}/aggregated.csv, {0}/fits.json", dir.display());
        println!(
            "figures  {}",
            figures.iter().map(|f| format!("{}/{f}.png", dir.display())).collect::<Vec<_>>().join(", ")
        );
        println!("report   {}/report.md", dir.display());
    }
    Ok(())
}
