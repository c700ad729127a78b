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

/// Shell centres binned in a grid of cells, each with its precomputed list of
/// (distinct) neighbouring cells, 3 × 3 around it with x wrapping when
/// periodic. All cells share one flat array with a fixed number of slots per
/// cell, in row-major order, so a scan of three cells in a row reads
/// consecutive memory instead of chasing pointers (grown, rarely, when a
/// cell overflows).
#[derive(Clone, Debug)]
pub struct ShellGrid {
    nx: usize,
    ny: usize,
    inv_cell_w: f64,
    inv_cell_h: f64,
    slots: usize,
    members: Vec<Member>,
    counts: Vec<u32>,
    /// (cell, slot in that cell) of each particle, or NONE.
    place: Vec<(u32, u32)>,
    around: Vec<[u32; 9]>,
    around_len: Vec<u8>,
}

/// A particle's shell centre, stored in its cell.
#[derive(Clone, Copy, Debug, Default)]
pub struct Member {
    pub x: f32,
    pub y: f32,
    pub id: u32,
}

pub const NONE: u32 = u32::MAX;

impl ShellGrid {
    pub fn new(n: usize, width: f64, height: f64, min_side: f64, periodic_x: bool) -> Self {
        let nx = ((width / min_side).floor() as usize).max(1);
        let ny = ((height / min_side).floor() as usize).max(1);
        let mut around = vec![[NONE; 9]; nx * ny];
        let mut around_len = vec![0u8; nx * ny];
        for cy in 0..ny {
            for cx in 0..nx {
                let c = cy * nx + cx;
                let mut list: Vec<u32> = Vec::with_capacity(9);
                for dy in -1i64..=1 {
                    let yy = cy as i64 + dy;
                    if yy < 0 || yy >= ny as i64 {
                        continue;
                    }
                    for dx in -1i64..=1 {
                        let mut xx = cx as i64 + dx;
                        if periodic_x {
                            xx = xx.rem_euclid(nx as i64);
                        } else if xx < 0 || xx >= nx as i64 {
                            continue;
                        }
                        let k = (yy as usize * nx + xx as usize) as u32;
                        if !list.contains(&k) {
                            list.push(k);
                        }
                    }
                }
                around_len[c] = list.len() as u8;
                around[c][..list.len()].copy_from_slice(&list);
            }
        }
        let slots = 8;
        ShellGrid {
            nx,
            ny,
            inv_cell_w: nx as f64 / width,
            inv_cell_h: ny as f64 / height,
            slots,
            members: vec![Member::default(); nx * ny * slots],
            counts: vec![0; nx * ny],
            place: vec![(NONE, NONE); n],
            around,
            around_len,
        }
    }

    /// The cell of a point; points outside the box go to the nearest edge cell.
    #[inline]
    pub fn cell_at(&self, x: f64, y: f64) -> usize {
        let cx = ((x * self.inv_cell_w) as isize).clamp(0, self.nx as isize - 1) as usize;
        let cy = ((y * self.inv_cell_h) as isize).clamp(0, self.ny as isize - 1) as usize;
        cy * self.nx + cx
    }

    pub fn cells(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Empties every cell, keeping the layout.
    pub fn clear(&mut self) {
        self.counts.iter_mut().for_each(|c| *c = 0);
        self.place.iter_mut().for_each(|p| *p = (NONE, NONE));
    }

    #[inline]
    pub fn contains(&self, i: usize) -> bool {
        self.place[i].0 != NONE
    }

    #[inline]
    pub fn insert(&mut self, i: usize, cell: usize, x: f32, y: f32) {
        if self.counts[cell] as usize == self.slots {
            self.grow();
        }
        let slot = self.counts[cell] as usize;
        self.members[cell * self.slots + slot] = Member { x, y, id: i as u32 };
        self.counts[cell] += 1;
        self.place[i] = (cell as u32, slot as u32);
    }

    #[inline]
    pub fn remove(&mut self, i: usize) {
        let (cell, slot) = self.place[i];
        let (cell, slot) = (cell as usize, slot as usize);
        let last = self.counts[cell] as usize - 1;
        if slot != last {
            let moved = self.members[cell * self.slots + last];
            self.members[cell * self.slots + slot] = moved;
            self.place[moved.id as usize].1 = slot as u32;
        }
        self.counts[cell] -= 1;
        self.place[i] = (NONE, NONE);
    }

    fn grow(&mut self) {
        let slots = 2 * self.slots;
        let mut members = vec![Member::default(); self.counts.len() * slots];
        for (c, &count) in self.counts.iter().enumerate() {
            let count = count as usize;
            members[c * slots..c * slots + count]
                .copy_from_slice(&self.members[c * self.slots..c * self.slots + count]);
        }
        self.members = members;
        self.slots = slots;
    }

    /// Calls `f` for every shell centre in the cells around `cell`.
    #[inline]
    pub fn for_each_around(&self, cell: usize, mut f: impl FnMut(&Member)) {
        let len = self.around_len[cell] as usize;
        for &c in &self.around[cell][..len] {
            let c = c as usize;
            let start = c * self.slots;
            for m in &self.members[start..start + self.counts[c] as usize] {
                f(m);
            }
        }
    }
}

/// Symmetric neighbour lists in one flat array with a fixed stride, grown
/// (rarely, never in steady state) when a disk gains more neighbours than fit.
#[derive(Clone, Debug)]
pub struct NeighborTable {
    stride: usize,
    len: Vec<u32>,
    items: Vec<u32>,
}

impl NeighborTable {
    pub fn new(n: usize, stride: usize) -> Self {
        NeighborTable { stride, len: vec![0; n], items: vec![0; n * stride] }
    }

