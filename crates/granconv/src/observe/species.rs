//! Per-species measurements of a mixture or of rough disks, fed from the
//! same samples as the fields (docs/MODEL.md, "Mixtures and rough disks"):
//! on the main grid each species' number density, area fraction and
//! temperature, and the rotational temperature; per window each species'
//! translational and rotational temperature and mean height, whose block
//! errors go into summary.json.
//!
//! Definitions (d = 2; in 3D d = 3 and the spin a 3-vector): the
//! temperature of species s in a cell is T_s = Σ_s m |v − u|² / (d N_s)
//! with u the mixture's (mass-weighted) velocity of the cell in that
//! window, so that Σ_s N_s T_s = N T; the rotational temperature is
//! T_rot = Σ I |ω|² / (f N), f the rotational degrees of freedom of one
//! particle (1 for a disk, 3 for a sphere; the mean spin is not
//! subtracted). The scalars are
//! kinetic: T_tr,s = Σ_s m v² / (2 N_s) over the whole box at each sample,
//! as summary.json's `temperature` is for the whole gas.

use super::grid::Grid;
use super::stats::block_mean_error;
use crate::engine::{Dim, ParticleKind, Simulation, SpinData};
use crate::observe::fields::Estimate;
use serde::{Deserialize, Serialize};

/// Per-cell sums of one species over the samples of a window.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Sums {
    count: Vec<f64>,
    mass: Vec<f64>,
    px: Vec<f64>,
    py: Vec<f64>,
    /// 3D: Σ m v_z (zeros in 2D).
    pz: Vec<f64>,
    /// Σ m v², every component.
    kinetic: Vec<f64>,
    /// Σ I ω².
    rotation: Vec<f64>,
    /// Σ d² (for the area fraction).
    d2: Vec<f64>,
}

impl Sums {
    fn new(cells: usize) -> Self {
        let z = vec![0.0; cells];
        Sums {
            count: z.clone(),
            mass: z.clone(),
            px: z.clone(),
            py: z.clone(),
            pz: z.clone(),
            kinetic: z.clone(),
            rotation: z.clone(),
            d2: z,
        }
    }
    fn clear(&mut self) {
        for v in [
            &mut self.count,
            &mut self.mass,
            &mut self.px,
            &mut self.py,
            &mut self.pz,
            &mut self.kinetic,
            &mut self.rotation,
            &mut self.d2,
        ] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}

/// Window accumulators of one species' scalars.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
struct Scalars {
    /// Σ over samples of Σ m v² / (2 N_s), Σ I ω² / N_s, Σ y / N_s.
    translational: f64,
    rotational: f64,
    height: f64,
    samples: u64,
}

/// One species' scalars of one window.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct SpeciesWindow {
    pub translational_temperature: f64,
    pub rotational_temperature: f64,
    pub mean_height: f64,
}

/// The per-species sampler (held by `FieldSampler` for kinds with
/// per-disk data).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpeciesSampler {
    grid: Grid,
    rough: bool,
    /// Disks per species.
    counts: Vec<usize>,
    window: Vec<Sums>,
    scalars: Vec<Scalars>,
    /// Whole-gas window accumulators: Σ m v² / 2N and Σ I ω² / N per sample.
    gas_translational: f64,
    gas_rotational: f64,
    gas_samples: u64,
    run_count: Vec<Vec<f64>>,
    run_d2: Vec<Vec<f64>>,
    run_thermal: Vec<Vec<f64>>,
    run_rotation: Vec<Vec<f64>>,
    /// 3D: the box's depth (None in 2D): densities per volume, T over three
    /// components.
    depth: Option<f64>,
    windows: Vec<Vec<SpeciesWindow>>,
    gas_windows: Vec<[f64; 2]>,
    samples: u64,
}

/// One species' fields over the run, on the main grid.
#[derive(Clone, Debug)]
pub struct SpeciesField {
    pub number_density: Vec<f64>,
    pub area_fraction: Vec<f64>,
    pub mean_count: Vec<f64>,
    /// NaN in a cell the species never visited.
    pub temperature: Vec<f64>,
    pub rotational_temperature: Vec<f64>,
}

/// One row of a species' horizontal averages (species-profiles.csv).
#[derive(Clone, Debug, Serialize)]
pub struct SpeciesProfileRow {
    pub species: String,
    pub height: f64,
    pub density: f64,
    pub area_fraction: f64,
    #[serde(rename = "T")]
    pub temperature: f64,
    #[serde(rename = "T_rot")]
    pub rotational_temperature: f64,
}

/// What the species sampler measured.
#[derive(Clone, Debug)]
pub struct SpeciesMeasurements {
    pub grid: Grid,
    pub counts: Vec<usize>,
    pub fields: Vec<SpeciesField>,
    /// Rotational temperature of all disks per cell (NaN: never visited;
    /// all NaN for smooth disks).
    pub rotational_temperature: Vec<f64>,
    pub translational_temperature: Vec<Estimate>,
    pub rotational_temperature_of: Vec<Estimate>,
    pub mean_height: Vec<Estimate>,
    /// The whole gas: Σ m v² / 2N and Σ I ω² / N.
    pub gas_translational_temperature: Estimate,
    pub gas_rotational_temperature: Estimate,
    pub windows: Vec<Vec<SpeciesWindow>>,
}

