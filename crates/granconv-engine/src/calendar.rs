//! The event calendar: one pending event per particle, in a bucket queue
//! (Paul's O(1) calendar, J. Comput. Phys. 221, 615 (2007)) of two levels.
//!
//! Time is cut into fine buckets of width Δt, grouped into coarse buckets.
//! An event goes into the bucket of its time: a fine bucket if that lies in
//! the coarse bucket being served or the next, else its coarse bucket
//! (with its place in it), which is split into fine buckets when it comes
//! next; only the fine bucket being served is kept ordered, in a small
//! binary heap. A bucket's entries are particle indices alone; replacing a
//! particle's event never searches: the old entry stays where it is and is
//! dropped when its bucket comes up, the particle's time no longer falling
//! in it (a particle whose time does is taken at that time, whichever copy
//! is served first). Events beyond the rings' horizon wait in an overflow
//! list. So a new event costs one append to a bucket — no walk through a
//! tree of N leaves, whose lower levels miss the cache at millions of
//! disks — and that bucket is one of a few thousand coarse ones, whose
//! heads stay in cache, not one of N/8 fine ones spread over megabytes.
//!
//! Events leave in the order of (time, particle): ties go to the lower
//! index, so the order does not depend on how the queue is laid out, and Δt
//! and the rebuilds that retune it never change a trajectory.
//!
//! The calendar keeps no copy of the times: it reads each particle's
//! current one from the caller ([`EventTimes`]: the engine's event records)
//! when it serves a bucket or checks the heap's top. The caller must
//! [`Calendar::set`] a particle whenever its time changes.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// An entry of the served bucket's heap (the ring's entries are the
/// particle alone).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Entry {
    /// Bits of the (non-negative) time: their integer order is the time order.
    time_bits: u64,
    particle: u32,
    /// Put into the heap by [`Calendar::place`] (a bucket being served,
    /// after the pipeline's stage 2 for it, or a rebuild): stage 2 comes one
    /// event ahead instead
    late: bool,
}

/// Where the calendar reads each particle's current event time (+inf: no
/// event).
pub trait EventTimes {
    fn time(&self, particle: usize) -> f64;
    /// Number of particles.
    fn count(&self) -> usize;
    /// Called with the particle whose event probably comes next, one event
    /// ahead, when its entry missed the pipeline's stage 2 (it was put into
    /// the bucket while that was served, or by a rebuild); by default,
    /// nothing.
    #[inline(always)]
    fn prefetch_next(&self, _particle: usize) {}
    /// Whether the prefetch hooks do anything: when false the calendar
    /// neither walks the coming buckets nor looks up the heap's next event
    /// for them.
    #[inline(always)]
    fn prefetching(&self) -> bool {
        false
    }
    /// Stage `STAGE` of the prefetching pipeline for a particle with an
    /// entry in a coming bucket: stage 1 two buckets ahead of its own, stage
    /// 2 one bucket ahead, stage 3 as its own bucket starts being served;
    /// each stage may read the lines the stage before asked for (by
    /// default, nothing).
    #[inline(always)]
    fn prefetch_stage<const STAGE: u8>(&self, _particle: usize) {}
}

impl EventTimes for [f64] {
    #[inline(always)]
    fn time(&self, particle: usize) -> f64 {
        self[particle]
    }
    fn count(&self) -> usize {
        self.len()
    }
}

/// Mean number of events wanted per bucket.
const EVENTS_PER_BUCKET: f64 = 8.0;
/// Horizon of the rings, in mean times to a particle's next event.
const HORIZON: f64 = 6.0;
/// Most fine buckets a coarse bucket spans, as a power of two (an entry's
/// place in its coarse bucket is one byte).
const MAX_SPAN_SHIFT: u32 = 8;

/// Entries a chunk holds.
const CHUNK: usize = 6;
/// Entries a coarse bucket's chunk holds.
const FAR_CHUNK: usize = 12;

/// A run of up to `CHUNK` particles of one fine bucket, in half a cache
/// line; a bucket is a linked list of chunks (`next` an index into the pool
/// or `NIL`), the newest first, so serving a bucket reads half a line per
/// six entries instead of chasing a pointer per entry. A ring entry is the
/// particle alone: whether it is live (its particle's time falls in the
/// bucket) and when it is due are read through [`EventTimes`] as the
/// bucket is served, a read the liveness check needs anyway.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Chunk {
    particle: [u32; CHUNK],
    len: u32,
    next: u32,
}

