//! Which relative tolerance each FMU gets in `fmi2SetupExperiment` (and, for Model Exchange, the
//! master's solver): `--rtol` for every FMU where given; else the model's own DefaultExperiment
//! tolerance, as FMPy passes it; else none for Co-Simulation (`toleranceDefined = false`, the FMU
//! keeps its own) and the solver's default for Model Exchange.

use crate::system::model_description::{Interface, ModelDescription};

/// The solver's relative tolerance for a Model Exchange FMU that states none.
pub const DEFAULT_ME_RTOL: f64 = 1e-6;

/// `--rtol` / `--atol` as given.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tolerances {
    /// Overrides every FMU's tolerance, Co-Simulation and Model Exchange.
    pub rtol: Option<f64>,
    /// Model Exchange: absolute tolerance of a state whose nominal value is 1 (scaled by each
    /// state's nominal); `None`: the relative tolerance, as FMPy does.
    pub atol: Option<f64>,
}

/// Where an FMU's tolerance came from, for the run's report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    CommandLine,
    DefaultExperiment,
    SolverDefault,
    /// Co-Simulation without one: `toleranceDefined = false`.
    None,
}

impl Origin {
    /// For the run's report.
    pub fn describe(self) -> &'static str {
        match self {
            Origin::CommandLine => "--rtol",
            Origin::DefaultExperiment => "its DefaultExperiment",
            Origin::SolverDefault => "cosim's solver default",
            Origin::None => "none declared",
        }
    }
}

impl Tolerances {
    /// The tolerance an FMU driven through `md.interface` gets, and where it came from.
    pub fn for_fmu(&self, md: &ModelDescription) -> (Option<f64>, Origin) {
        let declared = md
            .default_experiment
            .tolerance
            .filter(|t| *t > 0.0 && t.is_finite());
        match (self.rtol, declared, md.interface) {
            (Some(t), _, _) => (Some(t), Origin::CommandLine),
            (None, Some(t), _) => (Some(t), Origin::DefaultExperiment),
            (None, None, Interface::ModelExchange) => {
                (Some(DEFAULT_ME_RTOL), Origin::SolverDefault)
            }
            (None, None, Interface::CoSimulation | Interface::ScheduledExecution) => {
                (None, Origin::None)
            }
        }
    }
}
