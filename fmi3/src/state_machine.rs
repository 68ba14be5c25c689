//! The FMI 3.0 Co-Simulation state machine (FMI 3.0 standard, chapter 4, the state machine of
//! Co-Simulation and its table of allowed calls), as data: one mask of states per function,
//! checked by the layer before any model code runs. Model Exchange and Scheduled Execution
//! functions (chapters 3 and 5) are allowed in no state of a co-simulation instance.
//!
//! This FMU has no event mode (`hasEventMode="false"`), no clocks, no structural parameters
//! and no intermediate update: Event Mode, Configuration Mode, Reconfiguration Mode and
//! Intermediate Update Mode are in the table, as the standard has them, but never entered,
//! so the functions allowed only there are refused in every state an instance reaches.
//! `Error` and `Fatal` are not modes of the standard's diagram but the conditions it describes
//! for a call that returned `fmi3Error` or `fmi3Fatal` (chapter 2, the status returned by
//! functions): from `Error` only getting values,
//! FMU states, `fmi3Reset` and `fmi3FreeInstance` remain; from `Fatal` only `fmi3FreeInstance`.

use serde::{Deserialize, Serialize};

/// States of a co-simulation instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    StartAndEnd,
    ConfigurationMode,
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    IntermediateUpdateMode,
    ReconfigurationMode,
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
            State::ConfigurationMode => "configurationMode",
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::EventMode => "eventMode",
            State::StepMode => "stepMode",
            State::IntermediateUpdateMode => "intermediateUpdateMode",
            State::ReconfigurationMode => "reconfigurationMode",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }
}

impl fmi2::state_machine::Mode for State {
    const INSTANTIATED: Self = State::Instantiated;
    const INITIALIZATION: Self = State::InitializationMode;
    // Without event mode, straight into Step Mode.
    const STEPPING: Self = State::StepMode;
    const TERMINATED: Self = State::Terminated;
    const ERROR: Self = State::Error;
    const FATAL: Self = State::Fatal;
    fn name(self) -> &'static str {
        State::name(self)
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
    ConfigurationMode,
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    IntermediateUpdateMode,
    ReconfigurationMode,
    Terminated,
    Error,
    Fatal,
]);
/// Where an instance exists and is not corrupt. `Fatal` is added for `fmi3FreeInstance` only.
const LIVE: u16 = ALL & !StartAndEnd.bit() & !Fatal.bit();
const GETTABLE: u16 = mask(&[
    ConfigurationMode,
    InitializationMode,
    EventMode,
    StepMode,
    IntermediateUpdateMode,
    ReconfigurationMode,
    Terminated,
    Error,
]);
const SETTABLE: u16 = mask(&[
    ConfigurationMode,
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    IntermediateUpdateMode,
    ReconfigurationMode,
]);
/// Where derivatives and dependencies may be asked (their capability aside).
const DERIVATIVES: u16 = mask(&[InitializationMode, EventMode, StepMode, Terminated]);
/// Model Exchange and Scheduled Execution functions: no state of a co-simulation instance.
const NONE: u16 = 0;

macro_rules! funcs {
    ($($f:ident => $mask:expr,)*) => {
        /// Every function of `fmi3Functions.h`, with the states in which it is allowed.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Func { $($f,)* }

        impl Func {
            pub const ALL: &'static [Func] = &[$(Func::$f,)*];

            /// Bit mask of the states in which the function may be called.
            pub const fn allowed(self) -> u16 {
                match self { $(Func::$f => $mask,)* }
            }

            pub fn name(self) -> &'static str {
                match self { $(Func::$f => concat!("fmi3", stringify!($f)),)* }
            }
        }
    };
}

