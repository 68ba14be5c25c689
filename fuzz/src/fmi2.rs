//! The FMI 2.0 front end of the engine ([`crate::engine`]): the function table of one FMU
//! library's exported `fmi2*` functions, its model description, and how the engine's calls
//! map onto them (`fmi2Status` checked as the C `int` it is, setupExperiment, the status and
//! derivative functions, lastSuccessfulTime as the FMU's time).

use crate::engine::{check_log, real, served_xml, status, string, VrsFn};
use crate::engine::{
    check_strings, ptr, AResult, Abi, Handle, InstantiateArgs, Kind, Model, Values, Var,
};
use crate::engine::{Call, CallFns, StateFns};
use fmi2::types::*;
use libfuzzer_sys::arbitrary::Unstructured;
use std::ffi::{c_char, c_void, CStr, CString};

/// fmi2Get<Type>: (component, value references, their number, values).
pub type Get<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status;
/// fmi2Set<Type>.
pub type Set<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const T) -> fmi2Status;
/// fmi2Get<Type>Status.
pub type GetStatus<T> = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;

/// The exported functions of one FMU library.
#[allow(clippy::type_complexity)]
pub struct Api {
    pub model_description: extern "C" fn() -> *const c_char,
    pub instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub set_debug_logging:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub setup_experiment: unsafe extern "C" fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status,
    pub enter_init: Call<fmi2Status>,
    pub get_real: Get<fmi2Real>,
    pub get_integer: Get<fmi2Integer>,
    pub get_boolean: Get<fmi2Boolean>,
    pub get_string: Get<fmi2String>,
    pub set_real: Set<fmi2Real>,
    pub set_integer: Set<fmi2Integer>,
    pub set_boolean: Set<fmi2Boolean>,
    pub set_string: Set<fmi2String>,
    pub calls: CallFns<fmi2Status>,
    pub states: StateFns<fmi2Status, fmi2Byte>,
    pub directional_derivative: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub set_input_derivatives: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *const fmi2Real,
    ) -> fmi2Status,
    pub get_output_derivatives: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    pub cancel_step: Call<fmi2Status>,
    pub get_status: GetStatus<fmi2Status>,
    pub get_real_status: GetStatus<fmi2Real>,
    pub get_integer_status: GetStatus<fmi2Integer>,
    pub get_boolean_status: GetStatus<fmi2Boolean>,
    pub get_string_status: GetStatus<fmi2String>,
}

/// The [`Api`] of the FMU crate `$m` (linked as an rlib).
#[macro_export]
macro_rules! api {
    ($m:ident) => {
        $crate::fmi2::Api {
            model_description: $m::fmi2_layer_model_description,
            instantiate: $m::fmi2Instantiate,
            set_debug_logging: $m::fmi2SetDebugLogging,
            setup_experiment: $m::fmi2SetupExperiment,
            enter_init: $m::fmi2EnterInitializationMode,
            get_real: $m::fmi2GetReal,
            get_integer: $m::fmi2GetInteger,
            get_boolean: $m::fmi2GetBoolean,
            get_string: $m::fmi2GetString,
            set_real: $m::fmi2SetReal,
            set_integer: $m::fmi2SetInteger,
            set_boolean: $m::fmi2SetBoolean,
            set_string: $m::fmi2SetString,
            calls: $crate::call_fns!(
                $m,
                fmi2ExitInitializationMode,
                fmi2Terminate,
                fmi2Reset,
                fmi2FreeInstance
            ),
            states: $crate::state_fns!(
                $m,
                fmi2GetFMUstate,
                fmi2SetFMUstate,
                fmi2FreeFMUstate,
                fmi2SerializedFMUstateSize,
                fmi2SerializeFMUstate,
                fmi2DeSerializeFMUstate
            ),
            directional_derivative: $m::fmi2GetDirectionalDerivative,
            set_input_derivatives: $m::fmi2SetRealInputDerivatives,
            get_output_derivatives: $m::fmi2GetRealOutputDerivatives,
            do_step: $m::fmi2DoStep,
            cancel_step: $m::fmi2CancelStep,
            get_status: $m::fmi2GetStatus,
            get_real_status: $m::fmi2GetRealStatus,
            get_integer_status: $m::fmi2GetIntegerStatus,
            get_boolean_status: $m::fmi2GetBooleanStatus,
            get_string_status: $m::fmi2GetStringStatus,
        }
    };
}

