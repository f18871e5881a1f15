//! One loaded FMU: unpacking, its model description, instantiation, start values (set and read
//! back), and the status check of every call.

use super::continuous::Continuous;
use crate::fmi2::{Instance, Status, archive};
use crate::system::Value;
use crate::system::model_description::{Interface, ModelDescription, VarType};
use anyhow::{Context, Result, anyhow, bail};
use std::path::Path;

fn failure(slave: &Slave, function: &str, time: f64, status: Status) -> anyhow::Error {
    let lines = crate::logging::recent(&slave.name);
    let log = if lines.is_empty() {
        " (the FMU logged nothing)".to_string()
    } else {
        format!("; the FMU logged:\n    {}", lines.join("\n    "))
    };
    let what = match status {
        Status::Pending => "fmi2Pending (asynchronous steps are not supported)".to_string(),
        other => other.name(),
    };
    anyhow!(
        "{} ({}): {function} at t = {time} failed: {what}{log}",
        slave.name,
        slave.md.model_identifier
    )
}

/// The status of one FMI call: OK passes straight through, everything else is looked at out of line.
#[inline]
pub(super) fn check(slave: &Slave, function: &str, time: f64, status: Status) -> Result<()> {
    match status {
        Status::Ok => Ok(()),
        other => check_unusual(slave, function, time, other),
    }
}

#[cold]
#[inline(never)]
fn check_unusual(slave: &Slave, function: &str, time: f64, status: Status) -> Result<()> {
    match status {
        Status::Ok => Ok(()),
        Status::Warning => {
            log::warn!(target: &slave.name, "{function} at t = {time} returned fmi2Warning");
            Ok(())
        }
        other => Err(failure(slave, function, time, other)),
    }
}

/// Values of each type read at every communication point (connected outputs and recorded
/// variables), as value references in read order.
#[derive(Debug, Default, Clone)]
pub(super) struct Reads {
    pub real: Vec<u32>,
    pub integer: Vec<u32>,
    pub boolean: Vec<u32>,
    pub string: Vec<u32>,
}

impl Reads {
    pub(super) fn list_of(&self, ty: VarType) -> &[u32] {
        match ty {
            VarType::Real => &self.real,
            VarType::Integer | VarType::Enumeration => &self.integer,
            VarType::Boolean => &self.boolean,
            VarType::String => &self.string,
        }
    }

    pub(super) fn list(&mut self, ty: VarType) -> &mut Vec<u32> {
        match ty {
            VarType::Real => &mut self.real,
            VarType::Integer | VarType::Enumeration => &mut self.integer,
            VarType::Boolean => &mut self.boolean,
            VarType::String => &mut self.string,
        }
    }
}

/// One loaded FMU instance and what the master knows about it.
pub(super) struct Slave {
    pub(super) name: String,
    pub(super) md: ModelDescription,
    pub(super) instance: Instance,
    /// The unpacked FMU (its binary and resources), alive as long as the instance.
    _unpacked: tempfile::TempDir,
    pub(super) reads: Reads,
    /// (variable index, value) in the order they are set.
    start_values: Vec<(usize, Value)>,
    /// Model Exchange: the solver's state, from the end of initialization on.
    pub(super) continuous: Option<Continuous>,
    /// Some connection ends at one of its inputs.
    pub(super) receives_inputs: bool,
}

/// Which interface an instance is asked to use: the SSP `implementation` attribute, or the
/// command line's `--interface`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    Any,
    Only(Interface),
}

impl std::str::FromStr for Choice {
    type Err = String;
    fn from_str(s: &str) -> Result<Choice, String> {
        match s {
            "any" => Ok(Choice::Any),
            "CoSimulation" | "cs" => Ok(Choice::Only(Interface::CoSimulation)),
            "ModelExchange" | "me" => Ok(Choice::Only(Interface::ModelExchange)),
            other => Err(format!(
                "`{other}` is not an interface: use cs (CoSimulation), me (ModelExchange) or any"
            )),
        }
    }
}

