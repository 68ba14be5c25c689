//! The FMI 2.0 Co-Simulation functions: thin adapters over the FMU [`core`](crate::core),
//! which both ABIs share. [`crate::export_fmu!`] emits the C symbols that call these.
//!
//! What is FMI 2.0's own stays here: [`Fmi2`], the version as the core sees it (its state
//! machine, its registry of live components, one scalar per value reference and the words of
//! its messages); `fmi2Instantiate` with its callbacks and resource URI; `fmi2SetupExperiment`;
//! the status functions. Every other body is the core's: a refused call leaves the instance as
//! it was, returns `fmi2Error` and logs the function, the state and what was wrong; no panic
//! crosses the ABI.
//!
//! # Safety
//! Each function is the body of the FMI function of the same name and has its contract: every
//! pointer argument is either NULL (checked, refused with a message) or valid for the length the
//! standard gives it (`nvr` elements, `size` bytes, a NUL-terminated string).
#![allow(clippy::missing_safety_doc)]

use crate::core::{self, Abi, Span};
use crate::instance::{c_str, Instance, Sink, StateNames};
use crate::state_machine::{Func, State};
use crate::types::*;
use crate::variables::{Table, VarType};
use crate::Slave;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// FMI 2.0 as the core sees it.
pub struct Fmi2;

impl Abi for Fmi2 {
    type Mode = State;
    type Func = Func;
    const NAMES: StateNames = StateNames {
        handle: "FMUstate",
        size_function: "fmi2SerializedFMUstateSize",
    };

    /// One scalar per value reference: an array's elements are addressed one by one.
    fn span(table: &Table, vtype: VarType, r: u32, k: usize) -> Result<Span, String> {
        match table.checks.get(r as usize) {
            Some(c) if c.vtype == vtype => Ok(Span::Vars {
                first: r as usize,
                len: 1,
            }),
            _ => Err(unknown_or_other_type(table, r, k, vtype)),
        }
    }

    fn null_arrays(nvr: usize, _n_values: usize) -> String {
        format!("vr or value is NULL with nvr = {nvr}")
    }
}

/// Run `f` on the component behind `c` if it exists and `func` is allowed in its state.
unsafe fn call<S: Slave>(
    c: fmi2Component,
    func: Func,
    f: impl FnOnce(&mut Instance<S>) -> fmi2Status,
) -> fmi2Status {
    core::call::<Fmi2, S>(c, func, f)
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
    core::set_debug_logging::<Fmi2, S>(
        c,
        Func::SetDebugLogging,
        logging_on != fmi2False,
        n,
        categories,
    )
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
        let (table, vars) = crate::description::table_of::<S>();
        let guid = crate::description::guid::<S>(&table);
        let mut inst = Box::new(Instance::<S>::with_sink(
            if name.is_empty() { "?" } else { name },
            Sink::Fmi2(callbacks),
            logging_on != fmi2False,
            resource_dir
                .clone()
                .and_then(Result::ok)
                .map(std::path::PathBuf::from),
            (table, vars),
            guid,
        ));
        let refuse = |msg: String| -> fmi2Component {
            inst.fail(Func::Instantiate, msg);
            std::ptr::null_mut()
        };
        if fmu_type != fmi2Type::CO_SIMULATION {
            return refuse(format!("fmuType {} requested, this FMU implements Co-Simulation only (fmi2CoSimulation = 1)", fmu_type.0));
        }
        if let Err(e) =
            core::check_identity::<Fmi2, S>(&inst, instance_name, fmu_guid, ("GUID", "fmuGUID"))
        {
            return refuse(e);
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
        core::register::<Fmi2, S>(inst)
    }));
    r.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<S: Slave>(c: fmi2Component) {
    core::free_instance::<Fmi2, S>(c, Func::FreeInstance)
}

pub unsafe fn setup_experiment<S: Slave>(
    c: fmi2Component,
    _tol_defined: fmi2Boolean,
    _tol: fmi2Real,
    start: fmi2Real,
    _stop_defined: fmi2Boolean,
    _stop: fmi2Real,
) -> fmi2Status {
    core::setup_experiment::<Fmi2, S>(c, Func::SetupExperiment, start)
}

