//! Drives an FMU's exported FMI 3.0 C functions with call sequences decoded from fuzzer bytes,
//! as [`crate::Driver`] does the FMI 2.0 ones, with the same assumptions: every pointer passed
//! is valid for the length it is passed with (arrays are allocated for the `nValues` passed,
//! whatever the value references ask for), instance and FMU-state *handles* may be NULL, freed,
//! of another instance, or an FMI 2.0 component of the same library: the layer promises to
//! refuse those. Array sizes (`nValues`) are fuzzed against what the references ask for.
//!
//! Oracles: every call returns one of the five `fmi3Status` values; no panic (libfuzzer-sys
//! turns any, even a caught one, into a crash); after the input a fresh instance runs the
//! canonical sequence and must give, bit for bit, what it gave before any fuzzing, which is
//! also what the FMI 2.0 ABI of the same library gives (the targets check that).

use crate::{real, string, test_files, Api, Policy};
use ::fmi3::types::*;
use libfuzzer_sys::arbitrary::{Result as AResult, Unstructured};
use std::ffi::{c_char, c_void, CStr, CString};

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
    pub free_instance: unsafe extern "C" fn(fmi3Instance),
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
    pub exit_init: unsafe extern "C" fn(fmi3Instance) -> fmi3Status,
    pub enter_event_mode: unsafe extern "C" fn(fmi3Instance) -> fmi3Status,
    pub terminate: unsafe extern "C" fn(fmi3Instance) -> fmi3Status,
    pub reset: unsafe extern "C" fn(fmi3Instance) -> fmi3Status,
    pub get_float64: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *mut fmi3Float64,
        usize,
    ) -> fmi3Status,
    pub get_int32: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *mut fmi3Int32,
        usize,
    ) -> fmi3Status,
    pub get_boolean: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *mut fmi3Boolean,
        usize,
    ) -> fmi3Status,
    pub get_string: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *mut fmi3String,
        usize,
    ) -> fmi3Status,
    pub get_uint64: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *mut fmi3UInt64,
        usize,
    ) -> fmi3Status,
    pub set_float64: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *const fmi3Float64,
        usize,
    ) -> fmi3Status,
    pub set_int32: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *const fmi3Int32,
        usize,
    ) -> fmi3Status,
    /// Declared with bytes for the values: the fuzzer passes any byte, as a C master could.
    pub set_boolean: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *const u8,
        usize,
    ) -> fmi3Status,
    pub set_string: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *const fmi3String,
        usize,
    ) -> fmi3Status,
    pub get_state: unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status,
    pub set_state: unsafe extern "C" fn(fmi3Instance, fmi3FMUState) -> fmi3Status,
    pub free_state: unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status,
    pub state_size: unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status,
    pub serialize:
        unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status,
    pub deserialize:
        unsafe extern "C" fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status,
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
            free_instance: $m::fmi3FreeInstance,
            set_debug_logging: $m::fmi3SetDebugLogging,
            enter_init: $m::fmi3EnterInitializationMode,
            exit_init: $m::fmi3ExitInitializationMode,
            enter_event_mode: $m::fmi3EnterEventMode,
            terminate: $m::fmi3Terminate,
            reset: $m::fmi3Reset,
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
            get_state: $m::fmi3GetFMUState,
            set_state: $m::fmi3SetFMUState,
            free_state: $m::fmi3FreeFMUState,
            state_size: $m::fmi3SerializedFMUStateSize,
            serialize: $m::fmi3SerializeFMUState,
            deserialize: $m::fmi3DeserializeFMUState,
            do_step: $m::fmi3DoStep,
            set_time: $m::fmi3SetTime,
        }
    };
}

#[doc(hidden)]
pub type Inst = fmi3Instance;
#[doc(hidden)]
pub type Status = fmi3Status;

/// The base types of the FMI 3.0 variables of our models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind3 {
    Float64,
    Int32,
    Boolean,
    String,
}

