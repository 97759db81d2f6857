//! The closed loop allocates nothing: a counting global allocator sees zero allocations
//! during a whole paper flight (60 000 steps) whose observer stores nothing.

// The only unsafe code in the workspace: a counting allocator must implement the unsafe
// `GlobalAlloc` trait; it forwards every call to the system allocator unchanged.
#![allow(unsafe_code)]

use airship_sim::fixtures::paper_nominal;
use airship_sim::{initial_state, run};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// Forwards to the system allocator (so its safety contract is the system allocator's) and counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_whole_flight_allocates_nothing() {
    let (plant, mut driver, reference, cfg) = paper_nominal();
    let x0 = initial_state(&driver, nalgebra::Vector3::zeros());
    let mut last_z = 0.0;
    let before = ALLOCS.load(Ordering::SeqCst);
    let rep = run(&plant, &mut driver, &reference, &cfg, x0, |s| last_z = s.position_g.z);
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(rep.steps, 60_000);
    assert!(last_z > 4.9);
    assert_eq!(after - before, 0, "the closed loop allocated {} times", after - before);
}
