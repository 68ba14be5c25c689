//! Runs N overactuated commutation solves (39 coils, 6 + 4 rows) or N six-DOF feedback steps,
//! for a load-independent cost figure on a shared machine: instructions per call from
//! callgrind, `(Ir(N) − Ir(0)) / N`:
//!
//! ```text
//! cargo build --release -p dlpm --example hot_path_calls
//! valgrind --tool=callgrind target/release/examples/hot_path_calls 0 solve
//! valgrind --tool=callgrind target/release/examples/hot_path_calls 2000 solve
//! ```
//!
//! Also prints the wall-clock time per call (meaningful only on an idle machine).

use dlpm::control::commutation::{overactuated, MinNormSolver};
use dlpm::control::feedback::{ControllerSpec, Feedback};
use std::hint::black_box;

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let n: usize = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|e| format!("argument N: expected a count, got {s:?} ({e})"))?,
        None => 1000,
    };
    let which = args.next().unwrap_or_else(|| "solve".to_string());
    let mut rng = dlpm::rng::Rng::new(1);
    let scale = [6.0, 6.0, 6.0, 0.6, 0.6, 0.6, 0.05, 0.05, 0.05, 0.05];
    let gamma = faer::Mat::from_fn(10, 40, |i, _| rng.normal() * scale[i]);
    let d: Vec<f64> = (0..10).map(|_| rng.normal()).collect();
    let mut solver = MinNormSolver::new(10, 40);
    let mut currents = vec![0.0; 40];
    let mut fb = Feedback::new(&ControllerSpec::default())?;
    let t = std::time::Instant::now();
    match which.as_str() {
        "solve" => {
            for _ in 0..n {
                black_box(overactuated(
                    &mut solver,
                    gamma.as_ref(),
                    Some(7),
                    &d,
                    &mut currents,
                )?);
            }
        }
        "feedback" => {
            for _ in 0..n {
                black_box(fb.wrench_demand(&[1e-3; 6], &[0.0; 6], &[0.0; 6]));
            }
        }
        other => {
            return Err(format!(
                "argument 2: expected solve or feedback, got {other:?}"
            ))
        }
    }
    if n > 0 {
        eprintln!(
            "{which}: {:.3} µs per call",
            t.elapsed().as_secs_f64() / n as f64 * 1e6
        );
    }
    Ok(())
}
