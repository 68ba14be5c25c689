//! Fuzz target: DLPMController.fmu's FMI 3.0 C ABI (see `dlpm_fuzz::engine`, `dlpm_fuzz::fmi3`): its
//! canonical run must equal the FMI 2.0 ABI's of the same library bit for bit.
#![no_main]

use dlpm_fuzz::{api, api3, models, Api, Api3, Fmi3, Target};

static API: Api = api!(fmu_controller);
static API3: Api3 = api3!(fmu_controller);
static FMI3: Fmi3 = Fmi3 {
    api: &API3,
    api2: &API,
};
static TARGET: Target<Fmi3> = Target {
    abi: &FMI3,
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
