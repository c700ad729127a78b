//! The library's error: what went wrong, and whether it was the caller's
//! input ([`Error::is_bad_input`]: the command exits 2, Python raises
//! `ValueError`) or anything else (exit 1, `RuntimeError`).

use crate::io::config::ConfigError;
use crate::io::output::OutputError;
use crate::run::JobError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("bad config: {0}")]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Job(#[from] JobError),
    /// Stopped by the interrupt flag, with a checkpoint written in the folder.
    #[error("interrupted: checkpoint written; continue with `granconv run --resume {}`", .0.display())]
    Interrupted(PathBuf),
    /// Bad input that is not a config value (a finished run to resume, a
    /// manifest line that does not exist, ...).
    #[error("{0}")]
    Input(String),
    /// Anything else (a failing disk, an encoder error, ...).
    #[error("{0}")]
    Failure(String),
}

impl Error {
    /// Whether the caller's input is at fault (exit code 2) rather than the
    /// machine or the run (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Error::Config(_) | Error::Input(_) => true,
            Error::Output(e) => e.is_bad_input(),
            Error::Job(e) => matches!(
                e,
                JobError::Init(_) | JobError::BadCheckpoint(_) | JobError::Memory(_) | JobError::Unsupported(_)
            ),
            Error::Interrupted(_) | Error::Failure(_) => false,
        }
    }
}
