use super::*;
use crate::em::force::{DirectModel, Quadrature};
use crate::geometry::{Geometry, Layer};
use crate::mechanics::plate::{PlateModel, PlateSpec};
use crate::rng::Rng;

/// Min and median over repetitions of 40 lookups on the full cached default table
/// (`dlpm coupling --build-tables` first, into the one cache directory): the min filters out the
/// other users of a shared machine. `cargo test --release -p dlpm --lib coupling::timing -- --ignored --nocapture`
#[test]
#[ignore]
fn lookup_timing_on_the_full_default_table() {
    let g = Geometry::reference();
    let model = DirectModel::new(&g, Quadrature::default()).unwrap();
    let plate = PlateModel::new(&PlateSpec::default()).unwrap();
    let dir = crate::em::actuation::cache_dir();
    let t = CouplingTables::load_or_build(&dir, &model, &plate, &TableSpec::default(), 2, &|s| {
        eprintln!("{s}")
    })
    .unwrap();
    let mut rng = Rng::new(3);
    let pool: Vec<(Layer, [f64; 3])> = (0..1 << 16)
        .map(|i| {
            let layer = if i % 2 == 0 {
                Layer::Top
            } else {
                Layer::Bottom
            };
            let gr = &t.table(layer).grid;
            (
                layer,
                std::array::from_fn(|a| {
                    gr.origin_m[a] + rng.uniform() * (gr.upper_m(a) - gr.origin_m[a])
                }),
            )
        })
        .collect();
    let n_out = t.top.n_out;
    let mut out = vec![0.0; 40 * n_out];
    let stats = |name: &str, f: &mut dyn FnMut(usize)| {
        let mut v: Vec<f64> = (0..2000)
            .map(|r| {
                let t0 = std::time::Instant::now();
                f(r);
                t0.elapsed().as_nanos() as f64
            })
            .collect();
        v.sort_by(|a, b| a.total_cmp(b));
        println!(
            "{name}: min {:.0} ns, median {:.0} ns",
            v[0],
            v[v.len() / 2]
        );
    };
    stats("40 one by one, random", &mut |r| {
        let b = &pool[(r * 40) % (pool.len() - 40)..][..40];
        for (q, col) in b.iter().zip(out.chunks_exact_mut(n_out)) {
            t.eval(q.0, &q.1, col).unwrap();
        }
    });
    stats("40 eval_many, random", &mut |r| {
        let b = &pool[(r * 40) % (pool.len() - 40)..][..40];
        t.eval_many(b, &mut out).unwrap();
    });
    let same: Vec<(Layer, [f64; 3])> = vec![pool[0]; 40];
    stats("40 eval_many, one position 40 times (L1)", &mut |_| {
        t.eval_many(&same, &mut out).unwrap();
    });
    stats("40 windows only", &mut |r| {
        let b = &pool[(r * 40) % (pool.len() - 40)..][..40];
        for q in b {
            std::hint::black_box(t.table(q.0).window(&q.1).unwrap());
        }
    });
    let ws: Vec<Window> = pool[..40]
        .iter()
        .map(|q| t.table(q.0).window(&q.1).unwrap())
        .collect();
    stats("40 accumulate only, warm", &mut |_| {
        for (q, (w, col)) in pool[..40]
            .iter()
            .zip(ws.iter().zip(out.chunks_exact_mut(n_out)))
        {
            t.table(q.0).accumulate(w, col);
        }
    });
    stats("40 eval_many, warm", &mut |_| {
        t.eval_many(&pool[..40], &mut out).unwrap();
    });
    // what the plant and the controller call: its floor (L1) and its working set in L2
    stats("40 eval_many_warm, one position 40 times (L1)", &mut |_| {
        t.eval_many_warm(&same, &mut out).unwrap();
    });
    stats(
        "40 eval_many_warm, the same 40 positions each time (L2)",
        &mut |_| {
            t.eval_many_warm(&pool[..40], &mut out).unwrap();
        },
    );
    stats("40 eval_many_warm, random", &mut |r| {
        let b = &pool[(r * 40) % (pool.len() - 40)..][..40];
        t.eval_many_warm(b, &mut out).unwrap();
    });
    println!("{}", out[2]);
    let t0 = std::time::Instant::now();
    let name = default_tables_file_name().unwrap();
    println!(
        "default_tables_file_name {name}: {:.2} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
    let t0 = std::time::Instant::now();
    let _ = CouplingTables::from_bytes(&std::fs::read(dir.join(&name)).unwrap(), t.key).unwrap();
    println!(
        "load (read + check + decode) {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    let t0 = std::time::Instant::now();
    let pairs =
        PairLattices::load_or_build(&dir, &model, &TableSpec::default(), 2, &|_| {}).unwrap();
    println!("pair lattices load {:.2} s", t0.elapsed().as_secs_f64());
    for errors in [
        None,
        Some(MagnetErrors::random(
            model.n_magnets(),
            0.01,
            [50e-6, 50e-6, 0.0],
            1,
        )),
    ] {
        let t0 = std::time::Instant::now();
        let tt =
            CouplingTables::assemble(&pairs, &model, &plate, errors.as_ref(), 2, &|_| {}).unwrap();
        println!(
            "stage 2 ({}) {:.2} s",
            if errors.is_some() {
                "with errors"
            } else {
                "nominal"
            },
            t0.elapsed().as_secs_f64()
        );
        if errors.is_none() {
            assert_eq!(tt, t);
        }
    }
}
