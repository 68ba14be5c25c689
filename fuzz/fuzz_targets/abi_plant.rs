//! Fuzz target: DLPMPlant.fmu's FMI 2.0 C ABI (see `dlpm_fuzz::engine`, `dlpm_fuzz::models`).
#![no_main]

use dlpm_fuzz::{api, models, Api, Fmi2, Target};

static API: Api = api!(fmu_plant);
static ABI: Fmi2 = Fmi2(&API);
static TARGET: Target<Fmi2> = models::plant(&ABI, free_fall);

fn free_fall(out: &[(String, f64)]) {
    models::plant_free_fall(out, fmu_plant::nominal_z_m());
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| TARGET.fuzz(data));
