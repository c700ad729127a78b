//! The species of a mixture and the roughness of the disks, from the
//! config to the engine's [`Mixture`] (docs/MODEL.md, "Mixtures and rough
//! disks").
//!
//! Everything here is deterministic from the config: each species gets
//! N_s = N x_s disks (largest remainders, so that Σ N_s = N), a species with
//! a `diameter_range` gets its diameters spread evenly over the range
//! (d_k = a + (b − a)(k + ½)/N_s), so that the box's area and hence its
//! size follow from the config alone, and the species are dealt to the disk
//! numbers by a fixed shuffle (the same for every seed, so that a run
//! started from another's state keeps every disk's size; the initial
//! positions, drawn from `run.seed`, make the species' places random; the
//! engine's random numbers are untouched).

use crate::engine::{Grain, Mixture, Roughness, WallSpin};
use crate::io::config::{Config, ConfigError, SpinAtWalls};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;

/// One species, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Species {
    pub name: String,
    /// Number fraction, normalised.
    pub fraction: f64,
    pub count: usize,
    /// Smallest and largest diameter (equal for one size).
    pub diameter: [f64; 2],
    /// The mass of every disk of the species, or None: d² per disk (d³
    /// per sphere).
    pub mass: Option<f64>,
    /// The dimension (2 or 3), the power of d in a grain's default mass.
    pub dimensions: i32,
}

impl Species {
    /// The diameters of its disks.
    pub fn diameters(&self) -> Vec<f64> {
        let [a, b] = self.diameter;
        (0..self.count).map(|k| if a == b { a } else { a + (b - a) * (k as f64 + 0.5) / self.count as f64 }).collect()
    }
    fn mass_of(&self, d: f64) -> f64 {
        self.mass.unwrap_or(d.powi(self.dimensions))
    }
    /// Mean diameter and mean mass of its disks.
    pub fn mean_diameter(&self) -> f64 {
        let d = self.diameters();
        d.iter().sum::<f64>() / d.len().max(1) as f64
    }
    pub fn mean_mass(&self) -> f64 {
        let d = self.diameters();
        d.iter().map(|&d| self.mass_of(d)).sum::<f64>() / d.len().max(1) as f64
    }
}

/// The species of a config, with their counts.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub species: Vec<Species>,
    pub roughness: Option<Roughness>,
    /// Restitution per species pair (row-major, NaN: the global one), when
    /// any pair is given.
    pub pair_restitution: Option<Vec<f64>>,
}

impl Table {
    /// The table of a config, or None for the monodisperse smooth system
    /// (no `[[species]]`, β = −1), which runs on the zero-sized kind.
    pub fn of(config: &Config) -> Option<Table> {
        let c = &config.collisions;
        if config.species.is_empty() && !c.rough() {
            return None;
        }
        let n = config.system.n.max(0) as usize;
        let given: Vec<(String, f64, [f64; 2], Option<f64>)> = if config.species.is_empty() {
            vec![(if config.system.three_d() { "spheres" } else { "disks" }.to_string(), 1.0, [1.0, 1.0], None)]
        } else {
            config
                .species
                .iter()
                .map(|s| {
                    let d = s.diameter_range.unwrap_or([s.diameter.unwrap_or(1.0); 2]);
                    (s.name.clone(), s.fraction, d, s.mass)
                })
                .collect()
        };
        let total: f64 = given.iter().map(|g| g.1).sum();
        let fractions: Vec<f64> =
            given.iter().map(|g| if total > 0.0 && total.is_finite() { g.1 / total } else { 0.0 }).collect();
        let counts = largest_remainders(n, &fractions);
        let species = given
            .into_iter()
            .zip(fractions.iter().zip(counts))
            .map(|((name, _, diameter, mass), (&fraction, count))| Species {
                name,
                fraction,
                count,
                diameter,
                mass,
                dimensions: if config.system.three_d() { 3 } else { 2 },
            })
            .collect::<Vec<_>>();
        let roughness = c.rough().then(|| Roughness {
            tangential: c.tangential(),
            inertia: config.inertia(),
            wall_spin: match c.spin_at_walls.unwrap_or_default() {
                SpinAtWalls::Keep => WallSpin::Keep,
                SpinAtWalls::Thermal => WallSpin::Thermal,
            },
        });
        let s = species.len();
        let pair_restitution = (!c.pair_restitution.is_empty()).then(|| {
            let mut t = vec![f64::NAN; s * s];
            for p in &c.pair_restitution {
                let index = |name: &str| species.iter().position(|x| x.name == name);
                if let (Some(a), Some(b)) = (index(&p.species[0]), index(&p.species[1])) {
                    t[a * s + b] = p.restitution;
                    t[b * s + a] = p.restitution;
                }
            }
            t
        });
        Some(Table { species, roughness, pair_restitution })
    }

