//! Running totals of what happened in a run, the energy ledger among them:
//! E(t) − E(0) = injected − dissipated, to round-off.

use serde::{Deserialize, Serialize};

/// Running totals of what happened, the energy ledger among them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    pub pair_collisions: u64,
    pub wall_collisions: u64,
    /// All events popped from the calendar, stale and shell rebuilds included.
    pub events: u64,
    pub stale_events: u64,
    pub shell_rebuilds: u64,
    /// Energy that entered through the bottom / top wall.
    pub injected_bottom: CompensatedSum,
    pub injected_top: CompensatedSum,
    /// Energy lost in inelastic pair collisions.
    pub dissipated: CompensatedSum,
    /// Vertical momentum given to the disks by the bottom wall and taken by
    /// the top wall, and horizontal momentum taken by the side walls (their
    /// time rates are the forces, i.e. the pressures times the wall lengths).
    pub impulse_bottom: f64,
    pub impulse_top: f64,
    pub impulse_sides: f64,
    /// Collisions made elastic by the TC model.
    pub tc_elastic_collisions: u64,
}

impl Counters {
    pub fn injected(&self) -> f64 {
        self.injected_bottom.value() + self.injected_top.value()
    }
}

/// A running sum with Neumaier's compensation: 10⁹ small terms add up to
/// within a few ulps of the exact sum, instead of drifting by ~sqrt(10⁹)
/// ulps of the total, so the energy ledger stays closed over long runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompensatedSum {
    sum: f64,
    compensation: f64,
}

impl CompensatedSum {
    #[inline(always)]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        self.compensation += if self.sum.abs() >= x.abs() { (self.sum - t) + x } else { (x - t) + self.sum };
        self.sum = t;
    }
    pub fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}
