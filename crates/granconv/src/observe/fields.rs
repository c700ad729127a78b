//! Hydrodynamic fields on grids of cells, sampled at uniform times and
//! averaged over windows (docs/MODEL.md, "Fields" and "Scalar observables").
//!
//! Each sample adds every disk's velocity to its cell: count, Σv, Σv². At the
//! end of a window (a whole number of cycles of collisions per particle) the
//! window's fields follow: u = Σv / Σcount (mass-weighted), and the granular
//! temperature T = ½ <|v - u|²> with u that window's mean velocity of the
//! cell, so that a roll drifting between windows does not count as heat.
//! Over the run, the fields are the count-weighted averages of the windows.
//!
//! Three grids are kept: the main one for the fields and Δ, a coarse one for
//! the circulation Φ, and one for the correlation C_tot.

use super::circulation::circulation;
use super::correlation::correlation;
use super::grid::Grid;
use super::rolls::RollSeries;
use super::species::SpeciesSampler;
use super::stats::block_mean_error;
use super::volume::{VolumeField, VolumeSums};
use crate::engine::{Counters, Dim, Observer, ParticleKind, Simulation};
use serde::{Deserialize, Serialize};

/// One cell's sums: the count, Σ v and Σ v² (Σ m v, Σ m v² for a
/// mixture), side by side so that a sample's disk updates one run of 40
/// bytes.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    count: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    syy: f64,
}

/// Per-cell sums over samples. One species of unit disks sums v and v²;
/// a mixture (`weighted`) sums m v and m v², and the masses and d² of the
/// disks (`mass`, `d2`; empty for unit disks, whose masses and d² are
/// their counts). Saved (in checkpoints) as one array per sum.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "CellSumsSaved", into = "CellSumsSaved")]
struct CellSums {
    cells: Vec<Sums>,
    mass: Vec<f64>,
    d2: Vec<f64>,
}

/// [`CellSums`] as saved: one array per sum.
#[derive(Serialize, Deserialize)]
struct CellSumsSaved {
    count: Vec<f64>,
    sx: Vec<f64>,
    sy: Vec<f64>,
    sxx: Vec<f64>,
    syy: Vec<f64>,
    mass: Vec<f64>,
    d2: Vec<f64>,
}

impl From<CellSums> for CellSumsSaved {
    fn from(c: CellSums) -> Self {
        let column = |f: fn(&Sums) -> f64| c.cells.iter().map(f).collect();
        CellSumsSaved {
            count: column(|s| s.count),
            sx: column(|s| s.sx),
            sy: column(|s| s.sy),
            sxx: column(|s| s.sxx),
            syy: column(|s| s.syy),
            mass: c.mass,
            d2: c.d2,
        }
    }
}

impl From<CellSumsSaved> for CellSums {
    fn from(c: CellSumsSaved) -> Self {
        let at = |v: &[f64], k: usize| v.get(k).copied().unwrap_or(0.0);
        let cells = (0..c.count.len())
            .map(|k| Sums {
                count: c.count[k],
                sx: at(&c.sx, k),
                sy: at(&c.sy, k),
                sxx: at(&c.sxx, k),
                syy: at(&c.syy, k),
            })
            .collect();
        CellSums { cells, mass: c.mass, d2: c.d2 }
    }
}