    /// Σ π d² / 4 over every disk.
    pub fn disk_area(&self) -> f64 {
        self.sum_of(|d| std::f64::consts::PI * d * d / 4.0)
    }

    /// Σ π d³ / 6 over every sphere.
    pub fn particle_volume(&self) -> f64 {
        self.sum_of(|d| std::f64::consts::PI * d * d * d / 6.0)
    }

    /// Σ f(d) over every particle; one size is N f(d) in one product (for
    /// N unit disks the very number of the monodisperse box).
    fn sum_of(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.species
            .iter()
            .map(|s| {
                let [a, b] = s.diameter;
                if a == b { s.count as f64 * f(a) } else { s.diameters().into_iter().map(&f).sum() }
            })
            .sum()
    }

    pub fn max_diameter(&self) -> f64 {
        self.species.iter().filter(|s| s.count > 0).map(|s| s.diameter[1]).fold(0.0, f64::max)
    }

    /// The species' names, in config order.
    pub fn names(&self) -> Vec<String> {
        self.species.iter().map(|s| s.name.clone()).collect()
    }

    /// The engine's kind: disk k's size, mass and species, the species
    /// dealt to the disk numbers by a fixed shuffle.
    pub fn mixture(&self) -> Mixture {
        let mut grains: Vec<Grain> = self
            .species
            .iter()
            .enumerate()
            .flat_map(|(k, s)| s.diameters().into_iter().map(move |d| Grain::new(d, s.mass_of(d), k)))
            .collect();
        // Fisher–Yates from a stream of its own
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5bec_1e55_0f5e_ed00);
        for k in (1..grains.len()).rev() {
            let j = rand::RngExt::random_range(&mut rng, 0..=k);
            grains.swap(k, j);
        }
        Mixture {
            grains,
            species: self.species.len(),
            pair_restitution: self.pair_restitution.clone(),
            roughness: self.roughness,
        }
    }
}

/// N split by fractions: floor(N x_s), the rest one each to the largest
/// remainders (ties to the first species).
fn largest_remainders(n: usize, fractions: &[f64]) -> Vec<usize> {
    let exact: Vec<f64> = fractions.iter().map(|x| x * n as f64).collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| e.floor() as usize).collect();
    let left = n.saturating_sub(counts.iter().sum());
    let mut order: Vec<usize> = (0..fractions.len()).collect();
    order.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())).then(a.cmp(&b)));
    for &k in order.iter().take(left) {
        counts[k] += 1;
    }
    counts
}

