//! Neighbour shells and the spatial order of the disks: the bookkeeping
//! that replaces cell crossings (ARCHITECTURE.md, "The engine's design").
//!
//! Each disk owns a square shell of half-side s centred ahead of it when
//! built; disks whose shells come within their contact distance are
//! neighbours (symmetric lists). Leaving the shell is the only bookkeeping
//! event. Every 50 events per disk (`RENUMBER_EVERY`) the disks are renumbered
//! along a Z-order curve of their shell cells, so that disks near in space
//! are near in memory.

use crate::dim::{DepthData, Dim};
use crate::disk::{EV_RECHECK, prefetch, prefetch_record};
use crate::flight::{time_to_fall, time_to_leave_linear, time_to_rise, wrap};
use crate::kind::ParticleKind;
use crate::neighbors::{SHORT, padded};
use crate::simulation::Simulation;

/// How far ahead of a disk its new shell is centred, as a fraction of the
/// shell's half-side (0: centred on the disk).
pub(crate) const SHELL_LEAD: f64 = 0.9;

/// Where a shell built for a disk at (x, y) with velocity (vx, vy) is
/// centred: `lead` (`SHELL_LEAD` × the half-side) ahead along the velocity,
/// in units of its faster component, so that a straight path crosses more
/// of the square before the next rebuild. The rebuild's rule, and the
/// prefetching's guess of it.
#[inline(always)]
pub(crate) fn centre_ahead(x: f64, y: f64, vx: f64, vy: f64, lead: f64) -> (f64, f64) {
    let lead = lead / vx.abs().max(vy.abs()).max(1e-300);
    (x + lead * vx, y + lead * vy)
}

/// For two lists padded to [`SHORT`] entries: whether each entry of `a` is
/// in `b`, and each entry of `b` in `a` (every pair compared: a fixed
/// number of steps, which vectorises).
#[inline(always)]
fn membership(a: &[u32; SHORT], b: &[u32; SHORT]) -> ([bool; SHORT], [bool; SHORT]) {
    let mut a_in_b = [false; SHORT];
    let mut b_in_a = [false; SHORT];
    for l in 0..SHORT {
        for k in 0..SHORT {
            a_in_b[k] |= a[k] == b[l];
            b_in_a[k] |= b[k] == a[l];
        }
    }
    (a_in_b, b_in_a)
}

/// The pad of the old list [`short_diff`] compares: no disk's index.
const OLD_PAD: u32 = u32::MAX;
/// The pad of the new list: no disk's index, nor the old list's pad.
const NEW_PAD: u32 = u32::MAX - 1;

/// What a rebuild changes: the neighbours gained (in the new list's order)
/// and lost (in the old list's), the first `n_gained` and `n_lost` of each.
struct Diff {
    gained: [u32; SHORT],
    n_gained: usize,
    lost: [u32; SHORT],
    n_lost: usize,
}

/// The entries of `new` (its first `count`, the rest [`NEW_PAD`]) not in
/// `old`, and those of `old` not in `new`, both at most [`SHORT`] long, in
/// a fixed number of steps: no branch on the lists' contents.
#[inline(always)]
fn short_diff(old: &[u32], new: &[u32; SHORT], count: usize) -> Diff {
    let a: [u32; SHORT] = padded(old, OLD_PAD);
    let (a_in_b, b_in_a) = membership(&a, new);
    let mut d = Diff { gained: [0; SHORT], n_gained: 0, lost: [0; SHORT], n_lost: 0 };
    for k in 0..SHORT {
        d.gained[d.n_gained % SHORT] = new[k];
        d.n_gained += ((k < count) & !b_in_a[k]) as usize;
        d.lost[d.n_lost % SHORT] = a[k];
        d.n_lost += ((k < old.len()) & !a_in_b[k]) as usize;
    }
    d
}

