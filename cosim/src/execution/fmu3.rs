//! An FMI 3.0 instance as both FMI 3.0 slaves use it: instantiated for the interface its model
//! description was narrowed to, the status check of every call, and the bus classes mapped to
//! FMI 3.0's types by value reference: Real to Float64 or Float32, Integer to Int8 ... UInt64 or
//! Enumeration (Int64 in the C API), range-checked on the way in (and UInt64 on the way out: the
//! bus's integers are 64-bit signed).

use super::crash;
use super::errors::{StatusCheck, call_failed};
use super::fmu_calls::{
    CoSimulation3Calls, DiscreteStates, FmuCalls, Interval, ModelExchangeCalls, ScheduledCalls,
    StateCalls, StepReport, narrow, widen,
};
use crate::fmi3::{Instance, Qualifier, Status, StepOutcome, Use};
use crate::system::model_description::{
    ArrayElement, Causality, Fmi3Type, Interface, ModelDescription, VarType,
};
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
    /// Those Int32s on their way to and from the bus's 64-bit integers.
    int32s: Vec<i32>,
    /// No Boolean array elements: a Boolean list is one fmi3GetBoolean call.
    booleans_are_scalars: bool,
    /// Some String-class variables are Binaries (hex on the bus) or array elements: a String list
    /// goes one by one.
    texts_one_by_one: bool,
    /// Array elements (their own value references) -> the array, their position, its length.
    elements: HashMap<u32, ArrayElement>,
    /// The values last given to each settable array (starting from its start values): an element
    /// is set by setting the whole array.
    shadow_real: HashMap<u32, Vec<f64>>,
    shadow_integer: HashMap<u32, Vec<i64>>,
    /// Strings, and Binaries as hex.
    shadow_text: HashMap<u32, Vec<String>>,
    /// The experiment as `setup` gives it; FMI 3.0 takes it at fmi3EnterInitializationMode.
    experiment: (Option<f64>, f64),
    /// The unpacked FMU (its binary and resources), alive as long as the instance.
    _unpacked: std::sync::Arc<tempfile::TempDir>,
}

