//! One loaded FMU: loading and its checks, start values, and the status check of every call.

use super::Override;
use crate::system::Value;
use crate::system::model_description::{ModelDescription, VarType};
use anyhow::{Context, Result, anyhow, bail};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::FmiImport;

/// The FMI 2.0 CS functions the master calls: checked up front, since the `fmi` crate panics when
/// one is missing.
const REQUIRED_SYMBOLS: [&str; 12] = [
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2DoStep",
];

fn failure(
    slave: &Slave,
    function: &str,
    time: f64,
    error: &dyn std::fmt::Display,
) -> anyhow::Error {
    let lines = crate::logging::recent(&slave.name);
    let log = if lines.is_empty() {
        " (the FMU logged nothing)".to_string()
    } else {
        format!("; the FMU logged:\n    {}", lines.join("\n    "))
    };
    anyhow!(
        "{} ({}): {function} at t = {time} failed: {error}{log}",
        slave.name,
        slave.md.model_identifier
    )
}

/// The status of one FMI call: OK passes straight through, everything else is looked at out of line.
#[inline]
pub(super) fn check(
    slave: &Slave,
    function: &str,
    time: f64,
    result: Result<Fmi2Res, Fmi2Error>,
) -> Result<()> {
    match result {
        Ok(Fmi2Res::OK) => Ok(()),
        other => check_unusual(slave, function, time, other),
    }
}

#[cold]
#[inline(never)]
fn check_unusual(
    slave: &Slave,
    function: &str,
    time: f64,
    result: Result<Fmi2Res, Fmi2Error>,
) -> Result<()> {
    match result {
        Ok(Fmi2Res::OK) => Ok(()),
        Ok(Fmi2Res::Warning) => {
            log::warn!(target: &slave.name, "{function} at t = {time} returned fmi2Warning");
            Ok(())
        }
        Ok(Fmi2Res::Pending) => Err(failure(
            slave,
            function,
            time,
            &"fmi2Pending (asynchronous steps are not supported)",
        )),
        Err(e) => Err(failure(slave, function, time, &e)),
    }
}

fn check_symbols(library: &std::path::Path) -> Result<()> {
    // SAFETY: loading the FMU's library only to look its symbols up; it is loaded again by `fmi`.
    let lib = unsafe { libloading::Library::new(library) }
        .with_context(|| format!("cannot load {}", library.display()))?;
    let missing: Vec<&str> = REQUIRED_SYMBOLS
        .iter()
        .copied()
        .filter(|s| unsafe { lib.get::<*const ()>(s.as_bytes()) }.is_err())
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} does not export {}",
            library.display(),
            missing.join(", ")
        );
    }
    Ok(())
}

fn parse_start(value: &str, ty: VarType, what: &str) -> Result<Value> {
    Ok(match ty {
        VarType::Real => Value::Real(
            value
                .parse()
                .map_err(|_| anyhow!("{what}: `{value}` is not a number"))?,
        ),
        VarType::Integer | VarType::Enumeration => Value::Integer(
            value
                .parse()
                .map_err(|_| anyhow!("{what}: `{value}` is not an integer"))?,
        ),
        VarType::Boolean => Value::Boolean(match value {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => bail!("{what}: `{value}` is not a Boolean (true/false)"),
        }),
        VarType::String => bail!("{what}: String variables cannot be set"),
    })
}

/// One loaded FMU instance and what the master knows about it.
pub(super) struct Slave {
    pub(super) name: String,
    pub(super) md: ModelDescription,
    pub(super) instance: InstanceCS,
    _import: Fmi2Import,
    /// Real variables read at each communication point (connected outputs and recorded variables).
    pub(super) read_vrs: Vec<u32>,
    start_values: Vec<(u32, VarType, Value)>,
}

impl Slave {
    pub(super) fn load(name: &str, fmu: &std::path::Path, logging: bool) -> Result<Slave> {
        if !fmu.exists() {
            bail!(
                "component {name}: FMU file {} does not exist",
                fmu.display()
            );
        }
        let import: Fmi2Import = fmi::import::from_path(fmu)
            .map_err(|e| anyhow!("component {name}: cannot open {}: {e}", fmu.display()))?;
        let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
            .with_context(|| {
                format!(
                    "component {name}: {} has no modelDescription.xml",
                    fmu.display()
                )
            })?;
        let md = ModelDescription::parse(&xml)
            .with_context(|| format!("component {name} ({})", fmu.display()))?;
        let library = import.archive_path().join(
            import
                .shared_lib_path(&md.model_identifier)
                .map_err(|e| anyhow!("component {name}: {e}"))?,
        );
        if !library.exists() {
            bail!(
                "component {name}: {} has no binary for this platform ({})",
                fmu.display(),
                library.display()
            );
        }
        check_symbols(&library).with_context(|| format!("component {name}"))?;
        crate::logging::clear(name);
        let instance = import.instantiate_cs(name, false, logging).map_err(|e| {
            let lines = crate::logging::recent(name);
            anyhow!(
                "component {name} ({}): fmi2Instantiate failed: {e}; the FMU logged: {lines:?}",
                md.model_identifier
            )
        })?;
        Ok(Slave {
            name: name.to_string(),
            md,
            instance,
            _import: import,
            read_vrs: Vec::new(),
            start_values: Vec::new(),
        })
    }