/// A run of up to `FAR_CHUNK` entries of one coarse bucket, in a cache
/// line: each particle with the fine bucket it goes to within the coarse
/// one (`fine`), so that splitting the coarse bucket reads no event times.
/// Every chunk of a list but its head is full; how full the head is, is
/// kept beside the list's head ([`FarList`]), not in the chunk.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct FarChunk {
    particle: [u32; FAR_CHUNK],
    fine: [u8; FAR_CHUNK],
    next: u32,
}

/// A list of coarse chunks: its head in `far_pool` (or `NIL`) and the
/// number of entries in the head chunk. Appending an entry reads only this
/// (in the small array of the coarse ring's heads, which stays in cache)
/// and writes into the head chunk: a store, which need not wait for the
/// chunk's line (at N = 10^6, reading the head chunk's count to append was
/// a cache miss, about 5% of the time).
#[derive(Clone, Copy, Debug)]
struct FarList {
    head: u32,
    len: u32,
}

const EMPTY: FarList = FarList { head: NIL, len: 0 };

const NIL: u32 = u32::MAX;

/// The queue in two levels. Fine buckets of width Δt are grouped by
/// 2^`shift` into coarse buckets. The fine ring holds the fine buckets of
/// two coarse buckets, the one being served and the next; the coarse ring
/// holds the coarse buckets after those, up to the ring's horizon; later
/// events wait in an overflow list. An event is appended to the one bucket
/// of its time, so almost every new event (most fall beyond the next two
/// coarse buckets) goes to the head of one of a few thousand coarse
/// buckets, which stay in cache, instead of to one of N/8 fine buckets
/// spread over megabytes (at N = 10^6, two cache misses an event). As the
/// served bucket enters the second coarse bucket of the fine ring, the
/// next coarse bucket is split into the fine buckets it frees.
#[derive(Clone, Debug)]
pub struct Calendar {
    /// Number of particles.
    n: usize,
    width: f64,
    inv_width: f64,
    /// Fine buckets a coarse bucket spans: 2^shift.
    shift: u32,
    /// Heads of the fine ring's buckets in `pool` (2^(shift + 1) of them):
    /// fine buckets [(split - 2) · 2^shift, split · 2^shift).
    fine: Vec<u32>,
    /// Heads of the coarse ring's buckets in `far_pool` (a power of two of
    /// them): coarse buckets [split, base + its length).
    coarse: Vec<FarList>,
    /// The list (in `far_pool`, the fine bucket unused) of entries beyond
    /// the coarse ring.
    overflow: FarList,
    /// Fine buckets' chunks, and coarse buckets' and the overflow's (which
    /// take turns: the overflow fills as the coarse ring's turn runs out,
    /// and is spilled into it as the next turn starts); freed chunks are
    /// kept in free lists and reused.
    pool: Vec<Chunk>,
    free: u32,
    far_pool: Vec<FarChunk>,
    far_free: u32,
    /// The coarse bucket the coarse ring's turn started at.
    base: u64,
    /// The next coarse bucket to split into the fine ring.
    split: u64,
    /// The fine bucket being served.
    current: u64,
    heap: BinaryHeap<Reverse<Entry>>,
    sets_since_rebuild: usize,
}

impl Calendar {
    pub fn new(n: usize) -> Self {
        Calendar {
            n,
            // until the first rebuild chooses Δt, every event (but one at
            // t = 0) falls beyond the rings and waits in the overflow list,
            // twelve to a chunk: the events set while a simulation is built
            // (two per disk) never fill the heap
            width: 1.0,
            inv_width: f64::MAX,
            shift: 0,
            fine: vec![NIL; 2],
            coarse: vec![EMPTY; 1],
            overflow: EMPTY,
            pool: Vec::new(),
            free: NIL,
            // about 0.2 coarse chunks a particle (and the same for the
            // events set while a simulation is built): reserved at once
            // (untouched capacity costs no memory) so that the pool is not
            // moved as it grows, which can leave the old copy resident
            far_pool: Vec::with_capacity(n / 3 + 16),
            far_free: NIL,
            base: 2,
            split: 2,
            current: 0,
            heap: BinaryHeap::new(),
            sets_since_rebuild: 0,
        }
    }

