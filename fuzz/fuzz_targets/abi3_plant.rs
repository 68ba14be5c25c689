//! Fuzz target: DLPMPlant.fmu's FMI 3.0 C ABI (see `dlpm_fuzz::engine`, `dlpm_fuzz::fmi3`): its
//! canonical run must equal the FMI 2.0 ABI's of the same library bit for bit.
#![no_main]

use dlpm_fuzz::{api, api3, models, Api, Api3, Fmi3, Target};

static API: Api = api!(fmu_plant);
static API3: Api3 = api3!(fmu_plant);
static FMI3: Fmi3 = Fmi3 {
    api: &API3,
    api2: &API,
};
static TARGET: Target<Fmi3> = Target {
    abi: &FMI3,
    policy: models::PLANT_POLICY,
    check_every: 64,
    // defaults (nominal levitation, realism off), zero currents, one step
    steps: 1,
    h_s: models::PLANT_H_S,
    keep_alive: true,
    base_prologue: true,
    physics: Some(free_fall),
};

fn free_fall(out: &[(String, f64)]) {
    models::plant_free_fall(out, fmu_plant::nominal_z_m());
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| TARGET.fuzz(data));
