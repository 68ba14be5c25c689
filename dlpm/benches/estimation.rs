//! Cost of one position estimate (geometric least squares of the nine interferometers,
//! `dlpm::metrology::estimation`), part of the controller's doStep (docs/design.md §7, aim ≤ 10 µs in all).
//!
//! `estimate_warm_start`: the usual case, started from the previous sample's estimate (pose
//! 0.1 mm, 10 µrad, 1 mrad away: one sample at 1 m/s, 0.1 rad/s, 10 rad/s) — 2–3 Gauss–Newton
//! iterations. `estimate_cold_start`: from the zero pose at a far corner of the stroke (after a
//! reset) — 4 iterations. `readings_and_jacobian`: one model + Jacobian evaluation.
//!
//! Run: `cargo bench -p dlpm --bench estimation`.

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::mechanics::plate::{PlateModel, PlateSpec};
use dlpm::metrology::estimation::Estimator;
use dlpm::metrology::sensors::{Readings, SensorLayout, Sensors};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = PlateModel::new(&PlateSpec {
        basis_degree: 8,
        ..PlateSpec::default()
    })
    .expect("reference plate");
    let layout = SensorLayout {
        top_table_spacing_m: 0.0,
        aux_x_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
        aux_y_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
        ..SensorLayout::default()
    };
    let mut sensors = Sensors::new(&model, layout, 1).expect("sensors");
    let est = Estimator::from_sensors(&sensors).expect("estimator");
    let (_, zbot) = model.top_and_bottom_z_t_m();
    let q = [0.09, -0.08, 0.001 - zbot, 8e-4, -9e-4, 9e-3];
    let mut r = Readings::default();
    sensors
        .read(&model, &q, &vec![0.0; model.n_flexible()], 0.0, &mut r)
        .expect("readings");
    let prev = [
        q[0] - 1e-4,
        q[1] + 1e-4,
        q[2],
        q[3] + 1e-5,
        q[4] - 1e-5,
        q[5] + 1e-3,
    ];
    let it_warm = est.estimate_from(&r.y, &prev).map(|e| e.iterations);
    let it_cold = est.estimate_from(&r.y, &[0.0; 6]).map(|e| e.iterations);
    println!("iterations: warm {it_warm:?}, cold {it_cold:?}");
    c.bench_function("readings_and_jacobian", |b| {
        b.iter(|| black_box(est.readings_and_jacobian(black_box(&prev))))
    });
    c.bench_function("estimate_warm_start", |b| {
        b.iter(|| black_box(est.estimate_from(black_box(&r.y), black_box(&prev))))
    });
    c.bench_function("estimate_cold_start", |b| {
        b.iter(|| black_box(est.estimate_from(black_box(&r.y), black_box(&[0.0; 6]))))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