/// Logger as a master has it. C's logger is variadic; the layer passes no variadic arguments
/// and on x86-64 System V such a call passes the fixed ones exactly like a plain call.
unsafe extern "C" fn logger(
    _env: *mut c_void,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    fmt: fmi2String,
) {
    check_log(status as i32, 6, &[name, category, fmt]);
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}
unsafe extern "C" fn alloc_cb(n: usize, size: usize) -> *mut c_void {
    calloc(n, size)
}
unsafe extern "C" fn free_cb(p: *mut c_void) {
    free(p)
}

/// The callbacks of a master: the checking logger, calloc/free.
pub fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see `logger`.
        logger: unsafe {
            std::mem::transmute::<*const (), fmi2CallbackLogger>(logger as *const ())
        },
        allocateMemory: Some(alloc_cb),
        freeMemory: Some(free_cb),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// The callbacks every instance gets (alive for the process).
static CALLBACKS: std::sync::LazyLock<CallbacksCell> =
    std::sync::LazyLock::new(|| CallbacksCell(callbacks()));

/// The callbacks as a static (their environment pointer is NULL and never written).
pub struct CallbacksCell(pub fmi2CallbackFunctions);
// SAFETY: read-only after construction; the pointers are functions and NULL.
unsafe impl Sync for CallbacksCell {}
unsafe impl Send for CallbacksCell {}

/// The status as returned, checked to be one of the 6 of the standard; whether it is OK.
pub fn check(s: fmi2Status, what: &str) -> bool {
    status(s, 6, "fmi2Status", what)
}

/// What the engine needs of an FMI 2.0 model description.
fn parse(xml: &str) -> Model {
    {
        let attr = crate::engine::attr;
        let guid = attr(xml, "guid").unwrap_or_default();
        let mut vars = vec![];
        let mut rest = xml;
        while let Some(p) = rest.find("<ScalarVariable ") {
            rest = &rest[p..];
            let end = rest.find('>').unwrap_or(rest.len());
            let tag = &rest[..end];
            let body = &rest[end..];
            let kind = [
                ("<Real", Kind::Real),
                ("<Integer", Kind::Integer),
                ("<Enumeration", Kind::Integer),
                ("<Boolean", Kind::Boolean),
                ("<String", Kind::String),
            ]
            .iter()
            .filter_map(|(t, k)| body.find(t).map(|i| (i, *k)))
            .min_by_key(|(i, _)| *i)
            .map(|(_, k)| k)
            .unwrap_or(Kind::Real);
            vars.push(Var {
                name: attr(tag, "name").unwrap_or_default().to_string(),
                vr: attr(tag, "valueReference")
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(u32::MAX),
                kind,
                size: 1,
            });
            rest = &rest[end..];
        }
        assert!(
            !vars.is_empty(),
            "no ScalarVariable in the model description"
        );
        Model {
            token: CString::new(guid).unwrap_or_default(),
            vars,
        }
    }
}

impl Api {
    /// The model description the library serves (`fmi2_layer_model_description`).
    pub fn model(&self) -> Model {
        parse(&served_xml(self.model_description))
    }

    /// A valid instantiation (NULL if the library refuses it).
    ///
    /// # Safety
    /// The table's functions are the library's.
    pub unsafe fn instantiate_valid(&self, name: &CStr, model: &Model) -> fmi2Component {
        (self.instantiate)(
            name.as_ptr(),
            fmi2Type::CO_SIMULATION,
            model.token.as_ptr(),
            std::ptr::null(),
            &CALLBACKS.0,
            0,
            0,
        )
    }

    /// Keeps one initialised instance alive for the whole process (the plant's coupling tables
    /// are shared between live instances: later instantiations then skip loading ~30 MB).
    pub fn keep_alive(&'static self) {
        static KEEP: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
        KEEP.get_or_init(|| unsafe {
            let c = self.instantiate_valid(c"keep-alive", &self.model());
            assert!(!c.is_null(), "a valid fmi2Instantiate failed");
            assert!(
                Fmi2(self).initialise(c),
                "the default initialisation failed"
            );
            c as usize
        });
    }

    /// An FMI 2.0 component of this library that lives for the process (the FMI 3.0 front
    /// end's alien handle).
    pub fn foreign(&'static self) -> Handle {
        static FOREIGN: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
        *FOREIGN
            .get_or_init(|| unsafe { self.instantiate_valid(c"foreign", &self.model()) as usize })
            as Handle
    }
}

