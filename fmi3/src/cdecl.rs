//! The C header of the exported FMI 3.0 functions, derived from their Rust signatures with the
//! FMI 2.0 layer's [`fmi2::cdecl::prototype`], so that a C compiler checks them against the
//! official `fmi3Functions.h` (`tests/test_c_abi.py`), plus static assertions on the sizes of
//! the types the C side defines.

/// The header: the prototypes, then the sizes of `fmi3Status` and `fmi3Boolean` as the Rust
/// side has them.
pub fn header(prototypes: &[String]) -> String {
    use std::mem::size_of;
    let mut s = String::from(
        "/* Generated from the Rust signatures of the fmi3 crate; see fmi3/src/cdecl.rs. */\n#include <stddef.h>\n#include <stdbool.h>\n",
    );
    for p in prototypes {
        s.push_str(p);
        s.push('\n');
    }
    for (t, n) in [
        ("fmi3Status", size_of::<crate::types::fmi3Status>()),
        ("fmi3Boolean", size_of::<crate::types::fmi3Boolean>()),
        ("fmi3Int8", size_of::<crate::types::fmi3Int8>()),
        (
            "fmi3LogMessageCallback",
            size_of::<crate::types::fmi3LogMessageCallback>(),
        ),
    ] {
        s.push_str(&format!(
            "_Static_assert(sizeof({t}) == {n}, \"{t} size\");\n"
        ));
    }
    s
}

