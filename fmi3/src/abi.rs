//! Generic bodies of the FMI 3.0 functions. [`crate::export_fmu!`] emits the C symbols that
//! call these.
//!
//! As in the FMI 2.0 layer, every function catches any panic (it becomes `fmi3Fatal` with a
//! log message), looks the instance up among the live FMI 3.0 instances of this library (a
//! null, freed or foreign pointer, an FMI 2.0 component included, is refused, never
//! dereferenced), checks the state machine before any model code runs, then its arguments. A
//! refused call leaves the instance as it was; it returns `fmi3Error` and logs the function,
//! the state and what was wrong.
//!
//! Values: a value reference names a scalar or a whole array (its first element's reference,
//! see [`crate::description`]); `nValues` must be the sum of their sizes. `fmi3DoStep`
//! allocates nothing.
//!
//! # Safety
//! Each function is the body of the FMI function of the same name and has its contract: every
//! pointer argument is either NULL (checked, refused with a message) or valid for the length
//! the standard gives it (`nValueReferences` or `nValues` elements, `size` bytes, a
//! NUL-terminated string).
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::description::type_name;
use crate::state_machine::{Func, State};
use crate::types::*;
use crate::TIME_VR;
use fmi2::instance::{c_str, panic_message, Instance, Registry, Sink, StateNames};
use fmi2::variables::{Number, SetPhase, Value, VarType, View};
use fmi2::Slave;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

type Inst<S> = Instance<S, State>;

/// The live instances of this ABI (the other ABI of the same library keeps its own).
static LIVE: Registry = Registry::new();

/// # Safety
/// `c` is checked against the live set before it is dereferenced.
unsafe fn instance<'a, S: Slave>(c: fmi3Instance) -> Option<&'a mut Inst<S>> {
    LIVE.get::<S, Inst<S>>(c)
}

fn fail<S: Slave>(inst: &Inst<S>, func: Func, m: impl AsRef<str>) -> fmi3Status {
    inst.fail(func, m).into()
}

/// Run `f` on the instance behind `c` if it exists and `func` is allowed in its state.
unsafe fn call<S: Slave>(
    c: fmi3Instance,
    func: Func,
    f: impl FnOnce(&mut Inst<S>) -> fmi3Status,
) -> fmi3Status {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = instance::<S>(c) else {
            // Nobody to log through: the instance is not one of ours.
            return fmi3Status::fmi3Error;
        };
        if !func.is_allowed_in(inst.state) {
            let note = func
                .interface_note()
                .map(|n| format!(" ({n})"))
                .unwrap_or_default();
            return fail(
                inst,
                func,
                format!("not allowed in state {}{note}", inst.state.name()),
            );
        }
        let status = f(inst);
        if status <= fmi3Status::fmi3Warning && inst.ctx.take_warned() {
            fmi3Status::fmi3Warning
        } else {
            status
        }
    }));
    match r {
        Ok(s) => s,
        Err(p) => {
            if let Some(inst) = instance::<S>(c) {
                inst.state = State::Fatal;
                inst.ctx.fatal(&format!(
                    "{}: internal error (panic: {})",
                    func.name(),
                    panic_message(&*p)
                ));
            }
            fmi3Status::fmi3Fatal
        }
    }
}

/// A function this FMU does not provide: allowed by the state machine where the standard
/// allows it, then refused saying which capability of the description is off.
unsafe fn not_provided<S: Slave>(c: fmi3Instance, func: Func, why: &str) -> fmi3Status {
    call::<S>(c, func, |inst| {
        fail(inst, func, format!("not provided ({why})"))
    })
}

// ---- common functions ----------------------------------------------------------------------

pub unsafe fn get_version<S: Slave>() -> *const std::ffi::c_char {
    VERSION.as_ptr()
}

pub unsafe fn set_debug_logging<S: Slave>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    let func = Func::SetDebugLogging;
    call::<S>(c, func, |inst| {
        if n > 0 && categories.is_null() {
            return fail(
                inst,
                func,
                format!("categories is NULL but nCategories = {n}"),
            );
        }
        let mut names = Vec::with_capacity(n);
        for k in 0..n {
            match c_str(*categories.add(k)) {
                Some(s) => names.push(s.to_string()),
                None => return fail(inst, func, format!("category {k} is NULL or not UTF-8")),
            }
        }
        let unknown = inst.ctx.set_logging(logging_on, &names);
        if unknown.is_empty() {
            fmi3Status::fmi3OK
        } else {
            let known = inst.ctx.categories().join(", ");
            fail(
                inst,
                func,
                format!("unknown log categories {unknown:?} (known: {known}); the others were set"),
            )
        }
    })
}

