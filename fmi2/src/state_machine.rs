//! The FMI 2.0 Co-Simulation state machine (standard §4.2.4, the table of allowed calls), as
//! data: one mask of states per function, checked by the layer before any model code runs.

use serde::{Deserialize, Serialize};

/// States of a co-simulation slave.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    StartAndEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl State {
    const fn bit(self) -> u16 {
        1 << (self as u16)
    }

    pub fn name(self) -> &'static str {
        match self {
            State::StartAndEnd => "startAndEnd",
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepInProgress => "stepInProgress",
            State::StepFailed => "stepFailed",
            State::StepCanceled => "stepCanceled",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }
}

use State::*;

const fn mask(states: &[State]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

const ALL: u16 = mask(&[
    StartAndEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
]);
/// Where an instance exists and is not corrupt. `Fatal` is added for `fmi2FreeInstance` only,
/// so that a master can always release the memory.
const LIVE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const GETTABLE: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const SETTABLE: u16 = mask(&[Instantiated, InitializationMode, StepComplete]);
const STATUS: u16 = mask(&[StepComplete, StepInProgress, StepFailed, Terminated]);

/// The functions of the FMI 2.0 Co-Simulation API, with the states in which each is allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging,
    Instantiate,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Func {
    /// Bit mask of the states in which the function may be called.
    pub const fn allowed(self) -> u16 {
        match self {
            Func::GetTypesPlatform | Func::GetVersion => ALL,
            Func::SetDebugLogging => LIVE | StepInProgress.bit(),
            Func::Instantiate => StartAndEnd.bit(),
            Func::FreeInstance => LIVE | Fatal.bit(),
            Func::SetupExperiment | Func::EnterInitializationMode => Instantiated.bit(),
            Func::ExitInitializationMode => InitializationMode.bit(),
            Func::Terminate => mask(&[StepComplete, StepFailed]),
            Func::Reset => LIVE,
            Func::GetReal | Func::GetInteger | Func::GetBoolean | Func::GetString => GETTABLE,
            Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => SETTABLE,
            Func::GetFMUstate
            | Func::SetFMUstate
            | Func::FreeFMUstate
            | Func::SerializedFMUstateSize
            | Func::SerializeFMUstate
            | Func::DeSerializeFMUstate => LIVE,
            Func::GetDirectionalDerivative => GETTABLE,
            Func::SetRealInputDerivatives => SETTABLE,
            Func::GetRealOutputDerivatives => {
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            Func::DoStep => StepComplete.bit(),
            Func::CancelStep => StepInProgress.bit(),
            Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => STATUS,
        }
    }

    pub fn is_allowed_in(self, s: State) -> bool {
        self.allowed() & s.bit() != 0
    }

    pub fn name(self) -> &'static str {
        match self {
            Func::GetTypesPlatform => "fmi2GetTypesPlatform",
            Func::GetVersion => "fmi2GetVersion",
            Func::SetDebugLogging => "fmi2SetDebugLogging",
            Func::Instantiate => "fmi2Instantiate",
            Func::FreeInstance => "fmi2FreeInstance",
            Func::SetupExperiment => "fmi2SetupExperiment",
            Func::EnterInitializationMode => "fmi2EnterInitializationMode",
            Func::ExitInitializationMode => "fmi2ExitInitializationMode",
            Func::Terminate => "fmi2Terminate",
            Func::Reset => "fmi2Reset",
            Func::GetReal => "fmi2GetReal",
            Func::GetInteger => "fmi2GetInteger",
            Func::GetBoolean => "fmi2GetBoolean",
            Func::GetString => "fmi2GetString",
            Func::SetReal => "fmi2SetReal",
            Func::SetInteger => "fmi2SetInteger",
            Func::SetBoolean => "fmi2SetBoolean",
            Func::SetString => "fmi2SetString",
            Func::GetFMUstate => "fmi2GetFMUstate",
            Func::SetFMUstate => "fmi2SetFMUstate",
            Func::FreeFMUstate => "fmi2FreeFMUstate",
            Func::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Func::SerializeFMUstate => "fmi2SerializeFMUstate",
            Func::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Func::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Func::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Func::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Func::DoStep => "fmi2DoStep",
            Func::CancelStep => "fmi2CancelStep",
            Func::GetStatus => "fmi2GetStatus",
            Func::GetRealStatus => "fmi2GetRealStatus",
            Func::GetIntegerStatus => "fmi2GetIntegerStatus",
            Func::GetBooleanStatus => "fmi2GetBooleanStatus",
            Func::GetStringStatus => "fmi2GetStringStatus",
        }
    }
}

/// The states of an ABI's state machine that the FMU core moves an instance to. Saved in FMU
/// states, so that restoring one restores the mode it was taken in.
pub trait Mode: Copy + PartialEq + Serialize + serde::de::DeserializeOwned + 'static {
    /// Where a new instance starts, and where `Reset` returns.
    const INSTANTIATED: Self;
    /// What `EnterInitializationMode` enters.
    const INITIALIZATION: Self;
    /// After `ExitInitializationMode`: ready to step.
    const STEPPING: Self;
    /// After `Terminate`.
    const TERMINATED: Self;
    /// After a model error (the instance can be reset or restored).
    const ERROR: Self;
    /// After a fatal error (only freeing is allowed).
    const FATAL: Self;
    fn name(self) -> &'static str;
}

impl Mode for State {
    const INSTANTIATED: Self = State::Instantiated;
    const INITIALIZATION: Self = State::InitializationMode;
    const STEPPING: Self = State::StepComplete;
    const TERMINATED: Self = State::Terminated;
    const ERROR: Self = State::Error;
    const FATAL: Self = State::Fatal;
    fn name(self) -> &'static str {
        State::name(self)
    }
}

/// A function of an ABI: its name in log messages and where its state machine allows it
/// (this crate's [`Func`], the `fmi3` crate's).
pub trait FuncName: Copy {
    /// The states of the same state machine.
    type Mode: Mode;
    fn name(self) -> &'static str;
    fn is_allowed_in(self, state: Self::Mode) -> bool;
    /// Why the function is refused in `state`.
    fn refusal(self, state: Self::Mode) -> String {
        format!("not allowed in state {}", state.name())
    }
}

impl FuncName for Func {
    type Mode = State;
    fn name(self) -> &'static str {
        Func::name(self)
    }
    fn is_allowed_in(self, state: State) -> bool {
        Func::is_allowed_in(self, state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_in_step_complete() {
        for s in [
            StartAndEnd,
            Instantiated,
            InitializationMode,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
            Fatal,
        ] {
            assert!(!Func::DoStep.is_allowed_in(s), "{s:?}");
        }
        assert!(Func::DoStep.is_allowed_in(StepComplete));
    }

    #[test]
    fn setting_values_is_refused_after_termination_and_errors() {
        for f in [
            Func::SetReal,
            Func::SetInteger,
            Func::SetBoolean,
            Func::SetString,
        ] {
            for s in [Terminated, Error, Fatal, StepFailed, StartAndEnd] {
                assert!(!f.is_allowed_in(s), "{f:?} in {s:?}");
            }
        }
    }
}