funcs! {
    GetVersion => ALL,
    SetDebugLogging => LIVE,
    InstantiateModelExchange => StartAndEnd.bit(),
    InstantiateCoSimulation => StartAndEnd.bit(),
    InstantiateScheduledExecution => StartAndEnd.bit(),
    FreeInstance => LIVE | Fatal.bit(),
    EnterInitializationMode => Instantiated.bit(),
    ExitInitializationMode => InitializationMode.bit(),
    EnterEventMode => StepMode.bit(),
    Terminate => mask(&[EventMode, StepMode]),
    Reset => LIVE,
    GetFloat32 => GETTABLE,
    GetFloat64 => GETTABLE,
    GetInt8 => GETTABLE,
    GetUInt8 => GETTABLE,
    GetInt16 => GETTABLE,
    GetUInt16 => GETTABLE,
    GetInt32 => GETTABLE,
    GetUInt32 => GETTABLE,
    GetInt64 => GETTABLE,
    GetUInt64 => GETTABLE,
    GetBoolean => GETTABLE,
    GetString => GETTABLE,
    GetBinary => GETTABLE,
    GetClock => EventMode.bit(),
    SetFloat32 => SETTABLE,
    SetFloat64 => SETTABLE,
    SetInt8 => SETTABLE,
    SetUInt8 => SETTABLE,
    SetInt16 => SETTABLE,
    SetUInt16 => SETTABLE,
    SetInt32 => SETTABLE,
    SetUInt32 => SETTABLE,
    SetInt64 => SETTABLE,
    SetUInt64 => SETTABLE,
    SetBoolean => SETTABLE,
    SetString => SETTABLE,
    SetBinary => SETTABLE,
    SetClock => EventMode.bit(),
    GetNumberOfVariableDependencies => DERIVATIVES,
    GetVariableDependencies => DERIVATIVES,
    GetFMUState => LIVE,
    SetFMUState => LIVE,
    FreeFMUState => LIVE,
    SerializedFMUStateSize => LIVE,
    SerializeFMUState => LIVE,
    DeserializeFMUState => LIVE,
    GetDirectionalDerivative => DERIVATIVES,
    GetAdjointDerivative => DERIVATIVES,
    EnterConfigurationMode => mask(&[Instantiated, EventMode, StepMode]),
    ExitConfigurationMode => mask(&[ConfigurationMode, ReconfigurationMode]),
    GetIntervalDecimal => EventMode.bit(),
    GetIntervalFraction => EventMode.bit(),
    GetShiftDecimal => EventMode.bit(),
    GetShiftFraction => EventMode.bit(),
    SetIntervalDecimal => mask(&[EventMode, ConfigurationMode, ReconfigurationMode]),
    SetIntervalFraction => mask(&[EventMode, ConfigurationMode, ReconfigurationMode]),
    SetShiftDecimal => mask(&[ConfigurationMode, ReconfigurationMode]),
    SetShiftFraction => mask(&[ConfigurationMode, ReconfigurationMode]),
    EvaluateDiscreteStates => EventMode.bit(),
    UpdateDiscreteStates => EventMode.bit(),
    EnterContinuousTimeMode => NONE,
    CompletedIntegratorStep => NONE,
    SetTime => NONE,
    SetContinuousStates => NONE,
    GetContinuousStateDerivatives => NONE,
    GetEventIndicators => NONE,
    GetContinuousStates => NONE,
    GetNominalsOfContinuousStates => NONE,
    GetNumberOfEventIndicators => NONE,
    GetNumberOfContinuousStates => NONE,
    EnterStepMode => EventMode.bit(),
    GetOutputDerivatives => mask(&[StepMode, Terminated]),
    DoStep => StepMode.bit(),
    ActivateModelPartition => NONE,
}

impl Func {
    pub fn is_allowed_in(self, s: State) -> bool {
        self.allowed() & s.bit() != 0
    }

    /// Why no state of this instance allows the function, when that is the interface's doing
    /// rather than the state's: said in the refusal message.
    pub fn interface_note(self) -> Option<&'static str> {
        if self.allowed() == NONE {
            Some(if self == Func::ActivateModelPartition {
                "a Scheduled Execution function; this FMU is Co-Simulation only"
            } else {
                "a Model Exchange function; this FMU is Co-Simulation only"
            })
        } else if self.allowed()
            & !mask(&[
                EventMode,
                ConfigurationMode,
                ReconfigurationMode,
                IntermediateUpdateMode,
            ])
            == 0
        {
            Some("only in modes this FMU never enters: it has no event mode, clocks or structural parameters")
        } else {
            None
        }
    }
}

impl fmi2::state_machine::FuncName for Func {
    type Mode = State;
    fn name(self) -> &'static str {
        Func::name(self)
    }
    fn is_allowed_in(self, state: State) -> bool {
        Func::is_allowed_in(self, state)
    }
    /// With the interface a function of another interface belongs to.
    fn refusal(self, state: State) -> String {
        let note = self
            .interface_note()
            .map(|n| format!(" ({n})"))
            .unwrap_or_default();
        format!("not allowed in state {}{note}", state.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REACHED: [State; 6] = [
        Instantiated,
        InitializationMode,
        StepMode,
        Terminated,
        Error,
        Fatal,
    ];

    #[test]
    fn do_step_only_in_step_mode() {
        for s in REACHED {
            assert_eq!(Func::DoStep.is_allowed_in(s), s == StepMode, "{s:?}");
        }
    }

    #[test]
    fn only_freeing_after_a_fatal_error() {
        for f in Func::ALL {
            assert_eq!(
                f.is_allowed_in(Fatal),
                matches!(f, Func::FreeInstance | Func::GetVersion),
                "{f:?}"
            );
        }
    }

    #[test]
    fn every_function_of_the_header_is_in_the_table_once() {
        let names: std::collections::HashSet<_> = Func::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(names.len(), Func::ALL.len());
        assert_eq!(Func::ALL.len(), 75);
        assert!(names.contains("fmi3GetFloat64") && names.contains("fmi3DoStep"));
    }
}