impl Fmu3 {
    pub(super) fn open(
        name: &str,
        library: &Path,
        dir: std::sync::Arc<tempfile::TempDir>,
        md: &ModelDescription,
        logging: bool,
        event_mode: bool,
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
        let how = Use {
            interface: md.interface,
            event_mode,
            clocked: (md.interface != Interface::CoSimulation || event_mode)
                && !md.clocks.is_empty(),
            output_clocks: md.clocks.iter().any(|c| c.causality == Causality::Output),
            configured: md
                .variables
                .iter()
                .any(|v| v.causality == Causality::StructuralParameter),
        };
        let instance = crash::during(name, "fmi3Instantiate", f64::NAN, || {
            Instance::instantiate(library, how, name, &md.guid, &resources, logging)
        })
        .map_err(|e| anyhow!("component {name} ({}): {e:#}", md.model_identifier))?;
        let types: HashMap<u32, Fmi3Type> = md
            .variables
            .iter()
            .filter_map(|v| Some((v.value_reference, v.fmi3_type?)))
            .collect();
        let elements: HashMap<u32, ArrayElement> = md
            .array_elements
            .iter()
            .map(|e| (e.value_reference, *e))
            .collect();
        let (mut shadow_real, mut shadow_integer) = (HashMap::new(), HashMap::new());
        let mut shadow_text: HashMap<u32, Vec<String>> = HashMap::new();
        for v in md
            .variables
            .iter()
            .filter(|v| elements.contains_key(&v.value_reference))
        {
            let e = elements[&v.value_reference];
            if v.var_type == VarType::String {
                shadow_text
                    .entry(e.array)
                    .or_insert_with(|| vec![String::new(); e.len])[e.index] =
                    v.start.clone().unwrap_or_default();
                continue;
            }
            let start = v.start.as_deref().unwrap_or("0").trim();
            match v.var_type {
                VarType::Real => {
                    shadow_real
                        .entry(e.array)
                        .or_insert_with(|| vec![0.0; e.len])[e.index] =
                        start.parse().unwrap_or(0.0);
                }
                _ => {
                    let value = match start {
                        "true" => 1,
                        "false" => 0,
                        other => other.parse().unwrap_or(0),
                    };
                    shadow_integer
                        .entry(e.array)
                        .or_insert_with(|| vec![0; e.len])[e.index] = value;
                }
            }
        }
        if types
            .values()
            .any(|t| matches!(t, Fmi3Type::UInt32 | Fmi3Type::UInt64))
            && !instance.has_unsigned_wide()
        {
            bail!(
                "component {name} ({}): the model has UInt32 or UInt64 variables, and the binary does not export fmi3Get/SetUInt32 and fmi3Get/SetUInt64",
                md.model_identifier
            );
        }
        let has_binaries = types.values().any(|t| *t == Fmi3Type::Binary);
        if has_binaries && !instance.has_binary() {
            bail!(
                "component {name} ({}): the model has Binary variables, and the binary does not export fmi3GetBinary and fmi3SetBinary",
                md.model_identifier
            );
        }
        let element_of = |class: VarType| {
            md.variables
                .iter()
                .any(|v| v.var_type == class && elements.contains_key(&v.value_reference))
        };
        Ok(Fmu3 {
            name: name.to_string(),
            model_identifier: md.model_identifier.clone(),
            instance,
            reals_are_float64: !types.values().any(|t| *t == Fmi3Type::Float32)
                && !element_of(VarType::Real),
            integers_are_int32: !types.values().any(|t| {
                matches!(
                    t,
                    Fmi3Type::Int8
                        | Fmi3Type::UInt8
                        | Fmi3Type::Int16
                        | Fmi3Type::UInt16
                        | Fmi3Type::UInt32
                        | Fmi3Type::Int64
                        | Fmi3Type::UInt64
                        | Fmi3Type::Enumeration
                )
            }) && !element_of(VarType::Integer)
                && !element_of(VarType::Enumeration),
            int32s: Vec::new(),
            booleans_are_scalars: !element_of(VarType::Boolean),
            texts_one_by_one: has_binaries || element_of(VarType::String),
            types,
            elements,
            shadow_real,
            shadow_integer,
            shadow_text,
            experiment: (None, f64::INFINITY),
            _unpacked: dir,
        })
    }
}

impl StatusCheck for Fmu3 {
    type Status = Status;
    const OK: Status = Status::Ok;

    #[cold]
    #[inline(never)]
    fn unusual(&self, function: &str, time: f64, status: Status) -> Result<()> {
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
}

impl Fmu3 {
    fn type_of(&self, vr: u32) -> Result<Fmi3Type> {
        self.types.get(&vr).copied().ok_or_else(|| {
            anyhow!(
                "{}: no exchanged variable has valueReference {vr}",
                self.name
            )
        })
    }

    /// The value reference the FMU knows, the position in it and its length (1 for a scalar).
    fn locate(&self, vr: u32) -> (u32, usize, usize) {
        match self.elements.get(&vr) {
            Some(e) => (e.array, e.index, e.len),
            None => (vr, 0, 1),
        }
    }

    /// The `len` values of `vr` (a scalar or an array) of a Real-class type.
    fn read_reals(&mut self, vr: u32, ty: Fmi3Type, len: usize, t: f64) -> Result<Vec<f64>> {
        if ty == Fmi3Type::Float32 {
            let mut v = vec![0f32; len];
            let r = crash::during(&self.name, "fmi3GetFloat32", t, || {
                self.instance.get_float32(&[vr], &mut v)
            });
            self.check("fmi3GetFloat32", t, r)?;
            return Ok(v.into_iter().map(f64::from).collect());
        }
        let mut v = vec![0.0; len];
        let r = crash::during(&self.name, "fmi3GetFloat64", t, || {
            self.instance.get_float64(&[vr], &mut v)
        });
        self.check("fmi3GetFloat64", t, r)?;
        Ok(v)
    }

