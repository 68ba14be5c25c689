//! Fuzz target: DLPMController.fmu's FMI 2.0 C ABI (see `dlpm_fuzz`).
#![no_main]

use dlpm_fuzz::{api, assert_same, canonical_run, fuzz_one, keep_alive, Api, Model, Policy};
use std::sync::OnceLock;

static API: Api = api!(fmu_controller);
const POLICY: Policy = Policy {
    restricted_reals: &[],
    file_params: &["config"],
};

struct Fixture {
    model: Model,
    golden: Vec<f64>,
}

/// Canonical run: defaults, two controller samples of 0.1 ms.
fn canonical(model: &Model) -> Vec<f64> {
    canonical_run(&API, model, &[], 2, 1e-4)
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let model = Model::of(&API);
        keep_alive(&API, &model);
        let golden = canonical(&model);
        Fixture { model, golden }
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let f = fixture();
    fuzz_one(&API, &f.model, &POLICY, true, data);
    let now = canonical(&f.model);
    assert_same(&f.model, &f.golden, &now);
});
