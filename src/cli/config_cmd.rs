//! `granconv config`: the full default config with a comment on every key,
//! or the resolved config of a run folder or a config file.

use super::CliError;
use clap::Args;
use granconv::io::config::Config;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ConfigArgs {
    /// A run folder (its config.toml) or a config file; none: the built-in default.
    pub path: Option<PathBuf>,
    /// Override a config key, e.g. --set collisions.qn=8 (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

pub fn run(args: ConfigArgs) -> Result<(), CliError> {
    let file = match &args.path {
        Some(p) if p.is_dir() => {
            let f = p.join(granconv::run_folder::CONFIG);
            if !f.is_file() {
                return Err(CliError::Input(format!(
                    "{} is not a run folder (no {})",
                    p.display(),
                    granconv::run_folder::CONFIG
                )));
            }
            Some(f)
        }
        Some(p) => Some(p.clone()),
        None => None,
    };
    let config = Config::load(file.as_deref(), &args.set)?;
    print!("{}", config.commented_toml());
    Ok(())
}
