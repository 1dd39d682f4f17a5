//! `Controller::step` allocates nothing: a counting global allocator wraps
//! the system one, and counts every allocation made on the ticking thread
//! while it runs thousands of ticks of the built-in walk (both
//! controllers, through standing, the delay line filling, and walking).
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use walkmimic_core::control::controller::{Controller, ControllerParams, ControllerState};
use walkmimic_core::control::imitation::Mode;
use walkmimic_core::control::{Measurement, ZmpSource};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn controller_step_never_allocates() {
    walkmimic::sim::run_in_thread(|| {
        let rec = walkmimic::builtin::generate(&Default::default()).expect("built-in walk");
        for mode in [Mode::Imitation, Mode::Conventional] {
            let mut c = Box::new(Controller::EMPTY);
            c.init(&ControllerParams::new(mode)).expect("init");
            let mut q = c.initial_pose().1;
            let mut next = 0;
            let mut current = rec.samples[0];
            let t0 = current.time;
            let mut walking = 0u32;
            ALLOCATIONS.store(0, Ordering::Relaxed);
            COUNTING.with(|f| f.set(true));
            for k in 0..6000 {
                let t = k as f64 * 0.001;
                while next < rec.samples.len() && rec.samples[next].time - t0 <= t + 1e-12 {
                    current = rec.samples[next];
                    next += 1;
                }
                let zmp = if k % 2 == 0 {
                    ZmpSource::Point([0.0, 0.0])
                } else {
                    ZmpSource::None
                };
                let out = c.step(&current, &Measurement { q, zmp }).expect("tick");
                q = out.q_cmd;
                walking += u32::from(out.state == ControllerState::Walking);
            }
            COUNTING.with(|f| f.set(false));
            let n = ALLOCATIONS.load(Ordering::Relaxed);
            assert!(walking > 3000, "{mode:?}: walked {walking} ticks");
            assert_eq!(
                n, 0,
                "{mode:?}: Controller::step allocated {n} times in 6000 ticks"
            );
        }
    });
}
