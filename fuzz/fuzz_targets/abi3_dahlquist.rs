//! Fuzz target: the FMI 3.0 C ABI of the dahlquist FMU's library (see `dlpm_fuzz::fmi3`). Its
//! canonical run must give, bit for bit, what the FMI 2.0 ABI of the same library gives, and
//! again after every input.
#![no_main]

use dlpm_fuzz::fmi3::{Api3, Target3};
use dlpm_fuzz::{api, api3, Api, Policy};

static API: Api = api!(fmu_dahlquist);
static API3: Api3 = api3!(fmu_dahlquist);
static TARGET: Target3 = Target3 {
    api: &API,
    api3: &API3,
    policy: Policy {
        restricted_reals: &[],
        file_params: &[],
    },
    check_every: 1,
    steps: 3,
    h_s: 0.1,
    keep_alive: false,
    base_prologue: false,
};

libfuzzer_sys::fuzz_target!(|data: &[u8]| TARGET.fuzz(data));