    /// Bytes the calendar holds (capacities, so what it has allocated).
    pub fn bytes(&self) -> usize {
        self.fine.capacity() * 4
            + self.coarse.capacity() * std::mem::size_of::<FarList>()
            + self.pool.capacity() * std::mem::size_of::<Chunk>()
            + self.far_pool.capacity() * std::mem::size_of::<FarChunk>()
            + self.heap.capacity() * std::mem::size_of::<Entry>()
    }

    #[inline(always)]
    fn bucket_of(&self, time: f64) -> u64 {
        (time * self.inv_width) as u64
    }

    /// The first fine bucket beyond the fine ring.
    #[inline(always)]
    fn fine_end(&self) -> u64 {
        self.split << self.shift
    }

    /// Particle's event time is now `time` (+inf: no event); the caller's
    /// [`EventTimes`] must say the same from now on.
    #[inline]
    pub fn set(&mut self, particle: usize, time: f64) {
        debug_assert!(time >= 0.0, "event times are never negative");
        // (every 16 N sets the queue is rebuilt at the next peek: Δt retuned,
        // the stale entries dropped)
        self.sets_since_rebuild += 1;
        if time.is_finite() {
            self.place(time, particle as u32);
        }
    }

    /// Adds a particle to the list that starts at `head`; returns the new
    /// head.
    #[inline(always)]
    fn link(&mut self, head: u32, particle: u32) -> u32 {
        if head != NIL {
            let c = &mut self.pool[head as usize];
            let k = c.len as usize;
            if k < CHUNK {
                c.particle[k] = particle;
                c.len += 1;
                return head;
            }
        }
        let mut chunk = Chunk { particle: [0; CHUNK], len: 1, next: head };
        chunk.particle[0] = particle;
        if self.free != NIL {
            let k = self.free;
            self.free = self.pool[k as usize].next;
            self.pool[k as usize] = chunk;
            k
        } else {
            self.pool.push(chunk);
            (self.pool.len() - 1) as u32
        }
    }

    /// The same for a coarse bucket's list, the entry going to fine bucket
    /// `fine` of it; returns the new list.
    #[inline(always)]
    fn link_far(&mut self, list: FarList, particle: u32, fine: u8) -> FarList {
        let k = list.len as usize;
        if list.head != NIL && k < FAR_CHUNK {
            let c = &mut self.far_pool[list.head as usize];
            c.particle[k] = particle;
            c.fine[k] = fine;
            return FarList { head: list.head, len: list.len + 1 };
        }
        let mut chunk = FarChunk { particle: [0; FAR_CHUNK], fine: [0; FAR_CHUNK], next: list.head };
        chunk.particle[0] = particle;
        chunk.fine[0] = fine;
        let head = if self.far_free != NIL {
            let k = self.far_free;
            self.far_free = self.far_pool[k as usize].next;
            self.far_pool[k as usize] = chunk;
            k
        } else {
            self.far_pool.push(chunk);
            (self.far_pool.len() - 1) as u32
        };
        FarList { head, len: 1 }
    }

    /// Puts particle's entry for (finite) `time` where its bucket is: into
    /// the heap (flagged `late`) when that bucket is being served or past.
    #[inline(always)]
    fn place(&mut self, time: f64, particle: u32) {
        let b = self.bucket_of(time);
        if b <= self.current {
            self.heap.push(Reverse(Entry { time_bits: time.to_bits(), particle, late: true }));
        } else if b < self.fine_end() {
            let slot = (b & (self.fine.len() as u64 - 1)) as usize;
            self.fine[slot] = self.link(self.fine[slot], particle);
        } else {
            let c = b >> self.shift;
            if c < self.base + self.coarse.len() as u64 {
                let slot = (c & (self.coarse.len() as u64 - 1)) as usize;
                let fine = (b & ((1 << self.shift) - 1)) as u8;
                self.coarse[slot] = self.link_far(self.coarse[slot], particle, fine);
            } else {
                self.overflow = self.link_far(self.overflow, particle, 0);
            }
        }
    }

