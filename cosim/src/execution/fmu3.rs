//! An FMI 3.0 instance as both FMI 3.0 slaves use it: instantiated for the interface its model
//! description was narrowed to, the status check of every call, and the bus classes mapped to
//! FMI 3.0's types by value reference: Real to Float64 or Float32, Integer to Int8 ... Int32 or
//! Enumeration (Int64 in the C API), range-checked on the way in.

use super::fmu_calls::{DiscreteStates, FmuCalls, Interval, ModelExchangeCalls};
use super::slave::call_failed;
use crate::fmi3::{Instance, Qualifier, Status};
use crate::system::model_description::{Fmi3Type, Interface, ModelDescription};
use anyhow::{Context, Result, anyhow, bail};
use std::collections::HashMap;
use std::path::Path;

pub(super) struct Fmu3 {
    name: String,
    model_identifier: String,
    pub(super) instance: Instance,
    /// The FMI 3.0 type of every exchanged value reference.
    types: HashMap<u32, Fmi3Type>,
    /// No Float32 variables: a Real list is one fmi3GetFloat64 call.
    reals_are_float64: bool,
    /// Every Integer-class variable is an Int32: an Integer list is one fmi3GetInt32 call.
    integers_are_int32: bool,
    /// The experiment as `setup` gives it; FMI 3.0 takes it at fmi3EnterInitializationMode.
    experiment: (Option<f64>, f64),
    /// The unpacked FMU (its binary and resources), alive as long as the instance.
    _unpacked: tempfile::TempDir,
}

impl Fmu3 {
    pub(super) fn open(
        name: &str,
        library: &Path,
        dir: tempfile::TempDir,
        md: &ModelDescription,
        logging: bool,
    ) -> Result<Fmu3> {
        if !md.not_exchanged.is_empty() {
            let list: Vec<String> = md
                .not_exchanged
                .iter()
                .map(|(n, why)| format!("{n} ({why})"))
                .collect();
            log::warn!(
                "component {name} ({}): {} variable(s) are neither connected, set nor recorded: {}",
                md.model_identifier,
                list.len(),
                list.join("; ")
            );
        }
        // FMI 3.0 passes a folder path; an FMU without resources gets an empty folder (ours to
        // make: the archive is unpacked into it), so that no FMU is handed a path that is none.
        let resources = dir.path().join("resources");
        std::fs::create_dir_all(&resources)
            .with_context(|| format!("component {name}: creating {}", resources.display()))?;
        let instance = Instance::instantiate(
            library,
            md.interface,
            md.interface == Interface::ModelExchange && !md.clocks.is_empty(),
            name,
            &md.guid,
            &resources,
            logging,
        )
        .map_err(|e| anyhow!("component {name} ({}): {e:#}", md.model_identifier))?;
        let types: HashMap<u32, Fmi3Type> = md
            .variables
            .iter()
            .filter_map(|v| Some((v.value_reference, v.fmi3_type?)))
            .collect();
        Ok(Fmu3 {
            name: name.to_string(),
            model_identifier: md.model_identifier.clone(),
            instance,
            reals_are_float64: !types.values().any(|t| *t == Fmi3Type::Float32),
            integers_are_int32: !types.values().any(|t| {
                matches!(
                    t,
                    Fmi3Type::Int8
                        | Fmi3Type::UInt8
                        | Fmi3Type::Int16
                        | Fmi3Type::UInt16
                        | Fmi3Type::Enumeration
                )
            }),
            types,
            experiment: (None, f64::INFINITY),
            _unpacked: dir,
        })
    }

    #[inline]
    pub(super) fn check(&self, function: &str, time: f64, status: Status) -> Result<()> {
        match status {
            Status::Ok => Ok(()),
            Status::Warning => {
                log::warn!(target: &self.name, "{function} at t = {time} returned fmi3Warning");
                Ok(())
            }
            other => Err(call_failed(
                &self.name,
                &self.model_identifier,
                function,
                time,
                &other.name(),
                &self.instance.log().recent(),
            )),
        }
    }

