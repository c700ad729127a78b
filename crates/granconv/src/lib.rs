//! granconv: event-driven simulation of granular gases of inelastic hard
//! disks under gravity, and the measurement of convection in them
//! (Ramírez, Risso & Cordero, PRL 85, 1230 (2000); see docs/MODEL.md).

pub mod analysis;
pub mod error;
pub mod io;
pub mod observe;
pub mod plot;
pub mod run;
pub mod run_folder;
pub mod sweep;
pub mod validate;

/// The engine crate, re-exported: `granconv::engine::Simulation` and friends.
pub use granconv_engine as engine;
pub use granconv_engine::{boundary, collision};

pub use error::Error;
pub use io::config::Config;
pub use run::{RunResult, Summary};
pub use run_folder::{Job, run_job};
