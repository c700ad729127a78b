//! The event calendar: one pending event per particle, in a bucket queue
//! (Paul's O(1) calendar, J. Comput. Phys. 221, 615 (2007)).
//!
//! Time is cut into buckets of width Δt. An event goes into the bucket of its
//! time; only the bucket being served is kept ordered, in a small binary
//! heap. A bucket's entries are particle indices alone; replacing a
//! particle's event never searches: the old entry stays where it is and is
//! dropped when its bucket comes up, the particle's time no longer falling
//! in it (a particle whose time does is taken at that time, whichever copy
//! is served first). Events beyond the ring's horizon wait in an overflow
//! list. So a new event costs one append to a bucket, wherever it is — no
//! walk through a tree of N leaves, whose lower levels miss the cache at
//! millions of disks.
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
}

/// Where the calendar reads each particle's current event time (+inf: no
/// event).
pub trait EventTimes {
    fn time(&self, particle: usize) -> f64;
    /// Number of particles.
    fn count(&self) -> usize;
    /// Called with the particle whose event probably comes next, one event
    /// ahead (by default, nothing).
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
/// Horizon of the ring, in mean times to a particle's next event.
const HORIZON: f64 = 6.0;

/// Entries a chunk holds.
const CHUNK: usize = 6;

/// A run of up to `CHUNK` particles of one bucket, in half a cache line; a
/// bucket is a linked list of chunks (`next` an index into the pool or
/// `NIL`), the newest first, so serving a bucket reads half a line per six
/// entries instead of chasing a pointer per entry. A ring entry is the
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

const NIL: u32 = u32::MAX;

#[derive(Clone, Debug)]
pub struct Calendar {
    /// Number of particles.
    n: usize,
    width: f64,
    inv_width: f64,
    /// Head of each bucket's list of chunks in `pool` (a power of two of them).
    heads: Vec<u32>,
    /// Head of the list of entries beyond the ring's horizon.
    overflow: u32,
    /// Every bucket's chunks; freed chunks are kept in a free list and
    /// reused, so the pool holds about as many chunks as there are
    /// non-empty buckets (about one a particle, 32 bytes each).
    pool: Vec<Chunk>,
    free: u32,
    /// First bucket index the ring holds, and the bucket being served.
    base: u64,
    current: u64,
    heap: BinaryHeap<Reverse<Entry>>,
    sets_since_rebuild: usize,
}

impl Calendar {
    pub fn new(n: usize) -> Self {
        Calendar {
            n,
            // until the first rebuild chooses Δt, every event (but one at
            // t = 0) falls beyond the ring and waits in the overflow list,
            // six to a chunk: the events set while a simulation is built
            // (two per disk) never fill the heap
            width: 1.0,
            inv_width: f64::MAX,
            heads: vec![NIL; 1],
            overflow: NIL,
            // about 0.4 chunks a particle in steady state: reserved at once
            // (untouched capacity costs no memory) so that the pool is not
            // moved as it grows, which can leave the old copy resident
            pool: Vec::with_capacity(n / 2 + 16),
            free: NIL,
            base: 0,
            current: 0,
            heap: BinaryHeap::new(),
            sets_since_rebuild: 0,
        }
    }

    /// Bytes the calendar holds (capacities, so what it has allocated).
    pub fn bytes(&self) -> usize {
        self.heads.capacity() * 4
            + self.pool.capacity() * std::mem::size_of::<Chunk>()
            + self.heap.capacity() * std::mem::size_of::<Entry>()
    }