    fn type_of(&self, vr: u32) -> Result<Fmi3Type> {
        self.types.get(&vr).copied().ok_or_else(|| {
            anyhow!(
                "{}: no exchanged variable has valueReference {vr}",
                self.name
            )
        })
    }

    /// One integer-class value through the getter of its own type.
    fn get_one_integer(&mut self, vr: u32, t: f64) -> Result<i32> {
        macro_rules! one {
            ($get:ident, $f:literal, $zero:expr) => {{
                let mut v = [$zero];
                let r = self.instance.$get(&[vr], &mut v);
                self.check($f, t, r)?;
                i64::from(v[0])
            }};
        }
        let wide = match self.type_of(vr)? {
            Fmi3Type::Int8 => one!(get_int8, "fmi3GetInt8", 0i8),
            Fmi3Type::UInt8 => one!(get_uint8, "fmi3GetUInt8", 0u8),
            Fmi3Type::Int16 => one!(get_int16, "fmi3GetInt16", 0i16),
            Fmi3Type::UInt16 => one!(get_uint16, "fmi3GetUInt16", 0u16),
            Fmi3Type::Int32 => one!(get_int32, "fmi3GetInt32", 0i32),
            Fmi3Type::Enumeration => one!(get_int64, "fmi3GetInt64", 0i64),
            other => bail!("internal: {} read as an Integer", other.name()),
        };
        i32::try_from(wide).map_err(|_| {
            anyhow!(
                "{}: valueReference {vr} reads {wide}, beyond the 32-bit range cosim exchanges",
                self.name
            )
        })
    }

    /// One integer-class value through the setter of its own type, refused if it does not fit.
    fn set_one_integer(&mut self, vr: u32, value: i32, t: f64) -> Result<()> {
        let ty = self.type_of(vr)?;
        let out_of_range = || {
            anyhow!(
                "{}: {value} is outside the range of valueReference {vr}'s type, {}",
                self.name,
                ty.name()
            )
        };
        macro_rules! one {
            ($set:ident, $f:literal, $t:ty) => {{
                let v = <$t>::try_from(value).map_err(|_| out_of_range())?;
                let r = self.instance.$set(&[vr], &[v]);
                self.check($f, t, r)
            }};
        }
        match ty {
            Fmi3Type::Int8 => one!(set_int8, "fmi3SetInt8", i8),
            Fmi3Type::UInt8 => one!(set_uint8, "fmi3SetUInt8", u8),
            Fmi3Type::Int16 => one!(set_int16, "fmi3SetInt16", i16),
            Fmi3Type::UInt16 => one!(set_uint16, "fmi3SetUInt16", u16),
            Fmi3Type::Int32 => one!(set_int32, "fmi3SetInt32", i32),
            Fmi3Type::Enumeration => one!(set_int64, "fmi3SetInt64", i64),
            other => bail!("internal: {} set as an Integer", other.name()),
        }
    }
}

impl FmuCalls for Fmu3 {
    fn name(&self) -> &str {
        &self.name
    }