/// The species' and roughness keys, each in its range; the first problem
/// names its key.
pub fn validate(config: &Config) -> Result<(), ConfigError> {
    let bad = |key: String, message: String| Err(ConfigError { origin: String::new(), key, message });
    let c = &config.collisions;
    if let Some(beta) = c.tangential
        && !(-1.0..=1.0).contains(&beta)
    {
        return bad("collisions.tangential".into(), format!("must be in [-1, 1] (got {beta})"));
    }
    if let Some(kappa) = c.inertia
        && !(kappa > 0.0 && kappa <= 1.0)
    {
        return bad(
            "collisions.inertia".into(),
            format!("must be in (0, 1]: I/(mR²) of a disk is 1/2 uniform, 1 for a ring (got {kappa})"),
        );
    }
    if !c.rough() {
        if c.inertia.is_some() {
            return bad("collisions.inertia".into(), "applies to rough disks: set collisions.tangential > -1".into());
        }
        if c.spin_at_walls.is_some() {
            return bad(
                "collisions.spin_at_walls".into(),
                "applies to rough disks: set collisions.tangential > -1".into(),
            );
        }
    }
    let mut names: Vec<&str> = Vec::new();
    for (k, s) in config.species.iter().enumerate() {
        let key = |field: &str| format!("species[{k}].{field}");
        if s.name.is_empty() || !s.name.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-') {
            return bad(key("name"), format!("must be letters, digits, `_` or `-` (got {:?})", s.name));
        }
        if names.contains(&s.name.as_str()) {
            return bad(key("name"), format!("{:?} names two species", s.name));
        }
        names.push(&s.name);
        if !(s.fraction >= 0.0 && s.fraction.is_finite()) {
            return bad(key("fraction"), format!("must be a non-negative number (got {})", s.fraction));
        }
        match (s.diameter, s.diameter_range) {
            (Some(_), Some(_)) => {
                return bad(key("diameter_range"), "give diameter or diameter_range, not both".into());
            }
            (Some(d), None) if !(d > 0.0 && d.is_finite()) => {
                return bad(key("diameter"), format!("must be positive (got {d})"));
            }
            (None, Some([a, b])) if !(a > 0.0 && a.is_finite() && b.is_finite() && b >= a) => {
                return bad(key("diameter_range"), format!("must be [min, max] with 0 < min ≤ max (got [{a}, {b}])"));
            }
            _ => {}
        }
        if let Some(m) = s.mass
            && !(m > 0.0 && m.is_finite())
        {
            return bad(key("mass"), format!("must be positive (got {m})"));
        }
    }
    if !config.species.is_empty() {
        let total: f64 = config.species.iter().map(|s| s.fraction).sum();
        if total.is_nan() || total <= 0.0 {
            return bad("species[0].fraction".into(), "the species' fractions must sum to a positive number".into());
        }
        let table = Table::of(config).expect("species given");
        if let Some(k) = table.species.iter().position(|s| s.count == 0 && s.fraction > 0.0) {
            return bad(
                format!("species[{k}].fraction"),
                format!(
                    "gives no disk of {} (N x = {:.3}): raise system.n or the fraction",
                    config.system.n,
                    table.species[k].fraction * config.system.n as f64
                ),
            );
        }
    }
    for (k, p) in c.pair_restitution.iter().enumerate() {
        let key = |field: &str| format!("collisions.pair_restitution[{k}].{field}");
        for name in &p.species {
            if !names.contains(&name.as_str()) {
                return bad(key("species"), format!("{name:?} is not a species (the species are {:?})", names));
            }
        }
        if !(p.restitution > 0.0 && p.restitution <= 1.0) {
            return bad(key("restitution"), format!("must be in (0, 1] (got {})", p.restitution));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_sum_to_n_and_follow_the_fractions() {
        assert_eq!(largest_remainders(10, &[0.25, 0.25, 0.5]), vec![3, 2, 5]);
        assert_eq!(largest_remainders(2300, &[0.9, 0.1]), vec![2070, 230]);
        assert_eq!(largest_remainders(7, &[1.0 / 3.0; 3]).iter().sum::<usize>(), 7);
    }

    #[test]
    fn a_range_spreads_the_diameters_evenly_and_the_box_holds_their_area() {
        let config = Config::from_toml(
            "[system]\nn = 1000\narea_fraction = 0.2\n[[species]]\nname = \"poly\"\ndiameter_range = [0.8, 1.2]\n",
            "c.toml",
            &[],
        )
        .unwrap();
        let t = Table::of(&config).unwrap();
        let d = t.species[0].diameters();
        assert_eq!(d.len(), 1000);
        assert!((d[0] - 0.8002).abs() < 1e-12 && (d[999] - 1.1998).abs() < 1e-12);
        // ⟨d²⟩ of the even spread: (a² + ab + b²)/3 up to 1/N²
        let area = t.disk_area();
        assert!((area / (1000.0 * std::f64::consts::PI / 4.0) - (0.64 + 0.96 + 1.44) / 3.0).abs() < 1e-6);
        assert!((area / (config.width() * config.height()) - 0.2).abs() < 1e-12);
        // masses d²: the mixture's mass is the area's
        let m = t.mixture();
        let total: f64 = m.grains.iter().map(|g| g.mass).sum();
        assert!((total - area * 4.0 / std::f64::consts::PI).abs() < 1e-9);
    }
}
