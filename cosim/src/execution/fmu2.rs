//! An FMI 2.0 instance as both FMI 2.0 slaves use it: unpacked, instantiated for the interface its
//! model description was narrowed to, and the status check of every call.

use super::crash;
use super::errors::{StatusCheck, Terminated};
use super::fmu_calls::{
    CoSimulation2Calls, DiscreteStates, FmuCalls, ModelExchangeCalls, StateCalls, narrow, widen,
};
use crate::fmi2::{Instance, Status};
use crate::system::model_description::ModelDescription;
use anyhow::{Result, anyhow};
use std::path::Path;

/// One instantiated FMI 2.0 FMU.
pub(super) struct Fmu2 {
    pub(super) name: String,
    pub(super) model_identifier: String,
    pub(super) instance: Instance,
    /// FMI 2.0's 32-bit Integers on their way to and from the bus's 64-bit ones.
    integers: Vec<i32>,
    /// The model says canGetAndSetFMUstate (rollback asks only then).
    can_get_and_set_state: bool,
    /// The unpacked FMU (its binary and resources), alive as long as the instance.
    _unpacked: std::sync::Arc<tempfile::TempDir>,
}

impl StatusCheck for Fmu2 {
    type Status = Status;
    const OK: Status = Status::Ok;

    #[cold]
    #[inline(never)]
    fn unusual(&self, function: &str, time: f64, status: Status) -> Result<()> {
        match status {
            Status::Ok => Ok(()),
            Status::Warning => {
                log::warn!(target: &self.name, "{function} at t = {time} returned fmi2Warning");
                Ok(())
            }
            other => Err(self.failure(function, time, other)),
        }
    }
}

impl Fmu2 {
    fn failure(&self, function: &str, time: f64, status: Status) -> anyhow::Error {
        let what = match status {
            Status::Pending => "fmi2Pending (asynchronous steps are not supported)".to_string(),
            other => other.name(),
        };
        super::errors::call_failed(
            &self.name,
            &self.model_identifier,
            function,
            time,
            &what,
            &self.instance.log().recent(),
        )
    }
}

impl StateCalls for Fmu2 {
    fn can_save_state(&self) -> bool {
        self.can_get_and_set_state && self.instance.has_fmu_state()
    }

    fn save_state(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetFMUstate", t, || {
            self.instance.save_state()
        });
        self.check("fmi2GetFMUstate", t, r)
    }

    fn restore_state(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2SetFMUstate", t, || {
            self.instance.restore_state()
        });
        let Some(r) = r else {
            anyhow::bail!("{}: internal: no FMU state saved before t = {t}", self.name);
        };
        self.check("fmi2SetFMUstate", t, r)
    }
}

impl FmuCalls for Fmu2 {
    fn name(&self) -> &str {
        &self.name
    }

    fn model_identifier(&self) -> &str {
        &self.model_identifier
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetReal", t, || {
            self.instance.get_real(vrs, out)
        });
        self.check("fmi2GetReal", t, r)
    }

    #[inline]
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i64], t: f64) -> Result<()> {
        self.integers.resize(vrs.len(), 0);
        let r = self
            .instance
            .get_integer(vrs, &mut self.integers[..vrs.len()]);
        self.check("fmi2GetInteger", t, r)?;
        widen(&self.integers, out);
        Ok(())
    }

    #[inline]
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetBoolean", t, || {
            self.instance.get_boolean(vrs, out)
        });
        self.check("fmi2GetBoolean", t, r)
    }

    fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetString", t, || {
            self.instance.get_string(vrs, out)
        });
        self.check("fmi2GetString", t, r)
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2SetReal", t, || {
            self.instance.set_real(vrs, values)
        });
        self.check("fmi2SetReal", t, r)
    }

    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i64], t: f64) -> Result<()> {
        narrow(values, &mut self.integers).map_err(|i| {
            anyhow!(
                "{} ({}): the value {} for valueReference {} at t = {t} does not fit FMI 2.0's 32-bit Integer",
                self.name,
                self.model_identifier,
                values[i],
                vrs[i]
            )
        })?;
        let r = crash::during(&self.name, "fmi2SetInteger", t, || {
            self.instance.set_integer(vrs, &self.integers)
        });
        self.check("fmi2SetInteger", t, r)
    }

    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2SetBoolean", t, || {
            self.instance.set_boolean(vrs, values)
        });
        self.check("fmi2SetBoolean", t, r)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2SetString", t, || {
            self.instance.set_string(vrs, values)
        })?;
        self.check("fmi2SetString", t, r)
    }

    fn setup(&mut self, tolerance: Option<f64>, t0: f64, stop: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2SetupExperiment", t0, || {
            self.instance.setup_experiment(tolerance, t0, stop)
        });
        self.check("fmi2SetupExperiment", t0, r)
    }

    fn enter_initialization(&mut self, t0: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2EnterInitializationMode", t0, || {
            self.instance.enter_initialization_mode()
        });
        self.check("fmi2EnterInitializationMode", t0, r)
    }

    fn exit_initialization(&mut self, t0: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2ExitInitializationMode", t0, || {
            self.instance.exit_initialization_mode()
        });
        self.check("fmi2ExitInitializationMode", t0, r)
    }

    fn reset(&mut self) -> Result<()> {
        let r = crash::during(&self.name, "fmi2Reset", 0.0, || self.instance.reset());
        self.check("fmi2Reset", 0.0, r)?;
        self.instance.log().clear();
        Ok(())
    }

    fn terminate(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2Terminate", t, || self.instance.terminate());
        self.check("fmi2Terminate", t, r)
    }
}

