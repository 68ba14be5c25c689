//! Drives an FMU's exported FMI 2.0 C functions with call sequences decoded from fuzzer bytes.
//! No equation of the paper here: this checks the `fmi2` layer's robustness against
//! bad values and bad call order (FMI 2.0 standard §2.1.3 state machine, §2.1.8 FMU states),
//! not memory unsafety that a caller would cause: every pointer passed is valid for the length
//! it is passed with (non-null arrays of `nvr` elements, NUL-terminated strings), as the
//! standard lets the FMU assume. Component and FMU-state *handles* may be NULL, freed or of
//! another instance: the layer promises to refuse those.
//!
//! Each FMU crate exports the same C symbol names, so every target is its own binary and
//! reaches its FMU through an [`Api`] table built by [`api!`].
//!
//! Oracles: every call returns one of the six `fmi2Status` values (a `repr(C)` enum read back
//! as its integer, so an out-of-range value is caught, not undefined behaviour); the process
//! does not abort (libfuzzer-sys turns any panic, even one the layer catches and reports as
//! `fmi2Fatal`, into a crash: the layer is meant to refuse with errors, never to panic); after
//! any sequence a fresh instance runs a canonical sequence and must reproduce, bit for bit,
//! the outputs it gave before any fuzzing, plus the model's own check (Dahlquist's exact
//! solution, the plant's free fall under gravity).

pub mod fmi3;

use fmi2::types::*;
use libfuzzer_sys::arbitrary::{Result as AResult, Unstructured};
use std::ffi::{c_char, c_void, CStr, CString};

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
    pub free_instance: unsafe extern "C" fn(fmi2Component),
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
    pub enter_init: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub exit_init: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub terminate: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub reset: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_real: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub get_integer: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Integer,
    ) -> fmi2Status,
    pub get_boolean: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Boolean,
    ) -> fmi2Status,
    pub get_string: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2String,
    ) -> fmi2Status,
    pub set_real: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
    ) -> fmi2Status,
    pub set_integer: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
    ) -> fmi2Status,
    pub set_boolean: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Boolean,
    ) -> fmi2Status,
    pub set_string: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2String,
    ) -> fmi2Status,
    pub get_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub state_size: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub deserialize: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2Byte,
        usize,
        *mut fmi2FMUstate,
    ) -> fmi2Status,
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
    pub cancel_step: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status,
    pub get_real_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status,
    pub get_integer_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status,
    pub get_boolean_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status,
    pub get_string_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status,
}

/// The [`Api`] of the FMU crate `$m` (linked as an rlib).
#[macro_export]
macro_rules! api {
    ($m:ident) => {
        $crate::Api {
            model_description: $m::fmi2_layer_model_description,
            instantiate: $m::fmi2Instantiate,
            free_instance: $m::fmi2FreeInstance,
            set_debug_logging: $m::fmi2SetDebugLogging,
            setup_experiment: $m::fmi2SetupExperiment,
            enter_init: $m::fmi2EnterInitializationMode,
            exit_init: $m::fmi2ExitInitializationMode,
            terminate: $m::fmi2Terminate,
            reset: $m::fmi2Reset,
            get_real: $m::fmi2GetReal,
            get_integer: $m::fmi2GetInteger,
            get_boolean: $m::fmi2GetBoolean,
            get_string: $m::fmi2GetString,
            set_real: $m::fmi2SetReal,
            set_integer: $m::fmi2SetInteger,
            set_boolean: $m::fmi2SetBoolean,
            set_string: $m::fmi2SetString,
            get_state: $m::fmi2GetFMUstate,
            set_state: $m::fmi2SetFMUstate,
            free_state: $m::fmi2FreeFMUstate,
            state_size: $m::fmi2SerializedFMUstateSize,
            serialize: $m::fmi2SerializeFMUstate,
            deserialize: $m::fmi2DeSerializeFMUstate,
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// One ScalarVariable of the model description.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub kind: Kind,
    pub causality: String,
    pub variability: String,
}

/// What the driver needs from the model description.
#[derive(Clone, Debug)]
pub struct Model {
    pub guid: CString,
    pub vars: Vec<Var>,
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(&tag[start..end])
}

impl Model {
    /// From the XML that the library itself serves (`fmi2_layer_model_description`).
    pub fn of(api: &Api) -> Model {
        // SAFETY: the layer returns a NUL-terminated string alive for the process.
        let xml = unsafe { CStr::from_ptr((api.model_description)()) }
            .to_string_lossy()
            .into_owned();
        let guid = attr(&xml, "guid").unwrap_or_default();
        let mut vars = vec![];
        let mut rest = xml.as_str();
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
                causality: attr(tag, "causality").unwrap_or("local").to_string(),
                variability: attr(tag, "variability").unwrap_or("continuous").to_string(),
            });
            rest = &rest[end..];
        }
        assert!(
            !vars.is_empty(),
            "no ScalarVariable in the model description"
        );
        Model {
            guid: CString::new(guid).unwrap_or_default(),
            vars,
        }
    }

    pub fn var(&self, name: &str) -> Option<&Var> {
        self.vars.iter().find(|v| v.name == name)
    }
}

