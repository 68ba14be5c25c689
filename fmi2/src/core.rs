//! The FMU core both ABIs share: the call wrapper (panic catch, instance lookup, state check),
//! the bodies of logging, the mode changes, getting and setting values, FMU states and the
//! step. The FMI 2.0 ABI ([`crate::abi`]) and the FMI 3.0 ABI (the `fmi3` crate) are thin
//! adapters over it: they convert the C arguments and the status, and name their functions;
//! what a call checks, in which order, and what it changes is decided here once, so that the
//! two versions of an FMU behave the same for any master.
//!
//! What differs between the versions is an [`Abi`]: its state machine (the allowed-call table
//! and the states the core moves an instance to), its live-instance registry (a handle of one
//! version is foreign to the other), how a value reference is addressed (FMI 2.0: one scalar
//! per reference; FMI 3.0: arrays as a whole, and `time`) and the words of its messages.
//!
//! Statuses are `fmi2Status` inside the core; the FMI 3.0 adapter converts them
//! (`fmi3Status: From<fmi2Status>`).
//!
//! # Safety
//! The functions taking a handle check it against the ABI's live set before dereferencing it;
//! every other pointer argument is NULL (checked, refused with a message) or valid for the
//! length the standard gives it, as the adapter's caller guarantees.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::instance::{c_str, panic_message, Instance, Registry, StateNames};
use crate::state_machine::{FuncName, Mode};
use crate::types::fmi2Status;
use crate::variables::{Number, SetPhase, Table, Value, VarType, View};
use crate::Slave;
use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What a value reference names in a get or set: `time` (FMI 3.0 only) or `len` consecutive
/// variables from `first` (one, in FMI 2.0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Span {
    Time,
    Vars { first: usize, len: usize },
}

/// One version of the FMI C ABI, as the core needs to know it. Its state machine is its
/// [`Mode`] and [`FuncName`] (the allowed-call table, the states the core moves to).
pub trait Abi: 'static {
    /// The states of its state machine.
    type Mode: Mode;
    /// Its functions (for the state check and the messages), of the same state machine.
    type Func: FuncName<Mode = Self::Mode>;
    /// How its messages name the FMU-state handle and the size function.
    const NAMES: StateNames;

    /// What value reference `r` (at position `k` of the call) names as a `vtype`, or why it
    /// names nothing of that type.
    fn span(table: &Table, vtype: VarType, r: u32, k: usize) -> Result<Span, String>;
    /// The refusal of a get or set whose arrays are NULL.
    fn null_arrays(nvr: usize, n_values: usize) -> String;
}

/// An instance of model `S` served through ABI `A`.
pub type Inst<A, S> = Instance<S, <A as Abi>::Mode>;

/// The live instances of this library, each with its type: model and ABI (an FMI 2.0
/// component is a foreign handle to the FMI 3.0 functions, and the other way round).
static LIVE: Registry = Registry::new();

/// The instance behind handle `c`, if it is a live instance of `A` and `S`.
///
/// # Safety
/// `c` is checked against the live set before it is dereferenced.
pub unsafe fn instance<'a, A: Abi, S: Slave>(c: *mut c_void) -> Option<&'a mut Inst<A, S>> {
    LIVE.get::<Inst<A, S>>(c)
}

/// Run `f` on the instance behind `c` if it exists and `func` is allowed in its state. A
/// panic becomes `fmi2Fatal` (the instance fatal, the panic logged), a warning logged during
/// `f` makes an OK a warning.
pub unsafe fn call<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    f: impl FnOnce(&mut Inst<A, S>) -> fmi2Status,
) -> fmi2Status {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = instance::<A, S>(c) else {
            // Nobody to log through: the handle is not one of ours.
            return fmi2Status::fmi2Error;
        };
        if !func.is_allowed_in(inst.state) {
            return inst.fail(func, func.refusal(inst.state));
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
            if let Some(inst) = instance::<A, S>(c) {
                inst.state = <A::Mode as Mode>::FATAL;
                inst.ctx.fatal(&format!(
                    "{}: internal error (panic: {})",
                    func.name(),
                    panic_message(&*p)
                ));
            }
            fmi2Status::fmi2Fatal
        }
    }
}

/// A function this FMU does not provide: allowed by the state machine where the standard
/// allows it, then refused saying which capability of the description is off.
pub unsafe fn not_provided<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    why: &str,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        inst.fail(func, format!("not provided ({why})"))
    })
}

// ---- instances and logging -------------------------------------------------------------------

