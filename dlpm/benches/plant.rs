//! Cost of one plant step (`dlpm::plant::Plant::step`, what `DLPMPlant`'s fmi2DoStep runs):
//! amplifiers, Γ(q) of the 40 selected coils from the full default coupling tables, W and F_f,
//! exact ZOH of the rigid body and 9 modes, contact check, 9 + 25 interferometer readings
//! with noise. The plate hovers on its levitation currents plus a 0.3 A sinusoid on one coil.
//!
//! The default tables are loaded from the cache directory (`DLPM_CACHE_DIR`, else
//! `~/.cache/dlpm`) or built there first (about 90 s).
//!
//! Run: `cargo bench -p dlpm --bench plant`.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::em::actuation::load_tables;
use dlpm::em::coupling::TableSpec;
use dlpm::em::force::{DirectModel, Quadrature};
use dlpm::geometry::Geometry;
use dlpm::mechanics::plate::{PlateModel, PlateSpec};
use dlpm::plant::{Plant, PlantConfig, PlantInputs, Realism};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let g = Geometry::reference();
    let model = DirectModel::new(&g, Quadrature::default()).expect("direct model");
    let plate = PlateModel::new(&PlateSpec::from_geometry(&g).expect("spec")).expect("plate");
    let tables = load_tables(None, &model, &plate, &TableSpec::default(), None, 2, &|s| {
        eprintln!("{s}")
    })
    .expect("tables");
    let config = PlantConfig {
        realism: Realism {
            amplifier_bandwidth_hz: 5000.0,
            ..Realism::off()
        },
        ..PlantConfig::default()
    };
    let mut plant = Plant::from_parts(config, g.clone(), plate, tables).expect("plant");
    let common::Hover { sel, i_lev, .. } = common::hover(&plant, &g);
    let start = plant.state().clone();
    let mut k = 0u64;
    c.bench_function("plant step: 40 coils (tables), 9 modes, 34 beams", |b| {
        b.iter(|| {
            k += 1;
            if k.is_multiple_of(1000) {
                // stay near the initial pose however long criterion runs
                plant.restore(&start).expect("restore");
            }
            let mut i = i_lev.clone();
            i[14] += 0.3 * (2.0 * std::f64::consts::PI * 226.5e-4 * k as f64).sin();
            plant
                .step(
                    &PlantInputs {
                        currents_a: &i,
                        sel: &sel,
                    },
                    1e-4,
                )
                .expect("step");
            black_box(plant.outputs().readings.y[0])
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
