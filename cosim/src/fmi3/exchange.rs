//! The event and clock calls of an FMI 3.0 [`Instance`] (Model Exchange, and Co-Simulation in
//! Event Mode); each slice length is the caller's vector length.

use super::instance::{Instance, Status};

/// What `fmi3UpdateDiscreteStates` reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteUpdate {
    pub again: bool,
    pub terminate: bool,
    pub nominals_changed: bool,
    pub next_time_event: Option<f64>,
}

/// `fmi3GetIntervalDecimal`'s qualifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Qualifier {
    NotYetKnown,
    Unchanged,
    Changed,
}

impl Instance {
    pub fn set_clocks(&mut self, vrs: &[u32], active: &[bool]) -> Status {
        assert_eq!(vrs.len(), active.len(), "fmi3SetClock: lengths differ");
        // SAFETY: a live instance whose binding has the function (checked at instantiation for
        // clocked models); both arrays hold vrs.len() elements.
        Status::from_raw(unsafe {
            self.binding
                .fmi3SetClock(self.instance, vrs.as_ptr(), vrs.len(), active.as_ptr())
        })
    }

    /// Which of `vrs` (output clocks) tick now; the FMU deactivates an output clock once read.
    pub fn get_clocks(&mut self, vrs: &[u32], active: &mut [bool]) -> Status {
        assert_eq!(vrs.len(), active.len(), "fmi3GetClock: lengths differ");
        // SAFETY: as for fmi3SetClock; both arrays hold vrs.len() elements.
        Status::from_raw(unsafe {
            self.binding
                .fmi3GetClock(self.instance, vrs.as_ptr(), vrs.len(), active.as_mut_ptr())
        })
    }

    /// The interval of one clock and what the FMU says of it.
    pub fn interval(&mut self, vr: u32) -> (Status, f64, Qualifier) {
        let (mut interval, mut qualifier) = (0.0, 0);
        // SAFETY: as above; one value reference, one interval, one qualifier.
        let s = Status::from_raw(unsafe {
            self.binding.fmi3GetIntervalDecimal(
                self.instance,
                &vr,
                1,
                &mut interval,
                &mut qualifier,
            )
        });
        let q = match qualifier {
            1 => Qualifier::Unchanged,
            2 => Qualifier::Changed,
            _ => Qualifier::NotYetKnown,
        };
        (s, interval, q)
    }

    pub fn shift(&mut self, vr: u32) -> (Status, f64) {
        let mut shift = 0.0;
        // SAFETY: as above.
        let s = Status::from_raw(unsafe {
            self.binding
                .fmi3GetShiftDecimal(self.instance, &vr, 1, &mut shift)
        });
        (s, shift)
    }

    /// (status, number of continuous states, number of event indicators): FMI 3.0 gives them at
    /// run time, counting array elements.
    pub fn sizes(&mut self) -> (Status, usize, usize) {
        let (mut nx, mut nz) = (0, 0);
        // SAFETY: a live instance whose binding has the functions (checked at instantiation).
        let a = Status::from_raw(unsafe {
            self.binding
                .fmi3GetNumberOfContinuousStates(self.instance, &mut nx)
        });
        if a != Status::Ok {
            return (a, 0, 0);
        }
        // SAFETY: as above.
        let b = Status::from_raw(unsafe {
            self.binding
                .fmi3GetNumberOfEventIndicators(self.instance, &mut nz)
        });
        (b, nx, nz)
    }

    pub fn enter_event_mode(&mut self) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe { self.binding.fmi3EnterEventMode(self.instance) })
    }

    /// Co-Simulation: from Event Mode back to stepping.
    pub fn enter_step_mode(&mut self) -> Status {
        // SAFETY: a live instance whose binding has the function (checked at instantiation for
        // Event Mode).
        Status::from_raw(unsafe { self.binding.fmi3EnterStepMode(self.instance) })
    }

    pub fn enter_continuous_time_mode(&mut self) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe { self.binding.fmi3EnterContinuousTimeMode(self.instance) })
    }

    pub fn update_discrete_states(&mut self) -> (Status, DiscreteUpdate) {
        let (mut again, mut terminate, mut nominals, mut values, mut defined) =
            (false, false, false, false, false);
        let mut next = 0.0;
        // SAFETY: as above; every out-pointer is valid for the call.
        let s = Status::from_raw(unsafe {
            self.binding.fmi3UpdateDiscreteStates(
                self.instance,
                &mut again,
                &mut terminate,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next,
            )
        });
        let update = DiscreteUpdate {
            again,
            terminate,
            nominals_changed: nominals,
            next_time_event: defined.then_some(next),
        };
        (s, update)
    }

    /// `(status, enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(&mut self) -> (Status, bool, bool) {
        let (mut event, mut terminate) = (false, false);
        // SAFETY: as above; both flags are writable.
        let s = Status::from_raw(unsafe {
            self.binding.fmi3CompletedIntegratorStep(
                self.instance,
                true,
                &mut event,
                &mut terminate,
            )
        });
        (s, event, terminate)
    }

    #[inline]
    pub fn set_time(&mut self, t: f64) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe { self.binding.fmi3SetTime(self.instance, t) })
    }

    #[inline]
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        // SAFETY: as above; `x` holds x.len() values.
        Status::from_raw(unsafe {
            self.binding
                .fmi3SetContinuousStates(self.instance, x.as_ptr(), x.len())
        })
    }

    #[inline]
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        // SAFETY: as above; `x` holds x.len() writable values.
        Status::from_raw(unsafe {
            self.binding
                .fmi3GetContinuousStates(self.instance, x.as_mut_ptr(), x.len())
        })
    }

    #[inline]
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe {
            self.binding
                .fmi3GetContinuousStateDerivatives(self.instance, dx.as_mut_ptr(), dx.len())
        })
    }

    #[inline]
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe {
            self.binding
                .fmi3GetEventIndicators(self.instance, z.as_mut_ptr(), z.len())
        })
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Status {
        // SAFETY: as above.
        Status::from_raw(unsafe {
            self.binding
                .fmi3GetNominalsOfContinuousStates(self.instance, x.as_mut_ptr(), x.len())
        })
    }

    /// Whether the binary exports `fmi3GetDirectionalDerivative`.
    pub fn has_directional_derivative(&self) -> bool {
        self.binding.fmi3GetDirectionalDerivative.is_ok()
    }

    /// `sensitivity` = (d unknowns / d knowns) `seed` at the instance's time and states (scalar
    /// variables: one value each); `None` where the binary lacks the function.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Option<Status> {
        let f = self.binding.fmi3GetDirectionalDerivative.as_ref().ok()?;
        if seed.len() != knowns.len() || sensitivity.len() != unknowns.len() {
            return Some(Status::Error);
        }
        // SAFETY: a live instance; each slice holds as many values as the count passed with it.
        Some(Status::from_raw(unsafe {
            f(
                self.instance,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                sensitivity.as_mut_ptr(),
                sensitivity.len(),
            )
        }))
    }
}