/// Hand a new instance to the master: registered as live, its handle returned.
pub fn register<A: Abi, S: Slave>(inst: Box<Inst<A, S>>) -> *mut c_void {
    let p = Box::into_raw(inst);
    LIVE.register::<Inst<A, S>>(p as usize);
    p as *mut c_void
}

/// The identity checks of an instantiation: a named instance, and the GUID (FMI 2.0) or
/// instantiation token (FMI 3.0, `token` names both the argument and the thing) of the
/// description the master read, which must be this build's.
pub unsafe fn check_identity<A: Abi, S: Slave>(
    inst: &Inst<A, S>,
    instance_name: *const c_char,
    given: *const c_char,
    (token, argument): (&str, &str),
) -> Result<(), String> {
    if c_str(instance_name).is_none_or(str::is_empty) {
        return Err("instanceName is NULL or empty".into());
    }
    match c_str(given) {
        Some(g) if g == inst.guid => Ok(()),
        Some(g) => Err(format!(
            "{token} {g} does not match this FMU's {} (modelDescription.xml from another build?)",
            inst.guid
        )),
        None => Err(format!("{argument} is NULL")),
    }
}

/// `FreeInstance`: the instance and every FMU state it handed out are freed.
pub unsafe fn free_instance<A: Abi, S: Slave>(c: *mut c_void, func: A::Func) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = instance::<A, S>(c) else {
            return;
        };
        if !func.is_allowed_in(inst.state) {
            inst.fail(func, func.refusal(inst.state));
            return;
        }
        inst.ctx.call(|| format!("{}()", func.name()));
        if LIVE.unregister(c as usize) {
            Inst::<A, S>::free(c);
        }
    }));
}

/// `SetDebugLogging`: the categories are checked (NULL, UTF-8) before any is set; unknown
/// names are refused, the known ones of the same call set.
pub unsafe fn set_debug_logging<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        if n > 0 && categories.is_null() {
            return inst.fail(func, format!("categories is NULL but nCategories = {n}"));
        }
        let mut names = Vec::with_capacity(n);
        for k in 0..n {
            match c_str(*categories.add(k)) {
                Some(s) => names.push(s.to_string()),
                None => return inst.fail(func, format!("category {k} is NULL or not UTF-8")),
            }
        }
        let unknown = inst.ctx.set_logging(logging_on, &names);
        if unknown.is_empty() {
            fmi2Status::fmi2OK
        } else {
            let known = inst.ctx.categories().join(", ");
            inst.fail(
                func,
                format!("unknown log categories {unknown:?} (known: {known}); the others were set"),
            )
        }
    })
}

// ---- mode changes ----------------------------------------------------------------------------

/// Run `f` after logging the call (category `logFmiCall`) as `name()` or `name(args)`.
unsafe fn traced<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    args: impl FnOnce() -> String,
    f: impl FnOnce(&mut Inst<A, S>) -> fmi2Status,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        inst.ctx.call(|| format!("{}({})", func.name(), args()));
        f(inst)
    })
}

fn set_start_time<A: Abi, S: Slave>(
    inst: &mut Inst<A, S>,
    func: A::Func,
    start: f64,
) -> fmi2Status {
    if !start.is_finite() {
        return inst.fail(func, format!("startTime must be finite, got {start}"));
    }
    inst.time = start;
    fmi2Status::fmi2OK
}

/// The start time of the experiment alone (FMI 2.0's `SetupExperiment`).
pub unsafe fn setup_experiment<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    start: f64,
) -> fmi2Status {
    let args = || format!("startTime={start}");
    traced::<A, S>(c, func, args, |inst| {
        set_start_time::<A, S>(inst, func, start)
    })
}

/// Into initialisation mode, with the start time where the ABI gives it here (FMI 3.0): the
/// model is built (again) before the next output is read.
pub unsafe fn enter_initialization_mode<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    start: Option<f64>,
) -> fmi2Status {
    let args = || start.map(|t| format!("startTime={t}")).unwrap_or_default();
    traced::<A, S>(c, func, args, |inst| {
        if let Some(t) = start {
            let s = set_start_time::<A, S>(inst, func, t);
            if s != fmi2Status::fmi2OK {
                return s;
            }
        }
        inst.state = <A::Mode as Mode>::INITIALIZATION;
        inst.stale = true;
        fmi2Status::fmi2OK
    })
}

