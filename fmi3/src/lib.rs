//! FMI 3.0 Co-Simulation export layer: the whole C ABI of the standard (`fmi3Functions.h`) for
//! the same [`fmi2::Slave`] models the FMI 2.0 layer exports. No physics lives here, and no
//! second copy of the model: the variable table, the instance (values, the model, FMU states
//! and their serialised format, logging) are the `fmi2` crate's; this crate adds what FMI 3.0
//! has of its own:
//!
//! - [`types`]: the C types of the FMI 3.0 headers;
//! - [`state_machine`]: the FMI 3.0 Co-Simulation states and allowed calls, as data;
//! - [`description`]: the FMI 3.0 `modelDescription.xml` from the same variable table (arrays
//!   as arrays, `Float64`/`Int32`, a `time` variable);
//! - [`abi`]: the generic bodies of the `fmi3*` functions (no panic crosses them);
//! - [`export_fmu!`]: emits the `#[no_mangle] extern "C"` symbols for a model, next to
//!   `fmi2::export_fmu!` in the same library;
//! - [`cdecl`]: the C header of those symbols, to check them against the official headers.

pub mod abi;
pub mod cdecl;
pub mod description;
pub mod state_machine;
pub mod types;

#[doc(hidden)]
pub use fmi2;

/// Value reference of `time`, the independent variable FMI 3.0 requires. Fixed and far above
/// any table's references, so that variables added to a table (at its end) keep theirs.
pub const TIME_VR: u32 = 1_000_000;
