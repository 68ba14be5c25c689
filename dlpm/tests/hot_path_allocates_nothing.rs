//! The controller's per-sample work and the plant's step allocate nothing once their
//! workspaces exist (a real-time step must not wait on the allocator): counted with a global allocator
//! wrapper in this test binary.

use dlpm::control::commutation::{
    add_disturbance_feedforward, overactuated, rigid_body, MinNormSolver,
};
use dlpm::control::controller::{Controller, ControllerConfig, ControllerOutputs, NominalModel};
use dlpm::control::feedback::{ControllerSpec, Feedback};
use dlpm::control::trajectory::{Bounds, Profile};
use dlpm::plant::{Plant, PlantConfig, PlantInputs, Realism};
use dlpm::rng::Rng;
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

/// The whole loop: `Controller::step` (estimation, reference, feedback, switching, Γ̂ lookup,
/// overactuated solve with a disturbance and (13), a learned feedforward) and `Plant::step` (amplifiers, Γ lookup,
/// ZOH, limits, sensors), during a move across the switching line. Needs the nominal tables
/// (`$DLPM_CACHE_DIR`, built on a miss).
#[test]
fn controller_sample_and_plant_step_do_not_allocate() {
    let m = NominalModel::reference(None, 2, &|s| eprintln!("{s}")).unwrap();
    let ctrl_cfg = ControllerConfig {
        x_ref: -0.001,
        y_ref: -0.02,
        traj_dx: 0.002,
        t_move: 0.001,
        dist_coil: 11,
        dist_amp: 0.3,
        dist_freq: 226.5,
        ff_oa: true,
        // a learned wrench (ILC) that starts and ends inside the armed steps: before, inside
        // and held after its samples
        learned_ff: Some(dlpm::control::learning::LearnedFeedforward {
            ts_s: 1e-4,
            t_first_after_move_s: 0.05,
            wrench: vec![[1e-3, -1e-3, 2e-3, 0.0, 1e-5, 0.0]; 1000],
        }),
        ..ControllerConfig::default()
    };
    let plant_cfg = PlantConfig {
        initial_pose: m.geometry.nominal_pose(-0.001, -0.02).to_array(),
        realism: Realism {
            amplifier_bandwidth_hz: 5000.0,
            ..Realism::off()
        },
        ..PlantConfig::default()
    };
    let mut plant = Plant::from_parts(
        plant_cfg,
        m.geometry.clone(),
        m.plate.clone(),
        m.tables.clone(),
    )
    .unwrap();
    let mut ctrl = Controller::new(&ctrl_cfg, &m).unwrap();
    let mut out = ControllerOutputs::new(&ctrl);
    ctrl.initial_outputs(0.0, &mut out).unwrap();
    let (mut i, mut sel) = (out.i.clone(), out.sel.clone());
    let mut switches = 0;
    let mut step = |k: usize, plant: &mut Plant, out: &mut ControllerOutputs| {
        let y = plant.outputs().readings.y;
        ctrl.step(k as f64 * 1e-4, &y, out).unwrap();
        plant
            .step(
                &PlantInputs {
                    currents_a: &i,
                    sel: &sel,
                },
                1e-4,
            )
            .unwrap();
        switches += (out.sel != sel) as usize;
        i.copy_from_slice(&out.i);
        sel.copy_from_slice(&out.sel);
    };
    for k in 0..3 {
        step(k, &mut plant, &mut out);
    }
    ARMED.with(|a| a.set(true));
    for k in 3..3000 {
        step(k, &mut plant, &mut out);
    }
    ARMED.with(|a| a.set(false));
    let allocations = ALLOCS.with(|n| n.get());
    assert!(
        switches > 0,
        "the move should cross the switching line x = 0"
    );
    assert_eq!(
        allocations, 0,
        "allocations in the controller sample or plant step"
    );
}