/// What a target may not let the fuzzer do, because it would be slow rather than wrong.
pub struct Policy {
    /// Variables whose value is only set from `safe_reals` (e.g. the plant's damping ratio:
    /// it is part of the coupling-table key, any new value means a ~90 s table build).
    pub restricted_reals: &'static [(&'static str, &'static [f64])],
    /// File-name parameters: set only to these (a fuzzed path could name /dev/zero).
    pub file_params: &'static [&'static str],
}

/// Logger as a master has it. C's logger is variadic; the layer passes no variadic arguments
/// and on x86-64 System V such a call passes the fixed ones exactly like a plain call. Reads
/// every string, so a dangling one would show under the fuzzer.
unsafe extern "C" fn logger(
    _env: *mut c_void,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    fmt: fmi2String,
) {
    let s = status as i32;
    assert!((0..=5).contains(&s), "logger called with status {s}");
    for p in [name, category, fmt] {
        assert!(!p.is_null(), "logger called with a NULL string");
        std::hint::black_box(CStr::from_ptr(p).to_bytes().len());
    }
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

/// The status as returned, checked to be one of the six of the standard.
pub fn check(s: fmi2Status, what: &str) -> fmi2Status {
    // SAFETY: fmi2Status is repr(C) (an int); read it as the integer the C caller sees.
    let raw: i32 = unsafe { std::mem::transmute::<fmi2Status, i32>(s) };
    assert!((0..=5).contains(&raw), "{what} returned fmi2Status {raw}");
    s
}

const OK: fmi2Status = fmi2Status::fmi2OK;

/// An instantiated component with what the driver knows about it.
struct Comp {
    c: fmi2Component,
    states: Vec<fmi2FMUstate>,
    /// The process-wide base instance (see [`Driver::base_prologue`]): not freed at the end.
    persistent: bool,
}

/// The base instance and its FMU state right after initialisation, as addresses.
static BASE: std::sync::Mutex<Option<(usize, usize)>> = std::sync::Mutex::new(None);

/// A fuzzed real: mostly special values, else any bit pattern.
pub(crate) fn real(u: &mut Unstructured) -> AResult<f64> {
    const SPECIAL: [f64; 14] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        1e-4,
        0.5,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        1e300,
        5e-324,
    ];
    Ok(match u.int_in_range(0..=3u8)? {
        0 | 1 => SPECIAL[u.choose_index(SPECIAL.len())?],
        2 => f64::from_bits(u.arbitrary()?),
        _ => u.int_in_range(-1000i32..=1000)? as f64 * 1e-3,
    })
}

pub(crate) fn string(u: &mut Unstructured) -> AResult<CString> {
    let len = u.int_in_range(0..=u.len().min(1200) as u32)? as usize;
    let bytes: Vec<u8> = u
        .bytes(len)?
        .iter()
        .map(|b| if *b == 0 { b'x' } else { *b })
        .collect();
    Ok(CString::new(bytes).unwrap_or_default())
}

/// Values for file-name parameters: empty, missing, a directory, and files that initialisation
/// must refuse (written once per process into a temporary directory).
pub(crate) fn test_files() -> &'static [CString] {
    static FILES: std::sync::OnceLock<Vec<CString>> = std::sync::OnceLock::new();
    FILES.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("dlpm-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let mut files = vec![CString::default(), c"/nonexistent/dlpm-fuzz.json".into()];
        for (name, text) in [
            ("bad.json", "{"),
            ("array.json", "[1, 2]"),
            ("unknown.toml", "no_such_key = 3\n"),
            ("wrongtype.json", "{\"seed\": \"one\"}"),
        ] {
            let p = dir.join(name);
            if std::fs::write(&p, text).is_ok() {
                files.push(CString::new(p.display().to_string()).unwrap_or_default());
            }
        }
        files.push(CString::new(dir.display().to_string()).unwrap_or_default());
        files
    })
}

