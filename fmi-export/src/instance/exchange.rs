//! Model Exchange (FMI 2.0 chapter 3): time, continuous states, derivatives, event indicators,
//! the event iteration and the directional derivatives, over the model's continuous-time hooks.
//! The allowed-state checks are made by the caller (`export.rs`), as for every function.

use super::{Instance, Outputs};
use crate::EventUpdate;
use crate::api::Call;
use crate::fmi2::ffi::fmi2Status::{self, *};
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
        // Without continuous states (a sampled-data model) there is nothing to ask the model.
        if dx.is_empty() && self.layout.derivatives.is_empty() {
            return Ok(());
        }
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
        if let Some(clock) = &M::info().sample_clock
            && self.core.clock_ticking
        {
            return self.commit_tick(clock).map(|()| EventUpdate::default());
        }
        let time = self.core.time;
        let name = self.api.name(Call::NewDiscreteStates);
        let (model, values) = self.ready_model(name)?;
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
                Err(self.error(&format!("{name} at t = {time}: {e}")))
            }
        }
    }

    pub fn enter_continuous_time_mode(&mut self) -> fmi2Status {
        if let Err(s) = self.refuse_open_tick("fmi3EnterContinuousTimeMode") {
            return s;
        }
        self.enter(State::ContinuousTimeMode);
        fmi2OK
    }

    pub fn set_time(&mut self, time: f64) -> fmi2Status {
        if !time.is_finite() {
            return self.error(&format!(
                "{}: time {time} is not finite",
                self.api.name(Call::SetTime)
            ));
        }
        self.core.time = time;
        self.core.outputs = Outputs::Stale;
        fmi2OK
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> fmi2Status {
        let n = self.layout.states.len();
        let function = self.api.name(Call::SetContinuousStates);
        if let Err(s) = self.check_length(function, "nx", x.len(), n) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let name = self.layout.real[self.layout.states[i] as usize].name;
            return self.error(&format!(
                "{function}: x[{i}] (`{name}`) = {} is not finite; the states are unchanged",
                x[i]
            ));
        }
        let (model, values) = match self.ready_model(function) {
            Ok(parts) => parts,
            Err(s) => return s,
        };
        model.set_continuous_states(values, x);
        self.core.outputs = Outputs::Stale;
        fmi2OK
    }

    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> fmi2Status {
        let n = self.layout.states.len();
        let function = self.api.name(Call::GetContinuousStates);
        if let Err(s) = self.check_length(function, "nx", out.len(), n) {
            return s;
        }
        match self.ready_model(function) {
            Ok((model, _)) => {
                model.continuous_states(out);
                fmi2OK
            }
            Err(s) => s,
        }
    }

    pub fn get_derivatives(&mut self, out: &mut [f64]) -> fmi2Status {
        let n = self.layout.derivatives.len();
        let function = self.api.name(Call::GetDerivatives);
        if let Err(s) = self.check_length(function, "nx", out.len(), n) {
            return s;
        }
        match self.derivatives_into(function, out) {
            Ok(()) => fmi2OK,
            Err(s) => s,
        }
    }

    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> fmi2Status {
        let n = M::info().event_indicators;
        let function = self.api.name(Call::GetEventIndicators);
        if let Err(s) = self.check_length(function, "ni", out.len(), n) {
            return s;
        }
        let time = self.core.time;
        match self.ready_model(function) {
            Ok((model, values)) => {
                model.event_indicators(values, time, out);
                fmi2OK
            }
            Err(s) => s,
        }
    }

    pub fn get_nominals(&self, out: &mut [f64]) -> fmi2Status {
        let n = self.layout.states.len();
        let function = self.api.name(Call::GetNominals);
        if let Err(s) = self.check_length(function, "nx", out.len(), n) {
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
        match self.jacobian((unknowns, knowns), seed, "dvKnown") {
            Ok(jacobian) => {
                for (i, slot) in out.iter_mut().enumerate() {
                    let row = &jacobian[i * knowns.len()..(i + 1) * knowns.len()];
                    *slot = row.iter().zip(seed).map(|(a, b)| a * b).sum();
                }
                self.finite_sensitivity(out)
            }
            Err(s) => s,
        }
    }

    /// Nothing non-finite is published: a product that overflows is refused with the reason.
    fn finite_sensitivity(&self, out: &[f64]) -> fmi2Status {
        match out.iter().position(|v| !v.is_finite()) {
            None => fmi2OK,
            Some(i) => self.error(&format!(
                "{}: sensitivity[{i}] = {} is not finite (the seed times the partial derivatives overflows)",
                self.api.name(Call::GetDirectionalDerivative),
                out[i]
            )),
        }
    }

    /// FMI 3.0's adjoint: `sensitivity = seed^T (d unknown / d known)`, one value per known.
    pub fn get_adjoint_derivative(
        &mut self,
        (unknowns, knowns): (&[u32], &[u32]),
        seed: &[f64],
        out: &mut [f64],
    ) -> fmi2Status {
        match self.jacobian((unknowns, knowns), seed, "seed") {
            Ok(jacobian) => {
                for (j, slot) in out.iter_mut().enumerate() {
                    *slot = (0..unknowns.len())
                        .map(|i| seed[i] * jacobian[i * knowns.len() + j])
                        .sum();
                }
                self.finite_sensitivity(out)
            }
            Err(s) => s,
        }
    }

    /// The checked block `d unknowns / d knowns`, row-major.
    fn jacobian(
        &mut self,
        (unknowns, knowns): (&[u32], &[u32]),
        seed: &[f64],
        seed_name: &str,
    ) -> Result<Vec<f64>, fmi2Status> {
        let name = self.api.name(Call::GetDirectionalDerivative);
        let real = &self.layout.real;
        for vr in unknowns {
            match real.get(*vr as usize) {
                Some(v) if v.causality == Causality::Output || v.derivative_of.is_some() => {}
                Some(v) => {
                    return Err(self.error(&format!(
                        "{name}: unknown `{}` (value reference {vr}) is neither an output nor a state derivative",
                        v.name
                    )));
                }
                None => return Err(self.unknown_reference(real.len(), *vr, name, self.api.real())),
            }
        }
        for vr in knowns {
            match real.get(*vr as usize) {
                Some(v) if v.causality == Causality::Input || self.layout.states.contains(vr) => {}
                Some(v) => {
                    return Err(self.error(&format!(
                        "{name}: known `{}` (value reference {vr}) is neither an input nor a continuous state",
                        v.name
                    )));
                }
                None => return Err(self.unknown_reference(real.len(), *vr, name, self.api.real())),
            }
        }
        if let Some(i) = seed.iter().position(|v| !v.is_finite()) {
            return Err(self.error(&format!(
                "{name}: {seed_name}[{i}] = {} is not finite",
                seed[i]
            )));
        }
        let mut jacobian = vec![0.0; unknowns.len() * knowns.len()];
        let (model, values) = self.ready_model(name)?;
        if let Err(e) = model.jacobian(values, unknowns, knowns, &mut jacobian) {
            return Err(self.error(&format!("{name}: {e}")));
        }
        Ok(jacobian)
    }
}
