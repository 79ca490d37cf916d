//! A test aid: a global allocator that counts the allocations of the
//! current thread, so that a test can prove a stepping path allocates
//! nothing. Each test binary that needs it declares it:
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: fmu_export::alloc_count::Counting = fmu_export::alloc_count::Counting;
//! ```
//!
//! Nothing in the FMUs uses it; it lives here so that the tests of every
//! crate count the same way.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Forwards to the system allocator, counting allocations and
/// reallocations per thread (frees are not counted).
pub struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the
// counter is a const-initialised thread-local Cell, which itself never
// allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations (and reallocations) of this thread so far, under
/// [`Counting`]; always 0 if it is not the global allocator.
pub fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}