impl CellSums {
    fn new(cells: usize, weighted: bool) -> Self {
        let extra = if weighted { cells } else { 0 };
        CellSums { cells: vec![Sums::default(); cells], mass: vec![0.0; extra], d2: vec![0.0; extra] }
    }
    #[inline(always)]
    fn add(&mut self, c: usize, vx: f64, vy: f64) {
        let s = &mut self.cells[c];
        s.count += 1.0;
        s.sx += vx;
        s.sy += vy;
        s.sxx += vx * vx;
        s.syy += vy * vy;
    }
    /// The sums a mean velocity needs (count and Σ v), for the grids whose
    /// v² sums are never read (circulation and correlation).
    #[inline(always)]
    fn add_velocity(&mut self, c: usize, vx: f64, vy: f64) {
        let s = &mut self.cells[c];
        s.count += 1.0;
        s.sx += vx;
        s.sy += vy;
    }
    /// The sums a mean velocity and a density need, weighted by mass.
    #[inline]
    fn add_velocity_weighted(&mut self, c: usize, m: f64, d2: f64, vx: f64, vy: f64) {
        self.mass[c] += m;
        self.d2[c] += d2;
        let s = &mut self.cells[c];
        s.count += 1.0;
        s.sx += m * vx;
        s.sy += m * vy;
    }
    /// A disk of mass m and diameter² d2 (a weighted sum).
    #[inline]
    fn add_weighted(&mut self, c: usize, m: f64, d2: f64, vx: f64, vy: f64) {
        self.add_velocity_weighted(c, m, d2, vx, vy);
        let s = &mut self.cells[c];
        s.sxx += m * vx * vx;
        s.syy += m * vy * vy;
    }
    fn clear(&mut self) {
        self.cells.iter_mut().for_each(|s| *s = Sums::default());
        self.mass.iter_mut().for_each(|x| *x = 0.0);
        self.d2.iter_mut().for_each(|x| *x = 0.0);
    }
    /// Number of disk samples in each cell.
    fn counts(&self) -> Vec<f64> {
        self.cells.iter().map(|s| s.count).collect()
    }
    /// Σ m of cell c (the count for unit disks).
    fn mass_of(&self, c: usize) -> f64 {
        if self.mass.is_empty() { self.cells[c].count } else { self.mass[c] }
    }
    /// Mean (mass-weighted) velocity of each cell (0 in an empty cell).
    fn velocity(&self) -> (Vec<f64>, Vec<f64>) {
        let mean = |f: fn(&Sums) -> f64| -> Vec<f64> {
            (0..self.cells.len())
                .map(|c| {
                    let n = self.mass_of(c);
                    if n > 0.0 { f(&self.cells[c]) / n } else { 0.0 }
                })
                .collect()
        };
        (mean(|s| s.sx), mean(|s| s.sy))
    }
    /// Σ m (v - u)² of each cell, per component, with u the cell's mean.
    fn thermal(&self) -> (Vec<f64>, Vec<f64>) {
        let (ux, uy) = self.velocity();
        let n = self.cells.len();
        let tx = (0..n).map(|c| (self.cells[c].sxx - self.mass_of(c) * ux[c] * ux[c]).max(0.0)).collect();
        let ty = (0..n).map(|c| (self.cells[c].syy - self.mass_of(c) * uy[c] * uy[c]).max(0.0)).collect();
        (tx, ty)
    }
    /// Adds another's counts, masses, d² and momenta (not the v² sums).
    fn accumulate(&mut self, other: &CellSums) {
        for (s, o) in self.cells.iter_mut().zip(&other.cells) {
            s.count += o.count;
            s.sx += o.sx;
            s.sy += o.sy;
        }
        for k in 0..self.mass.len() {
            self.mass[k] += other.mass[k];
            self.d2[k] += other.d2[k];
        }
    }
}

/// One window's scalars (a row of windows.csv).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WindowRecord {
    pub index: usize,
    pub time: f64,
    pub collisions_per_particle: f64,
    pub delta: f64,
    pub t_bottom: f64,
    pub t_top: f64,
    pub heat_flux_base: f64,
    pub dissipation_rate: f64,
    pub circulation: f64,
    pub c_tot: f64,
    pub c_tot_over_t: f64,
    /// Count-weighted mean granular temperature of the window.
    pub temperature: f64,
    /// Total energy at the end of the window.
    pub energy: f64,
}

/// Fields averaged over the measured part of the run, on one grid.
#[derive(Clone, Debug)]
pub struct Field {
    pub grid: Grid,
    /// Mean number of disks per cell at a sample.
    pub mean_count: Vec<f64>,
    pub number_density: Vec<f64>,
    /// Mass per unit area (the number density for unit disks).
    pub mass_density: Vec<f64>,
    pub area_fraction: Vec<f64>,
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub temperature_x: Vec<f64>,
    pub temperature_y: Vec<f64>,
    /// 3D: the depth's component (empty in 2D).
    pub temperature_z: Vec<f64>,
    /// The mean over the components: (T_x + T_y)/2, (T_x + T_y + T_z)/3.
    pub temperature: Vec<f64>,
}

