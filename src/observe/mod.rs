//! Observers: measurements that subscribe to the engine's uniform-time
//! samples and wall hits, and read its counters. They look at the system
//! and never change it.

pub mod circulation;
pub mod correlation;
pub mod fields;
pub mod stats;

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
        let mut kinetic = 0.0;
        for i in 0..sim.n() {
            let s = sim.state_at(i, time);
            kinetic += s.vx * s.vx + s.vy * s.vy;
        }
        self.sum += kinetic / (2 * sim.n()) as f64;
        self.samples += 1;
    }
}
