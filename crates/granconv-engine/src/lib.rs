//! granconv-engine: event-driven molecular dynamics of inelastic hard disks
//! under gravity (docs/MODEL.md of the granconv repository).
//!
//! The engine advances disks from one event to the next (pair collisions,
//! wall hits, neighbour-shell exits), exactly along their parabolas. It knows
//! nothing of config files, output folders, terminals or pictures: those are
//! the `granconv` library's and command's business.
//!
//! ```
//! use granconv_engine::boundary::{HorizontalWall, SideWalls};
//! use granconv_engine::{Params, Simulation, Stop};
//!
//! let params = Params {
//!     n: 200, width: 30.0, height: 30.0, gravity: 0.01, restitution: 0.9,
//!     bottom: HorizontalWall::Thermal, top: HorizontalWall::Elastic, sides: SideWalls::Elastic,
//!     wall_temperature: 1.0, pair_collisions: true, shell: 0.6, seed: 1, tc: 0.0,
//!     depth: None, periodic_y: false,
//! };
//! let mut sim = Simulation::new(params).unwrap();
//! sim.run(Stop::PairCollisions(10_000), &mut ()).unwrap();
//! assert!(sim.ledger_error() < 1e-10);
//! ```
//!
//! Where things live:
//! - [`simulation`]: the event loop (run → handle → collide / wall / shell → predict);
//! - [`state`]: the ground state a checkpoint holds, one [`DiskSet`] of per-disk arrays;
//! - [`disk`]: one disk's cache line, its candidate events, fixed-point momentum;
//! - `shells`: neighbour shells and spatial renumbering; [`neighbors`]: their grid and lists;
//! - [`calendar`]: the bucket-queue event calendar;
//! - [`flight`]: free flight under gravity and its cancellation-free roots;
//! - [`boundary`]: wall kinds (their roots and rules) and the lateral boundary condition;
//!   [`plate`]: the vibrating base's motion, exact contact times and rule;
//! - [`kind`]: radius and mass per disk ([`Monodisperse`] costs nothing);
//! - [`collision`]: the pair rule; [`ledger`]: the energy ledger and counters;
//! - [`observer`]: what a run measures is told of samples, wall hits, windows.

pub mod boundary;
pub mod calendar;
pub mod collision;
pub mod dim;
pub mod disk;
pub mod flight;
mod init;
pub mod kind;
pub mod ledger;
mod lines;
pub mod neighbors;
pub mod observer;
mod pages;
pub mod plate;
mod shells;
pub mod simulation;
pub mod state;

pub use boundary::Wall;
pub use dim::{Depth, DepthBox, Dim, NoDepth, SpinData, Three, Two};
pub use disk::{Disk, DiskState};
pub use init::InitError;
pub use kind::{Grain, Mixture, Monodisperse, ParticleKind, PerDiskMass, Roughness, WallSpin};
pub use ledger::{CompensatedSum, Counters};
pub use observer::Observer;
pub use simulation::{Params, RunError, Simulation, Stop};
pub use state::{DiskSet, EngineState};
