//! One disk's record, its pending event, and the fixed-point x momentum.
//!
//! A disk is stored as of its own last update time `t` (lazy update): the
//! engine moves a disk only when an event involves it. Everything an event
//! needs of a disk sits in one 64-byte cache line (a sphere's in 96 bytes).

use crate::calendar::EventTimes;
use crate::dim::{Dim, Two};
use serde::{Deserialize, Serialize};

/// Fixed-point scale of x momenta: 2⁴⁴ units per unit momentum (m σ / τ).
/// That resolves 6e-14 and holds momenta up to 5e5, far beyond any granular
/// gas.
pub(crate) const PX_SCALE: f64 = 17_592_186_044_416.0;
pub(crate) const PX_UNIT: f64 = 1.0 / PX_SCALE;

/// A momentum in the fixed-point units of [`Disk`]'s x momentum.
#[inline(always)]
pub(crate) fn px_to_fixed(p: f64) -> i64 {
    (p * PX_SCALE).round() as i64
}

/// One disk (or sphere: `D` is the dimension), stored as of its own last
/// update time `t`, with its shell and its pending event. In 2D the record
/// is one 64-byte line; a sphere's z, v_z and shell z (`depth`) make it
/// 96 bytes (aligned to 32: see [`Dim::Align`]).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
#[serde(bound = "")]
#[repr(C)]
pub struct Disk<D: Dim = Two> {
    /// Zero bytes: the record's alignment (a cache line in 2D).
    #[serde(skip)]
    pub(crate) align: D::Align,
    pub x: f64,
    pub y: f64,
    pub vy: f64,
    pub t: f64,
    /// x momentum m·v_x in fixed point (integer multiples of 2⁻⁴⁴): every
    /// pair impulse moves one integer from one disk to the other, so Σ p_x
    /// is exact whatever the masses.
    pub(crate) pxq: i64,
    /// Centre of the square shell (single precision is plenty: only the
    /// same stored value must be used everywhere).
    pub(crate) shell: [f32; 2],
    /// Number of velocity changes so far: pair events predicted against an
    /// older count are stale.
    pub(crate) count: u32,
    /// The pending event: a partner index below N, or one of the `EV_`
    /// codes.
    pub(crate) partner: u32,
    /// The partner's count when the event was predicted.
    pub(crate) partner_count: u32,
    /// Number of the disk in the initial state (disks are renumbered to
    /// keep neighbours close in memory).
    pub id: u32,
    /// The third coordinate: nothing in 2D (zero bytes), z, v_z and the
    /// shell's z in 3D.
    pub depth: D::Depth,
}

/// Position and velocity of one disk at a given time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskState {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
}

/// A disk's three candidate next events, as absolute times: the earliest
/// pair collision (partner in `Disk::partner`), wall hit (`wall_kind`, an
/// `EV_` code) and shell exit. Keeping them apart lets a shell rebuild
/// recompute only the shell exit and the pairs with new neighbours, and a
/// stale pair event only the pairs: the walls depend on the trajectory
/// alone, which neither changes.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[repr(C, align(32))]
pub(crate) struct EventCache {
    pub pair: f64,
    pub wall: f64,
    pub shell: f64,
    pub wall_kind: u32,
}

impl EventCache {
    pub const NONE: EventCache =
        EventCache { pair: f64::INFINITY, wall: f64::INFINITY, shell: f64::INFINITY, wall_kind: EV_NONE };

    #[inline(always)]
    pub fn earliest(&self) -> f64 {
        self.pair.min(self.wall).min(self.shell)
    }

    /// Whether the disk's next event is its pair collision (which wins
    /// ties).
    #[inline(always)]
    pub fn is_pair(&self) -> bool {
        self.pair <= self.wall && self.pair <= self.shell
    }

    /// Whether the disk's next event is leaving its shell (a tie with the
    /// wall goes to the wall, one with the pair to the pair).
    #[inline(always)]
    pub fn is_shell_exit(&self) -> bool {
        self.shell < self.pair && self.shell < self.wall
    }
}

/// The calendar reads a disk's event time as the earliest of its three.
impl EventTimes for [EventCache] {
    #[inline(always)]
    fn time(&self, particle: usize) -> f64 {
        self[particle].earliest()
    }
    fn count(&self) -> usize {
        self.len()
    }
}

/// What the calendar reads while the engine runs: the event records for
/// the times, and the disks' records and neighbour rows to prefetch for an
/// event about to be handled (at N >= 10^5 each is a cache miss, taken in
/// the shadow of the bucket's other events instead of in the event's own
/// path).
pub(crate) struct EventView<'a, K, D: Dim = Two> {
    pub events: &'a [EventCache],
    pub disks: &'a [Disk<D>],
    pub rows: &'a crate::neighbors::NeighborTable,
    pub grid: &'a crate::neighbors::ShellGrid,
    pub kind: &'a K,
    pub gravity: f64,
    /// How far ahead of a disk a new shell is centred, times its speed
    /// along its faster axis (`SHELL_LEAD` × the shell's half-side).
    pub lead: f64,
    /// false: no prefetching (a small system, in cache anyway).
    pub on: bool,
    /// Whether stage 3 asks for the shell centres in a rebuild's cells
    /// (only beyond the L3 cache: below, reading the cells for it costs
    /// more than the misses it saves).
    pub centres: bool,
}

