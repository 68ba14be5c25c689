//! Fuzz target: DLPMController.fmu's FMI 2.0 C ABI (see `dlpm_fuzz::engine`).
#![no_main]

use dlpm_fuzz::{api, models, Api, Fmi2, Target};

static API: Api = api!(fmu_controller);
static FMI2: Fmi2 = Fmi2(&API);
static TARGET: Target<Fmi2> = Target {
    abi: &FMI2,
    policy: models::controller_policy(fmu_controller::MAX_SAMPLES_PER_STEP),
    check_every: 16,
    // defaults, two controller samples of 0.1 ms
    steps: 2,
    h_s: 1e-4,
    keep_alive: true,
    base_prologue: true,
    physics: None,
};

libfuzzer_sys::fuzz_target!(|data: &[u8]| TARGET.fuzz(data));
