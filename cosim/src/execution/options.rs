//! What a run is asked to do: the scheme, start values, what is recorded, logging, strictness,
//! loop settings, interfaces, tolerances and the Model Exchange solvers.

use super::exchange::LoopSettings;
use super::isolated::Isolation;
use super::slave::Choice;
use super::tolerance::Tolerances;
use crate::algorithm::ecco::EccoSettings;
use crate::algorithm::{AlgorithmKind, Scheme};
use crate::solver::Method;

/// `--solver`: how the Model Exchange instances are integrated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Solvers {
    /// For every instance not named in `per_instance`.
    pub default: Method,
    /// (instance, method); a later entry for the same instance wins.
    pub per_instance: Vec<(String, Method)>,
}

impl Solvers {
    pub fn for_instance(&self, name: &str) -> Method {
        self.per_instance
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map_or(self.default, |(_, m)| *m)
    }
}

/// A start value override `instance.variable=value` (the instance may be `subsystem.instance`).
#[derive(Debug, Clone)]
pub struct Override {
    pub instance: String,
    pub variable: String,
    pub value: String,
}

impl std::str::FromStr for Override {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}`: expected INSTANCE.VARIABLE=VALUE"))?;
        let (instance, variable) = name
            .split_once('.')
            .ok_or_else(|| format!("`{s}`: expected INSTANCE.VARIABLE=VALUE"))?;
        Ok(Override {
            instance: instance.trim().into(),
            variable: variable.trim().into(),
            value: value.trim().into(),
        })
    }
}

/// How [`Execution`](super::Execution) runs a system; `Options::default()` is `cosim run`'s default.
#[derive(Debug, Clone)]
pub struct Options {
    pub scheme: Scheme,
    pub overrides: Vec<Override>,
    /// Variables to record as (instance, variable); `None`: every output.
    pub record: Option<Vec<(String, String)>>,
    /// Ask the FMUs for their info messages too.
    pub fmu_logging: bool,
    /// Warnings become errors: start values the FMU does not hold after initialization, and
    /// model descriptions that break FMI 2.0's rules.
    pub strict: bool,
    pub loops: LoopSettings,
    /// `--interface INSTANCE=cs|me|any`: overrides the system's `implementation` per instance.
    pub interfaces: Vec<(String, Choice)>,
    pub tolerances: Tolerances,
    pub solvers: Solvers,
    /// Instances out of this process: in worker processes of their own, or on remote hosts.
    pub isolation: Isolation,
    /// FMI 3.0 Co-Simulation FMUs that have Event Mode run in it, with early return: cosim
    /// handles their events where they occur. Without it only those with clocks do (they need it).
    pub event_mode: bool,
    /// `--threads`: the threads the FMUs step on (`None`: the machine's cores where the system
    /// has at least 16 FMUs per core, else one).
    pub threads: Option<usize>,
    /// `--algorithm`: fixed step or ECCO (`None`: the system's own, an OSP `<Algorithm>`; else
    /// fixed step).
    pub algorithm: Option<AlgorithmKind>,
    /// `--ecco-*`: ECCO's settings over the system's `<EccoConfiguration>` (or the defaults).
    pub ecco: EccoSettings,
    /// `--rollback`: ECCO takes a step whose energy residual exceeds the tolerance again, smaller,
    /// from the FMUs' saved states.
    pub rollback: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            scheme: Scheme::GaussSeidel,
            overrides: Vec::new(),
            record: None,
            fmu_logging: false,
            strict: false,
            loops: LoopSettings::default(),
            interfaces: Vec::new(),
            tolerances: Tolerances::default(),
            solvers: Solvers::default(),
            isolation: Isolation::default(),
            event_mode: false,
            threads: None,
            algorithm: None,
            ecco: EccoSettings::default(),
            rollback: false,
        }
    }
}
