//! Cost of one controller sample (`dlpm::control::controller::Controller::step`, the body of the
//! controller FMU's doStep at h = T_s; docs/design.md §7, aim ≤ 10 µs): position estimation (warm
//! start), reference, feedback + feedforward of 6 DOFs, switching, Γ̂(q̂) of the 40 active coils
//! from the nominal coupling tables, the overactuation feedforward (13) and the overactuated
//! commutation (10)–(12) with 39 coils (one disturbance amplifier removed) and 6 + 4 rows.
//!
//! `controller_step_overactuated_39_coils_4_modes`: the whole sample, the plate wobbling
//! (10 µm, 10 µrad, periodic over the 1000 precomputed readings so that the warm start stays
//! one sample old). `gamma_lookup_40_coils`: Γ̂ alone (`Actuation::gamma`), the part the
//! coupling lookup determines.
//!
//! Before timing, 2000 samples run under a counting global allocator: the bench aborts if a
//! sample allocates (a doStep allocates nothing: a real-time step must not wait on the allocator).
//!
//! Load-independent figure: with `DLPM_BENCH_SAMPLES=N` the binary runs N more samples after
//! the allocation check and exits without criterion; callgrind's instruction counts for two N
//! give the instructions per sample:
//! `valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.N target/release/deps/controller-* --bench`
//! with N = 0 and 2000, then (Ir(2000) − Ir(0))/2000 (`callgrind_annotate` prints Ir).
//!
//! Needs the nominal tables: loaded from the cache directory (`$DLPM_CACHE_DIR`, else `~/.cache/dlpm`),
//! built there on the first run (~90 s).
//! Run: `cargo bench -p dlpm --bench controller`.

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::control::controller::{Controller, ControllerConfig, ControllerOutputs, NominalModel};
use dlpm::em::actuation::Actuation;
use dlpm::metrology::sensors::{Readings, SensorLayout, Sensors};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Counts allocations while armed (this bench is single-threaded while armed).
struct Counting;
static ARMED: AtomicBool = AtomicBool::new(false);
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn bench(c: &mut Criterion) {
    let model = NominalModel::reference(None, 2, &|s| eprintln!("{s}")).expect("nominal model");
    let cfg = ControllerConfig {
        dist_coil: 7,
        dist_amp: 0.3,
        dist_freq: 226.5,
        ff_oa: true,
        x_ref: 0.03,
        y_ref: -0.02,
        ..ControllerConfig::default()
    };
    let mut ctrl = Controller::new(&cfg, &model).expect("controller");
    let mut out = ControllerOutputs::new(&ctrl);
    let layout = SensorLayout {
        noise_rms_m: 0.3e-9,
        top_table_spacing_m: 0.0,
        aux_x_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
        aux_y_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
        ..SensorLayout::default()
    };
    let mut sensors = Sensors::new(&model.plate, layout, 1).expect("sensors");
    let n = 1000;
    let qf = vec![0.0; model.plate.n_flexible()];
    let ys: Vec<[f64; 9]> = (0..n)
        .map(|k| {
            let s = (2.0 * std::f64::consts::PI * k as f64 / n as f64).sin();
            let q = [
                cfg.x_ref + 1e-5 * s,
                cfg.y_ref - 1e-5 * s,
                cfg.z_ref + 1e-5 * s,
                1e-5 * s,
                -1e-5 * s,
                1e-5 * s,
            ];
            let mut r = Readings::default();
            sensors
                .read(&model.plate, &q, &qf, k as f64 * 1e-4, &mut r)
                .expect("readings");
            r.y
        })
        .collect();
    // Warm up (first solve, warm starts), then count.
    for (k, y) in ys.iter().enumerate().take(10) {
        ctrl.step(k as f64 * 1e-4, y, &mut out)
            .expect("controller step");
    }
    ARMED.store(true, Ordering::Relaxed);
    for k in 10..2010 {
        ctrl.step(k as f64 * 1e-4, &ys[k % n], &mut out)
            .expect("controller step");
    }
    ARMED.store(false, Ordering::Relaxed);
    let allocs = ALLOCS.load(Ordering::Relaxed);
    println!("allocations in 2000 controller samples: {allocs}");
    assert_eq!(allocs, 0, "a controller sample allocated");
    if let Some(extra) = std::env::var("DLPM_BENCH_SAMPLES")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        for k in 0..extra {
            ctrl.step(k as f64 * 1e-4, &ys[k % n], &mut out)
                .expect("controller step");
        }
        println!("ran {extra} extra samples; i[1] = {}", out.i[0]);
        std::process::exit(0);
    }
    let mut k = 0usize;
    c.bench_function("controller_step_overactuated_39_coils_4_modes", |b| {
        b.iter(|| {
            let y = &ys[k % n];
            ctrl.step(k as f64 * 1e-4, black_box(y), &mut out)
                .expect("controller step");
            k += 1;
            black_box(&out.i);
        })
    });
    // The same sample with the rigid fit only (nf_est = 0): the cost of estimating the modes.
    let mut rigid_fit = Controller::new(
        &ControllerConfig {
            nf_est: 0,
            ..cfg.clone()
        },
        &model,
    )
    .expect("controller");
    c.bench_function(
        "controller_step_overactuated_39_coils_4_modes_rigid_fit",
        |b| {
            b.iter(|| {
                let y = &ys[k % n];
                rigid_fit
                    .step(k as f64 * 1e-4, black_box(y), &mut out)
                    .expect("controller step");
                k += 1;
                black_box(&out.i);
            })
        },
    );
    let act = Actuation::new(&model.geometry.coils, &model.tables).expect("actuation");
    let mut g = vec![0.0; act.n_out() * act.n_amplifiers()];
    let q = out.qhat;
    let sel = out.sel.clone();
    c.bench_function("gamma_lookup_40_coils", |b| {
        b.iter(|| {
            act.gamma(&model.tables, black_box(&q), &sel, &mut g)
                .expect("gamma");
            black_box(&g);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
