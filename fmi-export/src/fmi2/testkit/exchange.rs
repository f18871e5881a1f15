//! The Model Exchange calls of a test [`Slave`], through the same C-ABI functions an importer uses.

use super::{Slave, cstring};
use crate::Model;
use crate::fmi2::export as x;
use crate::fmi2::ffi::*;

impl<M: Model> Slave<M> {
    /// An instance for Model Exchange.
    pub fn new_model_exchange(name: &str) -> Slave<M> {
        let guid = cstring(M::info().guid());
        Slave::instantiate(Some(&cstring(name)), fmi2ModelExchange, Some(&guid), None)
            .unwrap_or_else(|log| panic!("fmi2Instantiate failed: {log:?}"))
    }

    pub fn set_time(&self, t: f64) -> fmi2Status {
        unsafe { x::set_time::<M>(self.c, t) }
    }

    pub fn enter_event_mode(&self) -> fmi2Status {
        unsafe { x::enter_event_mode::<M>(self.c) }
    }

    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        unsafe { x::enter_continuous_time_mode::<M>(self.c) }
    }

    pub fn new_discrete_states(&self) -> Result<fmi2EventInfo, fmi2Status> {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2True,
            terminateSimulation: fmi2True,
            nominalsOfContinuousStatesChanged: fmi2True,
            valuesOfContinuousStatesChanged: fmi2True,
            nextEventTimeDefined: fmi2True,
            nextEventTime: f64::NAN,
        };
        match unsafe { x::new_discrete_states::<M>(self.c, &mut info) } {
            fmi2Status::fmi2OK => Ok(info),
            s => Err(s),
        }
    }

    /// `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(&self) -> Result<(bool, bool), fmi2Status> {
        let (mut event, mut terminate) = (fmi2True, fmi2True);
        match unsafe { x::completed_integrator_step::<M>(self.c, &mut event, &mut terminate) } {
            fmi2Status::fmi2OK => Ok((event != fmi2False, terminate != fmi2False)),
            s => Err(s),
        }
    }

    pub fn set_continuous_states(&self, states: &[f64]) -> fmi2Status {
        unsafe { x::set_continuous_states::<M>(self.c, states.as_ptr(), states.len()) }
    }

    fn vector(
        &self,
        n: usize,
        get: unsafe fn(fmi2Component, *mut f64, usize) -> fmi2Status,
    ) -> Result<Vec<f64>, fmi2Status> {
        let mut out = vec![f64::NAN; n];
        match unsafe { get(self.c, out.as_mut_ptr(), n) } {
            fmi2Status::fmi2OK => Ok(out),
            s => Err(s),
        }
    }

    pub fn continuous_states(&self, n: usize) -> Result<Vec<f64>, fmi2Status> {
        self.vector(n, x::get_continuous_states::<M>)
    }

    pub fn derivatives(&self, n: usize) -> Result<Vec<f64>, fmi2Status> {
        self.vector(n, x::get_derivatives::<M>)
    }

    pub fn event_indicators(&self, n: usize) -> Result<Vec<f64>, fmi2Status> {
        self.vector(n, x::get_event_indicators::<M>)
    }

    pub fn nominals(&self, n: usize) -> Result<Vec<f64>, fmi2Status> {
        self.vector(n, x::get_nominals_of_continuous_states::<M>)
    }

    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> Result<Vec<f64>, fmi2Status> {
        assert_eq!(knowns.len(), seed.len());
        let mut out = vec![f64::NAN; unknowns.len()];
        let status = unsafe {
            x::get_directional_derivative::<M>(
                self.c,
                (unknowns.as_ptr(), unknowns.len()),
                (knowns.as_ptr(), knowns.len()),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        match status {
            fmi2Status::fmi2OK => Ok(out),
            s => Err(s),
        }
    }
}