impl Slave {
    pub(super) fn load(name: &str, fmu: &Path, choice: Choice, logging: bool) -> Result<Slave> {
        if !fmu.exists() {
            bail!(
                "component {name}: FMU file {} does not exist",
                fmu.display()
            );
        }
        let kind = crate::system::files::kind(fmu).with_context(|| format!("component {name}"))?;
        if kind != crate::system::files::FileKind::Fmu {
            bail!(
                "component {name}: {} is {}, not an FMU",
                fmu.display(),
                kind.describe()
            );
        }
        let dir = archive::unpack(fmu, "cosim-fmu").with_context(|| format!("component {name}"))?;
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml")).with_context(
            || {
                format!(
                    "component {name}: {} has no modelDescription.xml",
                    fmu.display()
                )
            },
        )?;
        let mut md = ModelDescription::parse(&xml)
            .with_context(|| format!("component {name} ({})", fmu.display()))?;
        // `any` prefers Co-Simulation, the FMU's own solver, as FMPy and OMSimulator do.
        if let Choice::Only(interface) = choice {
            md.select(interface)
                .with_context(|| format!("component {name} ({})", fmu.display()))?;
        }
        let library = dir
            .path()
            .join("binaries")
            .join(platform_folder())
            .join(format!(
                "{}{}",
                md.model_identifier,
                std::env::consts::DLL_SUFFIX
            ));
        if !library.exists() {
            bail!(
                "component {name}: {} has no binary for this platform ({})",
                fmu.display(),
                library
                    .strip_prefix(dir.path())
                    .unwrap_or(&library)
                    .display()
            );
        }
        if md.capabilities.needs_execution_tool {
            log::warn!(
                "component {name} ({}): needsExecutionTool=\"true\": the FMU needs its exporting tool installed on this machine",
                md.model_identifier
            );
        }
        crate::logging::clear(name);
        let instance = Instance::instantiate(
            &library,
            md.interface,
            name,
            &md.guid,
            &dir.path().join("resources"),
            logging,
        )
        .map_err(|e| {
            let lines = crate::logging::recent(name);
            anyhow!(
                "component {name} ({}): {e:#}; the FMU logged: {lines:?}",
                md.model_identifier
            )
        })?;
        Ok(Slave {
            name: name.to_string(),
            md,
            instance,
            _unpacked: dir,
            reads: Reads::default(),
            start_values: Vec::new(),
            continuous: None,
            receives_inputs: false,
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

    /// `instance.variable` of a value reference of a type (several variables may share one).
    pub(super) fn name_of(&self, ty: VarType, vr: u32) -> String {
        let same_class = |t: VarType| match ty {
            VarType::Integer | VarType::Enumeration => {
                matches!(t, VarType::Integer | VarType::Enumeration)
            }
            other => t == other,
        };
        let names: Vec<&str> = self
            .md
            .variables
            .iter()
            .filter(|v| v.value_reference == vr && same_class(v.var_type))
            .map(|v| v.name.as_str())
            .collect();
        format!("{}.{}", self.name, names.join("/"))
    }

    /// The position of variable `vi` among the variables of its type read each step, added if new.
    pub(super) fn read_slot(&mut self, vi: usize) -> (VarType, usize) {
        let v = &self.md.variables[vi];
        let (ty, vr) = (v.var_type, v.value_reference);
        let list = self.reads.list(ty);
        let slot = match list.iter().position(|x| *x == vr) {
            Some(i) => i,
            None => {
                list.push(vr);
                list.len() - 1
            }
        };
        (ty, slot)
    }

    pub(super) fn set_start_values(&mut self, values: Vec<(usize, Value)>) {
        self.start_values = values;
    }

    pub(super) fn set_value(&mut self, vi: usize, value: &Value) -> Result<Status> {
        let vr = self.md.variables[vi].value_reference;
        Ok(match value {
            Value::Real(v) => self.instance.set_real(&[vr], &[*v]),
            Value::Integer(v) => self.instance.set_integer(&[vr], &[*v]),
            Value::Boolean(v) => self.instance.set_boolean(&[vr], &[i32::from(*v)]),
            Value::String(v) => self.instance.set_string(&[vr], std::slice::from_ref(v))?,
            Value::Enumeration(e) => bail!("internal: enumeration {e} not resolved"),
        })
    }

    pub(super) fn get_value(&mut self, vi: usize) -> Result<(Status, Value)> {
        let v = &self.md.variables[vi];
        let vr = [v.value_reference];
        Ok(match v.var_type {
            VarType::Real => {
                let mut out = [0.0];
                (self.instance.get_real(&vr, &mut out), Value::Real(out[0]))
            }
            VarType::Integer | VarType::Enumeration => {
                let mut out = [0];
                (
                    self.instance.get_integer(&vr, &mut out),
                    Value::Integer(out[0]),
                )
            }
            VarType::Boolean => {
                let mut out = [0];
                (
                    self.instance.get_boolean(&vr, &mut out),
                    Value::Boolean(out[0] != 0),
                )
            }
            VarType::String => {
                let mut out = [String::new()];
                let s = self.instance.get_string(&vr, &mut out);
                let [text] = out;
                (s, Value::String(text))
            }
        })
    }

    pub(super) fn apply_start_values(&mut self, t0: f64) -> Result<()> {
        for i in 0..self.start_values.len() {
            let (vi, value) = self.start_values[i].clone();
            let status = self.set_value(vi, &value)?;
            let name = self.md.variables[vi].name.clone();
            check(
                self,
                &format!("setting start value {name} = {value}"),
                t0,
                status,
            )?;
        }
        Ok(())
    }

    /// Every start value read back after initialization: the ones the FMU does not hold, as
    /// "instance.variable: set X, reads Y".
    pub(super) fn start_values_not_held(&mut self, t0: f64) -> Result<Vec<String>> {
        let mut differ = Vec::new();
        for i in 0..self.start_values.len() {
            let (vi, set) = self.start_values[i].clone();
            let (status, read) = self.get_value(vi)?;
            let name = self.md.variables[vi].name.clone();
            check(self, &format!("reading back {name}"), t0, status)?;
            if read != set {
                differ.push(format!(
                    "{}.{name}: set {set}, reads {read} after initialization",
                    self.name
                ));
            }
        }
        Ok(differ)
    }
}

fn platform_folder() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("windows", "x86") => "win32",
        ("windows", _) => "win64",
        ("macos", _) => "darwin64",
        ("linux", "x86") => "linux32",
        _ => "linux64",
    }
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
