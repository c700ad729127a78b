//! Huge pages for the engine's big per-disk arrays.
//!
//! From about 10^5 disks the event loop reads the disk records, event
//! records, neighbour rows and grid at random places spread over tens to
//! hundreds of megabytes. With 4 KiB pages nearly every such read also
//! misses the TLB (a few thousand entries cover a few megabytes), and the
//! page walk is one more dependent memory access. Asking the kernel to back
//! these arrays with 2 MiB pages (transparent huge pages, `madvise`) takes
//! that walk away. It changes no byte of the arrays, so trajectories are
//! the same; where the kernel has no huge pages the request is refused and
//! nothing changes.

/// Arrays smaller than this are left alone (they sit in a few pages and the
/// caches anyway).
pub(crate) const HUGE_FROM_BYTES: usize = 4 << 20;

/// Size of a huge page on x86-64 and most 64-bit Linux systems.
const HUGE_PAGE: usize = 2 << 20;

/// Asks for the whole 2 MiB pages inside `v`'s memory to be huge pages, now
/// (the pages already written are collapsed into huge ones) and when the
/// array's untouched pages are first written. Every page of `v` should
/// have been written already: collapsing fills the rest of a huge page.
/// True when the kernel collapsed the pages.
pub(crate) fn advise_huge<T>(v: &[T]) -> bool {
    let bytes = std::mem::size_of_val(v);
    if bytes < HUGE_FROM_BYTES {
        return false;
    }
    let start = (v.as_ptr() as usize).next_multiple_of(HUGE_PAGE);
    let end = (v.as_ptr() as usize + bytes) / HUGE_PAGE * HUGE_PAGE;
    if end <= start {
        return false;
    }
    advise(start, end - start)
}

#[cfg(target_os = "linux")]
fn advise(start: usize, len: usize) -> bool {
    // SAFETY: both advices concern memory this process owns (whole pages
    // inside a live allocation) and keep its contents: MADV_HUGEPAGE only
    // marks the range, MADV_COLLAPSE copies its pages into huge ones,
    // byte for byte. A refusal (no THP in the kernel, no huge page free)
    // is an error return and changes nothing.
    unsafe {
        let p = start as *mut libc::c_void;
        libc::madvise(p, len, libc::MADV_HUGEPAGE);
        libc::madvise(p, len, libc::MADV_COLLAPSE) == 0
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_start: usize, _len: usize) -> bool {
    false
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// Kilobytes of huge pages in the mapping that holds `addr`, from
    /// /proc/self/smaps.
    fn huge_kb_at(addr: usize) -> Option<usize> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
        let mut inside = false;
        for line in smaps.lines() {
            if let Some((range, _)) = line.split_once(' ')
                && let Some((a, b)) = range.split_once('-')
                && let (Ok(a), Ok(b)) = (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
            {
                inside = (a..b).contains(&addr);
            } else if inside && let Some(rest) = line.strip_prefix("AnonHugePages:") {
                return rest.trim().trim_end_matches("kB").trim().parse().ok();
            }
        }
        None
    }

    #[test]
    fn a_big_array_gets_huge_pages_with_its_bytes_unchanged() {
        let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled").unwrap_or_default();
        let v: Vec<u64> = (0..(16usize << 20) / 8).map(|k| k as u64 * 2_654_435_761).collect();
        let small: Vec<u64> = vec![1; 1000];
        assert!(!advise_huge(&small), "a small array is left alone");
        let collapsed = advise_huge(&v);
        assert!(v.iter().enumerate().all(|(k, &x)| x == k as u64 * 2_654_435_761), "contents kept");
        if thp.contains("[never]") || thp.is_empty() {
            // no huge pages on this kernel: the request must say so
            assert!(!collapsed);
            return;
        }
        assert!(collapsed, "the kernel offers huge pages ({}) but refused", thp.trim());
        let kb = huge_kb_at(v.as_ptr() as usize + (8 << 20)).expect("the array's mapping in smaps");
        // 16 MiB hold at least seven whole aligned 2 MiB pages
        assert!(kb >= 7 * 2048, "{kb} kB of huge pages");
    }

    #[test]
    fn a_large_simulation_puts_its_disk_records_on_huge_pages() {
        use crate::boundary::{HorizontalWall, SideWalls};
        use crate::simulation::HUGE_PAGES_FROM;
        let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled").unwrap_or_default();
        if thp.contains("[never]") || thp.is_empty() {
            return;
        }
        let params = |n: usize| crate::Params {
            n,
            width: (n as f64).sqrt() * 2.0,
            height: (n as f64).sqrt() * 2.0,
            gravity: 0.01,
            restitution: 0.95,
            bottom: HorizontalWall::Thermal,
            top: HorizontalWall::Elastic,
            sides: SideWalls::Elastic,
            wall_temperature: 1.0,
            pair_collisions: true,
            shell: 0.6,
            seed: 3,
            tc: 0.0,
            depth: None,
            periodic_y: false,
        };
        let huge_under_disks = |s: &crate::Simulation| {
            let d = &s.state.disks.disks;
            huge_kb_at(d.as_ptr() as usize + std::mem::size_of_val(&d[..]) / 2).unwrap_or(0)
        };
        let big = crate::Simulation::new(params(HUGE_PAGES_FROM)).unwrap();
        // 32 MB of disk records: at least 14 whole 2 MiB pages
        assert!(huge_under_disks(&big) >= 14 * 2048, "{} kB", huge_under_disks(&big));
        assert!(big.advise_huge_pages(), "asked again: still granted");
        drop(big);
        // (smaps cannot tell: memory freed by the big one and marked may
        // be reused by the small one's arrays)
        let below = crate::Simulation::new(params(HUGE_PAGES_FROM / 4)).unwrap();
        assert!(!below.advise_huge_pages(), "below the threshold nothing is asked");
    }
}