    /// Unlinks a whole list of coarse chunks, handing each particle and its
    /// fine bucket to `f` and each chunk back to the free list.
    #[inline]
    fn drain_far_list(&mut self, list: FarList, mut f: impl FnMut(&mut Self, u32, u8)) {
        let (mut k, mut len) = (list.head, list.len as usize);
        while k != NIL {
            let c = self.far_pool[k as usize];
            self.far_pool[k as usize].next = self.far_free;
            self.far_free = k;
            for (&p, &fine) in c.particle.iter().zip(&c.fine).take(len) {
                f(self, p, fine);
            }
            (k, len) = (c.next, FAR_CHUNK);
        }
    }

    /// Unlinks a whole list, handing each particle to `f` and each chunk
    /// back to the free list.
    #[inline]
    fn drain_list(&mut self, head: u32, mut f: impl FnMut(&mut Self, u32)) {
        let mut k = head;
        while k != NIL {
            let c = self.pool[k as usize];
            self.pool[k as usize].next = self.free;
            self.free = k;
            for &p in &c.particle[..c.len as usize] {
                f(self, p);
            }
            k = c.next;
        }
    }

    /// The earliest event: (time, particle); (+inf, 0) when there is none.
    #[inline(always)]
    pub fn peek_next<T: EventTimes + ?Sized>(&mut self, times: &T) -> (f64, usize) {
        if self.sets_since_rebuild > 16 * self.n + 1024 {
            self.rebuild(times);
        }
        loop {
            while let Some(&Reverse(top)) = self.heap.peek() {
                if times.time(top.particle as usize).to_bits() == top.time_bits {
                    if times.prefetching() {
                        // the event after this one is, unless a new one
                        // comes first, the earlier of the top's two
                        // children; one the pipeline's stage 2 covered
                        // needs nothing more
                        let h = self.heap.as_slice();
                        let next = match (h.get(1), h.get(2)) {
                            (Some(a), Some(b)) => Some(a.max(b)),
                            (a, None) => a,
                            (None, b) => b,
                        };
                        if let Some(Reverse(e)) = next
                            && e.late
                        {
                            times.prefetch_next(e.particle as usize);
                        }
                    }
                    return (f64::from_bits(top.time_bits), top.particle as usize);
                }
                self.heap.pop();
            }
            if !self.advance(times) {
                return (f64::INFINITY, 0);
            }
        }
    }

    /// Moves to the next bucket and loads its live entries into the heap;
    /// false when nothing is left anywhere.
    fn advance<T: EventTimes + ?Sized>(&mut self, times: &T) -> bool {
        // one turn of the coarse ring, and the fine ring's two coarse buckets
        let turn = ((self.coarse.len() as u64) + 2) << self.shift;
        for _ in 0..turn {
            self.current += 1;
            if (self.current >> self.shift) + 1 >= self.split {
                // the served bucket entered the fine ring's second coarse
                // bucket: the next coarse bucket moves into the first's place
                // (an overflow entry due now goes to the heap)
                self.split_next(times);
            }
            let slot = (self.current & (self.fine.len() as u64 - 1)) as usize;
            let head = std::mem::replace(&mut self.fine[slot], NIL);
            if head != NIL {
                // an entry is live when its particle's time falls in this
                // bucket; a particle with two entries here (an old time and
                // its new one, both in the bucket) goes into the heap twice,
                // and the second copy is stale once the first is served
                let current = self.current;
                self.drain_list(head, |cal, p| {
                    let t = times.time(p as usize);
                    if t.is_finite() && cal.bucket_of(t) == current {
                        cal.heap.push(Reverse(Entry { time_bits: t.to_bits(), particle: p, late: false }));
                    }
                });
            }
            if !self.heap.is_empty() {
                if times.prefetching() {
                    self.prefetch_ahead(times);
                }
                return true;
            }
        }
        // a whole turn of the rings held nothing due. They may still hold
        // entries: those the overflow spilled into them when the coarse ring
        // turned during this walk, beyond where the walk stopped. Jumping to
        // the earliest overflow entry would serve them a ring period late,
        // so the queue is rebuilt from every particle's own event time (this
        // is rare: a turn of the ring is several mean event times)
        if !(0..self.n).any(|p| times.time(p).is_finite()) {
            return false;
        }
        self.rebuild(times);
        true
    }

