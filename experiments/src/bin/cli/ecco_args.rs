//! The flags of a run whose step ECCO controls: the algorithm, its settings over the system's
//! `<EccoConfiguration>`, and rollback.

use crate::numbers::{non_negative, positive};
use clap::Args;
use cosim::algorithm::AlgorithmKind;
use cosim::algorithm::ecco::EccoSettings;

#[derive(Args, Clone, Default)]
pub struct EccoArgs {
    /// How the communication step is chosen: fixed-step, or ecco (each power bond's energy
    /// residual sets the next step; the first is --step) [default: the system's <Algorithm> (an
    /// OSP configuration), else fixed-step].
    #[arg(long, value_name = "fixed-step|ecco")]
    pub algorithm: Option<AlgorithmKind>,
    /// ECCO: relative and absolute tolerance of the energy residual [default: the system's
    /// EccoConfiguration, else 1e-3].
    #[arg(long, value_name = "TOL", value_parser = positive)]
    pub ecco_tolerance: Option<f64>,
    /// ECCO: relative tolerance alone (over --ecco-tolerance).
    #[arg(long, value_name = "TOL", value_parser = non_negative)]
    pub ecco_rtol: Option<f64>,
    /// ECCO: absolute tolerance alone (over --ecco-tolerance).
    #[arg(long, value_name = "TOL", value_parser = non_negative)]
    pub ecco_atol: Option<f64>,
    /// ECCO: smallest step in s [default: the system's, else --step / 10].
    #[arg(long, value_name = "SECONDS", value_parser = positive)]
    pub ecco_min_step: Option<f64>,
    /// ECCO: largest step in s [default: the system's, else 100 --step].
    #[arg(long, value_name = "SECONDS", value_parser = positive)]
    pub ecco_max_step: Option<f64>,
    /// ECCO: safety factor of the step-size controller [default: the system's, else 0.99].
    #[arg(long, value_name = "FACTOR", value_parser = positive)]
    pub ecco_safety: Option<f64>,
    /// ECCO: smallest factor a step may change by [default: the system's, else 0.2].
    #[arg(long, value_name = "FACTOR", value_parser = positive)]
    pub ecco_min_rate: Option<f64>,
    /// ECCO: largest factor a step may change by [default: the system's, else 1.5].
    #[arg(long, value_name = "FACTOR", value_parser = positive)]
    pub ecco_max_rate: Option<f64>,
    /// ECCO: proportional gain of the PI controller [default: the system's, else 0.2].
    #[arg(long, value_name = "GAIN", value_parser = non_negative)]
    pub ecco_p_gain: Option<f64>,
    /// ECCO: integral gain of the PI controller [default: the system's, else 0.15].
    #[arg(long, value_name = "GAIN", value_parser = non_negative)]
    pub ecco_i_gain: Option<f64>,
    /// ECCO: a step whose energy residual exceeds the tolerance is taken again, smaller, from
    /// the FMU states saved before it (every FMU must get and set its state).
    #[arg(long)]
    pub rollback: bool,
}

impl EccoArgs {
    pub fn settings(&self) -> EccoSettings {
        EccoSettings {
            rel_tolerance: self.ecco_rtol.or(self.ecco_tolerance),
            abs_tolerance: self.ecco_atol.or(self.ecco_tolerance),
            min_step_size: self.ecco_min_step,
            max_step_size: self.ecco_max_step,
            safety_factor: self.ecco_safety,
            min_change_rate: self.ecco_min_rate,
            max_change_rate: self.ecco_max_rate,
            p_gain: self.ecco_p_gain,
            i_gain: self.ecco_i_gain,
        }
    }
}