/// One variable (scalar or array) of the FMI 3.0 model description.
#[derive(Clone, Debug)]
pub struct Var3 {
    pub name: String,
    pub vr: u32,
    pub kind: Kind3,
    /// Number of values (1 for a scalar).
    pub size: usize,
    pub causality: String,
}

/// What the driver needs from the FMI 3.0 model description.
#[derive(Clone, Debug)]
pub struct Model3 {
    pub token: CString,
    pub vars: Vec<Var3>,
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(&tag[start..end])
}

impl Model3 {
    /// From the XML that the library itself serves (`fmi3_layer_model_description`).
    pub fn of(api: &Api3) -> Model3 {
        // SAFETY: the layer returns a NUL-terminated string alive for the process.
        let xml = unsafe { CStr::from_ptr((api.model_description)()) }
            .to_string_lossy()
            .into_owned();
        let token = attr(&xml, "instantiationToken").unwrap_or_default();
        let body = xml
            .split("<ModelVariables>")
            .nth(1)
            .and_then(|s| s.split("</ModelVariables>").next())
            .unwrap_or("");
        let mut vars: Vec<Var3> = vec![];
        for line in body.lines().map(str::trim) {
            let kind = [
                ("<Float64 ", Kind3::Float64),
                ("<Int32 ", Kind3::Int32),
                ("<Boolean ", Kind3::Boolean),
                ("<String ", Kind3::String),
            ]
            .iter()
            .find(|(t, _)| line.starts_with(t))
            .map(|(_, k)| *k);
            if let Some(kind) = kind {
                vars.push(Var3 {
                    name: attr(line, "name").unwrap_or_default().to_string(),
                    vr: attr(line, "valueReference")
                        .and_then(|s| s.parse().ok())
                        .unwrap_or(u32::MAX),
                    kind,
                    size: 1,
                    causality: attr(line, "causality").unwrap_or("local").to_string(),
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
        Model3 {
            token: CString::new(token).unwrap_or_default(),
            vars,
        }
    }

    pub fn var(&self, name: &str) -> Option<&Var3> {
        self.vars.iter().find(|v| v.name == name)
    }
}

/// Reads every string the layer logs, so that a dangling one would show under the fuzzer.
unsafe extern "C" fn logger(
    _env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let s = status as i32;
    assert!((0..=4).contains(&s), "logger called with status {s}");
    for p in [category, message] {
        assert!(!p.is_null(), "logger called with a NULL string");
        std::hint::black_box(CStr::from_ptr(p).to_bytes().len());
    }
}

pub const LOGGER: fmi3LogMessageCallback = fmi3LogMessageCallback(Some(logger));
const NO_UPDATE: fmi3IntermediateUpdateCallback = fmi3IntermediateUpdateCallback(None);

/// The status as returned, checked to be one of the five of the standard.
pub fn check3(s: fmi3Status, what: &str) -> fmi3Status {
    // SAFETY: fmi3Status is repr(C) (an int); read it as the integer the C caller sees.
    let raw: i32 = unsafe { std::mem::transmute::<fmi3Status, i32>(s) };
    assert!((0..=4).contains(&raw), "{what} returned fmi3Status {raw}");
    s
}

const OK: fmi3Status = fmi3Status::fmi3OK;

struct Inst3 {
    c: fmi3Instance,
    states: Vec<fmi3FMUState>,
}

pub struct Driver3<'a> {
    api: &'a Api3,
    model: &'a Model3,
    policy: &'a Policy,
    insts: Vec<Inst3>,
    freed: Vec<fmi3Instance>,
    /// A handle that is not an FMI 3.0 instance (an FMI 2.0 component of the same library).
    foreign: fmi3Instance,
    blobs: Vec<Vec<u8>>,
    strings: Vec<CString>,
    /// The process-wide base instance, if this input uses it (not freed at the end).
    base: Option<fmi3Instance>,
}

impl<'a> Driver3<'a> {
    pub fn new(api: &'a Api3, model: &'a Model3, policy: &'a Policy, foreign: *mut c_void) -> Self {
        Driver3 {
            api,
            model,
            policy,
            insts: vec![],
            freed: vec![],
            foreign,
            blobs: vec![],
            strings: vec![],
            base: None,
        }
    }

    unsafe fn instantiate(&mut self, token: &CStr, event_mode: bool, n_required: usize) {
        let req = [0u32; 4];
        let c = (self.api.instantiate)(
            c"fuzz".as_ptr(),
            token.as_ptr(),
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
        );
        if !c.is_null() {
            self.insts.push(Inst3 { c, states: vec![] });
        }
    }

    /// A valid instantiation and initialisation (what most inputs start with).
    pub fn prologue(&mut self) {
        unsafe {
            let token = self.model.token.clone();
            self.instantiate(&token, false, 0);
            if let Some(k) = self.insts.last() {
                let c = k.c;
                check3(
                    (self.api.enter_init)(c, false, 0.0, 0.0, false, 0.0),
                    "enter",
                );
                check3((self.api.exit_init)(c), "exit");
            }
        }
    }

    /// Like [`Driver3::prologue`] for models whose initialisation is expensive (as
    /// [`crate::Driver::base_prologue`]): one base instance lives across inputs, and each input
    /// starts from it restored (fmi3SetFMUState) to its state right after initialisation; only
    /// when an input has freed or reset it is it built again.
    pub fn base_prologue(&mut self) {
        static BASE3: std::sync::Mutex<Option<(usize, usize)>> = std::sync::Mutex::new(None);
        let api = self.api;
        let mut g = BASE3.lock().unwrap_or_else(|e| e.into_inner());
        unsafe {
            if let Some((c, s0)) = *g {
                let c = c as fmi3Instance;
                if check3(
                    (api.set_state)(c, s0 as fmi3FMUState),
                    "fmi3SetFMUState (base)",
                ) == OK
                {
                    self.base = Some(c);
                    self.insts.push(Inst3 { c, states: vec![] });
                    return;
                }
                (api.free_instance)(c);
                *g = None;
            }
            let token = self.model.token.clone();
            self.instantiate(&token, false, 0);
            let Some(c) = self.insts.last().map(|k| k.c) else {
                return;
            };
            assert_eq!(
                check3((api.enter_init)(c, false, 0.0, 0.0, false, 0.0), "enter"),
                OK
            );
            assert_eq!(
                check3((api.exit_init)(c), "exit"),
                OK,
                "the default initialisation failed"
            );
            let mut s0: fmi3FMUState = std::ptr::null_mut();
            assert_eq!(
                check3((api.get_state)(c, &mut s0), "fmi3GetFMUState (base)"),
                OK
            );
            self.base = Some(c);
            *g = Some((c as usize, s0 as usize));
        }
    }

    fn instance(&self, u: &mut Unstructured) -> AResult<fmi3Instance> {
        Ok(match u.int_in_range(0..=15u8)? {
            0 => std::ptr::null_mut(),
            1 if !self.freed.is_empty() => self.freed[u.choose_index(self.freed.len())?],
            2 => self.foreign,
            _ if !self.insts.is_empty() => self.insts[u.choose_index(self.insts.len())?].c,
            _ => std::ptr::null_mut(),
        })
    }

    /// Value references (mostly of `kind`, else of another kind, an element inside an array,
    /// `time`, or garbage) and the number of values they ask for.
    fn vrs(&self, u: &mut Unstructured, kind: Kind3) -> AResult<(Vec<u32>, usize)> {
        let n = match u.int_in_range(0..=9u8)? {
            0 => 0,
            1 => u.int_in_range(20..=200usize)?,
            _ => u.int_in_range(1..=6usize)?,
        };
        let of_kind: Vec<&Var3> = self.model.vars.iter().filter(|v| v.kind == kind).collect();
        let mut out = Vec::with_capacity(n);
        let mut values = 0;
        for _ in 0..n {
            let v = match u.int_in_range(0..=11u8)? {
                0 => None,
                1 => Some(&self.model.vars[u.choose_index(self.model.vars.len())?]),
                _ if !of_kind.is_empty() => Some(of_kind[u.choose_index(of_kind.len())?]),
                _ => None,
            };
            match v {
                Some(v) if v.size > 1 && u.int_in_range(0..=7u8)? == 0 => {
                    out.push(v.vr + u.int_in_range(1..=(v.size as u32 - 1))?);
                    values += 1;
                }
                Some(v) => {
                    out.push(v.vr);
                    values += v.size;
                }
                None => {
                    out.push(u.arbitrary()?);
                    values += 1;
                }
            }
        }
        // nValues: mostly what the references ask for, sometimes not
        let n_values = match u.int_in_range(0..=7u8)? {
            0 => u.int_in_range(0..=values + 3)?,
            _ => values,
        };
        Ok((out, n_values))
    }

    fn var_at(&self, vr: u32) -> Option<&Var3> {
        self.model.vars.iter().find(|v| v.vr == vr)
    }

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
        unsafe {
            match u.int_in_range(0..=31u8)? {
                0 => {
                    let token = match u.int_in_range(0..=3u8)? {
                        0 => string(u)?,
                        _ => self.model.token.clone(),
                    };
                    let ev = u.int_in_range(0..=7u8)? == 0;
                    let req = if u.int_in_range(0..=7u8)? == 0 { 1 } else { 0 };
                    self.instantiate(&token, ev, req);
                }
                1 => {
                    let c = self.instance(u)?;
                    (api.free_instance)(c);
                    if let Some(k) = self.insts.iter().position(|i| i.c == c) {
                        self.insts.remove(k);
                        self.freed.push(c);
                    }
                }
                2 => {
                    let c = self.instance(u)?;
                    let s = (api.enter_init)(
                        c,
                        u.arbitrary()?,
                        real(u)?,
                        real(u)?,
                        u.arbitrary()?,
                        real(u)?,
                    );
                    check3(s, "fmi3EnterInitializationMode");
                }
                3 => {
                    let c = self.instance(u)?;
                    check3((api.exit_init)(c), "fmi3ExitInitializationMode");
                }
                4 => {
                    let c = self.instance(u)?;
                    check3((api.terminate)(c), "fmi3Terminate");
                }
                5 => {
                    let c = self.instance(u)?;
                    check3((api.reset)(c), "fmi3Reset");
                }
                6..=8 => self.op_get(u)?,
                9..=13 => self.op_set(u)?,
                14..=23 => self.op_step(u)?,
                24 => {
                    let c = self.instance(u)?;
                    let mut st: fmi3FMUState = std::ptr::null_mut();
                    if check3((api.get_state)(c, &mut st), "fmi3GetFMUState") == OK {
                        if let Some(k) = self.insts.iter_mut().find(|i| i.c == c) {
                            k.states.push(st);
                        }
                    }
                }
                25 => {
                    let c = self.instance(u)?;
                    let st = self.some_state(u, c)?;
                    check3((api.set_state)(c, st), "fmi3SetFMUState");
                }
                26 => {
                    let c = self.instance(u)?;
                    let mut st = self.some_state(u, c)?;
                    let s = check3((api.free_state)(c, &mut st), "fmi3FreeFMUState");
                    if s == OK {
                        assert!(
                            st.is_null(),
                            "fmi3FreeFMUState returned OK but left *FMUState set"
                        );
                        for k in &mut self.insts {
                            k.states.retain(|x| !x.is_null() && *x != st);
                        }
                    }
                }
                27 => {
                    let c = self.instance(u)?;
                    let st = self.some_state(u, c)?;
                    let mut size = 0usize;
                    if check3(
                        (api.state_size)(c, st, &mut size),
                        "fmi3SerializedFMUStateSize",
                    ) == OK
                    {
                        let asked = if u.int_in_range(0..=7u8)? == 0 {
                            u.int_in_range(0..=size + 8)?
                        } else {
                            size
                        };
                        let mut buf = vec![0u8; asked.max(1)];
                        let s = check3(
                            (api.serialize)(c, st, buf.as_mut_ptr(), asked),
                            "fmi3SerializeFMUState",
                        );
                        if s == OK {
                            buf.truncate(asked);
                            self.blobs.push(buf);
                        }
                    }
                }
                28 => {
                    let c = self.instance(u)?;
                    let mut blob = if self.blobs.is_empty() || u.int_in_range(0..=3u8)? == 0 {
                        let n = u.int_in_range(0..=64usize)?;
                        u.bytes(n)?.to_vec()
                    } else {
                        self.blobs[u.choose_index(self.blobs.len())?].clone()
                    };
                    if !blob.is_empty() && u.arbitrary()? {
                        let i = u.choose_index(blob.len())?;
                        blob[i] ^= u.int_in_range(1..=255u8)?;
                    }
                    let mut st: fmi3FMUState = std::ptr::null_mut();
                    if check3(
                        (api.deserialize)(c, blob.as_ptr(), blob.len(), &mut st),
                        "fmi3DeserializeFMUState",
                    ) == OK
                    {
                        if let Some(k) = self.insts.iter_mut().find(|i| i.c == c) {
                            k.states.push(st);
                        }
                    }
                }
                29 => {
                    let c = self.instance(u)?;
                    let names: Vec<CString> = (0..u.int_in_range(0..=3u8)?)
                        .map(|_| {
                            if u.arbitrary().unwrap_or(false) {
                                c"logStatusError".into()
                            } else {
                                string(u).unwrap_or_default()
                            }
                        })
                        .collect();
                    let ptrs: Vec<fmi3String> = names.iter().map(|s| s.as_ptr()).collect();
                    let p = if ptrs.is_empty() {
                        std::ptr::null()
                    } else {
                        ptrs.as_ptr()
                    };
                    check3(
                        (api.set_debug_logging)(c, u.arbitrary()?, ptrs.len(), p),
                        "fmi3SetDebugLogging",
                    );
                }
                30 => {
                    // functions of modes and interfaces this FMU does not have
                    let c = self.instance(u)?;
                    check3((api.enter_event_mode)(c), "fmi3EnterEventMode");
                    check3((api.set_time)(c, real(u)?), "fmi3SetTime");
                }
                _ => {
                    // a type no variable has
                    let c = self.instance(u)?;
                    let (vrs, n) = self.vrs(u, Kind3::Float64)?;
                    let mut out = vec![0u64; n];
                    check3(
                        (api.get_uint64)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n),
                        "fmi3GetUInt64",
                    );
                }
            }
        }
        Ok(())
    }

    unsafe fn some_state(&self, u: &mut Unstructured, c: fmi3Instance) -> AResult<fmi3FMUState> {
        let own: Vec<fmi3FMUState> = self
            .insts
            .iter()
            .filter(|i| i.c == c)
            .flat_map(|i| i.states.clone())
            .collect();
        let all: Vec<fmi3FMUState> = self.insts.iter().flat_map(|i| i.states.clone()).collect();
        Ok(match u.int_in_range(0..=9u8)? {
            0 => std::ptr::null_mut(),
            1 => self.foreign,
            2 if !all.is_empty() => all[u.choose_index(all.len())?],
            _ if !own.is_empty() => own[u.choose_index(own.len())?],
            _ => std::ptr::null_mut(),
        })
    }

    unsafe fn op_get(&mut self, u: &mut Unstructured) -> AResult<()> {
        let api = self.api;
        let c = self.instance(u)?;
        let kind =
            [Kind3::Float64, Kind3::Int32, Kind3::Boolean, Kind3::String][u.choose_index(4)?];
        let (vrs, n) = self.vrs(u, kind)?;
        let vp = if vrs.is_empty() && u.arbitrary()? {
            std::ptr::null()
        } else {
            vrs.as_ptr()
        };
        match kind {
            Kind3::Float64 => {
                let mut out = vec![0.0; n];
                check3(
                    (api.get_float64)(c, vp, vrs.len(), out.as_mut_ptr(), n),
                    "fmi3GetFloat64",
                );
            }
            Kind3::Int32 => {
                let mut out = vec![0; n];
                check3(
                    (api.get_int32)(c, vp, vrs.len(), out.as_mut_ptr(), n),
                    "fmi3GetInt32",
                );
            }
            Kind3::Boolean => {
                let mut out = vec![false; n];
                check3(
                    (api.get_boolean)(c, vp, vrs.len(), out.as_mut_ptr(), n),
                    "fmi3GetBoolean",
                );
            }
            Kind3::String => {
                let mut out = vec![std::ptr::null(); n];
                if check3(
                    (api.get_string)(c, vp, vrs.len(), out.as_mut_ptr(), n),
                    "fmi3GetString",
                ) == OK
                {
                    for p in out {
                        assert!(!p.is_null(), "fmi3GetString returned OK with a NULL string");
                        std::hint::black_box(CStr::from_ptr(p).to_bytes().len());
                    }
                }
            }
        }
        Ok(())
    }

    unsafe fn op_set(&mut self, u: &mut Unstructured) -> AResult<()> {
        let api = self.api;
        let c = self.instance(u)?;
        let kind =
            [Kind3::Float64, Kind3::Int32, Kind3::Boolean, Kind3::String][u.choose_index(4)?];
        let (vrs, n) = self.vrs(u, kind)?;
        // What the policy keeps away from the fuzzer (slow table builds, arbitrary files)
        // applies whichever position a restricted variable is at.
        let restricted: Vec<(usize, &[f64])> = {
            let mut at = 0;
            let mut out = vec![];
            for vr in &vrs {
                let v = self.var_at(*vr);
                if let Some((_, safe)) = v.and_then(|v| {
                    self.policy
                        .restricted_reals
                        .iter()
                        .find(|(n, _)| *n == v.name)
                }) {
                    out.push((at, *safe));
                }
                at += v.map_or(1, |v| v.size);
            }
            out
        };
        let files = vrs.iter().any(|vr| {
            self.var_at(*vr)
                .is_some_and(|v| self.policy.file_params.contains(&v.name.as_str()))
        });
        match kind {
            Kind3::Float64 => {
                let mut vals = Vec::with_capacity(n);
                for _ in 0..n {
                    vals.push(real(u)?);
                }
                for (at, safe) in restricted {
                    if let Some(x) = vals.get_mut(at) {
                        *x = safe[u.choose_index(safe.len())?];
                    }
                }
                check3(
                    (api.set_float64)(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), n),
                    "fmi3SetFloat64",
                );
            }
            Kind3::Int32 => {
                let mut vals = Vec::with_capacity(n);
                for _ in 0..n {
                    vals.push(if u.arbitrary()? {
                        u.int_in_range(-1..=5)?
                    } else {
                        u.arbitrary()?
                    });
                }
                check3(
                    (api.set_int32)(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), n),
                    "fmi3SetInt32",
                );
            }
            Kind3::Boolean => {
                let vals = u.bytes(n)?.to_vec();
                check3(
                    (api.set_boolean)(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), n),
                    "fmi3SetBoolean",
                );
            }
            Kind3::String => {
                let files_list = test_files();
                let mut ptrs = Vec::with_capacity(n);
                for _ in 0..n {
                    let s = if files {
                        files_list[u.choose_index(files_list.len())?].clone()
                    } else {
                        string(u)?
                    };
                    ptrs.push(s.as_ptr());
                    self.strings.push(s);
                }
                check3(
                    (api.set_string)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), n),
                    "fmi3SetString",
                );
            }
        }
        Ok(())
    }

    unsafe fn op_step(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.instance(u)?;
        let mut t = 0.0;
        {
            let time = [::fmi3::TIME_VR];
            let _ = (self.api.get_float64)(c, time.as_ptr(), 1, &mut t, 1);
        }
        let t = if u.int_in_range(0..=7u8)? == 0 {
            real(u)?
        } else {
            t
        };
        // step sizes as the FMI 2.0 driver's: a fuzzed one rarely (it may be refused or slow)
        let h = match u.int_in_range(0..=15u8)? {
            0 => real(u)?,
            1 => 1e-3,
            2 => 0.0,
            _ => 1e-4,
        };
        let (mut a, mut b, mut e, mut last) = (true, true, true, f64::NAN);
        let s = check3(
            (self.api.do_step)(c, t, h, u.arbitrary()?, &mut a, &mut b, &mut e, &mut last),
            "fmi3DoStep",
        );
        if s == OK {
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
        Ok(())
    }

    pub fn finish(&mut self) {
        for k in self.insts.drain(..) {
            if Some(k.c) != self.base {
                // SAFETY: a live instance of this driver.
                unsafe { (self.api.free_instance)(k.c) };
            }
        }
    }
}

