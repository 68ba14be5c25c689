//! Fuzz target: the Dahlquist test model's FMI 2.0 C ABI (see `dlpm_fuzz::engine`).
#![no_main]

use dlpm_fuzz::{api, models, Api, Fmi2, Target};

static API: Api = api!(fmu_dahlquist);
static FMI2: Fmi2 = Fmi2(&API);
static TARGET: Target<Fmi2> = Target {
    abi: &FMI2,
    policy: models::DAHLQUIST_POLICY,
    check_every: 1,
    // defaults x0 = 1, k = −1, three steps of 0.1 s from t = 0
    steps: 3,
    h_s: 0.1,
    keep_alive: false,
    base_prologue: false,
    physics: Some(models::dahlquist_exact),
};

libfuzzer_sys::fuzz_target!(|data: &[u8]| TARGET.fuzz(data));
