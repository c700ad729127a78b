//! `granconv collect DIR`: the tables, onset fits, figures and report of a
//! sweep folder (also done at the end of `granconv sweep`).

use super::CliError;
use clap::Args;
use granconv::analysis::CollectReport;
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
pub fn analyse(dir: &Path, quiet: bool) -> Result<(), CliError> {
    let CollectReport { collected, fits, figures } = granconv::analysis::analyse(dir)?;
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
