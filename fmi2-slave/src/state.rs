//! The FMI 2.0 Co-Simulation state machine: one bit per state and one allowed-state mask per
//! function, as in the standard's state chart.

use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepInProgress = 8,
    StepFailed = 16,
    StepCanceled = 32,
    Terminated = 64,
    Error = 128,
}

/// `Fatal` is kept apart from the mask bits: in it nothing but `fmi2FreeInstance` is allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Machine {
    Live(State),
    Fatal,
}

impl State {
    pub const ALL: [State; 8] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
    ];

    pub fn from_u8(v: u8) -> Option<State> {
        State::ALL.into_iter().find(|s| *s as u8 == v)
    }
}

impl fmt::Display for Machine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Machine::Live(State::Instantiated) => "instantiated",
            Machine::Live(State::InitializationMode) => "initializationMode",
            Machine::Live(State::StepComplete) => "stepComplete",
            Machine::Live(State::StepInProgress) => "stepInProgress",
            Machine::Live(State::StepFailed) => "stepFailed",
            Machine::Live(State::StepCanceled) => "stepCanceled",
            Machine::Live(State::Terminated) => "terminated",
            Machine::Live(State::Error) => "error",
            Machine::Fatal => "fatal",
        };
        f.write_str(name)
    }
}

use State::*;

const fn mask(states: &[State]) -> u8 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i] as u8;
        i += 1;
    }
    m
}

/// Every FMI 2.0 function that takes an instance, with the states it may be called in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetValue,
    SetReal,
    SetOther,
    FmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

const ANY_BUT_IN_PROGRESS: u8 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const READABLE: u8 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);

impl Function {
    #[inline]
    pub const fn allowed(self) -> u8 {
        match self {
            Function::SetDebugLogging => ANY_BUT_IN_PROGRESS | StepInProgress as u8,
            Function::SetupExperiment | Function::EnterInitializationMode => Instantiated as u8,
            Function::ExitInitializationMode => InitializationMode as u8,
            Function::Terminate => mask(&[StepComplete, StepFailed]),
            Function::Reset | Function::FmuState => ANY_BUT_IN_PROGRESS,
            Function::GetValue | Function::GetDirectionalDerivative => READABLE,
            Function::SetReal | Function::SetOther => {
                mask(&[Instantiated, InitializationMode, StepComplete])
            }
            Function::SetRealInputDerivatives => {
                mask(&[Instantiated, InitializationMode, StepComplete])
            }
            Function::GetRealOutputDerivatives => {
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            Function::DoStep => StepComplete as u8,
            Function::CancelStep => StepInProgress as u8,
            Function::GetStatus => mask(&[StepComplete, StepInProgress, StepFailed, Terminated]),
        }
    }

    #[inline]
    pub fn allows(self, machine: Machine) -> bool {
        match machine {
            Machine::Live(s) => self.allowed() & s as u8 != 0,
            Machine::Fatal => false,
        }
    }
}
