//! An FMI 3.0 Co-Simulation FMU as a slave, in either of the standard's two ways (4.1):
//! - without Event Mode: the FMU handles its events inside `fmi3DoStep` (FMPy's default);
//! - with Event Mode and early return: `fmi3DoStep` stops at the FMU's event (`earlyReturn`,
//!   `lastSuccessfulTime`), cosim handles it in Event Mode and steps on to the communication
//!   point; and cosim activates the FMU's time-based input clocks at their ticks, each tick an
//!   exchange point of the whole system, as in Model Exchange.

use super::clocked_values::clocked_values;
use super::clocks::{Clocks, output_clock_ticked, same_time};
use super::errors::Terminated;
use super::fmu_calls::{CoSimulation3Calls, delegate_phases, settle};
use super::slave::{Integration, Slave};
use crate::system::model_description::ModelDescription;
use anyhow::{Result, bail};

const FROM_DO_STEP: &str = "terminateSimulation from fmi3DoStep";

/// Early returns in a row without time advancing before a step counts as stuck.
const MAX_RETURNS_IN_PLACE: usize = 100;

pub(super) struct CoSimulation3<F> {
    fmu: F,
    /// A step that completed with terminateSimulation (from fmi3DoStep, or from the update of an
    /// event inside it): its end point's values are valid and recorded (as FMPy does); the run
    /// ends at the next step. The time, and the call that said so.
    terminate_requested: Option<(f64, &'static str)>,
    /// Instantiated with `eventModeUsed` and `earlyReturnAllowed`.
    event_mode: bool,
    /// With Event Mode: the input clocks cosim activates and the output clocks it reads.
    clocks: Option<Clocks>,
    /// With Event Mode, and the FMU can get and set its state: a step can be tried and undone.
    can_probe: bool,
    /// Without Event Mode, and the FMU can get and set its state: rollback can take a step again
    /// (with `terminate_requested` as it was when the state was saved).
    can_save: bool,
    saved_terminate: Option<(f64, &'static str)>,
}

impl<F: CoSimulation3Calls> CoSimulation3<F> {
    pub(super) fn new(fmu: F, md: &ModelDescription, event_mode: bool) -> CoSimulation3<F> {
        CoSimulation3 {
            terminate_requested: None,
            event_mode,
            clocks: if event_mode { Clocks::of(md) } else { None },
            can_probe: event_mode && md.capabilities.can_get_and_set_state && fmu.has_fmu_state(),
            can_save: !event_mode && md.capabilities.can_get_and_set_state && fmu.can_save_state(),
            saved_terminate: None,
            fmu,
        }
    }

    /// The step after one that asked to terminate: the run ends (out of line, so that the
    /// step saves no registers for it).
    #[cold]
    #[inline(never)]
    fn terminated(&self) -> Result<()> {
        let (time, how) = self.terminate_requested.unwrap_or((f64::NAN, FROM_DO_STEP));
        Err(anyhow::Error::new(Terminated {
            instance: self.fmu.name().to_string(),
            time,
            how,
        }))
    }

    /// In Event Mode at `t`: the event iteration, the clocks scheduled on, back to Step Mode.
    fn finish_event(&mut self, t: f64) -> Result<()> {
        settle(&mut self.fmu, t, |_, _| Ok(()))?;
        if let Some(c) = &mut self.clocks {
            c.after_event(&mut self.fmu, t)?;
        }
        self.fmu.enter_step_mode(t)
    }

    /// With Event Mode: `fmi3DoStep` from `t` until `t + h` is reached, each early return's
    /// event handled where the FMU stopped (the inputs stay as set at `t`).
    #[inline(never)]
    fn step_through_events(&mut self, t: f64, h: f64) -> Result<()> {
        let end = t + h;
        let (mut now, mut in_place) = (t, 0);
        loop {
            let outcome = self.fmu.do_step(now, end - now)?;
            // An FMU's own step grid may stop a rounding error off the step's ends.
            let reached = match outcome.last_successful_time {
                _ if !outcome.early_return => end,
                last if same_time(last, end) => end,
                last if same_time(last, now) => now,
                last => last,
            };
            if !(reached >= now && reached <= end) {
                bail!(
                    "{} ({}): fmi3DoStep from t = {now} to {end} returned early with lastSuccessfulTime = {reached}, outside the step",
                    self.fmu.name(),
                    self.fmu.model_identifier()
                );
            }
            if outcome.terminate {
                self.terminate_requested = Some((reached, FROM_DO_STEP));
                return Ok(());
            }
            if outcome.event_handling_needed {
                log::debug!("{}: event at t = {reached}", self.fmu.name());
                self.fmu.enter_event_mode(reached)?;
                if output_clock_ticked(&mut self.clocks, &mut self.fmu, reached)? {
                    // The step ends here; the exchange at `reached` finishes the event.
                    return Ok(());
                }
                match self.finish_event(reached) {
                    Err(e) if e.is::<Terminated>() => {
                        self.terminate_requested = Some((reached, F::TERMINATED_IN_UPDATE));
                        return Ok(());
                    }
                    other => other?,
                }
            }
            if reached >= end {
                return Ok(());
            }
            in_place = if reached > now { 0 } else { in_place + 1 };
            if in_place > MAX_RETURNS_IN_PLACE {
                bail!(
                    "{} ({}): fmi3DoStep returned early at t = {now} {MAX_RETURNS_IN_PLACE} times in a row without advancing",
                    self.fmu.name(),
                    self.fmu.model_identifier()
                );
            }
            now = reached;
        }
    }
}

impl<F: CoSimulation3Calls> Slave for CoSimulation3<F> {
    delegate_phases!();
    clocked_values!();

    fn exit_initialization(&mut self, t0: f64, _: &Integration) -> Result<()> {
        if let Some(c) = &mut self.clocks {
            c.initialize(&mut self.fmu, t0)?;
        }
        self.fmu.exit_initialization(t0)?;
        // With Event Mode the FMU leaves initialization in Event Mode.
        if self.event_mode && !output_clock_ticked(&mut self.clocks, &mut self.fmu, t0)? {
            self.finish_event(t0)?;
        }
        if let Some(c) = &mut self.clocks {
            c.initialized();
        }
        Ok(())
    }

    fn inputs_are_events(&self) -> bool {
        self.clocks.is_some()
    }

    /// A clock ticks at this exchange point: Event Mode (unless an output clock's tick stopped
    /// the step here, in it), the input clocks due activated, before the inputs.
    fn before_inputs(&mut self, t: f64) -> Result<()> {
        if let Some(c) = &mut self.clocks
            && c.any_due(t)
        {
            if c.waiting_at().is_none() {
                self.fmu.enter_event_mode(t)?;
            }
            c.activate_due(&mut self.fmu, t)?;
        }
        Ok(())
    }

    fn after_inputs(&mut self, t: f64) -> Result<()> {
        match &mut self.clocks {
            Some(c) if c.ticking() || c.waiting_at().is_some() => {
                // A linked output clock that ticks now waits for another exchange at `t`.
                if c.read_output_clocks(&mut self.fmu, t)? {
                    return Ok(());
                }
                c.before_update(&mut self.fmu, t)?;
                self.finish_event(t)
            }
            _ => Ok(()),
        }
    }

    #[inline]
    fn step(&mut self, t: f64, h: f64) -> Result<()> {
        if self.terminate_requested.is_some() {
            return self.terminated();
        }
        if self.event_mode {
            return self.step_through_events(t, h);
        }
        if self.fmu.do_step(t, h)?.terminate {
            self.terminate_requested = Some((t + h, FROM_DO_STEP));
        }
        Ok(())
    }

    fn clocks(&self) -> Option<&Clocks> {
        self.clocks.as_ref()
    }

    fn can_probe(&self) -> bool {
        self.can_probe
    }

    /// `fmi3DoStep` tried from a saved FMU state (`fmi3GetFMUState`) and undone
    /// (`fmi3SetFMUState`): where the FMU would return early, if it would.
    fn probe(&mut self, t: f64, h: f64) -> Result<Option<f64>> {
        let outcome = self.fmu.try_step(t, h)?;
        let (end, at) = (t + h, outcome.last_successful_time);
        let inside = at > t && at < end && !same_time(at, t) && !same_time(at, end);
        Ok((outcome.early_return && inside).then_some(at))
    }

    fn clocks_mut(&mut self) -> Option<&mut Clocks> {
        self.clocks.as_mut()
    }

    fn can_save_state(&self) -> bool {
        self.can_save
    }

    fn save_state(&mut self, t: f64) -> Result<()> {
        self.saved_terminate = self.terminate_requested;
        self.fmu.save_state(t)
    }

    fn restore_state(&mut self, t: f64) -> Result<()> {
        self.terminate_requested = self.saved_terminate;
        self.fmu.restore_state(t)
    }

    fn reset(&mut self) -> Result<()> {
        self.terminate_requested = None;
        if let Some(c) = &mut self.clocks {
            c.reset();
        }
        self.fmu.reset()
    }
}