    /// Splits the next coarse bucket into the fine ring, in the place of the
    /// coarse bucket whose fine buckets were all served. When the coarse
    /// ring has turned, its new turn starts there and the overflow entries
    /// that fall inside it are placed first (the overflow's entries are
    /// particles alone: their times are read again).
    fn split_next<T: EventTimes + ?Sized>(&mut self, times: &T) {
        let c = self.split;
        if c >= self.base + self.coarse.len() as u64 {
            self.base = c;
            self.spill_overflow(times);
        }
        let slot = (c & (self.coarse.len() as u64 - 1)) as usize;
        let list = std::mem::replace(&mut self.coarse[slot], EMPTY);
        let first = c << self.shift;
        let mask = self.fine.len() as u64 - 1;
        self.drain_far_list(list, |cal, p, fine| {
            let s = ((first + fine as u64) & mask) as usize;
            cal.fine[s] = cal.link(cal.fine[s], p);
        });
        self.split = c + 1;
    }

    /// The prefetching pipeline, run as a bucket starts being served (a
    /// bucket's events take microseconds at N = 10^6, a miss about a tenth
    /// of one): stage 3 for this bucket's live entries, stage 2 for the
    /// next bucket's, stage 1 for all entries of the one after, and the
    /// first chunk of the one after that, so that walking it then does not
    /// miss. Entries added later are not covered: the heap's next event
    /// gets [`EventTimes::prefetch_next`] when it is one of those (`late`).
    #[inline(never)]
    fn prefetch_ahead<T: EventTimes + ?Sized>(&self, times: &T) {
        for &Reverse(e) in self.heap.iter() {
            times.prefetch_stage::<3>(e.particle as usize);
        }
        let next = self.current + 1;
        self.for_each_in(next, |p| {
            let t = times.time(p as usize);
            if t.is_finite() && self.bucket_of(t) == next {
                times.prefetch_stage::<2>(p as usize);
            }
        });
        self.for_each_in(next + 1, |p| times.prefetch_stage::<1>(p as usize));
        if let Some(slot) = self.slot_in_ring(next + 2) {
            let head = self.fine[slot];
            if head != NIL {
                crate::disk::prefetch(&self.pool[head as usize]);
            }
        }
    }

    /// The fine ring's slot of bucket b, if the fine ring holds it.
    #[inline(always)]
    fn slot_in_ring(&self, b: u64) -> Option<usize> {
        let start = self.split.saturating_sub(2) << self.shift;
        (b >= start && b < self.fine_end()).then_some((b & (self.fine.len() as u64 - 1)) as usize)
    }

    /// Calls `f` with each entry of bucket b (live or not), leaving it there.
    #[inline(always)]
    fn for_each_in(&self, b: u64, mut f: impl FnMut(u32)) {
        let Some(slot) = self.slot_in_ring(b) else { return };
        let mut k = self.fine[slot];
        while k != NIL {
            let c = &self.pool[k as usize];
            for &p in &c.particle[..c.len as usize] {
                f(p);
            }
            k = c.next;
        }
    }

    /// Moves the overflow entries that now fall inside the rings. An entry
    /// is its particle's current time, wherever that is now: one whose
    /// time was replaced by a nearer one is placed again beside that one's
    /// own entry, a copy the liveness checks above make harmless.
    fn spill_overflow<T: EventTimes + ?Sized>(&mut self, times: &T) {
        let list = std::mem::replace(&mut self.overflow, EMPTY);
        self.drain_far_list(list, |cal, p, _| {
            let t = times.time(p as usize);
            if t.is_finite() {
                cal.place(t, p);
            }
        });
    }

