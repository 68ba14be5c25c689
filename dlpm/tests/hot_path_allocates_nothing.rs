//! The controller's per-sample work allocates nothing once its workspaces exist (STYLE.md:
//! "doStep allocates nothing"): counted with a global allocator wrapper in this test binary.

use dlpm::commutation::{add_disturbance_feedforward, overactuated, rigid_body, MinNormSolver};
use dlpm::feedback::{ControllerSpec, Feedback};
use dlpm::rng::Rng;
use dlpm::trajectory::{Bounds, Profile};
use faer::Mat;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

// Per thread, so that the test harness's own threads (which allocate now and then while the
// test runs) are not counted. Const-initialised thread locals without destructors do not
// allocate themselves.
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn commutation_feedback_and_trajectory_steps_do_not_allocate() {
    let mut rng = Rng::new(3);
    let base = Mat::from_fn(10, 40, |_, _| rng.normal());
    let drift = Mat::from_fn(10, 40, |_, _| rng.normal());
    let mut rank_deficient = base.clone();
    for c in 0..40 {
        rank_deficient[(9, c)] = rank_deficient[(8, c)];
    }
    let mut solver = MinNormSolver::new(10, 40);
    let mut fb = Feedback::new(&ControllerSpec::default()).unwrap();
    let profile = Profile::plan(0.1, &Bounds::MOTION_EXPERIMENT, 1e-4).unwrap();
    let mut gamma = base.clone();
    let mut currents = vec![0.0; 40];
    let mut demand = [0.0; 10];

    ARMED.with(|a| a.set(true));
    let mut flagged = 0;
    for k in 0..200u64 {
        let t = k as f64 * 1e-3;
        for c in 0..40 {
            for r in 0..10 {
                gamma[(r, c)] = base[(r, c)] + t * drift[(r, c)];
            }
        }
        let reference = profile.at_sample(k * 100);
        let w = fb.wrench_demand(
            &[reference.pos, 0.0, 0.0, 0.0, 0.0, 0.0],
            &[0.0; 6],
            &[reference.acc, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        demand[..6].copy_from_slice(&w);
        demand[6..].iter_mut().for_each(|d| *d = 0.0);
        add_disturbance_feedforward(gamma.as_ref(), 5, 0.3, &mut demand).unwrap();
        let st =
            overactuated(&mut solver, gamma.as_ref(), Some(5), &demand, &mut currents).unwrap();
        assert!(!st.rank_deficient);
        rigid_body(
            &mut solver,
            gamma.as_ref(),
            Some(5),
            &demand[..6],
            &mut currents,
        )
        .unwrap();
        // The rank-deficient path (exact SVD) must not allocate either.
        let st = overactuated(
            &mut solver,
            rank_deficient.as_ref(),
            None,
            &demand,
            &mut currents,
        )
        .unwrap();
        flagged += st.rank_deficient as usize;
    }
    ARMED.with(|a| a.set(false));
    let allocations = ALLOCS.with(|n| n.get());
    assert_eq!(flagged, 200);
    assert_eq!(allocations, 0, "allocations in the hot path");
}
