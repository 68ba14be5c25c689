//! Hot-path costs of the controller (docs/design.md §7: a controller doStep well under 100 µs,
//! aim ≤ 10 µs): the overactuated commutation solve (10)–(12) with 39 of 40 coils and
//! 6 + 4 rows, and one feedback step of all six DOFs.
//!
//! Run: `cargo bench -p dlpm --bench commutation`.

use criterion::{criterion_group, criterion_main, Criterion};
use dlpm::control::commutation::{add_disturbance_feedforward, overactuated, MinNormSolver};
use dlpm::control::feedback::{ControllerSpec, Feedback};
use dlpm::rng::Rng;
use faer::Mat;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    // A random Γ̂_ext with the row magnitudes of the real one (N/A, N·m/A, modal per A):
    // the solver's cost does not depend on the values.
    let mut rng = Rng::new(1);
    let scale = [6.0, 6.0, 6.0, 0.6, 0.6, 0.6, 0.05, 0.05, 0.05, 0.05];
    let gamma = Mat::from_fn(10, 40, |i, _| rng.normal() * scale[i]);
    let demand: Vec<f64> = (0..10).map(|_| rng.normal()).collect();
    let mut solver = MinNormSolver::new(10, 40);
    let mut currents = vec![0.0; 40];
    c.bench_function("overactuated_solve_39_coils_10_rows", |b| {
        b.iter(|| {
            let mut d = [0.0; 10];
            d.copy_from_slice(&demand);
            add_disturbance_feedforward(gamma.as_ref(), 7, 0.3, &mut d).unwrap();
            let st = overactuated(
                &mut solver,
                black_box(gamma.as_ref()),
                Some(7),
                &d,
                &mut currents,
            )
            .unwrap();
            black_box((st, &currents));
        })
    });

    // Worst case, near the rank limit: QR + faer SVD of R decide (11) every sample (forced
    // here by a threshold that puts this well-conditioned Γ̂ in the exact band).
    let mut exact = MinNormSolver::new(10, 40);
    exact.rcond_min = 1e-2;
    c.bench_function("overactuated_solve_near_rank_limit_exact_svd", |b| {
        b.iter(|| {
            let st = overactuated(
                &mut exact,
                black_box(gamma.as_ref()),
                Some(7),
                &demand,
                &mut currents,
            )
            .unwrap();
            black_box((st, &currents));
        })
    });

    let spec = ControllerSpec::default();
    let mut fb = Feedback::new(&spec).unwrap();
    let r = [1e-3, 2e-3, 1e-3, 1e-5, 2e-5, 3e-5];
    let q = [0.0; 6];
    let a = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
    c.bench_function("feedback_and_feedforward_6_dofs", |b| {
        b.iter(|| black_box(fb.wrench_demand(black_box(&r), black_box(&q), &a)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
