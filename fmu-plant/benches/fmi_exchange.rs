//! What the FMI layer costs per step of a closed loop, without the physics: the plant's
//! `fmi2SetReal` of the 40 currents, `fmi2SetInteger` of the 40 quadrants and `fmi2GetReal` of
//! all its outputs (what `master.run` exchanges and records each step), through the exported C
//! functions of this library. `cargo bench -p fmu-plant --bench fmi_exchange`
use criterion::{criterion_group, criterion_main, Criterion};
use fmi2::types::*;
use fmi2::variables::Causality;
use std::ffi::{c_void, CStr, CString};

unsafe extern "C" fn logger(
    _env: *mut c_void,
    _name: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    fmt: fmi2String,
) {
    if status as i32 > 1 {
        eprintln!("{}", CStr::from_ptr(fmt).to_string_lossy());
    }
}

fn bench(c: &mut Criterion) {
    // the variable table the model description is generated from: value reference = index
    let (table, _) = fmi2::description::table_of::<fmu_plant::Plant>();
    let guid = CString::new(fmi2::description::guid::<fmu_plant::Plant>(&table)).unwrap();
    let cb = fmi2CallbackFunctions {
        // SAFETY: a C variadic logger called with a format and no arguments reads none.
        logger: unsafe {
            std::mem::transmute::<*const (), fmi2CallbackLogger>(logger as *const ())
        },
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let refs = |causality: Causality, prefix: &str| -> Vec<u32> {
        (0..table.vars.len() as u32)
            .filter(|&r| {
                let v = &table.vars[r as usize];
                v.causality == causality && v.name.starts_with(prefix)
            })
            .collect()
    };
    let currents = refs(Causality::Input, "i[");
    let quadrants = refs(Causality::Input, "sel[");
    let outputs = refs(Causality::Output, "");
    assert_eq!((currents.len(), quadrants.len()), (40, 40));
    // SAFETY: the FMI calls in their order, on an instance of this library.
    unsafe {
        let comp = fmu_plant::fmi2Instantiate(
            c"bench".as_ptr(),
            fmi2Type::CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!comp.is_null());
        assert_eq!(
            fmu_plant::fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            fmu_plant::fmi2EnterInitializationMode(comp),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            fmu_plant::fmi2ExitInitializationMode(comp),
            fmi2Status::fmi2OK
        );
        let amps = [0.1f64; 40];
        let sel = [1i32; 40];
        let mut out = vec![0.0f64; outputs.len()];
        c.bench_function(
            &format!(
                "set 40 currents + 40 quadrants, get {} outputs",
                outputs.len()
            ),
            |b| {
                b.iter(|| {
                    let s1 = fmu_plant::fmi2SetReal(comp, currents.as_ptr(), 40, amps.as_ptr());
                    let s2 = fmu_plant::fmi2SetInteger(comp, quadrants.as_ptr(), 40, sel.as_ptr());
                    let s3 = fmu_plant::fmi2GetReal(
                        comp,
                        outputs.as_ptr(),
                        outputs.len(),
                        out.as_mut_ptr(),
                    );
                    assert!(
                        s1 == fmi2Status::fmi2OK
                            && s2 == fmi2Status::fmi2OK
                            && s3 == fmi2Status::fmi2OK
                    );
                })
            },
        );
        fmu_plant::fmi2FreeInstance(comp);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