impl Drop for Driver3<'_> {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Runs one fuzz input against the FMI 3.0 ABI: a valid start on most inputs, then the calls.
/// With `base`, the valid start is [`Driver3::base_prologue`].
pub fn fuzz_one3(
    api: &Api3,
    model: &Model3,
    policy: &Policy,
    foreign: *mut c_void,
    base: bool,
    data: &[u8],
) {
    let mut u = Unstructured::new(data);
    let mut d = Driver3::new(api, model, policy, foreign);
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

/// The canonical sequence on a fresh FMI 3.0 instance: defaults, `steps` steps of `h` from
/// t = 0; every Float64 value afterwards, in the order of `names` (arrays element by element).
pub fn canonical_run3(
    api: &Api3,
    model: &Model3,
    names: &[&str],
    steps: usize,
    h: f64,
) -> Vec<f64> {
    unsafe {
        let c = (api.instantiate)(
            c"canonical".as_ptr(),
            model.token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            LOGGER,
            NO_UPDATE,
        );
        assert!(!c.is_null(), "a valid fmi3InstantiateCoSimulation failed");
        assert_eq!(
            check3((api.enter_init)(c, false, 0.0, 0.0, false, 0.0), "enter"),
            OK
        );
        assert_eq!(check3((api.exit_init)(c), "exit"), OK);
        let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
        for k in 0..steps {
            let s = (api.do_step)(c, k as f64 * h, h, true, &mut a, &mut b, &mut e, &mut last);
            assert_eq!(check3(s, "doStep"), OK);
        }
        let vars: Vec<&Var3> = names
            .iter()
            .map(|n| {
                model
                    .var(n)
                    .unwrap_or_else(|| panic!("no FMI 3.0 variable {n}"))
            })
            .collect();
        let vrs: Vec<u32> = vars.iter().map(|v| v.vr).collect();
        let n: usize = vars.iter().map(|v| v.size).sum();
        let mut out = vec![0.0; n];
        assert_eq!(
            check3(
                (api.get_float64)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n),
                "get"
            ),
            OK
        );
        assert_eq!(check3((api.terminate)(c), "terminate"), OK);
        (api.free_instance)(c);
        out
    }
}

