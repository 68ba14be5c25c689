//! Generic bodies of the FMI 2.0 Co-Simulation functions. [`crate::export_fmu!`] emits the C
//! symbols that call these.
//!
//! Every function: catches any panic (it becomes `fmi2Fatal` with a log message, never an
//! unwind across the C ABI), looks the component up among the live instances of this library
//! (a null, freed or foreign pointer is refused, never dereferenced), checks the state machine
//! before any model code runs, and checks its arguments. A refused call leaves the instance as
//! it was; it returns `fmi2Error` and logs the function, the state and what was wrong.
//!
//! # Safety
//! Each function is the body of the FMI function of the same name and has its contract: every
//! pointer argument is either NULL (checked, refused with a message) or valid for the length the
//! standard gives it (`nvr` elements, `size` bytes, a NUL-terminated string).
#![allow(clippy::missing_safety_doc)]

use crate::instance::{c_str, panic_message, Instance, Registry, StateNames};
use crate::state_machine::{Func, State};
use crate::types::*;
use crate::variables::{Number, SetPhase, Table, Value, VarType, View};
use crate::Slave;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The live instances of this ABI (the other ABI of the same library keeps its own).
static LIVE: Registry = Registry::new();

/// # Safety
/// `c` is checked against the live set before it is dereferenced.
unsafe fn instance<'a, S: Slave>(c: fmi2Component) -> Option<&'a mut Instance<S>> {
    LIVE.get::<S, Instance<S>>(c)
}

/// Run `f` on the instance behind `c` if it exists and `func` is allowed in its state.
unsafe fn call<S: Slave>(
    c: fmi2Component,
    func: Func,
    f: impl FnOnce(&mut Instance<S>) -> fmi2Status,
) -> fmi2Status {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = instance::<S>(c) else {
            // Nobody to log through: the component is not one of ours.
            return fmi2Status::fmi2Error;
        };
        if !func.is_allowed_in(inst.state) {
            return inst.fail(func, format!("not allowed in state {}", inst.state.name()));
        }
        let status = f(inst);
        if status <= fmi2Status::fmi2Warning && inst.ctx.take_warned() {
            fmi2Status::fmi2Warning
        } else {
            status
        }
    }));
    match r {
        Ok(s) => s,
        Err(p) => {
            if let Some(inst) = instance::<S>(c) {
                inst.state = State::Fatal;
                inst.ctx_fatal(&format!(
                    "{}: internal error (panic: {})",
                    func.name(),
                    panic_message(&*p)
                ));
            }
            fmi2Status::fmi2Fatal
        }
    }
}

impl<S: Slave> Instance<S> {
    fn ctx_fatal(&self, m: &str) {
        self.ctx.fatal(m);
    }
}

// ---- common functions ----------------------------------------------------------------------

pub unsafe fn get_types_platform<S: Slave>() -> fmi2String {
    TYPES_PLATFORM.as_ptr()
}

pub unsafe fn get_version<S: Slave>() -> fmi2String {
    VERSION.as_ptr()
}

pub unsafe fn set_debug_logging<S: Slave>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call::<S>(c, Func::SetDebugLogging, |inst| {
        if n > 0 && categories.is_null() {
            return inst.fail(
                Func::SetDebugLogging,
                format!("categories is NULL but nCategories = {n}"),
            );
        }
        let mut names = Vec::with_capacity(n);
        for k in 0..n {
            match c_str(*categories.add(k)) {
                Some(s) => names.push(s.to_string()),
                None => {
                    return inst.fail(
                        Func::SetDebugLogging,
                        format!("category {k} is NULL or not UTF-8"),
                    )
                }
            }
        }
        let unknown = inst.ctx.set_logging(logging_on != fmi2False, &names);
        if unknown.is_empty() {
            fmi2Status::fmi2OK
        } else {
            let known = inst.ctx.categories().join(", ");
            inst.fail(
                Func::SetDebugLogging,
                format!("unknown log categories {unknown:?} (known: {known}); the others were set"),
            )
        }
    })
}

