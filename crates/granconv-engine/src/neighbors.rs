//! Neighbour lists with square shells: the engine's substitute for cell
//! crossings.
//!
//! Each disk owns a "shell": the square of half-side `s` around the point
//! where its centre was when the shell was last built. While the centre stays
//! inside, it can only touch disks whose shells come within σ of its own, so
//! those are its neighbours, and pair predictions look at them alone. A disk
//! leaving its square is an event (linear in x, a parabola in y) that builds
//! a new shell and refreshes the lists on both sides. Shell centres sit in a
//! grid of cells of side ≥ σ + 2s, touched only at rebuilds, so the event
//! loop has no cell-crossing events at all (in a 1σ cell list those are
//! about 70% of events). This is the square-shell variant of the
//! neighbour-list EDMD of Smallenburg and of Isobe's exclusive grid.

use std::collections::BTreeMap;

use crate::lines::LineVec;

/// Disks a grid cell holds before the grid grows (from
/// `WIDE_CELLS_BELOW` disks).
const FIRST_SLOTS: usize = 7;
/// Disks a grid cell holds from the start below `WIDE_CELLS_BELOW` disks.
const WIDE_SLOTS: usize = 2 * FIRST_SLOTS + 1;
/// Disks below which a grid's cells hold `WIDE_SLOTS` from the start: in
/// the paper's box some cells fill past seven during `granconv bench`'s
/// warm-up. Before cells spilled, a grid of seven grew to fifteen and was
/// then scanned cell by cell, not by [`ShellGrid::gathered`]; starting at
/// fifteen was 1.075× faster at N = 2300. Cells of seven that spill
/// measured no faster there (0.94, 5 rounds, within noise). From here on
/// 32-byte cells keep the grid at 37 bytes a disk.
const WIDE_CELLS_BELOW: usize = 50_000;

/// The longest list [`NeighborTable::set_short_row`] takes in a padded
/// array (the paper's box has 4.6 neighbours on average, N = 10⁶ 3.7).
pub(crate) const SHORT: usize = 8;

/// The first N entries of a list, the rest filled with `pad`.
#[inline(always)]
pub(crate) fn padded<const N: usize>(list: &[u32], pad: u32) -> [u32; N] {
    std::array::from_fn(|k| list.get(k).copied().unwrap_or(pad))
}

/// Disks binned by the cell of their shell centre. Cells are row-major;
/// each is a fixed run of `slots + 1` u32 in one flat array (the count,
/// then the disks' indices), 32 bytes for up to seven disks, two cells a
/// cache line (64 bytes for up to fifteen below `WIDE_CELLS_BELOW`
/// disks), so a 3 × 3 scan reads three short runs of consecutive memory.
/// The 3 × 3 neighbourhood is worked out per call (x wrapping when
/// periodic), not stored. The grid keeps a copy of the shell centres by
/// disk index: it says who is where.
///
/// A cell holds about one shell centre on average at the paper's density
/// (a 2.2σ cell), but a few of a million cells fill past seven at any
/// time. The disks past a full cell's slots wait in `spilled`, by cell: a
/// cell's disks are its slots, then its spilled ones, in that order, the
/// order of one unbounded list (an insert appends, a removal moves the
/// last disk into the gap), so a cell lists the same disks in the same
/// order however they are stored. Only when more than one entry in
/// `SPILL_PER_GROWTH` cells (and `SPILL_FREE`) is spilled do the cells
/// double (`grow`): a dense system at its start, not a fluctuation.
#[derive(Clone, Debug)]
pub struct ShellGrid {
    nx: usize,
    ny: usize,
    /// Layers along z (1 in 2D): cell (x, y, z) is (z·ny + y)·nx + x.
    nz: usize,
    inv_cell_w: f64,
    inv_cell_h: f64,
    inv_cell_d: f64,
    periodic_x: bool,
    periodic_y: bool,
    periodic_z: bool,
    /// Whether a scan must go through [`ShellGrid::gather_general`]: more
    /// than one layer, or y periodic (the 2D box and channel keep the
    /// planar scan, [`ShellGrid::gather_around`]).
    general: bool,
    /// The least cell side the grid was made for.
    min_side: f64,
    /// Cells in a scan's block: 9, or 27 with several layers.
    block: usize,
    /// Disks a cell holds in its slots (7, 15, 31, …).
    pub(crate) slots: usize,
    /// Per cell: [count, index, index, …], `slots + 1` entries; the count
    /// is the cell's disks, those spilled included.
    cells: LineVec,
    /// The disks past each full cell's slots, in the cell's order (only
    /// cells with some).
    spilled: BTreeMap<u32, Vec<u32>>,
    /// Entries in `spilled`, all cells together.
    pub(crate) spilled_len: usize,
    /// The most entries `spilled` holds before the cells double.
    pub(crate) spill_limit: usize,
    /// Disks that went past a full cell's slots, since the grid was made.
    pub(crate) spills: u64,
    /// Each disk's shell centre as the grid was told (a copy of the disk
    /// record's): a scan reads 8 bytes a candidate from here, neighbours in
    /// space being near in index, instead of a cache line of its record.
    centres: Vec<[f32; 2]>,
    /// The z of each shell centre (3D only; else empty).
    centres_z: Vec<f32>,
}

/// The grid grows once more than one entry in this many cells is spilled
/// (a scan around a cell with spilled disks goes cell by cell).
const SPILL_PER_GROWTH: usize = 256;
/// Spilled entries every grid may have before it grows, however small.
const SPILL_FREE: usize = 16;