/// The Float64 variables but `time`, in the description's order: their values, arrays
/// flattened, are the FMI 2.0 description's Reals in its order (both follow the one variable
/// table), so the canonical runs of the two ABIs compare one to one.
pub fn float64_names(model3: &Model3) -> Vec<&str> {
    model3
        .vars
        .iter()
        .filter(|v| v.kind == Kind3::Float64 && v.name != "time")
        .map(|v| v.name.as_str())
        .collect()
}

/// One FMI 3.0 fuzz target (each `fuzz_targets/abi3_*.rs` is one of these): the library's two
/// ABIs and how the inputs drive it.
pub struct Target3 {
    pub api: &'static Api,
    pub api3: &'static Api3,
    pub policy: Policy,
    /// Inputs between two fresh-instance checks (every input with `DLPM_FUZZ_CHECK_ALL`, as when
    /// replaying files).
    pub check_every: usize,
    /// Steps of `h_s` (s) of the canonical run.
    pub steps: usize,
    pub h_s: f64,
    /// Keep an initialised FMI 2.0 instance for the whole process, so that what the instances of
    /// the library share (the coupling tables) stays loaded between inputs.
    pub keep_alive: bool,
    /// The valid start of an input is [`Driver3::base_prologue`] (else [`Driver3::prologue`]).
    pub base_prologue: bool,
}