impl ModelExchangeCalls for Fmu2 {
    const GET_DERIVATIVES: &'static str = "fmi2GetDerivatives";
    const UPDATE_DISCRETE_STATES: &'static str = "fmi2NewDiscreteStates";
    const UPDATE_AGAIN_FLAG: &'static str = "newDiscreteStatesNeeded";
    const TERMINATED_IN_UPDATE: &'static str = "terminateSimulation from fmi2NewDiscreteStates";
    const TERMINATED_IN_COMPLETED_STEP: &'static str =
        "terminateSimulation from fmi2CompletedIntegratorStep";

    /// FMI 2.0 states them in the model description.
    fn sizes(&mut self, declared: (usize, usize), _t: f64) -> Result<(usize, usize)> {
        Ok(declared)
    }

    #[inline]
    fn set_time(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2SetTime", t, || self.instance.set_time(t));
        self.check("fmi2SetTime", t, r)
    }

    #[inline]
    fn set_continuous_states(&mut self, x: &[f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2SetContinuousStates", t, || {
            self.instance.set_continuous_states(x)
        });
        self.check("fmi2SetContinuousStates", t, r)
    }

    fn get_continuous_states(&mut self, x: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetContinuousStates", t, || {
            self.instance.get_continuous_states(x)
        });
        self.check("fmi2GetContinuousStates", t, r)
    }

    #[inline]
    fn get_derivatives(&mut self, dx: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetDerivatives", t, || {
            self.instance.get_derivatives(dx)
        });
        self.check("fmi2GetDerivatives", t, r)
    }

    #[inline]
    fn get_event_indicators(&mut self, z: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetEventIndicators", t, || {
            self.instance.get_event_indicators(z)
        });
        self.check("fmi2GetEventIndicators", t, r)
    }

    fn get_nominals(&mut self, x: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2GetNominalsOfContinuousStates", t, || {
            self.instance.get_nominals(x)
        });
        self.check("fmi2GetNominalsOfContinuousStates", t, r)
    }

    fn has_directional_derivatives(&self) -> bool {
        self.instance.has_directional_derivative()
    }

    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
        t: f64,
    ) -> Result<()> {
        match crash::during(&self.name, "fmi2GetDirectionalDerivative", t, || {
            self.instance
                .directional_derivative(unknowns, knowns, seed, sensitivity)
        }) {
            Some(r) => self.check("fmi2GetDirectionalDerivative", t, r),
            None => anyhow::bail!(
                "{} ({}): internal: fmi2GetDirectionalDerivative called on a binary without it",
                self.name,
                self.model_identifier
            ),
        }
    }

    fn enter_event_mode(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2EnterEventMode", t, || {
            self.instance.enter_event_mode()
        });
        self.check("fmi2EnterEventMode", t, r)
    }

    fn update_discrete_states(&mut self, t: f64) -> Result<DiscreteStates> {
        let (r, info) = crash::during(&self.name, "fmi2NewDiscreteStates", t, || {
            self.instance.new_discrete_states()
        });
        self.check("fmi2NewDiscreteStates", t, r)?;
        Ok(DiscreteStates {
            again: info.again,
            terminate: info.terminate,
            nominals_changed: info.nominals_changed,
            next_time_event: info.next_time_event,
        })
    }

    fn enter_continuous_time_mode(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi2EnterContinuousTimeMode", t, || {
            self.instance.enter_continuous_time_mode()
        });
        self.check("fmi2EnterContinuousTimeMode", t, r)
    }

    fn completed_integrator_step(&mut self, t: f64) -> Result<(bool, bool)> {
        let (r, event, terminate) =
            crash::during(&self.name, "fmi2CompletedIntegratorStep", t, || {
                self.instance.completed_integrator_step()
            });
        self.check("fmi2CompletedIntegratorStep", t, r)?;
        Ok((event, terminate))
    }
}

impl CoSimulation2Calls for Fmu2 {
    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        match crash::during(&self.name, "fmi2DoStep", t, || self.instance.do_step(t, h)) {
            Status::Ok => Ok(()),
            other => self.step_not_ok(t, other),
        }
    }
}

impl Fmu2 {
    /// Out of line, so that the step above saves no registers for what seldom happens.
    #[cold]
    #[inline(never)]
    fn step_not_ok(&mut self, t: f64, r: Status) -> Result<()> {
        // fmi2Discard with fmi2Terminated set: the FMU ends the simulation (FMI 2.0, 4.2.3).
        if r == Status::Discard
            && let Some((true, last)) = self.instance.terminated()
        {
            return Err(anyhow::Error::new(Terminated {
                instance: self.name.clone(),
                time: last.unwrap_or(t),
                how: "fmi2Discard from fmi2DoStep, then fmi2Terminated",
            }));
        }
        self.check("fmi2DoStep", t, r)
    }
}

/// Instantiate the FMI 2.0 binary `library` of the unpacked `dir` for `md`'s interface.
pub(super) fn open(
    name: &str,
    library: &Path,
    dir: std::sync::Arc<tempfile::TempDir>,
    md: &ModelDescription,
    logging: bool,
) -> Result<Fmu2> {
    let resources = dir.path().join("resources");
    let instance = crash::during(name, "fmi2Instantiate", f64::NAN, || {
        Instance::instantiate(library, md.interface, name, &md.guid, &resources, logging)
    })
    .map_err(|e| anyhow!("component {name} ({}): {e:#}", md.model_identifier))?;
    Ok(Fmu2 {
        name: name.to_string(),
        model_identifier: md.model_identifier.clone(),
        instance,
        integers: Vec::new(),
        can_get_and_set_state: md.capabilities.can_get_and_set_state,
        _unpacked: dir,
    })
}
