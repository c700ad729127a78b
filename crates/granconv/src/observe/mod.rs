//! Observers: measurements that subscribe to the engine's uniform-time
//! samples and wall hits, and read its counters. They look at the system
//! and never change it.

pub mod circulation;
pub mod correlation;
pub mod fields;
pub mod grid;
pub mod rolls;
pub mod species;
pub mod stats;
pub mod volume;

use crate::engine::{Observer, Simulation};

/// Mean kinetic temperature Σ v² / 2N (per degree of freedom), averaged over
/// uniform-time samples.
#[derive(Clone, Debug, Default)]
pub struct KineticTemperature {
    sum: f64,
    samples: u64,
}

impl KineticTemperature {
    pub fn mean(&self) -> f64 {
        if self.samples == 0 { f64::NAN } else { self.sum / self.samples as f64 }
    }
    pub fn samples(&self) -> u64 {
        self.samples
    }
}

impl Observer for KineticTemperature {
    fn sample(&mut self, sim: &Simulation, time: f64) {
        self.sum += sim.kinetic_temperature_at(time);
        self.samples += 1;
    }
}
