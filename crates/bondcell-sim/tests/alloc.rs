//! No allocation per evaluation: the rates, with and without nonlinear
//! loops solved by Newton, and the samples of sampled signals, counted by
//! a global allocator (this test binary's own).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use bondcell_equations::derive;
use bondcell_graph::{ElementKind as K, GraphBuilder, LawText as L, SignalText as S};
use bondcell_sim::Plant;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn rates_with_newton_loops_and_samples_allocate_nothing() {
    // The circuit of the equations crate's nonlinear-loop test, driven by
    // a sampled source: V -> R1 -> node u -> { R2: e = f + a·f³ ; R3 -> C }.
    let mut b = GraphBuilder::new();
    b.parameter("a", 1.0);
    b.signal("i2", S::Flow("R2".into()))
        .signal("V", S::sampled("1 + 0.1*i2", "0.01", "1"));
    b.element(K::MSe, "Vs", L::value("V"))
        .element(K::One, "j1", L::None)
        .element(K::R, "R1", L::value("1"))
        .element(K::Zero, "node", L::None)
        .element(K::R, "R2", L::effort("f + a*f^3"))
        .element(K::One, "j2", L::None)
        .element(K::R, "R3", L::value("0.5"))
        .element(K::C, "C1", L::value("2"));
    b.bond("Vs", "j1")
        .bond("j1", "R1")
        .bond("j1", "node")
        .bond("node", "R2")
        .bond("node", "j2")
        .bond("j2", "R3")
        .bond("j2", "C1");
    let sys = derive(&b.build().unwrap()).unwrap();
    assert!(!sys.implicit.is_empty(), "the loop is left to Newton");
    let mut plant = Plant::new(&sys, &[], &[]).unwrap();
    let mut dx = [0.0];
    // The first calls set up the work space.
    plant.rates(0.0, &[0.2], &mut dx).unwrap();
    plant.sample(0, 0.0, &[0.2]).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 0..200 {
        let q = 0.2 + 0.001 * f64::from(k);
        plant.rates(0.0, &[q], &mut dx).unwrap();
        plant.sample(0, 0.0, &[q]).unwrap();
    }
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed) - before, 0);
    assert!(dx[0].is_finite());
}