    fn write_reals(&mut self, vr: u32, ty: Fmi3Type, values: &[f64], t: f64) -> Result<()> {
        if ty == Fmi3Type::Float32 {
            // Float32 inputs take the nearest single-precision value, as any FMI 3.0 master.
            let v: Vec<f32> = values.iter().map(|x| *x as f32).collect();
            let r = crash::during(&self.name, "fmi3SetFloat32", t, || {
                self.instance.set_float32(&[vr], &v)
            });
            return self.check("fmi3SetFloat32", t, r);
        }
        let r = crash::during(&self.name, "fmi3SetFloat64", t, || {
            self.instance.set_float64(&[vr], values)
        });
        self.check("fmi3SetFloat64", t, r)
    }

    /// The `len` values of `vr` of an Integer-class or Boolean type, widened.
    fn read_integers(&mut self, vr: u32, ty: Fmi3Type, len: usize, t: f64) -> Result<Vec<i64>> {
        macro_rules! read {
            ($get:ident, $f:literal, $zero:expr) => {{
                let mut v = vec![$zero; len];
                let r = self.instance.$get(&[vr], &mut v);
                self.check($f, t, r)?;
                v.into_iter().map(i64::from).collect()
            }};
        }
        Ok(match ty {
            Fmi3Type::Int8 => read!(get_int8, "fmi3GetInt8", 0i8),
            Fmi3Type::UInt8 => read!(get_uint8, "fmi3GetUInt8", 0u8),
            Fmi3Type::Int16 => read!(get_int16, "fmi3GetInt16", 0i16),
            Fmi3Type::UInt16 => read!(get_uint16, "fmi3GetUInt16", 0u16),
            Fmi3Type::Int32 => read!(get_int32, "fmi3GetInt32", 0i32),
            Fmi3Type::UInt32 => read!(get_uint32, "fmi3GetUInt32", 0u32),
            Fmi3Type::Int64 | Fmi3Type::Enumeration => read!(get_int64, "fmi3GetInt64", 0i64),
            Fmi3Type::UInt64 => {
                let mut v = vec![0u64; len];
                let r = crash::during(&self.name, "fmi3GetUInt64", t, || {
                    self.instance.get_uint64(&[vr], &mut v)
                });
                self.check("fmi3GetUInt64", t, r)?;
                v.into_iter()
                    .map(|x| {
                        i64::try_from(x).map_err(|_| {
                            anyhow!(
                                "{} ({}): fmi3GetUInt64 at t = {t}: valueReference {vr} reads {x}, above 2^63 - 1, the largest integer cosim exchanges",
                                self.name,
                                self.model_identifier
                            )
                        })
                    })
                    .collect::<Result<_>>()?
            }
            Fmi3Type::Boolean => {
                let mut v = vec![0u8; len];
                let r = crash::during(&self.name, "fmi3GetBoolean", t, || {
                    self.instance.get_boolean(&[vr], &mut v)
                });
                self.check("fmi3GetBoolean", t, r)?;
                v.into_iter().map(|b| i64::from(b != 0)).collect()
            }
            other => bail!("internal: {} read as an Integer", other.name()),
        })
    }

    /// Values into `vr` through the setter of its type, refused where one does not fit.
    fn write_integers(&mut self, vr: u32, ty: Fmi3Type, values: &[i64], t: f64) -> Result<()> {
        let name = &self.name;
        let out_of_range = |value: i64| {
            anyhow!(
                "{name}: {value} is outside the range of valueReference {vr}'s type, {}",
                ty.name()
            )
        };
        macro_rules! write {
            ($set:ident, $f:literal, $t:ty) => {{
                let v = values
                    .iter()
                    .map(|x| <$t>::try_from(*x).map_err(|_| out_of_range(*x)))
                    .collect::<Result<Vec<$t>>>()?;
                let r = self.instance.$set(&[vr], &v);
                self.check($f, t, r)
            }};
        }
        match ty {
            Fmi3Type::Int8 => write!(set_int8, "fmi3SetInt8", i8),
            Fmi3Type::UInt8 => write!(set_uint8, "fmi3SetUInt8", u8),
            Fmi3Type::Int16 => write!(set_int16, "fmi3SetInt16", i16),
            Fmi3Type::UInt16 => write!(set_uint16, "fmi3SetUInt16", u16),
            Fmi3Type::Int32 => write!(set_int32, "fmi3SetInt32", i32),
            Fmi3Type::UInt32 => write!(set_uint32, "fmi3SetUInt32", u32),
            Fmi3Type::Int64 | Fmi3Type::Enumeration => write!(set_int64, "fmi3SetInt64", i64),
            Fmi3Type::UInt64 => write!(set_uint64, "fmi3SetUInt64", u64),
            Fmi3Type::Boolean => {
                let v: Vec<bool> = values.iter().map(|x| *x != 0).collect();
                let r = crash::during(&self.name, "fmi3SetBoolean", t, || {
                    self.instance.set_boolean(&[vr], &v)
                });
                self.check("fmi3SetBoolean", t, r)
            }
            other => bail!("internal: {} set as an Integer", other.name()),
        }
    }

