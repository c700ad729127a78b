//! The event calendar: one pending event per particle, kept in a complete
//! binary tournament tree keyed by particle (Marín, Risso & Cordero,
//! J. Comput. Phys. 109, 306 (1993)).
//!
//! Leaf `i` holds particle i's next event time; every inner node holds the
//! earlier of its two children as (time, particle). Changing one particle's
//! time replays the matches on its path to the root: log2(N) steps with no
//! allocation and no search, and the next event is always at the root. Each
//! node keeps its time beside the winner so a match reads one cache line.

#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node {
    time: f64,
    particle: u32,
}

const EMPTY: Node = Node {
    time: f64::INFINITY,
    particle: u32::MAX,
};

#[derive(Clone, Debug)]
pub struct Calendar {
    /// nodes[1] is the root, leaves start at `leaves`; nodes[0] is unused.
    nodes: Vec<Node>,
    leaves: usize,
}

impl Calendar {
    pub fn new(n: usize) -> Self {
        let leaves = n.next_power_of_two().max(2);
        let mut nodes = vec![EMPTY; 2 * leaves];
        for i in 0..n {
            nodes[leaves + i].particle = i as u32;
        }
        Calendar { nodes, leaves }
    }

    /// The earliest event: (time, particle).
    #[inline(always)]
    pub fn next(&self) -> (f64, usize) {
        let root = self.nodes[1];
        (root.time, root.particle as usize)
    }

    #[inline(always)]
    pub fn time_of(&self, particle: usize) -> f64 {
        self.nodes[self.leaves + particle].time
    }

    /// Set particle's event time and replay its path to the root.
    #[inline]
    pub fn set(&mut self, particle: usize, time: f64) {
        let mut k = self.leaves + particle;
        self.nodes[k].time = time;
        while k > 1 {
            let left = self.nodes[k & !1];
            let right = self.nodes[k | 1];
            k >>= 1;
            // ties go to the left child (the lower particle index), so the
            // order of simultaneous events does not depend on update order
            self.nodes[k] = if right.time < left.time { right } else { left };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_is_always_the_minimum() {
        let n = 37;
        let mut cal = Calendar::new(n);
        let mut times = vec![f64::INFINITY; n];
        let mut state = 12345u64;
        for _ in 0..5000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let i = (state >> 33) as usize % n;
            let t = ((state >> 11) % 1000) as f64;
            times[i] = t;
            cal.set(i, t);
            let (tmin, imin) = cal.next();
            let best = times.iter().cloned().fold(f64::INFINITY, f64::min);
            assert_eq!(tmin, best);
            assert_eq!(times[imin], best);
            // ties resolve to the lowest index
            let first = times.iter().position(|&x| x == best).unwrap();
            assert_eq!(imin, first);
        }
    }
}
