//! granconv: event-driven simulation of granular gases of inelastic hard
//! disks under gravity, and the measurement of convection in them
//! (Ramírez, Risso & Cordero, PRL 85, 1230 (2000); see docs/MODEL.md).
//!
//! One API for the command line and for programs: a [`Config`] (TOML, every
//! key defaulted to the paper's case) → [`run::execute_with`] (in memory) or
//! [`run_folder::run_job`] (into a run folder, with checkpoints) →
//! [`Summary`] and the measurements. Errors are [`Error`]. The engine is
//! [`engine`] (the `granconv-engine` crate).
//!
//! A short run with an observer of one's own beside the built-in
//! measurements (it changes nothing in the results):
//!
//! ```
//! use granconv::engine::{Dim, Observer, ParticleKind, Wall};
//! use granconv::run::{Hooks, execute_observed};
//!
//! #[derive(Default)]
//! struct BaseHits(u64);
//! // generic over the particle kind and the dimension, so that it can
//! // watch any run (unit disks or a mixture, in 2D or 3D)
//! impl<K: ParticleKind, D: Dim> Observer<K, D> for BaseHits {
//!     fn wall_hit(&mut self, wall: Wall, _t: f64, _before: [f64; 2], _after: [f64; 2]) {
//!         if wall == Wall::Bottom { self.0 += 1 }
//!     }
//! }
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let text = "[system]\nn = 200\n[collisions]\nqn = 8\n[run]\ncycle = 20\nwarmup_cycles = 1\ncycles = 2\n";
//! let config = granconv::Config::from_toml(text, "inline", &[])?;
//! let mut hits = BaseHits::default();
//! let hooks = Hooks { progress: &mut |_| {}, snapshots: None, checkpoint: None, interrupt: None };
//! let result = execute_observed(&config, None, hooks, &mut hits)?;
//! assert!(hits.0 > 0 && result.summary.measured.windows == 2);
//! println!("Φ = {} after {} base hits", result.summary.measured.circulation, hits.0);
//! # Ok(())
//! # }
//! ```

pub mod analysis;
pub mod error;
pub mod io;
pub mod memory;
pub mod observe;
pub mod plot;
pub mod run;
pub mod run_folder;
pub mod species;
pub mod sweep;
pub mod theory;
pub mod validate;

/// The engine crate, re-exported: `granconv::engine::Simulation` and friends.
pub use granconv_engine as engine;
pub use granconv_engine::{boundary, collision};

pub use error::Error;
pub use io::config::Config;
pub use run::{RunResult, Summary};
pub use run_folder::{Job, run_job};