impl Field {
    /// The number density's unit for a picture's key: per unit area for
    /// disks, per unit volume for spheres (a 3D run's fields are averages
    /// over the depth).
    pub fn density_unit(&self) -> &'static str {
        if self.temperature_z.is_empty() { "n σ²" } else { "n σ³" }
    }
}

/// One row of the horizontal averages (profiles.csv).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ProfileRow {
    pub height: f64,
    pub density: f64,
    pub area_fraction: f64,
    #[serde(rename = "T_x")]
    pub temperature_x: f64,
    #[serde(rename = "T_y")]
    pub temperature_y: f64,
    /// 3D only.
    #[serde(rename = "T_z", skip_serializing_if = "Option::is_none")]
    pub temperature_z: Option<f64>,
    #[serde(rename = "T")]
    pub temperature: f64,
    pub ux: f64,
    pub uy: f64,
}

impl Field {
    /// Row averages versus height: densities averaged over the row, the
    /// temperatures and velocities weighted by the number of disks.
    pub fn profiles(&self) -> Vec<ProfileRow> {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        (0..ny)
            .map(|j| {
                let cells = j * nx..(j + 1) * nx;
                let n: f64 = cells.clone().map(|c| self.mean_count[c]).sum();
                let weighted = |f: &[f64]| -> f64 {
                    if n > 0.0 {
                        cells
                            .clone()
                            .filter(|&c| self.mean_count[c] > 0.0)
                            .map(|c| f[c] * self.mean_count[c])
                            .sum::<f64>()
                            / n
                    } else {
                        f64::NAN
                    }
                };
                let (tx, ty) = (weighted(&self.temperature_x), weighted(&self.temperature_y));
                let tz = (!self.temperature_z.is_empty()).then(|| weighted(&self.temperature_z));
                ProfileRow {
                    height: (j as f64 + 0.5) * self.grid.dy(),
                    density: cells.clone().map(|c| self.number_density[c]).sum::<f64>() / nx as f64,
                    area_fraction: cells.clone().map(|c| self.area_fraction[c]).sum::<f64>() / nx as f64,
                    temperature_x: tx,
                    temperature_y: ty,
                    temperature_z: tz,
                    temperature: match tz {
                        None => 0.5 * (tx + ty),
                        Some(tz) => (tx + ty + tz) / 3.0,
                    },
                    ux: weighted(&self.ux),
                    uy: weighted(&self.uy),
                }
            })
            .collect()
    }
}

/// A value with its standard error.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Estimate {
    pub mean: f64,
    pub err: f64,
}

impl Estimate {
    fn of(values: &[f64]) -> Self {
        let (mean, err) = block_mean_error(values);
        Estimate { mean, err }
    }
}

/// Everything the sampler measured.
#[derive(Clone, Debug)]
pub struct Measurements {
    pub fields: Field,
    pub circulation_field: Field,
    /// Per-window mean velocity and number density on the main grid,
    /// `[window][cell]`.
    pub window_ux: Vec<Vec<f64>>,
    pub window_uy: Vec<Vec<f64>>,
    pub window_density: Vec<Vec<f64>>,
    /// Periodic channel: times and first modes of the column flux J over
    /// blocks of samples, for the roll travel speed (observe::rolls).
    pub roll_times: Vec<f64>,
    pub roll_modes: Vec<(f64, f64)>,
    /// J(x) of each block of the fine series, `[block][column]`.
    pub roll_flux: Vec<Vec<f64>>,
    pub windows: Vec<WindowRecord>,
    pub delta: Estimate,
    pub t_bottom: Estimate,
    pub t_top: Estimate,
    pub heat_flux_base: Estimate,
    pub dissipation_rate: Estimate,
    pub circulation: Estimate,
    pub c_tot: Estimate,
    pub c_tot_over_t: Estimate,
    /// Granular temperature of the whole box (window means).
    pub temperature: Estimate,
    /// Φ of the run-averaged field on the circulation grid.
    pub circulation_of_mean_field: f64,
    /// Mean kinetic temperature Σ m v² / 2N over the samples.
    pub kinetic_temperature: f64,
    pub samples: u64,
    /// Per-species fields and scalars (mixtures and rough disks).
    pub species: Option<super::species::SpeciesMeasurements>,
    /// 3D: the fields on a 3D grid (the fields above are their averages
    /// over the depth).
    pub volume: Option<VolumeField>,
}

