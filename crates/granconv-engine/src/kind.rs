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
    /// Normal restitution of the pair (i, j), given the global one (a
    /// per-species-pair table may override it).
    #[inline(always)]
    fn restitution(&self, i: usize, j: usize, global: f64) -> f64 {
        let _ = (i, j);
        global
    }
    /// The tangential rule of rough disks, or None for smooth disks (no
    /// spins, no tangential impulse: the branch folds away).
    #[inline(always)]
    fn roughness(&self) -> Option<Roughness> {
        None
    }
    /// Species index of disk i (0 for one species).
    #[inline(always)]
    fn species(&self, i: usize) -> usize {
        let _ = i;
        0
    }
    /// Number of species.
    #[inline(always)]
    fn species_count(&self) -> usize {
        1
    }
}

/// What a thermal wall does to a rough disk's spin.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallSpin {
    /// The wall is shear-free: it exerts no tangential force, so no torque,
    /// and the spin is kept (the default; the base feeds rotation only
    /// through the pair collisions).
    #[default]
    Keep,
    /// The spin is drawn anew from the Gaussian at the wall temperature,
    /// ω ~ N(0, T/I) (a wall that thermalises every degree of freedom).
    Thermal,
}

/// The rough-disk rule (docs/MODEL.md, "Rough disks"): the tangential
/// velocity of the contact points g_t becomes −β g_t; I = κ m R².
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Roughness {
    /// β in [−1, 1]: −1 smooth, 0 sticking, +1 perfectly rough.
    pub tangential: f64,
    /// κ = I / (m R²) in (0, 1]; 1/2 for a uniform disk.
    pub inertia: f64,
    /// The thermal walls' rule for the spin.
    pub wall_spin: WallSpin,
}

impl Roughness {
    /// Checks β and κ.
    pub fn check(&self) -> Result<(), String> {
        if !(-1.0..=1.0).contains(&self.tangential) {
            return Err(format!("the tangential restitution must be in [-1, 1], not {}", self.tangential));
        }
        if !(self.inertia > 0.0 && self.inertia <= 1.0) {
            return Err(format!("the inertia I/(mR²) must be in (0, 1], not {}", self.inertia));
        }
        Ok(())
    }
}

/// One disk's size and mass in a [`Mixture`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grain {
    pub radius: f64,
    pub mass: f64,
    pub inverse_mass: f64,
    pub species: u32,
}

impl Grain {
    pub fn new(diameter: f64, mass: f64, species: usize) -> Self {
        Grain { radius: 0.5 * diameter, mass, inverse_mass: 1.0 / mass, species: species as u32 }
    }
}

/// Disks of several species, each disk with its own diameter and mass
/// (a species may have a distribution of sizes), optionally rough, with an
/// optional restitution per species pair. One species of unit smooth disks
/// gives [`Monodisperse`]'s trajectory bit for bit (tested).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mixture {
    /// Per disk, in current disk order.
    pub grains: Vec<Grain>,
    /// Number of species (every `Grain::species` is below it).
    pub species: usize,
    /// Restitution per species pair, row-major `species × species`,
    /// symmetric, NaN where the global one applies; None: the global one
    /// for every pair.
    pub pair_restitution: Option<Vec<f64>>,
    pub roughness: Option<Roughness>,
}

impl ParticleKind for Mixture {
    #[inline(always)]
    fn radius(&self, i: usize) -> f64 {
        self.grains[i].radius
    }
    #[inline(always)]
    fn mass(&self, i: usize) -> f64 {
        self.grains[i].mass
    }
    #[inline(always)]
    fn inverse_mass(&self, i: usize) -> f64 {
        self.grains[i].inverse_mass
    }
    #[inline(always)]
    fn contact(&self, i: usize, j: usize) -> f64 {
        self.grains[i].radius + self.grains[j].radius
    }
    fn max_diameter(&self) -> f64 {
        self.grains.iter().map(|g| 2.0 * g.radius).fold(0.0, f64::max)
    }
    fn check(&self, n: usize) -> Result<(), String> {
        if self.grains.len() != n {
            return Err(format!("{} grains for {n} disks", self.grains.len()));
        }
        for g in &self.grains {
            if !(g.radius > 0.0 && g.radius.is_finite()) {
                return Err(format!("every diameter must be positive, not {}", 2.0 * g.radius));
            }
            if !(g.mass > 0.0 && g.mass.is_finite()) {
                return Err(format!("every mass must be positive, not {}", g.mass));
            }
            if g.species as usize >= self.species {
                return Err(format!("species {} of {} species", g.species, self.species));
            }
        }
        if let Some(t) = &self.pair_restitution {
            if t.len() != self.species * self.species {
                return Err(format!("{} pair restitutions for {} species", t.len(), self.species));
            }
            if let Some(r) = t.iter().find(|r| !(r.is_nan() || (0.0..=1.0).contains(*r))) {
                return Err(format!("every pair restitution must be in [0, 1], not {r}"));
            }
        }
        match &self.roughness {
            Some(r) => r.check(),
            None => Ok(()),
        }
    }
    fn permute(&mut self, order: &[u32]) {
        self.grains = order.iter().map(|&old| self.grains[old as usize]).collect();
    }
    #[inline(always)]
    fn restitution(&self, i: usize, j: usize, global: f64) -> f64 {
        match &self.pair_restitution {
            None => global,
            Some(t) => {
                let r = t[self.grains[i].species as usize * self.species + self.grains[j].species as usize];
                if r.is_nan() { global } else { r }
            }
        }
    }
    #[inline(always)]
    fn roughness(&self) -> Option<Roughness> {
        self.roughness
    }
    #[inline(always)]
    fn species(&self, i: usize) -> usize {
        self.grains[i].species as usize
    }
    #[inline(always)]
    fn species_count(&self) -> usize {
        self.species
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
