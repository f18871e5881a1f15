//! The one interface the execution steps every FMU through, whatever its FMI version and
//! interface: the values of the bus's four classes by value reference, the initialization
//! phases, the events around a communication point's inputs, the step. Every call returns a
//! `Result` whose error already names the instance, the model, the call and the time.

use super::clocks::Clocks;
use crate::solver::{Method, Report};
use crate::system::model_description::Interface;
use anyhow::Result;

pub(super) trait Slave: Send {
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()>;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i64], t: f64) -> Result<()>;
    /// Booleans as 0 and 1.
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> Result<()>;
    fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> Result<()>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<()>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i64], t: f64) -> Result<()>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> Result<()>;
    fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> Result<()>;

    /// The experiment's times and tolerance (`None`: the FMU keeps its own), then the start
    /// values may be set.
    fn setup(&mut self, tolerance: Option<f64>, t0: f64, stop: f64) -> Result<()>;
    /// Into (`entering`) or out of FMI 3.0's Configuration Mode (structural parameters are set
    /// there, after `setup` and before the other start values).
    fn configuration_mode(&mut self, entering: bool, t0: f64) -> Result<()>;
    /// Start values set: the connected values are exchanged from here on.
    fn enter_initialization(&mut self, t0: f64) -> Result<()>;
    /// Initialization done; how a Model Exchange slave integrates from here on.
    fn exit_initialization(&mut self, t0: f64, integration: &Integration) -> Result<()>;
    /// Whether new inputs at a communication point are an event the slave must be told of
    /// (`before_inputs`, `after_inputs`): Model Exchange's are; a Co-Simulation FMU takes its
    /// inputs as they come.
    fn inputs_are_events(&self) -> bool {
        false
    }
    /// A communication point's inputs are about to be set (called only where
    /// `inputs_are_events` and a connection ends at one of the instance's inputs).
    fn before_inputs(&mut self, _t: f64) -> Result<()> {
        Ok(())
    }
    /// The inputs have been set.
    fn after_inputs(&mut self, _t: f64) -> Result<()> {
        Ok(())
    }
    /// From `t` to `t + h`; an FMU that ends the simulation returns a
    /// [`Terminated`](super::errors::Terminated) error.
    fn step(&mut self, t: f64, h: f64) -> Result<()>;
    /// Back to the instantiated state, ready for `setup`.
    fn reset(&mut self) -> Result<()>;
    fn terminate(&mut self, t: f64) -> Result<()>;
    /// The FMI 3.0 clocks the master activates and reads, where the slave has any (then it
    /// receives the events of every exchange point).
    fn clocks(&self) -> Option<&Clocks> {
        None
    }
    fn clocks_mut(&mut self) -> Option<&mut Clocks> {
        None
    }
    fn has_clocks(&self) -> bool {
        self.clocks().is_some()
    }
    /// The next time one of its input clocks ticks: the system exchanges its values there too.
    fn next_tick(&self) -> Option<f64> {
        self.clocks().and_then(Clocks::next_tick)
    }
    /// A step that ended early, where a linked output clock ticked: the time it reached (the
    /// system exchanges its values there before the FMU's event is finished).
    fn stopped_at(&self) -> Option<f64> {
        self.clocks().and_then(Clocks::waiting_at)
    }
    /// Can it tell where a step would end early without taking it (`probe`)?
    fn can_probe(&self) -> bool {
        false
    }
    /// Where a step from `t` of `h` would end early (the FMU's first event inside it), the slave
    /// left as it was.
    fn probe(&mut self, _t: f64, _h: f64) -> Result<Option<f64>> {
        Ok(None)
    }
    /// Rollback: can its state be saved before a step and set back after it?
    fn can_save_state(&self) -> bool {
        false
    }
    /// The state saved (replacing the one saved before); asked only where `can_save_state`.
    fn save_state(&mut self, t: f64) -> Result<()> {
        anyhow::bail!("internal: a state saved at t = {t} of a slave that cannot")
    }
    /// Back to the saved state, to take the step from `t` again.
    fn restore_state(&mut self, t: f64) -> Result<()> {
        anyhow::bail!("internal: a state set back at t = {t} of a slave that cannot")
    }
    /// The embedded solver's counts and event iterations, where the master integrates the FMU.
    fn solver_report(&self) -> Option<(Report, u64)> {
        None
    }
}

/// How a slave whose FMU the master integrates does it (Co-Simulation slaves pass it by).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Integration {
    /// The relative tolerance as given to the FMU at setup (`None`: the solver's default).
    pub tolerance: Option<f64>,
    /// For a state of nominal 1 (`None`: the relative tolerance).
    pub atol: Option<f64>,
    pub method: Method,
}

/// Which interface an instance is asked to use: the SSP `implementation` attribute, or the
/// command line's `--interface`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    Any,
    Only(Interface),
}

impl std::str::FromStr for Choice {
    type Err = String;
    fn from_str(s: &str) -> Result<Choice, String> {
        match s {
            "any" => Ok(Choice::Any),
            "CoSimulation" | "cs" => Ok(Choice::Only(Interface::CoSimulation)),
            "ModelExchange" | "me" => Ok(Choice::Only(Interface::ModelExchange)),
            "ScheduledExecution" | "se" => Ok(Choice::Only(Interface::ScheduledExecution)),
            other => Err(format!(
                "`{other}` is not an interface: use cs (CoSimulation), me (ModelExchange), se (ScheduledExecution, FMI 3.0) or any"
            )),
        }
    }
}
