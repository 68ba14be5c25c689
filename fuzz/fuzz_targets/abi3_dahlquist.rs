//! Fuzz target: the Dahlquist test model's FMI 3.0 C ABI (see `dlpm_fuzz::engine`, `dlpm_fuzz::fmi3`): its
//! canonical run must equal the FMI 2.0 ABI's of the same library bit for bit.
#![no_main]

use dlpm_fuzz::{api, api3, models, Api, Api3, Fmi3, Target};

static API: Api = api!(fmu_dahlquist);
static API3: Api3 = api3!(fmu_dahlquist);
static FMI3: Fmi3 = Fmi3 {
    api: &API3,
    api2: &API,
};
static TARGET: Target<Fmi3> = Target {
    abi: &FMI3,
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