impl ShellGrid {
    /// A grid over [0, width) × [0, height) whose cells are at least
    /// `min_side` on each side.
    pub fn new(n: usize, width: f64, height: f64, min_side: f64, periodic_x: bool) -> Self {
        let slots = if n < WIDE_CELLS_BELOW { WIDE_SLOTS } else { FIRST_SLOTS };
        Self::with_slots(n, width, height, min_side, periodic_x, slots)
    }

    /// The same with cells of `slots` to start with.
    pub(crate) fn with_slots(n: usize, width: f64, height: f64, min_side: f64, periodic_x: bool, slots: usize) -> Self {
        let nx = ((width / min_side).floor() as usize).max(1);
        let ny = ((height / min_side).floor() as usize).max(1);
        ShellGrid {
            nx,
            ny,
            nz: 1,
            inv_cell_w: nx as f64 / width,
            inv_cell_h: ny as f64 / height,
            inv_cell_d: 0.0,
            periodic_x,
            periodic_y: false,
            periodic_z: false,
            general: false,
            min_side,
            block: 9,
            slots,
            cells: LineVec::zeroed(nx * ny * (slots + 1)),
            spilled: BTreeMap::new(),
            spilled_len: 0,
            spill_limit: nx * ny / SPILL_PER_GROWTH + SPILL_FREE,
            spills: 0,
            centres: vec![[0.0; 2]; n],
            centres_z: Vec::new(),
        }
    }

    /// The same grid with y periodic and, for a 3D box (`layers`: its depth
    /// and whether z is periodic), layers of cells along z.
    pub fn with_layers(mut self, layers: Option<(f64, bool)>, periodic_y: bool) -> Self {
        self.periodic_y = periodic_y;
        if let Some((depth, periodic_z)) = layers {
            self.nz = ((depth / self.min_side).floor() as usize).max(1);
            self.inv_cell_d = self.nz as f64 / depth;
            self.periodic_z = periodic_z;
            self.centres_z = vec![0.0; self.centres.len()];
            self.cells = LineVec::zeroed(self.cell_count() * (self.slots + 1));
            self.spill_limit = self.cell_count() / SPILL_PER_GROWTH + SPILL_FREE;
        }
        self.general = self.nz > 1 || periodic_y;
        self.block = if self.nz > 1 { 27 } else { 9 };
        self
    }