impl<K: crate::kind::ParticleKind, D: Dim> EventView<'_, K, D> {
    /// Where disk `particle`'s next shell will be centred if its pending
    /// event is leaving its shell: its position at that time plus the lead
    /// along its velocity, as `rebuild_shell` works it out (x not wrapped:
    /// a hint).
    #[inline(always)]
    fn next_shell_centre(&self, particle: usize) -> (f64, f64) {
        let d = &self.disks[particle];
        let dt = self.events[particle].shell - d.t;
        let vx = d.pxq as f64 * PX_UNIT * self.kind.inverse_mass(particle);
        let vy = d.vy - self.gravity * dt;
        let y = d.y + (d.vy - 0.5 * self.gravity * dt) * dt;
        crate::shells::centre_ahead(d.x + vx * dt, y, vx, vy, self.lead)
    }
}

impl<K: crate::kind::ParticleKind, D: Dim> EventTimes for EventView<'_, K, D> {
    #[inline(always)]
    fn time(&self, particle: usize) -> f64 {
        self.events.time(particle)
    }
    fn count(&self) -> usize {
        self.events.count()
    }
    #[inline(always)]
    fn prefetching(&self) -> bool {
        self.on
    }
    #[inline(always)]
    fn prefetch_stage<const STAGE: u8>(&self, particle: usize) {
        let d = &self.disks[particle];
        match STAGE {
            // the lines the event's disk is read from
            1 => {
                prefetch(&self.events[particle]);
                prefetch_record(d);
                prefetch(self.rows.row_start(particle));
            }
            // (those in cache by now) for a shell exit the grid cells the
            // rebuild will scan, around its next shell, and the shell
            // centres it will read there (mostly its neighbours', whose
            // indices, near its own, say where they are); for another
            // event its neighbours' records and its partner's record and
            // row
            2 => {
                if self.events[particle].is_shell_exit() {
                    // (in 3D the grid's layers are not guessed: no hint)
                    if !D::THREE {
                        let (x, y) = self.next_shell_centre(particle);
                        self.grid.prefetch_around(x, y);
                    }
                    self.grid.prefetch_centre(particle);
                    for &k in self.rows.of(particle) {
                        self.grid.prefetch_centre(k as usize);
                    }
                } else {
                    for &k in self.rows.of(particle) {
                        prefetch_record(&self.disks[k as usize]);
                    }
                    let j = d.partner as usize;
                    if j < self.disks.len() {
                        prefetch_record(&self.disks[j]);
                        prefetch(self.rows.row_start(j));
                    }
                }
            }
            // a collision re-predicts its partner over the partner's
            // neighbours; a rebuild takes itself out of some neighbours' rows
            _ => {
                let e = &self.events[particle];
                let j = d.partner as usize;
                if e.is_pair() && j < self.disks.len() {
                    for &k in self.rows.of(j) {
                        prefetch_record(&self.disks[k as usize]);
                    }
                } else if e.is_shell_exit() {
                    for &k in self.rows.of(particle) {
                        prefetch(self.rows.row_start(k as usize));
                    }
                    if self.centres && !D::THREE {
                        let (x, y) = self.next_shell_centre(particle);
                        self.grid.prefetch_centres_around(x, y);
                    }
                }
            }
        }
    }
    #[inline(always)]
    fn prefetch_next(&self, particle: usize) {
        // (an event added to the bucket being served missed the pipeline)
        self.prefetch_stage::<2>(particle);
    }
}

/// Asks the processor to start loading the cache lines of a particle's
/// record: one for a disk, the two a sphere's 96 bytes span.
#[inline(always)]
pub(crate) fn prefetch_record<D: Dim>(d: &Disk<D>) {
    prefetch(d);
    if D::THREE {
        // the record's last byte, on the next line (96 bytes aligned to 32
        // always span two)
        let last = (d as *const Disk<D> as *const u8).wrapping_add(std::mem::size_of::<Disk<D>>() - 1);
        prefetch_address(last);
    }
}

/// Asks the processor to start loading the cache line of `r`.
#[inline(always)]
pub(crate) fn prefetch<T>(r: &T) {
    prefetch_address(r as *const T as *const u8);
}

/// Asks the processor to start loading the cache line holding `p`.
#[inline(always)]
fn prefetch_address(p: *const u8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint: it changes no state a program can see
    // and cannot fault, whatever the address (here within a valid record)
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Event codes: what a disk's pending wall event is (and "no partner").
pub(crate) const EV_BOTTOM: u32 = u32::MAX - 1;
pub(crate) const EV_TOP: u32 = u32::MAX - 2;
pub(crate) const EV_LEFT: u32 = u32::MAX - 3;
pub(crate) const EV_RIGHT: u32 = u32::MAX - 4;
/// Not a collision: a moving wall asked to be looked at again (the disk is
/// re-predicted, nothing else happens).
pub(crate) const EV_RECHECK: u32 = u32::MAX - 5;
/// The depth walls of a 3D box, at z = 0 and z = D.
pub(crate) const EV_FRONT: u32 = u32::MAX - 6;
pub(crate) const EV_BACK: u32 = u32::MAX - 7;
pub(crate) const EV_NONE: u32 = u32::MAX;

// The record's size and alignment: one cache line a disk, 96 bytes (three
// half lines) a sphere.
const _: () = {
    assert!(std::mem::size_of::<Disk<Two>>() == 64 && std::mem::align_of::<Disk<Two>>() == 64);
    assert!(std::mem::size_of::<Disk<crate::dim::Three>>() == 96);
    assert!(std::mem::align_of::<Disk<crate::dim::Three>>() == 32);
};
