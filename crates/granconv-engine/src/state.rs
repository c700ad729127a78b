//! The ground state of a simulation: everything a checkpoint holds, and
//! nothing else. The neighbour grid, neighbour lists and calendar are
//! derived indexes rebuilt from it ([`crate::Simulation::from_state`]); they
//! hold nothing the trajectory depends on.

use crate::disk::{Disk, EventCache};
use crate::kind::{Monodisperse, ParticleKind};
use crate::ledger::Counters;
use rand::rngs::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Every per-disk array, in one set with one `DiskSet::permute`: adding a
/// per-disk array here (spins, species) is the only way to have one, and
/// renumbering cannot forget it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "K: ParticleKind")]
pub struct DiskSet<K = Monodisperse> {
    pub(crate) disks: Vec<Disk>,
    /// Each disk's candidate events.
    pub(crate) events: Vec<EventCache>,
    /// Time of each disk's last pair collision (TC model only; else empty).
    pub(crate) last_collision: Vec<f64>,
    /// Angular velocity ω of each disk (rough disks only; else empty).
    pub(crate) spins: Vec<f64>,
    /// Radius and mass per disk.
    pub(crate) kind: K,
}

impl<K: ParticleKind> DiskSet<K> {
    pub fn len(&self) -> usize {
        self.disks.len()
    }
    pub fn is_empty(&self) -> bool {
        self.disks.is_empty()
    }
    pub fn kind(&self) -> &K {
        &self.kind
    }

    /// Reorders every per-disk array: new disk k is old disk `order[k]`, and
    /// pending partners are renamed to the new indices. `new_index` is the
    /// inverse of `order`.
    pub(crate) fn permute(&mut self, order: &[u32], new_index: &[u32]) {
        let n = self.disks.len();
        self.disks = order
            .iter()
            .map(|&old| {
                let mut d = self.disks[old as usize];
                if (d.partner as usize) < n {
                    d.partner = new_index[d.partner as usize];
                }
                d
            })
            .collect();
        self.events = order.iter().map(|&old| self.events[old as usize]).collect();
        if !self.last_collision.is_empty() {
            self.last_collision = order.iter().map(|&old| self.last_collision[old as usize]).collect();
        }
        if !self.spins.is_empty() {
            self.spins = order.iter().map(|&old| self.spins[old as usize]).collect();
        }
        self.kind.permute(order);
    }
}

/// The state of a run, enough to continue it exactly: the disks with their
/// pending event times, the random generator, the ledger and the counters.
/// The [`crate::Simulation`] owns one and derives its indexes from it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "K: ParticleKind")]
pub struct EngineState<K = Monodisperse> {
    pub(crate) disks: DiskSet<K>,
    pub(crate) rng: Xoshiro256PlusPlus,
    /// The time of the last event.
    pub(crate) now: f64,
    pub(crate) counters: Counters,
    pub(crate) initial_energy: f64,
    pub(crate) sample_interval: f64,
    pub(crate) samples_taken: u64,
    pub(crate) next_renumbering: u64,
    /// Pair collisions per species pair (row-major species × species,
    /// counted at [min, max]); empty for one species.
    pub(crate) species_pairs: Vec<u64>,
}

impl<K: ParticleKind> EngineState<K> {
    pub fn disks(&self) -> &DiskSet<K> {
        &self.disks
    }
    pub fn time(&self) -> f64 {
        self.now
    }
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
}
