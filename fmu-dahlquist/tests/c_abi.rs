//! The fmi2 layer driven through its exported C functions (the same symbols a master calls),
//! with the Dahlquist test model: the analytic solution, every misuse case of the README's
//! reliability section, FMU states, and independent instances.
#![cfg(all(target_arch = "x86_64", target_os = "linux"))]

use fmi2::types::*;
use fmu_dahlquist as fmu;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

/// Log of one instance: (status, category, message).
type Log = Mutex<Vec<(i32, String, String)>>;

/// The logger as the master sees it. C's logger is variadic; stable Rust cannot define a
/// variadic function, so this takes the fixed arguments only (the layer passes no variadic
/// ones; on x86-64 System V a variadic call passes them exactly like a plain call). The layer
/// doubles '%' in the format; a printf-like master prints it single again.
unsafe extern "C" fn logger(
    env: *mut c_void,
    _name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    fmt: fmi2String,
) {
    let log = &*(env as *const Log);
    let cat = CStr::from_ptr(category).to_string_lossy().into_owned();
    let m = CStr::from_ptr(fmt).to_string_lossy().replace("%%", "%");
    log.lock().unwrap().push((status as i32, cat, m));
}

struct Fmu {
    c: fmi2Component,
    log: Box<Log>,
    guid: CString,
}

fn guid() -> CString {
    let xml = fmu::model_description();
    let start = xml.find("guid=\"").unwrap() + 6;
    let end = start + xml[start..].find('"').unwrap();
    CString::new(&xml[start..end]).unwrap()
}

fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see `logger`.
        logger: unsafe {
            std::mem::transmute::<*const (), fmi2CallbackLogger>(logger as *const ())
        },
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERR: fmi2Status = fmi2Status::fmi2Error;
// Value references, in declaration order.
const X0: u32 = 0;
const K: u32 = 1;
const LABEL: u32 = 2;
const HOLD: u32 = 3;
const X: u32 = 4;
const STEPS: u32 = 5;

impl Fmu {
    fn new() -> Fmu {
        let log: Box<Log> = Box::new(Mutex::new(vec![]));
        let g = guid();
        let cb = callbacks(&log);
        let c = unsafe {
            fmu::fmi2Instantiate(
                c"inst".as_ptr(),
                fmi2Type::CO_SIMULATION,
                g.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        Fmu { c, log, guid: g }
    }
    fn initialized() -> Fmu {
        let f = Fmu::new();
        unsafe {
            assert_eq!(fmu::fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmu::fmi2EnterInitializationMode(f.c), OK);
            assert_eq!(fmu::fmi2ExitInitializationMode(f.c), OK);
        }
        f
    }
    fn real(&self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(unsafe { fmu::fmi2GetReal(self.c, &vr, 1, &mut v) }, OK);
        v
    }
    fn set_real(&self, vr: u32, v: f64) -> fmi2Status {
        unsafe { fmu::fmi2SetReal(self.c, &vr, 1, &v) }
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmu::fmi2DoStep(self.c, t, h, 1) }
    }
    /// The last error message, which must name `what`.
    fn assert_logged(&self, what: &str) {
        let log = self.log.lock().unwrap();
        let last = log.last().map(|l| l.2.clone()).unwrap_or_default();
        assert!(
            last.contains(what),
            "expected a log message containing {what:?}, last was {last:?}"
        );
        assert_eq!(log.last().map(|l| l.1.as_str()), Some("logStatusError"));
    }
    fn clear_log(&self) {
        self.log.lock().unwrap().clear();
    }
    /// A valid run after any refused call: x follows exp(k t) exactly.
    fn assert_still_runs(&self, t0: f64) {
        let x = self.real(X);
        assert_eq!(self.step(t0, 0.5), OK);
        let expect = x * (self.real(K) * 0.5).exp();
        assert!((self.real(X) - expect).abs() <= 1e-15 * expect.abs().max(1e-300));
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmu::fmi2FreeInstance(self.c) };
    }
}