    /// One Integer-class or Boolean value (a scalar or an array element).
    fn get_one_integer(&mut self, vr: u32, t: f64) -> Result<i64> {
        let ty = self.type_of(vr)?;
        let (fmu_vr, index, len) = self.locate(vr);
        Ok(self.read_integers(fmu_vr, ty, len, t)?[index])
    }

    /// One Integer-class or Boolean value; an array element by setting its whole array.
    fn set_one_integer(&mut self, vr: u32, value: i64, t: f64) -> Result<()> {
        let ty = self.type_of(vr)?;
        let (fmu_vr, index, len) = self.locate(vr);
        if len == 1 && !self.elements.contains_key(&vr) {
            return self.write_integers(fmu_vr, ty, &[value], t);
        }
        let mut array = self
            .shadow_integer
            .remove(&fmu_vr)
            .unwrap_or_else(|| vec![0; len]);
        array[index] = value;
        let result = self.write_integers(fmu_vr, ty, &array, t);
        self.shadow_integer.insert(fmu_vr, array);
        result
    }

    /// Reals of other types than Float64 (or arrays): a call per variable, kept out of the
    /// per-step path of the usual case.
    #[inline(never)]
    fn get_reals_one_by_one(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()> {
        for (vr, o) in vrs.iter().zip(out) {
            *o = self.get_one_real(*vr, t)?;
        }
        Ok(())
    }

    #[inline(never)]
    fn set_reals_one_by_one(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<()> {
        for (vr, v) in vrs.iter().zip(values) {
            self.set_one_real(*vr, *v, t)?;
        }
        Ok(())
    }

    fn get_one_real(&mut self, vr: u32, t: f64) -> Result<f64> {
        let ty = self.type_of(vr)?;
        let (fmu_vr, index, len) = self.locate(vr);
        Ok(self.read_reals(fmu_vr, ty, len, t)?[index])
    }

    fn set_one_real(&mut self, vr: u32, value: f64, t: f64) -> Result<()> {
        let ty = self.type_of(vr)?;
        let (fmu_vr, index, len) = self.locate(vr);
        if len == 1 && !self.elements.contains_key(&vr) {
            return self.write_reals(fmu_vr, ty, &[value], t);
        }
        let mut array = self
            .shadow_real
            .remove(&fmu_vr)
            .unwrap_or_else(|| vec![0.0; len]);
        array[index] = value;
        let result = self.write_reals(fmu_vr, ty, &array, t);
        self.shadow_real.insert(fmu_vr, array);
        result
    }

    /// The `len` values of `vr` of a String-class type: Strings, or Binaries as hex.
    fn read_texts(&mut self, vr: u32, ty: Fmi3Type, len: usize, t: f64) -> Result<Vec<String>> {
        if ty == Fmi3Type::Binary {
            let mut bytes = vec![Vec::new(); len];
            let r = crash::during(&self.name, "fmi3GetBinary", t, || {
                self.instance.get_binary(&[vr], &mut bytes)
            });
            self.check("fmi3GetBinary", t, r)?;
            return Ok(bytes.iter().map(|b| hex(b)).collect());
        }
        let mut texts = vec![String::new(); len];
        let r = crash::during(&self.name, "fmi3GetString", t, || {
            self.instance.get_string(&[vr], &mut texts)
        });
        self.check("fmi3GetString", t, r)?;
        Ok(texts)
    }

    fn write_texts(&mut self, vr: u32, ty: Fmi3Type, values: &[String], t: f64) -> Result<()> {
        if ty == Fmi3Type::Binary {
            let bytes = values
                .iter()
                .map(|v| {
                    unhex(v).ok_or_else(|| {
                        anyhow!(
                            "{}: `{v}` is not a Binary value for valueReference {vr} (hexadecimal digits, two per byte)",
                            self.name
                        )
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            let r = crash::during(&self.name, "fmi3SetBinary", t, || {
                self.instance.set_binary(&[vr], &bytes)
            });
            return self.check("fmi3SetBinary", t, r);
        }
        let r = crash::during(&self.name, "fmi3SetString", t, || {
            self.instance.set_string(&[vr], values)
        })?;
        self.check("fmi3SetString", t, r)
    }

    fn get_one_text(&mut self, vr: u32, t: f64) -> Result<String> {
        let ty = self.type_of(vr)?;
        let (fmu_vr, index, len) = self.locate(vr);
        Ok(std::mem::take(
            &mut self.read_texts(fmu_vr, ty, len, t)?[index],
        ))
    }

    /// One String or Binary; an array element by setting its whole array.
    fn set_one_text(&mut self, vr: u32, value: &str, t: f64) -> Result<()> {
        let ty = self.type_of(vr)?;
        let (fmu_vr, index, len) = self.locate(vr);
        if len == 1 && !self.elements.contains_key(&vr) {
            return self.write_texts(fmu_vr, ty, &[value.to_string()], t);
        }
        let mut array = self
            .shadow_text
            .remove(&fmu_vr)
            .unwrap_or_else(|| vec![String::new(); len]);
        value.clone_into(&mut array[index]);
        let result = self.write_texts(fmu_vr, ty, &array, t);
        self.shadow_text.insert(fmu_vr, array);
        result
    }
}

impl ScheduledCalls for Fmu3 {
    fn activate_model_partition(&mut self, clock: u32, t: f64) -> Result<bool> {
        let r = crash::during(&self.name, "fmi3ActivateModelPartition", t, || {
            self.instance.activate_model_partition(clock, t)
        });
        self.check("fmi3ActivateModelPartition", t, r)?;
        Ok(self.instance.take_clock_update())
    }
}

/// `fmi3DoStep`'s flags, its status checked.
#[inline]
fn report(fmu: &Fmu3, t: f64, outcome: StepOutcome) -> Result<StepReport> {
    fmu.check("fmi3DoStep", t, outcome.status)?;
    Ok(StepReport {
        event_handling_needed: outcome.event_handling_needed,
        terminate: outcome.terminate,
        early_return: outcome.early_return,
        last_successful_time: outcome.last_successful_time,
    })
}

impl CoSimulation3Calls for Fmu3 {
    #[inline(always)]
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport> {
        let outcome = crash::during(&self.name, "fmi3DoStep", t, || self.instance.do_step(t, h));
        report(self, t, outcome)
    }

    fn enter_step_mode(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3EnterStepMode", t, || {
            self.instance.enter_step_mode()
        });
        self.check("fmi3EnterStepMode", t, r)
    }

    fn has_fmu_state(&self) -> bool {
        self.instance.has_fmu_state()
    }

    fn try_step(&mut self, t: f64, h: f64) -> Result<StepReport> {
        let (got, state) = crash::during(&self.name, "fmi3GetFMUState", t, || {
            self.instance.get_fmu_state()
        });
        self.check("fmi3GetFMUState", t, got)?;
        let Some(state) = state else {
            anyhow::bail!(
                "{} ({}): fmi3GetFMUState at t = {t} gave no state",
                self.name,
                self.model_identifier
            );
        };
        let outcome = crash::during(&self.name, "fmi3DoStep", t, || self.instance.do_step(t, h));
        let set = crash::during(&self.name, "fmi3SetFMUState", t, || {
            self.instance.set_fmu_state(&state)
        });
        let freed = crash::during(&self.name, "fmi3FreeFMUState", t, || {
            self.instance.free_fmu_state(state)
        });
        let stepped = report(self, t, outcome)?;
        self.check("fmi3SetFMUState", t, set)?;
        self.check("fmi3FreeFMUState", t, freed)?;
        Ok(stepped)
    }
}

impl StateCalls for Fmu3 {
    fn can_save_state(&self) -> bool {
        self.instance.has_fmu_state()
    }

    fn save_state(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3GetFMUState", t, || {
            self.instance.save_state()
        });
        self.check("fmi3GetFMUState", t, r)
    }

    fn restore_state(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3SetFMUState", t, || {
            self.instance.restore_state()
        });
        let Some(r) = r else {
            anyhow::bail!("{}: internal: no FMU state saved before t = {t}", self.name);
        };
        self.check("fmi3SetFMUState", t, r)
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
            let r = crash::during(&self.name, "fmi3GetFloat64", t, || {
                self.instance.get_float64(vrs, out)
            });
            return self.check("fmi3GetFloat64", t, r);
        }
        self.get_reals_one_by_one(vrs, out, t)
    }

