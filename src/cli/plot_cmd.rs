//! `granconv plot DIR`: redraws a finished run's pictures from its files
//! (summary.json and fields.npz), e.g. after changing the plotting code.

use super::CliError;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A run's output folder.
    pub dir: PathBuf,
}

pub fn run(args: PlotArgs) -> Result<(), CliError> {
    let dir = &args.dir;
    let summary_path = dir.join("summary.json");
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
    let stored = crate::io::npz::read_fields(&dir.join("fields.npz"), width, height).map_err(CliError::Input)?;
    let written = crate::plot::run_pictures(
        dir,
        &stored.field,
        crate::plot::WindowSeries { ux: &stored.window_ux, uy: &stored.window_uy, density: &stored.window_density },
        periodic,
        &format!("qN = {qn}"),
    )
    .map_err(|e| CliError::Failure(format!("cannot draw the pictures: {e}")))?;
    for name in written {
        println!("{}", dir.join(format!("{name}.png")).display());
    }
    Ok(())
}