/// Whether a short list holds j (a whole pass without an early exit: the
/// lists are a few entries long, and the loop vectorises).
#[inline(always)]
fn holds(list: &[u32], j: u32) -> bool {
    list.iter().fold(false, |found, &k| found | (k == j))
}

/// Where a sphere's new shell is centred: [`centre_ahead`] in 3D, the
/// lead in units of the fastest of the three components.
#[inline(always)]
pub(crate) fn centre_ahead_3d(p: [f64; 3], v: [f64; 3], lead: f64) -> [f64; 3] {
    let lead = lead / v[0].abs().max(v[1].abs()).max(v[2].abs()).max(1e-300);
    [p[0] + lead * v[0], p[1] + lead * v[1], p[2] + lead * v[2]]
}

/// Interleaves the bits of x, y and z, 10 each (Z-order curve in 3D).
fn morton_3d(x: u32, y: u32, z: u32) -> u32 {
    fn spread(v: u32) -> u32 {
        let mut v = v & 0x3ff;
        v = (v | (v << 16)) & 0x0300_00ff;
        v = (v | (v << 8)) & 0x0300_f00f;
        v = (v | (v << 4)) & 0x030c_30c3;
        v = (v | (v << 2)) & 0x0924_9249;
        v
    }
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

/// Interleaves the bits of x and y (Z-order curve).
fn morton(x: u32, y: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_FFFF_0000_FFFF;
        v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
        v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        v
    }
    spread(x) | (spread(y) << 1)
}

/// A coordinate moved back into [0, length) after a step out of it.
#[inline(always)]
fn wrap_once(x: &mut f64, length: f64) {
    if *x >= length {
        *x -= length;
    } else if *x < 0.0 {
        *x += length;
    }
}

impl<K: ParticleKind, D: Dim> Simulation<K, D> {
    /// Gives disk i a new shell centred on where it is now, and refreshes
    /// the neighbour lists on both sides.
    #[inline(always)]
    pub(crate) fn rebuild_shell(&mut self, i: usize) {
        if self.periodic_any {
            let (w, h, depth) = (self.params.width, self.params.height, self.depth);
            let (px, py, pz) = (self.periodic, self.periodic_y, self.periodic_z);
            let d = self.disk_mut(i);
            if px {
                wrap_once(&mut d.x, w);
            }
            if py {
                wrap_once(&mut d.y, h);
            }
            if D::THREE && pz {
                let mut z = d.depth.z();
                wrap_once(&mut z, depth);
                d.depth.set_z(z);
            }
        }
        let old_cell = self.cell_of(i);
        let d = *self.disk(i);
        let vx = self.vx(i);
        let was_there = self.grid.remove(i, old_cell);
        debug_assert!(was_there || self.state.counters.events == 0, "only the first shells are new");
        // centre the shell ahead of the disk, kept unwrapped next to it
        // (wrapped only to find its cell)
        let lead = SHELL_LEAD * self.params.shell;
        let c32 = if D::THREE {
            let [cx, cy, cz] = centre_ahead_3d([d.x, d.y, d.depth.z()], [vx, d.vy, d.depth.vz()], lead);
            self.disk_mut(i).depth.set_shell_z(cz as f32);
            self.grid.set_centre_z(i, cz as f32);
            [cx as f32, cy as f32]
        } else {
            let (cx, cy) = centre_ahead(d.x, d.y, vx, d.vy, lead);
            [cx as f32, cy as f32]
        };
        self.disk_mut(i).shell = c32;
        let c = self.shell_centre(i);
        let cell = self.cell_of(i);
        self.grid.insert(i, cell, c32);
        if !self.params.pair_collisions {
            self.predict_shell(i);
            self.repredict_cut_wall_search(i);
            self.schedule(i);
            return;
        }
        // the new neighbours, then only the changes written to the others'
        // lists: most neighbours stay (the shell moves about a disk
        // diameter), and their rows are not touched at all
        let mut scratch = std::mem::take(&mut self.new_neighbors);
        let count = self.find_neighbors(i, cell, c, &mut scratch);
        if count <= SHORT && self.neighbors.of(i).len() <= SHORT {
            self.relink_short(i, &scratch[..count]);
        } else {
            self.relink(i, &scratch[..count]);
        }
        self.new_neighbors = scratch;
        self.repredict_cut_wall_search(i);
        self.schedule(i);
    }