/// The observer that measures fields and scalars window by window.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FieldSampler {
    main: Grid,
    circ: Grid,
    corr: Grid,
    periodic_x: bool,
    window_main: CellSums,
    window_circ: CellSums,
    window_corr: CellSums,
    run_main: CellSums,
    run_thermal_x: Vec<f64>,
    run_thermal_y: Vec<f64>,
    run_circ: CellSums,
    window_ux: Vec<Vec<f64>>,
    window_uy: Vec<Vec<f64>>,
    window_density: Vec<Vec<f64>>,
    windows: Vec<WindowRecord>,
    window_samples: u64,
    samples: u64,
    kinetic_sum: f64,
    window_start_time: f64,
    window_start_counters: Counters,
    /// Periodic channel: the fine series of the rolls' first mode
    /// (observe::rolls), fed from the same samples.
    rolls: RollSeries,
    /// Kinds with per-disk data: mass-weighted sums, and the species'.
    species: Option<SpeciesSampler>,
    /// 3D: the box's depth (None in 2D). The fields are averages over the
    /// depth: densities per unit volume, fluxes per unit area of the base.
    depth: Option<f64>,
    /// 3D: Σ m v_z and Σ m v_z² of each main cell over the window (empty
    /// in 2D), and Σ m (v_z − u_z)² over the run.
    window_z: Vec<[f64; 2]>,
    run_thermal_z: Vec<f64>,
    /// 3D: the fields on a 3D grid, summed over the run.
    volume: Option<VolumeSums>,
}

impl FieldSampler {
    /// Starts measuring now: the first window opens at the simulation's
    /// current time.
    /// `species`: measure as a mixture (mass-weighted fields, per-species
    /// fields and scalars); false for one species of unit smooth disks.
    pub fn new<K: ParticleKind, D: Dim>(
        sim: &Simulation<K, D>,
        main: [usize; 2],
        circ: [usize; 2],
        corr: [usize; 2],
        species: bool,
    ) -> Self {
        let p = sim.params();
        let grid = |g: [usize; 2]| Grid { nx: g[0], ny: g[1], width: p.width, height: p.height };
        let (main, circ, corr) = (grid(main), grid(circ), grid(corr));
        let w = species;
        FieldSampler {
            periodic_x: p.sides == crate::boundary::SideWalls::Periodic,
            window_main: CellSums::new(main.cells(), w),
            window_circ: CellSums::new(circ.cells(), w),
            window_corr: CellSums::new(corr.cells(), w),
            run_main: CellSums::new(main.cells(), w),
            run_thermal_x: vec![0.0; main.cells()],
            run_thermal_y: vec![0.0; main.cells()],
            run_circ: CellSums::new(circ.cells(), w),
            species: species.then(|| SpeciesSampler::new(sim, main)),
            main,
            circ,
            corr,
            window_ux: Vec::new(),
            window_uy: Vec::new(),
            window_density: Vec::new(),
            windows: Vec::new(),
            window_samples: 0,
            samples: 0,
            kinetic_sum: 0.0,
            window_start_time: sim.time(),
            window_start_counters: *sim.counters(),
            rolls: RollSeries::new(&main),
            depth: D::THREE.then(|| sim.depth()),
            window_z: vec![[0.0; 2]; if D::THREE { main.cells() } else { 0 }],
            run_thermal_z: vec![0.0; if D::THREE { main.cells() } else { 0 }],
            volume: D::THREE.then(|| VolumeSums::new(&main, sim.depth())),
        }
    }

    /// Degrees of freedom of a particle's translation (2 or 3).
    fn dof(&self) -> f64 {
        if self.depth.is_some() { 3.0 } else { 2.0 }
    }

    /// The window's u_z and Σ m (v_z − u_z)² of each main cell (empty in
    /// 2D).
    fn window_depth_flow(&self) -> (Vec<f64>, Vec<f64>) {
        let main = &self.window_main;
        self.window_z
            .iter()
            .enumerate()
            .map(|(c, &[sz, szz])| {
                let m = main.mass_of(c);
                let uz = if m > 0.0 { sz / m } else { 0.0 };
                (uz, (szz - m * uz * uz).max(0.0))
            })
            .unzip()
    }