pub struct Driver<'a> {
    api: &'a Api,
    model: &'a Model,
    policy: &'a Policy,
    cb: fmi2CallbackFunctions,
    comps: Vec<Comp>,
    freed: Vec<fmi2Component>,
    /// Serialised FMU states seen so far (real ones, to be corrupted).
    blobs: Vec<Vec<u8>>,
    /// Keeps the strings passed to the FMU alive until the end of the input.
    strings: Vec<CString>,
    files: Vec<CString>,
}

impl<'a> Driver<'a> {
    pub fn new(api: &'a Api, model: &'a Model, policy: &'a Policy) -> Self {
        let files = test_files().to_vec();
        Driver {
            api,
            model,
            policy,
            cb: callbacks(),
            comps: vec![],
            freed: vec![],
            blobs: vec![],
            strings: vec![],
            files,
        }
    }

    fn instantiate_valid(&mut self) -> Option<usize> {
        let c = unsafe {
            (self.api.instantiate)(
                c"fuzz".as_ptr(),
                fmi2Type::CO_SIMULATION,
                self.model.guid.as_ptr(),
                std::ptr::null(),
                &self.cb,
                0,
                0,
            )
        };
        if c.is_null() {
            return None;
        }
        self.comps.push(Comp {
            c,
            states: vec![],
            persistent: false,
        });
        Some(self.comps.len() - 1)
    }

    /// A component handle: mostly a live one, sometimes NULL, freed or foreign.
    fn component(&self, u: &mut Unstructured) -> AResult<fmi2Component> {
        Ok(match u.int_in_range(0..=15u8)? {
            0 => std::ptr::null_mut(),
            1 if !self.freed.is_empty() => self.freed[u.choose_index(self.freed.len())?],
            2 => &self.cb as *const _ as fmi2Component,
            _ if !self.comps.is_empty() => {
                if u.int_in_range(0..=3u8)? == 0 {
                    self.comps[u.choose_index(self.comps.len())?].c
                } else {
                    self.comps[self.comps.len() - 1].c
                }
            }
            _ => std::ptr::null_mut(),
        })
    }

    fn comp_index(&self, c: fmi2Component) -> Option<usize> {
        self.comps.iter().position(|k| k.c == c)
    }