/// Emits the `#[no_mangle] extern "C"` functions of the whole FMI 3.0 API (every function of
/// `fmi3Functions.h`; those of Model Exchange and Scheduled Execution refuse) for a
/// [`fmi2::Slave`], plus `fmi3_c_prototypes()`. Use once per cdylib, next to
/// `fmi2::export_fmu!`: the symbol names do not collide, so one library serves both.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::__fmi3_functions! { $model;
            fn fmi3GetVersion() -> *const std::ffi::c_char => get_version;
            fn fmi3SetDebugLogging(instance: $crate::types::fmi3Instance, loggingOn: $crate::types::fmi3Boolean, nCategories: usize, categories: *const $crate::types::fmi3String) -> $crate::types::fmi3Status => set_debug_logging;
            fn fmi3InstantiateModelExchange(instanceName: $crate::types::fmi3String, instantiationToken: $crate::types::fmi3String, resourcePath: $crate::types::fmi3String, visible: $crate::types::fmi3Boolean, loggingOn: $crate::types::fmi3Boolean, instanceEnvironment: $crate::types::fmi3InstanceEnvironment, logMessage: $crate::types::fmi3LogMessageCallback) -> $crate::types::fmi3Instance => instantiate_model_exchange;
            fn fmi3InstantiateCoSimulation(instanceName: $crate::types::fmi3String, instantiationToken: $crate::types::fmi3String, resourcePath: $crate::types::fmi3String, visible: $crate::types::fmi3Boolean, loggingOn: $crate::types::fmi3Boolean, eventModeUsed: $crate::types::fmi3Boolean, earlyReturnAllowed: $crate::types::fmi3Boolean, requiredIntermediateVariables: *const $crate::types::fmi3ValueReference, nRequiredIntermediateVariables: usize, instanceEnvironment: $crate::types::fmi3InstanceEnvironment, logMessage: $crate::types::fmi3LogMessageCallback, intermediateUpdate: $crate::types::fmi3IntermediateUpdateCallback) -> $crate::types::fmi3Instance => instantiate_co_simulation;
            fn fmi3InstantiateScheduledExecution(instanceName: $crate::types::fmi3String, instantiationToken: $crate::types::fmi3String, resourcePath: $crate::types::fmi3String, visible: $crate::types::fmi3Boolean, loggingOn: $crate::types::fmi3Boolean, instanceEnvironment: $crate::types::fmi3InstanceEnvironment, logMessage: $crate::types::fmi3LogMessageCallback, clockUpdate: $crate::types::fmi3ClockUpdateCallback, lockPreemption: $crate::types::fmi3LockPreemptionCallback, unlockPreemption: $crate::types::fmi3UnlockPreemptionCallback) -> $crate::types::fmi3Instance => instantiate_scheduled_execution;
            fn fmi3FreeInstance(instance: $crate::types::fmi3Instance) => free_instance;
            fn fmi3EnterInitializationMode(instance: $crate::types::fmi3Instance, toleranceDefined: $crate::types::fmi3Boolean, tolerance: $crate::types::fmi3Float64, startTime: $crate::types::fmi3Float64, stopTimeDefined: $crate::types::fmi3Boolean, stopTime: $crate::types::fmi3Float64) -> $crate::types::fmi3Status => enter_initialization_mode;
            fn fmi3ExitInitializationMode(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => exit_initialization_mode;
            fn fmi3EnterEventMode(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => enter_event_mode;
            fn fmi3Terminate(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => terminate;
            fn fmi3Reset(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => reset;
            fn fmi3GetFloat32(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Float32, nValues: usize) -> $crate::types::fmi3Status => get_float32;
            fn fmi3GetFloat64(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Float64, nValues: usize) -> $crate::types::fmi3Status => get_float64;
            fn fmi3GetInt8(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Int8, nValues: usize) -> $crate::types::fmi3Status => get_int8;
            fn fmi3GetUInt8(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3UInt8, nValues: usize) -> $crate::types::fmi3Status => get_uint8;
            fn fmi3GetInt16(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Int16, nValues: usize) -> $crate::types::fmi3Status => get_int16;
            fn fmi3GetUInt16(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3UInt16, nValues: usize) -> $crate::types::fmi3Status => get_uint16;
            fn fmi3GetInt32(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Int32, nValues: usize) -> $crate::types::fmi3Status => get_int32;
            fn fmi3GetUInt32(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3UInt32, nValues: usize) -> $crate::types::fmi3Status => get_uint32;
            fn fmi3GetInt64(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Int64, nValues: usize) -> $crate::types::fmi3Status => get_int64;
            fn fmi3GetUInt64(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3UInt64, nValues: usize) -> $crate::types::fmi3Status => get_uint64;
            fn fmi3GetBoolean(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Boolean, nValues: usize) -> $crate::types::fmi3Status => get_boolean;
            fn fmi3GetString(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3String, nValues: usize) -> $crate::types::fmi3Status => get_string;
            fn fmi3GetBinary(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, valueSizes: *mut usize, values: *mut $crate::types::fmi3Binary, nValues: usize) -> $crate::types::fmi3Status => get_binary;
            fn fmi3GetClock(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::types::fmi3Clock) -> $crate::types::fmi3Status => get_clock;
            fn fmi3SetFloat32(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Float32, nValues: usize) -> $crate::types::fmi3Status => set_float32;
            fn fmi3SetFloat64(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Float64, nValues: usize) -> $crate::types::fmi3Status => set_float64;
            fn fmi3SetInt8(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Int8, nValues: usize) -> $crate::types::fmi3Status => set_int8;
            fn fmi3SetUInt8(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3UInt8, nValues: usize) -> $crate::types::fmi3Status => set_uint8;
            fn fmi3SetInt16(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Int16, nValues: usize) -> $crate::types::fmi3Status => set_int16;
            fn fmi3SetUInt16(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3UInt16, nValues: usize) -> $crate::types::fmi3Status => set_uint16;
            fn fmi3SetInt32(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Int32, nValues: usize) -> $crate::types::fmi3Status => set_int32;
            fn fmi3SetUInt32(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3UInt32, nValues: usize) -> $crate::types::fmi3Status => set_uint32;
            fn fmi3SetInt64(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Int64, nValues: usize) -> $crate::types::fmi3Status => set_int64;
            fn fmi3SetUInt64(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3UInt64, nValues: usize) -> $crate::types::fmi3Status => set_uint64;
            fn fmi3SetBoolean(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Boolean, nValues: usize) -> $crate::types::fmi3Status => set_boolean;
            fn fmi3SetString(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3String, nValues: usize) -> $crate::types::fmi3Status => set_string;
            fn fmi3SetBinary(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, valueSizes: *const usize, values: *const $crate::types::fmi3Binary, nValues: usize) -> $crate::types::fmi3Status => set_binary;
            fn fmi3SetClock(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::types::fmi3Clock) -> $crate::types::fmi3Status => set_clock;
            fn fmi3GetNumberOfVariableDependencies(instance: $crate::types::fmi3Instance, valueReference: $crate::types::fmi3ValueReference, nDependencies: *mut usize) -> $crate::types::fmi3Status => get_number_of_variable_dependencies;
            fn fmi3GetVariableDependencies(instance: $crate::types::fmi3Instance, dependent: $crate::types::fmi3ValueReference, elementIndicesOfDependent: *mut usize, independents: *mut $crate::types::fmi3ValueReference, elementIndicesOfIndependents: *mut usize, dependencyKinds: *mut $crate::types::fmi3DependencyKind, nDependencies: usize) -> $crate::types::fmi3Status => get_variable_dependencies;
            fn fmi3GetFMUState(instance: $crate::types::fmi3Instance, FMUState: *mut $crate::types::fmi3FMUState) -> $crate::types::fmi3Status => get_fmu_state;
            fn fmi3SetFMUState(instance: $crate::types::fmi3Instance, FMUState: $crate::types::fmi3FMUState) -> $crate::types::fmi3Status => set_fmu_state;
            fn fmi3FreeFMUState(instance: $crate::types::fmi3Instance, FMUState: *mut $crate::types::fmi3FMUState) -> $crate::types::fmi3Status => free_fmu_state;
            fn fmi3SerializedFMUStateSize(instance: $crate::types::fmi3Instance, FMUState: $crate::types::fmi3FMUState, size: *mut usize) -> $crate::types::fmi3Status => serialized_fmu_state_size;
            fn fmi3SerializeFMUState(instance: $crate::types::fmi3Instance, FMUState: $crate::types::fmi3FMUState, serializedState: *mut $crate::types::fmi3Byte, size: usize) -> $crate::types::fmi3Status => serialize_fmu_state;
            fn fmi3DeserializeFMUState(instance: $crate::types::fmi3Instance, serializedState: *const $crate::types::fmi3Byte, size: usize, FMUState: *mut $crate::types::fmi3FMUState) -> $crate::types::fmi3Status => deserialize_fmu_state;
            fn fmi3GetDirectionalDerivative(instance: $crate::types::fmi3Instance, unknowns: *const $crate::types::fmi3ValueReference, nUnknowns: usize, knowns: *const $crate::types::fmi3ValueReference, nKnowns: usize, seed: *const $crate::types::fmi3Float64, nSeed: usize, sensitivity: *mut $crate::types::fmi3Float64, nSensitivity: usize) -> $crate::types::fmi3Status => get_directional_derivative;
            fn fmi3GetAdjointDerivative(instance: $crate::types::fmi3Instance, unknowns: *const $crate::types::fmi3ValueReference, nUnknowns: usize, knowns: *const $crate::types::fmi3ValueReference, nKnowns: usize, seed: *const $crate::types::fmi3Float64, nSeed: usize, sensitivity: *mut $crate::types::fmi3Float64, nSensitivity: usize) -> $crate::types::fmi3Status => get_adjoint_derivative;
            fn fmi3EnterConfigurationMode(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => enter_configuration_mode;
            fn fmi3ExitConfigurationMode(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => exit_configuration_mode;
            fn fmi3GetIntervalDecimal(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, intervals: *mut $crate::types::fmi3Float64, qualifiers: *mut $crate::types::fmi3IntervalQualifier) -> $crate::types::fmi3Status => get_interval_decimal;
            fn fmi3GetIntervalFraction(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, counters: *mut $crate::types::fmi3UInt64, resolutions: *mut $crate::types::fmi3UInt64, qualifiers: *mut $crate::types::fmi3IntervalQualifier) -> $crate::types::fmi3Status => get_interval_fraction;
            fn fmi3GetShiftDecimal(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, shifts: *mut $crate::types::fmi3Float64) -> $crate::types::fmi3Status => get_shift_decimal;
            fn fmi3GetShiftFraction(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, counters: *mut $crate::types::fmi3UInt64, resolutions: *mut $crate::types::fmi3UInt64) -> $crate::types::fmi3Status => get_shift_fraction;
            fn fmi3SetIntervalDecimal(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, intervals: *const $crate::types::fmi3Float64) -> $crate::types::fmi3Status => set_interval_decimal;
            fn fmi3SetIntervalFraction(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, counters: *const $crate::types::fmi3UInt64, resolutions: *const $crate::types::fmi3UInt64) -> $crate::types::fmi3Status => set_interval_fraction;
            fn fmi3SetShiftDecimal(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, shifts: *const $crate::types::fmi3Float64) -> $crate::types::fmi3Status => set_shift_decimal;
            fn fmi3SetShiftFraction(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, counters: *const $crate::types::fmi3UInt64, resolutions: *const $crate::types::fmi3UInt64) -> $crate::types::fmi3Status => set_shift_fraction;
            fn fmi3EvaluateDiscreteStates(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => evaluate_discrete_states;
            fn fmi3UpdateDiscreteStates(instance: $crate::types::fmi3Instance, discreteStatesNeedUpdate: *mut $crate::types::fmi3Boolean, terminateSimulation: *mut $crate::types::fmi3Boolean, nominalsOfContinuousStatesChanged: *mut $crate::types::fmi3Boolean, valuesOfContinuousStatesChanged: *mut $crate::types::fmi3Boolean, nextEventTimeDefined: *mut $crate::types::fmi3Boolean, nextEventTime: *mut $crate::types::fmi3Float64) -> $crate::types::fmi3Status => update_discrete_states;
            fn fmi3EnterContinuousTimeMode(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => enter_continuous_time_mode;
            fn fmi3CompletedIntegratorStep(instance: $crate::types::fmi3Instance, noSetFMUStatePriorToCurrentPoint: $crate::types::fmi3Boolean, enterEventMode: *mut $crate::types::fmi3Boolean, terminateSimulation: *mut $crate::types::fmi3Boolean) -> $crate::types::fmi3Status => completed_integrator_step;
            fn fmi3SetTime(instance: $crate::types::fmi3Instance, time: $crate::types::fmi3Float64) -> $crate::types::fmi3Status => set_time;
            fn fmi3SetContinuousStates(instance: $crate::types::fmi3Instance, continuousStates: *const $crate::types::fmi3Float64, nContinuousStates: usize) -> $crate::types::fmi3Status => set_continuous_states;
            fn fmi3GetContinuousStateDerivatives(instance: $crate::types::fmi3Instance, derivatives: *mut $crate::types::fmi3Float64, nContinuousStates: usize) -> $crate::types::fmi3Status => get_continuous_state_derivatives;
            fn fmi3GetEventIndicators(instance: $crate::types::fmi3Instance, eventIndicators: *mut $crate::types::fmi3Float64, nEventIndicators: usize) -> $crate::types::fmi3Status => get_event_indicators;
            fn fmi3GetContinuousStates(instance: $crate::types::fmi3Instance, continuousStates: *mut $crate::types::fmi3Float64, nContinuousStates: usize) -> $crate::types::fmi3Status => get_continuous_states;
            fn fmi3GetNominalsOfContinuousStates(instance: $crate::types::fmi3Instance, nominals: *mut $crate::types::fmi3Float64, nContinuousStates: usize) -> $crate::types::fmi3Status => get_nominals_of_continuous_states;
            fn fmi3GetNumberOfEventIndicators(instance: $crate::types::fmi3Instance, nEventIndicators: *mut usize) -> $crate::types::fmi3Status => get_number_of_event_indicators;
            fn fmi3GetNumberOfContinuousStates(instance: $crate::types::fmi3Instance, nContinuousStates: *mut usize) -> $crate::types::fmi3Status => get_number_of_continuous_states;
            fn fmi3EnterStepMode(instance: $crate::types::fmi3Instance) -> $crate::types::fmi3Status => enter_step_mode;
            fn fmi3GetOutputDerivatives(instance: $crate::types::fmi3Instance, valueReferences: *const $crate::types::fmi3ValueReference, nValueReferences: usize, orders: *const $crate::types::fmi3Int32, values: *mut $crate::types::fmi3Float64, nValues: usize) -> $crate::types::fmi3Status => get_output_derivatives;
            fn fmi3DoStep(instance: $crate::types::fmi3Instance, currentCommunicationPoint: $crate::types::fmi3Float64, communicationStepSize: $crate::types::fmi3Float64, noSetFMUStatePriorToCurrentPoint: $crate::types::fmi3Boolean, eventHandlingNeeded: *mut $crate::types::fmi3Boolean, terminateSimulation: *mut $crate::types::fmi3Boolean, earlyReturn: *mut $crate::types::fmi3Boolean, lastSuccessfulTime: *mut $crate::types::fmi3Float64) -> $crate::types::fmi3Status => do_step;
            fn fmi3ActivateModelPartition(instance: $crate::types::fmi3Instance, clockReference: $crate::types::fmi3ValueReference, activationTime: $crate::types::fmi3Float64) -> $crate::types::fmi3Status => activate_model_partition;
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_functions {
    ($model:ty; $( fn $name:ident ( $($arg:ident : $ty:ty),* ) $(-> $ret:ty)? => $imp:ident; )*) => {
        $(
            #[no_mangle]
            #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
                $crate::abi::$imp::<$model>($($arg),*)
            }
        )*

        /// Not part of FMI: the FMI 3.0 model description and the C header of the FMI 3.0
        /// ABI, from the very binary that serves them (as `fmi2_layer_model_description`).
        #[no_mangle]
        pub extern "C" fn fmi3_layer_model_description() -> *const std::ffi::c_char {
            static XML: std::sync::OnceLock<std::ffi::CString> = std::sync::OnceLock::new();
            XML.get_or_init(|| {
                std::ffi::CString::new($crate::description::model_description_xml::<$model>()).unwrap_or_default()
            })
            .as_ptr()
        }

        /// Not part of FMI: see [`fmi3_layer_model_description`].
        #[no_mangle]
        pub extern "C" fn fmi3_layer_abi_header() -> *const std::ffi::c_char {
            static H: std::sync::OnceLock<std::ffi::CString> = std::sync::OnceLock::new();
            H.get_or_init(|| std::ffi::CString::new($crate::cdecl::header(&fmi3_c_prototypes())).unwrap_or_default()).as_ptr()
        }

        /// C prototypes of the exported FMI 3.0 functions, from their Rust signatures.
        pub fn fmi3_c_prototypes() -> Vec<String> {
            vec![$(
                $crate::fmi2::cdecl::prototype(
                    stringify!($name),
                    &[$((stringify!($arg), std::any::type_name::<$ty>())),*],
                    std::any::type_name::<($($ret)?)>(),
                )
            ),*]
        }
    };
}

#[cfg(test)]
mod tests {
    use fmi2::cdecl::c_type;

    #[test]
    fn rust_ffi_types_spell_as_the_headers_c_types() {
        use crate::types::*;
        let t = |s: &str| c_type(s);
        assert_eq!(t(std::any::type_name::<fmi3Boolean>()), "bool");
        assert_eq!(
            t(std::any::type_name::<*const fmi3Int8>()),
            "fmi3Int8 const*"
        );
        assert_eq!(
            t(std::any::type_name::<*mut fmi3UInt64>()),
            "unsigned long*"
        );
        assert_eq!(t(std::any::type_name::<*mut fmi3Int16>()), "short*");
        assert_eq!(
            t(std::any::type_name::<*const fmi3Binary>()),
            "unsigned char const* const*"
        );
        assert_eq!(
            t(std::any::type_name::<fmi3LogMessageCallback>()),
            "fmi3LogMessageCallback"
        );
        assert_eq!(t(std::any::type_name::<*mut fmi3FMUState>()), "void**");
    }
}