/// Out of initialisation mode: the model built from the parameters set, then stepping.
pub unsafe fn exit_initialization_mode<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
) -> fmi2Status {
    traced::<A, S>(c, func, String::new, |inst| {
        match inst.ensure_initialized(func) {
            Ok(()) => {
                inst.state = <A::Mode as Mode>::STEPPING;
                fmi2Status::fmi2OK
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn terminate<A: Abi, S: Slave>(c: *mut c_void, func: A::Func) -> fmi2Status {
    traced::<A, S>(c, func, String::new, |inst| {
        inst.state = <A::Mode as Mode>::TERMINATED;
        fmi2Status::fmi2OK
    })
}

/// `Reset`: the start values back, the model dropped, as after instantiation.
pub unsafe fn reset<A: Abi, S: Slave>(c: *mut c_void, func: A::Func) -> fmi2Status {
    traced::<A, S>(c, func, String::new, |inst| {
        inst.store = inst.table.start_store();
        inst.slave = None;
        inst.stale = true;
        inst.time = 0.0;
        inst.last_step_status = fmi2Status::fmi2OK;
        inst.state = <A::Mode as Mode>::INSTANTIATED;
        fmi2Status::fmi2OK
    })
}

// ---- getting and setting values --------------------------------------------------------------

/// The arrays of a get or set: `Ok(true)` when there is nothing to do, the refusal when an
/// array that is needed is NULL.
pub fn arrays<A: Abi>(nvr: usize, n_values: usize, a_null: bool) -> Result<bool, String> {
    if nvr == 0 && n_values == 0 {
        Ok(true)
    } else if a_null {
        Err(A::null_arrays(nvr, n_values))
    } else {
        Ok(false)
    }
}

/// That the value references ask for `n_values` values in all, or why they cannot be served.
unsafe fn count_values<A: Abi>(
    table: &Table,
    vtype: VarType,
    vr: *const u32,
    nvr: usize,
    n_values: usize,
) -> Result<(), String> {
    let mut total = 0usize;
    for k in 0..nvr {
        total += match A::span(table, vtype, *vr.add(k), k)? {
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

/// The body of every get: pointers, value references and `n_values` checked before any value
/// is written; in initialisation mode the outputs are brought up to date first. `time` gives
/// the value of `time` where the type has one; `read` the value in a store slot.
pub unsafe fn get_values<A: Abi, S: Slave, T>(
    c: *mut c_void,
    func: A::Func,
    vtype: VarType,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    n_values: usize,
    time: impl Fn(f64) -> Option<T>,
    mut read: impl FnMut(&mut Inst<A, S>, usize) -> T,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        match arrays::<A>(nvr, n_values, vr.is_null() || values.is_null()) {
            Ok(true) => return fmi2Status::fmi2OK,
            Ok(false) => {}
            Err(e) => return inst.fail(func, e),
        }
        if let Err(e) = count_values::<A>(&inst.table, vtype, vr, nvr, n_values) {
            return inst.fail(func, e);
        }
        if inst.state == <A::Mode as Mode>::INITIALIZATION {
            if let Err(s) = inst.ensure_initialized(func) {
                return s;
            }
        }
        let mut at = 0;
        for k in 0..nvr {
            match A::span(&inst.table, vtype, *vr.add(k), k) {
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
                Err(e) => return inst.fail(func, e),
            }
        }
        fmi2Status::fmi2OK
    })
}

/// Get reals (with `time`, where the ABI addresses it).
pub unsafe fn get_reals<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> fmi2Status {
    let vtype = VarType::Real;
    get_values::<A, S, f64>(c, func, vtype, vr, nvr, values, n_values, Some, |i, s| {
        i.store.reals[s]
    })
}

/// Get integers.
pub unsafe fn get_integers<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    vr: *const u32,
    nvr: usize,
    values: *mut i32,
    n_values: usize,
) -> fmi2Status {
    let vtype = VarType::Integer;
    get_values::<A, S, i32>(
        c,
        func,
        vtype,
        vr,
        nvr,
        values,
        n_values,
        |_| None,
        |i, s| i.store.integers[s],
    )
}

/// Get booleans as the ABI's boolean type (`fmi2Boolean` is an int, `fmi3Boolean` a bool).
pub unsafe fn get_booleans<A: Abi, S: Slave, T: From<bool>>(
    c: *mut c_void,
    func: A::Func,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    n_values: usize,
) -> fmi2Status {
    let vtype = VarType::Boolean;
    get_values::<A, S, T>(
        c,
        func,
        vtype,
        vr,
        nvr,
        values,
        n_values,
        |_| None,
        |i, s| T::from(i.store.booleans[s]),
    )
}

/// Get strings: pointers into the instance's buffer, valid until its next call.
pub unsafe fn get_strings<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    vr: *const u32,
    nvr: usize,
    values: *mut *const c_char,
    n_values: usize,
) -> fmi2Status {
    if let Some(inst) = instance::<A, S>(c) {
        inst.string_buf.clear();
    }
    get_values::<A, S, *const c_char>(
        c,
        func,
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

/// The phase a set happens in, from the instance's state.
fn phase<A: Abi>(state: A::Mode) -> SetPhase {
    if state == <A::Mode as Mode>::INSTANTIATED {
        SetPhase::Instantiated
    } else if state == <A::Mode as Mode>::INITIALIZATION {
        SetPhase::Initialization
    } else {
        SetPhase::Stepping
    }
}

/// The start of every set: the phase, `None` when there is nothing to set, or why the arrays
/// or `n_values` are refused.
unsafe fn set_start<A: Abi, S: Slave>(
    inst: &Inst<A, S>,
    vtype: VarType,
    vr: *const u32,
    nvr: usize,
    values_null: bool,
    n_values: usize,
) -> Result<Option<SetPhase>, String> {
    if arrays::<A>(nvr, n_values, vr.is_null() || values_null)? {
        return Ok(None);
    }
    count_values::<A>(&inst.table, vtype, vr, nvr, n_values)?;
    Ok(Some(phase::<A>(inst.state)))
}

/// The variables value reference `r` (position `k`) sets, first and count, or why it cannot
/// be set (not of this type, `time`, an element of an array addressed alone).
fn set_span<A: Abi>(
    table: &Table,
    vtype: VarType,
    r: u32,
    k: usize,
) -> Result<(usize, usize), String> {
    match A::span(table, vtype, r, k)? {
        Span::Vars { first, len } => Ok((first, len)),
        Span::Time => Err("`time` (causality independent) cannot be set".into()),
    }
}

/// The body of the sets of booleans and strings: pointers, value references, `n_values`,
/// phase, causality/variability, conversion and range; all values are checked before any is
/// written, so a refused call changes nothing.
pub unsafe fn set_values<A: Abi, S: Slave, T: Copy>(
    c: *mut c_void,
    func: A::Func,
    vtype: VarType,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: usize,
    convert: impl Fn(T) -> Result<Value, String>,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        let phase = match set_start::<A, S>(inst, vtype, vr, nvr, values.is_null(), n_values) {
            Ok(Some(phase)) => phase,
            Ok(None) => return fmi2Status::fmi2OK,
            Err(e) => return inst.fail(func, e),
        };
        // Two passes over the arguments (no buffer: a step's sets allocate nothing), the first
        // checking all, in the order a refusal names the first bad one.
        let mut at = 0;
        for k in 0..nvr {
            let (first, len) = match set_span::<A>(&inst.table, vtype, *vr.add(k), k) {
                Ok(span) => span,
                Err(e) => return inst.fail(func, e),
            };
            for vrn in first..first + len {
                if let Err(e) = inst.table.check_settable(vrn, phase, inst.state.name()) {
                    return inst.fail(func, e);
                }
                let x = match convert(*values.add(at)) {
                    Ok(x) => x,
                    Err(e) => {
                        return inst.fail(func, format!("`{}`: {e}", inst.table.vars[vrn].name))
                    }
                };
                if let Err(e) = inst.table.check_range(vrn, &x) {
                    return inst.fail(func, e);
                }
                at += 1;
            }
        }
        let initializing = inst.state == <A::Mode as Mode>::INITIALIZATION;
        let mut at = 0;
        for k in 0..nvr {
            let Ok((first, len)) = set_span::<A>(&inst.table, vtype, *vr.add(k), k) else {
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
        fmi2Status::fmi2OK
    })
}

/// [`set_values`] for numbers ([`Number`]): the same checks in the same order (the first bad
/// value named with the same words), then the same writes, without a [`Value`] per element.
pub unsafe fn set_numbers<A: Abi, S: Slave, T: Number>(
    c: *mut c_void,
    func: A::Func,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: usize,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        let phase = match set_start::<A, S>(inst, T::VTYPE, vr, nvr, values.is_null(), n_values) {
            Ok(Some(phase)) => phase,
            Ok(None) => return fmi2Status::fmi2OK,
            Err(e) => return inst.fail(func, e),
        };
        let mut at = 0;
        for k in 0..nvr {
            let (first, len) = match set_span::<A>(&inst.table, T::VTYPE, *vr.add(k), k) {
                Ok(span) => span,
                Err(e) => return inst.fail(func, e),
            };
            for vrn in first..first + len {
                let x = *values.add(at);
                if let Err(e) = inst.table.check_number(vrn, phase, inst.state.name(), x) {
                    return inst.fail(func, e);
                }
                at += 1;
            }
        }
        let initializing = inst.state == <A::Mode as Mode>::INITIALIZATION;
        let mut at = 0;
        for k in 0..nvr {
            let Ok((first, len)) = set_span::<A>(&inst.table, T::VTYPE, *vr.add(k), k) else {
                continue; // refused above
            };
            for vrn in first..first + len {
                inst.write_number(vrn, *values.add(at), initializing);
                at += 1;
            }
        }
        fmi2Status::fmi2OK
    })
}

/// Set booleans given as the ABI's boolean type read as an integer: any non-zero is true.
pub unsafe fn set_booleans<A: Abi, S: Slave, T: Copy + PartialEq + Default>(
    c: *mut c_void,
    func: A::Func,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: usize,
) -> fmi2Status {
    let vtype = VarType::Boolean;
    set_values::<A, S, T>(c, func, vtype, vr, nvr, values, n_values, |x| {
        Ok(Value::Boolean(x != T::default()))
    })
}

/// Set strings: each NULL-checked and UTF-8-checked, as a value.
pub unsafe fn set_strings<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    vr: *const u32,
    nvr: usize,
    values: *const *const c_char,
    n_values: usize,
) -> fmi2Status {
    set_values::<A, S, *const c_char>(c, func, VarType::String, vr, nvr, values, n_values, |p| {
        if p.is_null() {
            return Err("string is NULL".into());
        }
        match c_str(p) {
            Some(s) => Ok(Value::String(s.to_string())),
            None => Err("string is not valid UTF-8".into()),
        }
    })
}

// ---- FMU states ------------------------------------------------------------------------------

/// The status of a body's result: OK, or the refusal logged.
fn done<A: Abi, S: Slave>(inst: &Inst<A, S>, func: A::Func, r: Result<(), String>) -> fmi2Status {
    match r {
        Ok(()) => fmi2Status::fmi2OK,
        Err(e) => inst.fail(func, e),
    }
}

pub unsafe fn get_fmu_state<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    state: *mut *mut c_void,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        let r = inst.get_state(&A::NAMES, state);
        done::<A, S>(inst, func, r)
    })
}

