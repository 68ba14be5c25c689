//! Fuzz target: DLPMPlant.fmu's FMI 2.0 C ABI (see `dlpm_fuzz`). Needs the default coupling
//! tables in the cache directory (`DLPM_CACHE_DIR`, else `~/.cache/dlpm`), else the first instantiation builds them.
#![no_main]

use dlpm_fuzz::{api, assert_same, canonical_run, fuzz_one, keep_alive, Api, Kind, Model, Policy};
use std::sync::OnceLock;

static API: Api = api!(fmu_plant);
/// The damping ratio is part of the coupling-table key: any other value in [0, 1) builds new
/// tables (~90 s), so it is set only to its default or to values initialisation must refuse.
const POLICY: Policy = Policy {
    restricted_reals: &[("zeta", &[0.01, 1.0, 1.5, -0.1, f64::NAN, f64::INFINITY])],
    file_params: &["config"],
};

/// Inputs between two fresh-instance checks.
const CHECK_EVERY: usize = 64;

/// Step of the canonical run, s.
const H_S: f64 = 1e-4;

struct Fixture {
    model: Model,
    golden: Vec<f64>,
    z_index: usize,
}

/// Canonical run: defaults (nominal levitation, realism off), zero currents, one step.
fn canonical(model: &Model) -> Vec<f64> {
    canonical_run(&API, model, &[], 1, H_S)
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let model = Model::of(&API);
        let t0 = std::time::Instant::now();
        keep_alive(&API, &model);
        let t1 = std::time::Instant::now();
        let golden = canonical(&model);
        eprintln!(
            "abi_plant: first initialisation {:.2} s (tables), canonical run {:.2} s",
            (t1 - t0).as_secs_f64(),
            t1.elapsed().as_secs_f64()
        );
        let z_index = model
            .vars
            .iter()
            .filter(|v| v.kind == Kind::Real)
            .position(|v| v.name == "q[3]")
            .expect("the plant declares q[3] (z of the centre of mass)");
        Fixture {
            model,
            golden,
            z_index,
        }
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let f = fixture();
    fuzz_one(&API, &f.model, &POLICY, true, data);
    // A fresh initialisation costs about as much as the whole input (the plate model's
    // eigenproblem, instrumented): the fresh-instance check runs on every CHECK_EVERY-th
    // input, and on every input when replaying files (regressions, crash triage).
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    if !n.is_multiple_of(CHECK_EVERY) && std::env::var_os("DLPM_FUZZ_CHECK_ALL").is_none() {
        return;
    }
    let now = canonical(&f.model);
    assert_same(&f.model, &f.golden, &now);
    // No current, no force from the coils (no iron): free fall from rest, Δz = −g·h²/2.
    let dz = now[f.z_index] - fmu_plant::nominal_z_m();
    let expect = -0.5 * 9.81 * H_S * H_S;
    assert!(
        (dz - expect).abs() <= 0.01 * expect.abs(),
        "z after one step of free fall moved {dz} m, expected {expect} m"
    );
});