    /// Disk i's new list is `new`: the neighbours it lost and gained are
    /// found, i taken out of the lost ones' rows and put into the gained
    /// ones', the list written, and the pairs with the gained neighbours
    /// predicted (with its shell exit). Any lengths.
    #[inline(always)]
    fn relink(&mut self, i: usize, new: &[u32]) {
        let mut old = std::mem::take(&mut self.old_neighbors);
        old.clear();
        old.extend_from_slice(self.neighbors.of(i));
        // the neighbours gained, in the new list's order; at large N their
        // rows and records are asked for now, to arrive while the lost ones
        // are taken out
        let mut gained = std::mem::take(&mut self.gained_neighbors);
        gained.clear();
        gained.extend(new.iter().copied().filter(|&j| !holds(&old, j)));
        self.prefetch_gained(&gained);
        for &j in &old {
            if !holds(new, j) {
                self.neighbors.remove(j as usize, i as u32);
            }
        }
        for &j in &gained {
            self.neighbors.push(j as usize, i as u32);
        }
        self.neighbors.set_row(i, new);
        self.predict_shell(i);
        self.predict_new_pairs(i, &gained);
        self.old_neighbors = old;
        self.gained_neighbors = gained;
    }

    /// [`Simulation::relink`] for an old and a new list of at most
    /// [`SHORT`] disks each, the common case: each list in a fixed array,
    /// every entry of one compared with every entry of the other at once (a
    /// fixed number of steps, so no branch waits on the lists' lengths or
    /// contents), and the same edits in the same order.
    #[inline(always)]
    fn relink_short(&mut self, i: usize, new: &[u32]) {
        let count = new.len();
        let b = padded(new, NEW_PAD);
        let Diff { gained, n_gained, lost, n_lost } = short_diff(self.neighbors.of(i), &b, count);
        let gained = &gained[..n_gained];
        self.prefetch_gained(gained);
        for &j in &lost[..n_lost] {
            self.neighbors.remove(j as usize, i as u32);
        }
        for &j in gained {
            self.neighbors.push(j as usize, i as u32);
        }
        self.neighbors.set_short_row(i, &b, count);
        self.predict_shell(i);
        self.predict_new_pairs(i, gained);
    }

    /// At large N, asks for the rows and records of a rebuild's gained
    /// neighbours, which it is about to edit and read.
    #[inline(always)]
    fn prefetch_gained(&self, gained: &[u32]) {
        if self.prefetch {
            for &j in gained {
                prefetch(self.neighbors.row_start(j as usize));
                prefetch_record(self.disk(j as usize));
            }
        }
    }

    /// After a rebuild the disk has a new horizon: a moving wall's search
    /// that ended at the old one (a look-again event) is done again.
    fn repredict_cut_wall_search(&mut self, i: usize) {
        if self.moving_wall && self.state.disks.events[i].wall_kind == EV_RECHECK {
            self.predict_walls(i);
        }
    }

    /// The disks k whose shells overlap disk i's (shell centre `c`, in grid
    /// cell `cell`), in the grid's scan order: written to the start of
    /// `out` (lengthened when the grid has grown), their number returned.
    fn find_neighbors(&self, i: usize, cell: usize, c: [f64; 2], out: &mut Vec<u32>) -> usize {
        // spheres whose block of cells is away from every periodic seam
        // (`ShellGrid::interior`) need no image: no candidate's centre is
        // stored across one
        let wrap = !D::THREE || !self.grid.interior(cell);
        match (self.periodic_y, wrap) {
            (true, true) => self.find_neighbors_in::<true, true>(i, cell, c, out),
            (false, true) => self.find_neighbors_in::<false, true>(i, cell, c, out),
            (true, false) => self.find_neighbors_in::<true, false>(i, cell, c, out),
            (false, false) => self.find_neighbors_in::<false, false>(i, cell, c, out),
        }
    }

