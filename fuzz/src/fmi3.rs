//! The FMI 3.0 front end of the engine ([`crate::engine`]): the function table of one FMU
//! library's exported `fmi3*` functions, its model description (array variables), and how the
//! engine's calls map onto them: `fmi3Status` checked as the C `int` it is, `nValues` passed
//! as the engine fuzzes it (arrays are allocated for the `nValues` passed, whatever the
//! references ask for), booleans as bytes, the time read as the `time` variable, what an OK
//! fmi3DoStep must return, and an FMI 2.0 component of the same library as the alien handle.
//! Its canonical run must equal the FMI 2.0 ABI's bit for bit.

use crate::engine::{
    canonical_run, check_log, check_strings, ptr, real, served_xml, status, AResult, Abi, Handle,
    InstantiateArgs, Kind, Model, Values, Var, VrsFn,
};
use crate::engine::{Call, CallFns, StateFns};
use crate::fmi2::{Api, Fmi2};
use ::fmi3::types::*;
use libfuzzer_sys::arbitrary::Unstructured;
use std::ffi::{c_char, CStr};

/// fmi3Get<Type>: (instance, value references, their number, values, nValues).
pub type Get<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut T,
    usize,
) -> fmi3Status;
/// fmi3Set<Type>.
pub type Set<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const T,
    usize,
) -> fmi3Status;

/// The exported FMI 3.0 functions of one FMU library that the driver calls.
#[allow(clippy::type_complexity)]
pub struct Api3 {
    pub model_description: extern "C" fn() -> *const c_char,
    pub instantiate: unsafe extern "C" fn(
        fmi3String,
        fmi3String,
        fmi3String,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *const fmi3ValueReference,
        usize,
        fmi3InstanceEnvironment,
        fmi3LogMessageCallback,
        fmi3IntermediateUpdateCallback,
    ) -> fmi3Instance,
    pub set_debug_logging:
        unsafe extern "C" fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status,
    pub enter_init: unsafe extern "C" fn(
        fmi3Instance,
        fmi3Boolean,
        fmi3Float64,
        fmi3Float64,
        fmi3Boolean,
        fmi3Float64,
    ) -> fmi3Status,
    pub enter_event_mode: Call<fmi3Status>,
    pub get_float64: Get<fmi3Float64>,
    pub get_int32: Get<fmi3Int32>,
    pub get_boolean: Get<fmi3Boolean>,
    pub get_string: Get<fmi3String>,
    pub get_uint64: Get<fmi3UInt64>,
    pub set_float64: Set<fmi3Float64>,
    pub set_int32: Set<fmi3Int32>,
    /// Declared with bytes for the values: the fuzzer passes any byte, as a C master could.
    pub set_boolean: Set<u8>,
    pub set_string: Set<fmi3String>,
    pub calls: CallFns<fmi3Status>,
    pub states: StateFns<fmi3Status, fmi3Byte>,
    pub do_step: unsafe extern "C" fn(
        fmi3Instance,
        fmi3Float64,
        fmi3Float64,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ) -> fmi3Status,
    pub set_time: unsafe extern "C" fn(fmi3Instance, fmi3Float64) -> fmi3Status,
}

/// The [`Api3`] of the FMU crate `$m` (linked as an rlib).
#[macro_export]
macro_rules! api3 {
    ($m:ident) => {
        $crate::fmi3::Api3 {
            model_description: $m::fmi3_layer_model_description,
            instantiate: $m::fmi3InstantiateCoSimulation,
            set_debug_logging: $m::fmi3SetDebugLogging,
            enter_init: $m::fmi3EnterInitializationMode,
            enter_event_mode: $m::fmi3EnterEventMode,
            get_float64: $m::fmi3GetFloat64,
            get_int32: $m::fmi3GetInt32,
            get_boolean: $m::fmi3GetBoolean,
            get_string: $m::fmi3GetString,
            get_uint64: $m::fmi3GetUInt64,
            set_float64: $m::fmi3SetFloat64,
            set_int32: $m::fmi3SetInt32,
            // SAFETY: fmi3Boolean is C's bool, one byte; the layer reads the values as bytes.
            set_boolean: unsafe {
                std::mem::transmute::<
                    unsafe extern "C" fn(
                        $crate::fmi3::Inst,
                        *const u32,
                        usize,
                        *const bool,
                        usize,
                    ) -> $crate::fmi3::Status,
                    unsafe extern "C" fn(
                        $crate::fmi3::Inst,
                        *const u32,
                        usize,
                        *const u8,
                        usize,
                    ) -> $crate::fmi3::Status,
                >($m::fmi3SetBoolean)
            },
            set_string: $m::fmi3SetString,
            calls: $crate::call_fns!(
                $m,
                fmi3ExitInitializationMode,
                fmi3Terminate,
                fmi3Reset,
                fmi3FreeInstance
            ),
            states: $crate::state_fns!(
                $m,
                fmi3GetFMUState,
                fmi3SetFMUState,
                fmi3FreeFMUState,
                fmi3SerializedFMUStateSize,
                fmi3SerializeFMUState,
                fmi3DeserializeFMUState
            ),
            do_step: $m::fmi3DoStep,
            set_time: $m::fmi3SetTime,
        }
    };
}

