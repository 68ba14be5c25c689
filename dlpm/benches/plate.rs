//! Cost of the plate's per-step work in a plant doStep: one exact ZOH step of the rigid body and
//! 9 modes, and one read of the 9 + 25 interferometers (tabulated and exact mode evaluation).
//! `cargo bench -p dlpm --bench plate`.

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::mechanics::plate::{PlateModel, PlateSpec};
use dlpm::mechanics::propagation::{PlateState, Propagator};
use dlpm::metrology::sensors::{Readings, SensorLayout, Sensors};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = PlateModel::new(&PlateSpec::default()).expect("reference plate");
    let (_, zbot) = model.top_and_bottom_z_t_m();
    let q = [0.01, -0.005, 0.001 - zbot, 1e-5, -2e-5, 3e-5];
    let qf = [1e-7, -5e-8, 3e-8, 1e-8, 1e-8, 5e-9, 5e-9, 2e-9, 1e-9];

    let mut prop =
        Propagator::new(model.rigid.clone(), &model.omega_rad_s, &model.zeta).expect("propagator");
    let mut state = PlateState::at_rest(q, 9);
    let wrench = [0.1, 0.0, model.rigid.mass_kg * 9.80665, 0.0, 0.0, 0.0];
    let ff = [1e-3; 9];
    c.bench_function("zoh step, rigid + 9 modes, h = 1e-4", |b| {
        b.iter(|| {
            prop.step(black_box(&mut state), &wrench, &ff, 1e-4)
                .expect("step")
        })
    });

    let mut r = Readings::default();
    let mut tab = Sensors::new(&model, SensorLayout::default(), 1).expect("sensors");
    c.bench_function("read 9 + 25 beams, 5 mm tables", |b| {
        b.iter(|| {
            tab.read(&model, black_box(&q), &qf, 0.0, &mut r)
                .expect("read")
        })
    });
    let exact = SensorLayout {
        top_table_spacing_m: 0.0,
        ..SensorLayout::default()
    };
    let mut ex = Sensors::new(&model, exact, 1).expect("sensors");
    c.bench_function("read 9 + 25 beams, exact polynomials", |b| {
        b.iter(|| {
            ex.read(&model, black_box(&q), &qf, 0.0, &mut r)
                .expect("read")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