    /// Closes the current window (the simulation is at its end) and opens the next.
    pub fn end_window<K: ParticleKind, D: Dim>(&mut self, sim: &Simulation<K, D>) {
        let (uz, tz) = self.window_depth_flow();
        let main = &self.window_main;
        let samples = self.window_samples.max(1) as f64;
        let (ux, uy) = main.velocity();
        let (tx, ty) = main.thermal();
        let nx = self.main.nx;
        let dof = self.dof();
        // Σ m (v − u)² of cell c over the components
        let heat_of = |c: usize| if tz.is_empty() { tx[c] + ty[c] } else { tx[c] + ty[c] + tz[c] };
        let row_temperature = |j: usize| {
            let cells = j * nx..(j + 1) * nx;
            let heat: f64 = cells.clone().map(heat_of).sum();
            let count: f64 = cells.map(|c| main.cells[c].count).sum();
            if count > 0.0 { heat / (dof * count) } else { f64::NAN }
        };
        let t_bottom = row_temperature(0);
        let t_top = row_temperature(self.main.ny - 1);
        let heat_total: f64 = (0..tx.len()).map(heat_of).sum();
        let count_total: f64 = main.cells.iter().map(|s| s.count).sum();
        let temperature = if count_total > 0.0 { heat_total / (dof * count_total) } else { f64::NAN };

        let (cux, cuy) = self.window_circ.velocity();
        let phi = circulation(&cux, &cuy, self.circ.nx, self.circ.ny, self.circ.dx(), self.circ.dy());
        let corr = if self.corr_is_circ() { &self.window_circ } else { &self.window_corr };
        let (rux, ruy) = corr.velocity();
        let c_tot = correlation(&rux, &ruy, self.corr.nx, self.corr.ny, self.periodic_x);

        let c = sim.counters();
        let duration = (sim.time() - self.window_start_time).max(f64::MIN_POSITIVE);
        // the base's length (2D) or area (3D)
        let width = self.main.width * self.depth.unwrap_or(1.0);
        let injected = c.injected_bottom.value() - self.window_start_counters.injected_bottom.value();
        let dissipated = c.dissipated.value() - self.window_start_counters.dissipated.value();
        // a cell's area (2D) or volume (3D)
        let cell_area = self.main.dx() * self.main.dy() * self.depth.unwrap_or(1.0);
        self.windows.push(WindowRecord {
            index: self.windows.len(),
            time: sim.time(),
            collisions_per_particle: 2.0 * c.pair_collisions as f64 / sim.n() as f64,
            delta: t_bottom - t_top,
            t_bottom,
            t_top,
            heat_flux_base: injected / (width * duration),
            dissipation_rate: dissipated / (width * duration),
            circulation: phi,
            c_tot,
            c_tot_over_t: c_tot / temperature,
            temperature,
            energy: sim.total_energy(),
        });
        self.window_density.push(main.cells.iter().map(|s| s.count / samples / cell_area).collect());
        if let Some(sp) = self.species.as_mut() {
            sp.end_window(&ux, &uy, &uz);
        }
        self.window_ux.push(ux);
        self.window_uy.push(uy);
        for k in 0..self.main.cells() {
            self.run_thermal_x[k] += tx[k];
            self.run_thermal_y[k] += ty[k];
        }
        for (run, t) in self.run_thermal_z.iter_mut().zip(&tz) {
            *run += t;
        }
        self.window_z.iter_mut().for_each(|w| *w = [0.0; 2]);
        self.run_main.accumulate(&self.window_main);
        self.run_circ.accumulate(&self.window_circ);
        self.window_main.clear();
        self.window_circ.clear();
        self.window_corr.clear();
        self.window_samples = 0;
        self.window_start_time = sim.time();
        self.window_start_counters = *c;
    }

