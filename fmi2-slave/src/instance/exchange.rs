//! Model Exchange (FMI 2.0 chapter 3): time, continuous states, derivatives, event indicators,
//! the event iteration and the directional derivatives, over the model's continuous-time hooks.
//! The allowed-state checks are made by the caller (`export.rs`), as for every function.

use super::{Instance, Outputs};
use crate::EventUpdate;
use crate::ffi::fmi2Status::{self, *};
use crate::state::State;
use crate::variables::Causality;
use crate::{Model, Values, all_finite};

impl<M: Model> Instance<M> {
    /// The built model and the values, building the model first in initialization mode.
    fn ready_model(&mut self, function: &str) -> Result<(&mut M, &mut Values), fmi2Status> {
        if let Err(e) = self.refresh_outputs(false) {
            return Err(self.error(&format!("{function}: {e}")));
        }
        if self.core.model.is_none() {
            return Err(self.error(&format!("{function}: the model is not initialized")));
        }
        let core = &mut self.core;
        Ok((
            core.model.as_mut().expect("checked above"),
            &mut core.values,
        ))
    }

    fn check_length(
        &self,
        function: &str,
        what: &str,
        n: usize,
        expected: usize,
    ) -> Result<(), fmi2Status> {
        if n == expected {
            return Ok(());
        }
        Err(self.error(&format!(
            "{function}: {what} = {n}, but this FMU has {expected}"
        )))
    }

    /// Derivative variables read with fmi2GetReal are computed now, as fmi2GetDerivatives would.
    pub(super) fn refresh_derivatives(&mut self, function: &str) -> Result<(), fmi2Status> {
        if matches!(self.live_state(), State::Instantiated | State::Error) {
            return Ok(());
        }
        let mut dx = vec![0.0; self.layout.derivatives.len()];
        self.derivatives_into(function, &mut dx)?;
        for (vr, d) in self.layout.derivatives.iter().zip(&dx) {
            self.core.values.real[*vr as usize] = *d;
        }
        Ok(())
    }

    fn derivatives_into(&mut self, function: &str, dx: &mut [f64]) -> Result<(), fmi2Status> {
        let time = self.core.time;
        let (model, values) = self.ready_model(function)?;
        let result = model.derivatives(values, time, dx);
        if let Err(e) = result {
            return Err(self.error(&format!("{function} at t = {time}: {e}")));
        }
        if !all_finite(dx) {
            let i = dx.iter().position(|d| !d.is_finite()).unwrap_or(0);
            let name = self.layout.real[self.layout.derivatives[i] as usize].name;
            return Err(self.error(&format!(
                "{function} at t = {time}: `{name}` = {} is not finite",
                dx[i]
            )));
        }
        Ok(())
    }

    pub fn enter_event_mode(&mut self) -> fmi2Status {
        self.enter(State::EventMode);
        fmi2OK
    }

    /// One round of the event iteration. The model settles its discrete state in one call, so
    /// `newDiscreteStatesNeeded` is always false.
    pub fn new_discrete_states(&mut self) -> Result<EventUpdate, fmi2Status> {
        let time = self.core.time;
        let (model, values) = self.ready_model("fmi2NewDiscreteStates")?;
        match model.event_update(values, time) {
            Ok(update) => {
                self.core.outputs = Outputs::Stale;
                if update.terminate {
                    self.info(&format!("the model asks to terminate at t = {time}"));
                }
                Ok(update)
            }
            Err(e) => {
                self.enter(State::Error);
                Err(self.error(&format!("fmi2NewDiscreteStates at t = {time}: {e}")))
            }
        }
    }

    pub fn enter_continuous_time_mode(&mut self) -> fmi2Status {
        self.enter(State::ContinuousTimeMode);
        fmi2OK
    }

