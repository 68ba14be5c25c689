//! C prototypes of the exported functions, derived from their Rust signatures
//! (`std::any::type_name` of each argument type), so that a C compiler can check them against
//! the official `fmi2Functions.h`: a prototype that disagrees with the header's declaration is a
//! "conflicting types" error. `tests/test_c_abi.py` does that with fmpy's copy of the headers.

/// C spelling of a Rust FFI type, as `type_name` prints it.
pub fn c_type(rust: &str) -> String {
    let rust = rust.trim();
    if let Some(inner) = rust.strip_prefix("*const ") {
        return format!("{} const*", c_type(inner));
    }
    if let Some(inner) = rust.strip_prefix("*mut ") {
        return format!("{}*", c_type(inner));
    }
    let last = rust.rsplit("::").next().unwrap_or(rust);
    match last {
        "f64" => "double".into(),
        "f32" => "float".into(),
        // c_char is i8 on the platforms we build for; C's plain `char` is what the headers use.
        "i8" => "char".into(),
        "u8" => "unsigned char".into(),
        "i16" => "short".into(),
        "u16" => "unsigned short".into(),
        "i32" => "int".into(),
        "u32" => "unsigned int".into(),
        // int64_t and uint64_t on LP64 Linux
        "i64" => "long".into(),
        "u64" => "unsigned long".into(),
        // C's bool (<stdbool.h>), which FMI 3.0's fmi3Boolean is
        "bool" => "bool".into(),
        "usize" => "size_t".into(),
        "c_void" => "void".into(),
        "()" => "void".into(),
        other => other.to_string(),
    }
}

/// One prototype: `ret name(type arg, ...);`.
pub fn prototype(name: &str, args: &[(&str, &str)], ret: &str) -> String {
    let args: Vec<String> = args
        .iter()
        .map(|(n, t)| format!("{} {}", c_type(t), n))
        .collect();
    let args = if args.is_empty() {
        "void".to_string()
    } else {
        args.join(", ")
    };
    format!("{} {}({});", c_type(ret), name, args)
}

/// A C header: the prototypes plus static assertions on the callback struct's layout.
pub fn header(prototypes: &[String]) -> String {
    use crate::types::fmi2CallbackFunctions as F;
    use std::mem::{offset_of, size_of};
    let mut s = String::from("/* Generated from the Rust signatures of the fmi2 crate; see fmi2/src/cdecl.rs. */\n#include <stddef.h>\n");
    for p in prototypes {
        s.push_str(p);
        s.push('\n');
    }
    s.push_str(&format!(
        "_Static_assert(sizeof(fmi2CallbackFunctions) == {}, \"fmi2CallbackFunctions size\");\n",
        size_of::<F>()
    ));
    for (field, off) in [
        ("logger", offset_of!(F, logger)),
        ("allocateMemory", offset_of!(F, allocateMemory)),
        ("freeMemory", offset_of!(F, freeMemory)),
        ("stepFinished", offset_of!(F, stepFinished)),
        ("componentEnvironment", offset_of!(F, componentEnvironment)),
    ] {
        s.push_str(&format!("_Static_assert(offsetof(fmi2CallbackFunctions, {field}) == {off}, \"{field} offset\");\n"));
    }
    s.push_str(&format!(
        "_Static_assert(sizeof(fmi2Status) == {}, \"fmi2Status size\");\n",
        size_of::<crate::types::fmi2Status>()
    ));
    s
}