/// `fmi2Instantiate`. On any failure: NULL, and a message through the given logger if there is one.
pub unsafe fn instantiate<S: Slave>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let callbacks = if functions.is_null() {
            fmi2CallbackFunctions {
                logger: None,
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: std::ptr::null_mut(),
            }
        } else {
            *functions
        };
        let name = c_str(instance_name).unwrap_or("");
        let resource_uri = c_str(resource_location).filter(|u| !u.is_empty());
        let resource_dir =
            resource_uri.map(|u| crate::uri::file_uri_to_path(u, crate::uri::PathStyle::HOST));
        let mut inst = Box::new(Instance::<S>::new(
            if name.is_empty() { "?" } else { name },
            callbacks,
            logging_on != fmi2False,
            resource_dir
                .clone()
                .and_then(Result::ok)
                .map(std::path::PathBuf::from),
        ));
        let refuse = |msg: String| -> fmi2Component {
            inst.fail(Func::Instantiate, msg);
            std::ptr::null_mut()
        };
        if instance_name.is_null() || name.is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        if fmu_type != fmi2Type::CO_SIMULATION {
            return refuse(format!("fmuType {} requested, this FMU implements Co-Simulation only (fmi2CoSimulation = 1)", fmu_type.0));
        }
        match c_str(fmu_guid) {
            Some(g) if g == inst.guid => {}
            Some(g) => {
                return refuse(format!(
                "GUID {g} does not match this FMU's {} (modelDescription.xml from another build?)",
                inst.guid
            ))
            }
            None => return refuse("fmuGUID is NULL".into()),
        }
        if functions.is_null() {
            return refuse("functions (fmi2CallbackFunctions) is NULL".into());
        }
        inst.ctx
            .call(|| format!("fmi2Instantiate(instanceName=\"{name}\", loggingOn={logging_on})"));
        if let Some(Err(why)) = &resource_dir {
            // Not fatal: the model then goes without its resources (tables from the cache).
            inst.ctx.warn(&format!(
                "fmuResourceLocation not used, the FMU's resources folder is not read: {why}"
            ));
            inst.ctx.take_warned();
        }
        let p = Box::into_raw(inst);
        LIVE.register::<S>(p as usize);
        p as fmi2Component
    }));
    r.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<S: Slave>(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = instance::<S>(c) else { return };
        if !Func::FreeInstance.is_allowed_in(inst.state) {
            inst.fail(
                Func::FreeInstance,
                format!("not allowed in state {}", inst.state.name()),
            );
            return;
        }
        inst.ctx.call(|| "fmi2FreeInstance()".into());
        if LIVE.unregister(c as usize) {
            Instance::<S>::free(c);
        }
    }));
}

pub unsafe fn setup_experiment<S: Slave>(
    c: fmi2Component,
    _tol_defined: fmi2Boolean,
    _tol: fmi2Real,
    start: fmi2Real,
    _stop_defined: fmi2Boolean,
    _stop: fmi2Real,
) -> fmi2Status {
    call::<S>(c, Func::SetupExperiment, |inst| {
        inst.ctx
            .call(|| format!("fmi2SetupExperiment(startTime={start})"));
        if !start.is_finite() {
            return inst.fail(
                Func::SetupExperiment,
                format!("startTime must be finite, got {start}"),
            );
        }
        inst.time = start;
        fmi2Status::fmi2OK
    })
}

pub unsafe fn enter_initialization_mode<S: Slave>(c: fmi2Component) -> fmi2Status {
    call::<S>(c, Func::EnterInitializationMode, |inst| {
        inst.ctx.call(|| "fmi2EnterInitializationMode()".into());
        inst.state = State::InitializationMode;
        inst.stale = true;
        fmi2Status::fmi2OK
    })
}