#[test]
fn exact_solution_matches_the_analytic_one() {
    let f = Fmu::initialized();
    let mut t = 0.0;
    for _ in 0..100 {
        assert_eq!(f.step(t, 0.1), OK);
        t += 0.1;
    }
    let x = f.real(X);
    assert!(
        (x - (-10.0f64).exp()).abs() < 1e-9 * (-10.0f64).exp(),
        "x(10) = {x}"
    );
}

#[test]
fn null_and_foreign_components_are_refused_without_crashing() {
    let bogus = 0x1234_5678usize as fmi2Component;
    for c in [std::ptr::null_mut(), bogus] {
        unsafe {
            let mut v = 0.0;
            let vr = 0u32;
            assert_eq!(fmu::fmi2DoStep(c, 0.0, 0.1, 0), ERR);
            assert_eq!(fmu::fmi2GetReal(c, &vr, 1, &mut v), ERR);
            assert_eq!(fmu::fmi2SetReal(c, &vr, 1, &v), ERR);
            assert_eq!(fmu::fmi2EnterInitializationMode(c), ERR);
            assert_eq!(fmu::fmi2Terminate(c), ERR);
            assert_eq!(fmu::fmi2Reset(c), ERR);
            fmu::fmi2FreeInstance(c);
        }
    }
}

#[test]
fn calls_in_the_wrong_state_are_refused_naming_function_and_state() {
    let f = Fmu::new();
    unsafe {
        assert_eq!(f.step(0.0, 0.1), ERR);
        f.assert_logged("fmi2DoStep: not allowed in state instantiated");
        assert_eq!(fmu::fmi2ExitInitializationMode(f.c), ERR);
        f.assert_logged("fmi2ExitInitializationMode: not allowed in state instantiated");
        let mut v = 0.0;
        assert_eq!(fmu::fmi2GetReal(f.c, &X, 1, &mut v), ERR);
        f.assert_logged("fmi2GetReal: not allowed in state instantiated");
        assert_eq!(fmu::fmi2Terminate(f.c), ERR);
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), ERR);
        f.assert_logged("state initializationMode");
        assert_eq!(fmu::fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), ERR);
        assert_eq!(fmu::fmi2ExitInitializationMode(f.c), OK);
        assert_eq!(fmu::fmi2CancelStep(f.c), ERR);
        f.assert_logged("fmi2CancelStep: not allowed in state stepComplete");
        f.assert_still_runs(0.0);
        assert_eq!(fmu::fmi2Terminate(f.c), OK);
        assert_eq!(fmu::fmi2Terminate(f.c), ERR);
        f.assert_logged("fmi2Terminate: not allowed in state terminated");
        assert_eq!(f.step(0.5, 0.1), ERR);
        assert_eq!(f.set_real(K, -2.0), ERR);
        // Values stay readable after termination.
        assert!(f.real(X).is_finite());
        // Reset, and the same run again gives the same numbers.
        assert_eq!(fmu::fmi2Reset(f.c), OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), OK);
        assert_eq!(fmu::fmi2ExitInitializationMode(f.c), OK);
        assert_eq!(f.real(X), 1.0);
        f.assert_still_runs(0.0);
    }
}