    pub(super) fn variable(&self, name: &str) -> Result<usize> {
        self.md.index_of(name).ok_or_else(|| {
            let mut known: Vec<&str> = self.md.variables.iter().map(|v| v.name.as_str()).collect();
            known.sort_unstable();
            anyhow!(
                "unknown variable `{}.{name}` ({} has: {})",
                self.name,
                self.md.model_identifier,
                known.join(", ")
            )
        })
    }

    /// The position of `vr` among the variables read each step, added if new.
    pub(super) fn read_slot(&mut self, vr: u32) -> usize {
        match self.read_vrs.iter().position(|v| *v == vr) {
            Some(i) => i,
            None => {
                self.read_vrs.push(vr);
                self.read_vrs.len() - 1
            }
        }
    }

    pub(super) fn apply_start_values(&mut self) -> Result<()> {
        for i in 0..self.start_values.len() {
            let (vr, _, value) = self.start_values[i];
            let result = match value {
                Value::Real(v) => self.instance.set_real(&[vr], &[v]),
                Value::Integer(v) => self.instance.set_integer(&[vr], &[v]),
                Value::Boolean(v) => self.instance.set_boolean(&[vr], &[i32::from(v)]),
            };
            let name = self
                .md
                .variables
                .iter()
                .find(|x| x.value_reference == vr)
                .map_or("?", |x| x.name.as_str());
            check(
                self,
                &format!("setting start value {name} = {value}"),
                0.0,
                result,
            )?;
        }
        Ok(())
    }
}

/// The system's start values, then the overrides, checked against each FMU's variables.
pub(super) fn resolve_start_values(
    slaves: &mut [Slave],
    system_starts: &[(usize, String, Value)],
    overrides: &[Override],
) -> Result<()> {
    let mut starts: Vec<(usize, String, Value)> = system_starts.to_vec();
    for s in slaves.iter_mut() {
        s.start_values.clear();
    }
    for o in overrides {
        let ci = find_instance(&o.instance, slaves)
            .with_context(|| format!("--set {}.{}", o.instance, o.variable))?;
        let vi = slaves[ci].variable(&o.variable)?;
        let ty = slaves[ci].md.variables[vi].var_type;
        starts.push((
            ci,
            o.variable.clone(),
            parse_start(
                &o.value,
                ty,
                &format!("--set {}.{}", o.instance, o.variable),
            )?,
        ));
    }
    for (ci, name, value) in starts {
        let s = &mut slaves[ci];
        let vi = s.variable(&name)?;
        let v = &s.md.variables[vi];
        if v.causality != "parameter" && v.causality != "input" {
            bail!(
                "`{}.{name}` is {} {}: only parameters and inputs take start values",
                s.name,
                v.causality,
                v.var_type.name()
            );
        }
        let value = match (v.var_type, value) {
            (VarType::Real, Value::Integer(i)) => Value::Real(f64::from(i)),
            (VarType::Real, Value::Real(_))
            | (VarType::Integer | VarType::Enumeration, Value::Integer(_))
            | (VarType::Boolean, Value::Boolean(_)) => value,
            (VarType::Integer | VarType::Enumeration, Value::Real(r)) if r.fract() == 0.0 => {
                Value::Integer(r as i32)
            }
            (ty, value) => bail!(
                "`{}.{name}` is {}, the value {value} does not fit",
                s.name,
                ty.name()
            ),
        };
        let entry = (v.value_reference, v.var_type, value);
        s.start_values
            .retain(|(vr, ty, _)| !(*vr == entry.0 && *ty == entry.1));
        s.start_values.push(entry);
    }
    Ok(())
}

pub(super) fn find_instance(name: &str, slaves: &[Slave]) -> Result<usize> {
    slaves.iter().position(|s| s.name == name).ok_or_else(|| {
        let names: Vec<&str> = slaves.iter().map(|s| s.name.as_str()).collect();
        anyhow!(
            "unknown instance `{name}` (the system has: {})",
            names.join(", ")
        )
    })
}