pub unsafe fn exit_initialization_mode<S: Slave>(c: fmi2Component) -> fmi2Status {
    call::<S>(c, Func::ExitInitializationMode, |inst| {
        inst.ctx.call(|| "fmi2ExitInitializationMode()".into());
        match inst.ensure_initialized(Func::ExitInitializationMode) {
            Ok(()) => {
                inst.state = State::StepComplete;
                fmi2Status::fmi2OK
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn terminate<S: Slave>(c: fmi2Component) -> fmi2Status {
    call::<S>(c, Func::Terminate, |inst| {
        inst.ctx.call(|| "fmi2Terminate()".into());
        inst.state = State::Terminated;
        fmi2Status::fmi2OK
    })
}

pub unsafe fn reset<S: Slave>(c: fmi2Component) -> fmi2Status {
    call::<S>(c, Func::Reset, |inst| {
        inst.ctx.call(|| "fmi2Reset()".into());
        inst.store = inst.table.start_store();
        inst.slave = None;
        inst.stale = true;
        inst.time = 0.0;
        inst.last_step_status = fmi2Status::fmi2OK;
        inst.state = State::Instantiated;
        fmi2Status::fmi2OK
    })
}

// ---- getting and setting values ------------------------------------------------------------

/// Shared checks of `fmi2Get*`: arrays, state, and that outputs are up to date in
/// initialisation mode.
unsafe fn get_values<S: Slave, T>(
    c: fmi2Component,
    func: Func,
    vtype: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    mut read: impl FnMut(&mut Instance<S>, usize) -> T,
) -> fmi2Status {
    call::<S>(c, func, |inst| {
        if nvr == 0 {
            return fmi2Status::fmi2OK;
        }
        if vr.is_null() || value.is_null() {
            return inst.fail(func, format!("vr or value is NULL with nvr = {nvr}"));
        }
        if inst.state == State::InitializationMode {
            if let Err(s) = inst.ensure_initialized(func) {
                return s;
            }
        }
        for k in 0..nvr {
            let r = *vr.add(k);
            match inst.table.checks.get(r as usize).copied() {
                Some(c) if c.vtype == vtype => *value.add(k) = read(inst, c.slot as usize),
                _ => return inst.fail(func, unknown_or_other_type(&inst.table, r, k, vtype)),
            }
        }
        fmi2Status::fmi2OK
    })
}

/// Why value reference `r` (at position `k` of the call) is not a `vtype` of this table.
fn unknown_or_other_type(table: &Table, r: fmi2ValueReference, k: usize, vtype: VarType) -> String {
    match table.var(r) {
        None => format!(
            "unknown value reference {r} (at position {k}); this FMU has 0..{}",
            table.vars.len() - 1
        ),
        Some(v) => format!(
            "value reference {r} is {} `{}`, not a {}",
            v.vtype.name(),
            v.name,
            vtype.name()
        ),
    }
}

pub unsafe fn get_real<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    get_values::<S, f64>(c, Func::GetReal, VarType::Real, vr, nvr, value, |i, s| {
        i.store.reals[s]
    })
}

pub unsafe fn get_integer<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    get_values::<S, i32>(
        c,
        Func::GetInteger,
        VarType::Integer,
        vr,
        nvr,
        value,
        |i, s| i.store.integers[s],
    )
}

pub unsafe fn get_boolean<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    get_values::<S, i32>(
        c,
        Func::GetBoolean,
        VarType::Boolean,
        vr,
        nvr,
        value,
        |i, s| i.store.booleans[s] as i32,
    )
}

pub unsafe fn get_string<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    if let Some(inst) = instance::<S>(c) {
        inst.string_buf.clear();
    }
    get_values::<S, fmi2String>(
        c,
        Func::GetString,
        VarType::String,
        vr,
        nvr,
        value,
        |i, s| {
            let cs = CString::new(i.store.strings[s].replace('\0', "?")).unwrap_or_default();
            let p = cs.as_ptr();
            // The CString's heap buffer does not move when the CString is moved into the Vec.
            i.string_buf.push(cs);
            p
        },
    )
}

/// Shared checks of `fmi2Set*`: arrays, phase, causality/variability, finiteness and range;
/// all values are checked before any is written, so a refused call changes nothing.
unsafe fn set_values<S: Slave, T: Copy>(
    c: fmi2Component,
    func: Func,
    vtype: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    convert: impl Fn(T) -> Result<Value, String>,
) -> fmi2Status {
    call::<S>(c, func, |inst| {
        let phase = match set_start(inst, func, nvr, vr.is_null() || value.is_null()) {
            Ok(phase) => phase,
            Err(status) => return status,
        };
        // Two passes over the arguments (no buffer: a step's sets allocate nothing), the first
        // checking all, in the order a refusal names the first bad one.
        for k in 0..nvr {
            let r = *vr.add(k);
            match inst.table.checks.get(r as usize) {
                Some(c) if c.vtype == vtype => {}
                _ => return inst.fail(func, unknown_or_other_type(&inst.table, r, k, vtype)),
            }
            let r = r as usize;
            if let Err(e) = inst.table.check_settable(r, phase, inst.state.name()) {
                return inst.fail(func, e);
            }
            let x = match convert(*value.add(k)) {
                Ok(x) => x,
                Err(e) => return inst.fail(func, format!("`{}`: {e}", inst.table.vars[r].name)),
            };
            if let Err(e) = inst.table.check_range(r, &x) {
                return inst.fail(func, e);
            }
        }
        let initializing = inst.state == State::InitializationMode;
        for k in 0..nvr {
            let c = inst.table.checks[*vr.add(k) as usize];
            if let Ok(x) = convert(*value.add(k)) {
                inst.write_value(c.slot as usize, c.causality, x, initializing);
            }
        }
        fmi2Status::fmi2OK
    })
}

/// The start of every `fmi2Set*`: the phase the values are set in, or the status of a call
/// with nothing to set (OK) or NULL arrays (refused).
fn set_start<S: Slave>(
    inst: &Instance<S>,
    func: Func,
    nvr: usize,
    null: bool,
) -> Result<SetPhase, fmi2Status> {
    if nvr == 0 {
        return Err(fmi2Status::fmi2OK);
    }
    if null {
        return Err(inst.fail(func, format!("vr or value is NULL with nvr = {nvr}")));
    }
    Ok(match inst.state {
        State::Instantiated => SetPhase::Instantiated,
        State::InitializationMode => SetPhase::Initialization,
        _ => SetPhase::Stepping,
    })
}

/// [`set_values`] for numbers ([`Number`]): the same checks in the same order (a refusal names
/// the first bad element with the same words), then the same writes.
unsafe fn set_numbers<S: Slave, T: Number>(
    c: fmi2Component,
    func: Func,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
) -> fmi2Status {
    call::<S>(c, func, |inst| {
        let phase = match set_start(inst, func, nvr, vr.is_null() || value.is_null()) {
            Ok(phase) => phase,
            Err(status) => return status,
        };
        for k in 0..nvr {
            let (r, x) = (*vr.add(k), *value.add(k));
            match inst.table.checks.get(r as usize) {
                Some(c) if c.vtype == T::VTYPE => {}
                _ => return inst.fail(func, unknown_or_other_type(&inst.table, r, k, T::VTYPE)),
            }
            if let Err(e) = inst
                .table
                .check_number(r as usize, phase, inst.state.name(), x)
            {
                return inst.fail(func, e);
            }
        }
        let initializing = inst.state == State::InitializationMode;
        for k in 0..nvr {
            inst.write_number(*vr.add(k) as usize, *value.add(k), initializing);
        }
        fmi2Status::fmi2OK
    })
}

pub unsafe fn set_real<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    set_numbers::<S, f64>(c, Func::SetReal, vr, nvr, value)
}