/// The FMI 2.0 ABI of one library, as the engine drives it.
pub struct Fmi2(pub &'static Api);

/// Something that is no component: the address of the callbacks.
fn alien() -> Handle {
    &CALLBACKS.0 as *const _ as Handle
}

impl Abi for Fmi2 {
    const VERSION: &'static str = "fmi2";
    const N_VALUES: bool = false;
    type Status = fmi2Status;
    const STATUSES: (i32, &'static str) = (6, "fmi2Status");
    type Byte = fmi2Byte;

    fn calls(&self) -> &CallFns<fmi2Status> {
        &self.0.calls
    }

    fn states(&self) -> &StateFns<fmi2Status, fmi2Byte> {
        &self.0.states
    }

    fn model(&self) -> Model {
        self.0.model()
    }

    fn alien(&self) -> Handle {
        alien()
    }

    fn keep_alive(&self) {
        self.0.keep_alive();
    }

    fn cross_check(&self, _golden: &[f64], _steps: usize, _h: f64) {}

    unsafe fn instantiate(&self, name: &CStr, model: &Model) -> Handle {
        self.0.instantiate_valid(name, model)
    }

    unsafe fn instantiate_fuzzed(
        &self,
        u: &mut Unstructured,
        a: &InstantiateArgs,
    ) -> AResult<Handle> {
        let res: CString = match u.int_in_range(0..=5u8)? {
            0 => string(u)?,
            1 => c"file:///nonexistent/resources".into(),
            2 => c"http://example.invalid/resources".into(),
            3 => c"file:%zz".into(),
            4 => c"file:///tmp".into(),
            _ => CString::default(),
        };
        let res_ptr = if u.arbitrary()? {
            std::ptr::null()
        } else {
            res.as_ptr()
        };
        let cb_ptr: *const fmi2CallbackFunctions = if u.int_in_range(0..=7u8)? == 0 {
            std::ptr::null()
        } else {
            &CALLBACKS.0
        };
        let ty = if u.int_in_range(0..=7u8)? == 0 {
            fmi2Type(u.arbitrary()?)
        } else {
            fmi2Type::CO_SIMULATION
        };
        let or_null = |s: &CString, null: bool| if null { std::ptr::null() } else { s.as_ptr() };
        Ok((self.0.instantiate)(
            or_null(&a.name, a.null_name),
            ty,
            or_null(&a.token, a.null_token),
            res_ptr,
            cb_ptr,
            u.int_in_range(-1..=2)?,
            u.int_in_range(-1..=2)?,
        ))
    }

    unsafe fn initialise(&self, c: Handle) -> bool {
        let a = self.0;
        // all three, whatever the first returns (as a master that does not check would)
        let s = check(
            (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2SetupExperiment",
        );
        let e = check((a.enter_init)(c), "fmi2EnterInitializationMode");
        let x = self.exit_init(c);
        s && e && x
    }

    unsafe fn setup_fuzzed(&self, u: &mut Unstructured, c: Handle) -> AResult<()> {
        let s = (self.0.setup_experiment)(
            c,
            u.arbitrary::<bool>()? as i32,
            real(u)?,
            if u.arbitrary()? { 0.0 } else { real(u)? },
            u.int_in_range(-1..=2)?,
            real(u)?,
        );
        check(s, "fmi2SetupExperiment");
        Ok(())
    }

    unsafe fn enter_init(&self, c: Handle) -> bool {
        check((self.0.enter_init)(c), "fmi2EnterInitializationMode")
    }

    unsafe fn set_debug_logging(&self, c: Handle, on: i32, names: &[*const c_char]) -> bool {
        check(
            (self.0.set_debug_logging)(c, on, names.len(), ptr(names)),
            "fmi2SetDebugLogging",
        )
    }

    unsafe fn get(&self, c: Handle, kind: Kind, vrs: &[u32], n: usize) -> bool {
        debug_assert_eq!(n, vrs.len());
        let (a, p) = (self.0, ptr(vrs));
        match kind {
            Kind::Real => {
                let mut v = vec![0.0; n];
                check((a.get_real)(c, p, n, v.as_mut_ptr()), "fmi2GetReal")
            }
            Kind::Integer => {
                let mut v = vec![0; n];
                check((a.get_integer)(c, p, n, v.as_mut_ptr()), "fmi2GetInteger")
            }
            Kind::Boolean => {
                let mut v = vec![0; n];
                check((a.get_boolean)(c, p, n, v.as_mut_ptr()), "fmi2GetBoolean")
            }
            Kind::String => {
                let mut v = vec![std::ptr::null(); n];
                let ok = check((a.get_string)(c, p, n, v.as_mut_ptr()), "fmi2GetString");
                if ok {
                    check_strings(&v, "fmi2GetString");
                }
                ok
            }
        }
    }

    unsafe fn set(&self, c: Handle, vrs: &[u32], values: &Values) -> bool {
        let (a, p, n) = (self.0, ptr(vrs), vrs.len());
        match values {
            Values::Real(v) => check((a.set_real)(c, p, n, v.as_ptr()), "fmi2SetReal"),
            Values::Integer(v) => check((a.set_integer)(c, p, n, v.as_ptr()), "fmi2SetInteger"),
            Values::Boolean(v) => check((a.set_boolean)(c, p, n, v.as_ptr()), "fmi2SetBoolean"),
            Values::String(v) => check((a.set_string)(c, p, n, v.as_ptr()), "fmi2SetString"),
        }
    }

    unsafe fn time(&self, c: Handle) -> Option<f64> {
        let mut t = f64::NAN;
        let s = (self.0.get_real_status)(c, fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut t);
        check(s, "fmi2GetRealStatus").then_some(t)
    }

    unsafe fn do_step(&self, c: Handle, t: f64, h: f64, flag: i32) -> bool {
        check((self.0.do_step)(c, t, h, flag), "fmi2DoStep")
    }

    unsafe fn extra(
        &self,
        u: &mut Unstructured,
        which: u8,
        c: Handle,
        vrs: &mut VrsFn,
    ) -> AResult<()> {
        let a = self.0;
        match which {
            0 => {
                check((a.cancel_step)(c), "fmi2CancelStep");
            }
            1 => self.status(u, c)?,
            2 => {
                let (x, _) = vrs(u, Kind::Real)?;
                let (y, _) = vrs(u, Kind::Real)?;
                let dv = vec![1.0; y.len()];
                let mut out = vec![0.0; x.len()];
                let s = (a.directional_derivative)(
                    c,
                    ptr(&x),
                    x.len(),
                    ptr(&y),
                    y.len(),
                    ptr(&dv),
                    out.as_mut_ptr(),
                );
                check(s, "fmi2GetDirectionalDerivative");
            }
            _ => {
                let (x, _) = vrs(u, Kind::Real)?;
                let order: Vec<i32> = x
                    .iter()
                    .map(|_| u.int_in_range(-1..=3).unwrap_or(1))
                    .collect();
                let val: Vec<f64> = x.iter().map(|_| real(u).unwrap_or(0.0)).collect();
                check(
                    (a.set_input_derivatives)(c, x.as_ptr(), x.len(), order.as_ptr(), val.as_ptr()),
                    "fmi2SetRealInputDerivatives",
                );
                let mut out = vec![0.0; x.len()];
                check(
                    (a.get_output_derivatives)(
                        c,
                        x.as_ptr(),
                        x.len(),
                        order.as_ptr(),
                        out.as_mut_ptr(),
                    ),
                    "fmi2GetRealOutputDerivatives",
                );
            }
        }
        Ok(())
    }

    unsafe fn outputs(&self, c: Handle, model: &Model) -> Vec<(String, f64)> {
        let reals: Vec<&Var> = model.vars.iter().filter(|v| v.kind == Kind::Real).collect();
        let vrs: Vec<u32> = reals.iter().map(|v| v.vr).collect();
        let mut out = vec![0.0; vrs.len()];
        assert!(
            check(
                (self.0.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                "fmi2GetReal"
            ),
            "fmi2GetReal of every Real"
        );
        reals.iter().map(|v| v.name.clone()).zip(out).collect()
    }
}

impl Fmi2 {
    unsafe fn status(&self, u: &mut Unstructured, c: Handle) -> AResult<()> {
        let a = self.0;
        let kind = fmi2StatusKind(if u.int_in_range(0..=7u8)? == 0 {
            u.arbitrary()?
        } else {
            u.int_in_range(0..=3)?
        });
        match u.int_in_range(0..=4u8)? {
            0 => {
                let mut v = fmi2Status::fmi2OK;
                if check((a.get_status)(c, kind, &mut v), "fmi2GetStatus") {
                    check(v, "fmi2GetStatus value");
                }
            }
            1 => {
                let mut v = 0.0;
                check((a.get_real_status)(c, kind, &mut v), "fmi2GetRealStatus");
            }
            2 => {
                let mut v = 0;
                check(
                    (a.get_integer_status)(c, kind, &mut v),
                    "fmi2GetIntegerStatus",
                );
            }
            3 => {
                let mut v = 0;
                check(
                    (a.get_boolean_status)(c, kind, &mut v),
                    "fmi2GetBooleanStatus",
                );
            }
            _ => {
                let mut v = std::ptr::null();
                let ok = check(
                    (a.get_string_status)(c, kind, &mut v),
                    "fmi2GetStringStatus",
                );
                if ok && !v.is_null() {
                    std::hint::black_box(CStr::from_ptr(v).to_bytes().len());
                }
            }
        }
        Ok(())
    }
}
