//! What the slaves call on an instance of either FMI version, each call checked (its error names
//! the instance, the model, the call and the time): the values of the four bus classes and the
//! run's phases (`FmuCalls`), and Model Exchange's calls (`ModelExchangeCalls`), so that the Model
//! Exchange slave and its solver are written once for FMI 2.0 and 3.0.

use super::errors::Terminated;
use anyhow::{Result, anyhow};

/// Rounds of the discrete-state update before an event iteration counts as not settling.
const MAX_EVENT_ROUNDS: usize = 100;

pub(super) trait FmuCalls: Send {
    fn name(&self) -> &str;
    fn model_identifier(&self) -> &str;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()>;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i64], t: f64) -> Result<()>;
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> Result<()>;
    fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> Result<()>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<()>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i64], t: f64) -> Result<()>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> Result<()>;
    fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> Result<()>;
    fn setup(&mut self, tolerance: Option<f64>, t0: f64, stop: f64) -> Result<()>;
    fn enter_initialization(&mut self, t0: f64) -> Result<()>;
    fn exit_initialization(&mut self, t0: f64) -> Result<()>;
    /// Into (`entering`) or out of FMI 3.0's Configuration Mode, where structural parameters are
    /// set; only FMUs that have them are asked.
    fn configuration_mode(&mut self, entering: bool, t0: f64) -> Result<()> {
        let _ = entering;
        anyhow::bail!(
            "{}: internal: Configuration Mode asked of an FMU without structural parameters at t = {t0}",
            self.name()
        )
    }
    fn reset(&mut self) -> Result<()>;
    fn terminate(&mut self, t: f64) -> Result<()>;
}

/// What the event iteration's call reports, in either version.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DiscreteStates {
    pub again: bool,
    pub terminate: bool,
    pub nominals_changed: bool,
    pub next_time_event: Option<f64>,
}

/// What an FMU says of a clock's interval (`fmi3GetIntervalDecimal`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Interval {
    NotYetKnown,
    Unchanged(f64),
    Changed(f64),
}

/// Model Exchange's calls; FMI 3.0 Co-Simulation in Event Mode uses the event and clock ones.
pub(super) trait ModelExchangeCalls: FmuCalls {
    /// The names of the calls as this version has them, for messages.
    const GET_DERIVATIVES: &'static str;
    const UPDATE_DISCRETE_STATES: &'static str;
    /// The update's flag that asks for another round.
    const UPDATE_AGAIN_FLAG: &'static str;
    const TERMINATED_IN_UPDATE: &'static str;
    const TERMINATED_IN_COMPLETED_STEP: &'static str;

    /// The numbers of continuous states and event indicators after initialization, given the
    /// model description's (FMI 3.0 asks the FMU: arrays count by element).
    fn sizes(&mut self, declared: (usize, usize), t: f64) -> Result<(usize, usize)>;
    fn set_time(&mut self, t: f64) -> Result<()>;
    fn set_continuous_states(&mut self, x: &[f64], t: f64) -> Result<()>;
    fn get_continuous_states(&mut self, x: &mut [f64], t: f64) -> Result<()>;
    fn get_derivatives(&mut self, dx: &mut [f64], t: f64) -> Result<()>;
    fn get_event_indicators(&mut self, z: &mut [f64], t: f64) -> Result<()>;
    fn get_nominals(&mut self, x: &mut [f64], t: f64) -> Result<()>;
    /// Whether the binary exports the directional derivative (the description must say so too).
    fn has_directional_derivatives(&self) -> bool;
    /// `sensitivity` = (d `unknowns` / d `knowns`) `seed` at the time and states set.
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
        t: f64,
    ) -> Result<()>;
    fn enter_event_mode(&mut self, t: f64) -> Result<()>;
    fn update_discrete_states(&mut self, t: f64) -> Result<DiscreteStates>;
    fn enter_continuous_time_mode(&mut self, t: f64) -> Result<()>;
    /// (enterEventMode, terminateSimulation).
    fn completed_integrator_step(&mut self, t: f64) -> Result<(bool, bool)>;

    /// Clocks (FMI 3.0 only; a description without clocks never leads here): activate these.
    fn activate_clocks(&mut self, vrs: &[u32], t: f64) -> Result<()> {
        let _ = vrs;
        anyhow::bail!(
            "{}: internal: clocks activated at t = {t} in an FMU without clocks",
            self.name()
        )
    }
    /// Which of the output clocks `vrs` tick now (`fmi3GetClock`, once per tick).
    fn ticking_output_clocks(&mut self, vrs: &[u32], active: &mut [bool], t: f64) -> Result<()> {
        let _ = (vrs, active);
        anyhow::bail!(
            "{}: internal: output clocks read at t = {t} of an FMU without clocks",
            self.name()
        )
    }
    fn clock_interval(&mut self, vr: u32, t: f64) -> Result<Interval> {
        let _ = vr;
        anyhow::bail!(
            "{}: internal: a clock interval asked at t = {t} of an FMU without clocks",
            self.name()
        )
    }
    fn clock_shift(&mut self, vr: u32, t: f64) -> Result<f64> {
        let _ = vr;
        anyhow::bail!(
            "{}: internal: a clock shift asked at t = {t} of an FMU without clocks",
            self.name()
        )
    }
}

