//! The FMI 3.0 sample clock of a sampled-data model ([`crate::ModelInfo::with_sample_clock`]):
//! the importer activates it in Event Mode at each tick, the clocked inputs and outputs can be
//! accessed while it ticks, and fmi3UpdateDiscreteStates commits the sample, one
//! [`Model::do_step`] from the tick's time over the interval, as one fmi2DoStep would.

use super::{Instance, Outputs};
use crate::api::Call;
use crate::fmi2::ffi::fmi2Status;
use crate::state::State;
use crate::{Model, SampleClock, Variable};

impl<M: Model> Instance<M> {
    pub fn clock_ticking(&self) -> bool {
        self.core.clock_ticking
    }

    /// fmi3SetClock (Event Mode only, checked by the caller).
    pub fn set_clock(&mut self, active: bool) {
        if active && !self.core.clock_ticking {
            // A tick takes a new sample, even at the time of the last one.
            self.core.outputs = Outputs::Stale;
        }
        self.core.clock_ticking = active;
    }

    /// The clock's interval: its parameter's current value.
    pub fn clock_interval(&self, clock: &SampleClock) -> Result<f64, fmi2Status> {
        match clock.interval_reference(M::info()) {
            Ok(vr) => Ok(self.core.values.real[vr as usize]),
            Err(e) => Err(self.error(&e)),
        }
    }

    /// A clocked variable is accessible in Instantiated and Initialization Mode and while its
    /// clock ticks; elsewhere `function` is refused with the reason.
    pub fn check_clocked_access(&self, v: &Variable, function: &str) -> Result<(), fmi2Status> {
        let Some(clock) = &M::info().sample_clock else {
            return Ok(());
        };
        let ticking = self.core.clock_ticking && self.live_state() == State::EventMode;
        if !clock.clocks(v)
            || ticking
            || matches!(
                self.live_state(),
                State::Instantiated | State::InitializationMode
            )
        {
            return Ok(());
        }
        Err(self.error(&format!(
            "{function}: `{}` is clocked by `{}`: it can be accessed only while `{}` ticks (Event Mode, after fmi3SetClock) or in Initialization Mode; state {}, clock {}",
            v.name,
            clock.name,
            clock.name,
            self.api.state_name(self.machine),
            if self.core.clock_ticking { "active" } else { "inactive" }
        )))
    }

    /// fmi3UpdateDiscreteStates while the clock ticks: the sample is committed and the clock
    /// goes inactive. A model error leaves the instance in the error state.
    pub(super) fn commit_tick(&mut self, clock: &SampleClock) -> Result<(), fmi2Status> {
        let name = self.api.name(Call::NewDiscreteStates);
        let interval = self.clock_interval(clock)?;
        let time = self.core.time;
        let result = self.refresh_outputs(false).and_then(|()| {
            let core = &mut self.core;
            match core.model.as_mut() {
                Some(model) => model.do_step(&mut core.values, time, interval),
                None => Err("model not initialized".to_string()),
            }
        });
        self.core.clock_ticking = false;
        match result {
            Ok(()) => {
                self.core.outputs = Outputs::Held;
                Ok(())
            }
            Err(e) => {
                self.enter(State::Error);
                Err(self.error(&format!(
                    "{name}: the tick of `{}` at t = {time}: {e}",
                    clock.name
                )))
            }
        }
    }

    /// Leaving Event Mode with an uncommitted tick would lose the sample.
    pub(super) fn refuse_open_tick(&self, function: &str) -> Result<(), fmi2Status> {
        match &M::info().sample_clock {
            Some(clock) if self.core.clock_ticking => Err(self.error(&format!(
                "{function}: `{}` ticks at t = {}: call fmi3UpdateDiscreteStates first to take the sample",
                clock.name, self.core.time
            ))),
            _ => Ok(()),
        }
    }
}
