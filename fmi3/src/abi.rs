//! The FMI 3.0 Co-Simulation functions: thin adapters over the FMU core of the `fmi2` crate
//! ([`fmi2::core`]), which the FMI 2.0 functions of the same library share.
//! [`crate::export_fmu!`] emits the C symbols that call these.
//!
//! What is FMI 3.0's own stays here: [`Fmi3`], the version as the core sees it (its state
//! machine, its registry of live instances, arrays addressed as a whole and `time`, the words
//! of its messages); the three instantiation functions; the out-arguments of `fmi3DoStep`; the
//! getters and setters of the types this FMU has no variables of, and the functions of the
//! interfaces and capabilities it does not provide. Every other body is the core's: a null,
//! freed or foreign handle (an FMI 2.0 component included) is refused, never dereferenced; the
//! state machine is checked before any model code runs, then the arguments; a refused call
//! leaves the instance as it was, returns `fmi3Error` and logs the function, the state and
//! what was wrong; no panic crosses the ABI.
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
use fmi2::core::{self, Abi, Span};
use fmi2::instance::{c_str, Instance, Sink, StateNames};
use fmi2::types::fmi2Status;
use fmi2::variables::{Table, VarType};
use fmi2::Slave;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

type Inst<S> = Instance<S, State>;

/// FMI 3.0 as the core sees it.
pub struct Fmi3;

impl Abi for Fmi3 {
    type Mode = State;
    type Func = Func;
    const NAMES: StateNames = StateNames {
        handle: "FMUState",
        size_function: "fmi3SerializedFMUStateSize",
    };

    /// `time`, a scalar, or a whole array by its first element's reference.
    fn span(table: &Table, vtype: VarType, r: u32, k: usize) -> Result<Span, String> {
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
        let Some(v) = table.var(r) else {
            return Err(format!(
                "unknown value reference {r} (at position {k}); see modelDescription.xml"
            ));
        };
        let (first, len, name) = match table.array_of(r as usize) {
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

    fn null_arrays(nvr: usize, n_values: usize) -> String {
        format!(
            "valueReferences or values is NULL with nValueReferences = {nvr}, nValues = {n_values}"
        )
    }
}

/// Run `f` on the instance behind `c` if it exists and `func` is allowed in its state.
unsafe fn call<S: Slave>(
    c: fmi3Instance,
    func: Func,
    f: impl FnOnce(&mut Inst<S>) -> fmi2Status,
) -> fmi3Status {
    core::call::<Fmi3, S>(c, func, f).into()
}

/// A function this FMU does not provide: allowed by the state machine where the standard
/// allows it, then refused saying which capability of the description is off.
unsafe fn not_provided<S: Slave>(c: fmi3Instance, func: Func, why: &str) -> fmi3Status {
    core::not_provided::<Fmi3, S>(c, func, why).into()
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
    core::set_debug_logging::<Fmi3, S>(c, Func::SetDebugLogging, logging_on, n, categories).into()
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
        let token_names = ("instantiationToken", "instantiationToken");
        if let Err(e) = core::check_identity::<Fmi3, S>(&inst, instance_name, token, token_names) {
            return refuse(e);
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
        core::register::<Fmi3, S>(inst)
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
    core::free_instance::<Fmi3, S>(c, Func::FreeInstance)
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
    core::enter_initialization_mode::<Fmi3, S>(c, func, Some(start)).into()
}

pub unsafe fn exit_initialization_mode<S: Slave>(c: fmi3Instance) -> fmi3Status {
    core::exit_initialization_mode::<Fmi3, S>(c, Func::ExitInitializationMode).into()
}

pub unsafe fn terminate<S: Slave>(c: fmi3Instance) -> fmi3Status {
    core::terminate::<Fmi3, S>(c, Func::Terminate).into()
}

pub unsafe fn reset<S: Slave>(c: fmi3Instance) -> fmi3Status {
    core::reset::<Fmi3, S>(c, Func::Reset).into()
}

// ---- getting and setting values ------------------------------------------------------------

pub unsafe fn get_float64<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    core::get_reals::<Fmi3, S>(c, Func::GetFloat64, vr, nvr, values, n_values).into()
}

pub unsafe fn get_int32<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    core::get_integers::<Fmi3, S>(c, Func::GetInt32, vr, nvr, values, n_values).into()
}

pub unsafe fn get_boolean<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    core::get_booleans::<Fmi3, S, bool>(c, Func::GetBoolean, vr, nvr, values, n_values).into()
}

pub unsafe fn get_string<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    core::get_strings::<Fmi3, S>(c, Func::GetString, vr, nvr, values, n_values).into()
}

pub unsafe fn set_float64<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    core::set_numbers::<Fmi3, S, f64>(c, Func::SetFloat64, vr, nvr, values, n_values).into()
}

pub unsafe fn set_int32<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    core::set_numbers::<Fmi3, S, i32>(c, Func::SetInt32, vr, nvr, values, n_values).into()
}

pub unsafe fn set_boolean<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // Read as bytes: any non-zero is true (see `fmi3Boolean`).
    let bytes = values as *const u8;
    core::set_booleans::<Fmi3, S, u8>(c, Func::SetBoolean, vr, nvr, bytes, n_values).into()
}

pub unsafe fn set_string<S: Slave>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    core::set_strings::<Fmi3, S>(c, Func::SetString, vr, nvr, values, n_values).into()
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
        match core::arrays::<Fmi3>(nvr, n_values, vr.is_null() || values_null) {
            Ok(true) => return fmi2Status::fmi2OK,
            Ok(false) => {}
            Err(e) => return inst.fail(func, e),
        }
        if nvr == 0 {
            return inst.fail(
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
                    return inst.fail(func,
                        format!("unknown value reference {r} (at position 0); this FMU has no {tname} variables"),
                    )
                }
            }
        };
        inst.fail(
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

// ---- FMU states ----------------------------------------------------------------------------

pub unsafe fn get_fmu_state<S: Slave>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    core::get_fmu_state::<Fmi3, S>(c, Func::GetFMUState, state).into()
}

pub unsafe fn set_fmu_state<S: Slave>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    core::set_fmu_state::<Fmi3, S>(c, Func::SetFMUState, state).into()
}

pub unsafe fn free_fmu_state<S: Slave>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    core::free_fmu_state::<Fmi3, S>(c, Func::FreeFMUState, state).into()
}

pub unsafe fn serialized_fmu_state_size<S: Slave>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    core::serialized_fmu_state_size::<Fmi3, S>(c, Func::SerializedFMUStateSize, state, size).into()
}

pub unsafe fn serialize_fmu_state<S: Slave>(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    core::serialize_fmu_state::<Fmi3, S>(c, Func::SerializeFMUState, state, bytes, size).into()
}

pub unsafe fn deserialize_fmu_state<S: Slave>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    core::deserialize_fmu_state::<Fmi3, S>(c, Func::DeserializeFMUState, bytes, size, state).into()
}

// ---- stepping ------------------------------------------------------------------------------

/// `fmi3DoStep`: the core's step over [t, t + h) with the inputs held. This FMU never asks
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
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return inst.fail(func,
                "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
            );
        }
        *event_handling_needed = false;
        *terminate_simulation = false;
        *early_return = false;
        let status = core::do_step::<Fmi3, S>(inst, func, t, h);
        *last_successful_time = inst.time;
        status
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
                call::<S>(c, Func::$func, |_| fmi2Status::fmi2Error)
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
