//! Heap accounting for the bench: [`CountingAllocator`], the system
//! allocator with a count of the bytes in use and their peak, and the peak
//! measurement of one call ([`reset_peak`], then [`peak_above`]). The bench
//! binary (`src/bin/bench.rs`) installs it as its global allocator; counting
//! stays off until a measurement starts, so the setup between measurements
//! pays nothing for it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering};

/// Heap bytes currently allocated through [`CountingAllocator`] since
/// counting was switched on (signed: a block allocated before and freed
/// after takes it below zero, which only shifts the baseline).
static CURRENT: AtomicIsize = AtomicIsize::new(0);
/// Largest value of [`CURRENT`] since the last [`reset_peak`].
static PEAK: AtomicIsize = AtomicIsize::new(0);
/// Whether allocations are counted: from the first measurement on
/// ([`reset_peak`]), so that nothing before it pays the two contended
/// atomic operations per allocation.
static COUNTING: AtomicBool = AtomicBool::new(false);

/// The system allocator, counting the bytes in use and their peak.
///
/// Relaxed atomics suffice: the counters are only read between measured
/// calls, after the threads that allocated have been joined.
pub struct CountingAllocator;

fn grown(bytes: usize) {
    if COUNTING.load(Ordering::Relaxed) {
        let now = CURRENT.fetch_add(bytes as isize, Ordering::Relaxed) + bytes as isize;
        if now > PEAK.load(Ordering::Relaxed) {
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
    }
}

fn shrunk(bytes: usize) {
    if COUNTING.load(Ordering::Relaxed) {
        CURRENT.fetch_sub(bytes as isize, Ordering::Relaxed);
    }
}

/// Switches counting on (for the rest of the process).
fn start_counting() {
    COUNTING.store(true, Ordering::Relaxed);
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds the
// `GlobalAlloc` contract; the counters only observe sizes.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as ours.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grown(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as ours.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grown(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with `layout` (we forward every allocation).
        unsafe { System.dealloc(ptr, layout) };
        shrunk(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: same contract as ours.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                grown(new_size - layout.size());
            } else {
                shrunk(layout.size() - new_size);
            }
        }
        p
    }
}

/// Starts a memory measurement: the peak is set to the bytes in use now,
/// which are returned as the baseline.
pub(super) fn reset_peak() -> isize {
    start_counting();
    let now = CURRENT.load(Ordering::Relaxed);
    PEAK.store(now, Ordering::Relaxed);
    now
}

/// Peak heap above `baseline` since the matching [`reset_peak`].
pub(super) fn peak_above(baseline: isize) -> usize {
    (PEAK.load(Ordering::Relaxed) - baseline).max(0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hint::black_box;

    /// The library's unit tests run in a binary of their own, which counts
    /// as the bench binary does.
    #[global_allocator]
    static ALLOCATOR: CountingAllocator = CountingAllocator;

    #[test]
    fn the_counting_allocator_sees_a_large_vector() {
        let base = reset_peak();
        let v = black_box(vec![0u8; 1 << 20]);
        drop(v);
        // Other tests run in parallel threads and may free a little meanwhile.
        assert!(peak_above(base) >= 1 << 19, "{}", peak_above(base));
    }
}