    fn model_identifier(&self) -> &str {
        &self.model_identifier
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()> {
        if self.reals_are_float64 {
            let r = self.instance.get_float64(vrs, out);
            return self.check("fmi3GetFloat64", t, r);
        }
        for (vr, o) in vrs.iter().zip(out) {
            if self.type_of(*vr)? == Fmi3Type::Float32 {
                let mut v = [0f32];
                let r = self.instance.get_float32(&[*vr], &mut v);
                self.check("fmi3GetFloat32", t, r)?;
                *o = f64::from(v[0]);
            } else {
                let r = self.instance.get_float64(&[*vr], std::slice::from_mut(o));
                self.check("fmi3GetFloat64", t, r)?;
            }
        }
        Ok(())
    }

    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> Result<()> {
        if self.integers_are_int32 {
            let r = self.instance.get_int32(vrs, out);
            return self.check("fmi3GetInt32", t, r);
        }
        for (vr, o) in vrs.iter().zip(out) {
            *o = self.get_one_integer(*vr, t)?;
        }
        Ok(())
    }

    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> Result<()> {
        let mut bytes = vec![0u8; vrs.len()];
        let r = self.instance.get_boolean(vrs, &mut bytes);
        self.check("fmi3GetBoolean", t, r)?;
        for (o, b) in out.iter_mut().zip(bytes) {
            *o = i32::from(b != 0);
        }
        Ok(())
    }

    fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> Result<()> {
        let r = self.instance.get_string(vrs, out);
        self.check("fmi3GetString", t, r)
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<()> {
        if self.reals_are_float64 {
            let r = self.instance.set_float64(vrs, values);
            return self.check("fmi3SetFloat64", t, r);
        }
        for (vr, v) in vrs.iter().zip(values) {
            if self.type_of(*vr)? == Fmi3Type::Float32 {
                // Float32 inputs take the nearest single-precision value, as any FMI 3.0 master.
                let r = self.instance.set_float32(&[*vr], &[*v as f32]);
                self.check("fmi3SetFloat32", t, r)?;
            } else {
                let r = self.instance.set_float64(&[*vr], std::slice::from_ref(v));
                self.check("fmi3SetFloat64", t, r)?;
            }
        }
        Ok(())
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32], t: f64) -> Result<()> {
        if self.integers_are_int32 {
            let r = self.instance.set_int32(vrs, values);
            return self.check("fmi3SetInt32", t, r);
        }
        for (vr, v) in vrs.iter().zip(values) {
            self.set_one_integer(*vr, *v, t)?;
        }
        Ok(())
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> Result<()> {
        let flags: Vec<bool> = values.iter().map(|v| *v != 0).collect();
        let r = self.instance.set_boolean(vrs, &flags);
        self.check("fmi3SetBoolean", t, r)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> Result<()> {
        let r = self.instance.set_string(vrs, values)?;
        self.check("fmi3SetString", t, r)
    }

    fn setup(&mut self, tolerance: Option<f64>, _t0: f64, stop: f64) -> Result<()> {
        self.experiment = (tolerance, stop);
        Ok(())
    }

    fn enter_initialization(&mut self, t0: f64) -> Result<()> {
        let (tolerance, stop) = self.experiment;
        let stop = stop.is_finite().then_some(stop);
        let r = self.instance.enter_initialization_mode(tolerance, t0, stop);
        self.check("fmi3EnterInitializationMode", t0, r)
    }

    fn exit_initialization(&mut self, t0: f64) -> Result<()> {
        let r = self.instance.exit_initialization_mode();
        self.check("fmi3ExitInitializationMode", t0, r)
    }

    fn reset(&mut self) -> Result<()> {
        let r = self.instance.reset();
        self.check("fmi3Reset", 0.0, r)?;
        self.instance.log().clear();
        Ok(())
    }

    fn terminate(&mut self, t: f64) -> Result<()> {
        let r = self.instance.terminate();
        self.check("fmi3Terminate", t, r)
    }
}

impl ModelExchangeCalls for Fmu3 {
    const GET_DERIVATIVES: &'static str = "fmi3GetContinuousStateDerivatives";
    const UPDATE_DISCRETE_STATES: &'static str = "fmi3UpdateDiscreteStates";
    const UPDATE_AGAIN_FLAG: &'static str = "discreteStatesNeedUpdate";
    const TERMINATED_IN_UPDATE: &'static str = "terminateSimulation from fmi3UpdateDiscreteStates";
    const TERMINATED_IN_COMPLETED_STEP: &'static str =
        "terminateSimulation from fmi3CompletedIntegratorStep";

    fn sizes(&mut self, _declared: (usize, usize), t: f64) -> Result<(usize, usize)> {
        let (r, nx, nz) = self.instance.sizes();
        self.check("fmi3GetNumberOfContinuousStates/EventIndicators", t, r)?;
        Ok((nx, nz))
    }

    #[inline]
    fn set_time(&mut self, t: f64) -> Result<()> {
        let r = self.instance.set_time(t);
        self.check("fmi3SetTime", t, r)
    }

    #[inline]
    fn set_continuous_states(&mut self, x: &[f64], t: f64) -> Result<()> {
        let r = self.instance.set_continuous_states(x);
        self.check("fmi3SetContinuousStates", t, r)
    }

    fn get_continuous_states(&mut self, x: &mut [f64], t: f64) -> Result<()> {
        let r = self.instance.get_continuous_states(x);
        self.check("fmi3GetContinuousStates", t, r)
    }

    #[inline]
    fn get_derivatives(&mut self, dx: &mut [f64], t: f64) -> Result<()> {
        let r = self.instance.get_derivatives(dx);
        self.check("fmi3GetContinuousStateDerivatives", t, r)
    }

    #[inline]
    fn get_event_indicators(&mut self, z: &mut [f64], t: f64) -> Result<()> {
        let r = self.instance.get_event_indicators(z);
        self.check("fmi3GetEventIndicators", t, r)
    }

    fn get_nominals(&mut self, x: &mut [f64], t: f64) -> Result<()> {
        let r = self.instance.get_nominals(x);
        self.check("fmi3GetNominalsOfContinuousStates", t, r)
    }

    fn enter_event_mode(&mut self, t: f64) -> Result<()> {
        let r = self.instance.enter_event_mode();
        self.check("fmi3EnterEventMode", t, r)
    }

    fn update_discrete_states(&mut self, t: f64) -> Result<DiscreteStates> {
        let (r, info) = self.instance.update_discrete_states();
        self.check("fmi3UpdateDiscreteStates", t, r)?;
        Ok(DiscreteStates {
            again: info.again,
            terminate: info.terminate,
            nominals_changed: info.nominals_changed,
            next_time_event: info.next_time_event,
        })
    }

    fn enter_continuous_time_mode(&mut self, t: f64) -> Result<()> {
        let r = self.instance.enter_continuous_time_mode();
        self.check("fmi3EnterContinuousTimeMode", t, r)
    }

    fn completed_integrator_step(&mut self, t: f64) -> Result<(bool, bool)> {
        let (r, event, terminate) = self.instance.completed_integrator_step();
        self.check("fmi3CompletedIntegratorStep", t, r)?;
        Ok((event, terminate))
    }

    fn activate_clocks(&mut self, vrs: &[u32], t: f64) -> Result<()> {
        let r = self.instance.set_clocks(vrs, &vec![true; vrs.len()]);
        self.check("fmi3SetClock", t, r)
    }

    fn clock_interval(&mut self, vr: u32, t: f64) -> Result<Interval> {
        let (r, interval, qualifier) = self.instance.interval(vr);
        self.check("fmi3GetIntervalDecimal", t, r)?;
        let valid = interval > 0.0 && interval.is_finite();
        Ok(match qualifier {
            Qualifier::NotYetKnown => Interval::NotYetKnown,
            _ if !valid => bail!(
                "{} ({}): fmi3GetIntervalDecimal at t = {t} gave clock {vr} the interval {interval}: an interval is positive and finite",
                self.name,
                self.model_identifier
            ),
            Qualifier::Unchanged => Interval::Unchanged(interval),
            Qualifier::Changed => Interval::Changed(interval),
        })
    }

    fn clock_shift(&mut self, vr: u32, t: f64) -> Result<f64> {
        let (r, shift) = self.instance.shift(vr);
        self.check("fmi3GetShiftDecimal", t, r)?;
        Ok(shift)
    }
}