    /// Rebuilds the queue from the particles' current event times, choosing
    /// Δt so that a bucket holds a few events: O(N), done every 16 N updates.
    pub fn rebuild<T: EventTimes + ?Sized>(&mut self, times: &T) {
        debug_assert_eq!(times.count(), self.n);
        self.sets_since_rebuild = 0;
        self.heap.clear();
        self.pool.clear();
        self.far_pool.clear();
        self.free = NIL;
        self.far_free = NIL;
        self.overflow = EMPTY;
        self.fine.iter_mut().for_each(|h| *h = NIL);
        self.coarse.iter_mut().for_each(|h| *h = EMPTY);
        let finite = || (0..self.n).map(|p| times.time(p)).filter(|t| t.is_finite());
        let count = finite().count();
        if count == 0 {
            return;
        }
        let now = finite().fold(f64::INFINITY, f64::min);
        let mean_ahead = finite().map(|t| t - now).sum::<f64>() / count as f64;
        // N pending events spread over ~mean_ahead: rate N / mean_ahead
        let width = if mean_ahead > 0.0 { EVENTS_PER_BUCKET * mean_ahead / count as f64 } else { 1.0 };
        // keep bucket indices far from u64 overflow for any time
        let width = width.max(now * 1e-12).max(1e-300);
        // powers of two, so that a bucket's slot is a mask, not a division:
        // as many fine buckets a coarse one as coarse ones (up to 2^8)
        let buckets = ((HORIZON * count as f64 / EVENTS_PER_BUCKET) as usize).clamp(16, 1 << 24).next_power_of_two();
        self.shift = (buckets.trailing_zeros()).div_ceil(2).min(MAX_SPAN_SHIFT);
        self.width = width;
        self.inv_width = 1.0 / width;
        resize_exactly(&mut self.fine, 2 << self.shift, NIL);
        resize_exactly(&mut self.coarse, buckets >> self.shift, EMPTY);
        self.current = self.bucket_of(now);
        self.split = (self.current >> self.shift) + 2;
        self.base = self.split;
        for i in 0..self.n {
            let t = times.time(i);
            if t.is_finite() {
                self.place(t, i as u32);
            }
        }
    }
}