    /// Value references: of the requested kind mostly, else of another kind or unknown.
    fn vrs(&self, u: &mut Unstructured, kind: Kind) -> AResult<Vec<u32>> {
        let n = match u.int_in_range(0..=9u8)? {
            0 => 0,
            1 => u.int_in_range(100..=2000usize)?,
            _ => u.int_in_range(1..=8usize)?,
        };
        let of_kind: Vec<&Var> = self.model.vars.iter().filter(|v| v.kind == kind).collect();
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let vr = match u.int_in_range(0..=11u8)? {
                0 => [u32::MAX, self.model.vars.len() as u32, 1_000_000][u.choose_index(3)?],
                1 => self.model.vars[u.choose_index(self.model.vars.len())?].vr,
                2 => u.arbitrary()?,
                _ if !of_kind.is_empty() => of_kind[u.choose_index(of_kind.len())?].vr,
                _ => u.arbitrary()?,
            };
            out.push(vr);
        }
        Ok(out)
    }

    fn var_of(&self, vr: u32) -> Option<&Var> {
        self.model.vars.iter().find(|v| v.vr == vr)
    }

    /// Pointer for an array of `n` elements (NULL is allowed for an empty array).
    fn ptr<T>(v: &[T], null_if_empty: bool) -> *const T {
        if v.is_empty() && null_if_empty {
            std::ptr::null()
        } else {
            v.as_ptr()
        }
    }

    /// The FMU's time as it reports it (lastSuccessfulTime), if it does.
    fn time_of(&self, c: fmi2Component) -> Option<f64> {
        let mut t = f64::NAN;
        let s =
            unsafe { (self.api.get_real_status)(c, fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut t) };
        (check(s, "fmi2GetRealStatus") == OK).then_some(t)
    }

    /// A valid instantiate, setup, initialisation (what most inputs start with).
    pub fn prologue(&mut self) {
        if let Some(k) = self.instantiate_valid() {
            let c = self.comps[k].c;
            unsafe {
                check(
                    (self.api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
                    "fmi2SetupExperiment",
                );
                check((self.api.enter_init)(c), "fmi2EnterInitializationMode");
                check((self.api.exit_init)(c), "fmi2ExitInitializationMode");
            }
        }
    }

    /// Like [`Driver::prologue`] for models whose initialisation is expensive (the plant's:
    /// the plate model's eigenproblem, seconds when instrumented): one base instance lives
    /// across inputs and each input starts from it restored (fmi2SetFMUstate) to its state
    /// right after initialisation. The snapshot holds the state machine's state, the time and
    /// every variable, so this is the state a fresh initialisation gives. Only when an input
    /// has freed or reset the base is it built again.
    pub fn base_prologue(&mut self) {
        let api = self.api;
        let mut g = BASE.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((c, s0)) = *g {
            let c = c as fmi2Component;
            let s = unsafe { (api.set_state)(c, s0 as fmi2FMUstate) };
            if check(s, "fmi2SetFMUstate (base)") == OK {
                self.comps.push(Comp {
                    c,
                    states: vec![],
                    persistent: true,
                });
                return;
            }
            // Freed by an input (then this is a no-op) or not restorable: start again.
            unsafe { (api.free_instance)(c) };
            *g = None;
        }
        let Some(k) = self.instantiate_valid() else {
            return;
        };
        let c = self.comps[k].c;
        let mut s0: fmi2FMUstate = std::ptr::null_mut();
        unsafe {
            assert_eq!(
                check((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), "setup"),
                OK
            );
            assert_eq!(check((api.enter_init)(c), "enter"), OK);
            assert_eq!(
                check((api.exit_init)(c), "exit"),
                OK,
                "the default initialisation failed"
            );
            assert_eq!(
                check((api.get_state)(c, &mut s0), "fmi2GetFMUstate (base)"),
                OK
            );
        }
        self.comps[k].persistent = true;
        *g = Some((c as usize, s0 as usize));
    }

    /// Decodes and runs calls until the bytes run out.
    pub fn run(&mut self, u: &mut Unstructured) -> AResult<()> {
        let mut n = 0;
        while !u.is_empty() && n < 64 {
            n += 1;
            self.op(u)?;
        }
        Ok(())
    }

    fn op(&mut self, u: &mut Unstructured) -> AResult<()> {
        let api = self.api;
        // Weighted towards stepping and value exchange after a successful initialisation.
        let op = u.int_in_range(0..=39u8)?;
        unsafe {
            match op {
                0 => self.op_instantiate(u)?,
                1 => {
                    let c = self.component(u)?;
                    (api.free_instance)(c);
                    if let Some(k) = self.comp_index(c) {
                        self.comps.remove(k);
                        self.freed.push(c);
                    }
                }
                2 => {
                    let c = self.component(u)?;
                    let s = (api.setup_experiment)(
                        c,
                        u.arbitrary::<bool>()? as i32,
                        real(u)?,
                        if u.arbitrary()? { 0.0 } else { real(u)? },
                        u.int_in_range(-1..=2)?,
                        real(u)?,
                    );
                    check(s, "fmi2SetupExperiment");
                }
                3 => {
                    let c = self.component(u)?;
                    check((api.enter_init)(c), "fmi2EnterInitializationMode");
                }
                4 => {
                    let c = self.component(u)?;
                    check((api.exit_init)(c), "fmi2ExitInitializationMode");
                }
                5 => {
                    let c = self.component(u)?;
                    check((api.terminate)(c), "fmi2Terminate");
                }
                6 => {
                    let c = self.component(u)?;
                    check((api.reset)(c), "fmi2Reset");
                }
                7..=8 => self.op_get(u)?,
                9..=13 => self.op_set(u)?,
                14..=25 => self.op_step(u)?,
                26 => self.op_get_state(u)?,
                27 => {
                    let c = self.component(u)?;
                    let st = self.some_state(u, c)?;
                    check((api.set_state)(c, st), "fmi2SetFMUstate");
                }
                28 => {
                    let c = self.component(u)?;
                    let mut st = self.some_state(u, c)?;
                    let null_arg = u.int_in_range(0..=15u8)? == 0;
                    let p = if null_arg {
                        std::ptr::null_mut()
                    } else {
                        &mut st as *mut _
                    };
                    let s = check((api.free_state)(c, p), "fmi2FreeFMUstate");
                    if s == OK && !null_arg {
                        assert!(
                            st.is_null(),
                            "fmi2FreeFMUstate returned OK but left *FMUstate set"
                        );
                    }
                }
                29..=30 => self.op_serialize(u)?,
                31..=32 => self.op_deserialize(u)?,
                33 => {
                    let c = self.component(u)?;
                    check((api.cancel_step)(c), "fmi2CancelStep");
                }
                34 => self.op_status(u)?,
                35 => {
                    let c = self.component(u)?;
                    let names: Vec<CString> = (0..u.int_in_range(0..=3u8)?)
                        .map(|_| {
                            if u.arbitrary().unwrap_or(false) {
                                c"logStatusError".into()
                            } else {
                                string(u).unwrap_or_default()
                            }
                        })
                        .collect();
                    let ptrs: Vec<fmi2String> = names.iter().map(|s| s.as_ptr()).collect();
                    let s = (api.set_debug_logging)(
                        c,
                        u.int_in_range(-1..=2)?,
                        ptrs.len(),
                        Self::ptr(&ptrs, true),
                    );
                    check(s, "fmi2SetDebugLogging");
                }
                36 => {
                    let c = self.component(u)?;
                    let a = self.vrs(u, Kind::Real)?;
                    let b = self.vrs(u, Kind::Real)?;
                    let dv = vec![1.0; b.len()];
                    let mut out = vec![0.0; a.len()];
                    let s = (api.directional_derivative)(
                        c,
                        Self::ptr(&a, true),
                        a.len(),
                        Self::ptr(&b, true),
                        b.len(),
                        Self::ptr(&dv, true),
                        out.as_mut_ptr(),
                    );
                    check(s, "fmi2GetDirectionalDerivative");
                }
                37 => {
                    let c = self.component(u)?;
                    let a = self.vrs(u, Kind::Real)?;
                    let order: Vec<i32> = a
                        .iter()
                        .map(|_| u.int_in_range(-1..=3).unwrap_or(1))
                        .collect();
                    let val: Vec<f64> = a.iter().map(|_| real(u).unwrap_or(0.0)).collect();
                    check(
                        (api.set_input_derivatives)(
                            c,
                            a.as_ptr(),
                            a.len(),
                            order.as_ptr(),
                            val.as_ptr(),
                        ),
                        "fmi2SetRealInputDerivatives",
                    );
                    let mut out = vec![0.0; a.len()];
                    check(
                        (api.get_output_derivatives)(
                            c,
                            a.as_ptr(),
                            a.len(),
                            order.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        "fmi2GetRealOutputDerivatives",
                    );
                }
                _ => self.op_get(u)?,
            }
        }
        Ok(())
    }

    unsafe fn op_instantiate(&mut self, u: &mut Unstructured) -> AResult<()> {
        if self.comps.len() >= 3 {
            return Ok(());
        }
        let name: CString = match u.int_in_range(0..=3u8)? {
            0 => CString::default(),
            1 => string(u)?,
            _ => c"fuzz".into(),
        };
        let name_ptr = if u.int_in_range(0..=15u8)? == 0 {
            std::ptr::null()
        } else {
            name.as_ptr()
        };
        let guid: CString = match u.int_in_range(0..=5u8)? {
            0 => string(u)?,
            1 => {
                let mut g = self.model.guid.as_bytes().to_vec();
                if let Some(b) = g.last_mut() {
                    *b ^= 1;
                }
                CString::new(g).unwrap_or_default()
            }
            _ => self.model.guid.clone(),
        };
        let guid_ptr = if u.int_in_range(0..=15u8)? == 0 {
            std::ptr::null()
        } else {
            guid.as_ptr()
        };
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
            &self.cb
        };
        let ty = if u.int_in_range(0..=7u8)? == 0 {
            fmi2Type(u.arbitrary()?)
        } else {
            fmi2Type::CO_SIMULATION
        };
        let c = (self.api.instantiate)(
            name_ptr,
            ty,
            guid_ptr,
            res_ptr,
            cb_ptr,
            u.int_in_range(-1..=2)?,
            u.int_in_range(-1..=2)?,
        );
        if !c.is_null() {
            self.comps.push(Comp {
                c,
                states: vec![],
                persistent: false,
            });
            self.freed.retain(|f| *f != c);
        }
        Ok(())
    }

    unsafe fn op_get(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let kind = [Kind::Real, Kind::Integer, Kind::Boolean, Kind::String][u.choose_index(4)?];
        let vrs = self.vrs(u, kind)?;
        let p = Self::ptr(&vrs, true);
        let n = vrs.len();
        let s = match kind {
            Kind::Real => {
                let mut v = vec![0.0; n];
                (self.api.get_real)(c, p, n, v.as_mut_ptr())
            }
            Kind::Integer => {
                let mut v = vec![0; n];
                (self.api.get_integer)(c, p, n, v.as_mut_ptr())
            }
            Kind::Boolean => {
                let mut v = vec![0; n];
                (self.api.get_boolean)(c, p, n, v.as_mut_ptr())
            }
            Kind::String => {
                let mut v = vec![std::ptr::null(); n];
                let s = (self.api.get_string)(c, p, n, v.as_mut_ptr());
                if s == OK {
                    for q in &v {
                        assert!(!q.is_null(), "fmi2GetString returned OK with a NULL string");
                        std::hint::black_box(CStr::from_ptr(*q).to_bytes().len());
                    }
                }
                s
            }
        };
        check(s, "fmi2Get*");
        Ok(())
    }

    unsafe fn op_set(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let kind = [
            Kind::Real,
            Kind::Real,
            Kind::Integer,
            Kind::Boolean,
            Kind::String,
        ][u.choose_index(5)?];
        let vrs = self.vrs(u, kind)?;
        let n = vrs.len();
        let p = Self::ptr(&vrs, true);
        let s = match kind {
            Kind::Real => {
                let mut v = Vec::with_capacity(n);
                for vr in &vrs {
                    let mut x = real(u)?;
                    if let Some(var) = self.var_of(*vr) {
                        if let Some((_, safe)) = self
                            .policy
                            .restricted_reals
                            .iter()
                            .find(|(nm, _)| *nm == var.name)
                        {
                            x = safe[u.choose_index(safe.len())?];
                        }
                    }
                    v.push(x);
                }
                (self.api.set_real)(c, p, n, v.as_ptr())
            }
            Kind::Integer => {
                let v: Vec<i32> = (0..n)
                    .map(|_| match u.int_in_range(0..=2u8).unwrap_or(0) {
                        0 => u.arbitrary().unwrap_or(0),
                        _ => u.int_in_range(-1..=5).unwrap_or(0),
                    })
                    .collect();
                (self.api.set_integer)(c, p, n, v.as_ptr())
            }
            Kind::Boolean => {
                let v: Vec<i32> = (0..n)
                    .map(|_| match u.int_in_range(0..=3u8).unwrap_or(0) {
                        0 => u.arbitrary().unwrap_or(0),
                        k => (k as i32) - 2,
                    })
                    .collect();
                (self.api.set_boolean)(c, p, n, v.as_ptr())
            }
            Kind::String => {
                let mut ptrs = Vec::with_capacity(n);
                for vr in &vrs {
                    let is_file = self
                        .var_of(*vr)
                        .is_some_and(|v| self.policy.file_params.contains(&v.name.as_str()));
                    let s = if is_file {
                        self.files[u.choose_index(self.files.len())?].clone()
                    } else {
                        string(u)?
                    };
                    let null = !is_file && u.int_in_range(0..=15u8)? == 0;
                    ptrs.push(if null { std::ptr::null() } else { s.as_ptr() });
                    self.strings.push(s);
                }
                (self.api.set_string)(c, p, n, ptrs.as_ptr())
            }
        };
        check(s, "fmi2Set*");
        Ok(())
    }

    unsafe fn op_step(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let now = self.time_of(c);
        let t = match u.int_in_range(0..=7u8)? {
            0 => real(u)?,
            1 => now.unwrap_or(0.0) + 1e-3,
            _ => now.unwrap_or(0.0),
        };
        let h = match u.int_in_range(0..=9u8)? {
            0 => real(u)?,
            1 => 1e-6,
            2 => 1e-3,
            3 => 0.1,
            _ => 1e-4,
        };
        let s = (self.api.do_step)(c, t, h, u.int_in_range(-1..=2)?);
        check(s, "fmi2DoStep");
        Ok(())
    }

    /// An FMU state handle: one of `c`'s, one of another instance's, NULL, or garbage.
    unsafe fn some_state(&self, u: &mut Unstructured, c: fmi2Component) -> AResult<fmi2FMUstate> {
        let own = self.comp_index(c).map(|k| &self.comps[k].states);
        Ok(match u.int_in_range(0..=9u8)? {
            0 => std::ptr::null_mut(),
            1 => &self.cb as *const _ as fmi2FMUstate,
            2 => {
                let all: Vec<fmi2FMUstate> = self
                    .comps
                    .iter()
                    .flat_map(|k| k.states.iter().copied())
                    .collect();
                if all.is_empty() {
                    std::ptr::null_mut()
                } else {
                    all[u.choose_index(all.len())?]
                }
            }
            _ => match own {
                Some(s) if !s.is_empty() => s[u.choose_index(s.len())?],
                _ => std::ptr::null_mut(),
            },
        })
    }

    unsafe fn op_get_state(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let mut st = if u.int_in_range(0..=3u8)? == 0 {
            self.some_state(u, c)?
        } else {
            std::ptr::null_mut()
        };
        let s = check((self.api.get_state)(c, &mut st), "fmi2GetFMUstate");
        if s == OK {
            if let Some(k) = self.comp_index(c) {
                if !self.comps[k].states.contains(&st) {
                    self.comps[k].states.push(st);
                }
            }
        }
        Ok(())
    }

    unsafe fn op_serialize(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let st = self.some_state(u, c)?;
        let mut size = 0usize;
        let s = check(
            (self.api.state_size)(c, st, &mut size),
            "fmi2SerializedFMUstateSize",
        );
        let len = match (s, u.int_in_range(0..=7u8)?) {
            (OK, 0) => size.saturating_sub(1),
            (OK, 1) => size + 1,
            (OK, _) => size,
            _ => u.int_in_range(0..=64usize)?,
        };
        let mut buf = vec![0u8; len.min(1 << 24)];
        let s = (self.api.serialize)(c, st, buf.as_mut_ptr() as *mut fmi2Byte, buf.len());
        if check(s, "fmi2SerializeFMUstate") == OK {
            assert_eq!(
                buf.len(),
                size,
                "fmi2SerializeFMUstate accepted a wrong size"
            );
            if self.blobs.len() < 4 {
                self.blobs.push(buf);
            }
        }
        Ok(())
    }

    unsafe fn op_deserialize(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let mut data = if self.blobs.is_empty() || u.int_in_range(0..=5u8)? == 0 {
            let n = u.int_in_range(0..=256usize)?;
            u.bytes(n.min(u.len()))?.to_vec()
        } else {
            self.blobs[u.choose_index(self.blobs.len())?].clone()
        };
        // Corrupt a real serialisation: truncate, extend, flip bits.
        match u.int_in_range(0..=4u8)? {
            0 => {
                let n = u.int_in_range(0..=data.len())?;
                data.truncate(n);
            }
            1 => {
                let n = u.int_in_range(0..=16usize)?.min(u.len());
                data.extend_from_slice(u.bytes(n)?);
            }
            2 => {
                for _ in 0..u.int_in_range(1..=4u8)? {
                    if !data.is_empty() {
                        let i = u.choose_index(data.len())?;
                        data[i] ^= u.arbitrary::<u8>()? | 1;
                    }
                }
            }
            _ => {}
        }
        let mut st = if u.arbitrary()? {
            self.some_state(u, c)?
        } else {
            std::ptr::null_mut()
        };
        let null_bytes = u.int_in_range(0..=15u8)? == 0;
        let p = if null_bytes {
            std::ptr::null()
        } else {
            data.as_ptr() as *const fmi2Byte
        };
        let s = check(
            (self.api.deserialize)(c, p, data.len(), &mut st),
            "fmi2DeSerializeFMUstate",
        );
        if s == OK {
            if let Some(k) = self.comp_index(c) {
                if !self.comps[k].states.contains(&st) {
                    self.comps[k].states.push(st);
                }
            }
        }
        Ok(())
    }

    unsafe fn op_status(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let kind = fmi2StatusKind(if u.int_in_range(0..=7u8)? == 0 {
            u.arbitrary()?
        } else {
            u.int_in_range(0..=3)?
        });
        match u.int_in_range(0..=4u8)? {
            0 => {
                let mut v = fmi2Status::fmi2OK;
                let s = check((self.api.get_status)(c, kind, &mut v), "fmi2GetStatus");
                if s == OK {
                    check(v, "fmi2GetStatus value");
                }
            }
            1 => {
                let mut v = 0.0;
                check(
                    (self.api.get_real_status)(c, kind, &mut v),
                    "fmi2GetRealStatus",
                );
            }
            2 => {
                let mut v = 0;
                check(
                    (self.api.get_integer_status)(c, kind, &mut v),
                    "fmi2GetIntegerStatus",
                );
            }
            3 => {
                let mut v = 0;
                check(
                    (self.api.get_boolean_status)(c, kind, &mut v),
                    "fmi2GetBooleanStatus",
                );
            }
            _ => {
                let mut v = std::ptr::null();
                let s = check(
                    (self.api.get_string_status)(c, kind, &mut v),
                    "fmi2GetStringStatus",
                );
                if s == OK && !v.is_null() {
                    std::hint::black_box(CStr::from_ptr(v).to_bytes().len());
                }
            }
        }
        Ok(())
    }

    /// Frees every instance of this input (their FMU states go with them).
    pub fn finish(&mut self) {
        for k in self.comps.drain(..) {
            if !k.persistent {
                // SAFETY: a live component of this driver.
                unsafe { (self.api.free_instance)(k.c) };
            }
        }
    }
}

