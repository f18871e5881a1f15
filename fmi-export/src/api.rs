//! The names an instance speaks in its messages. The same call is `fmi2GetReal` to an FMI 2.0
//! importer and `fmi3GetFloat64` to an FMI 3.0 one; the instance behind both is the same.

use crate::state::{Machine, State};

/// The FMI version an instance was instantiated through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Api {
    Fmi2,
    Fmi3,
}

macro_rules! calls {
    ($($call:ident => $fmi2:literal, $fmi3:literal;)*) => {
        /// The calls whose names appear in the instance's messages.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Call { $($call),* }

        impl Api {
            pub fn name(self, call: Call) -> &'static str {
                match (self, call) {
                    $((Api::Fmi2, Call::$call) => concat!("fmi2", $fmi2),
                      (Api::Fmi3, Call::$call) => concat!("fmi3", $fmi3),)*
                }
            }
        }
    };
}

calls! {
    SetDebugLogging => "SetDebugLogging", "SetDebugLogging";
    SetupExperiment => "SetupExperiment", "EnterInitializationMode";
    ExitInitializationMode => "ExitInitializationMode", "ExitInitializationMode";
    GetReal => "GetReal", "GetFloat64";
    GetInteger => "GetInteger", "GetInt32";
    SetReal => "SetReal", "SetFloat64";
    SetInteger => "SetInteger", "SetInt32";
    DoStep => "DoStep", "DoStep";
    NewDiscreteStates => "NewDiscreteStates", "UpdateDiscreteStates";
    SetTime => "SetTime", "SetTime";
    SetContinuousStates => "SetContinuousStates", "SetContinuousStates";
    GetContinuousStates => "GetContinuousStates", "GetContinuousStates";
    GetDerivatives => "GetDerivatives", "GetContinuousStateDerivatives";
    GetEventIndicators => "GetEventIndicators", "GetEventIndicators";
    GetNominals => "GetNominalsOfContinuousStates", "GetNominalsOfContinuousStates";
    GetDirectionalDerivative => "GetDirectionalDerivative", "GetDirectionalDerivative";
}

impl Api {
    /// The standard's name of the real type (`Real`, `Float64`).
    pub fn real(self) -> &'static str {
        match self {
            Api::Fmi2 => "Real",
            Api::Fmi3 => "Float64",
        }
    }

    /// The standard's name of the integer type (`Integer`, `Int32`).
    pub fn integer(self) -> &'static str {
        match self {
            Api::Fmi2 => "Integer",
            Api::Fmi3 => "Int32",
        }
    }

    /// A state as the version's state chart names it (FMI 3.0 calls stepComplete Step Mode).
    pub fn state_name(self, machine: Machine) -> String {
        match (self, machine) {
            (Api::Fmi2, m) => m.to_string(),
            (Api::Fmi3, Machine::Live(State::Instantiated)) => "Instantiated".into(),
            (Api::Fmi3, Machine::Live(State::InitializationMode)) => "Initialization Mode".into(),
            (Api::Fmi3, Machine::Live(State::StepComplete)) => "Step Mode".into(),
            (Api::Fmi3, Machine::Live(State::EventMode)) => "Event Mode".into(),
            (Api::Fmi3, Machine::Live(State::ContinuousTimeMode)) => "Continuous-Time Mode".into(),
            (Api::Fmi3, Machine::Live(State::Terminated)) => "Terminated".into(),
            (Api::Fmi3, Machine::Live(State::Error)) => "Error".into(),
            // Fatal, and the FMI 2.0 step states an FMI 3.0 instance never enters.
            (Api::Fmi3, m) => m.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_version() {
        assert_eq!(Api::Fmi2.name(Call::GetReal), "fmi2GetReal");
        assert_eq!(Api::Fmi3.name(Call::GetReal), "fmi3GetFloat64");
        assert_eq!(
            Api::Fmi3.name(Call::SetupExperiment),
            "fmi3EnterInitializationMode"
        );
        assert_eq!(
            Api::Fmi3.state_name(Machine::Live(State::StepComplete)),
            "Step Mode"
        );
        assert_eq!(
            Api::Fmi2.state_name(Machine::Live(State::StepComplete)),
            "stepComplete"
        );
    }
}