struct Fixture3 {
    model: Model3,
    golden: Vec<f64>,
    /// An FMI 2.0 component of the same library: a handle the FMI 3.0 ABI must refuse.
    foreign: usize,
}

impl Target3 {
    fn canonical(&self, model: &Model3) -> Vec<f64> {
        canonical_run3(
            self.api3,
            model,
            &float64_names(model),
            self.steps,
            self.h_s,
        )
    }

    /// The model, its canonical run before any input (checked equal, bit for bit, to the FMI
    /// 2.0 ABI's) and the foreign handle; once per process (a fuzz target is one process).
    fn fixture(&self) -> &'static Fixture3 {
        static F: std::sync::OnceLock<Fixture3> = std::sync::OnceLock::new();
        F.get_or_init(|| {
            let model2 = crate::Model::of(self.api);
            if self.keep_alive {
                crate::keep_alive(self.api, &model2);
            }
            let model = Model3::of(self.api3);
            let golden = self.canonical(&model);
            let golden2 = crate::canonical_run(self.api, &model2, &[], self.steps, self.h_s);
            assert_eq!(golden.len(), golden2.len());
            for (k, (a, b)) in golden.iter().zip(&golden2).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "FMI 3.0 and FMI 2.0 differ at Real {k}: {a} vs {b}"
                );
            }
            let cb = Box::leak(Box::new(crate::callbacks()));
            // SAFETY: a valid FMI 2.0 instantiation; the component lives for the process.
            let foreign = unsafe {
                (self.api.instantiate)(
                    c"foreign".as_ptr(),
                    fmi2::types::fmi2Type::CO_SIMULATION,
                    model2.guid.as_ptr(),
                    std::ptr::null(),
                    cb,
                    0,
                    0,
                )
            } as usize;
            Fixture3 {
                model,
                golden,
                foreign,
            }
        })
    }

    /// One fuzz input, then (every `check_every` inputs) the canonical run on a fresh instance,
    /// which must equal the one before any input bit for bit.
    pub fn fuzz(&self, data: &[u8]) {
        let f = self.fixture();
        fuzz_one3(
            self.api3,
            &f.model,
            &self.policy,
            f.foreign as *mut c_void,
            self.base_prologue,
            data,
        );
        static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if !n.is_multiple_of(self.check_every) && std::env::var_os("DLPM_FUZZ_CHECK_ALL").is_none()
        {
            return;
        }
        let now = self.canonical(&f.model);
        for (k, (a, b)) in f.golden.iter().zip(&now).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "a fresh FMI 3.0 instance after the fuzzed calls differs at Float64 value {k}: {b}, was {a}"
            );
        }
    }
}
