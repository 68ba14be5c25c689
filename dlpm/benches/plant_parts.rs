//! Where a plant step's time goes (docs/engineering/performance.md): the parts of
//! `dlpm::plant::Plant::step` timed one by one on the plant of `benches/plant.rs` (nominal
//! plate, full default tables, hovering on its levitation currents), plus the set-up
//! (`Plant::new` with realism on, the FMU's instantiate path) cold and with the process-wide
//! caches warm.
//!
//! - `gamma_40_coils`: Γ(q) of the 40 selected coils from the tables (`Actuation::gamma`);
//! - `contact_check`: the lowest point of the plate (`PlateModel::lowest_point_z_m`, §3.6);
//! - `readings_34_beams`: 9 + 25 interferometers with noise (`Sensors::read`);
//! - `propagation`: exact ZOH of the rigid body and 9 modes (`Propagator::step`);
//! - `plate_model_new`: the plate's Ritz eigen solve (`PlateModel::new`), uncached;
//! - printed: `Plant::new` (first, later), `NominalModel::reference`, `Controller::new`.
//!
//! Run: `cargo bench -p dlpm --bench plant_parts`.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::control::controller::{Controller, ControllerConfig, NominalModel};
use dlpm::em::actuation::load_tables;
use dlpm::em::coupling::TableSpec;
use dlpm::em::force::{DirectModel, Quadrature};
use dlpm::geometry::Geometry;
use dlpm::mechanics::plate::{PlateModel, PlateSpec};
use dlpm::mechanics::propagation::{PlateState, Propagator};
use dlpm::metrology::sensors::{Readings, Sensors};
use dlpm::plant::{Plant, PlantConfig, Realism};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn bench(c: &mut Criterion) {
    let g = Geometry::reference();
    let model = DirectModel::new(&g, Quadrature::default()).expect("direct model");
    let spec = PlateSpec::from_geometry(&g).expect("spec");
    let plate = PlateModel::new(&spec).expect("plate");
    let tables = load_tables(None, &model, &plate, &TableSpec::default(), None, 2, &|s| {
        eprintln!("{s}")
    })
    .expect("tables");
    let config = PlantConfig {
        realism: Realism::off(),
        ..PlantConfig::default()
    };
    let plant =
        Plant::from_parts(config.clone(), g.clone(), plate.clone(), tables.clone()).expect("plant");
    let common::Hover {
        q0,
        sel,
        mut gamma,
        i_lev,
    } = common::hover(&plant, &g);
    let n = plant.actuation().n_out();
    let mut acc = vec![0.0; n];
    plant.actuation().apply_into(&gamma, &i_lev, &mut acc);
    let mut wrench = [0.0; 6];
    wrench.copy_from_slice(&acc[..6]);

    let mut k = 0u64;
    c.bench_function("plant part: gamma_40_coils", |b| {
        b.iter(|| {
            k += 1;
            let mut q = q0;
            q[0] += 1e-6 * (k % 100) as f64;
            plant
                .actuation()
                .gamma_near_contact(plant.tables(), &q, &sel, &mut gamma)
                .expect("gamma");
            black_box(gamma[0])
        })
    });
    let nf = plate.n_flexible();
    let qf: Vec<f64> = (0..nf).map(|j| 1e-8 * (j as f64 + 1.0)).collect();
    c.bench_function("plant part: contact_check", |b| {
        b.iter(|| black_box(plant.plate().lowest_point_z_m(black_box(&q0), &qf)))
    });
    let mut sensors = Sensors::new(&plate, config.sensors.clone(), 1).expect("sensors");
    let mut r = Readings::default();
    let mut t = 0.0;
    c.bench_function("plant part: readings_34_beams", |b| {
        b.iter(|| {
            // a new sensor sample each call: its noise is drawn, as in a plant step
            t += 1e-4;
            sensors
                .read(&plate, black_box(&q0), &qf, t, &mut r)
                .expect("read");
            black_box(r.y[0])
        })
    });
    let mut prop =
        Propagator::new(plate.rigid.clone(), &plate.omega_rad_s, &plate.zeta).expect("prop");
    let start = PlateState::at_rest(q0, nf);
    let mut s = start.clone();
    let mut j = 0u64;
    c.bench_function("plant part: propagation", |b| {
        b.iter(|| {
            j += 1;
            if j.is_multiple_of(1000) {
                s.clone_from(&start);
            }
            prop.step(&mut s, &wrench, &acc[6..], 1e-4).expect("step");
            black_box(s.q_r[2])
        })
    });

    let mut slow = c.benchmark_group("plant set-up");
    slow.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    slow.bench_function("plate_model_new", |b| {
        b.iter(|| black_box(PlateModel::new(black_box(&spec)).expect("plate")))
    });
    slow.finish();

    // The FMU's instantiate path with realism on (true plate, scattered magnets): the first
    // instance of the process, then later ones (tables shared while an instance is alive).
    let time_new = |label: &str, keep: &mut Vec<Plant>| {
        let t = Instant::now();
        let p = Plant::new(PlantConfig::default(), None, &|_| {}).expect("plant");
        println!("{label}: {:.3} s wall", t.elapsed().as_secs_f64());
        keep.push(p);
    };
    let mut keep = Vec::new();
    time_new("Plant::new (realism on), first in the process", &mut keep);
    time_new("Plant::new (realism on), second (first alive)", &mut keep);
    keep.remove(0);
    time_new("Plant::new (realism on), third (one alive)", &mut keep);

    // The controller FMU's instantiate: the nominal model once per process (the FMU keeps it
    // in a static), then `Controller::new` per instance.
    let t = Instant::now();
    let nominal = NominalModel::reference(None, 2, &|_| {}).expect("nominal model");
    println!(
        "NominalModel::reference (controller FMU, once per process): {:.3} s wall",
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let ctrl = Controller::new(&ControllerConfig::default(), &nominal).expect("controller");
    println!(
        "Controller::new (per controller instance): {:.4} s wall",
        t.elapsed().as_secs_f64()
    );
    black_box(&ctrl);
}

criterion_group!(benches, bench);
criterion_main!(benches);