pub unsafe fn set_integer<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    set_numbers::<S, i32>(c, Func::SetInteger, vr, nvr, value)
}

pub unsafe fn set_boolean<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    set_values::<S, i32>(c, Func::SetBoolean, VarType::Boolean, vr, nvr, value, |x| {
        Ok(Value::Boolean(x != fmi2False))
    })
}

pub unsafe fn set_string<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    set_values::<S, fmi2String>(c, Func::SetString, VarType::String, vr, nvr, value, |p| {
        if p.is_null() {
            return Err("string is NULL".into());
        }
        match c_str(p) {
            Some(s) => Ok(Value::String(s.to_string())),
            None => Err("string is not valid UTF-8".into()),
        }
    })
}

// ---- FMU states (the bodies are the instance's, shared with the FMI 3.0 ABI) -------------

const NAMES: StateNames = StateNames {
    handle: "FMUstate",
    size_function: "fmi2SerializedFMUstateSize",
};

/// The status of a shared body's result: OK, or the refusal logged.
fn done<S: Slave>(inst: &Instance<S>, func: Func, r: Result<(), String>) -> fmi2Status {
    match r {
        Ok(()) => fmi2Status::fmi2OK,
        Err(e) => inst.fail(func, e),
    }
}

pub unsafe fn get_fmu_state<S: Slave>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let func = Func::GetFMUstate;
    call::<S>(c, func, |inst| {
        let r = inst.get_state(&NAMES, state);
        done(inst, func, r)
    })
}