#[doc(hidden)]
pub type Inst = fmi3Instance;
#[doc(hidden)]
pub type Status = fmi3Status;

/// The logger: checks the status and reads every string.
unsafe extern "C" fn logger(
    _env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    check_log(status as i32, 5, &[category, message]);
}

pub const LOGGER: fmi3LogMessageCallback = fmi3LogMessageCallback(Some(logger));
const NO_UPDATE: fmi3IntermediateUpdateCallback = fmi3IntermediateUpdateCallback(None);

/// The status as returned, checked to be one of the 5 of the standard; whether it is OK.
pub fn check3(s: fmi3Status, what: &str) -> bool {
    status(s, 5, "fmi3Status", what)
}

/// What the engine needs of an FMI 3.0 model description (array variables with their size).
fn parse(xml: &str) -> Model {
    {
        let attr = crate::engine::attr;
        let token = attr(xml, "instantiationToken").unwrap_or_default();
        let body = xml
            .split("<ModelVariables>")
            .nth(1)
            .and_then(|s| s.split("</ModelVariables>").next())
            .unwrap_or("");
        let mut vars: Vec<Var> = vec![];
        for line in body.lines().map(str::trim) {
            let kind = [
                ("<Float64 ", Kind::Real),
                ("<Int32 ", Kind::Integer),
                ("<Boolean ", Kind::Boolean),
                ("<String ", Kind::String),
            ]
            .iter()
            .find(|(t, _)| line.starts_with(t))
            .map(|(_, k)| *k);
            if let Some(kind) = kind {
                vars.push(Var {
                    name: attr(line, "name").unwrap_or_default().to_string(),
                    vr: attr(line, "valueReference")
                        .and_then(|s| s.parse().ok())
                        .unwrap_or(u32::MAX),
                    kind,
                    size: 1,
                });
            } else if line.starts_with("<Dimension ") {
                if let (Some(v), Some(n)) = (
                    vars.last_mut(),
                    attr(line, "start").and_then(|s| s.parse().ok()),
                ) {
                    v.size = n;
                }
            }
        }
        assert!(
            !vars.is_empty(),
            "no variable in the FMI 3.0 model description"
        );
        Model {
            token: std::ffi::CString::new(token).unwrap_or_default(),
            vars,
        }
    }
}

impl Api3 {
    /// The model description the library serves (`fmi3_layer_model_description`).
    pub fn model(&self) -> Model {
        parse(&served_xml(self.model_description))
    }
}

/// The FMI 3.0 ABI of one library, with its FMI 2.0 ABI (the alien handles, the instance kept
/// alive, the canonical run to compare with).
pub struct Fmi3 {
    pub api: &'static Api3,
    pub api2: &'static Api,
}

impl Fmi3 {
    unsafe fn instantiate_with(
        &self,
        name: *const c_char,
        token: *const c_char,
        event_mode: bool,
        n_required: usize,
    ) -> Handle {
        let req = [0u32; 4];
        (self.api.instantiate)(
            name,
            token,
            std::ptr::null(),
            false,
            false,
            event_mode,
            false,
            req.as_ptr(),
            n_required.min(req.len()),
            std::ptr::null_mut(),
            LOGGER,
            NO_UPDATE,
        )
    }
}

