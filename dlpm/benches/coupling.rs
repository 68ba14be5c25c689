//! Cost of one coupling-table lookup (`dlpm::coupling`): the 6 wrench and 9 modal-force outputs
//! per ampere of one coil at a relative position, C¹ cubic Hermite in a 3-D grid. The plant needs
//! 40 per step. The table here is the default spacing over a small sub-range (built in a few
//! seconds); the cost of a lookup does not depend on the range.
//!
//! Run: `cargo bench -p dlpm --bench coupling`.

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::coupling::{CouplingTables, TableSpec};
use dlpm::force::{DirectModel, Quadrature};
use dlpm::geometry::{Geometry, Layer};
use dlpm::plate::{PlateModel, PlateSpec};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let geometry = Geometry::reference();
    let direct = DirectModel::new(&geometry, Quadrature::default()).expect("direct model");
    let plate = PlateModel::new(&PlateSpec::default()).expect("plate model");
    let spec = TableSpec {
        xy_half_range_m: Some(0.0125),
        gap_range_m: Some([0.0005, 0.003]),
        ..TableSpec::default()
    };
    let tables = CouplingTables::build(&direct, &plate, &spec, 2, &|_| {}).expect("tables");
    let g = &tables.top.grid;
    let mut out = vec![0.0; tables.top.n_out];
    // 40 positions spread over the table, as 40 coils would be.
    let points: Vec<[f64; 3]> = (0..40)
        .map(|i| {
            let u = (i as f64 + 0.37) / 40.0;
            [
                g.origin_m[0] + u * (g.upper_m(0) - g.origin_m[0]),
                g.origin_m[1] + (1.0 - u) * (g.upper_m(1) - g.origin_m[1]),
                g.origin_m[2] + (0.2 + 0.6 * u) * (g.upper_m(2) - g.origin_m[2]),
            ]
        })
        .collect();
    c.bench_function("coupling lookup, one coil (15 outputs)", |b| {
        b.iter(|| {
            tables
                .eval(Layer::Top, black_box(&points[7]), &mut out)
                .expect("inside");
            black_box(out[2])
        })
    });
    c.bench_function("coupling lookups, 40 coils", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for p in &points {
                tables
                    .eval(Layer::Top, black_box(p), &mut out)
                    .expect("inside");
                acc += out[2];
            }
            black_box(acc)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