pub unsafe fn set_fmu_state<S: Slave>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let func = Func::SetFMUstate;
    call::<S>(c, func, |inst| inst.set_state(func, &NAMES, state))
}

pub unsafe fn free_fmu_state<S: Slave>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let func = Func::FreeFMUstate;
    call::<S>(c, func, |inst| {
        let r = inst.free_state(&NAMES, state);
        done(inst, func, r)
    })
}

pub unsafe fn serialized_fmu_state_size<S: Slave>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let func = Func::SerializedFMUstateSize;
    call::<S>(c, func, |inst| {
        done(inst, func, inst.state_size(&NAMES, state, size))
    })
}

pub unsafe fn serialize_fmu_state<S: Slave>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let func = Func::SerializeFMUstate;
    call::<S>(c, func, |inst| {
        done(
            inst,
            func,
            inst.serialize_state(&NAMES, state, bytes as *mut u8, size),
        )
    })
}

pub unsafe fn deserialize_fmu_state<S: Slave>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let func = Func::DeSerializeFMUstate;
    call::<S>(c, func, |inst| {
        let r = inst.deserialize_state(&NAMES, bytes as *const u8, size, state);
        done(inst, func, r)
    })
}

// ---- what this layer does not provide ----------------------------------------------------

#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<S: Slave>(
    c: fmi2Component,
    _vu: *const fmi2ValueReference,
    _nu: usize,
    _vk: *const fmi2ValueReference,
    _nk: usize,
    _dvk: *const fmi2Real,
    _dvu: *mut fmi2Real,
) -> fmi2Status {
    call::<S>(c, Func::GetDirectionalDerivative, |inst| {
        inst.fail(
            Func::GetDirectionalDerivative,
            "not provided (providesDirectionalDerivative=\"false\")",
        )
    })
}

pub unsafe fn set_real_input_derivatives<S: Slave>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _v: *const fmi2Real,
) -> fmi2Status {
    call::<S>(c, Func::SetRealInputDerivatives, |inst| {
        inst.fail(
            Func::SetRealInputDerivatives,
            "not supported (canInterpolateInputs=\"false\": inputs are held constant over a step)",
        )
    })
}

pub unsafe fn get_real_output_derivatives<S: Slave>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _v: *mut fmi2Real,
) -> fmi2Status {
    call::<S>(c, Func::GetRealOutputDerivatives, |inst| {
        inst.fail(
            Func::GetRealOutputDerivatives,
            "not provided (maxOutputDerivativeOrder=\"0\")",
        )
    })
}

// ---- stepping ------------------------------------------------------------------------------

/// Allowed mismatch between the master's `currentCommunicationPoint` and the FMU's time: the
/// master adds step sizes in floating point, so exact equality would be too strict.
fn time_tolerance(t: f64, h: f64) -> f64 {
    1e-9 * t.abs().max(h.abs()).max(1.0)
}