    pub fn set_time(&mut self, time: f64) -> fmi2Status {
        if !time.is_finite() {
            return self.error(&format!("fmi2SetTime: time {time} is not finite"));
        }
        self.core.time = time;
        self.core.outputs = Outputs::Stale;
        fmi2OK
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> fmi2Status {
        let n = self.layout.states.len();
        if let Err(s) = self.check_length("fmi2SetContinuousStates", "nx", x.len(), n) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let name = self.layout.real[self.layout.states[i] as usize].name;
            return self.error(&format!(
                "fmi2SetContinuousStates: x[{i}] (`{name}`) = {} is not finite; the states are unchanged",
                x[i]
            ));
        }
        let (model, values) = match self.ready_model("fmi2SetContinuousStates") {
            Ok(parts) => parts,
            Err(s) => return s,
        };
        model.set_continuous_states(values, x);
        self.core.outputs = Outputs::Stale;
        fmi2OK
    }

    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> fmi2Status {
        let n = self.layout.states.len();
        if let Err(s) = self.check_length("fmi2GetContinuousStates", "nx", out.len(), n) {
            return s;
        }
        match self.ready_model("fmi2GetContinuousStates") {
            Ok((model, _)) => {
                model.continuous_states(out);
                fmi2OK
            }
            Err(s) => s,
        }
    }

    pub fn get_derivatives(&mut self, out: &mut [f64]) -> fmi2Status {
        let n = self.layout.derivatives.len();
        if let Err(s) = self.check_length("fmi2GetDerivatives", "nx", out.len(), n) {
            return s;
        }
        match self.derivatives_into("fmi2GetDerivatives", out) {
            Ok(()) => fmi2OK,
            Err(s) => s,
        }
    }

    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> fmi2Status {
        let n = M::info().event_indicators;
        if let Err(s) = self.check_length("fmi2GetEventIndicators", "ni", out.len(), n) {
            return s;
        }
        let time = self.core.time;
        match self.ready_model("fmi2GetEventIndicators") {
            Ok((model, values)) => {
                model.event_indicators(values, time, out);
                fmi2OK
            }
            Err(s) => s,
        }
    }

    pub fn get_nominals(&self, out: &mut [f64]) -> fmi2Status {
        let n = self.layout.states.len();
        if let Err(s) = self.check_length("fmi2GetNominalsOfContinuousStates", "nx", out.len(), n) {
            return s;
        }
        for (slot, vr) in out.iter_mut().zip(&self.layout.states) {
            *slot = self.layout.real[*vr as usize].nominal.unwrap_or(1.0);
        }
        fmi2OK
    }

    /// `dv_unknown = (d unknown / d known) dv_known`.
    pub fn get_directional_derivative(
        &mut self,
        (unknowns, knowns): (&[u32], &[u32]),
        seed: &[f64],
        out: &mut [f64],
    ) -> fmi2Status {
        const NAME: &str = "fmi2GetDirectionalDerivative";
        let real = &self.layout.real;
        for vr in unknowns {
            match real.get(*vr as usize) {
                Some(v) if v.causality == Causality::Output || v.derivative_of.is_some() => {}
                Some(v) => {
                    return self.error(&format!(
                        "{NAME}: unknown `{}` (value reference {vr}) is neither an output nor a state derivative",
                        v.name
                    ));
                }
                None => return self.unknown_reference(real.len(), *vr, NAME, "Real"),
            }
        }
        for vr in knowns {
            match real.get(*vr as usize) {
                Some(v) if v.causality == Causality::Input || self.layout.states.contains(vr) => {}
                Some(v) => {
                    return self.error(&format!(
                        "{NAME}: known `{}` (value reference {vr}) is neither an input nor a continuous state",
                        v.name
                    ));
                }
                None => return self.unknown_reference(real.len(), *vr, NAME, "Real"),
            }
        }
        if let Some(i) = seed.iter().position(|v| !v.is_finite()) {
            return self.error(&format!("{NAME}: dvKnown[{i}] = {} is not finite", seed[i]));
        }
        let mut jacobian = vec![0.0; unknowns.len() * knowns.len()];
        let (model, values) = match self.ready_model(NAME) {
            Ok(parts) => parts,
            Err(s) => return s,
        };
        if let Err(e) = model.jacobian(values, unknowns, knowns, &mut jacobian) {
            return self.error(&format!("{NAME}: {e}"));
        }
        for (i, slot) in out.iter_mut().enumerate() {
            let row = &jacobian[i * knowns.len()..(i + 1) * knowns.len()];
            *slot = row.iter().zip(seed).map(|(a, b)| a * b).sum();
        }
        fmi2OK
    }
}
