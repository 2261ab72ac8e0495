//! No heap allocation per frame in steady state: a counting global allocator (this test
//! binary's own) counts allocations while the core tracks targets that stay in view.

mod core_shapes;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use core_shapes::{Shape, render, shape_model};
use vigil::core::{Core, CoreConfig, NoStopwatch};
use vigil::frame::Frame;

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn steady_state_allocations(
    config: CoreConfig,
    model: vigil::core::ClassifierModel,
) -> (u64, usize) {
    let (w, h) = (320, 240);
    let mut shapes = [
        Shape::person(20.0, 150.0, 1.5),
        Shape::person(200.0, 190.0, -1.2),
        Shape::car(60.0, 40.0, 2.0),
    ];
    for s in &mut shapes {
        s.bounce = true;
    }
    // Frames are rendered before counting: only the core is measured.
    let frames: Vec<Frame> = (0..400u32)
        .map(|n| Frame::from_vec(w, h, render(w, h, &shapes, n, 3, 0), u64::from(n)).unwrap())
        .collect();
    let mut core = Core::new(config, model);
    for f in &frames[..200] {
        core.process(f, &NoStopwatch).unwrap();
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut targets = 0;
    for f in &frames[200..] {
        targets += core.process(f, &NoStopwatch).unwrap().targets.len();
    }
    (ALLOCATIONS.load(Ordering::Relaxed) - before, targets)
}

#[test]
fn steady_state_makes_no_allocation() {
    let (allocs, targets) = steady_state_allocations(CoreConfig::default(), shape_model());
    assert!(
        targets >= 2 * 200,
        "the scene is tracked ({targets} target-frames)"
    );
    assert_eq!(
        allocs, 0,
        "{allocs} allocations in 200 steady-state frames (vigil mode)"
    );
    let (allocs, targets) = steady_state_allocations(
        CoreConfig::paper(),
        vigil::core::ClassifierModel::builtin_paper(),
    );
    assert!(targets > 0, "paper mode tracks something");
    assert_eq!(
        allocs, 0,
        "{allocs} allocations in 200 steady-state frames (paper mode)"
    );
}
