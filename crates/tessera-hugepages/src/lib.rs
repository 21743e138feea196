//! Transparent huge pages for large blocks of host memory: a global allocator that asks the
//! kernel for them on every large allocation, and the same advice for memory mapped from a
//! Vulkan driver.
//!
//! Why: preparing a 4096² texture touches hundreds of megabytes of fresh memory (the decoded
//! image, its mip chains, the staging copy, and on lavapipe the image itself). With 4 KiB pages
//! every first touch of every page is a fault that zeroes it; measured on lavapipe, those faults
//! were a third of the preparation's CPU time. Debian's kernels set THP to `madvise`, so a
//! process gets 2 MiB pages only where it asks for them with `madvise(MADV_HUGEPAGE)`. Asking
//! changes no contents and no addresses; on other systems, or where THP is off, it does nothing.
//!
//! Only regions of at least [`MIN_BYTES`] are advised, and only the 2 MiB-aligned part inside
//! them, so no small allocation and no neighbouring memory changes.

use std::alloc::{GlobalAlloc, Layout, System};

/// Allocations smaller than this are left alone (4 MiB: at least one whole aligned huge page
/// lies inside any such block).
pub const MIN_BYTES: usize = 4 << 20;

const HUGE_PAGE: usize = 2 << 20;

/// The largest 2 MiB-aligned range inside `[start, start + len)`, as (start, len); `None` when
/// the region is under [`MIN_BYTES`] or holds no whole huge page.
pub fn aligned_interior(start: usize, len: usize) -> Option<(usize, usize)> {
    if len < MIN_BYTES {
        return None;
    }
    let first = start.checked_add(HUGE_PAGE - 1)? & !(HUGE_PAGE - 1);
    let end = start.checked_add(len)? & !(HUGE_PAGE - 1);
    (end > first).then(|| (first, end - first))
}

/// Asks the kernel to back `[ptr, ptr + len)` with transparent huge pages where it can (the
/// aligned interior of a region of at least [`MIN_BYTES`]). Advice only: a refusal (no THP, an
/// old kernel, memory that is not anonymous) is ignored, and contents are unchanged.
///
/// Call it before the memory is first written: pages already touched stay small until the
/// kernel's background collapse, if ever.
pub fn advise(ptr: *const u8, len: usize) {
    if let Some((start, len)) = aligned_interior(ptr as usize, len) {
        madvise_hugepage(start, len);
    }
}

#[cfg(target_os = "linux")]
fn madvise_hugepage(start: usize, len: usize) {
    // SAFETY: madvise with MADV_HUGEPAGE only changes how the kernel backs the range; it never
    // moves, frees or changes memory, and fails harmlessly (EINVAL/ENOMEM) on ranges it cannot
    // advise. The range lies inside a live allocation of the caller's.
    let rc = unsafe { libc::madvise(start as *mut libc::c_void, len, libc::MADV_HUGEPAGE) };
    let _ = rc;
}

#[cfg(not(target_os = "linux"))]
fn madvise_hugepage(_start: usize, _len: usize) {}

/// The system allocator, with [`advise`] on every block of at least [`MIN_BYTES`].
///
/// ```ignore
/// #[global_allocator]
/// static ALLOC: tessera_hugepages::HugePages = tessera_hugepages::HugePages;
/// ```
///
/// glibc serves such blocks with fresh `mmap`s, so the advice reaches them before their first
/// touch. Peak memory can grow by under 2 MiB per large block (a partly used huge page).
pub struct HugePages;

// SAFETY: every method forwards to `System` unchanged and only adds advice on the block it
// returns, which keeps `GlobalAlloc`'s contract (the same pointer, size and alignment rules).
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is passed on to `System`.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            advise(p, layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            advise(p, layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with `layout` (every block here does).
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as for `dealloc`, and `new_size` is the caller's valid new size.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            advise(p, new_size);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_regions_are_left_alone() {
        assert_eq!(aligned_interior(0, MIN_BYTES - 1), None);
        assert_eq!(aligned_interior(HUGE_PAGE, 1 << 20), None);
    }

    #[test]
    fn only_whole_aligned_huge_pages_inside_the_region() {
        // Starts 4 KiB past a boundary: the interior starts at the next boundary and ends at
        // the last one inside.
        let start = 10 * HUGE_PAGE + 4096;
        let (s, l) = aligned_interior(start, 3 * HUGE_PAGE).unwrap();
        assert_eq!(s, 11 * HUGE_PAGE);
        assert_eq!(l, 2 * HUGE_PAGE);
        assert!(s >= start && s + l <= start + 3 * HUGE_PAGE);
        // Already aligned: all of it.
        assert_eq!(
            aligned_interior(4 * HUGE_PAGE, 2 * HUGE_PAGE),
            Some((4 * HUGE_PAGE, 2 * HUGE_PAGE))
        );
    }

    #[test]
    fn address_overflow_is_no_region() {
        assert_eq!(aligned_interior(usize::MAX - 4096, MIN_BYTES), None);
    }

    #[test]
    fn blocks_from_the_allocator_keep_their_contents() {
        let a = HugePages;
        let layout = Layout::from_size_align(MIN_BYTES * 2, 64).unwrap();
        // SAFETY: a non-zero layout; the block is freed with the same layout.
        unsafe {
            let p = a.alloc_zeroed(layout);
            assert!(!p.is_null());
            let s = std::slice::from_raw_parts_mut(p, layout.size());
            assert!(s.iter().all(|&b| b == 0));
            s.iter_mut().enumerate().for_each(|(i, b)| *b = i as u8);
            let q = a.realloc(p, layout, MIN_BYTES * 3);
            let s = std::slice::from_raw_parts(q, MIN_BYTES * 2);
            assert!(s.iter().enumerate().all(|(i, &b)| b == i as u8));
            a.dealloc(q, Layout::from_size_align(MIN_BYTES * 3, 64).unwrap());
        }
    }
}