impl Drop for Driver<'_> {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Runs one fuzz input: a valid start on most inputs (first byte's low bits), then the calls.
/// With `base`, the valid start is [`Driver::base_prologue`] (for expensive initialisations).
pub fn fuzz_one(api: &Api, model: &Model, policy: &Policy, base: bool, data: &[u8]) {
    let mut u = Unstructured::new(data);
    let mut d = Driver::new(api, model, policy);
    if u.int_in_range(0..=7u8).unwrap_or(0) != 0 {
        if base {
            d.base_prologue();
        } else {
            d.prologue();
        }
    }
    let _ = d.run(&mut u);
    d.finish();
}

/// The canonical sequence on a fresh instance: defaults, `steps` steps of `h` from t = 0 with
/// the given Real inputs; returns every Real afterwards (vr order of the model description).
pub fn canonical_run(
    api: &Api,
    model: &Model,
    inputs: &[(u32, f64)],
    steps: usize,
    h: f64,
) -> Vec<f64> {
    let cb = callbacks();
    unsafe {
        let c = (api.instantiate)(
            c"canonical".as_ptr(),
            fmi2Type::CO_SIMULATION,
            model.guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null(), "a valid fmi2Instantiate failed");
        assert_eq!(
            check((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), "setup"),
            OK
        );
        assert_eq!(check((api.enter_init)(c), "enter"), OK);
        assert_eq!(check((api.exit_init)(c), "exit"), OK);
        for (vr, v) in inputs {
            assert_eq!(check((api.set_real)(c, vr, 1, v), "set"), OK);
        }
        for k in 0..steps {
            assert_eq!(check((api.do_step)(c, k as f64 * h, h, 1), "doStep"), OK);
        }
        let vrs: Vec<u32> = model
            .vars
            .iter()
            .filter(|v| v.kind == Kind::Real)
            .map(|v| v.vr)
            .collect();
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(
            check(
                (api.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                "get"
            ),
            OK
        );
        assert_eq!(check((api.terminate)(c), "terminate"), OK);
        (api.free_instance)(c);
        out
    }
}

/// Bit-for-bit equality (NaN == NaN of the same bits), naming the first difference.
pub fn assert_same(model: &Model, golden: &[f64], now: &[f64]) {
    let reals: Vec<&Var> = model.vars.iter().filter(|v| v.kind == Kind::Real).collect();
    for (k, (a, b)) in golden.iter().zip(now).enumerate() {
        assert!(
            a.to_bits() == b.to_bits(),
            "a fresh instance after the fuzzed calls differs: {} = {b}, was {a} before any fuzzing",
            reals[k].name
        );
    }
}

/// Keeps one initialised instance alive for the whole process (the plant's coupling tables are
/// shared between live instances: later instantiations then skip loading ~30 MB).
pub fn keep_alive(api: &Api, model: &Model) {
    static KEEP: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    KEEP.get_or_init(|| {
        let cb = Box::leak(Box::new(callbacks()));
        unsafe {
            let c = (api.instantiate)(
                c"keep-alive".as_ptr(),
                fmi2Type::CO_SIMULATION,
                model.guid.as_ptr(),
                std::ptr::null(),
                cb,
                0,
                0,
            );
            assert!(!c.is_null(), "a valid fmi2Instantiate failed");
            (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0);
            (api.enter_init)(c);
            assert_eq!(
                check((api.exit_init)(c), "exit"),
                OK,
                "the default initialisation failed"
            );
            c as usize
        }
    });
}