pub unsafe fn enter_initialization_mode<S: Slave>(c: fmi2Component) -> fmi2Status {
    core::enter_initialization_mode::<Fmi2, S>(c, Func::EnterInitializationMode, None)
}

pub unsafe fn exit_initialization_mode<S: Slave>(c: fmi2Component) -> fmi2Status {
    core::exit_initialization_mode::<Fmi2, S>(c, Func::ExitInitializationMode)
}

pub unsafe fn terminate<S: Slave>(c: fmi2Component) -> fmi2Status {
    core::terminate::<Fmi2, S>(c, Func::Terminate)
}

pub unsafe fn reset<S: Slave>(c: fmi2Component) -> fmi2Status {
    core::reset::<Fmi2, S>(c, Func::Reset)
}

// ---- getting and setting values (one value per reference: nValues = nvr) -----------------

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
    core::get_reals::<Fmi2, S>(c, Func::GetReal, vr, nvr, value, nvr)
}

pub unsafe fn get_integer<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    core::get_integers::<Fmi2, S>(c, Func::GetInteger, vr, nvr, value, nvr)
}

pub unsafe fn get_boolean<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    core::get_booleans::<Fmi2, S, fmi2Boolean>(c, Func::GetBoolean, vr, nvr, value, nvr)
}

pub unsafe fn get_string<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    core::get_strings::<Fmi2, S>(c, Func::GetString, vr, nvr, value, nvr)
}

pub unsafe fn set_real<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    core::set_numbers::<Fmi2, S, f64>(c, Func::SetReal, vr, nvr, value, nvr)
}

pub unsafe fn set_integer<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    core::set_numbers::<Fmi2, S, i32>(c, Func::SetInteger, vr, nvr, value, nvr)
}

pub unsafe fn set_boolean<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    core::set_booleans::<Fmi2, S, fmi2Boolean>(c, Func::SetBoolean, vr, nvr, value, nvr)
}

pub unsafe fn set_string<S: Slave>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    core::set_strings::<Fmi2, S>(c, Func::SetString, vr, nvr, value, nvr)
}

// ---- FMU states ----------------------------------------------------------------------------

pub unsafe fn get_fmu_state<S: Slave>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    core::get_fmu_state::<Fmi2, S>(c, Func::GetFMUstate, state)
}

pub unsafe fn set_fmu_state<S: Slave>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    core::set_fmu_state::<Fmi2, S>(c, Func::SetFMUstate, state)
}

pub unsafe fn free_fmu_state<S: Slave>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    core::free_fmu_state::<Fmi2, S>(c, Func::FreeFMUstate, state)
}

pub unsafe fn serialized_fmu_state_size<S: Slave>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    core::serialized_fmu_state_size::<Fmi2, S>(c, Func::SerializedFMUstateSize, state, size)
}

pub unsafe fn serialize_fmu_state<S: Slave>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let func = Func::SerializeFMUstate;
    core::serialize_fmu_state::<Fmi2, S>(c, func, state, bytes as *mut u8, size)
}

pub unsafe fn deserialize_fmu_state<S: Slave>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let func = Func::DeSerializeFMUstate;
    core::deserialize_fmu_state::<Fmi2, S>(c, func, bytes as *const u8, size, state)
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
    let why = "providesDirectionalDerivative=\"false\"";
    core::not_provided::<Fmi2, S>(c, Func::GetDirectionalDerivative, why)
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
    let why = "maxOutputDerivativeOrder=\"0\"";
    core::not_provided::<Fmi2, S>(c, Func::GetRealOutputDerivatives, why)
}

// ---- stepping ------------------------------------------------------------------------------

pub unsafe fn do_step<S: Slave>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    let func = Func::DoStep;
    call::<S>(c, func, |inst| core::do_step::<Fmi2, S>(inst, func, t, h))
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
