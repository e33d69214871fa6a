//! The step allocates nothing once its buffers have their size: a counting global allocator
//! watches a few steps of a small 3D dam break after warm-up steps.

mod common;

use common::*;
use sph::solver::Solver;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const STEPS: u64 = sph::solver::REORDER_INTERVAL + 2;

#[test]
fn a_step_allocates_nothing_after_warm_up() {
    let text = "version = 1\nname = \"alloc\"\ndimension = 3\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 0.2]\ny = [0.0, 0.1]\nz = [0.0, 0.15]\n\
                still_water = false\n[[fluid_block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.08, 0.1, 0.1]\n\
                [time]\nend = 1.0\n[walls]\nsides = [\"bottom\", \"x_min\", \"x_max\", \"y_min\", \"y_max\"]\n";
    let case = case(text);
    let mut s = Solver::new(&case, &particles(&case)).unwrap();
    // As the binary runs (sph::on_pool): from the pool's threads. A parallel loop started from
    // outside the pool queues its job on rayon's injector, which allocates a block of queue
    // slots now and then: rayon's, not the step's.
    let n = sph::on_pool(|| {
        // Warm-up: the buffers reach their size, and the particles are reordered once (step 0).
        for _ in 0..3 {
            s.advance(&mut []).unwrap_or_else(|b| panic!("{b}"));
        }
        // The steps watched include a reorder (every REORDER_INTERVAL steps).
        ALLOCATIONS.store(0, Ordering::SeqCst);
        COUNTING.store(true, Ordering::SeqCst);
        for _ in 0..STEPS {
            if let Err(b) = s.advance(&mut []) {
                COUNTING.store(false, Ordering::SeqCst);
                panic!("{b}");
            }
        }
        COUNTING.store(false, Ordering::SeqCst);
        ALLOCATIONS.load(Ordering::SeqCst)
    });
    assert_eq!(n, 0, "{n} allocations in {STEPS} steps");
}