/// Makes `heads` `len` empty lists, holding no more memory than those.
fn resize_exactly<H: Copy>(heads: &mut Vec<H>, len: usize, empty: H) {
    heads.clear();
    heads.resize(len, empty);
    heads.shrink_to_fit();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A calendar and the times it reads.
    struct Cal {
        cal: Calendar,
        times: Vec<f64>,
    }

    impl Cal {
        fn new(n: usize) -> Self {
            Cal { cal: Calendar::new(n), times: vec![f64::INFINITY; n] }
        }
        fn set(&mut self, i: usize, t: f64) {
            self.times[i] = t;
            self.cal.set(i, t);
        }
        fn peek_next(&mut self) -> (f64, usize) {
            self.cal.peek_next(&self.times[..])
        }
        fn rebuild(&mut self) {
            self.cal.rebuild(&self.times[..]);
        }
    }

    #[test]
    fn an_overflow_entry_that_falls_due_as_the_ring_turns_is_not_lost() {
        // one particle, a ring of 16 one-unit buckets from the rebuild at
        // t = 0: an event 16 units ahead waits in the overflow, and comes
        // due exactly when the ring turns over
        let mut cal = Cal::new(1);
        cal.set(0, 0.0);
        cal.rebuild();
        assert_eq!(cal.peek_next(), (0.0, 0));
        cal.set(0, 16.5);
        assert_eq!(cal.peek_next(), (16.5, 0));
        for k in 1..200 {
            let t = 16.5 + 7.3 * k as f64;
            cal.set(0, t);
            assert_eq!(cal.peek_next(), (t, 0), "step {k}");
        }
    }

    fn brute_min(times: &[f64]) -> (f64, usize) {
        let mut best = (f64::INFINITY, 0);
        for (i, &t) in times.iter().enumerate() {
            if t < best.0 {
                best = (t, i);
            }
        }
        best
    }

    #[test]
    fn pops_in_time_order_like_a_brute_force_search() {
        // an event-driven pattern: pop the minimum, reschedule it later, and
        // now and then reschedule another particle, sometimes far ahead
        // (beyond the rings). 300 particles: coarse buckets of 16 fine ones;
        // 3000: of 64
        for (n, steps, span) in [(300, 200_000, 16), (3000, 60_000, 64)] {
            let mut cal = Cal::new(n);
            let mut times = vec![f64::INFINITY; n];
            let mut state = 12345u64;
            let mut rand = || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            for (i, slot) in times.iter_mut().enumerate() {
                let t = rand() * 10.0;
                *slot = t;
                cal.set(i, t);
            }
            cal.rebuild();
            assert_eq!(1 << cal.cal.shift, span);
            let (mut splits, mut turns) = (0, 0);
            for step in 0..steps {
                let (split, base) = (cal.cal.split, cal.cal.base);
                let (t, i) = cal.peek_next();
                // (a rebuild at the peek starts the rings again, lower)
                splits += cal.cal.split.saturating_sub(split);
                turns += (cal.cal.base != base) as u32;
                let (bt, bi) = brute_min(&times);
                assert_eq!((t, i), (bt, bi), "n = {n}, step {step}");
                let later = if step % 97 == 0 { t + 500.0 * rand() } else { t + rand() * 10.0 * n as f64 / 300.0 };
                times[i] = later;
                cal.set(i, later);
                if step % 13 == 0 {
                    let j = (rand() * n as f64) as usize % n;
                    let tj = if step % 39 == 0 { f64::INFINITY } else { t + 3.0 * rand() };
                    times[j] = tj;
                    cal.set(j, tj);
                }
            }
            // the coarse ring was used, split and turned
            assert!(
                !cal.cal.far_pool.is_empty() && splits > 100 && turns > 3,
                "n = {n}: {splits} splits, {turns} turns"
            );
        }
    }

    #[test]
    fn a_particle_set_again_in_its_bucket_or_beyond_the_ring_is_served_once() {
        // particle 0 is set three times inside one bucket and twice beyond
        // the ring and back: its ring entries carry no time, so the bucket
        // holds copies of it; each live time must still come out once, in
        // order with particle 1's
        let mut cal = Cal::new(2);
        cal.set(0, 1.0);
        cal.set(1, 3.0);
        cal.rebuild();
        let width = cal.cal.width;
        cal.set(0, 3.0 + 0.1 * width);
        cal.set(0, 3.0 + 0.2 * width);
        cal.set(0, 3.0 + 0.3 * width);
        cal.set(0, 1e6 * width);
        cal.set(0, 2e6 * width);
        cal.set(0, 3.0 + 0.4 * width);
        let mut served = vec![];
        for _ in 0..4 {
            let (t, i) = cal.peek_next();
            if !t.is_finite() {
                break;
            }
            served.push((t, i));
            cal.set(i, f64::INFINITY);
        }
        assert_eq!(served, vec![(3.0, 1), (3.0 + 0.4 * width, 0)]);
    }

    /// Times that log the prefetching pipeline's calls.
    struct Logged {
        times: Vec<f64>,
        log: std::cell::RefCell<Vec<(u8, u32)>>,
    }

    impl EventTimes for Logged {
        fn time(&self, particle: usize) -> f64 {
            self.times[particle]
        }
        fn count(&self) -> usize {
            self.times.len()
        }
        fn prefetching(&self) -> bool {
            true
        }
        fn prefetch_stage<const STAGE: u8>(&self, particle: usize) {
            self.log.borrow_mut().push((STAGE, particle as u32));
        }
        /// Logged as stage 0.
        fn prefetch_next(&self, particle: usize) {
            self.log.borrow_mut().push((0, particle as u32));
        }
    }

    /// `n` particles spread evenly over time, 0.37 apart from t = 1, in a
    /// calendar built for them, with their prefetch calls logged.
    fn logged_calendar(n: usize) -> (Logged, Calendar) {
        let t = Logged { times: (0..n).map(|k| 1.0 + 0.37 * k as f64).collect(), log: Default::default() };
        let mut cal = Calendar::new(n);
        cal.rebuild(&t);
        (t, cal)
    }

    #[test]
    fn each_event_gets_the_three_prefetch_stages_in_order_before_it_is_served() {
        // 400 particles spread evenly over time, each served once: every one
        // past the first buckets must have had stage 1, then 2, then 3, in
        // that order and before it was served; stage 3 only for the bucket
        // being served, stage 2 only for live entries of the next
        let n = 400;
        let (mut t, mut cal) = logged_calendar(n);
        let (mut served, mut history) = (0, vec![]);
        let first_bucket = cal.bucket_of(t.times[0]);
        loop {
            let (time, p) = cal.peek_next(&t);
            if !time.is_finite() {
                break;
            }
            let bucket = cal.bucket_of(time);
            let log = std::mem::take(&mut *t.log.borrow_mut());
            // (stage 0, one event ahead, is for entries the pipeline missed)
            for (stage, q) in log.into_iter().filter(|e| e.0 != 0) {
                let b = cal.bucket_of(t.times[q as usize]);
                match stage {
                    3 => assert_eq!(b, cal.current, "stage 3 for particle {q}"),
                    2 => assert_eq!(b, cal.current + 1, "stage 2 for particle {q}"),
                    _ => assert_eq!(stage, 1),
                }
                history.push((stage, q));
            }
            let mine: Vec<u8> = history.iter().filter(|e| e.1 == p as u32).map(|e| e.0).collect();
            if bucket >= first_bucket + 3 {
                assert_eq!(mine, vec![1, 2, 3], "particle {p}, served at {time}");
            }
            served += 1;
            t.times[p] = f64::INFINITY;
            cal.set(p, f64::INFINITY);
        }
        assert_eq!(served, n);
    }

    #[test]
    fn only_an_event_set_into_the_bucket_being_served_gets_stage_2_again_one_event_ahead() {
        // each particle served once is set again half a bucket later: into
        // the bucket being served when that is still it (after the
        // pipeline ran for that bucket: a late entry), else into the next.
        // The one-event-ahead hook (stage 0 here) must come for late
        // entries only (and those the rebuild put straight into the heap,
        // for which no pipeline ran), and for some
        let n = 400;
        let (mut t, mut cal) = logged_calendar(n);
        let mut late: Vec<bool> = t.times.iter().map(|&x| cal.bucket_of(x) <= cal.current).collect();
        let mut again = vec![false; n];
        let (mut ahead, mut served) = (0, 0);
        loop {
            let (time, p) = cal.peek_next(&t);
            if !time.is_finite() {
                break;
            }
            for (stage, q) in std::mem::take(&mut *t.log.borrow_mut()) {
                if stage == 0 {
                    assert!(late[q as usize], "particle {q} had the pipeline's stage 2 already");
                    ahead += 1;
                }
            }
            served += 1;
            late[p] = false;
            let next = if again[p] {
                f64::INFINITY
            } else {
                again[p] = true;
                let next = time + 0.5 * cal.width;
                late[p] = cal.bucket_of(next) == cal.current;
                next
            };
            t.times[p] = next;
            cal.set(p, next);
        }
        assert_eq!(served, 2 * n);
        assert!(ahead > n / 10, "the hook came {ahead} times for {n} late entries or so");
    }

    #[test]
    fn a_coarse_list_hands_out_each_entry_it_was_given_once() {
        // the head chunk's count lives beside the list: a drain must take
        // that many from the head and whole chunks after it, no more (a
        // spare slot read as an entry would be a stale copy: harmless to
        // the order, but work) and no fewer
        for k in [0, 1, FAR_CHUNK - 1, FAR_CHUNK, FAR_CHUNK + 1, 3 * FAR_CHUNK + 5] {
            let mut cal = Calendar::new(100);
            let mut list = EMPTY;
            for p in 0..k as u32 {
                list = cal.link_far(list, p, (p % 7) as u8);
            }
            let mut out = vec![];
            cal.drain_far_list(list, |_, p, fine| out.push((p, fine)));
            out.sort();
            let given: Vec<(u32, u8)> = (0..k as u32).map(|p| (p, (p % 7) as u8)).collect();
            assert_eq!(out, given, "{k} entries");
        }
    }

    #[test]
    fn ties_go_to_the_lower_index_and_empty_is_infinite() {
        let mut cal = Cal::new(4);
        assert_eq!(cal.peek_next().0, f64::INFINITY);
        cal.set(3, 2.0);
        cal.set(1, 2.0);
        cal.set(2, 5.0);
        assert_eq!(cal.peek_next(), (2.0, 1));
        cal.set(1, f64::INFINITY);
        assert_eq!(cal.peek_next(), (2.0, 3));
        cal.set(3, f64::INFINITY);
        assert_eq!(cal.peek_next(), (5.0, 2));
        cal.set(2, f64::INFINITY);
        assert_eq!(cal.peek_next().0, f64::INFINITY);
    }
}
