//! The FMI 2.0 state machine of both interfaces: one bit per state and one allowed-state mask per
//! function, as in the standard's state charts. Co-Simulation and Model Exchange share the
//! instantiated, initialization, terminated and error states; an instance only ever reaches the
//! states of the interface it was instantiated for, so one mask per function serves both.

use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepInProgress = 8,
    StepFailed = 16,
    StepCanceled = 32,
    Terminated = 64,
    Error = 128,
    /// Model Exchange only.
    EventMode = 256,
    ContinuousTimeMode = 512,
}

/// `Fatal` is kept apart from the mask bits: in it nothing but `fmi2FreeInstance` is allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Machine {
    Live(State),
    Fatal,
}

impl State {
    pub const ALL: [State; 10] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::EventMode,
        State::ContinuousTimeMode,
    ];

    pub fn from_bits(v: u16) -> Option<State> {
        State::ALL.into_iter().find(|s| *s as u16 == v)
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
            Machine::Live(State::EventMode) => "eventMode",
            Machine::Live(State::ContinuousTimeMode) => "continuousTimeMode",
            Machine::Fatal => "fatal",
        };
        f.write_str(name)
    }
}

use State::*;

const fn mask(states: &[State]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i] as u16;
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
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetEventIndicators,
    GetContinuousStates,
    GetDerivatives,
    GetNominalsOfContinuousStates,
    /// FMI 3.0: getters, also in the instantiated state (the start values).
    GetValueFmi3,
    /// FMI 3.0: fmi3EnterEventMode, from Continuous-Time Mode only (no Event Mode in
    /// Co-Simulation is offered).
    EnterEventModeFmi3,
    /// FMI 3.0: fmi3GetIntervalDecimal and fmi3GetShiftDecimal of a sample clock.
    ClockTiming,
    /// Calls allowed in every state: structural questions, and the functions an FMU declares it
    /// does not provide (refused with a reason wherever they are called).
    Any,
}

const ANY_BUT_IN_PROGRESS: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
const READABLE: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
/// Where Model Exchange reads its states and event indicators.
const ME_READABLE: u16 = mask(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);

impl Function {
    #[inline]
    pub const fn allowed(self) -> u16 {
        match self {
            Function::SetDebugLogging => ANY_BUT_IN_PROGRESS | StepInProgress as u16,
            Function::SetupExperiment | Function::EnterInitializationMode => Instantiated as u16,
            Function::ExitInitializationMode => InitializationMode as u16,
            Function::Terminate => mask(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]),
            Function::Reset | Function::FmuState => ANY_BUT_IN_PROGRESS,
            Function::GetValue | Function::GetDirectionalDerivative => READABLE,
            Function::SetReal => mask(&[
                Instantiated,
                InitializationMode,
                StepComplete,
                EventMode,
                ContinuousTimeMode,
            ]),
            // Discrete inputs change at events only.
            Function::SetOther => {
                mask(&[Instantiated, InitializationMode, StepComplete, EventMode])
            }
            Function::SetRealInputDerivatives => {
                mask(&[Instantiated, InitializationMode, StepComplete])
            }
            Function::GetRealOutputDerivatives => {
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            Function::DoStep => StepComplete as u16,
            Function::CancelStep => StepInProgress as u16,
            Function::GetStatus => mask(&[StepComplete, StepInProgress, StepFailed, Terminated]),
            Function::EnterEventMode | Function::SetTime => mask(&[EventMode, ContinuousTimeMode]),
            Function::NewDiscreteStates | Function::EnterContinuousTimeMode => EventMode as u16,
            Function::CompletedIntegratorStep | Function::SetContinuousStates => {
                ContinuousTimeMode as u16
            }
            Function::GetEventIndicators | Function::GetContinuousStates => ME_READABLE,
            Function::GetDerivatives => mask(&[EventMode, ContinuousTimeMode, Terminated, Error]),
            Function::GetValueFmi3 => READABLE | Instantiated as u16,
            Function::EnterEventModeFmi3 => ContinuousTimeMode as u16,
            Function::ClockTiming => mask(&[InitializationMode, EventMode]),
            Function::Any => ANY_BUT_IN_PROGRESS,
            Function::GetNominalsOfContinuousStates => mask(&[
                Instantiated,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ]),
        }
    }

    #[inline]
    pub fn allows(self, machine: Machine) -> bool {
        match machine {
            Machine::Live(s) => self.allowed() & s as u16 != 0,
            Machine::Fatal => false,
        }
    }
}
