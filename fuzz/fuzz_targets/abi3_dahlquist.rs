//! Fuzz target: the FMI 3.0 C ABI of the dahlquist FMU's library (see `dlpm_fuzz::fmi3`). Its
//! canonical run must give, bit for bit, what the FMI 2.0 ABI of the same library gives, and
//! again after every input.
#![no_main]

use dlpm_fuzz::fmi3::{canonical_run3, float64_names, fuzz_one3, Api3, Model3};
use dlpm_fuzz::{api, api3, callbacks, canonical_run, Api, Model, Policy};
use std::sync::OnceLock;

static API: Api = api!(fmu_dahlquist);
static API3: Api3 = api3!(fmu_dahlquist);
const POLICY: Policy = Policy {
    restricted_reals: &[],
    file_params: &[],
};
/// Inputs between two fresh-instance checks (every input when replaying files).
const CHECK_EVERY: usize = 1;
const STEPS: usize = 3;
const H_S: f64 = 0.1;

struct Fixture {
    model: Model3,
    golden: Vec<f64>,
    /// An FMI 2.0 component of the same library: a handle the FMI 3.0 ABI must refuse.
    foreign: usize,
}

fn canonical(model: &Model3) -> Vec<f64> {
    canonical_run3(&API3, model, &float64_names(model), STEPS, H_S)
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let model = Model3::of(&API3);
        let golden = canonical(&model);
        let model2 = Model::of(&API);
        let golden2 = canonical_run(&API, &model2, &[], STEPS, H_S);
        assert_eq!(golden.len(), golden2.len());
        for (k, (a, b)) in golden.iter().zip(&golden2).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "FMI 3.0 and FMI 2.0 differ at Real {k}: {a} vs {b}"
            );
        }
        let cb = Box::leak(Box::new(callbacks()));
        // SAFETY: a valid FMI 2.0 instantiation; the component lives for the process.
        let foreign = unsafe {
            (API.instantiate)(
                c"foreign".as_ptr(),
                fmi2::types::fmi2Type::CO_SIMULATION,
                model2.guid.as_ptr(),
                std::ptr::null(),
                cb,
                0,
                0,
            )
        } as usize;
        Fixture {
            model,
            golden,
            foreign,
        }
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let f = fixture();
    fuzz_one3(
        &API3,
        &f.model,
        &POLICY,
        f.foreign as *mut std::ffi::c_void,
        false,
        data,
    );
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    if !n.is_multiple_of(CHECK_EVERY) && std::env::var_os("DLPM_FUZZ_CHECK_ALL").is_none() {
        return;
    }
    let now = canonical(&f.model);
    for (k, (a, b)) in f.golden.iter().zip(&now).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "a fresh FMI 3.0 instance after the fuzzed calls differs at Float64 value {k}: {b}, was {a}");
    }
});
