//! Boundaries (docs/MODEL.md, "Walls"): the wall kinds of the bottom
//! and the top, each owning its prediction (when a disk on its parabola
//! reaches it) and its rule (the new normal velocity, and whether energy is
//! exchanged), and the lateral boundary condition.
//!
//! The bottom wall sits at y = 0 and the top at y = L, so a disk's centre
//! meets them one radius away; elastic side walls likewise at x = R and
//! W − R. Periodic sides are a boundary condition, not a wall: x wraps with
//! period W and nothing is ever hit.
//!
//! Adding a wall kind: one variant of [`HorizontalWall`], its root in
//! [`HorizontalWall::time_to_hit`], where a disk touches it in
//! [`HorizontalWall::contact_height`], its rule in [`HorizontalWall::rule`]
//! (and [`HorizontalWall::exchanges_energy`]); the event loop needs no
//! change. The vibrating plate ([`crate::plate`]) is the worked example of
//! a moving wall.

use crate::flight::{time_to_fall, time_to_rise};
use crate::plate::Plate;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// What the bottom or the top wall does to a disk that reaches it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HorizontalWall {
    /// Shear-free thermalizing wall: a new normal velocity from the
    /// flux-weighted Maxwellian at the wall temperature, the tangential
    /// velocity unchanged.
    Thermal,
    /// Specular reflection: the normal velocity is reversed.
    Elastic,
    /// A vibrating plate (bottom only): elastic, or with the plate's
    /// restitution, in the plate's frame.
    Vibrating(Plate),
}

/// Which side of the box a horizontal wall is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// y = 0; disks reach it falling.
    Bottom,
    /// y = L; disks reach it rising.
    Top,
}

impl HorizontalWall {
    /// When a disk of radius `radius` whose centre is at height `y` with
    /// vertical velocity `vy` under gravity `g`, at time `now`, touches the
    /// wall, whose surface is at `surface` (0 for the bottom, L for the top):
    /// `(s, true)` with s the time from now, +inf when it never does. A
    /// moving wall may instead answer `(s, false)`: nothing happens before
    /// s, look again then; it need not search past `horizon` (a time by
    /// which the disk has another event). Static walls: the
    /// cancellation-free roots of the parabola ([`crate::flight`]).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn time_to_hit(
        &self,
        side: Side,
        surface: f64,
        radius: f64,
        y: f64,
        vy: f64,
        g: f64,
        now: f64,
        horizon: f64,
    ) -> (f64, bool) {
        match (self, side) {
            (HorizontalWall::Thermal | HorizontalWall::Elastic, Side::Bottom) => {
                (time_to_fall(y - (surface + radius), vy, g), true)
            }
            (HorizontalWall::Thermal | HorizontalWall::Elastic, Side::Top) => {
                (time_to_rise(surface - radius - y, vy, g), true)
            }
            (HorizontalWall::Vibrating(plate), _) => plate.time_to_hit(radius, y, vy, g, now, horizon),
        }
    }

    /// The height of a disk's centre touching the wall at time `now` (the
    /// disk, at height `y`, is there up to round-off).
    #[inline(always)]
    pub fn contact_height(&self, side: Side, surface: f64, radius: f64, y: f64, now: f64) -> f64 {
        match (self, side) {
            (HorizontalWall::Vibrating(plate), _) => plate.contact_height(now, radius, y),
            (_, Side::Bottom) => surface + radius,
            (_, Side::Top) => surface - radius,
        }
    }

    /// The new vertical velocity of a disk arriving with `vy` (pointing into
    /// the wall) at time `now`, for a disk of temperature scale
    /// `temperature / mass`.
    #[inline(always)]
    pub fn rule<R: rand::Rng>(&self, side: Side, vy: f64, temperature_per_mass: f64, now: f64, rng: &mut R) -> f64 {
        match self {
            HorizontalWall::Elastic => -vy,
            HorizontalWall::Thermal => {
                let v = thermal_normal_speed(temperature_per_mass, rng);
                if side == Side::Bottom { v } else { -v }
            }
            HorizontalWall::Vibrating(plate) => plate.rule(vy, now),
        }
    }

    /// Whether the wall gives or takes energy (booked in the ledger).
    #[inline(always)]
    pub fn exchanges_energy(&self) -> bool {
        match self {
            HorizontalWall::Thermal | HorizontalWall::Vibrating(_) => true,
            HorizontalWall::Elastic => false,
        }
    }

    /// How high above its surface the wall reaches into the box (a moving
    /// plate's stroke; 0 for static walls): where disks may start.
    pub fn reach(&self) -> f64 {
        match self {
            HorizontalWall::Vibrating(plate) => plate.reach(),
            _ => 0.0,
        }
    }

    /// The height of the wall's surface above its rest position at time t.
    pub fn displacement(&self, t: f64) -> f64 {
        match self {
            HorizontalWall::Vibrating(plate) => plate.position(t),
            _ => 0.0,
        }
    }

    /// The config's name of the kind.
    pub fn name(&self) -> &'static str {
        match self {
            HorizontalWall::Thermal => "thermal",
            HorizontalWall::Elastic => "elastic",
            HorizontalWall::Vibrating(_) => "vibrating",
        }
    }
}

/// What the lateral boundaries are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SideWalls {
    /// Specular walls at x = 0 and x = W.
    Elastic,
    /// A periodic boundary condition in x (a channel).
    Periodic,
}

/// The names the config uses (`thermal`, `elastic`, `vibrating`, `periodic`).
impl std::fmt::Display for HorizontalWall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for SideWalls {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SideWalls::Elastic => "elastic",
            SideWalls::Periodic => "periodic",
        })
    }
}

/// Which wall a disk hit (what observers are told).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wall {
    Bottom,
    Top,
    Left,
    Right,
    /// The depth walls of a 3D box, at z = 0 and z = D.
    Front,
    Back,
}

/// Normal speed leaving a thermal wall at temperature `temperature` (per
/// unit mass: T/m), drawn from the flux-weighted Maxwellian
/// P(v) = (v/T) exp(-v²/2T): v = sqrt(-2 T ln U) with U uniform in (0, 1]. Sampling a half-Gaussian
/// instead is the classic bug: an elastic gas then settles at T/2.
#[inline]
pub fn thermal_normal_speed<R: rand::Rng>(temperature: f64, rng: &mut R) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    (-2.0 * temperature * u.ln()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn wall_names_are_spelled_as_the_config_spells_them() {
        for w in [SideWalls::Elastic, SideWalls::Periodic] {
            assert_eq!(serde_json::to_string(&w).unwrap(), format!("\"{w}\""));
        }
    }

    #[test]
    fn thermal_speeds_have_the_flux_weighted_moments() {
        // flux-weighted Maxwellian at T: <v²> = 2T, <v> = sqrt(πT/2)
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let t = 1.7;
        let n = 200_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let v = thermal_normal_speed(t, &mut rng);
            assert!(v >= 0.0);
            s1 += v;
            s2 += v * v;
        }
        let (m1, m2) = (s1 / n as f64, s2 / n as f64);
        assert!((m2 - 2.0 * t).abs() < 0.02 * 2.0 * t, "{m2}");
        assert!((m1 - (std::f64::consts::PI * t / 2.0).sqrt()).abs() < 0.01, "{m1}");
    }
}
