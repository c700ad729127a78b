//! `granconv theory`: the granular Navier–Stokes prediction for a config
//! (the conductive state, the growth rates, the onset), beside a run's
//! measurements when given one.

use super::CliError;
use clap::Args;
use granconv::io::config::Config;
use granconv::theory::report::{Measured, Options, analyse, write};
use granconv::theory::{Coefficients, Jump};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct TheoryArgs {
    /// TOML config file; none: the built-in default (or the run's, with --run).
    pub config: Option<PathBuf>,
    /// Override a config key, e.g. --set collisions.qn=2 (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// A finished run: its config (unless CONFIG is given) and its measured
    /// profiles and Δ, Q(0) go beside the theory's.
    #[arg(long)]
    pub run: Option<PathBuf>,
    /// Output folder for theory.json, the tables and the figures.
    #[arg(long, default_value = "theory")]
    pub out: PathBuf,
    /// Transport coefficients: enskog (Garzó & Dufty 1999) or dilute (Brey et al. 1998).
    #[arg(long, default_value = "enskog")]
    pub coefficients: Coefficients,
    /// The base's temperature condition of the headline numbers: kinetic (a jump) or none.
    #[arg(long, default_value = "kinetic")]
    pub jump: Jump,
    /// Chebyshev intervals of the collocation grid.
    #[arg(long, default_value_t = 48)]
    pub points: usize,
    /// Skip the onset search (box and channel, a few seconds each).
    #[arg(long)]
    pub no_onset: bool,
}

fn fmt_pair(p: Option<(f64, f64)>) -> String {
    match p {
        Some((v, e)) if e.is_finite() => format!("{v:.4} ± {e:.4}"),
        Some((v, _)) => format!("{v:.4}"),
        None => "n/a".into(),
    }
}

pub fn run(args: TheoryArgs) -> Result<(), CliError> {
    let file = match (&args.config, &args.run) {
        (Some(c), _) => Some(c.clone()),
        (None, Some(dir)) => {
            let f = dir.join(granconv::run_folder::CONFIG);
            if !f.is_file() {
                return Err(CliError::Input(format!(
                    "--run {}: not a run folder (no {})",
                    dir.display(),
                    granconv::run_folder::CONFIG
                )));
            }
            Some(f)
        }
        (None, None) => None,
    };
    let config = Config::load(file.as_deref(), &args.set)?;
    let measured = match &args.run {
        Some(dir) => Some(Measured::read(dir).map_err(|e| CliError::Input(format!("--run: {e}")))?),
        None => None,
    };
    let options =
        Options { coefficients: args.coefficients, jump: args.jump, points: args.points, onset: !args.no_onset };
    let analysis = analyse(&config, options).map_err(granconv::Error::from)?;
    write(&args.out, &analysis, measured.as_ref()).map_err(CliError::Failure)?;
    let r = &analysis.report;
    let c = &r.conductive;
    let o = &r.conductive_other_jump;
    println!(
        "granconv theory: N = {}, qN = {}, Fr = {}, {:?} coefficients, Knudsen number {:.4}",
        r.n, r.qn, config.system.froude, r.coefficients, c.knudsen
    );
    println!("conductive state ({} | {}):", r.jump.label(), r.jump.other().label());
    println!("  Δ = T(bottom row) - T(top row)   {:.4} | {:.4}", c.delta, o.delta);
    println!("  Q(0), heat flux through the base {:.5} | {:.5}", c.heat_flux_base, o.heat_flux_base);
    println!(
        "  T at the base, at the lid        {:.4}, {:.4} | {:.4}, {:.4}",
        c.t_at_base, c.t_at_lid, o.t_at_base, o.t_at_lid
    );
    println!("  area fraction at base, lid       {:.4}, {:.4}", c.phi_at_base, c.phi_at_lid);
    if let Some(m) = &measured {
        println!(
            "the run: Δ = {}, Q(0) = {}, T(bottom row) = {}, T(top row) = {}",
            fmt_pair(m.delta),
            fmt_pair(m.heat_flux_base),
            fmt_pair(m.t_bottom),
            fmt_pair(m.t_top)
        );
    }
    if let Some(top) = r.modes.first() {
        println!(
            "at qN = {}: the fastest allowed mode is j = {} (wavelength {:.1}), growth rate {:.3e}{}",
            r.qn,
            top.number,
            top.wavelength,
            top.mode.growth_rate,
            if top.mode.growth_rate > 0.0 { " (unstable: convection)" } else { " (stable)" }
        );
    }
    if let Some(on) = &r.onset {
        for (name, o, none) in [
            ("box (elastic sides)", &on.box_walls, &on.box_walls_none),
            ("channel (periodic)", &on.channel, &on.channel_none),
        ] {
            match o {
                Some(o) => println!(
                    "onset, {name}: qN_c = {:.3}, mode j = {} (wavelength {:.1}){}",
                    o.qn_critical,
                    o.mode_number,
                    o.wavelength,
                    if o.frequency > 0.0 {
                        format!(", oscillatory, frequency {:.2e}", o.frequency)
                    } else {
                        String::new()
                    }
                ),
                None => println!("onset, {name}: none: {}", none.as_deref().unwrap_or("")),
            }
        }
    }
    println!("wrote {}/theory.json, conductive.csv, growth-rates.csv and figures", args.out.display());
    Ok(())
}