/// `fmi3InstantiateCoSimulation`. On any failure: NULL, and a message through the given
/// logger if there is one.
pub unsafe fn instantiate_co_simulation<S: Slave>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required: *const fmi3ValueReference,
    n_required: usize,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let func = Func::InstantiateCoSimulation;
    let r = catch_unwind(AssertUnwindSafe(|| {
        let sink = Sink::Plain(log_message.0.map(|logger| {
            Box::new(
                move |status, category: &std::ffi::CStr, message: &std::ffi::CStr| {
                    // SAFETY: the master's logger, with NUL-terminated strings alive for the call.
                    unsafe {
                        logger(
                            env,
                            fmi3Status::from(status),
                            category.as_ptr(),
                            message.as_ptr(),
                        )
                    }
                },
            ) as Box<dyn Fn(_, &std::ffi::CStr, &std::ffi::CStr)>
        }));
        let name = c_str(instance_name).unwrap_or("");
        // FMI 3.0 passes a path (with a trailing separator), not a URI.
        let resource_dir = c_str(resource_path)
            .filter(|p| !p.is_empty())
            .map(std::path::PathBuf::from);
        let (table, vars) = fmi2::description::table_of::<S>();
        let expected = crate::description::instantiation_token::<S>(&table);
        let inst = Box::new(Inst::<S>::with_sink(
            if name.is_empty() { "?" } else { name },
            sink,
            logging_on,
            resource_dir,
            (table, vars),
            expected,
        ));
        let refuse = |msg: String| -> fmi3Instance {
            inst.fail(func, msg);
            std::ptr::null_mut()
        };
        if instance_name.is_null() || name.is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        match c_str(token) {
            Some(g) if g == inst.guid => {}
            Some(g) => {
                return refuse(format!(
                    "instantiationToken {g} does not match this FMU's {} (modelDescription.xml from another build?)",
                    inst.guid
                ))
            }
            None => return refuse("instantiationToken is NULL".into()),
        }
        if event_mode_used {
            return refuse(
                "eventModeUsed = true, but this FMU has no event mode (hasEventMode=\"false\")"
                    .into(),
            );
        }
        if n_required > 0 {
            return refuse(format!(
                "{n_required} requiredIntermediateVariables, but this FMU has no intermediate update (providesIntermediateUpdate=\"false\")"
            ));
        }
        inst.ctx.call(|| {
            format!("fmi3InstantiateCoSimulation(instanceName=\"{name}\", loggingOn={logging_on})")
        });
        let p = Box::into_raw(inst);
        LIVE.register::<S>(p as usize);
        p as fmi3Instance
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange`: Co-Simulation only; NULL, said through the logger.
pub unsafe fn instantiate_model_exchange<S: Slave>(
    _instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    refuse_interface(
        env,
        log_message,
        Func::InstantiateModelExchange,
        "Model Exchange",
    )
}

pub unsafe fn instantiate_scheduled_execution<S: Slave>(
    _instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3LockPreemptionCallback,
    _unlock: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    refuse_interface(
        env,
        log_message,
        Func::InstantiateScheduledExecution,
        "Scheduled Execution",
    )
}

unsafe fn refuse_interface(
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    func: Func,
    what: &str,
) -> fmi3Instance {
    if let Some(logger) = log_message.0 {
        let msg = CString::new(format!(
            "{}: this FMU implements Co-Simulation only, not {what}",
            func.name()
        ))
        .unwrap_or_default();
        logger(
            env,
            fmi3Status::fmi3Error,
            c"logStatusError".as_ptr(),
            msg.as_ptr(),
        );
    }
    std::ptr::null_mut()
}

pub unsafe fn free_instance<S: Slave>(c: fmi3Instance) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = instance::<S>(c) else { return };
        inst.ctx.call(|| "fmi3FreeInstance()".into());
        if LIVE.unregister(c as usize) {
            Inst::<S>::free(c);
        }
    }));
}

pub unsafe fn enter_initialization_mode<S: Slave>(
    c: fmi3Instance,
    _tol_defined: fmi3Boolean,
    _tol: fmi3Float64,
    start: fmi3Float64,
    _stop_defined: fmi3Boolean,
    _stop: fmi3Float64,
) -> fmi3Status {
    let func = Func::EnterInitializationMode;
    call::<S>(c, func, |inst| {
        inst.ctx
            .call(|| format!("fmi3EnterInitializationMode(startTime={start})"));
        if !start.is_finite() {
            return fail(inst, func, format!("startTime must be finite, got {start}"));
        }
        inst.time = start;
        inst.state = State::InitializationMode;
        inst.stale = true;
        fmi3Status::fmi3OK
    })
}

pub unsafe fn exit_initialization_mode<S: Slave>(c: fmi3Instance) -> fmi3Status {
    let func = Func::ExitInitializationMode;
    call::<S>(c, func, |inst| {
        inst.ctx.call(|| "fmi3ExitInitializationMode()".into());
        match inst.ensure_initialized(func) {
            // Without event mode, straight into Step Mode.
            Ok(()) => {
                inst.state = State::StepMode;
                fmi3Status::fmi3OK
            }
            Err(s) => s.into(),
        }
    })
}

pub unsafe fn terminate<S: Slave>(c: fmi3Instance) -> fmi3Status {
    call::<S>(c, Func::Terminate, |inst| {
        inst.ctx.call(|| "fmi3Terminate()".into());
        inst.state = State::Terminated;
        fmi3Status::fmi3OK
    })
}

pub unsafe fn reset<S: Slave>(c: fmi3Instance) -> fmi3Status {
    call::<S>(c, Func::Reset, |inst| {
        inst.ctx.call(|| "fmi3Reset()".into());
        inst.store = inst.table.start_store();
        inst.slave = None;
        inst.stale = true;
        inst.time = 0.0;
        inst.last_step_status = fmi2::types::fmi2Status::fmi2OK;
        inst.state = State::Instantiated;
        fmi3Status::fmi3OK
    })
}

// ---- getting and setting values ------------------------------------------------------------

/// What a value reference names: the time, or `len` consecutive variables from `first`.
enum Span {
    Time,
    Vars { first: usize, len: usize },
}

/// Resolve value reference `r` (at position `k` of the call) of type `tname`.
fn span<S: Slave>(inst: &Inst<S>, vtype: VarType, r: u32, k: usize) -> Result<Span, String> {
    if r == TIME_VR {
        return if vtype == VarType::Real {
            Ok(Span::Time)
        } else {
            Err(format!(
                "value reference {r} is Float64 `time`, not {}",
                type_name(vtype)
            ))
        };
    }
    let Some(v) = inst.table.var(r) else {
        return Err(format!(
            "unknown value reference {r} (at position {k}); see modelDescription.xml"
        ));
    };
    let (first, len, name) = match inst.table.array_of(r as usize) {
        Some(a) if a.first == r as usize => (a.first, a.len, a.name.as_str()),
        Some(a) => {
            return Err(format!(
                "value reference {r} (at position {k}) is element {} of the array `{}`, which FMI 3.0 addresses as a whole by value reference {}",
                r as usize - a.first + 1,
                a.name,
                a.first
            ))
        }
        None => (r as usize, 1, v.name.as_str()),
    };
    if v.vtype != vtype {
        return Err(format!(
            "value reference {r} is {} `{name}`, not {}",
            type_name(v.vtype),
            type_name(vtype)
        ));
    }
    Ok(Span::Vars { first, len })
}

/// The arrays of a get or set: `Ok(true)` when there is nothing to do, an error when an array
/// that is needed is NULL.
fn arrays(nvr: usize, n_values: usize, a_null: bool) -> Result<bool, String> {
    if nvr == 0 && n_values == 0 {
        Ok(true)
    } else if a_null {
        Err(format!(
            "valueReferences or values is NULL with nValueReferences = {nvr}, nValues = {n_values}"
        ))
    } else {
        Ok(false)
    }
}

/// The number of values the value references ask for, or why they cannot be served.
unsafe fn count_values<S: Slave>(
    inst: &Inst<S>,
    vtype: VarType,
    vr: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
) -> Result<(), String> {
    let mut total = 0usize;
    for k in 0..nvr {
        total += match span(inst, vtype, *vr.add(k), k)? {
            Span::Time => 1,
            Span::Vars { len, .. } => len,
        };
    }
    if total != n_values {
        return Err(format!(
            "nValues = {n_values}, but the {nvr} value references have {total} values"
        ));
    }
    Ok(())
}

/// Shared body of `fmi3Get*`: pointers, value references and `nValues` checked before any
/// value is written; in initialisation mode the outputs are brought up to date first.
unsafe fn get_values<S: Slave, T>(
    c: fmi3Instance,
    func: Func,
    vtype: VarType,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut T,
    n_values: usize,
    time: impl Fn(f64) -> Option<T>,
    mut read: impl FnMut(&mut Inst<S>, usize) -> T,
) -> fmi3Status {
    call::<S>(c, func, |inst| {
        match arrays(nvr, n_values, vr.is_null() || values.is_null()) {
            Ok(true) => return fmi3Status::fmi3OK,
            Ok(false) => {}
            Err(e) => return fail(inst, func, e),
        }
        if let Err(e) = count_values(inst, vtype, vr, nvr, n_values) {
            return fail(inst, func, e);
        }
        if inst.state == State::InitializationMode {
            if let Err(s) = inst.ensure_initialized(func) {
                return s.into();
            }
        }
        let mut at = 0;
        for k in 0..nvr {
            match span(inst, vtype, *vr.add(k), k) {
                Ok(Span::Time) => {
                    if let Some(t) = time(inst.time) {
                        *values.add(at) = t;
                    }
                    at += 1;
                }
                Ok(Span::Vars { first, len }) => {
                    for vrn in first..first + len {
                        let slot = inst.table.vars[vrn].slot;
                        *values.add(at) = read(inst, slot);
                        at += 1;
                    }
                }
                // checked above
                Err(e) => return fail(inst, func, e),
            }
        }
        fmi3Status::fmi3OK
    })
}

pub unsafe fn get_float64<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    get_values::<S, f64>(
        c,
        Func::GetFloat64,
        VarType::Real,
        vr,
        nvr,
        values,
        n_values,
        Some,
        |i, s| i.store.reals[s],
    )
}

pub unsafe fn get_int32<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    get_values::<S, i32>(
        c,
        Func::GetInt32,
        VarType::Integer,
        vr,
        nvr,
        values,
        n_values,
        |_| None,
        |i, s| i.store.integers[s],
    )
}

pub unsafe fn get_boolean<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    get_values::<S, bool>(
        c,
        Func::GetBoolean,
        VarType::Boolean,
        vr,
        nvr,
        values,
        n_values,
        |_| None,
        |i, s| i.store.booleans[s],
    )
}

pub unsafe fn get_string<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    if let Some(inst) = instance::<S>(c) {
        inst.string_buf.clear();
    }
    get_values::<S, fmi3String>(
        c,
        Func::GetString,
        VarType::String,
        vr,
        nvr,
        values,
        n_values,
        |_| None,
        |i, s| {
            let cs = CString::new(i.store.strings[s].replace('\0', "?")).unwrap_or_default();
            let p = cs.as_ptr();
            // The CString's heap buffer does not move when the CString is moved into the Vec.
            i.string_buf.push(cs);
            p
        },
    )
}

/// The start of every `fmi3Set*`: the phase the values are set in, None when there is nothing
/// to set, or why the arrays or `nValues` are refused.
unsafe fn set_start<S: Slave>(
    inst: &Inst<S>,
    vtype: VarType,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values_null: bool,
    n_values: usize,
) -> Result<Option<SetPhase>, String> {
    if arrays(nvr, n_values, vr.is_null() || values_null)? {
        return Ok(None);
    }
    count_values(inst, vtype, vr, nvr, n_values)?;
    Ok(Some(match inst.state {
        State::Instantiated => SetPhase::Instantiated,
        State::InitializationMode => SetPhase::Initialization,
        _ => SetPhase::Stepping,
    }))
}

/// The variables value reference `r` (position `k`) sets, first and count, or why it cannot
/// be set (not a number of this type, `time`, an element of an array).
fn set_span<S: Slave>(
    inst: &Inst<S>,
    vtype: VarType,
    r: u32,
    k: usize,
) -> Result<(usize, usize), String> {
    match span(inst, vtype, r, k)? {
        Span::Vars { first, len } => Ok((first, len)),
        Span::Time => Err("`time` (causality independent) cannot be set".into()),
    }
}

/// Shared body of `fmi3Set*`: pointers, value references, `nValues`, phase,
/// causality/variability, finiteness and range; all values are checked before any is
/// written, so a refused call changes nothing.
unsafe fn set_values<S: Slave, T: Copy>(
    c: fmi3Instance,
    func: Func,
    vtype: VarType,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const T,
    n_values: usize,
    convert: impl Fn(T) -> Result<Value, String>,
) -> fmi3Status {
    call::<S>(c, func, |inst| {
        let phase = match set_start(inst, vtype, vr, nvr, values.is_null(), n_values) {
            Ok(Some(phase)) => phase,
            Ok(None) => return fmi3Status::fmi3OK,
            Err(e) => return fail(inst, func, e),
        };
        // Two passes over the arguments, as fmi2's sets: all checked (the first bad one named),
        // then all written, without a buffer.
        let mut at = 0;
        for k in 0..nvr {
            let (first, len) = match set_span(inst, vtype, *vr.add(k), k) {
                Ok(span) => span,
                Err(e) => return fail(inst, func, e),
            };
            for vrn in first..first + len {
                if let Err(e) = inst.table.check_settable(vrn, phase, inst.state.name()) {
                    return fail(inst, func, e);
                }
                let x = match convert(*values.add(at)) {
                    Ok(x) => x,
                    Err(e) => {
                        return fail(inst, func, format!("`{}`: {e}", inst.table.vars[vrn].name))
                    }
                };
                if let Err(e) = inst.table.check_range(vrn, &x) {
                    return fail(inst, func, e);
                }
                at += 1;
            }
        }
        let initializing = inst.state == State::InitializationMode;
        let mut at = 0;
        for k in 0..nvr {
            let Ok((first, len)) = set_span(inst, vtype, *vr.add(k), k) else {
                continue; // refused above
            };
            for vrn in first..first + len {
                let c = inst.table.checks[vrn];
                if let Ok(x) = convert(*values.add(at)) {
                    inst.write_value(c.slot as usize, c.causality, x, initializing);
                }
                at += 1;
            }
        }
        fmi3Status::fmi3OK
    })
}

/// [`set_values`] for numbers ([`Number`]): the same checks in the same order (the first bad
/// value named with the same words), then the same writes, without a [`Value`] per element.
unsafe fn set_numbers<S: Slave, T: Number>(
    c: fmi3Instance,
    func: Func,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const T,
    n_values: usize,
) -> fmi3Status {
    call::<S>(c, func, |inst| {
        let phase = match set_start(inst, T::VTYPE, vr, nvr, values.is_null(), n_values) {
            Ok(Some(phase)) => phase,
            Ok(None) => return fmi3Status::fmi3OK,
            Err(e) => return fail(inst, func, e),
        };
        let mut at = 0;
        for k in 0..nvr {
            let (first, len) = match set_span(inst, T::VTYPE, *vr.add(k), k) {
                Ok(span) => span,
                Err(e) => return fail(inst, func, e),
            };
            for vrn in first..first + len {
                let x = *values.add(at);
                if let Err(e) = inst.table.check_number(vrn, phase, inst.state.name(), x) {
                    return fail(inst, func, e);
                }
                at += 1;
            }
        }
        let initializing = inst.state == State::InitializationMode;
        let mut at = 0;
        for k in 0..nvr {
            let Ok((first, len)) = set_span(inst, T::VTYPE, *vr.add(k), k) else {
                continue; // refused above
            };
            for vrn in first..first + len {
                inst.write_number(vrn, *values.add(at), initializing);
                at += 1;
            }
        }
        fmi3Status::fmi3OK
    })
}

pub unsafe fn set_float64<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    set_numbers::<S, f64>(c, Func::SetFloat64, vr, nvr, values, n_values)
}

pub unsafe fn set_int32<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    set_numbers::<S, i32>(c, Func::SetInt32, vr, nvr, values, n_values)
}

pub unsafe fn set_boolean<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // Read as bytes: any non-zero is true (see `fmi3Boolean`).
    set_values::<S, u8>(
        c,
        Func::SetBoolean,
        VarType::Boolean,
        vr,
        nvr,
        values as *const u8,
        n_values,
        |x| Ok(Value::Boolean(x != 0)),
    )
}

pub unsafe fn set_string<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    set_values::<S, fmi3String>(
        c,
        Func::SetString,
        VarType::String,
        vr,
        nvr,
        values,
        n_values,
        |p| {
            if p.is_null() {
                return Err("string is NULL".into());
            }
            match c_str(p) {
                Some(s) => Ok(Value::String(s.to_string())),
                None => Err("string is not valid UTF-8".into()),
            }
        },
    )
}

/// Get or set of a type no variable of this FMU has: nothing to serve, but the arguments are
/// checked as for the others, and a value reference is refused naming the type it has.
unsafe fn no_such_type<S: Slave>(
    c: fmi3Instance,
    func: Func,
    tname: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values_null: bool,
    n_values: usize,
) -> fmi3Status {
    call::<S>(c, func, |inst| {
        match arrays(nvr, n_values, vr.is_null() || values_null) {
            Ok(true) => return fmi3Status::fmi3OK,
            Ok(false) => {}
            Err(e) => return fail(inst, func, e),
        }
        if nvr == 0 {
            return fail(
                inst,
                func,
                format!("nValues = {n_values}, but no value references"),
            );
        }
        let r = *vr;
        let what = if r == TIME_VR {
            "Float64 `time`".to_string()
        } else {
            match inst.table.var(r) {
                Some(v) => format!(
                    "{} `{}`",
                    type_name(v.vtype),
                    inst.table.array_of(r as usize).map_or(v.name.as_str(), |a| a.name.as_str())
                ),
                None => {
                    return fail(
                        inst,
                        func,
                        format!("unknown value reference {r} (at position 0); this FMU has no {tname} variables"),
                    )
                }
            }
        };
        fail(
            inst,
            func,
            format!(
                "value reference {r} is {what}, not {tname} (this FMU has no {tname} variables)"
            ),
        )
    })
}

/// The getters and setters of the types this FMU has no variables of.
macro_rules! no_such_type {
    ($($get:ident, $set:ident, $ty:ty, $func_get:ident, $func_set:ident, $tname:literal;)*) => {
        $(
            pub unsafe fn $get<S: Slave>(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                values: *mut $ty,
                n_values: usize,
            ) -> fmi3Status {
                no_such_type::<S>(c, Func::$func_get, $tname, vr, nvr, values.is_null(), n_values)
            }

            pub unsafe fn $set<S: Slave>(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                values: *const $ty,
                n_values: usize,
            ) -> fmi3Status {
                no_such_type::<S>(c, Func::$func_set, $tname, vr, nvr, values.is_null(), n_values)
            }
        )*
    };
}

no_such_type! {
    get_float32, set_float32, fmi3Float32, GetFloat32, SetFloat32, "Float32";
    get_int8, set_int8, fmi3Int8, GetInt8, SetInt8, "Int8";
    get_uint8, set_uint8, fmi3UInt8, GetUInt8, SetUInt8, "UInt8";
    get_int16, set_int16, fmi3Int16, GetInt16, SetInt16, "Int16";
    get_uint16, set_uint16, fmi3UInt16, GetUInt16, SetUInt16, "UInt16";
    get_uint32, set_uint32, fmi3UInt32, GetUInt32, SetUInt32, "UInt32";
    get_int64, set_int64, fmi3Int64, GetInt64, SetInt64, "Int64";
    get_uint64, set_uint64, fmi3UInt64, GetUInt64, SetUInt64, "UInt64";
}

pub unsafe fn get_binary<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _sizes: *mut usize,
    values: *mut fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    no_such_type::<S>(
        c,
        Func::GetBinary,
        "Binary",
        vr,
        nvr,
        values.is_null(),
        n_values,
    )
}

pub unsafe fn set_binary<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _sizes: *const usize,
    values: *const fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    no_such_type::<S>(
        c,
        Func::SetBinary,
        "Binary",
        vr,
        nvr,
        values.is_null(),
        n_values,
    )
}

// ---- FMU states (the bodies are the instance's, shared with the FMI 2.0 ABI) -------------

const NAMES: StateNames = StateNames {
    handle: "FMUState",
    size_function: "fmi3SerializedFMUStateSize",
};

/// The status of a shared body's result: OK, or the refusal logged.
fn done<S: Slave>(inst: &Inst<S>, func: Func, r: Result<(), String>) -> fmi3Status {
    match r {
        Ok(()) => fmi3Status::fmi3OK,
        Err(e) => fail(inst, func, e),
    }
}

pub unsafe fn get_fmu_state<S: Slave>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let func = Func::GetFMUState;
    call::<S>(c, func, |inst| {
        let r = inst.get_state(&NAMES, state);
        done(inst, func, r)
    })
}

pub unsafe fn set_fmu_state<S: Slave>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    let func = Func::SetFMUState;
    call::<S>(c, func, |inst| inst.set_state(func, &NAMES, state).into())
}

pub unsafe fn free_fmu_state<S: Slave>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let func = Func::FreeFMUState;
    call::<S>(c, func, |inst| {
        let r = inst.free_state(&NAMES, state);
        done(inst, func, r)
    })
}

pub unsafe fn serialized_fmu_state_size<S: Slave>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    let func = Func::SerializedFMUStateSize;
    call::<S>(c, func, |inst| {
        done(inst, func, inst.state_size(&NAMES, state, size))
    })
}

pub unsafe fn serialize_fmu_state<S: Slave>(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let func = Func::SerializeFMUState;
    call::<S>(c, func, |inst| {
        done(inst, func, inst.serialize_state(&NAMES, state, bytes, size))
    })
}

pub unsafe fn deserialize_fmu_state<S: Slave>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    let func = Func::DeserializeFMUState;
    call::<S>(c, func, |inst| {
        let r = inst.deserialize_state(&NAMES, bytes, size, state);
        done(inst, func, r)
    })
}

// ---- stepping ------------------------------------------------------------------------------

/// Allowed mismatch between the master's `currentCommunicationPoint` and the FMU's time (as in
/// the FMI 2.0 layer: the master adds step sizes in floating point).
fn time_tolerance(t: f64, h: f64) -> f64 {
    1e-9 * t.abs().max(h.abs()).max(1.0)
}

/// `fmi3DoStep`: the model's step over [t, t + h) with the inputs held. This FMU never asks
/// for event handling, never stops the simulation and never returns early: those outputs are
/// false and `lastSuccessfulTime` is t + h (t after a failed step).
pub unsafe fn do_step<S: Slave>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let func = Func::DoStep;
    call::<S>(c, func, |inst| {
        inst.ctx.call(|| {
            format!("fmi3DoStep(currentCommunicationPoint={t}, communicationStepSize={h})")
        });
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return fail(
                inst,
                func,
                "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
            );
        }
        *event_handling_needed = false;
        *terminate_simulation = false;
        *early_return = false;
        *last_successful_time = inst.time;
        if !h.is_finite() || h <= 0.0 {
            return fail(
                inst,
                func,
                format!("communicationStepSize must be finite and > 0, got {h}"),
            );
        }
        if !t.is_finite() || (t - inst.time).abs() > time_tolerance(inst.time, h) {
            return fail(
                inst,
                func,
                format!(
                    "currentCommunicationPoint {t} s does not match the FMU's time {} s",
                    inst.time
                ),
            );
        }
        let Some(slave) = inst.slave.as_mut() else {
            return fail(inst, func, "no model (internal: not initialised)");
        };
        let mut view = View {
            table: &inst.table,
            store: &mut inst.store,
        };
        match slave.do_step(&inst.vars, &mut view, t, h, &mut inst.ctx) {
            Ok(()) => {
                inst.time = t + h;
                *last_successful_time = inst.time;
                inst.last_step_status = fmi2::types::fmi2Status::fmi2OK;
                fmi3Status::fmi3OK
            }
            Err(e) => {
                let s = inst.model_failed(func, e, true);
                inst.last_step_status = s;
                s.into()
            }
        }
    })
}

// ---- what this FMU does not provide --------------------------------------------------------

pub unsafe fn enter_event_mode<S: Slave>(c: fmi3Instance) -> fmi3Status {
    not_provided::<S>(c, Func::EnterEventMode, "hasEventMode=\"false\"")
}

pub unsafe fn enter_step_mode<S: Slave>(c: fmi3Instance) -> fmi3Status {
    not_provided::<S>(c, Func::EnterStepMode, "hasEventMode=\"false\"")
}

pub unsafe fn evaluate_discrete_states<S: Slave>(c: fmi3Instance) -> fmi3Status {
    not_provided::<S>(c, Func::EvaluateDiscreteStates, "hasEventMode=\"false\"")
}

pub unsafe fn update_discrete_states<S: Slave>(
    c: fmi3Instance,
    _need_update: *mut fmi3Boolean,
    _terminate: *mut fmi3Boolean,
    _nominals_changed: *mut fmi3Boolean,
    _values_changed: *mut fmi3Boolean,
    _next_event_defined: *mut fmi3Boolean,
    _next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    not_provided::<S>(c, Func::UpdateDiscreteStates, "hasEventMode=\"false\"")
}

pub unsafe fn get_clock<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _values: *mut fmi3Clock,
) -> fmi3Status {
    not_provided::<S>(c, Func::GetClock, "this FMU has no clocks")
}

pub unsafe fn set_clock<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _values: *const fmi3Clock,
) -> fmi3Status {
    not_provided::<S>(c, Func::SetClock, "this FMU has no clocks")
}

pub unsafe fn get_number_of_variable_dependencies<S: Slave>(
    c: fmi3Instance,
    _vr: fmi3ValueReference,
    _n: *mut usize,
) -> fmi3Status {
    not_provided::<S>(
        c,
        Func::GetNumberOfVariableDependencies,
        "providesPerElementDependencies=\"false\"",
    )
}

pub unsafe fn get_variable_dependencies<S: Slave>(
    c: fmi3Instance,
    _dependent: fmi3ValueReference,
    _ei_dependent: *mut usize,
    _independents: *mut fmi3ValueReference,
    _ei_independents: *mut usize,
    _kinds: *mut fmi3DependencyKind,
    _n: usize,
) -> fmi3Status {
    not_provided::<S>(
        c,
        Func::GetVariableDependencies,
        "providesPerElementDependencies=\"false\"",
    )
}

pub unsafe fn get_directional_derivative<S: Slave>(
    c: fmi3Instance,
    _unknowns: *const fmi3ValueReference,
    _n_unknowns: usize,
    _knowns: *const fmi3ValueReference,
    _n_knowns: usize,
    _seed: *const fmi3Float64,
    _n_seed: usize,
    _sensitivity: *mut fmi3Float64,
    _n_sensitivity: usize,
) -> fmi3Status {
    not_provided::<S>(
        c,
        Func::GetDirectionalDerivative,
        "providesDirectionalDerivatives=\"false\"",
    )
}

pub unsafe fn get_adjoint_derivative<S: Slave>(
    c: fmi3Instance,
    _unknowns: *const fmi3ValueReference,
    _n_unknowns: usize,
    _knowns: *const fmi3ValueReference,
    _n_knowns: usize,
    _seed: *const fmi3Float64,
    _n_seed: usize,
    _sensitivity: *mut fmi3Float64,
    _n_sensitivity: usize,
) -> fmi3Status {
    not_provided::<S>(
        c,
        Func::GetAdjointDerivative,
        "providesAdjointDerivatives=\"false\"",
    )
}

pub unsafe fn enter_configuration_mode<S: Slave>(c: fmi3Instance) -> fmi3Status {
    not_provided::<S>(
        c,
        Func::EnterConfigurationMode,
        "this FMU has no structural parameters",
    )
}

pub unsafe fn exit_configuration_mode<S: Slave>(c: fmi3Instance) -> fmi3Status {
    not_provided::<S>(
        c,
        Func::ExitConfigurationMode,
        "this FMU has no structural parameters",
    )
}

pub unsafe fn get_interval_decimal<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _intervals: *mut fmi3Float64,
    _qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    not_provided::<S>(c, Func::GetIntervalDecimal, "this FMU has no clocks")
}

pub unsafe fn get_interval_fraction<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _counters: *mut fmi3UInt64,
    _resolutions: *mut fmi3UInt64,
    _qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    not_provided::<S>(c, Func::GetIntervalFraction, "this FMU has no clocks")
}

pub unsafe fn get_shift_decimal<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _shifts: *mut fmi3Float64,
) -> fmi3Status {
    not_provided::<S>(c, Func::GetShiftDecimal, "this FMU has no clocks")
}

pub unsafe fn get_shift_fraction<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _counters: *mut fmi3UInt64,
    _resolutions: *mut fmi3UInt64,
) -> fmi3Status {
    not_provided::<S>(c, Func::GetShiftFraction, "this FMU has no clocks")
}

pub unsafe fn set_interval_decimal<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _intervals: *const fmi3Float64,
) -> fmi3Status {
    not_provided::<S>(c, Func::SetIntervalDecimal, "this FMU has no clocks")
}

pub unsafe fn set_interval_fraction<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _counters: *const fmi3UInt64,
    _resolutions: *const fmi3UInt64,
) -> fmi3Status {
    not_provided::<S>(c, Func::SetIntervalFraction, "this FMU has no clocks")
}

pub unsafe fn set_shift_decimal<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _shifts: *const fmi3Float64,
) -> fmi3Status {
    not_provided::<S>(c, Func::SetShiftDecimal, "this FMU has no clocks")
}

pub unsafe fn set_shift_fraction<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _counters: *const fmi3UInt64,
    _resolutions: *const fmi3UInt64,
) -> fmi3Status {
    not_provided::<S>(c, Func::SetShiftFraction, "this FMU has no clocks")
}

pub unsafe fn get_output_derivatives<S: Slave>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _orders: *const fmi3Int32,
    _values: *mut fmi3Float64,
    _n_values: usize,
) -> fmi3Status {
    not_provided::<S>(
        c,
        Func::GetOutputDerivatives,
        "maxOutputDerivativeOrder=\"0\"",
    )
}

/// The Model Exchange and Scheduled Execution functions: no state of a co-simulation
/// instance allows them, so [`call`] refuses them before the body.
macro_rules! other_interface {
    ($($name:ident => $func:ident ($($arg:ident : $ty:ty),*);)*) => {
        $(
            pub unsafe fn $name<S: Slave>(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
                $(let _ = $arg;)*
                call::<S>(c, Func::$func, |_| fmi3Status::fmi3Error)
            }
        )*
    };
}

other_interface! {
    enter_continuous_time_mode => EnterContinuousTimeMode();
    completed_integrator_step => CompletedIntegratorStep(a: fmi3Boolean, b: *mut fmi3Boolean, d: *mut fmi3Boolean);
    set_time => SetTime(t: fmi3Float64);
    set_continuous_states => SetContinuousStates(x: *const fmi3Float64, n: usize);
    get_continuous_state_derivatives => GetContinuousStateDerivatives(x: *mut fmi3Float64, n: usize);
    get_event_indicators => GetEventIndicators(x: *mut fmi3Float64, n: usize);
    get_continuous_states => GetContinuousStates(x: *mut fmi3Float64, n: usize);
    get_nominals_of_continuous_states => GetNominalsOfContinuousStates(x: *mut fmi3Float64, n: usize);
    get_number_of_event_indicators => GetNumberOfEventIndicators(n: *mut usize);
    get_number_of_continuous_states => GetNumberOfContinuousStates(n: *mut usize);
    activate_model_partition => ActivateModelPartition(clock: fmi3ValueReference, t: fmi3Float64);
}