    fn field(&self, grid: Grid, sums: &CellSums, thermal: Option<(&[f64], &[f64], &[f64])>) -> Field {
        let samples = self.samples.max(1) as f64;
        // a cell's area (2D) or volume (3D)
        let area = grid.dx() * grid.dy() * self.depth.unwrap_or(1.0);
        let (ux, uy) = sums.velocity();
        let counts = sums.counts();
        let per_sample = |t: &[f64]| -> Vec<f64> {
            t.iter().zip(&counts).map(|(t, &n)| if n > 0.0 { t / n } else { f64::NAN }).collect()
        };
        let (tx, ty, tz): (Vec<f64>, Vec<f64>, Vec<f64>) = match thermal {
            Some((tx, ty, tz)) => (per_sample(tx), per_sample(ty), per_sample(tz)),
            None => (
                vec![f64::NAN; grid.cells()],
                vec![f64::NAN; grid.cells()],
                if self.depth.is_some() { vec![f64::NAN; grid.cells()] } else { Vec::new() },
            ),
        };
        // the packing fraction: π d²/4 (2D) or π d³/6 (3D) of the particles
        // per area or volume (`d2` holds d³ in 3D)
        let shape = if self.depth.is_some() { std::f64::consts::PI / 6.0 } else { std::f64::consts::PI / 4.0 };
        let temperature = if tz.is_empty() {
            tx.iter().zip(&ty).map(|(a, b)| 0.5 * (a + b)).collect()
        } else {
            (0..tx.len()).map(|c| (tx[c] + ty[c] + tz[c]) / 3.0).collect()
        };
        let mean_count: Vec<f64> = counts.iter().map(|n| n / samples).collect();
        // Σ d² / samples: the counts for unit disks
        let mean_d2: Vec<f64> =
            if sums.d2.is_empty() { mean_count.clone() } else { sums.d2.iter().map(|d| d / samples).collect() };
        let mass_density = if sums.mass.is_empty() {
            mean_count.iter().map(|n| n / area).collect()
        } else {
            sums.mass.iter().map(|m| m / samples / area).collect()
        };
        Field {
            grid,
            mass_density,
            number_density: mean_count.iter().map(|n| n / area).collect(),
            area_fraction: mean_d2.iter().map(|n| n * shape / area).collect(),
            mean_count,
            temperature,
            temperature_x: tx,
            temperature_y: ty,
            temperature_z: tz,
            ux,
            uy,
        }
    }

    /// The results; call after the last [`FieldSampler::end_window`].
    pub fn finish(&self) -> Measurements {
        let fields = self.field(
            self.main,
            &self.run_main,
            Some((&self.run_thermal_x, &self.run_thermal_y, &self.run_thermal_z)),
        );
        let circulation_field = self.field(self.circ, &self.run_circ, None);
        let series = |f: fn(&WindowRecord) -> f64| -> Estimate {
            Estimate::of(&self.windows.iter().map(f).collect::<Vec<f64>>())
        };
        let c = &circulation_field;
        Measurements {
            circulation_of_mean_field: circulation(&c.ux, &c.uy, c.grid.nx, c.grid.ny, c.grid.dx(), c.grid.dy()),
            delta: series(|w| w.delta),
            t_bottom: series(|w| w.t_bottom),
            t_top: series(|w| w.t_top),
            heat_flux_base: series(|w| w.heat_flux_base),
            dissipation_rate: series(|w| w.dissipation_rate),
            circulation: series(|w| w.circulation),
            c_tot: series(|w| w.c_tot),
            c_tot_over_t: series(|w| w.c_tot_over_t),
            temperature: series(|w| w.temperature),
            kinetic_temperature: self.kinetic_sum / self.samples.max(1) as f64,
            samples: self.samples,
            windows: self.windows.clone(),
            window_ux: self.window_ux.clone(),
            window_uy: self.window_uy.clone(),
            window_density: self.window_density.clone(),
            roll_times: self.rolls.times().to_vec(),
            roll_modes: self.rolls.modes().to_vec(),
            roll_flux: self.rolls.fluxes().to_vec(),
            fields,
            circulation_field,
            species: self.species.as_ref().map(SpeciesSampler::finish),
            volume: self.volume.as_ref().map(|v| v.field(&self.main, self.samples)),
        }
    }
}

impl<K: ParticleKind, D: Dim> Observer<K, D> for FieldSampler {
    fn end_window(&mut self, sim: &Simulation<K, D>) {
        FieldSampler::end_window(self, sim);
    }

