//! Cost of the coupling-table lookup (`dlpm::em::coupling`): the 6 wrench and 9 modal-force outputs
//! per ampere of one coil at a relative position Δ (eqs. (2), (9)), C¹ cubic Hermite in a 3-D
//! grid. The plant and the controller need 40 per 100 µs step.
//!
//! The table is the FULL default one (2 × 16.8 MB), loaded from the one cache directory of the
//! FMUs and the CLI (`dlpm::em::actuation::cache_dir`: `$DLPM_CACHE_DIR`, else
//! `~/.cache/dlpm`; where `dlpm coupling --build-tables` puts it), built there (~90 s) if missing.
//! Positions are uniform random over the whole grid and every iteration takes the next ones from
//! a pool of 2^16, so that each lookup touches lines that are not in L1/L2 from the previous
//! iteration: cache misses are counted, not hidden by a repeated position.
//!
//! Run: `cargo bench -p dlpm --bench coupling`.

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::em::coupling::{CouplingTables, TableSpec};
use dlpm::em::force::{DirectModel, Quadrature};
use dlpm::geometry::{Geometry, Layer};
use dlpm::mechanics::plate::{PlateModel, PlateSpec};
use dlpm::rng::Rng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let geometry = Geometry::reference();
    let direct = DirectModel::new(&geometry, Quadrature::default()).expect("direct model");
    let plate = PlateModel::new(&PlateSpec::default()).expect("plate model");
    let dir = dlpm::em::actuation::cache_dir();
    let key = dlpm::em::coupling::table_key(&direct, &plate, &TableSpec::default()).expect("key");
    if !CouplingTables::cache_path(&dir, key).exists() {
        eprintln!("coupling bench: no cached default tables in {dir:?}: building them (~90 s)");
    }
    let tables =
        CouplingTables::load_or_build(&dir, &direct, &plate, &TableSpec::default(), 2, &|s| {
            eprintln!("{s}")
        })
        .expect("tables");
    let n_out = tables.top.n_out;
    let mut rng = Rng::new(7);
    const POOL: usize = 1 << 16;
    let queries: Vec<(Layer, [f64; 3])> = (0..POOL)
        .map(|i| {
            let layer = if i % 2 == 0 {
                Layer::Top
            } else {
                Layer::Bottom
            };
            let g = &tables.table(layer).grid;
            let d = std::array::from_fn(|a| {
                g.origin_m[a] + rng.uniform() * (g.upper_m(a) - g.origin_m[a])
            });
            (layer, d)
        })
        .collect();
    let mut out = vec![0.0; n_out * 40];
    let mut next = 0usize;
    c.bench_function(
        "coupling lookup, one coil (15 outputs), full table, random Δ",
        |b| {
            b.iter(|| {
                let (layer, d) = &queries[next];
                next = (next + 1) % POOL;
                tables
                    .eval(*layer, black_box(d), &mut out[..n_out])
                    .expect("inside");
                black_box(out[2])
            })
        },
    );
    c.bench_function(
        "coupling lookups, 40 coils one by one, full table, random Δ",
        |b| {
            b.iter(|| {
                let batch = &queries[next..next + 40];
                next = (next + 40) % (POOL - 40);
                for (q, col) in batch.iter().zip(out.chunks_exact_mut(n_out)) {
                    tables.eval(q.0, black_box(&q.1), col).expect("inside");
                }
                black_box(out[2])
            })
        },
    );
    c.bench_function("coupling eval_many, 40 coils, full table, random Δ", |b| {
        b.iter(|| {
            let batch = &queries[next..next + 40];
            next = (next + 40) % (POOL - 40);
            tables
                .eval_many(black_box(batch), &mut out)
                .expect("inside");
            black_box(out[2])
        })
    });
    // The co-simulation case: the same 40 coils one step later (the plate moves ≤ 5 µm per
    // 100 µs step), so the lines are warm: the arithmetic floor of a lookup.
    let warm = &queries[..40];
    c.bench_function(
        "coupling eval_many, 40 coils, same positions again (warm cache)",
        |b| {
            b.iter(|| {
                tables.eval_many(black_box(warm), &mut out).expect("inside");
                black_box(out[2])
            })
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
