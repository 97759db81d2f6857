//! The closed loop allocates nothing: a counting global allocator sees zero allocations
//! during a whole paper flight (60 000 steps) whose observer stores nothing.

// The only unsafe code in the workspace: a counting allocator must implement the unsafe
// `GlobalAlloc` trait; it forwards every call to the system allocator unchanged.
#![allow(unsafe_code)]

use airship_sim::fixtures::paper_nominal;
use airship_sim::{initial_state, run};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // const-initialised, no destructor: safe to touch from inside the allocator.
    // Only the test's own thread counts (the harness allocates on other threads meanwhile).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTING.with(|c| c.get()) {
        ALLOCS.with(|n| n.set(n.get() + 1));
    }
}

// Forwards to the system allocator (so its safety contract is the system allocator's) and counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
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
    COUNTING.with(|c| c.set(true));
    let rep = run(&plant, &mut driver, &reference, &cfg, x0, |s| last_z = s.position_g.z);
    COUNTING.with(|c| c.set(false));
    let n = ALLOCS.with(|n| n.get());
    assert_eq!(rep.steps, 60_000);
    assert!(last_z > 4.9);
    assert_eq!(n, 0, "the closed loop allocated {n} times");
    // the counter is live: an allocation on this thread is seen
    COUNTING.with(|c| c.set(true));
    let v = std::hint::black_box(vec![1u8; 64]);
    COUNTING.with(|c| c.set(false));
    assert_eq!(v.len(), 64);
    assert_eq!(ALLOCS.with(|n| n.get()), 1);
}