#[test]
fn bad_value_references_arrays_and_values_are_refused_and_change_nothing() {
    let f = Fmu::initialized();
    unsafe {
        let mut v = [0.0; 2];
        assert_eq!(
            fmu::fmi2GetReal(f.c, [X, 99].as_ptr(), 2, v.as_mut_ptr()),
            ERR
        );
        f.assert_logged("unknown value reference 99");
        assert_eq!(fmu::fmi2GetReal(f.c, &STEPS, 1, v.as_mut_ptr()), ERR);
        f.assert_logged("value reference 5 is Integer `steps`, not a Real");
        let mut i = 0;
        assert_eq!(fmu::fmi2GetInteger(f.c, &X, 1, &mut i), ERR);
        assert_eq!(
            fmu::fmi2GetReal(f.c, std::ptr::null(), 1, v.as_mut_ptr()),
            ERR
        );
        f.assert_logged("NULL");
        assert_eq!(fmu::fmi2GetReal(f.c, &X, 1, std::ptr::null_mut()), ERR);
        assert_eq!(
            fmu::fmi2GetReal(f.c, std::ptr::null(), 0, std::ptr::null_mut()),
            OK
        );
        assert_eq!(
            fmu::fmi2SetReal(f.c, std::ptr::null(), 0, std::ptr::null()),
            OK
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(f.set_real(K, bad), ERR);
            f.assert_logged("`k`: value must be finite");
        }
        assert_eq!(f.set_real(K, 1e9), ERR);
        f.assert_logged("`k` = 1000000000 is above its maximum 1000 1/s");
        // A refused multi-value set writes none of its values.
        assert_eq!(
            fmu::fmi2SetReal(f.c, [K, X].as_ptr(), 2, [-3.0, 5.0].as_ptr()),
            ERR
        );
        f.assert_logged("`x`");
        assert_eq!(f.real(K), -1.0);
        assert_eq!(f.set_real(X0, 2.0), ERR);
        f.assert_logged("`x0` (Parameter, Fixed) cannot be set in state stepComplete");
        let s = c"other".as_ptr();
        assert_eq!(fmu::fmi2SetString(f.c, &LABEL, 1, &s), ERR);
        let null: fmi2String = std::ptr::null();
        assert_eq!(fmu::fmi2SetString(f.c, &LABEL, 1, &null), ERR);
        // A tunable parameter and an input may be set between steps.
        assert_eq!(f.set_real(K, -0.5), OK);
        assert_eq!(fmu::fmi2SetBoolean(f.c, &HOLD, 1, &1), OK);
        let x = f.real(X);
        assert_eq!(f.step(0.0, 1.0), OK);
        assert_eq!(f.real(X), x);
        assert_eq!(fmu::fmi2SetBoolean(f.c, &HOLD, 1, &0), OK);
        f.assert_still_runs(1.0);
    }
}

#[test]
fn bad_step_sizes_and_times_are_refused_and_the_run_goes_on() {
    let f = Fmu::initialized();
    for (t, h, what) in [
        (
            0.0,
            0.0,
            "communicationStepSize must be finite and > 0, got 0",
        ),
        (0.0, -0.1, "got -0.1"),
        (0.0, f64::NAN, "got NaN"),
        (0.0, f64::INFINITY, "got inf"),
        (
            0.3,
            0.1,
            "currentCommunicationPoint 0.3 s does not match the FMU's time 0 s",
        ),
        (f64::NAN, 0.1, "currentCommunicationPoint NaN"),
    ] {
        f.clear_log();
        assert_eq!(f.step(t, h), ERR);
        f.assert_logged(what);
    }
    f.assert_still_runs(0.0);
    let mut s = fmi2Status::fmi2Error;
    assert_eq!(
        unsafe { fmu::fmi2GetStatus(f.c, fmi2StatusKind::DO_STEP_STATUS, &mut s) },
        OK
    );
    assert_eq!(s, OK);
    let mut t = 0.0;
    assert_eq!(
        unsafe { fmu::fmi2GetRealStatus(f.c, fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut t) },
        OK
    );
    assert_eq!(t, 0.5);
}

