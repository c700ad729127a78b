//! The fields of a 3D run on a 3D grid (fields.vti, the `*_3d` arrays of
//! fields.npz): the main grid's columns and rows, and layers along the
//! depth as thick as the cells are wide. They are summed over the whole
//! measured run, so their temperature is taken about the run's mean
//! velocity of each cell (the depth-averaged fields, from which every
//! scalar observable follows, take it about each window's: docs/MODEL.md
//! "Spheres").

use super::grid::Grid;
use serde::{Deserialize, Serialize};

/// Per-cell sums over the samples of the run: count, Σ m, Σ m v, Σ m v².
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VolumeSums {
    nz: usize,
    depth: f64,
    count: Vec<f64>,
    mass: Vec<f64>,
    momentum: Vec<[f64; 3]>,
    kinetic: Vec<f64>,
}

/// The 3D fields, indexed `[layer][row][column]` (x fastest, as in VTK).
#[derive(Clone, Debug)]
pub struct VolumeField {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    /// Cell sides along x, y, z.
    pub spacing: [f64; 3],
    /// Mean number of particles per cell at a sample.
    pub mean_count: Vec<f64>,
    pub number_density: Vec<f64>,
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub uz: Vec<f64>,
    /// ⅓ ⟨m |v − u|²⟩ with u the cell's mean velocity over the run.
    pub temperature: Vec<f64>,
}

impl VolumeSums {
    /// Layers for a box of depth `depth` over the main grid `main`: as
    /// many as make the cells about as deep as the narrower of their two
    /// sides (at least 1, at most 64).
    pub fn new(main: &Grid, depth: f64) -> Self {
        let side = main.dx().min(main.dy());
        let nz = ((depth / side).round() as usize).clamp(1, 64);
        let cells = main.cells() * nz;
        VolumeSums {
            nz,
            depth,
            count: vec![0.0; cells],
            mass: vec![0.0; cells],
            momentum: vec![[0.0; 3]; cells],
            kinetic: vec![0.0; cells],
        }
    }

    /// A particle of mass m at depth z, in cell `cell` of the main grid
    /// (`cells` of them), with velocity v.
    #[inline]
    pub fn add(&mut self, cells: usize, cell: usize, z: f64, m: f64, v: [f64; 3]) {
        let layer = ((z / self.depth * self.nz as f64) as usize).min(self.nz - 1);
        let k = layer * cells + cell;
        self.count[k] += 1.0;
        self.mass[k] += m;
        let p = &mut self.momentum[k];
        p[0] += m * v[0];
        p[1] += m * v[1];
        p[2] += m * v[2];
        self.kinetic[k] += m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }

    /// The fields after `samples` samples.
    pub fn field(&self, main: &Grid, samples: u64) -> VolumeField {
        let samples = samples.max(1) as f64;
        let dz = self.depth / self.nz as f64;
        let volume = main.dx() * main.dy() * dz;
        let mean = |c: usize, a: usize| if self.mass[c] > 0.0 { self.momentum[c][a] / self.mass[c] } else { 0.0 };
        let cells = self.count.len();
        let (ux, uy, uz): (Vec<f64>, Vec<f64>, Vec<f64>) = (
            (0..cells).map(|c| mean(c, 0)).collect(),
            (0..cells).map(|c| mean(c, 1)).collect(),
            (0..cells).map(|c| mean(c, 2)).collect(),
        );
        let temperature = (0..cells)
            .map(|c| {
                if self.count[c] > 0.0 {
                    let flow = self.mass[c] * (ux[c] * ux[c] + uy[c] * uy[c] + uz[c] * uz[c]);
                    (self.kinetic[c] - flow).max(0.0) / (3.0 * self.count[c])
                } else {
                    f64::NAN
                }
            })
            .collect();
        let mean_count: Vec<f64> = self.count.iter().map(|n| n / samples).collect();
        VolumeField {
            nx: main.nx,
            ny: main.ny,
            nz: self.nz,
            spacing: [main.dx(), main.dy(), dz],
            number_density: mean_count.iter().map(|n| n / volume).collect(),
            mean_count,
            ux,
            uy,
            uz,
            temperature,
        }
    }
}

impl VolumeField {
    /// Averages over the layers, weighted by the counts: the number
    /// density and the mean velocity of each column of cells (what the
    /// depth-averaged fields hold, as a check of the two).
    pub fn depth_average(&self) -> (Vec<f64>, Vec<f64>) {
        let cells = self.nx * self.ny;
        let density = (0..cells)
            .map(|c| (0..self.nz).map(|l| self.number_density[l * cells + c]).sum::<f64>() / self.nz as f64)
            .collect();
        let ux = (0..cells)
            .map(|c| {
                let n: f64 = (0..self.nz).map(|l| self.mean_count[l * cells + c]).sum();
                let s: f64 = (0..self.nz).map(|l| self.mean_count[l * cells + c] * self.ux[l * cells + c]).sum();
                if n > 0.0 { s / n } else { 0.0 }
            })
            .collect();
        (density, ux)
    }
}