pub unsafe fn do_step<S: Slave>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    call::<S>(c, Func::DoStep, |inst| {
        inst.ctx.call(|| {
            format!("fmi2DoStep(currentCommunicationPoint={t}, communicationStepSize={h})")
        });
        if !h.is_finite() || h <= 0.0 {
            return inst.fail(
                Func::DoStep,
                format!("communicationStepSize must be finite and > 0, got {h}"),
            );
        }
        if !t.is_finite() || (t - inst.time).abs() > time_tolerance(inst.time, h) {
            return inst.fail(
                Func::DoStep,
                format!(
                    "currentCommunicationPoint {t} s does not match the FMU's time {} s",
                    inst.time
                ),
            );
        }
        let Some(slave) = inst.slave.as_mut() else {
            return inst.fail(Func::DoStep, "no model (internal: not initialised)");
        };
        let mut view = View {
            table: &inst.table,
            store: &mut inst.store,
        };
        match slave.do_step(&inst.vars, &mut view, t, h, &mut inst.ctx) {
            Ok(()) => {
                inst.time = t + h;
                inst.last_step_status = fmi2Status::fmi2OK;
                fmi2Status::fmi2OK
            }
            Err(e) => {
                let s = inst.model_failed(Func::DoStep, e, true);
                inst.last_step_status = s;
                s
            }
        }
    })
}

pub unsafe fn cancel_step<S: Slave>(c: fmi2Component) -> fmi2Status {
    // Only allowed in stepInProgress, which this synchronous FMU never enters: the state check
    // always refuses it with a message.
    call::<S>(c, Func::CancelStep, |_| fmi2Status::fmi2OK)
}

/// Shared body of the `fmi2Get*Status` functions. Each defines at most one status kind
/// (`defined`, answered by `answer`); any other kind is `fmi2Discard` with a message saying why.
unsafe fn status<S: Slave, T>(
    c: fmi2Component,
    func: Func,
    kind: fmi2StatusKind,
    value: *mut T,
    defined: Option<fmi2StatusKind>,
    answer: impl FnOnce(&Instance<S>) -> T,
    why: &str,
) -> fmi2Status {
    call::<S>(c, func, |inst| {
        if value.is_null() {
            return inst.fail(func, "value is NULL");
        }
        if Some(kind) == defined {
            *value = answer(inst);
            fmi2Status::fmi2OK
        } else {
            inst.ctx
                .error(&format!("{}: status kind {}: {why}", func.name(), kind.0));
            fmi2Status::fmi2Discard
        }
    })
}

pub unsafe fn get_status<S: Slave>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let defined = Some(fmi2StatusKind::DO_STEP_STATUS);
    status::<S, _>(
        c,
        Func::GetStatus,
        kind,
        value,
        defined,
        |i| i.last_step_status,
        "only fmi2DoStepStatus = 0 is defined here",
    )
}

pub unsafe fn get_real_status<S: Slave>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let defined = Some(fmi2StatusKind::LAST_SUCCESSFUL_TIME);
    status::<S, _>(
        c,
        Func::GetRealStatus,
        kind,
        value,
        defined,
        |i| i.time,
        "only fmi2LastSuccessfulTime = 2 is defined for Real",
    )
}

pub unsafe fn get_integer_status<S: Slave>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    status::<S, _>(
        c,
        Func::GetIntegerStatus,
        kind,
        value,
        None,
        |_| 0,
        "FMI 2.0 defines no Integer status",
    )
}

pub unsafe fn get_boolean_status<S: Slave>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // The slave never asks the master to stop: failures are reported as errors instead.
    let defined = Some(fmi2StatusKind::TERMINATED);
    status::<S, _>(
        c,
        Func::GetBooleanStatus,
        kind,
        value,
        defined,
        |_| fmi2False,
        "only fmi2Terminated = 3 is defined for Boolean",
    )
}

pub unsafe fn get_string_status<S: Slave>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let why = "no asynchronous step is ever pending in this FMU";
    status::<S, _>(
        c,
        Func::GetStringStatus,
        kind,
        value,
        None,
        |_| std::ptr::null(),
        why,
    )
}