    fn get_integer(&mut self, vrs: &[u32], out: &mut [i64], t: f64) -> Result<()> {
        if self.integers_are_int32 {
            self.int32s.resize(vrs.len(), 0);
            let r = crash::during(&self.name, "fmi3GetInt32", t, || {
                self.instance.get_int32(vrs, &mut self.int32s[..vrs.len()])
            });
            self.check("fmi3GetInt32", t, r)?;
            widen(&self.int32s, out);
            return Ok(());
        }
        for (vr, o) in vrs.iter().zip(out) {
            *o = self.get_one_integer(*vr, t)?;
        }
        Ok(())
    }

    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> Result<()> {
        if !self.booleans_are_scalars {
            for (vr, o) in vrs.iter().zip(out) {
                *o = i32::from(self.get_one_integer(*vr, t)? != 0);
            }
            return Ok(());
        }
        let mut bytes = vec![0u8; vrs.len()];
        let r = crash::during(&self.name, "fmi3GetBoolean", t, || {
            self.instance.get_boolean(vrs, &mut bytes)
        });
        self.check("fmi3GetBoolean", t, r)?;
        for (o, b) in out.iter_mut().zip(bytes) {
            *o = i32::from(b != 0);
        }
        Ok(())
    }

    fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> Result<()> {
        if !self.texts_one_by_one {
            let r = crash::during(&self.name, "fmi3GetString", t, || {
                self.instance.get_string(vrs, out)
            });
            return self.check("fmi3GetString", t, r);
        }
        for (vr, o) in vrs.iter().zip(out) {
            *o = self.get_one_text(*vr, t)?;
        }
        Ok(())
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<()> {
        if self.reals_are_float64 {
            let r = crash::during(&self.name, "fmi3SetFloat64", t, || {
                self.instance.set_float64(vrs, values)
            });
            return self.check("fmi3SetFloat64", t, r);
        }
        self.set_reals_one_by_one(vrs, values, t)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i64], t: f64) -> Result<()> {
        // A value out of Int32's range goes one by one below, to be refused by name.
        if self.integers_are_int32 && narrow(values, &mut self.int32s).is_ok() {
            let r = crash::during(&self.name, "fmi3SetInt32", t, || {
                self.instance.set_int32(vrs, &self.int32s)
            });
            return self.check("fmi3SetInt32", t, r);
        }
        for (vr, v) in vrs.iter().zip(values) {
            self.set_one_integer(*vr, *v, t)?;
        }
        Ok(())
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> Result<()> {
        if !self.booleans_are_scalars {
            for (vr, v) in vrs.iter().zip(values) {
                self.set_one_integer(*vr, i64::from(*v), t)?;
            }
            return Ok(());
        }
        let flags: Vec<bool> = values.iter().map(|v| *v != 0).collect();
        let r = crash::during(&self.name, "fmi3SetBoolean", t, || {
            self.instance.set_boolean(vrs, &flags)
        });
        self.check("fmi3SetBoolean", t, r)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> Result<()> {
        if !self.texts_one_by_one {
            let r = crash::during(&self.name, "fmi3SetString", t, || {
                self.instance.set_string(vrs, values)
            })?;
            return self.check("fmi3SetString", t, r);
        }
        for (vr, v) in vrs.iter().zip(values) {
            self.set_one_text(*vr, v, t)?;
        }
        Ok(())
    }

    fn setup(&mut self, tolerance: Option<f64>, _t0: f64, stop: f64) -> Result<()> {
        self.experiment = (tolerance, stop);
        Ok(())
    }

    fn enter_initialization(&mut self, t0: f64) -> Result<()> {
        let (tolerance, stop) = self.experiment;
        let stop = stop.is_finite().then_some(stop);
        let r = crash::during(&self.name, "fmi3EnterInitializationMode", t0, || {
            self.instance.enter_initialization_mode(tolerance, t0, stop)
        });
        self.check("fmi3EnterInitializationMode", t0, r)
    }

    fn exit_initialization(&mut self, t0: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3ExitInitializationMode", t0, || {
            self.instance.exit_initialization_mode()
        });
        self.check("fmi3ExitInitializationMode", t0, r)
    }

