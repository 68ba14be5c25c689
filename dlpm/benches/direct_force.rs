//! Criterion benchmarks of the direct electromagnetic model (eqs. (2), (7)): the full M^M
//! (3·281 × 40) at a pose, one coil's forces, and one analytic cuboid field evaluation.
//! `tests/bench_magpylib.py` times magpylib on the same work and prints the ratio.

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::em::field::cuboid_b;
use dlpm::em::force::{DirectModel, Quadrature};
use dlpm::geometry::Geometry;
use nalgebra::Vector3;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let g = Geometry::reference();
    let model = DirectModel::new(&g, Quadrature::default()).expect("reference geometry is valid");
    // the pose tests/bench_magpylib.py uses
    let pose = g.nominal_pose(0.013, -0.021);
    let active = g.coils.active_coils(&pose);
    let plate = model.place(&pose);
    let mut group = c.benchmark_group("direct");
    group.sample_size(10);
    group.bench_function("mm_40_coils_281_magnets_1_thread", |b| {
        b.iter(|| {
            model
                .magnet_force_matrix(black_box(&plate), &active, 1)
                .expect("valid coils")
        })
    });
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    group.bench_function("mm_40_coils_281_magnets_all_threads", |b| {
        b.iter(|| {
            model
                .magnet_force_matrix(black_box(&plate), &active, threads)
                .expect("valid coils")
        })
    });
    group.bench_function("active_matrices_mm_and_mr", |b| {
        b.iter(|| {
            model
                .active_matrices(black_box(&pose), threads)
                .expect("valid pose")
        })
    });
    let coil = g.coils.coil(active[5]).expect("active coil exists").clone();
    let mut out = vec![Vector3::zeros(); model.n_magnets()];
    group.bench_function("one_coil_281_magnets", |b| {
        b.iter(|| {
            model
                .forces_on_magnets(black_box(&plate), &coil, &mut out)
                .expect("sized")
        })
    });
    group.finish();
    let half = Vector3::new(0.0124, 0.0124, 0.0035);
    let j = Vector3::new(0.0, 0.0, 1.23);
    let pts: Vec<Vector3<f64>> = (0..1000)
        .map(|k| {
            let t = k as f64 / 1000.0;
            Vector3::new(
                0.03 * (t * 37.0).sin(),
                0.03 * (t * 23.0).cos(),
                -0.005 - 0.008 * t,
            )
        })
        .collect();
    c.bench_function("cuboid_b_1000_points", |b| {
        b.iter(|| {
            let mut s = Vector3::zeros();
            for p in &pts {
                s += cuboid_b(black_box(p), &half, &j);
            }
            s
        })
    });
}

criterion_group!(direct_force, benches);
criterion_main!(direct_force);