impl SpeciesSampler {
    pub fn new<K: ParticleKind, D: Dim>(sim: &Simulation<K, D>, grid: Grid) -> Self {
        let s = sim.kind().species_count();
        let mut counts = vec![0; s];
        for i in 0..sim.n() {
            counts[sim.kind().species(i)] += 1;
        }
        let cells = grid.cells();
        SpeciesSampler {
            grid,
            rough: sim.kind().roughness().is_some(),
            counts,
            window: (0..s).map(|_| Sums::new(cells)).collect(),
            scalars: vec![Scalars::default(); s],
            gas_translational: 0.0,
            gas_rotational: 0.0,
            gas_samples: 0,
            run_count: vec![vec![0.0; cells]; s],
            run_d2: vec![vec![0.0; cells]; s],
            run_thermal: vec![vec![0.0; cells]; s],
            run_rotation: vec![vec![0.0; cells]; s],
            depth: D::THREE.then(|| sim.depth()),
            windows: Vec::new(),
            gas_windows: Vec::new(),
            samples: 0,
        }
    }

    /// One sample at `time`.
    pub fn sample<K: ParticleKind, D: Dim>(&mut self, sim: &Simulation<K, D>, time: f64) {
        let s = self.counts.len();
        let mut kinetic = vec![0.0; s];
        let mut rotation = vec![0.0; s];
        let mut height = vec![0.0; s];
        let kind = sim.kind();
        let rotations = <D::Spin as SpinData>::ROTATIONS as f64;
        for i in 0..sim.n() {
            let st = sim.state_at(i, time);
            let (k, m, r) = (kind.species(i), kind.mass(i), kind.radius(i));
            let c = self.grid.cell_of(st.x, st.y);
            let mut e = m * (st.vx * st.vx + st.vy * st.vy);
            if D::THREE {
                let (_, vz) = sim.depth_at(i, time);
                e += m * vz * vz;
                self.window[k].pz[c] += m * vz;
            }
            // I |ω|² per rotational degree of freedom (1 for a disk, 3 for
            // a sphere; the division by 1 is exact)
            let rot = sim.spin(i).scaled_square(sim.moment_of_inertia(i)) / rotations;
            let sums = &mut self.window[k];
            sums.count[c] += 1.0;
            sums.mass[c] += m;
            sums.px[c] += m * st.vx;
            sums.py[c] += m * st.vy;
            sums.kinetic[c] += e;
            sums.rotation[c] += rot;
            // d² (2D) or d³ (3D), for the packing fraction
            sums.d2[c] += if D::THREE { 8.0 * r * r * r } else { 4.0 * r * r };
            kinetic[k] += e;
            rotation[k] += rot;
            height[k] += st.y;
        }
        let n = sim.n() as f64;
        let dof = self.dof();
        self.gas_translational += kinetic.iter().sum::<f64>() / (dof * n);
        self.gas_rotational += rotation.iter().sum::<f64>() / n;
        self.gas_samples += 1;
        for k in 0..s {
            let ns = self.counts[k].max(1) as f64;
            let a = &mut self.scalars[k];
            a.translational += kinetic[k] / (dof * ns);
            a.rotational += rotation[k] / ns;
            a.height += height[k] / ns;
            a.samples += 1;
        }
        self.samples += 1;
    }

    /// Degrees of freedom of a particle's translation (2 or 3).
    fn dof(&self) -> f64 {
        if self.depth.is_some() { 3.0 } else { 2.0 }
    }

    /// Closes a window; `ux`, `uy`, `uz`: the mixture's velocity of each
    /// cell in it (`uz` empty in 2D).
    pub fn end_window(&mut self, ux: &[f64], uy: &[f64], uz: &[f64]) {
        let mut row = Vec::with_capacity(self.counts.len());
        for (k, sums) in self.window.iter().enumerate() {
            for c in 0..self.grid.cells() {
                // Σ m |v − u|² = Σ m v² − 2 u·Σ m v + |u|² Σ m
                let thermal = if uz.is_empty() {
                    sums.kinetic[c] - 2.0 * (ux[c] * sums.px[c] + uy[c] * sums.py[c])
                        + (ux[c] * ux[c] + uy[c] * uy[c]) * sums.mass[c]
                } else {
                    sums.kinetic[c] - 2.0 * (ux[c] * sums.px[c] + uy[c] * sums.py[c] + uz[c] * sums.pz[c])
                        + (ux[c] * ux[c] + uy[c] * uy[c] + uz[c] * uz[c]) * sums.mass[c]
                };
                self.run_thermal[k][c] += thermal.max(0.0);
                self.run_count[k][c] += sums.count[c];
                self.run_d2[k][c] += sums.d2[c];
                self.run_rotation[k][c] += sums.rotation[c];
            }
            let a = self.scalars[k];
            let samples = a.samples.max(1) as f64;
            row.push(SpeciesWindow {
                translational_temperature: a.translational / samples,
                rotational_temperature: a.rotational / samples,
                mean_height: a.height / samples,
            });
        }
        let g = self.gas_samples.max(1) as f64;
        self.gas_windows.push([self.gas_translational / g, self.gas_rotational / g]);
        self.windows.push(row);
        self.window.iter_mut().for_each(Sums::clear);
        self.scalars.iter_mut().for_each(|a| *a = Scalars::default());
        self.gas_translational = 0.0;
        self.gas_rotational = 0.0;
        self.gas_samples = 0;
    }

