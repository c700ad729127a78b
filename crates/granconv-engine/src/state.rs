//! The ground state of a simulation: everything a checkpoint holds, and
//! nothing else. The neighbour grid, neighbour lists and calendar are
//! derived indexes rebuilt from it ([`crate::Simulation::from_state`]); they
//! hold nothing the trajectory depends on.

use crate::dim::{Dim, Two};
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
pub struct DiskSet<K = Monodisperse, D: Dim = Two> {
    pub(crate) disks: Vec<Disk<D>>,
    /// Each disk's candidate events.
    pub(crate) events: Vec<EventCache>,
    /// Time of each disk's last pair collision (TC model only; else empty).
    pub(crate) last_collision: Vec<f64>,
    /// Angular velocity of each particle (rough kinds only; else empty):
    /// ω about z for a disk, the 3-vector ω for a sphere.
    pub(crate) spins: Vec<D::Spin>,
    /// Radius and mass per disk.
    pub(crate) kind: K,
}

impl<K: ParticleKind, D: Dim> DiskSet<K, D> {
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
    /// inverse of `order`. In place (by the permutation's cycles), so
    /// renumbering a million disks allocates no second copy of them.
    pub(crate) fn permute(&mut self, order: &[u32], new_index: &[u32]) {
        let n = self.disks.len();
        let mut done = vec![0u64; n.div_ceil(64)];
        permute_in_place(&mut self.disks, order, &mut done);
        for d in &mut self.disks {
            if (d.partner as usize) < n {
                d.partner = new_index[d.partner as usize];
            }
        }
        permute_in_place(&mut self.events, order, &mut done);
        if !self.last_collision.is_empty() {
            permute_in_place(&mut self.last_collision, order, &mut done);
        }
        if !self.spins.is_empty() {
            permute_in_place(&mut self.spins, order, &mut done);
        }
        self.kind.permute(order);
    }
}

/// Reorders `v` in place so that new `v[k]` is old `v[order[k]]`, following
/// the permutation's cycles; `done` is scratch of N bits (cleared here).
pub(crate) fn permute_in_place<T: Copy>(v: &mut [T], order: &[u32], done: &mut [u64]) {
    permute_rows_in_place(v, 1, order, done);
}

/// The same for rows of `stride` elements: new row k is old row `order[k]`.
pub(crate) fn permute_rows_in_place<T: Copy>(v: &mut [T], stride: usize, order: &[u32], done: &mut [u64]) {
    done.iter_mut().for_each(|w| *w = 0);
    let mut tmp: Vec<T> = Vec::with_capacity(stride);
    for start in 0..order.len() {
        if done[start / 64] >> (start % 64) & 1 == 1 {
            continue;
        }
        tmp.clear();
        tmp.extend_from_slice(&v[start * stride..(start + 1) * stride]);
        let mut k = start;
        loop {
            done[k / 64] |= 1 << (k % 64);
            let src = order[k] as usize;
            if src == start {
                v[k * stride..(k + 1) * stride].copy_from_slice(&tmp);
                break;
            }
            v.copy_within(src * stride..(src + 1) * stride, k * stride);
            k = src;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permuting_in_place_matches_a_copy() {
        let mut state = 99u64;
        for n in [1usize, 2, 7, 64, 65, 300] {
            let mut order: Vec<u32> = (0..n as u32).collect();
            for k in (1..n).rev() {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                order.swap(k, (state >> 33) as usize % (k + 1));
            }
            let old: Vec<u32> = (0..2 * n as u32).map(|x| x * 3 + 1).collect();
            let mut rows = old.clone();
            let mut done = vec![0; n.div_ceil(64)];
            permute_rows_in_place(&mut rows, 2, &order, &mut done);
            for k in 0..n {
                let o = order[k] as usize;
                assert_eq!(&rows[2 * k..2 * k + 2], &old[2 * o..2 * o + 2], "n = {n}, row {k}");
            }
            let mut single: Vec<u32> = (0..n as u32).collect();
            permute_in_place(&mut single, &order, &mut done);
            assert_eq!(single, order);
        }
    }
}

/// The state of a run, enough to continue it exactly: the disks with their
/// pending event times, the random generator, the ledger and the counters.
/// The [`crate::Simulation`] owns one and derives its indexes from it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "K: ParticleKind")]
pub struct EngineState<K = Monodisperse, D: Dim = Two> {
    pub(crate) disks: DiskSet<K, D>,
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

impl<K: ParticleKind, D: Dim> EngineState<K, D> {
    pub fn disks(&self) -> &DiskSet<K, D> {
        &self.disks
    }
    pub fn time(&self) -> f64 {
        self.now
    }
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
}