#[test]
fn instantiate_refuses_foreign_guid_wrong_type_and_null_arguments() {
    let log: Log = Mutex::new(vec![]);
    let cb = callbacks(&log);
    let g = guid();
    unsafe {
        let c = fmu::fmi2Instantiate(
            c"a".as_ptr(),
            fmi2Type::CO_SIMULATION,
            c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log
            .lock()
            .unwrap()
            .last()
            .unwrap()
            .2
            .contains("does not match this FMU's"));
        let c = fmu::fmi2Instantiate(
            c"a".as_ptr(),
            fmi2Type::MODEL_EXCHANGE,
            g.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log
            .lock()
            .unwrap()
            .last()
            .unwrap()
            .2
            .contains("Co-Simulation only"));
        assert!(fmu::fmi2Instantiate(
            std::ptr::null(),
            fmi2Type::CO_SIMULATION,
            g.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0
        )
        .is_null());
        assert!(fmu::fmi2Instantiate(
            c"a".as_ptr(),
            fmi2Type::CO_SIMULATION,
            std::ptr::null(),
            std::ptr::null(),
            &cb,
            0,
            0
        )
        .is_null());
        assert!(fmu::fmi2Instantiate(
            c"a".as_ptr(),
            fmi2Type::CO_SIMULATION,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0
        )
        .is_null());
    }
}

#[test]
fn free_twice_is_harmless() {
    let f = Fmu::initialized();
    unsafe {
        fmu::fmi2FreeInstance(f.c);
        fmu::fmi2FreeInstance(f.c);
        assert_eq!(fmu::fmi2DoStep(f.c, 0.0, 0.1, 0), ERR);
    }
    std::mem::forget(f);
}

#[test]
fn unsupported_functions_say_so() {
    let f = Fmu::initialized();
    unsafe {
        let mut v = 0.0;
        assert_eq!(
            fmu::fmi2GetDirectionalDerivative(f.c, &X, 1, &K, 1, &1.0, &mut v),
            ERR
        );
        f.assert_logged("providesDirectionalDerivative");
        assert_eq!(fmu::fmi2SetRealInputDerivatives(f.c, &K, 1, &1, &1.0), ERR);
        f.assert_logged("canInterpolateInputs");
        assert_eq!(
            fmu::fmi2GetRealOutputDerivatives(f.c, &X, 1, &1, &mut v),
            ERR
        );
        f.assert_logged("maxOutputDerivativeOrder");
        let mut i = 0;
        assert_eq!(
            fmu::fmi2GetIntegerStatus(f.c, fmi2StatusKind::DO_STEP_STATUS, &mut i),
            fmi2Status::fmi2Discard
        );
        assert_eq!(
            fmu::fmi2SetDebugLogging(f.c, 1, 1, [c"noSuchCategory".as_ptr()].as_ptr()),
            ERR
        );
        f.assert_logged("unknown log categories");
        f.assert_still_runs(0.0);
    }
}

#[test]
fn debug_logging_is_off_by_default_and_honours_set_debug_logging() {
    let f = Fmu::initialized();
    f.clear_log();
    f.step(0.0, 0.1);
    assert!(f.log.lock().unwrap().is_empty());
    unsafe {
        assert_eq!(
            fmu::fmi2SetDebugLogging(f.c, 1, 1, [c"logCalls".as_ptr()].as_ptr()),
            OK
        )
    };
    f.step(0.1, 0.1);
    assert!(f
        .log
        .lock()
        .unwrap()
        .iter()
        .any(|l| l.1 == "logCalls" && l.2.contains("fmi2DoStep(currentCommunicationPoint=0.1")));
    // Errors can be switched off too, and then nothing is logged.
    unsafe { assert_eq!(fmu::fmi2SetDebugLogging(f.c, 0, 0, std::ptr::null()), OK) };
    f.clear_log();
    assert_eq!(f.step(9.0, 0.1), ERR);
    assert!(f.log.lock().unwrap().is_empty());
}

fn run(f: &Fmu, t0: f64, n: usize) -> Vec<u64> {
    (0..n)
        .map(|k| {
            assert_eq!(f.step(t0 + k as f64 * 0.01, 0.01), OK);
            f.real(X).to_bits()
        })
        .collect()
}