    /// [`Simulation::find_neighbors`], y periodic (`PY`) or not, images
    /// looked for (`WRAP`) or not.
    #[inline(always)]
    fn find_neighbors_in<const PY: bool, const WRAP: bool>(
        &self,
        i: usize,
        cell: usize,
        c: [f64; 2],
        out: &mut Vec<u32>,
    ) -> usize {
        let reach = 2.0 * self.params.shell;
        let (w, h, depth) = (self.params.width, self.params.height, self.depth);
        let (periodic, periodic_z) = (WRAP && self.periodic, WRAP && self.periodic_z);
        let cz = self.disk(i).depth.shell_z() as f64;
        let kind = &self.state.disks.kind;
        // the candidates first, into `out` itself; then, branch-free, every
        // candidate is written back over them, the count moving on only for
        // a neighbour (so a write never passes the candidate read)
        if out.len() <= self.grid.most_around() {
            out.resize(self.grid.most_around() + 1, 0);
        }
        // (the planar scan for a 2D box with walls above and below; the
        // general one, layers and y wrapped, else)
        let candidates =
            if PY || D::THREE { self.grid.gather_general(cell, out) } else { self.grid.gather_around(cell, out) };
        let out = &mut out[..candidates];
        let mut found = 0;
        for at in 0..candidates {
            let k = out[at];
            let m = self.grid.centre(k);
            let mut dx = (c[0] - m[0] as f64).abs();
            if periodic {
                dx = wrap(dx, w);
                dx = dx.min(w - dx);
            }
            // two centres each within `shell` of a square's middle can touch
            // only if the gap between the squares grown by 2·shell is below
            // their contact distance
            let ex = (dx - reach).max(0.0);
            let mut dy = (c[1] - m[1] as f64).abs();
            if PY && WRAP {
                dy = wrap(dy, h);
                dy = dy.min(h - dy);
            }
            let ey = (dy - reach).max(0.0);
            let mut gap = ex * ex + ey * ey;
            if D::THREE {
                let mut dz = (cz - self.grid.centre_z(k) as f64).abs();
                if periodic_z {
                    dz = wrap(dz, depth);
                    dz = dz.min(depth - dz);
                }
                let ez = (dz - reach).max(0.0);
                gap += ez * ez;
            }
            let contact = kind.contact(i, k as usize);
            out[found] = k;
            found += ((k as usize != i) & (gap < contact * contact * (1.0 + 1e-9))) as usize;
        }
        found
    }

    /// Puts disk i's current shell into the grid and links it with the
    /// shells already there.
    pub(crate) fn insert_shell(&mut self, i: usize) {
        let c = self.shell_centre(i);
        let cell = self.cell_of(i);
        self.grid.insert(i, cell, self.disk(i).shell);
        if D::THREE {
            self.grid.set_centre_z(i, self.disk(i).depth.shell_z());
        }
        if self.params.pair_collisions {
            let mut scratch = std::mem::take(&mut self.new_neighbors);
            let count = self.find_neighbors(i, cell, c, &mut scratch);
            for &k in &scratch[..count] {
                self.neighbors.push(i, k);
                self.neighbors.push(k as usize, i as u32);
            }
            self.new_neighbors = scratch;
        }
    }

