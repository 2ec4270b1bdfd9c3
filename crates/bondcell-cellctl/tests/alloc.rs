//! Test 5: `step` allocates nothing. A counting global allocator (this
//! test binary only) counts the allocations made on this thread while
//! 10⁵ steps run, in every mode, trips and limits included.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use bondcell_cellctl::{CellController, Config, Measurement, Mode, SpeedSignal, TorqueSource};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // const-initialised, no destructor: reading it does not allocate
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if COUNTING.with(|c| c.get()) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_never_allocates() {
    let base = Config::table_ii();
    let vv = Mode::virtual_vehicle(bondcell_cellctl::paper::TABLE_II_INERTIA, 1e-3);
    let obs = TorqueSource::Observer { tau: 5e-3 };
    let tm = Mode::two_mass(
        bondcell_cellctl::paper::TABLE_II_INERTIA,
        1e-3,
        0.5,
        1e4,
        1.0,
    );
    let configs = [
        base,
        base.with_mode(vv),
        base.with_source(obs),
        base.with_source(obs).with_mode(vv),
        base.with_mode(tm),
        base.with_source(obs).with_mode(tm),
    ];
    // the allocator does count when on (a control, so the test can fail)
    COUNTING.with(|c| c.set(true));
    let probe = vec![1u8; 16];
    COUNTING.with(|c| c.set(false));
    drop(probe);
    assert_eq!(ALLOCATIONS.swap(0, Ordering::SeqCst), 1);

    let mut ctls: Vec<CellController> = configs
        .iter()
        .flat_map(|&c| {
            let ctl = CellController::new(c).unwrap();
            [ctl.clone(), ctl.with_speed_signal(SpeedSignal::SampleMean)]
        })
        .collect();
    let mut checksum = 0.0;
    COUNTING.with(|c| c.set(true));
    for ctl in ctls.iter_mut() {
        let mut applied = 0.0;
        for k in 0..100_000u32 {
            let t = f64::from(k) * 1e-3;
            let m = Measurement {
                speed: 30.0 + 20.0 * (0.3 * t).sin(),
                // past the torque limit now and then, a NaN once
                shaft_torque: if k == 77_777 {
                    f64::NAN
                } else {
                    3000.0 * (1.7 * t).sin()
                },
                applied_torque: applied,
            };
            let cmd = ctl.step(&m);
            applied = cmd.torque;
            checksum += cmd.torque;
            if k == 88_888 {
                ctl.reset();
            }
        }
    }
    COUNTING.with(|c| c.set(false));
    let n = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(checksum.is_finite());
    assert_eq!(n, 0, "{n} allocations in {} steps", 8 * 100_000);
}
