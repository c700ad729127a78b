//! Grids of cells over the box, on which fields are sampled and averaged.

use serde::{Deserialize, Serialize};

/// A grid of nx × ny cells tiling the box; cell (i, j) has index j·nx + i,
/// row 0 at the bottom.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub nx: usize,
    pub ny: usize,
    pub width: f64,
    pub height: f64,
}

impl Grid {
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }
    pub fn dx(&self) -> f64 {
        self.width / self.nx as f64
    }
    pub fn dy(&self) -> f64 {
        self.height / self.ny as f64
    }
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> usize {
        self.cell_of_fraction(x / self.width, y / self.height)
    }
    /// The cell of the point at fractions (fx, fy) of the box's width and
    /// height: grids over the same box share the two divisions
    /// (`cell_of(x, y)` is `cell_of_fraction(x / width, y / height)`, bit
    /// for bit).
    #[inline(always)]
    pub fn cell_of_fraction(&self, fx: f64, fy: f64) -> usize {
        let i = ((fx * self.nx as f64) as usize).min(self.nx - 1);
        let j = ((fy * self.ny as f64) as usize).min(self.ny - 1);
        j * self.nx + i
    }
    /// Cell centres along x and along y.
    pub fn centres(&self) -> (Vec<f64>, Vec<f64>) {
        (
            (0..self.nx).map(|i| (i as f64 + 0.5) * self.dx()).collect(),
            (0..self.ny).map(|j| (j as f64 + 0.5) * self.dy()).collect(),
        )
    }
}