    fn configuration_mode(&mut self, entering: bool, t0: f64) -> Result<()> {
        if entering {
            let r = crash::during(&self.name, "fmi3EnterConfigurationMode", t0, || {
                self.instance.enter_configuration_mode()
            });
            self.check("fmi3EnterConfigurationMode", t0, r)
        } else {
            let r = crash::during(&self.name, "fmi3ExitConfigurationMode", t0, || {
                self.instance.exit_configuration_mode()
            });
            self.check("fmi3ExitConfigurationMode", t0, r)
        }
    }

    fn reset(&mut self) -> Result<()> {
        let r = crash::during(&self.name, "fmi3Reset", 0.0, || self.instance.reset());
        self.check("fmi3Reset", 0.0, r)?;
        self.instance.log().clear();
        Ok(())
    }

    fn terminate(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3Terminate", t, || self.instance.terminate());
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
        let (r, nx, nz) = crash::during(&self.name, "fmi3GetNumberOfContinuousStates", t, || {
            self.instance.sizes()
        });
        self.check("fmi3GetNumberOfContinuousStates/EventIndicators", t, r)?;
        Ok((nx, nz))
    }

    #[inline]
    fn set_time(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3SetTime", t, || self.instance.set_time(t));
        self.check("fmi3SetTime", t, r)
    }