#[test]
fn fmu_state_get_set_and_serialize_continue_bit_for_bit() {
    let f = Fmu::initialized();
    run(&f, 0.0, 10);
    unsafe {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmu::fmi2GetFMUstate(f.c, &mut s), OK);
        let reference = run(&f, 0.1, 10);
        assert_eq!(fmu::fmi2SetFMUstate(f.c, s), OK);
        assert_eq!(run(&f, 0.1, 10), reference);

        let mut n = 0usize;
        assert_eq!(fmu::fmi2SerializedFMUstateSize(f.c, s, &mut n), OK);
        let mut bytes = vec![0 as c_char; n];
        assert_eq!(
            fmu::fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr(), n),
            OK
        );
        assert_eq!(
            fmu::fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr(), n - 1),
            ERR
        );
        assert_eq!(fmu::fmi2FreeFMUstate(f.c, &mut s), OK);
        assert!(s.is_null());

        // Into a fresh instance: the continued run is the same, bit for bit.
        let g = Fmu::new();
        let mut s2: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmu::fmi2DeSerializeFMUstate(g.c, bytes.as_ptr(), n, &mut s2),
            OK
        );
        assert_eq!(fmu::fmi2SetFMUstate(g.c, s2), OK);
        assert_eq!(run(&g, 0.1, 10), reference);

        // Corrupt, truncated, foreign and empty bytes are refused with a reason.
        let mut corrupt = bytes.clone();
        corrupt[n / 2] ^= 0x10;
        let mut other_guid = bytes.clone();
        other_guid[17] ^= 0x01;
        let body = other_guid.len() - 4;
        let crc = crc(&other_guid[..body]);
        other_guid[body..].copy_from_slice(&crc.to_le_bytes().map(|b| b as c_char));
        for (b, what) in [
            (corrupt, "checksum"),
            (bytes[..n - 7].to_vec(), "checksum"),
            (vec![7 as c_char; 64], "magic"),
            (vec![], "too short"),
            (other_guid, "belongs to another FMU"),
        ] {
            let mut s3: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                fmu::fmi2DeSerializeFMUstate(g.c, b.as_ptr(), b.len(), &mut s3),
                ERR
            );
            g.assert_logged(what);
            assert!(s3.is_null());
        }
        // A state of another instance, or a freed one, is refused.
        assert_eq!(fmu::fmi2SetFMUstate(f.c, s2), ERR);
        f.assert_logged("not created by this instance");
        assert_eq!(fmu::fmi2FreeFMUstate(g.c, &mut s2), OK);
        g.assert_still_runs(0.2);
    }
}

/// CRC-32 (IEEE), bitwise: an independent check of the layer's framing.
fn crc(data: &[c_char]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c ^= b as u8 as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn instances_are_independent_even_interleaved_on_two_threads() {
    let alone = {
        let f = Fmu::initialized();
        run(&f, 0.0, 200)
    };
    let handles: Vec<_> = (0..2)
        .map(|k| {
            std::thread::spawn(move || {
                let f = Fmu::initialized();
                if k == 1 {
                    assert_eq!(f.set_real(K, -0.25), OK);
                }
                (k, run(&f, 0.0, 200))
            })
        })
        .collect();
    for h in handles {
        let (k, trace) = h.join().unwrap();
        if k == 0 {
            assert_eq!(trace, alone);
        } else {
            assert_ne!(trace, alone);
        }
    }
}

#[test]
fn parameters_set_in_initialization_mode_reach_the_model() {
    let f = Fmu::new();
    unsafe {
        assert_eq!(f.set_real(X0, 3.0), OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), OK);
        assert_eq!(f.real(X), 3.0);
        assert_eq!(f.set_real(X0, 4.0), OK);
        assert_eq!(f.real(X), 4.0);
        assert_eq!(fmu::fmi2ExitInitializationMode(f.c), OK);
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(fmu::fmi2GetString(f.c, &LABEL, 1, &mut s), OK);
        assert_eq!(CStr::from_ptr(s).to_str().unwrap(), "dahlquist");
        assert_eq!(
            CStr::from_ptr(fmu::fmi2GetTypesPlatform())
                .to_str()
                .unwrap(),
            "default"
        );
        assert_eq!(
            CStr::from_ptr(fmu::fmi2GetVersion()).to_str().unwrap(),
            "2.0"
        );
    }
    let _ = &f.guid;
}
