//! Fuzz target: the Dahlquist test model's FMI 2.0 C ABI (see `dlpm_fuzz`).
#![no_main]

use dlpm_fuzz::{api, assert_same, canonical_run, fuzz_one, Api, Model, Policy};
use std::sync::OnceLock;

static API: Api = api!(fmu_dahlquist);
const POLICY: Policy = Policy {
    restricted_reals: &[],
    file_params: &[],
};

struct Fixture {
    model: Model,
    golden: Vec<f64>,
}

/// Canonical run: defaults x0 = 1, k = −1, three steps of 0.1 s from t = 0.
fn canonical(model: &Model) -> Vec<f64> {
    canonical_run(&API, model, &[], 3, 0.1)
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let model = Model::of(&API);
        let golden = canonical(&model);
        Fixture { model, golden }
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let f = fixture();
    fuzz_one(&API, &f.model, &POLICY, false, data);
    let now = canonical(&f.model);
    assert_same(&f.model, &f.golden, &now);
    // x(t) = x0·exp(k·t): exact to rounding after three steps of exp(k·h).
    let reals: Vec<&str> = f
        .model
        .vars
        .iter()
        .filter(|v| v.kind == dlpm_fuzz::Kind::Real)
        .map(|v| v.name.as_str())
        .collect();
    let x = now[reals.iter().position(|n| *n == "x").unwrap()];
    let exact = (-0.3f64).exp();
    assert!(
        (x - exact).abs() <= 4.0 * f64::EPSILON * exact,
        "x(0.3) = {x}, exact {exact}"
    );
});
