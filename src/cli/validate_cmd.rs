//! `granconv validate`: runs the physics checks, prints the table, writes it
//! as CSV and Markdown with a figure per check, and fails if any check fails.

use super::CliError;
use clap::Args;
use granconv::io::output::OutputDir;
use granconv::validate::{Level, markdown, run_checks};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// About a minute on two cores (the default; what CI runs).
    #[arg(long, conflicts_with = "full")]
    pub quick: bool,
    /// More disks and longer runs for tighter statistics (tens of minutes).
    #[arg(long)]
    pub full: bool,
    /// Output folder for validation.csv, validation.md and the figures.
    #[arg(long, default_value = "runs/validation")]
    pub out: PathBuf,
    /// Overwrite a non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// Run only the checks whose name contains this.
    #[arg(long)]
    pub only: Option<String>,
    /// Threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

pub fn run(args: ValidateArgs) -> Result<(), CliError> {
    let level = if args.full { Level::Full } else { Level::Quick };
    if let Some(only) = &args.only
        && !granconv::validate::all_checks().iter().any(|(name, _)| name.contains(only.as_str()))
    {
        let names: Vec<&str> = granconv::validate::all_checks().iter().map(|c| c.0).collect();
        return Err(CliError::Input(format!("no check matches --only {only}; the checks are {}", names.join(", "))));
    }
    let mut dir = OutputDir::open(&args.out, args.force)?;
    let threads = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let start = Instant::now();
    eprintln!(
        "granconv validate ({}) on {threads} threads; results in {}",
        if args.full { "full" } else { "quick" },
        args.out.display()
    );
    let outcomes = run_checks(level, threads, args.only.as_deref(), |name| {
        eprintln!("  done: {name} ({:.0} s)", start.elapsed().as_secs_f64());
    });
    let rows: Vec<_> = outcomes.iter().flat_map(|o| o.rows.iter().cloned()).collect();
    for o in &outcomes {
        let f = &o.figure;
        granconv::plot::xy_plot(dir.path(), &f.name, &f.title, &f.x_label, &f.y_label, &f.series)
            .map_err(|e| CliError::Failure(format!("cannot draw {}: {e}", f.name)))?;
    }
    let table = markdown(&rows);
    let header = format!(
        "# granconv {} validation ({})\n\nEach row: expected value, measured value ± statistical error, the largest |measured - expected| that passes. See VALIDATION.md for the theory and tolerances.\n\n",
        env!("CARGO_PKG_VERSION"),
        if args.full { "--full" } else { "--quick" }
    );
    let figures: String = outcomes.iter().map(|o| format!("\n![{0}]({0}.png)\n", o.figure.name)).collect();
    dir.write("validation.md", format!("{header}{table}{figures}").as_bytes())?;
    dir.write("validation.csv", granconv::validate::csv(&rows).as_bytes())?;
    dir.keep();
    println!("{table}");
    let failed = rows.iter().filter(|r| !r.pass).count();
    println!(
        "{} passed, {} failed ({:.0} s); table and figures in {}",
        rows.len() - failed,
        failed,
        start.elapsed().as_secs_f64(),
        args.out.display()
    );
    if failed > 0 {
        return Err(CliError::Failure(format!(
            "{failed} validation check(s) failed: see {}/validation.md",
            args.out.display()
        )));
    }
    Ok(())
}