pub unsafe fn set_fmu_state<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    state: *mut c_void,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| inst.set_state(func, &A::NAMES, state))
}

pub unsafe fn free_fmu_state<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    state: *mut *mut c_void,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        let r = inst.free_state(&A::NAMES, state);
        done::<A, S>(inst, func, r)
    })
}

pub unsafe fn serialized_fmu_state_size<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    state: *mut c_void,
    size: *mut usize,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        done::<A, S>(inst, func, inst.state_size(&A::NAMES, state, size))
    })
}

pub unsafe fn serialize_fmu_state<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        done::<A, S>(
            inst,
            func,
            inst.serialize_state(&A::NAMES, state, bytes, size),
        )
    })
}

pub unsafe fn deserialize_fmu_state<A: Abi, S: Slave>(
    c: *mut c_void,
    func: A::Func,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> fmi2Status {
    call::<A, S>(c, func, |inst| {
        let r = inst.deserialize_state(&A::NAMES, bytes, size, state);
        done::<A, S>(inst, func, r)
    })
}

// ---- stepping --------------------------------------------------------------------------------

/// Allowed mismatch between the master's `currentCommunicationPoint` and the FMU's time: the
/// master adds step sizes in floating point, so exact equality would be too strict.
fn time_tolerance(t: f64, h: f64) -> f64 {
    1e-9 * t.abs().max(h.abs()).max(1.0)
}

/// The body of `DoStep`: the model's step over [t, t + h) with the inputs held, after the
/// step size and the communication point are checked. A failed step moves the instance to
/// `error` or `fatal` and is what `last_step_status` reports.
pub fn do_step<A: Abi, S: Slave>(
    inst: &mut Inst<A, S>,
    func: A::Func,
    t: f64,
    h: f64,
) -> fmi2Status {
    inst.ctx.call(|| {
        format!(
            "{}(currentCommunicationPoint={t}, communicationStepSize={h})",
            func.name()
        )
    });
    if !h.is_finite() || h <= 0.0 {
        return inst.fail(
            func,
            format!("communicationStepSize must be finite and > 0, got {h}"),
        );
    }
    if !t.is_finite() || (t - inst.time).abs() > time_tolerance(inst.time, h) {
        return inst.fail(
            func,
            format!(
                "currentCommunicationPoint {t} s does not match the FMU's time {} s",
                inst.time
            ),
        );
    }
    let Some(slave) = inst.slave.as_mut() else {
        return inst.fail(func, "no model (internal: not initialised)");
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
            let s = inst.model_failed(func, e, true);
            inst.last_step_status = s;
            s
        }
    }
}
