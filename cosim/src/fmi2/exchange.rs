//! The Model Exchange calls of an [`Instance`]; each slice length is the caller's vector length.

use super::instance::{Instance, Status};
use fmi::fmi2::binding;

/// What `fmi2NewDiscreteStates` reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventInfo {
    pub again: bool,
    pub terminate: bool,
    pub states_changed: bool,
    pub nominals_changed: bool,
    pub next_time_event: Option<f64>,
}

impl Instance {
    pub fn enter_event_mode(&mut self) -> Status {
        // SAFETY: a live component whose binding has the function (checked at instantiation).
        Status::from_raw(unsafe { self.binding.fmi2EnterEventMode(self.component) })
    }

    pub fn enter_continuous_time_mode(&mut self) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe { self.binding.fmi2EnterContinuousTimeMode(self.component) })
    }

    pub fn new_discrete_states(&mut self) -> (Status, EventInfo) {
        let mut info = binding::fmi2EventInfo::default();
        // SAFETY: as above; `info` is a writable fmi2EventInfo.
        let s = Status::from_raw(unsafe {
            self.binding
                .fmi2NewDiscreteStates(self.component, &mut info)
        });
        let event = EventInfo {
            again: info.newDiscreteStatesNeeded != 0,
            terminate: info.terminateSimulation != 0,
            states_changed: info.valuesOfContinuousStatesChanged != 0,
            nominals_changed: info.nominalsOfContinuousStatesChanged != 0,
            next_time_event: (info.nextEventTimeDefined != 0).then_some(info.nextEventTime),
        };
        (s, event)
    }

    /// `(status, enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(&mut self) -> (Status, bool, bool) {
        let (mut event, mut terminate) = (0, 0);
        // SAFETY: as above; both flags are writable.
        let s = Status::from_raw(unsafe {
            self.binding
                .fmi2CompletedIntegratorStep(self.component, 1, &mut event, &mut terminate)
        });
        (s, event != 0, terminate != 0)
    }

    #[inline]
    pub fn set_time(&mut self, t: f64) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe { self.binding.fmi2SetTime(self.component, t) })
    }

    #[inline]
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        // SAFETY: as above; `x` holds x.len() values.
        Status::from_raw(unsafe {
            self.binding
                .fmi2SetContinuousStates(self.component, x.as_ptr(), x.len())
        })
    }

    #[inline]
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        // SAFETY: as above; `x` holds x.len() writable values.
        Status::from_raw(unsafe {
            self.binding
                .fmi2GetContinuousStates(self.component, x.as_mut_ptr(), x.len())
        })
    }

    #[inline]
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe {
            self.binding
                .fmi2GetDerivatives(self.component, dx.as_mut_ptr(), dx.len())
        })
    }

    #[inline]
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe {
            self.binding
                .fmi2GetEventIndicators(self.component, z.as_mut_ptr(), z.len())
        })
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe {
            self.binding
                .fmi2GetNominalsOfContinuousStates(self.component, x.as_mut_ptr(), x.len())
        })
    }

    /// Whether the binary exports `fmi2GetDirectionalDerivative`.
    pub fn has_directional_derivative(&self) -> bool {
        self.binding.fmi2GetDirectionalDerivative.is_ok()
    }

    /// `sensitivity` = (d unknowns / d knowns) `seed` at the instance's time and states; `None`
    /// where the binary lacks the function.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Option<Status> {
        let f = self.binding.fmi2GetDirectionalDerivative.as_ref().ok()?;
        if seed.len() != knowns.len() || sensitivity.len() != unknowns.len() {
            return Some(Status::Error);
        }
        // SAFETY: a live component; each slice holds as many values as the count passed with it.
        Some(Status::from_raw(unsafe {
            f(
                self.component,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                sensitivity.as_mut_ptr(),
            )
        }))
    }
}