    fn sample(&mut self, sim: &Simulation<K, D>, time: f64) {
        if let Some(sp) = self.species.as_mut() {
            sp.sample(sim, time);
            self.sample_weighted(sim, time);
            return;
        }
        let mut kinetic = 0.0;
        let (width, height) = self.box_size();
        let shared = self.corr_is_circ();
        let nested = self.main.shifts_to(&self.circ);
        for i in 0..sim.n() {
            let s = sim.state_at(i, time);
            kinetic += s.vx * s.vx + s.vy * s.vy;
            let (fx, fy) = (s.x / width, s.y / height);
            let (column, cell, circ_cell) = self.cells_of(nested, fx, fy);
            self.window_main.add(cell, s.vx, s.vy);
            if D::THREE {
                let (z, vz) = sim.depth_at(i, time);
                kinetic += vz * vz;
                let w = &mut self.window_z[cell];
                w[0] += vz;
                w[1] += vz * vz;
                if let Some(v) = self.volume.as_mut() {
                    v.add(self.main.cells(), cell, z, 1.0, [s.vx, s.vy, vz]);
                }
            }
            self.window_circ.add_velocity(circ_cell, s.vx, s.vy);
            if !shared {
                self.window_corr.add_velocity(self.corr.cell_of_fraction(fx, fy), s.vx, s.vy);
            }
            if self.periodic_x {
                self.rolls.add(column, s.vy);
            }
        }
        self.end_sample(time, kinetic, sim.n());
    }
}

impl FieldSampler {
    /// The box's width and height, which every grid of the sampler spans
    /// (so a disk's fractions of them serve all three grids).
    #[inline]
    fn box_size(&self) -> (f64, f64) {
        let g = &self.main;
        debug_assert!([self.circ, self.corr].iter().all(|o| o.width == g.width && o.height == g.height));
        (g.width, g.height)
    }

    /// Whether the correlation grid is the circulation grid (the default,
    /// 10 × 10): then its sums are the circulation grid's, bit for bit, and
    /// are not summed twice.
    #[inline]
    fn corr_is_circ(&self) -> bool {
        self.corr == self.circ
    }

    /// A sample of a mixture: mass-weighted sums, and Σ m v² / 2N.
    fn sample_weighted<K: ParticleKind, D: Dim>(&mut self, sim: &Simulation<K, D>, time: f64) {
        let kind = sim.kind();
        let mut kinetic = 0.0;
        let (width, height) = self.box_size();
        let shared = self.corr_is_circ();
        let nested = self.main.shifts_to(&self.circ);
        for i in 0..sim.n() {
            let s = sim.state_at(i, time);
            let (m, r) = (kind.mass(i), kind.radius(i));
            // d² (2D) or d³ (3D): the packing fraction's sum
            let d2 = if D::THREE { 8.0 * r * r * r } else { 4.0 * r * r };
            kinetic += m * (s.vx * s.vx + s.vy * s.vy);
            let (fx, fy) = (s.x / width, s.y / height);
            let (column, cell, circ_cell) = self.cells_of(nested, fx, fy);
            self.window_main.add_weighted(cell, m, d2, s.vx, s.vy);
            if D::THREE {
                let (z, vz) = sim.depth_at(i, time);
                kinetic += m * vz * vz;
                let w = &mut self.window_z[cell];
                w[0] += m * vz;
                w[1] += m * vz * vz;
                if let Some(v) = self.volume.as_mut() {
                    v.add(self.main.cells(), cell, z, m, [s.vx, s.vy, vz]);
                }
            }
            self.window_circ.add_velocity_weighted(circ_cell, m, d2, s.vx, s.vy);
            if !shared {
                self.window_corr.add_velocity_weighted(self.corr.cell_of_fraction(fx, fy), m, d2, s.vx, s.vy);
            }
            if self.periodic_x {
                self.rolls.add(column, m * s.vy);
            }
        }
        self.end_sample(time, kinetic, sim.n());
    }

    /// The cells of a disk at fractions (fx, fy) of the box: its column and
    /// cell of the main grid, and its circulation cell, taken from the main
    /// grid's column and row when the grids nest (`nested`, from
    /// [`Grid::shifts_to`]: the default 20 × 20 over 10 × 10).
    #[inline(always)]
    fn cells_of(&self, nested: Option<(u32, u32)>, fx: f64, fy: f64) -> (usize, usize, usize) {
        let (column, row) = self.main.column_row_of_fraction(fx, fy);
        let circ_cell = match nested {
            Some((sx, sy)) => (row >> sy) * self.circ.nx + (column >> sx),
            None => self.circ.cell_of_fraction(fx, fy),
        };
        (column, row * self.main.nx + column, circ_cell)
    }