/// Emits the `#[no_mangle] extern "C"` functions of the FMI 2.0 Co-Simulation API for a
/// [`crate::Slave`], plus `fmi2_c_prototypes()` listing their C prototypes. Use once per cdylib:
/// `fmi2::export_fmu!(MyModel);`
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::__fmi2_functions! { $model;
            fn fmi2GetTypesPlatform() -> $crate::types::fmi2String => get_types_platform;
            fn fmi2GetVersion() -> $crate::types::fmi2String => get_version;
            fn fmi2SetDebugLogging(c: $crate::types::fmi2Component, loggingOn: $crate::types::fmi2Boolean, nCategories: usize, categories: *const $crate::types::fmi2String) -> $crate::types::fmi2Status => set_debug_logging;
            fn fmi2Instantiate(instanceName: $crate::types::fmi2String, fmuType: $crate::types::fmi2Type, fmuGUID: $crate::types::fmi2String, fmuResourceLocation: $crate::types::fmi2String, functions: *const $crate::types::fmi2CallbackFunctions, visible: $crate::types::fmi2Boolean, loggingOn: $crate::types::fmi2Boolean) -> $crate::types::fmi2Component => instantiate;
            fn fmi2FreeInstance(c: $crate::types::fmi2Component) => free_instance;
            fn fmi2SetupExperiment(c: $crate::types::fmi2Component, toleranceDefined: $crate::types::fmi2Boolean, tolerance: $crate::types::fmi2Real, startTime: $crate::types::fmi2Real, stopTimeDefined: $crate::types::fmi2Boolean, stopTime: $crate::types::fmi2Real) -> $crate::types::fmi2Status => setup_experiment;
            fn fmi2EnterInitializationMode(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status => enter_initialization_mode;
            fn fmi2ExitInitializationMode(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status => exit_initialization_mode;
            fn fmi2Terminate(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status => terminate;
            fn fmi2Reset(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status => reset;
            fn fmi2GetReal(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status => get_real;
            fn fmi2GetInteger(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2Integer) -> $crate::types::fmi2Status => get_integer;
            fn fmi2GetBoolean(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2Boolean) -> $crate::types::fmi2Status => get_boolean;
            fn fmi2GetString(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2String) -> $crate::types::fmi2Status => get_string;
            fn fmi2SetReal(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2Real) -> $crate::types::fmi2Status => set_real;
            fn fmi2SetInteger(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2Integer) -> $crate::types::fmi2Status => set_integer;
            fn fmi2SetBoolean(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2Boolean) -> $crate::types::fmi2Status => set_boolean;
            fn fmi2SetString(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2String) -> $crate::types::fmi2Status => set_string;
            fn fmi2GetFMUstate(c: $crate::types::fmi2Component, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status => get_fmu_state;
            fn fmi2SetFMUstate(c: $crate::types::fmi2Component, FMUstate: $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status => set_fmu_state;
            fn fmi2FreeFMUstate(c: $crate::types::fmi2Component, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status => free_fmu_state;
            fn fmi2SerializedFMUstateSize(c: $crate::types::fmi2Component, FMUstate: $crate::types::fmi2FMUstate, size: *mut usize) -> $crate::types::fmi2Status => serialized_fmu_state_size;
            fn fmi2SerializeFMUstate(c: $crate::types::fmi2Component, FMUstate: $crate::types::fmi2FMUstate, serializedState: *mut $crate::types::fmi2Byte, size: usize) -> $crate::types::fmi2Status => serialize_fmu_state;
            fn fmi2DeSerializeFMUstate(c: $crate::types::fmi2Component, serializedState: *const $crate::types::fmi2Byte, size: usize, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status => deserialize_fmu_state;
            fn fmi2GetDirectionalDerivative(c: $crate::types::fmi2Component, vUnknown_ref: *const $crate::types::fmi2ValueReference, nUnknown: usize, vKnown_ref: *const $crate::types::fmi2ValueReference, nKnown: usize, dvKnown: *const $crate::types::fmi2Real, dvUnknown: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status => get_directional_derivative;
            fn fmi2SetRealInputDerivatives(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, order: *const $crate::types::fmi2Integer, value: *const $crate::types::fmi2Real) -> $crate::types::fmi2Status => set_real_input_derivatives;
            fn fmi2GetRealOutputDerivatives(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, order: *const $crate::types::fmi2Integer, value: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status => get_real_output_derivatives;
            fn fmi2DoStep(c: $crate::types::fmi2Component, currentCommunicationPoint: $crate::types::fmi2Real, communicationStepSize: $crate::types::fmi2Real, noSetFMUStatePriorToCurrentPoint: $crate::types::fmi2Boolean) -> $crate::types::fmi2Status => do_step;
            fn fmi2CancelStep(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status => cancel_step;
            fn fmi2GetStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Status) -> $crate::types::fmi2Status => get_status;
            fn fmi2GetRealStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status => get_real_status;
            fn fmi2GetIntegerStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Integer) -> $crate::types::fmi2Status => get_integer_status;
            fn fmi2GetBooleanStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Boolean) -> $crate::types::fmi2Status => get_boolean_status;
            fn fmi2GetStringStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2String) -> $crate::types::fmi2Status => get_string_status;
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_functions {
    ($model:ty; $( fn $name:ident ( $($arg:ident : $ty:ty),* ) $(-> $ret:ty)? => $imp:ident; )*) => {
        $(
            #[no_mangle]
            #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
                $crate::abi::$imp::<$model>($($arg),*)
            }
        )*

        /// Not part of FMI: the model description and the C header of the ABI, from the very
        /// binary that serves them (`cargo xtask dist` reads them with dlopen, so the XML in an
        /// FMU can never drift from its library). NUL-terminated UTF-8, alive for the process.
        #[no_mangle]
        pub extern "C" fn fmi2_layer_model_description() -> *const std::ffi::c_char {
            static XML: std::sync::OnceLock<std::ffi::CString> = std::sync::OnceLock::new();
            XML.get_or_init(|| {
                std::ffi::CString::new($crate::description::model_description_xml::<$model>()).unwrap_or_default()
            })
            .as_ptr()
        }

        /// Not part of FMI: see [`fmi2_layer_model_description`].
        #[no_mangle]
        pub extern "C" fn fmi2_layer_abi_header() -> *const std::ffi::c_char {
            static H: std::sync::OnceLock<std::ffi::CString> = std::sync::OnceLock::new();
            H.get_or_init(|| std::ffi::CString::new($crate::cdecl::header(&fmi2_c_prototypes())).unwrap_or_default()).as_ptr()
        }

        /// C prototypes of the exported FMI functions, from their Rust signatures.
        pub fn fmi2_c_prototypes() -> Vec<String> {
            vec![$(
                $crate::cdecl::prototype(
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
    use super::*;

    #[test]
    fn rust_ffi_types_spell_as_the_headers_c_types() {
        assert_eq!(
            c_type(std::any::type_name::<crate::types::fmi2Real>()),
            "double"
        );
        assert_eq!(
            c_type(std::any::type_name::<crate::types::fmi2String>()),
            "char const*"
        );
        assert_eq!(
            c_type(std::any::type_name::<*const crate::types::fmi2String>()),
            "char const* const*"
        );
        assert_eq!(
            c_type(std::any::type_name::<crate::types::fmi2Component>()),
            "void*"
        );
        assert_eq!(
            c_type(std::any::type_name::<crate::types::fmi2ValueReference>()),
            "unsigned int"
        );
        assert_eq!(
            c_type(std::any::type_name::<crate::types::fmi2Status>()),
            "fmi2Status"
        );
    }
}
