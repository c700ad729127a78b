//! Particle kinds: the radius and mass of each disk, behind a trait that the
//! engine is generic over, so the common case costs nothing.
//!
//! [`Monodisperse`] is zero-sized and returns constants (σ = 1, m = 1): the
//! compiler folds every radius, contact distance and mass of the hot path
//! into the same code as hard-wired constants, and `x · 1.0` and `x / 1.0`
//! away exactly, so its trajectories are those of an engine with no kinds at
//! all, bit for bit. A kind with per-disk data (species, sizes) keeps it in
//! disk order and permutes it with the disks ([`ParticleKind::permute`],
//! called by `DiskSet::permute`).
//!
//! Units: σ is the diameter of the reference disk, m its mass (docs/MODEL.md). The x momentum of a disk is stored in fixed point, so Σ m v_x is
//! exact for any masses (see [`crate::Disk`]).

use serde::{Deserialize, Serialize};

/// Radius and mass per disk. Indices are the engine's current disk indices
/// (they change when disks are renumbered; the kind's per-disk data is
/// permuted with them).
pub trait ParticleKind: Clone + std::fmt::Debug + Serialize + for<'de> Deserialize<'de> {
    /// Radius of disk i, in σ.
    fn radius(&self, i: usize) -> f64;
    /// Mass of disk i, in m.
    fn mass(&self, i: usize) -> f64;
    /// 1 / mass of disk i.
    #[inline(always)]
    fn inverse_mass(&self, i: usize) -> f64 {
        1.0 / self.mass(i)
    }
    /// Centre distance at contact of disks i and j.
    #[inline(always)]
    fn contact(&self, i: usize, j: usize) -> f64 {
        self.radius(i) + self.radius(j)
    }
    /// The largest diameter of any disk (sizes the neighbour grid).
    fn max_diameter(&self) -> f64;
    /// Checks that the kind describes `n` disks.
    fn check(&self, n: usize) -> Result<(), String>;
    /// Reorders the per-disk data: new disk k is old disk `order[k]`.
    fn permute(&mut self, order: &[u32]) {
        let _ = order;
    }
}

/// One species of disks of diameter σ = 1 and mass m = 1 (the paper's
/// system). Zero-sized: it adds no data and no branch to the hot path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Monodisperse;

impl ParticleKind for Monodisperse {
    #[inline(always)]
    fn radius(&self, _: usize) -> f64 {
        0.5
    }
    #[inline(always)]
    fn mass(&self, _: usize) -> f64 {
        1.0
    }
    #[inline(always)]
    fn inverse_mass(&self, _: usize) -> f64 {
        1.0
    }
    #[inline(always)]
    fn contact(&self, _: usize, _: usize) -> f64 {
        1.0
    }
    #[inline(always)]
    fn max_diameter(&self) -> f64 {
        1.0
    }
    fn check(&self, _: usize) -> Result<(), String> {
        Ok(())
    }
}

/// Disks of one diameter whose masses differ from disk to disk: the kind
/// that exercises the mass path of the pair rule, the walls and the exact
/// momentum (and a model for kinds with per-disk data).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerDiskMass {
    /// The common diameter, in σ.
    pub diameter: f64,
    /// Mass of each disk, in current disk order.
    pub masses: Vec<f64>,
}

impl ParticleKind for PerDiskMass {
    #[inline(always)]
    fn radius(&self, _: usize) -> f64 {
        0.5 * self.diameter
    }
    #[inline(always)]
    fn mass(&self, i: usize) -> f64 {
        self.masses[i]
    }
    #[inline(always)]
    fn contact(&self, _: usize, _: usize) -> f64 {
        self.diameter
    }
    fn max_diameter(&self) -> f64 {
        self.diameter
    }
    fn check(&self, n: usize) -> Result<(), String> {
        if self.masses.len() != n {
            return Err(format!("{} masses for {n} disks", self.masses.len()));
        }
        if !(self.diameter > 0.0 && self.diameter.is_finite()) {
            return Err(format!("the diameter must be positive, not {}", self.diameter));
        }
        match self.masses.iter().find(|m| !(**m > 0.0 && m.is_finite())) {
            Some(m) => Err(format!("every mass must be positive, not {m}")),
            None => Ok(()),
        }
    }
    fn permute(&mut self, order: &[u32]) {
        self.masses = order.iter().map(|&old| self.masses[old as usize]).collect();
    }
}