    #[inline]
    fn set_continuous_states(&mut self, x: &[f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3SetContinuousStates", t, || {
            self.instance.set_continuous_states(x)
        });
        self.check("fmi3SetContinuousStates", t, r)
    }

    fn get_continuous_states(&mut self, x: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3GetContinuousStates", t, || {
            self.instance.get_continuous_states(x)
        });
        self.check("fmi3GetContinuousStates", t, r)
    }

    #[inline]
    fn get_derivatives(&mut self, dx: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3GetContinuousStateDerivatives", t, || {
            self.instance.get_derivatives(dx)
        });
        self.check("fmi3GetContinuousStateDerivatives", t, r)
    }

    #[inline]
    fn get_event_indicators(&mut self, z: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3GetEventIndicators", t, || {
            self.instance.get_event_indicators(z)
        });
        self.check("fmi3GetEventIndicators", t, r)
    }

    fn get_nominals(&mut self, x: &mut [f64], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3GetNominalsOfContinuousStates", t, || {
            self.instance.get_nominals(x)
        });
        self.check("fmi3GetNominalsOfContinuousStates", t, r)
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
        match crash::during(&self.name, "fmi3GetDirectionalDerivative", t, || {
            self.instance
                .directional_derivative(unknowns, knowns, seed, sensitivity)
        }) {
            Some(r) => self.check("fmi3GetDirectionalDerivative", t, r),
            None => anyhow::bail!(
                "{} ({}): internal: fmi3GetDirectionalDerivative called on a binary without it",
                self.name,
                self.model_identifier
            ),
        }
    }

    fn enter_event_mode(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3EnterEventMode", t, || {
            self.instance.enter_event_mode()
        });
        self.check("fmi3EnterEventMode", t, r)
    }

    fn update_discrete_states(&mut self, t: f64) -> Result<DiscreteStates> {
        let (r, info) = crash::during(&self.name, "fmi3UpdateDiscreteStates", t, || {
            self.instance.update_discrete_states()
        });
        self.check("fmi3UpdateDiscreteStates", t, r)?;
        Ok(DiscreteStates {
            again: info.again,
            terminate: info.terminate,
            nominals_changed: info.nominals_changed,
            next_time_event: info.next_time_event,
        })
    }

    fn enter_continuous_time_mode(&mut self, t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3EnterContinuousTimeMode", t, || {
            self.instance.enter_continuous_time_mode()
        });
        self.check("fmi3EnterContinuousTimeMode", t, r)
    }

    fn completed_integrator_step(&mut self, t: f64) -> Result<(bool, bool)> {
        let (r, event, terminate) =
            crash::during(&self.name, "fmi3CompletedIntegratorStep", t, || {
                self.instance.completed_integrator_step()
            });
        self.check("fmi3CompletedIntegratorStep", t, r)?;
        Ok((event, terminate))
    }

    fn activate_clocks(&mut self, vrs: &[u32], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3SetClock", t, || {
            self.instance.set_clocks(vrs, &vec![true; vrs.len()])
        });
        self.check("fmi3SetClock", t, r)
    }

    fn ticking_output_clocks(&mut self, vrs: &[u32], active: &mut [bool], t: f64) -> Result<()> {
        let r = crash::during(&self.name, "fmi3GetClock", t, || {
            self.instance.get_clocks(vrs, active)
        });
        self.check("fmi3GetClock", t, r)
    }

    fn clock_interval(&mut self, vr: u32, t: f64) -> Result<Interval> {
        let (r, interval, qualifier) =
            crash::during(&self.name, "fmi3GetIntervalDecimal", t, || {
                self.instance.interval(vr)
            });
        self.check("fmi3GetIntervalDecimal", t, r)?;
        // Zero is a countdown clock ticking now; a periodic one is checked where it is scheduled.
        let valid = interval >= 0.0 && interval.is_finite();
        Ok(match qualifier {
            Qualifier::NotYetKnown => Interval::NotYetKnown,
            _ if !valid => bail!(
                "{} ({}): fmi3GetIntervalDecimal at t = {t} gave clock {vr} the interval {interval}: an interval is finite and not negative",
                self.name,
                self.model_identifier
            ),
            Qualifier::Unchanged => Interval::Unchanged(interval),
            Qualifier::Changed => Interval::Changed(interval),
        })
    }

    fn clock_shift(&mut self, vr: u32, t: f64) -> Result<f64> {
        let (r, shift) = crash::during(&self.name, "fmi3GetShiftDecimal", t, || {
            self.instance.shift(vr)
        });
        self.check("fmi3GetShiftDecimal", t, r)?;
        Ok(shift)
    }
}

/// Bytes as lowercase hexadecimal, two digits each (FMI 3.0's notation for Binary start values).
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Hexadecimal text (either case, even length) as bytes.
fn unhex(text: &str) -> Option<Vec<u8>> {
    let text = text.trim();
    if !text.len().is_multiple_of(2) || !text.is_ascii() {
        return None;
    }
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&text[i..i + 2], 16).ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binaries_travel_as_hex() {
        assert_eq!(hex(b"foo\x00\xff"), "666f6f00ff");
        assert_eq!(unhex("666F6f00ff").as_deref(), Some(&b"foo\x00\xff"[..]));
        assert_eq!(unhex(""), Some(Vec::new()));
        assert_eq!(unhex("abc"), None);
        assert_eq!(unhex("zz"), None);
        assert_eq!(unhex("é1"), None);
    }
}
