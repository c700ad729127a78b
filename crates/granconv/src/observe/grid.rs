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
        let (i, j) = self.column_row_of_fraction(fx, fy);
        j * self.nx + i
    }
    /// Column and row of the point at fractions (fx, fy) of the box.
    #[inline(always)]
    pub fn column_row_of_fraction(&self, fx: f64, fy: f64) -> (usize, usize) {
        let i = ((fx * self.nx as f64) as usize).min(self.nx - 1);
        let j = ((fy * self.ny as f64) as usize).min(self.ny - 1);
        (i, j)
    }
    /// When this grid's columns and rows are each a power-of-two number of
    /// `coarse`'s (20 × 20 over 10 × 10), the shifts that take a column and
    /// a row of this grid to `coarse`'s: the same cell, bit for bit, as
    /// `coarse` finds itself (x · 2n is 2 (x · n) exactly in floating point,
    /// and ⌊2a⌋ / 2 = ⌊a⌋).
    pub fn shifts_to(&self, coarse: &Grid) -> Option<(u32, u32)> {
        let shift = |fine: usize, coarse: usize| {
            (fine.is_multiple_of(coarse) && (fine / coarse).is_power_of_two()).then(|| (fine / coarse).trailing_zeros())
        };
        if self.width != coarse.width || self.height != coarse.height {
            return None;
        }
        Some((shift(self.nx, coarse.nx)?, shift(self.ny, coarse.ny)?))
    }
    /// Cell centres along x and along y.
    pub fn centres(&self) -> (Vec<f64>, Vec<f64>) {
        (
            (0..self.nx).map(|i| (i as f64 + 0.5) * self.dx()).collect(),
            (0..self.ny).map(|j| (j as f64 + 0.5) * self.dy()).collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_coarse_cell_from_the_fine_grid_is_its_own() {
        let fine = Grid { nx: 40, ny: 20, width: 100.17, height: 50.3 };
        let coarse = Grid { nx: 10, ny: 10, ..fine };
        let (sx, sy) = fine.shifts_to(&coarse).unwrap();
        assert_eq!((sx, sy), (2, 1));
        assert_eq!(Grid { nx: 30, ..fine }.shifts_to(&coarse), None, "a factor of 3 is not exact");
        assert_eq!(Grid { nx: 15, ..fine }.shifts_to(&coarse), None);
        assert_eq!(Grid { width: 1.0, ..fine }.shifts_to(&coarse), None);
        assert_eq!(fine.shifts_to(&fine), Some((0, 0)));
        let mut state = 11u64;
        let check = |fx: f64, fy: f64| {
            let (i, j) = fine.column_row_of_fraction(fx, fy);
            let derived = (j >> sy) * coarse.nx + (i >> sx);
            assert_eq!(derived, coarse.cell_of_fraction(fx, fy), "({fx}, {fy})");
        };
        let edges = [-1.0, -0.0, 0.0, 1e-300, 0.05, 0.1, 0.3, 0.7, 0.9999999999999999, 1.0, 1.5, f64::NAN];
        for &fx in &edges {
            for &fy in &edges {
                check(fx, fy);
            }
        }
        // every cell edge of the fine grid and its neighbouring floats
        for k in 0..=40 {
            let e = k as f64 / 40.0;
            for x in [e.next_down(), e, e.next_up()] {
                check(x, x);
            }
        }
        for _ in 0..200_000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let fx = (state >> 11) as f64 / (1u64 << 53) as f64 * 1.2 - 0.1;
            let fy = (state >> 7 & 0xFFFFF) as f64 / (1u64 << 20) as f64;
            check(fx, fy);
        }
    }

    #[test]
    fn the_cell_of_a_point_is_the_one_of_its_own_divisions() {
        let g = Grid { nx: 20, ny: 10, width: 100.17, height: 50.3 };
        let naive = |x: f64, y: f64| {
            let i = ((x / g.width * g.nx as f64) as usize).min(g.nx - 1);
            let j = ((y / g.height * g.ny as f64) as usize).min(g.ny - 1);
            j * g.nx + i
        };
        let xs =
            [-1e300, -3.0, -0.2, -0.0, 0.0, 1e-300, 5.0, 5.0085, 99.9, 100.17, 150.0, 1e300, f64::NAN, f64::INFINITY];
        for &x in &xs {
            for &y in &xs {
                assert_eq!(g.cell_of(x, y), naive(x, y), "({x}, {y})");
            }
        }
        let mut state = 3u64;
        for _ in 0..100_000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let x = (state >> 11) as f64 / (1u64 << 53) as f64 * 120.0 - 10.0;
            let y = (state >> 7 & 0xFFFF) as f64 / 65536.0 * 60.0 - 5.0;
            assert_eq!(g.cell_of(x, y), naive(x, y), "({x}, {y})");
        }
    }
}