    /// The same lists with particle k renamed `new_index[k]`.
    pub fn renumbered(&self, order: &[u32], new_index: &[u32]) -> NeighborTable {
        let mut table = NeighborTable::new(self.len.len(), self.stride);
        for (new, &old) in order.iter().enumerate() {
            for &j in self.of(old as usize) {
                table.push(new, new_index[j as usize]);
            }
        }
        table
    }

    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let start = i * self.stride;
        &self.items[start..start + self.len[i] as usize]
    }

    #[inline]
    pub fn push(&mut self, i: usize, j: u32) {
        if self.len[i] as usize == self.stride {
            self.grow();
        }
        self.items[i * self.stride + self.len[i] as usize] = j;
        self.len[i] += 1;
    }

    /// Adds the pair (i, j) to both lists when `linked`, without a branch on
    /// it (whether two shells meet is unpredictable; mispredictions cost more
    /// than the two stores).
    #[inline(always)]
    pub fn link_if(&mut self, i: usize, j: usize, linked: bool) {
        if self.len[i] as usize == self.stride || self.len[j] as usize == self.stride {
            self.grow();
        }
        let (li, lj) = (self.len[i] as usize, self.len[j] as usize);
        self.items[i * self.stride + li] = j as u32;
        self.items[j * self.stride + lj] = i as u32;
        self.len[i] += linked as u32;
        self.len[j] += linked as u32;
    }

    /// Removes j from i's list (order within a list is not kept). The scan
    /// runs over the whole (short) list, without an early exit to mispredict.
    #[inline]
    pub fn remove(&mut self, i: usize, j: u32) {
        let start = i * self.stride;
        let len = self.len[i] as usize;
        let list = &mut self.items[start..start + len];
        let mut pos = usize::MAX;
        for (k, &item) in list.iter().enumerate() {
            pos = if item == j { k } else { pos };
        }
        if pos != usize::MAX {
            list[pos] = list[len - 1];
            self.len[i] -= 1;
        }
    }

    /// Removes i from the lists of all its neighbours and empties its own.
    #[inline]
    pub fn detach(&mut self, i: usize) {
        let start = i * self.stride;
        for k in 0..self.len[i] as usize {
            let j = self.items[start + k];
            self.remove(j as usize, i as u32);
        }
        self.len[i] = 0;
    }

    fn grow(&mut self) {
        let n = self.len.len();
        let stride = self.stride * 2;
        let mut items = vec![0; n * stride];
        for i in 0..n {
            let len = self.len[i] as usize;
            items[i * stride..i * stride + len].copy_from_slice(self.of(i));
        }
        self.items = items;
        self.stride = stride;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_grows_and_removes() {
        let mut t = NeighborTable::new(3, 2);
        for j in 0..5 {
            t.push(1, j);
        }
        t.push(0, 9);
        assert_eq!(t.of(1).len(), 5);
        assert_eq!(t.of(0), &[9]);
        t.remove(1, 2);
        let mut l = t.of(1).to_vec();
        l.sort();
        assert_eq!(l, vec![0, 1, 3, 4]);
    }

    #[test]
    fn grid_finds_neighbours_across_the_periodic_seam() {
        let mut g = ShellGrid::new(4, 10.0, 10.0, 2.0, true);
        for (i, x) in [(0, 0.5), (1, 9.5), (2, 5.0), (3, 0.7)] {
            g.insert(i, g.cell_at(x, 5.0), x as f32, 5.0);
        }
        let mut seen = vec![];
        g.for_each_around(g.cell_at(0.5, 5.0), |m| seen.push(m.id));
        seen.sort();
        assert_eq!(seen, vec![0, 1, 3]);
        g.remove(0);
        seen.clear();
        g.for_each_around(g.cell_at(0.5, 5.0), |m| seen.push(m.id));
        seen.sort();
        assert_eq!(seen, vec![1, 3]);
        g.remove(3);
        g.remove(1);
        seen.clear();
        g.for_each_around(g.cell_at(0.5, 5.0), |m| seen.push(m.id));
        assert!(seen.is_empty());
    }
}