    #[inline(always)]
    fn bucket_of(&self, time: f64) -> u64 {
        (time * self.inv_width) as u64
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
            self.place(Entry { time_bits: time.to_bits(), particle: particle as u32 });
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

    #[inline(always)]
    fn place(&mut self, e: Entry) {
        let b = self.bucket_of(f64::from_bits(e.time_bits));
        if b <= self.current {
            self.heap.push(Reverse(e));
        } else if b < self.base + self.heads.len() as u64 {
            let slot = (b & (self.heads.len() as u64 - 1)) as usize;
            self.heads[slot] = self.link(self.heads[slot], e.particle);
        } else {
            self.overflow = self.link(self.overflow, e.particle);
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
    #[inline]
    pub fn peek_next<T: EventTimes + ?Sized>(&mut self, times: &T) -> (f64, usize) {
        if self.sets_since_rebuild > 16 * self.n + 1024 {
            self.rebuild(times);
        }
        loop {
            while let Some(&Reverse(top)) = self.heap.peek() {
                if times.time(top.particle as usize).to_bits() == top.time_bits {
                    if times.prefetching() {
                        // the event after this one is, unless a new one
                        // comes first, the earlier of the top's two children
                        let h = self.heap.as_slice();
                        let next = match (h.get(1), h.get(2)) {
                            (Some(a), Some(b)) => Some(a.max(b)),
                            (a, None) => a,
                            (None, b) => b,
                        };
                        if let Some(Reverse(e)) = next {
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
        let nb = self.heads.len() as u64;
        for _ in 0..nb {
            self.current += 1;
            if self.current >= self.base + nb {
                self.base = self.current;
                self.spill_overflow(times);
                // an overflow entry that is due now went to the heap
                if !self.heap.is_empty() {
                    return true;
                }
            }
            let slot = (self.current & (nb - 1)) as usize;
            let head = std::mem::replace(&mut self.heads[slot], NIL);
            if head != NIL {
                // an entry is live when its particle's time falls in this
                // bucket; a particle with two entries here (an old time and
                // its new one, both in the bucket) goes into the heap twice,
                // and the second copy is stale once the first is served
                let current = self.current;
                self.drain_list(head, |cal, p| {
                    let t = times.time(p as usize);
                    if t.is_finite() && cal.bucket_of(t) == current {
                        cal.heap.push(Reverse(Entry { time_bits: t.to_bits(), particle: p }));
                    }
                });
                if !self.heap.is_empty() {
                    if times.prefetching() {
                        self.prefetch_ahead(times);
                    }
                    return true;
                }
            }
        }
        // a whole turn of the ring held nothing due. The ring may still hold
        // entries: those the overflow spilled into it when the ring turned
        // during this walk, beyond where the walk stopped. Jumping to the
        // earliest overflow entry would serve them a ring period late, so the
        // queue is rebuilt from every particle's own event time (this is
        // rare: a turn of the ring is several mean event times)
        if !(0..self.n).any(|p| times.time(p).is_finite()) {
            return false;
        }
        self.rebuild(times);
        true
    }

    /// The prefetching pipeline, run as a bucket starts being served (a
    /// bucket's events take microseconds at N = 10^6, a miss about a tenth
    /// of one): stage 3 for this bucket's live entries, stage 2 for the
    /// next bucket's, stage 1 for all entries of the one after, and the
    /// first chunk of the one after that, so that walking it then does not
    /// miss. Entries added later are not covered; the heap's next event
    /// still gets [`EventTimes::prefetch_next`].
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
            let head = self.heads[slot];
            if head != NIL {
                crate::disk::prefetch(&self.pool[head as usize]);
            }
        }
    }

    /// The ring slot of bucket b, if the ring holds it.
    #[inline(always)]
    fn slot_in_ring(&self, b: u64) -> Option<usize> {
        let nb = self.heads.len() as u64;
        (b >= self.base && b < self.base + nb).then_some((b & (nb - 1)) as usize)
    }

    /// Calls `f` with each entry of bucket b (live or not), leaving it there.
    #[inline(always)]
    fn for_each_in(&self, b: u64, mut f: impl FnMut(u32)) {
        let Some(slot) = self.slot_in_ring(b) else { return };
        let mut k = self.heads[slot];
        while k != NIL {
            let c = &self.pool[k as usize];
            for &p in &c.particle[..c.len as usize] {
                f(p);
            }
            k = c.next;
        }
    }

    /// Moves the overflow entries that now fall inside the ring. An entry
    /// is its particle's current time, wherever that is now: one whose
    /// time was replaced by a nearer one is placed again beside that one's
    /// own entry, a copy the liveness checks above make harmless.
    fn spill_overflow<T: EventTimes + ?Sized>(&mut self, times: &T) {
        let head = std::mem::replace(&mut self.overflow, NIL);
        self.drain_list(head, |cal, p| {
            let t = times.time(p as usize);
            if t.is_finite() {
                cal.place(Entry { time_bits: t.to_bits(), particle: p });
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
        self.free = NIL;
        self.overflow = NIL;
        self.heads.iter_mut().for_each(|h| *h = NIL);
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
        // a power of two, so that a bucket's slot is a mask, not a division
        let buckets = ((HORIZON * count as f64 / EVENTS_PER_BUCKET) as usize).clamp(16, 1 << 24).next_power_of_two();
        self.width = width;
        self.inv_width = 1.0 / width;
        self.heads.resize(buckets, NIL);
        self.heads.truncate(buckets);
        self.heads.shrink_to_fit();
        self.current = self.bucket_of(now);
        self.base = self.current;
        for i in 0..self.n {
            let t = times.time(i);
            if t.is_finite() {
                self.place(Entry { time_bits: t.to_bits(), particle: i as u32 });
            }
        }
    }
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
        let n = 300;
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
        for step in 0..200_000 {
            let (t, i) = cal.peek_next();
            let (bt, bi) = brute_min(&times);
            assert_eq!((t, i), (bt, bi), "step {step}");
            let later = if step % 97 == 0 { t + 500.0 * rand() } else { t + rand() };
            times[i] = later;
            cal.set(i, later);
            if step % 13 == 0 {
                let j = (rand() * n as f64) as usize % n;
                let tj = if step % 39 == 0 { f64::INFINITY } else { t + 3.0 * rand() };
                times[j] = tj;
                cal.set(j, tj);
            }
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
    }

    #[test]
    fn each_event_gets_the_three_prefetch_stages_in_order_before_it_is_served() {
        // 400 particles spread evenly over time, each served once: every one
        // past the first buckets must have had stage 1, then 2, then 3, in
        // that order and before it was served; stage 3 only for the bucket
        // being served, stage 2 only for live entries of the next
        let n = 400;
        let mut t = Logged { times: (0..n).map(|k| 1.0 + 0.37 * k as f64).collect(), log: Default::default() };
        let mut cal = Calendar::new(n);
        cal.rebuild(&t);
        let (mut served, mut history) = (0, vec![]);
        loop {
            let (time, p) = cal.peek_next(&t);
            if !time.is_finite() {
                break;
            }
            let bucket = cal.bucket_of(time);
            let log = std::mem::take(&mut *t.log.borrow_mut());
            for (stage, q) in log {
                let b = cal.bucket_of(t.times[q as usize]);
                match stage {
                    3 => assert_eq!(b, cal.current, "stage 3 for particle {q}"),
                    2 => assert_eq!(b, cal.current + 1, "stage 2 for particle {q}"),
                    _ => assert_eq!(stage, 1),
                }
                history.push((stage, q));
            }
            let mine: Vec<u8> = history.iter().filter(|e| e.1 == p as u32).map(|e| e.0).collect();
            if bucket >= cal.base + 3 {
                assert_eq!(mine, vec![1, 2, 3], "particle {p}, served at {time}");
            }
            served += 1;
            t.times[p] = f64::INFINITY;
            cal.set(p, f64::INFINITY);
        }
        assert_eq!(served, n);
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