    /// Renumbers the disks along a Z-order curve of their shell cells, so
    /// that disks near in space are near in memory and an event touches few
    /// cache lines. Flows (convection rolls) scramble any order within a few
    /// cycles; doing this every few dozen events per disk costs about 1%.
    /// The trajectory does not depend on the numbering.
    pub(crate) fn renumber_spatially(&mut self) {
        let n = self.n();
        let (nx, ny) = self.grid.cells();
        let nz = self.grid.layers();
        // keys of 32 bits: cell coordinates of 16 bits each (a grid more
        // than 65536 cells across is coarsened for the key alone), 10 each
        // in 3D
        let bits = if D::THREE { 10 } else { 16 };
        let shift = (usize::BITS - (nx.max(ny).max(nz) - 1).leading_zeros()).saturating_sub(bits);
        // one buffer of 2N u32 (8 bytes a disk at the peak): sorted as
        // (key, index) pairs, then reused as the order and its inverse
        let mut buf = vec![0u32; 2 * n];
        let (pairs, _) = buf.as_chunks_mut::<2>();
        for (i, pair) in pairs.iter_mut().enumerate() {
            let cell = self.cell_of(i);
            let key = if D::THREE {
                let (x, y, z) = (cell % nx, (cell / nx) % ny, cell / (nx * ny));
                morton_3d((x >> shift) as u32, (y >> shift) as u32, (z >> shift) as u32)
            } else {
                morton(((cell % nx) >> shift) as u32, ((cell / nx) >> shift) as u32) as u32
            };
            *pair = [key, i as u32];
        }
        pairs.sort_unstable();
        // the indices, in order, into the first half (read ahead of the
        // writes), and the inverse permutation into the second
        for k in 0..n {
            buf[k] = buf[2 * k + 1];
        }
        let (order, new_index) = buf.split_at_mut(n);
        for (new, &old) in order.iter().enumerate() {
            new_index[old as usize] = new as u32;
        }
        self.renumber_as(order, new_index);
    }