    pub fn finish(&self) -> SpeciesMeasurements {
        let samples = self.samples.max(1) as f64;
        // a cell's area (2D) or volume (3D)
        let area = self.grid.dx() * self.grid.dy() * self.depth.unwrap_or(1.0);
        let shape = if self.depth.is_some() { std::f64::consts::PI / 6.0 } else { std::f64::consts::PI / 4.0 };
        let per_count = |sum: &[f64], count: &[f64], factor: f64| -> Vec<f64> {
            sum.iter().zip(count).map(|(s, &n)| if n > 0.0 { factor * s / n } else { f64::NAN }).collect()
        };
        let fields = (0..self.counts.len())
            .map(|k| {
                let mean_count: Vec<f64> = self.run_count[k].iter().map(|n| n / samples).collect();
                SpeciesField {
                    number_density: mean_count.iter().map(|n| n / area).collect(),
                    area_fraction: self.run_d2[k].iter().map(|d2| d2 / samples * shape / area).collect(),
                    temperature: per_count(&self.run_thermal[k], &self.run_count[k], 1.0 / self.dof()),
                    rotational_temperature: if self.rough {
                        per_count(&self.run_rotation[k], &self.run_count[k], 1.0)
                    } else {
                        vec![f64::NAN; self.grid.cells()]
                    },
                    mean_count,
                }
            })
            .collect();
        let cells = self.grid.cells();
        let total = |v: &[Vec<f64>]| -> Vec<f64> { (0..cells).map(|c| v.iter().map(|s| s[c]).sum()).collect() };
        let rotational_temperature = if self.rough {
            per_count(&total(&self.run_rotation), &total(&self.run_count), 1.0)
        } else {
            vec![f64::NAN; cells]
        };
        let series = |k: usize, f: fn(&SpeciesWindow) -> f64| -> Estimate {
            let v: Vec<f64> = self.windows.iter().map(|w| f(&w[k])).collect();
            let (mean, err) = block_mean_error(&v);
            Estimate { mean, err }
        };
        let s = self.counts.len();
        let gas = |k: usize| {
            let v: Vec<f64> = self.gas_windows.iter().map(|w| w[k]).collect();
            let (mean, err) = block_mean_error(&v);
            Estimate { mean, err }
        };
        SpeciesMeasurements {
            grid: self.grid,
            counts: self.counts.clone(),
            fields,
            rotational_temperature,
            translational_temperature: (0..s).map(|k| series(k, |w| w.translational_temperature)).collect(),
            rotational_temperature_of: (0..s).map(|k| series(k, |w| w.rotational_temperature)).collect(),
            mean_height: (0..s).map(|k| series(k, |w| w.mean_height)).collect(),
            gas_translational_temperature: gas(0),
            gas_rotational_temperature: gas(1),
            windows: self.windows.clone(),
        }
    }
}

impl SpeciesMeasurements {
    /// Row averages of each species versus height: densities over the
    /// row, temperatures weighted by the species' counts.
    pub fn profiles(&self, names: &[String]) -> Vec<SpeciesProfileRow> {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let mut rows = Vec::new();
        for (k, f) in self.fields.iter().enumerate() {
            for j in 0..ny {
                let cells = j * nx..(j + 1) * nx;
                let n: f64 = cells.clone().map(|c| f.mean_count[c]).sum();
                let weighted = |v: &[f64]| -> f64 {
                    if n > 0.0 {
                        cells.clone().filter(|&c| f.mean_count[c] > 0.0).map(|c| v[c] * f.mean_count[c]).sum::<f64>()
                            / n
                    } else {
                        f64::NAN
                    }
                };
                rows.push(SpeciesProfileRow {
                    species: names.get(k).cloned().unwrap_or_else(|| k.to_string()),
                    height: (j as f64 + 0.5) * self.grid.dy(),
                    density: cells.clone().map(|c| f.number_density[c]).sum::<f64>() / nx as f64,
                    area_fraction: cells.clone().map(|c| f.area_fraction[c]).sum::<f64>() / nx as f64,
                    temperature: weighted(&f.temperature),
                    rotational_temperature: weighted(&f.rotational_temperature),
                });
            }
        }
        rows
    }
}
