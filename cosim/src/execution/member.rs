//! One instance of the system as the execution keeps it: its name and model description, the
//! slave it is stepped through, what is read from it at every communication point, and its start
//! values (set, then read back).

use super::slave::Slave;
use crate::system::Value;
use crate::system::model_description::{Causality, ModelDescription, VarType};
use anyhow::{Result, anyhow, bail};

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

    fn list(&mut self, ty: VarType) -> &mut Vec<u32> {
        match ty {
            VarType::Real => &mut self.real,
            VarType::Integer | VarType::Enumeration => &mut self.integer,
            VarType::Boolean => &mut self.boolean,
            VarType::String => &mut self.string,
        }
    }
}

pub(super) struct Member {
    pub(super) name: String,
    pub(super) md: ModelDescription,
    pub(super) slave: Box<dyn Slave>,
    pub(super) reads: Reads,
    /// (variable index, value) in the order they are set.
    start_values: Vec<(usize, Value)>,
}

impl Member {
    pub(super) fn new(name: &str, md: ModelDescription, slave: Box<dyn Slave>) -> Member {
        Member {
            name: name.to_string(),
            md,
            slave,
            reads: Reads::default(),
            start_values: Vec::new(),
        }
    }

    pub(super) fn variable(&self, name: &str) -> Result<usize> {
        self.md
            .index_of(name)
            .ok_or_else(|| self.md.unknown_variable(&self.name, name))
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

    pub(super) fn set_value(&mut self, vi: usize, value: &Value, t: f64) -> Result<()> {
        let vr = [self.md.variables[vi].value_reference];
        let s = &mut self.slave;
        match value {
            Value::Real(v) => s.set_real(&vr, &[*v], t),
            Value::Integer(v) => s.set_integer(&vr, &[*v], t),
            Value::Boolean(v) => s.set_boolean(&vr, &[i32::from(*v)], t),
            // A Binary travels as its hexadecimal text, as on the bus.
            Value::String(v) | Value::Binary(v) => s.set_string(&vr, std::slice::from_ref(v), t),
            Value::Enumeration(e) => bail!("internal: enumeration {e} not resolved"),
            Value::Array(_) => bail!("internal: array value {value} not set element by element"),
        }
    }

    pub(super) fn get_value(&mut self, vi: usize, t: f64) -> Result<Value> {
        let v = &self.md.variables[vi];
        let vr = [v.value_reference];
        let s = &mut self.slave;
        Ok(match v.var_type {
            VarType::Real => {
                let mut out = [0.0];
                s.get_real(&vr, &mut out, t)?;
                Value::Real(out[0])
            }
            VarType::Integer | VarType::Enumeration => {
                let mut out = [0];
                s.get_integer(&vr, &mut out, t)?;
                Value::Integer(out[0])
            }
            VarType::Boolean => {
                let mut out = [0];
                s.get_boolean(&vr, &mut out, t)?;
                Value::Boolean(out[0] != 0)
            }
            VarType::String => {
                let mut out = [String::new()];
                s.get_string(&vr, &mut out, t)?;
                let [text] = out;
                Value::String(text)
            }
        })
    }

    /// The start values: structural parameters first, in Configuration Mode (FMI 3.0 sets them
    /// nowhere else), then the others.
    pub(super) fn apply_start_values(&mut self, t0: f64) -> Result<()> {
        let structural =
            |m: &Member, vi: usize| m.md.variables[vi].causality == Causality::StructuralParameter;
        let configured =
            (0..self.start_values.len()).any(|i| structural(self, self.start_values[i].0));
        if configured {
            self.slave.configuration_mode(true, t0)?;
        }
        for pass_structural in [true, false] {
            for i in 0..self.start_values.len() {
                let (vi, value) = self.start_values[i].clone();
                if structural(self, vi) != pass_structural {
                    continue;
                }
                self.set_value(vi, &value, t0).map_err(|e| {
                    let name = &self.md.variables[vi].name;
                    e.context(format!("setting start value {name} = {value}"))
                })?;
            }
            if pass_structural && configured {
                self.slave.configuration_mode(false, t0)?;
            }
        }
        Ok(())
    }

    /// Every start value read back after initialization: the ones the FMU does not hold, as
    /// "instance.variable: set X, reads Y".
    pub(super) fn start_values_not_held(&mut self, t0: f64) -> Result<Vec<String>> {
        let mut differ = Vec::new();
        for i in 0..self.start_values.len() {
            let (vi, set) = self.start_values[i].clone();
            let read = self.get_value(vi, t0).map_err(|e| {
                let name = &self.md.variables[vi].name;
                e.context(format!("reading back {name}"))
            })?;
            if read != set {
                let name = &self.md.variables[vi].name;
                differ.push(format!(
                    "{}.{name}: set {set}, reads {read} after initialization",
                    self.name
                ));
            }
        }
        Ok(differ)
    }
}

pub(super) fn find_instance(name: &str, members: &[Member]) -> Result<usize> {
    members.iter().position(|s| s.name == name).ok_or_else(|| {
        let names: Vec<&str> = members.iter().map(|s| s.name.as_str()).collect();
        anyhow!(
            "unknown instance `{name}` (the system has: {})",
            names.join(", ")
        )
    })
}