    /// Number of cells, all layers.
    #[inline(always)]
    fn cell_count(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    /// The cell of a point in 3D (clamped into the grid).
    #[inline]
    pub fn cell_at_3d(&self, x: f64, y: f64, z: f64) -> usize {
        let cz = ((z * self.inv_cell_d) as isize).clamp(0, self.nz as isize - 1) as usize;
        cz * self.nx * self.ny + self.cell_at(x, y)
    }

    /// Whether the 3 × 3 × 3 block around `cell` is away from every
    /// periodic seam: along each periodic direction the cell is at least
    /// two from either end, so no cell of the block is a first or last one
    /// (whose disks' centres, kept next to their disks, may lie across the
    /// seam by up to a shell's lead, less than a cell).
    #[inline(always)]
    pub fn interior(&self, cell: usize) -> bool {
        let (nx, ny) = (self.nx, self.ny);
        let (cx, cy, cz) = (cell % nx, (cell / nx) % ny, cell / (nx * ny));
        let inside = |c: usize, n: usize, periodic: bool| !periodic || (c >= 2 && c + 3 <= n);
        inside(cx, nx, self.periodic_x) && inside(cy, ny, self.periodic_y) && inside(cz, self.nz, self.periodic_z)
    }

    /// Number of layers along z (1 in 2D).
    pub fn layers(&self) -> usize {
        self.nz
    }

    /// Records disk i's shell centre's z (3D).
    #[inline(always)]
    pub fn set_centre_z(&mut self, i: usize, z: f32) {
        self.centres_z[i] = z;
    }

    /// Disk k's shell centre's z, as the grid was told (3D).
    #[inline(always)]
    pub fn centre_z(&self, k: u32) -> f32 {
        self.centres_z[k as usize]
    }

    /// The cell of a point (clamped into the grid).
    #[inline]
    pub fn cell_at(&self, x: f64, y: f64) -> usize {
        let cx = ((x * self.inv_cell_w) as isize).clamp(0, self.nx as isize - 1) as usize;
        let cy = ((y * self.inv_cell_h) as isize).clamp(0, self.ny as isize - 1) as usize;
        cy * self.nx + cx
    }

    /// Number of cells along x and y.
    pub fn cells(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Empties every cell (the cells' counts only: the words past the last
    /// cell, which round the array up to whole cache lines, are no cell's).
    pub fn clear(&mut self) {
        let (stride, count) = (self.slots + 1, self.cell_count());
        self.cells[..count * stride].iter_mut().step_by(stride).for_each(|c| *c = 0);
        self.spilled.clear();
        self.spilled_len = 0;
    }

    /// Puts disk i, whose shell centre is `centre`, into a cell (last in
    /// its order).
    #[inline(always)]
    pub fn insert(&mut self, i: usize, cell: usize, centre: [f32; 2]) {
        self.centres[i] = centre;
        let base = cell * (self.slots + 1);
        let count = self.cells[base] as usize;
        self.cells[base] += 1;
        if count < self.slots {
            self.cells[base + 1 + count] = i as u32;
        } else {
            self.spill(cell, i as u32);
        }
    }

    /// Disk i goes past a full cell's slots; the grid grows if too many
    /// have.
    #[cold]
    fn spill(&mut self, cell: usize, i: u32) {
        self.spilled.entry(cell as u32).or_default().push(i);
        self.spilled_len += 1;
        self.spills += 1;
        while self.spilled_len > self.spill_limit {
            self.grow();
        }
    }

    /// Takes disk i out of a cell (the cell's last disk takes its place);
    /// false if it is not there.
    #[inline]
    pub fn remove(&mut self, i: usize, cell: usize) -> bool {
        let base = cell * (self.slots + 1);
        let count = self.cells[base] as usize;
        if count > self.slots {
            return self.remove_from_full(i as u32, cell);
        }
        let ids = &mut self.cells[base + 1..base + 1 + count];
        match ids.iter().position(|&k| k == i as u32) {
            Some(pos) => {
                ids[pos] = ids[count - 1];
                self.cells[base] -= 1;
                true
            }
            None => false,
        }
    }

    /// [`ShellGrid::remove`] from a cell with spilled disks: its last disk
    /// (the last spilled one) takes i's place, in the slots or among the
    /// spilled.
    #[cold]
    fn remove_from_full(&mut self, i: u32, cell: usize) -> bool {
        let (slots, base) = (self.slots, cell * (self.slots + 1));
        let extra = self.spilled.get_mut(&(cell as u32)).expect("a cell past its slots has spilled disks");
        let pos = match self.cells[base + 1..base + 1 + slots].iter().position(|&k| k == i) {
            Some(pos) => pos,
            None => match extra.iter().position(|&k| k == i) {
                Some(pos) => slots + pos,
                None => return false,
            },
        };
        let last = extra.pop().expect("spilled disks");
        if pos < slots {
            self.cells[base + 1 + pos] = last;
        } else if pos - slots < extra.len() {
            extra[pos - slots] = last;
        }
        if extra.is_empty() {
            self.spilled.remove(&(cell as u32));
        }
        self.spilled_len -= 1;
        self.cells[base] -= 1;
        true
    }

    /// Doubles every cell's slots; spilled disks move into them, in order.
    fn grow(&mut self) {
        let (old, slots) = (self.slots + 1, 2 * self.slots + 1);
        let mut cells = LineVec::zeroed(self.cell_count() * (slots + 1));
        for c in 0..self.cell_count() {
            let count = (self.cells[c * old] as usize).min(self.slots);
            cells[c * (slots + 1)..c * (slots + 1) + count + 1]
                .copy_from_slice(&self.cells[c * old..c * old + count + 1]);
        }
        let mut spilled = BTreeMap::new();
        let mut spilled_len = 0;
        for (cell, extra) in std::mem::take(&mut self.spilled) {
            let base = cell as usize * (slots + 1);
            let room = (slots - self.slots).min(extra.len());
            cells[base + 1 + self.slots..base + 1 + self.slots + room].copy_from_slice(&extra[..room]);
            if room < extra.len() {
                spilled_len += extra.len() - room;
                spilled.insert(cell, extra[room..].to_vec());
            }
        }
        self.cells = cells;
        self.slots = slots;
        self.spilled = spilled;
        self.spilled_len = spilled_len;
    }

    /// Calls `f` with every disk in the (distinct) cells of the 3 × 3 block
    /// around `cell`, x wrapping when periodic, and its shell centre, in
    /// [`ShellGrid::gather_around`]'s order.
    pub fn for_each_around(&self, cell: usize, mut f: impl FnMut(u32, [f32; 2])) {
        let mut disks = vec![0; self.most_around()];
        let count =
            if self.general { self.gather_general(cell, &mut disks) } else { self.gather_around(cell, &mut disks) };
        for &k in &disks[..count] {
            f(k, self.centres[k as usize]);
        }
    }

    /// Disk k's shell centre, as the grid was told.
    #[inline(always)]
    pub fn centre(&self, k: u32) -> [f32; 2] {
        self.centres[k as usize]
    }

    /// Writes the disks in the (distinct) cells of the 3 × 3 block around
    /// `cell` (x wrapping when periodic) to the start of `out`, row by row
    /// and, in a row, column by column, each cell's disks in its order;
    /// returns their number. `out` must hold [`ShellGrid::most_around`]
    /// (the cells' slots are copied whole, past the disks they hold).
    #[inline(always)]
    pub fn gather_around(&self, cell: usize, out: &mut [u32]) -> usize {
        debug_assert!(!self.general, "a planar grid with walls above and below");
        let (nx, ny) = (self.nx, self.ny);
        let (cx, cy) = (cell % nx, cell / nx);
        // the distinct columns: cx - 1, cx, cx + 1, wrapped or cut
        let mut cols = [usize::MAX; 3];
        let mut ncols = 0;
        for dx in [-1isize, 0, 1] {
            let mut x = cx as isize + dx;
            if self.periodic_x {
                x = x.rem_euclid(nx as isize);
            } else if x < 0 || x >= nx as isize {
                continue;
            }
            let x = x as usize;
            if !cols[..ncols].contains(&x) {
                cols[ncols] = x;
                ncols += 1;
            }
        }
        let rows = cy.saturating_sub(1)..(cy + 2).min(ny);
        // (with nothing spilled anywhere, as almost always, no cell's count
        // needs checking)
        let r = rows.clone();
        let count = match (self.slots, self.spilled_len > 0) {
            (FIRST_SLOTS, false) => self.gathered::<FIRST_SLOTS, false>(r, cols, ncols, out),
            (FIRST_SLOTS, true) => self.gathered::<FIRST_SLOTS, true>(r, cols, ncols, out),
            (WIDE_SLOTS, false) => self.gathered::<WIDE_SLOTS, false>(r, cols, ncols, out),
            (WIDE_SLOTS, true) => self.gathered::<WIDE_SLOTS, true>(r, cols, ncols, out),
            _ => None,
        };
        count.unwrap_or_else(|| self.cell_by_cell(rows, cols, ncols, out))
    }

    /// [`ShellGrid::gather_around`] with y periodic or several layers: the
    /// distinct cells of the 3 × 3 (× 3) block, each direction wrapped when
    /// periodic and cut at a wall, layer by layer, row by row, column by
    /// column, each cell's slots then its spilled disks.
    pub fn gather_general(&self, cell: usize, out: &mut [u32]) -> usize {
        let (nx, ny, nz) = (self.nx, self.ny, self.nz);
        let (cx, cy, cz) = (cell % nx, (cell / nx) % ny, cell / (nx * ny));
        let around = |c: usize, n: usize, periodic: bool| {
            let mut list = [usize::MAX; 3];
            let mut len = 0;
            for d in [-1isize, 0, 1] {
                let mut k = c as isize + d;
                if periodic {
                    k = k.rem_euclid(n as isize);
                } else if k < 0 || k >= n as isize {
                    continue;
                }
                if !list[..len].contains(&(k as usize)) {
                    list[len] = k as usize;
                    len += 1;
                }
            }
            (list, len)
        };
        let (cols, ncols) = around(cx, nx, self.periodic_x);
        let (rows, nrows) = around(cy, ny, self.periodic_y);
        let (layers, nlayers) = around(cz, nz, self.periodic_z);
        let mut at = 0;
        for &z in &layers[..nlayers] {
            for &y in &rows[..nrows] {
                for &x in &cols[..ncols] {
                    let c = (z * ny + y) * nx + x;
                    at = self.copy_cell(c, out, at);
                }
            }
        }
        at
    }

    /// Cell c's disks (its slots, then its spilled ones) written to `out`
    /// from `at`; returns where the next cell's go.
    #[inline(always)]
    fn copy_cell(&self, c: usize, out: &mut [u32], at: usize) -> usize {
        let stride = self.slots + 1;
        let count = self.cells[c * stride] as usize;
        let slots = &self.cells[c * stride + 1..c * stride + 1 + count.min(self.slots)];
        out[at..at + slots.len()].copy_from_slice(slots);
        let mut at = at + slots.len();
        if count > self.slots {
            let extra = &self.spilled[&(c as u32)];
            out[at..at + extra.len()].copy_from_slice(extra);
            at += extra.len();
        }
        at
    }

    /// [`ShellGrid::gather_around`] a cell at a time: each cell's slots,
    /// then its spilled disks.
    #[cold]
    fn cell_by_cell(&self, rows: std::ops::Range<usize>, cols: [usize; 3], ncols: usize, out: &mut [u32]) -> usize {
        let mut at = 0;
        for y in rows {
            for &x in &cols[..ncols] {
                let c = y * self.nx + x;
                at = self.copy_cell(c, out, at);
            }
        }
        at
    }

    /// [`ShellGrid::gather_around`] for cells of `S` slots: each cell's
    /// slots copied whole (a fixed-size copy) to where its count says the
    /// next cell's go, not a loop a cell (a cell holds about one disk: a
    /// loop a cell is a loop exit a cell to predict). When the grid has
    /// spilled disks (`SPILLS`), a block with a cell past its slots is left
    /// to [`ShellGrid::cell_by_cell`] (None).
    #[inline(always)]
    fn gathered<const S: usize, const SPILLS: bool>(
        &self,
        rows: std::ops::Range<usize>,
        cols: [usize; 3],
        ncols: usize,
        out: &mut [u32],
    ) -> Option<usize> {
        debug_assert!(self.slots == S && (SPILLS || self.spilled_len == 0));
        let (nx, stride) = (self.nx, S + 1);
        let found = &mut out[..9 * S];
        let (mut at, mut full) = (0, false);
        let mut gather = |c: usize| {
            let cell = &self.cells[c * stride..c * stride + 1 + S];
            found[at..at + S].copy_from_slice(&cell[1..]);
            if SPILLS {
                at += (cell[0] as usize).min(S);
                full |= cell[0] as usize > S;
            } else {
                at += cell[0] as usize;
            }
        };
        if rows.len() == 3 && ncols == 3 {
            // away from the edges (most cells): nine cells in a fixed
            // order, no loop to exit
            for y in [rows.start, rows.start + 1, rows.start + 2] {
                for x in cols {
                    gather(y * nx + x);
                }
            }
        } else {
            for y in rows {
                for &x in &cols[..ncols] {
                    gather(y * nx + x);
                }
            }
        }
        (!(SPILLS && full)).then_some(at)
    }

    /// Asks for the cache line of disk i's shell centre.
    #[inline(always)]
    pub(crate) fn prefetch_centre(&self, i: usize) {
        crate::disk::prefetch(&self.centres[i]);
    }

    /// The 3 × 3 block of cells around the point (x, y), clamped into the
    /// grid and not wrapped (for hints): its rows and, in each, the first
    /// and last column.
    #[inline(always)]
    fn clamped_block(&self, x: f64, y: f64) -> (std::ops::Range<usize>, usize, usize) {
        let cell = self.cell_at(x, y);
        let (cx, cy) = (cell % self.nx, cell / self.nx);
        (cy.saturating_sub(1)..(cy + 2).min(self.ny), cx.saturating_sub(1), (cx + 1).min(self.nx - 1))
    }

    /// Asks for the cache lines of the 3 × 3 block of cells around the
    /// point (x, y) (clamped into the grid; not wrapped: a hint).
    #[inline(always)]
    pub fn prefetch_around(&self, x: f64, y: f64) {
        let stride = self.slots + 1;
        let (rows, x0, x1) = self.clamped_block(x, y);
        for row in rows {
            crate::disk::prefetch(&self.cells[(row * self.nx + x0) * stride]);
            crate::disk::prefetch(&self.cells[(row * self.nx + x1) * stride + stride - 1]);
        }
    }

    /// Asks for the shell centres of the disks in the 3 × 3 block of cells
    /// around the point (x, y) (clamped into the grid; not wrapped: a
    /// hint), reading the cells (which should be in cache by now).
    #[inline(always)]
    pub fn prefetch_centres_around(&self, x: f64, y: f64) {
        let stride = self.slots + 1;
        let (rows, x0, x1) = self.clamped_block(x, y);
        for row in rows {
            for c in row * self.nx + x0..=row * self.nx + x1 {
                let base = c * stride;
                let count = (self.cells[base] as usize).min(self.slots);
                for &k in &self.cells[base + 1..base + 1 + count] {
                    crate::disk::prefetch(&self.centres[k as usize]);
                }
            }
        }
    }

    /// The most disks a 3 × 3 block of cells can hold.
    #[inline(always)]
    pub fn most_around(&self) -> usize {
        self.block * self.slots + self.spilled_len
    }

    /// Asks for huge pages under the cells and centres (`pages.rs`). Cells
    /// of regions no shell has reached may not have been written; collapsing
    /// them costs at most the grid's own size (about 37 bytes a disk), and
    /// the peak measured at N = 10^6 did not change.
    pub(crate) fn advise_huge_pages(&self) {
        crate::pages::advise_huge(&self.cells[..]);
        crate::pages::advise_huge(&self.centres);
        if !self.centres_z.is_empty() {
            crate::pages::advise_huge(&self.centres_z);
        }
    }

    /// Cell c's disks in its order: its slots, then its spilled ones.
    #[cfg(test)]
    fn disks_in(&self, c: usize) -> Vec<u32> {
        let stride = self.slots + 1;
        let count = self.cells[c * stride] as usize;
        let mut disks = self.cells[c * stride + 1..c * stride + 1 + count.min(self.slots)].to_vec();
        disks.extend(self.spilled.get(&(c as u32)).into_iter().flatten());
        assert_eq!(disks.len(), count, "cell {c}'s count");
        disks
    }

    /// Bytes the grid holds.
    pub fn bytes(&self) -> usize {
        let spilled: usize = self.spilled.values().map(|v| v.capacity() * 4 + 48).sum();
        self.cells.bytes() + self.centres.len() * 8 + self.centres_z.len() * 4 + spilled
    }
}

/// The last of the first `len` entries of a row of `S` that is j
/// (`usize::MAX` if none): all `S` compared at once into a bit mask (a
/// fixed number of steps, which vectorises).
#[inline(always)]
fn last_match<const S: usize>(row: &[u32], j: u32, len: usize) -> usize {
    let row: &[u32; S] = row.try_into().expect("a row of S slots");
    let mut bits = 0u32;
    for (k, &item) in row.iter().enumerate() {
        bits |= (((item == j) & (k < len)) as u32) << k;
    }
    if bits == 0 { usize::MAX } else { 31 - bits.leading_zeros() as usize }
}

/// Symmetric neighbour lists. Row i is `inline + 1` u32 in one flat array,
/// [length, neighbour, neighbour, …], so a disk's list and its length are
/// one run of memory. A longer list lives in a spill table of wider rows,
/// the inline row holding the spill row's index; a list moves there when
/// it outgrows the inline row and back when it shrinks into it, keeping
/// its order. Large systems take rows of 7 (32 bytes: 0.7% of the lists
/// spill at N = 10⁶, where the mean is 3.7), half the memory of rows wide
/// enough for every list; small ones, whose table sits in cache anyway,
/// rows of 15 (64 bytes), which no list outgrows in steady state (in the
/// paper's box, 4.6 neighbours on average, 14% of the lists have more than
/// 7, and spilling them cost about 5% of the speed).
#[derive(Clone, Debug)]
pub struct NeighborTable {
    items: LineVec,
    /// Spilled lists, `spill_stride` u32 each (only the first `length`
    /// are entries; the length stays in the inline row).
    spill: Vec<u32>,
    spill_stride: usize,
    /// Spill rows not in use.
    free_spill: Vec<u32>,
    /// Neighbours an inline row holds (its stride is one more).
    inline: usize,
}

/// Disks from which the inline rows are 32 bytes, not 64.
const NARROW_ROWS_FROM: usize = 50_000;

impl NeighborTable {
    /// Lists for n disks, with inline rows of 7 or (below
    /// `NARROW_ROWS_FROM` disks) 15 neighbours.
    pub fn new(n: usize) -> Self {
        NeighborTable::with_inline(n, if n >= NARROW_ROWS_FROM { 7 } else { 15 })
    }

    /// Lists whose inline rows hold `inline` neighbours.
    pub fn with_inline(n: usize, inline: usize) -> Self {
        NeighborTable {
            items: LineVec::zeroed(n * (inline + 1)),
            spill: Vec::new(),
            spill_stride: 2 * (inline + 1),
            free_spill: Vec::new(),
            inline,
        }
    }

    /// Renames every disk: row `new` is old row `order[new]`, its entries
    /// renamed by `new_index`; in place (a spilled list keeps its spill
    /// row).
    pub fn renumber(&mut self, order: &[u32], new_index: &[u32]) {
        let mut done = vec![0u64; order.len().div_ceil(64)];
        crate::state::permute_rows_in_place(&mut self.items[..], self.inline + 1, order, &mut done);
        for i in 0..order.len() {
            for j in self.row_mut(i) {
                *j = new_index[*j as usize];
            }
        }
    }

    /// Where disk i's inline row starts in `items` (its length).
    #[inline(always)]
    fn head(&self, i: usize) -> usize {
        i * (self.inline + 1)
    }

    /// Where disk i's list is: whether in a spill row, its first entry's
    /// index (in `spill` or `items`) and its length.
    #[inline(always)]
    fn locate(&self, i: usize) -> (bool, usize, usize) {
        let start = self.head(i);
        let len = self.items[start] as usize;
        if len <= self.inline {
            (false, start + 1, len)
        } else {
            (true, self.items[start + 1] as usize * self.spill_stride, len)
        }
    }

    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let (spilled, at, len) = self.locate(i);
        if spilled { &self.spill[at..at + len] } else { &self.items[at..at + len] }
    }

    /// The first cell of disk i's inline row (its length).
    #[inline(always)]
    pub fn row_start(&self, i: usize) -> &u32 {
        &self.items[self.head(i)]
    }

    #[inline(always)]
    fn row_mut(&mut self, i: usize) -> &mut [u32] {
        let (spilled, at, len) = self.locate(i);
        if spilled { &mut self.spill[at..at + len] } else { &mut self.items[at..at + len] }
    }

    #[inline(always)]
    pub fn push(&mut self, i: usize, j: u32) {
        let start = self.head(i);
        let len = self.items[start] as usize;
        if len < self.inline {
            self.items[start + 1 + len] = j;
        } else {
            if len == self.inline {
                self.spill_row(i);
            } else if len == self.spill_stride {
                self.grow_spill();
            }
            let at = self.items[start + 1] as usize * self.spill_stride;
            self.spill[at + len] = j;
        }
        self.items[start] += 1;
    }

    /// Makes `row` disk i's whole list (the other disks' lists unchanged).
    #[inline(always)]
    pub fn set_row(&mut self, i: usize, row: &[u32]) {
        let start = self.head(i);
        let spilled = self.items[start] as usize > self.inline;
        if row.len() <= self.inline {
            if spilled {
                self.free_spill.push(self.items[start + 1]);
            }
            self.items[start + 1..start + 1 + row.len()].copy_from_slice(row);
        } else {
            if !spilled {
                self.items[start + 1] = self.take_spill_row();
            }
            while row.len() > self.spill_stride {
                self.grow_spill();
            }
            let at = self.items[start + 1] as usize * self.spill_stride;
            self.spill[at..at + row.len()].copy_from_slice(row);
        }
        self.items[start] = row.len() as u32;
    }

    /// [`NeighborTable::set_row`] for a list of `len` ≤ 8 (`SHORT`) given
    /// in a padded array: where the row is inline and the copy fits, the
    /// array's first 8 (or 7) entries are copied whole, a fixed-size copy
    /// (slots past the length are not entries).
    #[inline(always)]
    pub fn set_short_row(&mut self, i: usize, row: &[u32; SHORT], len: usize) {
        let start = self.head(i);
        if self.items[start] as usize <= self.inline {
            if self.inline >= SHORT {
                self.items[start + 1..start + 1 + SHORT].copy_from_slice(row);
                self.items[start] = len as u32;
                return;
            }
            if self.inline == 7 && len <= 7 {
                self.items[start + 1..start + 8].copy_from_slice(&row[..7]);
                self.items[start] = len as u32;
                return;
            }
        }
        self.set_row(i, &row[..len]);
    }

    /// Removes j from i's list (the last entry takes its place).
    #[inline(always)]
    pub fn remove(&mut self, i: usize, j: u32) {
        let (spilled, at, len) = self.locate(i);
        let mut pos = usize::MAX;
        if spilled {
            for (k, &item) in self.spill[at..at + len].iter().enumerate() {
                pos = if item == j { k } else { pos };
            }
        } else {
            // every slot of the inline row, those past the length masked
            // out: a fixed number of steps, no loop exit to guess
            pos = match self.inline {
                7 => last_match::<7>(&self.items[at..at + 7], j, len),
                15 => last_match::<15>(&self.items[at..at + 15], j, len),
                _ => {
                    for (k, &item) in self.items[at..at + self.inline].iter().enumerate() {
                        pos = if (item == j) & (k < len) { k } else { pos };
                    }
                    pos
                }
            };
        }
        let list = if spilled { &mut self.spill[at..at + len] } else { &mut self.items[at..at + len] };
        if pos != usize::MAX {
            list[pos] = list[len - 1];
            let start = self.head(i);
            if len == self.inline + 1 {
                // back into the inline row, in the same order
                let slot = self.items[start + 1];
                let at = slot as usize * self.spill_stride;
                self.items[start + 1..start + 1 + self.inline].copy_from_slice(&self.spill[at..at + self.inline]);
                self.free_spill.push(slot);
            }
            self.items[start] -= 1;
        }
    }

    /// Moves a full inline row into a spill row.
    fn spill_row(&mut self, i: usize) {
        let start = self.head(i);
        let slot = self.take_spill_row();
        let at = slot as usize * self.spill_stride;
        self.spill[at..at + self.inline].copy_from_slice(&self.items[start + 1..start + 1 + self.inline]);
        self.items[start + 1] = slot;
    }

    fn take_spill_row(&mut self) -> u32 {
        self.free_spill.pop().unwrap_or_else(|| {
            let slot = self.spill.len() / self.spill_stride;
            self.spill.resize(self.spill.len() + self.spill_stride, 0);
            slot as u32
        })
    }

    /// Doubles the width of every spill row (a list longer than any
    /// before).
    fn grow_spill(&mut self) {
        let (old, stride) = (self.spill_stride, 2 * self.spill_stride);
        let rows = self.spill.len() / old;
        let mut spill = vec![0; rows * stride];
        for r in 0..rows {
            spill[r * stride..r * stride + old].copy_from_slice(&self.spill[r * old..(r + 1) * old]);
        }
        self.spill = spill;
        self.spill_stride = stride;
    }

    /// Asks for huge pages under the inline rows (`pages.rs`).
    pub(crate) fn advise_huge_pages(&self) {
        crate::pages::advise_huge(&self.items[..]);
    }

    /// Bytes the table holds.
    pub fn bytes(&self) -> usize {
        self.items.bytes() + (self.spill.capacity() + self.free_spill.capacity()) * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_spills_out_of_its_row_and_back_in_the_same_order() {
        for inline in [7, 15] {
            a_list_spills_and_comes_back(inline);
        }
    }

    fn a_list_spills_and_comes_back(inline: usize) {
        // against a plain Vec per disk doing the same pushes, swap-removes
        // and whole-row writes (of slices and of padded arrays): lengths
        // crossing the inline row both ways, a list outgrowing the spill
        // rows, renumbering
        let n = 5;
        let mut t = NeighborTable::with_inline(n, inline);
        let mut want: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut state = 7u64;
        let mut rand = |m: u64| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) % m
        };
        let mut longest = 0;
        for step in 0..20_000 {
            let i = rand(n as u64) as usize;
            match rand(10) {
                0..=4 => {
                    let j = rand(1000) as u32;
                    t.push(i, j);
                    want[i].push(j);
                }
                5..=7 if !want[i].is_empty() => {
                    let j = want[i][rand(want[i].len() as u64) as usize];
                    t.remove(i, j);
                    let pos = want[i].iter().rposition(|&k| k == j).unwrap();
                    let last = want[i].pop().unwrap();
                    if pos < want[i].len() {
                        want[i][pos] = last;
                    }
                }
                8 => {
                    let row: Vec<u32> = (0..rand(12)).map(|_| rand(1000) as u32).collect();
                    t.set_row(i, &row);
                    want[i] = row;
                }
                _ => {
                    // a short row in a padded array, its pads unlike any entry
                    let len = rand(9) as usize;
                    let padded: [u32; SHORT] = std::array::from_fn(|k| if k < len { rand(1000) as u32 } else { 7777 });
                    t.set_short_row(i, &padded, len);
                    want[i] = padded[..len].to_vec();
                }
            }
            if step == 10_000 {
                // one very long list: the spill rows widen
                for j in 0..70 {
                    t.push(0, j);
                    want[0].push(j);
                }
            }
            longest = longest.max(want[i].len());
            for (k, row) in want.iter().enumerate() {
                assert_eq!(t.of(k), &row[..], "step {step}, disk {k}");
            }
        }
        assert!(longest > 70 && t.spill_stride > 70);
        // renumbering renames and moves rows, spilled or not
        let order = [3u32, 0, 4, 1, 2];
        let mut new_index = [0u32; 5];
        for (new, &old) in order.iter().enumerate() {
            new_index[old as usize] = new as u32;
        }
        let renamed: Vec<Vec<u32>> = want.iter().map(|r| r.iter().map(|&j| j % 5).collect()).collect();
        for (i, row) in renamed.iter().enumerate() {
            t.set_row(i, row);
        }
        t.renumber(&order, &new_index);
        for (new, &old) in order.iter().enumerate() {
            let expect: Vec<u32> = renamed[old as usize].iter().map(|&j| new_index[j as usize]).collect();
            assert_eq!(t.of(new), &expect[..]);
        }
    }

    #[test]
    fn grid_finds_neighbours_across_the_periodic_seam() {
        let mut g = ShellGrid::new(4, 10.0, 10.0, 2.0, true);
        let xs = [(0, 0.5), (1, 9.5), (2, 5.0), (3, 0.7)];
        for (i, x) in xs {
            g.insert(i, g.cell_at(x, 5.0), [x as f32, 5.0]);
        }
        let mut seen = vec![];
        g.for_each_around(g.cell_at(0.5, 5.0), |k, _| seen.push(k));
        seen.sort();
        assert_eq!(seen, vec![0, 1, 3]);
        assert!(g.remove(0, g.cell_at(0.5, 5.0)));
        assert!(!g.remove(0, g.cell_at(0.5, 5.0)), "a disk is removed once");
        seen.clear();
        g.for_each_around(g.cell_at(0.5, 5.0), |k, _| seen.push(k));
        seen.sort();
        assert_eq!(seen, vec![1, 3]);
        assert!(g.remove(3, g.cell_at(0.7, 5.0)));
        assert!(g.remove(1, g.cell_at(9.5, 5.0)));
        seen.clear();
        g.for_each_around(g.cell_at(0.5, 5.0), |k, _| seen.push(k));
        assert!(seen.is_empty());
    }

    #[test]
    fn gathering_the_cells_first_keeps_the_scan_order() {
        // the same grid grown past the gathered widths (the scan cell by
        // cell) lists the same disks in the same order, around every cell,
        // both boundaries, cells of 7 slots (from WIDE_CELLS_BELOW disks)
        // and of 15 (below)
        use rand::rngs::Xoshiro256PlusPlus;
        use rand::{RngExt, SeedableRng};
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for (n, slots) in [(WIDE_CELLS_BELOW, FIRST_SLOTS), (2000, WIDE_SLOTS)] {
            for periodic in [false, true] {
                let mut g = ShellGrid::new(n, 20.0, 20.0, 2.0, periodic);
                assert_eq!(g.slots, slots);
                let mut i = 0;
                for cell in 0..100 {
                    for _ in 0..rng.random_range(0..=slots) {
                        g.insert(i, cell, [i as f32, 0.0]);
                        i += 1;
                    }
                }
                let mut wide = g.clone();
                while wide.slots <= WIDE_SLOTS {
                    wide.grow();
                }
                let mut longest = 0;
                for cell in 0..100 {
                    let (mut a, mut b) = (vec![], vec![]);
                    g.for_each_around(cell, |k, c| a.push((k, c)));
                    wide.for_each_around(cell, |k, c| b.push((k, c)));
                    assert_eq!(a, b, "around cell {cell}");
                    longest = longest.max(a.len());
                }
                assert!(longest > 5 * slots, "{longest}");
            }
        }
    }

    #[test]
    fn a_full_cell_grows_the_grid_and_keeps_every_disk() {
        let mut g = ShellGrid::new(100, 10.0, 10.0, 2.0, false);
        let cell = g.cell_at(5.0, 5.0);
        for i in 0..40 {
            g.insert(i, cell, [5.0, i as f32 * 0.01 + 5.0]);
        }
        g.insert(99, g.cell_at(0.1, 0.1), [0.1, 0.1]);
        let mut seen = vec![];
        g.for_each_around(cell, |k, c| {
            assert_eq!(c, [5.0, k as f32 * 0.01 + 5.0], "each disk's centre comes with it");
            seen.push(k)
        });
        seen.sort();
        assert_eq!(seen, (0..40).collect::<Vec<u32>>());
        // a narrow periodic grid lists each column once
        let mut narrow = ShellGrid::new(8, 3.0, 10.0, 2.0, true);
        narrow.insert(7, narrow.cell_at(0.5, 5.0), [0.5, 5.0]);
        let mut seen = vec![];
        narrow.for_each_around(narrow.cell_at(0.5, 5.0), |k, _| seen.push(k));
        assert_eq!(seen, vec![7]);
    }

    #[test]
    fn a_cell_past_its_slots_spills_and_keeps_the_order_of_one_list() {
        // a few cells filled past their seven slots, disks taken out and put
        // back at random: each cell lists its disks as one list would (an
        // insert appends, a removal moves the last disk into the gap), the
        // grid does not grow, and the scan around every cell lists what a
        // grid grown to hold them all in its slots lists
        use rand::rngs::Xoshiro256PlusPlus;
        use rand::{RngExt, SeedableRng};
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for periodic in [false, true] {
            let n = WIDE_CELLS_BELOW;
            let mut g = ShellGrid::new(n, 20.0, 20.0, 2.0, periodic);
            assert_eq!((g.slots, g.cells()), (FIRST_SLOTS, (10, 10)));
            let hot = [0, 37, 38, 99];
            let mut model: Vec<Vec<u32>> = vec![vec![]; 100];
            let mut cell_of = vec![usize::MAX; n];
            let mut most_spilled = 0;
            for step in 0..4000 {
                let i = rng.random_range(0..200usize);
                if cell_of[i] == usize::MAX {
                    let cell = if rng.random_range(0..4) == 0 { rng.random_range(0..100) } else { hot[i % 4] };
                    if model[cell].len() >= FIRST_SLOTS + 4 {
                        continue;
                    }
                    g.insert(i, cell, [i as f32, step as f32]);
                    model[cell].push(i as u32);
                    cell_of[i] = cell;
                } else {
                    let cell = cell_of[i];
                    assert!(g.remove(i, cell), "disk {i} in cell {cell}");
                    assert!(!g.remove(i, cell), "disk {i} removed twice");
                    let pos = model[cell].iter().position(|&k| k == i as u32).unwrap();
                    model[cell].swap_remove(pos);
                    cell_of[i] = usize::MAX;
                }
                assert_eq!(g.slots, FIRST_SLOTS, "spilled disks do not grow the grid");
                most_spilled = most_spilled.max(g.spilled_len);
                if step % 97 == 0 {
                    let mut wide = g.clone();
                    wide.grow();
                    assert_eq!(wide.spilled_len, 0);
                    for (c, disks) in model.iter().enumerate() {
                        assert_eq!(&g.disks_in(c), disks, "cell {c}, step {step}");
                        assert_eq!(&wide.disks_in(c), disks, "grown, cell {c}, step {step}");
                        let (mut a, mut b) = (vec![], vec![]);
                        g.for_each_around(c, |k, m| a.push((k, m)));
                        wide.for_each_around(c, |k, m| b.push((k, m)));
                        assert_eq!(a, b, "around cell {c}, step {step}");
                        assert!(a.len() <= g.most_around());
                    }
                }
            }
            assert!(most_spilled >= 8, "{most_spilled}");
            // past SPILL_FREE spilled entries in 100 cells the grid grows,
            // and a cell keeps its order
            let mut i = 200;
            while g.slots == FIRST_SLOTS {
                g.insert(i, 55, [0.0, 0.0]);
                model[55].push(i as u32);
                i += 1;
            }
            assert_eq!(g.slots, WIDE_SLOTS);
            assert!(g.spilled_len <= SPILL_FREE, "{}", g.spilled_len);
            for (c, disks) in model.iter().enumerate() {
                assert_eq!(&g.disks_in(c), disks, "after growing, cell {c}");
            }
        }
    }
}
