//! Arrays of `u32` that start on a cache line.
//!
//! The neighbour rows and the grid's cells are runs of 8 or 16 `u32` (32
//! or 64 bytes), each meant to be half a cache line or one, so that a
//! prefetch of a row's first line brings all of it. A `Vec<u32>` does not
//! start on a line: the system allocator gives 16-byte alignment, and
//! glibc's large allocations start 16 bytes into a page. With it, half of
//! the 32-byte rows and every 64-byte one lay across two lines, the second
//! of which no prefetch asked for.
//!
//! The array is a `Vec` of whole 64-byte lines, seen as `u32`s
//! (`bytemuck`'s cast, which the compiler folds: no more work an access
//! than a `Vec<u32>`'s). Zeroing it writes every byte, where `vec![0u32;
//! n]` gets pages the kernel zeroes when first touched; both users write
//! into nearly every page anyway (the rows of the disks with neighbours at
//! the first shells, every cell's count at each renumbering): the peak
//! memory at N = 10^6 was 191 bytes a disk before and after.

use std::ops::{Deref, DerefMut};

use bytemuck::{Pod, Zeroable};

/// `u32`s a cache line holds.
const LINE_WORDS: usize = 16;

#[derive(Clone, Copy, Debug, Pod, Zeroable)]
#[repr(C, align(64))]
struct Line([u32; LINE_WORDS]);

/// Zeroed `u32`s, the first on a 64-byte boundary; the length is rounded
/// up to whole cache lines.
#[derive(Clone, Debug)]
pub(crate) struct LineVec(Vec<Line>);

impl LineVec {
    /// At least `len` of them.
    pub(crate) fn zeroed(len: usize) -> Self {
        LineVec(vec![Line::zeroed(); len.div_ceil(LINE_WORDS)])
    }

    /// Bytes allocated.
    pub(crate) fn bytes(&self) -> usize {
        self.0.capacity() * std::mem::size_of::<Line>()
    }
}

impl Deref for LineVec {
    type Target = [u32];
    #[inline(always)]
    fn deref(&self) -> &[u32] {
        bytemuck::cast_slice(&self.0)
    }
}

impl DerefMut for LineVec {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [u32] {
        bytemuck::cast_slice_mut(&mut self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_on_a_cache_line_and_keeps_its_place_and_contents_when_cloned() {
        for len in [0, 1, 15, 16, 17, 1000, 8 << 20] {
            let mut v = LineVec::zeroed(len);
            assert_eq!(v.len(), len.next_multiple_of(16));
            assert_eq!(v.as_ptr() as usize % 64, 0, "length {len}");
            assert!(v.iter().all(|&x| x == 0));
            for (k, x) in v.iter_mut().enumerate() {
                *x = k as u32;
            }
            let c = v.clone();
            assert_eq!(c.as_ptr() as usize % 64, 0, "the copy, length {len}");
            assert_eq!(&c[..], &v[..]);
        }
    }
}