/// Rollback's calls, for Co-Simulation of either version: an FMU that cannot (or one in a worker
/// process) keeps the defaults.
pub(super) trait StateCalls: FmuCalls {
    /// Whether the state can be saved and set back here (in this process).
    fn can_save_state(&self) -> bool {
        false
    }
    /// The FMU state saved (replacing the one saved before).
    fn save_state(&mut self, t: f64) -> Result<()> {
        anyhow::bail!("{}: internal: no FMU state to save at t = {t}", self.name())
    }
    /// Back to the saved FMU state.
    fn restore_state(&mut self, t: f64) -> Result<()> {
        anyhow::bail!(
            "{}: internal: no FMU state to set back at t = {t}",
            self.name()
        )
    }
}

/// FMI 2.0 Co-Simulation's step.
pub(super) trait CoSimulation2Calls: StateCalls {
    /// `fmi2DoStep` from `t` of `h`; an FMU that ends the simulation (fmi2Discard, then
    /// fmi2Terminated) returns a [`Terminated`] error.
    fn do_step(&mut self, t: f64, h: f64) -> Result<()>;
}

/// What `fmi3DoStep` reports besides its status (checked: the step did not fail).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StepReport {
    pub event_handling_needed: bool,
    pub terminate: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// FMI 3.0 Co-Simulation's calls besides the events and clocks it shares with Model Exchange.
pub(super) trait CoSimulation3Calls: ModelExchangeCalls + StateCalls {
    /// `fmi3DoStep` from `t` of `h`, its status checked.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport>;
    /// Co-Simulation in Event Mode: back to stepping (`fmi3EnterStepMode`).
    fn enter_step_mode(&mut self, t: f64) -> Result<()>;
    /// Whether the FMU exports the FMU state functions (a step can then be tried and undone).
    fn has_fmu_state(&self) -> bool;
    /// `fmi3DoStep` from `t` of `h` tried from a saved FMU state and undone
    /// (`fmi3GetFMUState`, `fmi3DoStep`, `fmi3SetFMUState`, `fmi3FreeFMUState`).
    fn try_step(&mut self, t: f64, h: f64) -> Result<StepReport>;
}

/// FMI 3.0 Scheduled Execution's call.
pub(super) trait ScheduledCalls: ModelExchangeCalls {
    /// The model partition of input clock `clock`, run at `t`; whether the FMU called
    /// `clockUpdate` meanwhile.
    fn activate_model_partition(&mut self, clock: u32, t: f64) -> Result<bool>;
}

/// 32-bit integers an FMU gave, widened into the bus's 64-bit ones.
#[inline]
pub(super) fn widen(from: &[i32], out: &mut [i64]) {
    for (o, v) in out.iter_mut().zip(from) {
        *o = i64::from(*v);
    }
}

