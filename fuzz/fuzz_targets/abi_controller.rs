//! Fuzz target: DLPMController.fmu's FMI 2.0 C ABI (see `dlpm_fuzz::engine`, `dlpm_fuzz::models`).
#![no_main]

use dlpm_fuzz::{api, models, Api, Fmi2, Target};

static API: Api = api!(fmu_controller);
static ABI: Fmi2 = Fmi2(&API);
static TARGET: Target<Fmi2> = models::controller(&ABI, fmu_controller::MAX_SAMPLES_PER_STEP);

libfuzzer_sys::fuzz_target!(|data: &[u8]| TARGET.fuzz(data));