    /// After a sample's disks: the roll series' sample, the kinetic
    /// temperature's sum (`kinetic` is Σ m v² over the n disks) and the
    /// sample counts.
    fn end_sample(&mut self, time: f64, kinetic: f64, n: usize) {
        if self.periodic_x {
            self.rolls.end_sample(&self.main, time);
        }
        self.kinetic_sum += kinetic / (self.dof() as usize * n) as f64;
        self.window_samples += 1;
        self.samples += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Stop;
    use crate::engine::boundary::SideWalls;

    /// Three samplers on one run: the default one (correlation grid = circulation
    /// grid, summed once, its cells from the nested main grid's) and two whose
    /// grids differ (each summed on its own, cells from their own divisions).
    /// A shared grid must give the same Φ and C_tot, bit for bit, as the grid
    /// summed alone, in both side-wall kinds.
    #[test]
    fn a_correlation_grid_shared_with_the_circulation_grid_gives_the_same_numbers() {
        for sides in [SideWalls::Elastic, SideWalls::Periodic] {
            let side = if sides == SideWalls::Periodic { "periodic" } else { "elastic" };
            let sets = ["system.n=400".to_string(), format!("walls.sides=\"{side}\""), "run.seed=5".into()];
            let params = crate::io::config::Config::from_toml("", "test", &sets).unwrap().resolve().params;
            assert_eq!(params.sides, sides);
            let mut sim = Simulation::new(params).unwrap();
            sim.set_sample_interval(0.5);
            // `shared` also finds its circulation cells from the main grid's
            // (20 × 20 nests 10 × 10); `circ_alone` divides for them (8 × 8)
            let mut shared = FieldSampler::new(&sim, [20, 20], [10, 10], [10, 10], false);
            let mut corr_alone = FieldSampler::new(&sim, [20, 20], [5, 5], [10, 10], false);
            let mut circ_alone = FieldSampler::new(&sim, [8, 8], [10, 10], [4, 5], false);
            assert!(shared.corr_is_circ() && !corr_alone.corr_is_circ() && !circ_alone.corr_is_circ());
            assert!(
                shared.main.shifts_to(&shared.circ).is_some() && circ_alone.main.shifts_to(&circ_alone.circ).is_none()
            );
            // the mass-weighted sums of a mixture go the same two ways
            let mut shared_weighted = FieldSampler::new(&sim, [20, 20], [10, 10], [10, 10], true);
            let mut circ_alone_weighted = FieldSampler::new(&sim, [8, 8], [10, 10], [4, 5], true);
            for w in 1..=3u64 {
                let weighted = (&mut shared_weighted, &mut circ_alone_weighted);
                let mut all = (&mut shared, &mut corr_alone, &mut circ_alone, weighted);
                sim.run(Stop::PairCollisions(w * 20_000), &mut all).unwrap();
                all.end_window(&sim);
            }
            let (wa, wc) = (shared_weighted.finish(), circ_alone_weighted.finish());
            assert_eq!((wa.windows.len(), wc.windows.len()), (3, 3));
            for (a, c) in wa.windows.iter().zip(&wc.windows) {
                assert_eq!(a.circulation.to_bits(), c.circulation.to_bits(), "weighted, {sides:?}");
            }
            assert_eq!(wa.circulation_field.ux, wc.circulation_field.ux);
            let (a, b, c) = (shared.finish(), corr_alone.finish(), circ_alone.finish());
            assert!(a.samples > 100);
            for ((wa, wb), wc) in a.windows.iter().zip(&b.windows).zip(&c.windows) {
                assert!(wa.c_tot > 0.0 && wa.circulation != 0.0);
                assert_eq!(wa.c_tot.to_bits(), wb.c_tot.to_bits(), "{sides:?}");
                assert_eq!(wa.circulation.to_bits(), wc.circulation.to_bits(), "{sides:?}");
            }
            assert_eq!(a.circulation_field.ux, c.circulation_field.ux);
            assert_eq!(a.fields.temperature, b.fields.temperature);
        }
    }
}