    /// Renumbers the disks: new disk k is old disk `order[k]`. The ground
    /// state is permuted as one set; the derived indexes are renamed or
    /// rebuilt.
    #[cfg(test)]
    pub(crate) fn renumber(&mut self, order: &[u32]) {
        let mut new_index = vec![0u32; self.n()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old as usize] = new as u32;
        }
        self.renumber_as(order, &new_index);
    }

    /// The same, given the inverse permutation too (`new_index[order[k]] = k`).
    fn renumber_as(&mut self, order: &[u32], new_index: &[u32]) {
        let n = self.n();
        self.state.disks.permute(order, new_index);
        self.neighbors.renumber(order, new_index);
        self.grid.clear();
        for i in 0..n {
            let cell = self.cell_of(i);
            self.grid.insert(i, cell, self.disk(i).shell);
            if D::THREE {
                self.grid.set_centre_z(i, self.disk(i).depth.shell_z());
            }
        }
        self.schedule_all();
    }

    #[inline(always)]
    pub(crate) fn shell_centre(&self, i: usize) -> [f64; 2] {
        let c = self.disk(i).shell;
        [c[0] as f64, c[1] as f64]
    }

    /// The grid cell of a shell centre (centres stay unwrapped next to their
    /// disk; only the cell is found on the wrapped x).
    #[inline(always)]
    pub(crate) fn shell_cell(&self, c: [f64; 2]) -> usize {
        let x = if self.periodic { wrap(c[0], self.params.width) } else { c[0] };
        self.grid.cell_at(x, c[1])
    }

    /// The grid cell of disk i's shell centre, each periodic coordinate
    /// wrapped (in 2D with walls above and below, [`Simulation::shell_cell`]).
    #[inline(always)]
    pub(crate) fn cell_of(&self, i: usize) -> usize {
        let c = self.shell_centre(i);
        if !D::THREE && !self.periodic_y {
            return self.shell_cell(c);
        }
        let x = if self.periodic { wrap(c[0], self.params.width) } else { c[0] };
        let y = if self.periodic_y { wrap(c[1], self.params.height) } else { c[1] };
        if D::THREE {
            let z = self.disk(i).depth.shell_z() as f64;
            let z = if self.periodic_z { wrap(z, self.depth) } else { z };
            self.grid.cell_at_3d(x, y, z)
        } else {
            self.grid.cell_at(x, y)
        }
    }

    /// When disk i leaves its square shell.
    #[inline(always)]
    pub(crate) fn predict_shell(&mut self, i: usize) {
        let d = *self.disk(i);
        let vx = self.vx(i);
        let g = self.params.gravity;
        let s = self.params.shell;
        let c = self.shell_centre(i);
        let mut t_shell = time_to_leave_linear(d.x, vx, c[0] - s, c[0] + s)
            .min(time_to_rise(c[1] + s - d.y, d.vy, g))
            .min(time_to_fall(d.y - (c[1] - s), d.vy, g));
        if D::THREE {
            let cz = d.depth.shell_z() as f64;
            t_shell = t_shell.min(time_to_leave_linear(d.depth.z(), d.depth.vz(), cz - s, cz + s));
        }
        self.state.disks.events[i].shell = self.state.now + t_shell;
    }

    /// After a shell rebuild: the pairs with the neighbours disk i did not
    /// have before (`gained`, in the order of its new list) can only come
    /// earlier than the pair event it has; its trajectory did not change.
    fn predict_new_pairs(&mut self, i: usize, gained: &[u32]) {
        let d = *self.disk(i);
        let now = self.state.now;
        let mut best_at = self.state.disks.events[i].pair;
        let (mut best, mut partner_count) = (d.partner, d.partner_count);
        for &j in gained {
            let (t, hit) = self.pair_time(&d, i, j as usize);
            if hit && now + t < best_at {
                best_at = now + t;
                best = j;
                partner_count = self.disk(j as usize).count;
            }
        }
        let d = self.disk_mut(i);
        d.partner = best;
        d.partner_count = partner_count;
        self.state.disks.events[i].pair = best_at;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{NEW_PAD, holds, short_diff};
    use crate::boundary::{HorizontalWall, SideWalls};
    use crate::neighbors::{SHORT, padded};
    use crate::{Params, Simulation, Stop};

    #[test]
    fn the_fixed_width_diff_finds_what_the_list_filters_find() {
        // random old and new lists of 0..=8 distinct disks drawn from few,
        // so that they share some, against the filters of `relink`
        use rand::rngs::Xoshiro256PlusPlus;
        use rand::{RngExt, SeedableRng};
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let draw = |len: usize, rng: &mut Xoshiro256PlusPlus| {
            let mut v: Vec<u32> = Vec::new();
            while v.len() < len {
                let j = rng.random_range(0..12u32);
                if !v.contains(&j) {
                    v.push(j);
                }
            }
            v
        };
        let (mut shared, mut disjoint) = (0, 0);
        for _ in 0..20_000 {
            let (m, n) = (rng.random_range(0..=SHORT), rng.random_range(0..=SHORT));
            let (old, new) = (draw(m, &mut rng), draw(n, &mut rng));
            let d = short_diff(&old, &padded(&new, NEW_PAD), n);
            let gained: Vec<u32> = new.iter().copied().filter(|&j| !holds(&old, j)).collect();
            let lost: Vec<u32> = old.iter().copied().filter(|&j| !holds(&new, j)).collect();
            assert_eq!(&d.gained[..d.n_gained], &gained[..], "old {old:?} new {new:?}");
            assert_eq!(&d.lost[..d.n_lost], &lost[..], "old {old:?} new {new:?}");
            shared += (gained.len() < n && n > 0) as usize;
            disjoint += (gained.len() == n && lost.len() == m && m > 0 && n > 0) as usize;
        }
        assert!(shared > 1000 && disjoint > 100, "{shared} {disjoint}");
    }

    /// A small dilute system (also the base of `simulation.rs`'s tests).
    pub(crate) fn params(sides: SideWalls) -> Params {
        Params {
            n: 600,
            width: 40.0,
            height: 40.0,
            gravity: 0.01,
            restitution: 0.95,
            bottom: HorizontalWall::Thermal,
            top: HorizontalWall::Elastic,
            sides,
            wall_temperature: 1.0,
            pair_collisions: true,
            shell: 0.6,
            seed: 11,
            tc: 0.0,
            depth: None,
            periodic_y: false,
        }
    }

    /// Every disk's neighbours, from its row, and by testing every pair of
    /// shells (the rule of `find_neighbors`, over all disks).
    fn lists_and_brute_force(s: &Simulation) -> (Vec<Vec<u32>>, Vec<Vec<u32>>) {
        let n = s.n();
        let (w, reach) = (s.params.width, 2.0 * s.params.shell);
        let rows = (0..n).map(|i| s.neighbors.of(i).to_vec()).collect();
        let brute = (0..n)
            .map(|i| {
                let c = s.shell_centre(i);
                (0..n as u32)
                    .filter(|&k| {
                        let m = s.shell_centre(k as usize);
                        let mut dx = (c[0] - m[0]).abs();
                        if s.periodic {
                            dx = crate::flight::wrap(dx, w);
                            dx = dx.min(w - dx);
                        }
                        let ex = (dx - reach).max(0.0);
                        let ey = ((c[1] - m[1]).abs() - reach).max(0.0);
                        k as usize != i && ex * ex + ey * ey < 1.0 + 1e-9
                    })
                    .collect()
            })
            .collect();
        (rows, brute)
    }

    #[test]
    fn a_rebuild_leaves_every_list_equal_to_the_overlapping_shells() {
        // the rows are patched at each rebuild (only the neighbours lost and
        // gained are written): after many rebuilds and renumberings each row
        // must still hold exactly the disks whose shells overlap, once each
        for sides in [SideWalls::Elastic, SideWalls::Periodic] {
            let mut s = Simulation::new(params(sides)).unwrap();
            for stop in [20_000, 200_000] {
                s.run(Stop::PairCollisions(stop), &mut ()).unwrap();
                assert!(s.counters().shell_rebuilds > stop / 2, "rebuilds happen");
                let (rows, brute) = lists_and_brute_force(&s);
                for (i, (mut row, want)) in rows.into_iter().zip(brute).enumerate() {
                    let len = row.len();
                    row.sort_unstable();
                    row.dedup();
                    assert_eq!(row.len(), len, "{sides:?}: disk {i} lists a neighbour twice");
                    assert_eq!(row, want, "{sides:?}: disk {i} after {stop} collisions");
                }
            }
        }
    }

    #[test]
    fn prefetching_does_not_change_the_trajectory() {
        // 2 x 10^4 disks: past PREFETCH_FROM, so the calendar runs its
        // prefetching pipeline over the coming buckets (here with the shell
        // centres of stage 3, which a run takes from CENTRES_AHEAD_FROM
        // disks, switched on too); with it switched off the same run must
        // come out bit for bit (the hooks only hint)
        let big = Params { n: 20_000, width: 280.0, height: 280.0, ..params(SideWalls::Periodic) };
        assert!(big.n >= crate::simulation::PREFETCH_FROM);
        let mut on = Simulation::new(big.clone()).unwrap();
        let mut off = Simulation::new(big).unwrap();
        assert!(on.prefetch && !on.prefetch_centres);
        on.prefetch_centres = true;
        off.prefetch = false;
        on.run(Stop::PairCollisions(200_000), &mut ()).unwrap();
        off.run(Stop::PairCollisions(200_000), &mut ()).unwrap();
        assert!(on.counters().shell_rebuilds > 100_000, "rebuilds happen");
        assert_same_run(&on, &off, "prefetching");
    }

    /// Two runs came out bit for bit the same: time, events, every disk.
    fn assert_same_run(a: &Simulation, b: &Simulation, what: &str) {
        assert_eq!(a.time().to_bits(), b.time().to_bits(), "{what}");
        assert_eq!(a.counters().events, b.counters().events, "{what}");
        for i in 0..a.n() {
            let (a, b) = (a.disk(i), b.disk(i));
            assert_eq!(
                (a.x.to_bits(), a.y.to_bits(), a.vy.to_bits(), a.pxq, a.id),
                (b.x.to_bits(), b.y.to_bits(), b.vy.to_bits(), b.pxq, b.id),
                "{what}: disk {i}"
            );
        }
    }

    #[test]
    fn renumbering_the_disks_does_not_change_the_trajectory() {
        for sides in [SideWalls::Elastic, SideWalls::Periodic] {
            let mut a = Simulation::new(params(sides)).unwrap();
            let mut b = Simulation::new(params(sides)).unwrap();
            a.run(Stop::PairCollisions(50_000), &mut ()).unwrap();
            b.run(Stop::PairCollisions(50_000), &mut ()).unwrap();
            b.renumber_spatially();
            // reverse the order too, so that the numbering really changes
            let n = b.n() as u32;
            let reversed: Vec<u32> = (0..n).rev().collect();
            b.renumber(&reversed);
            a.run(Stop::PairCollisions(150_000), &mut ()).unwrap();
            b.run(Stop::PairCollisions(150_000), &mut ()).unwrap();
            assert_eq!(a.time(), b.time());
            assert_eq!(a.counters().wall_collisions, b.counters().wall_collisions);
            let ids = |s: &Simulation| {
                let mut v: Vec<(u32, u64)> = (0..s.n()).map(|i| (s.disk_id(i), s.disk(i).x.to_bits())).collect();
                v.sort();
                v
            };
            assert_eq!(ids(&a), ids(&b), "{sides:?}");
        }
    }

    #[test]
    fn a_grid_whose_cells_spill_gives_the_same_trajectory() {
        // a dense box (area fraction 0.46, about three shell centres a
        // cell) on grids of cells of one and of seven slots that spill and
        // never grow: the run must come out bit for bit as on cells of
        // fifteen, each grid filled the same way (index order), and the
        // lists must hold the overlapping shells
        use crate::neighbors::ShellGrid;
        let dense = Params { width: 32.0, height: 32.0, ..params(SideWalls::Periodic) };
        for slots in [1, 7] {
            let refill = |s: &mut Simulation, slots: usize, limit: usize| {
                let p = &s.params;
                let side = 1.0 + 2.0 * p.shell;
                s.grid = ShellGrid::with_slots(p.n, p.width, p.height, side, true, slots);
                s.grid.spill_limit = limit;
                for i in 0..s.n() {
                    let cell = s.shell_cell(s.shell_centre(i));
                    s.grid.insert(i, cell, s.disk(i).shell);
                }
            };
            let mut wide = Simulation::new(dense.clone()).unwrap();
            let mut spilling = Simulation::new(dense.clone()).unwrap();
            refill(&mut wide, 15, 0);
            refill(&mut spilling, slots, usize::MAX);
            for stop in (1..=20).map(|k| k * 10_000) {
                wide.run(Stop::PairCollisions(stop), &mut ()).unwrap();
                spilling.run(Stop::PairCollisions(stop), &mut ()).unwrap();
            }
            assert_eq!((wide.grid.slots, wide.grid.spilled_len), (15, 0), "cells of fifteen hold every cell");
            assert_eq!(spilling.grid.slots, slots, "a grid that may not grow");
            let spills = spilling.grid.spills;
            let fewest = if slots == 1 { 10_000 } else { 0 };
            assert!(spills > fewest, "cells of {slots} spill: {spills}");
            assert_same_run(&wide, &spilling, &format!("cells of {slots}"));
            let (rows, brute) = lists_and_brute_force(&spilling);
            for (i, (mut row, want)) in rows.into_iter().zip(brute).enumerate() {
                row.sort_unstable();
                assert_eq!(row, want, "slots {slots}: disk {i}");
            }
        }
    }
}