/// The bus's 64-bit integers as 32-bit ones into `into` (reused, no allocation once grown), or
/// the index of the first that does not fit.
#[inline]
pub(super) fn narrow(values: &[i64], into: &mut Vec<i32>) -> Result<(), usize> {
    into.clear();
    for (i, v) in values.iter().enumerate() {
        into.push(i32::try_from(*v).map_err(|_| i)?);
    }
    Ok(())
}

/// The event iteration at `t` (in Event Mode, Model Exchange or Co-Simulation): the discrete-state
/// update until it asks for no other round; `each` sees every round's report. An FMU that asks to
/// terminate ends the run with [`Terminated`].
pub(super) fn settle<F: ModelExchangeCalls>(
    fmu: &mut F,
    t: f64,
    mut each: impl FnMut(&mut F, &DiscreteStates) -> Result<()>,
) -> Result<()> {
    for _ in 0..MAX_EVENT_ROUNDS {
        let info = fmu.update_discrete_states(t)?;
        if info.terminate {
            return Err(anyhow::Error::new(Terminated {
                instance: fmu.name().to_string(),
                time: t,
                how: F::TERMINATED_IN_UPDATE,
            }));
        }
        each(fmu, &info)?;
        if !info.again {
            return Ok(());
        }
    }
    Err(anyhow!(
        "{} ({}): {} at t = {t}: the event iteration did not settle in {MAX_EVENT_ROUNDS} rounds ({} stayed true)",
        fmu.name(),
        fmu.model_identifier(),
        F::UPDATE_DISCRETE_STATES,
        F::UPDATE_AGAIN_FLAG
    ))
}

/// The `Slave` functions a slave hands to its `fmu` field's [`FmuCalls`] as they are: the values
/// and the phases but `reset` (after which a slave may have its own state to forget).
macro_rules! delegate_calls {
    () => {
        $crate::execution::fmu_calls::delegate_values!();
        $crate::execution::fmu_calls::delegate_phases!();
    };
}
pub(super) use delegate_calls;

/// The phases a slave hands on as they are: setup, Configuration and Initialization Mode,
/// terminate.
macro_rules! delegate_phases {
    () => {
        fn setup(&mut self, tolerance: Option<f64>, t0: f64, stop: f64) -> anyhow::Result<()> {
            self.fmu.setup(tolerance, t0, stop)
        }
        fn enter_initialization(&mut self, t0: f64) -> anyhow::Result<()> {
            self.fmu.enter_initialization(t0)
        }
        fn configuration_mode(&mut self, entering: bool, t0: f64) -> anyhow::Result<()> {
            self.fmu.configuration_mode(entering, t0)
        }
        fn terminate(&mut self, t: f64) -> anyhow::Result<()> {
            self.fmu.terminate(t)
        }
    };
}
pub(super) use delegate_phases;

/// The value functions a slave hands on as they are.
macro_rules! delegate_values {
    () => {
        #[inline]
        fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> anyhow::Result<()> {
            self.fmu.get_real(vrs, out, t)
        }
        #[inline]
        fn get_integer(&mut self, vrs: &[u32], out: &mut [i64], t: f64) -> anyhow::Result<()> {
            self.fmu.get_integer(vrs, out, t)
        }
        #[inline]
        fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> anyhow::Result<()> {
            self.fmu.get_boolean(vrs, out, t)
        }
        fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> anyhow::Result<()> {
            self.fmu.get_string(vrs, out, t)
        }
        #[inline]
        fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> anyhow::Result<()> {
            self.fmu.set_real(vrs, values, t)
        }
        #[inline]
        fn set_integer(&mut self, vrs: &[u32], values: &[i64], t: f64) -> anyhow::Result<()> {
            self.fmu.set_integer(vrs, values, t)
        }
        #[inline]
        fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> anyhow::Result<()> {
            self.fmu.set_boolean(vrs, values, t)
        }
        fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> anyhow::Result<()> {
            self.fmu.set_string(vrs, values, t)
        }
    };
}
pub(super) use delegate_values;
