//! FMI 2.0 Co-Simulation export layer: the whole C ABI of the standard, generic over a Rust
//! [`Slave`] that a model implements. No physics lives here.
//!
//! - [`types`]: the C types of the standard headers;
//! - [`variables`]: the variable table, the model's single source of truth;
//! - [`description`]: `modelDescription.xml` generated from that table (with `fmi-schema`);
//! - [`state_machine`]: the allowed-call table of FMI 2.0 §4.2.4, as data;
//! - [`instance`]: one FMU instance (values, state, logging, FMU states, serialisation);
//! - [`core`]: the FMU core both ABIs are thin adapters over: the call wrapper (no panic
//!   crosses it), the state checks, the bodies of getting and setting values, FMU states and
//!   the step, generic over an [`core::Abi`] (FMI 2.0 here, FMI 3.0 in the `fmi3` crate);
//! - [`abi`]: the FMI 2.0 adapter: the `fmi2*` functions over the core;
//! - [`uri`]: `file:` URIs of `fmuResourceLocation` to paths (drive letters, UNC, escapes);
//! - [`export_fmu!`]: emits the `#[no_mangle] extern "C"` symbols for a model;
//! - [`cdecl`]: C prototypes derived from the Rust signatures, to check them against the
//!   official headers.

pub mod abi;
pub mod cdecl;
pub mod core;
pub mod description;
pub mod instance;
pub mod state_machine;
pub mod types;
pub mod units;
pub mod uri;
pub mod variables;

pub use instance::Context;
pub use variables::{Decl, TableBuilder, View};

use serde::{de::DeserializeOwned, Serialize};

/// Static facts about a model, written into its modelDescription.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Also the file name of the shared library inside the FMU.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub author: &'static str,
    pub default_start_time: f64,
    pub default_stop_time: f64,
    pub default_step_size: f64,
    /// Model-specific log categories (name, description), next to the layer's own.
    pub log_categories: &'static [(&'static str, &'static str)],
}

/// Severity of a model failure, mapped onto `fmi2Status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The call failed; the instance can be reset or restored from an FMU state.
    Error,
    /// The instance is corrupt; only freeing it is allowed.
    Fatal,
}

/// Why a model refused or failed a call. The message goes to the master's logger verbatim, so
/// it must say what was wrong, with the value and what was expected.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    pub severity: Severity,
    pub message: String,
}

impl ModelError {
    pub fn error(message: impl Into<String>) -> Self {
        ModelError {
            severity: Severity::Error,
            message: message.into(),
        }
    }
    pub fn fatal(message: impl Into<String>) -> Self {
        ModelError {
            severity: Severity::Fatal,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// What a model implements to become an FMU. The layer owns everything else: the state machine,
/// value references, argument checks, logging, FMU states and their serialisation.
pub trait Slave: Sized + 'static {
    /// Handles to the model's variables, returned by [`Slave::declare`].
    type Vars: 'static;
    /// Everything that evolves during a simulation (not what is derived from parameters): what
    /// `fmi2GetFMUstate` saves and `fmi2SerializeFMUstate` writes.
    type State: Serialize + DeserializeOwned + Clone + 'static;

    fn info() -> ModelInfo;

    /// Declare all variables, once. Their order fixes the value references.
    fn declare(t: &mut TableBuilder) -> Self::Vars;

    /// Build the model from the parameters in `view` and write the initial outputs and
    /// calculated parameters. Called in initialisation mode (lazily, whenever a parameter changed
    /// since the last build) and after `fmi2SetFMUstate` restores other parameters.
    fn initialize(
        vars: &Self::Vars,
        view: &mut View,
        ctx: &mut Context,
    ) -> Result<Self, ModelError>;

    /// Advance from `t` to `t + h` with the inputs in `view` held constant, then write the outputs.
    fn do_step(
        &mut self,
        vars: &Self::Vars,
        view: &mut View,
        t: f64,
        h: f64,
        ctx: &mut Context,
    ) -> Result<(), ModelError>;

    fn state(&self) -> Self::State;

    fn restore(&mut self, state: &Self::State);
}
