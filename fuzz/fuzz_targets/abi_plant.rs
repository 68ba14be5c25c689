//! Fuzz target: DLPMPlant.fmu's FMI 2.0 C ABI (see `dlpm_fuzz::engine`).
#![no_main]

use dlpm_fuzz::{api, models, Api, Fmi2, Target};

static API: Api = api!(fmu_plant);
static FMI2: Fmi2 = Fmi2(&API);
static TARGET: Target<Fmi2> = Target {
    abi: &FMI2,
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