impl Abi for Fmi3 {
    const VERSION: &'static str = "fmi3";
    const N_VALUES: bool = true;
    type Status = fmi3Status;
    const STATUSES: (i32, &'static str) = (5, "fmi3Status");
    type Byte = fmi3Byte;

    fn calls(&self) -> &CallFns<fmi3Status> {
        &self.api.calls
    }

    fn states(&self) -> &StateFns<fmi3Status, fmi3Byte> {
        &self.api.states
    }

    fn model(&self) -> Model {
        self.api.model()
    }

    fn alien(&self) -> Handle {
        self.api2.foreign()
    }

    fn keep_alive(&self) {
        self.api2.keep_alive();
    }

    /// The FMI 2.0 ABI's canonical run of the same library must give the same values, bit for
    /// bit (its Reals in the description's order are the FMI 3.0 Float64 values but `time`,
    /// arrays flattened: both follow the one variable table).
    fn cross_check(&self, golden: &[f64], steps: usize, h: f64) {
        let f2 = Fmi2(self.api2);
        let golden2 = canonical_run(&f2, &f2.model(), steps, h);
        assert_eq!(golden.len(), golden2.len());
        for (k, (a, (name, b))) in golden.iter().zip(&golden2).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "FMI 3.0 and FMI 2.0 differ at Real {k} ({name}): {a} vs {b}"
            );
        }
    }

    unsafe fn instantiate(&self, name: &CStr, model: &Model) -> Handle {
        self.instantiate_with(name.as_ptr(), model.token.as_ptr(), false, 0)
    }

    unsafe fn instantiate_fuzzed(
        &self,
        u: &mut Unstructured,
        a: &InstantiateArgs,
    ) -> AResult<Handle> {
        let event_mode = u.int_in_range(0..=7u8)? == 0;
        let n_required = if u.int_in_range(0..=7u8)? == 0 { 1 } else { 0 };
        let or_null = |s: &std::ffi::CString, null: bool| {
            if null {
                std::ptr::null()
            } else {
                s.as_ptr()
            }
        };
        Ok(self.instantiate_with(
            or_null(&a.name, a.null_name),
            or_null(&a.token, a.null_token),
            event_mode,
            n_required,
        ))
    }

    unsafe fn initialise(&self, c: Handle) -> bool {
        let e = check3(
            (self.api.enter_init)(c, false, 0.0, 0.0, false, 0.0),
            "fmi3EnterInitializationMode",
        );
        let x = self.exit_init(c);
        e && x
    }

    unsafe fn setup_fuzzed(&self, u: &mut Unstructured, c: Handle) -> AResult<()> {
        let s = (self.api.enter_init)(
            c,
            u.arbitrary()?,
            real(u)?,
            real(u)?,
            u.arbitrary()?,
            real(u)?,
        );
        check3(s, "fmi3EnterInitializationMode");
        Ok(())
    }

    unsafe fn enter_init(&self, c: Handle) -> bool {
        check3(
            (self.api.enter_init)(c, false, 0.0, 0.0, false, 0.0),
            "fmi3EnterInitializationMode",
        )
    }

    unsafe fn set_debug_logging(&self, c: Handle, on: i32, names: &[*const c_char]) -> bool {
        check3(
            (self.api.set_debug_logging)(c, on != 0, names.len(), ptr(names)),
            "fmi3SetDebugLogging",
        )
    }

    unsafe fn get(&self, c: Handle, kind: Kind, vrs: &[u32], n: usize) -> bool {
        let (a, p, nvr) = (self.api, ptr(vrs), vrs.len());
        match kind {
            Kind::Real => {
                let mut out = vec![0.0; n];
                check3(
                    (a.get_float64)(c, p, nvr, out.as_mut_ptr(), n),
                    "fmi3GetFloat64",
                )
            }
            Kind::Integer => {
                let mut out = vec![0; n];
                check3(
                    (a.get_int32)(c, p, nvr, out.as_mut_ptr(), n),
                    "fmi3GetInt32",
                )
            }
            Kind::Boolean => {
                let mut out = vec![false; n];
                check3(
                    (a.get_boolean)(c, p, nvr, out.as_mut_ptr(), n),
                    "fmi3GetBoolean",
                )
            }
            Kind::String => {
                let mut out = vec![std::ptr::null(); n];
                let ok = check3(
                    (a.get_string)(c, p, nvr, out.as_mut_ptr(), n),
                    "fmi3GetString",
                );
                if ok {
                    check_strings(&out, "fmi3GetString");
                }
                ok
            }
        }
    }

    unsafe fn set(&self, c: Handle, vrs: &[u32], values: &Values) -> bool {
        let (a, p, nvr) = (self.api, ptr(vrs), vrs.len());
        match values {
            Values::Real(v) => check3(
                (a.set_float64)(c, p, nvr, v.as_ptr(), v.len()),
                "fmi3SetFloat64",
            ),
            Values::Integer(v) => check3(
                (a.set_int32)(c, p, nvr, v.as_ptr(), v.len()),
                "fmi3SetInt32",
            ),
            Values::Boolean(v) => {
                // any byte, as a C master could pass
                let bytes: Vec<u8> = v.iter().map(|b| *b as u8).collect();
                check3(
                    (a.set_boolean)(c, p, nvr, bytes.as_ptr(), bytes.len()),
                    "fmi3SetBoolean",
                )
            }
            Values::String(v) => check3(
                (a.set_string)(c, p, nvr, v.as_ptr(), v.len()),
                "fmi3SetString",
            ),
        }
    }

    unsafe fn time(&self, c: Handle) -> Option<f64> {
        let mut t = f64::NAN;
        let time = [::fmi3::TIME_VR];
        let s = (self.api.get_float64)(c, time.as_ptr(), 1, &mut t, 1);
        check3(s, "fmi3GetFloat64 (time)").then_some(t)
    }

    unsafe fn do_step(&self, c: Handle, t: f64, h: f64, flag: i32) -> bool {
        let (mut a, mut b, mut e, mut last) = (true, true, true, f64::NAN);
        let ok = check3(
            (self.api.do_step)(c, t, h, flag != 0, &mut a, &mut b, &mut e, &mut last),
            "fmi3DoStep",
        );
        if ok {
            assert!(
                !a && !b && !e,
                "fmi3DoStep asked for events, termination or an early return"
            );
            assert_eq!(
                last.to_bits(),
                (t + h).to_bits(),
                "lastSuccessfulTime {last}, t + h = {}",
                t + h
            );
        }
        ok
    }

    unsafe fn extra(
        &self,
        u: &mut Unstructured,
        which: u8,
        c: Handle,
        vrs: &mut VrsFn,
    ) -> AResult<()> {
        if which.is_multiple_of(2) {
            // functions of modes and interfaces this FMU does not have
            check3((self.api.enter_event_mode)(c), "fmi3EnterEventMode");
            check3((self.api.set_time)(c, real(u)?), "fmi3SetTime");
        } else {
            // a type no variable has
            let (v, n) = vrs(u, Kind::Real)?;
            let mut out = vec![0u64; n];
            check3(
                (self.api.get_uint64)(c, ptr(&v), v.len(), out.as_mut_ptr(), n),
                "fmi3GetUInt64",
            );
        }
        Ok(())
    }

    /// Every Float64 value but `time`, in the description's order, arrays element by element
    /// (`q` as `q[1]` .. `q[6]`, the FMI 2.0 names).
    unsafe fn outputs(&self, c: Handle, model: &Model) -> Vec<(String, f64)> {
        let vars: Vec<&Var> = model
            .vars
            .iter()
            .filter(|v| v.kind == Kind::Real && v.name != "time")
            .collect();
        let vrs: Vec<u32> = vars.iter().map(|v| v.vr).collect();
        let n: usize = vars.iter().map(|v| v.size).sum();
        let mut out = vec![0.0; n];
        assert!(
            check3(
                (self.api.get_float64)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n),
                "fmi3GetFloat64"
            ),
            "fmi3GetFloat64 of every Float64"
        );
        let names = vars.iter().flat_map(|v| {
            (0..v.size).map(move |k| {
                if v.size == 1 {
                    v.name.clone()
                } else {
                    format!("{}[{}]", v.name, k + 1)
                }
            })
        });
        names.zip(out).collect()
    }
}
