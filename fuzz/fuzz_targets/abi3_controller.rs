//! Fuzz target: the FMI 3.0 C ABI of the controller FMU's library (see `dlpm_fuzz::fmi3`). Its
//! canonical run must give, bit for bit, what the FMI 2.0 ABI of the same library gives, and
//! again after every input.
#![no_main]

use dlpm_fuzz::fmi3::{Api3, Target3};
use dlpm_fuzz::{api, api3, Api, Policy};

static API: Api = api!(fmu_controller);
static API3: Api3 = api3!(fmu_controller);
static TARGET: Target3 = Target3 {
    api: &API,
    api3: &API3,
    policy: Policy {
        restricted_reals: &[],
        file_params: &["config"],
    },
    check_every: 16,
    steps: 2,
    h_s: 1e-4,
    keep_alive: true,
    base_prologue: true,
};

libfuzzer_sys::fuzz_target!(|data: &[u8]| TARGET.fuzz(data));
