//! From the SSP structure to what the master runs, once each FMU's model description is known:
//! the direction of every wire (from the variables' causalities, not from start/end), the
//! FMU-to-FMU connections through any chain of system connectors with their transformation and unit
//! conversion, and one start value per variable by SSP's precedence (higher hierarchy levels win,
//! later bindings win within a level), with values coerced to the variable's type.

use super::model_description::{
    Causality, Fmi3Type, ModelDescription, ScalarVariable, VarType, Variability,
};
use super::units::{Linear, Unit, convert_or_warn};
use super::{Assignment, Connection, Endpoint, SystemStructure, Transform, Value};
use anyhow::{Context, Result, bail};
use lookup::{Lookup, array_named};
use std::collections::{HashMap, HashSet, VecDeque};

/// A start value for one FMU variable, coerced to its type.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    pub component: String,
    pub variable: String,
    pub value: Value,
    pub origin: String,
}

/// A system against its FMUs: FMU-to-FMU connections and start values.
#[derive(Debug, Default)]
pub struct Resolved {
    pub connections: Vec<Connection>,
    /// FMI 3.0 output clocks connected to other FMUs' triggered input clocks (clock names).
    pub clock_links: Vec<Connection>,
    pub starts: Vec<Start>,
}

fn is_source(v: &ScalarVariable) -> bool {
    matches!(
        v.causality,
        Causality::Output | Causality::Local | Causality::CalculatedParameter
    ) || v.variability == Variability::Constant
}

fn is_sink(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Parameter)
        && v.variability != Variability::Constant
}

/// The unit of a variable with its definition from the FMU, when it has one.
pub fn variable_unit(md: &ModelDescription, v: &ScalarVariable) -> Option<Unit> {
    v.unit.as_ref().map(|u| {
        md.unit(u).cloned().unwrap_or(Unit {
            name: u.clone(),
            base: None,
        })
    })
}

/// The value of an enumeration item given by name or number, checked against the FMU's type.
fn enumeration_value(md: &ModelDescription, v: &ScalarVariable, item: &str) -> Result<i64> {
    let t = v.declared_type.as_deref().unwrap_or("");
    let e = md
        .enumeration(t)
        .with_context(|| format!("{}: enumeration type {t} is not defined", v.name))?;
    if let Some((_, value)) = e.items.iter().find(|(n, _)| n == item.trim()) {
        return Ok(*value);
    }
    if let Ok(number) = item.trim().parse::<i64>()
        && e.items.iter().any(|(_, value)| *value == number)
    {
        return Ok(number);
    }
    let names: Vec<String> = e
        .items
        .iter()
        .map(|(n, value)| format!("{n} = {value}"))
        .collect();
    bail!(
        "`{item}` is not an item of enumeration {t} ({})",
        names.join(", ")
    )
}

/// The integer type of an Integer-class variable and its range: FMI 2.0's Integer is 32 bits.
fn integer_range(v: &ScalarVariable) -> (&'static str, i128, i128) {
    let fmi2 = ("Integer", i32::MIN.into(), i32::MAX.into());
    v.fmi3_type
        .and_then(|t| t.integer_range().map(|(min, max)| (t.name(), min, max)))
        .unwrap_or(fmi2)
}

/// `value` where the variable's integer type holds it.
fn in_range(v: &ScalarVariable, value: i64) -> Result<i64> {
    let (name, min, max) = integer_range(v);
    if (min..=max).contains(&i128::from(value)) {
        Ok(value)
    } else {
        bail!(
            "{} is {name}, which holds {min} to {max}: the value {value} does not fit",
            v.name
        )
    }
}

fn is_binary(v: &ScalarVariable) -> bool {
    v.fmi3_type == Some(Fmi3Type::Binary)
}

/// A value as the variable's own type: Integer into Real is exact, a whole Real into Integer too;
/// enumerations by item name or number; nothing else converts.
pub fn coerce(md: &ModelDescription, v: &ScalarVariable, value: &Value) -> Result<Value> {
    let mismatch = || {
        anyhow::anyhow!(
            "{} is {}, the value {value} does not fit",
            v.name,
            v.var_type.name()
        )
    };
    Ok(match (v.var_type, value) {
        (VarType::Real, Value::Real(r)) => Value::Real(*r),
        // Exact up to 2^53, as any integer a Real start value can name.
        (VarType::Real, Value::Integer(i)) => Value::Real(*i as f64),
        (VarType::Integer, Value::Integer(i)) => Value::Integer(in_range(v, *i)?),
        (VarType::Integer, Value::Real(r)) if r.fract() == 0.0 && r.abs() < 9.2e18 => {
            Value::Integer(in_range(v, *r as i64)?)
        }
        (VarType::Enumeration, Value::Enumeration(item)) => {
            Value::Integer(enumeration_value(md, v, item)?)
        }
        (VarType::Enumeration, Value::Integer(i)) => {
            Value::Integer(enumeration_value(md, v, &i.to_string())?)
        }
        (VarType::Boolean, Value::Boolean(b)) => Value::Boolean(*b),
        // SSP 1.0 has no Binary values: a String of hexadecimal bytes sets a Binary.
        (VarType::String, Value::String(text)) if is_binary(v) => {
            Value::String(super::hex_binary(text).with_context(|| {
                format!(
                    "{} is Binary: `{text}` is not hexadecimal bytes (two digits each; SSP 2.0 has <ssv:Binary>)",
                    v.name
                )
            })?)
        }
        // A Binary never lands in a String variable.
        (VarType::String, Value::Binary(_)) if !is_binary(v) => bail!(
            "{} is a String: a Binary value (<ssv:Binary>) does not fit it",
            v.name
        ),
        (VarType::String, Value::String(s) | Value::Binary(s)) => Value::String(s.clone()),
        _ => return Err(mismatch()),
    })
}

/// A command-line value (`--set`) read as the variable's type.
pub fn parse_text(md: &ModelDescription, v: &ScalarVariable, text: &str) -> Result<Value> {
    let t = text.trim();
    Ok(match v.var_type {
        VarType::Real => Value::Real(
            t.parse()
                .ok()
                .with_context(|| format!("`{text}` is not a number"))?,
        ),
        VarType::Integer => {
            let (_, min, max) = integer_range(v);
            let wide: i128 = t
                .parse()
                .ok()
                .with_context(|| format!("`{text}` is not an integer ({min} to {max})"))?;
            let value = i64::try_from(wide).ok().with_context(|| {
                format!("`{text}` does not fit cosim's 64-bit integers (UInt64 values above 2^63 - 1 are not exchanged)")
            })?;
            Value::Integer(in_range(v, value)?)
        }
        VarType::Enumeration => Value::Integer(enumeration_value(md, v, t)?),
        VarType::Boolean => Value::Boolean(match t {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => bail!("`{text}` is not a Boolean (true, false, 1, 0)"),
        }),
        // Strings are taken as written (no trimming).
        VarType::String => Value::String(text.to_string()),
    })
}

/// Can a `from` output feed a `to` input? Same type, or the lossless widenings SSP 1.0 leaves to
/// the implementation (cosim allows Integer, Enumeration and Boolean into Real, Boolean into
/// Integer, Integer and Enumeration into each other).
pub fn convertible(from: VarType, to: VarType) -> bool {
    use VarType::*;
    from == to
        || matches!(
            (from, to),
            (Integer | Enumeration | Boolean, Real)
                | (Boolean, Integer)
                | (Integer, Enumeration)
                | (Enumeration, Integer)
        )
}

fn check_transform(t: &Transform, from: VarType, to: VarType, label: &str) -> Result<()> {
    use VarType::*;
    let ok = match t {
        Transform::None => true,
        Transform::Linear(_) => to == Real && matches!(from, Real | Integer),
        Transform::BooleanMap(_) => from == Boolean && to == Boolean,
        Transform::IntegerMap(_) => {
            matches!(from, Integer | Enumeration) && matches!(to, Integer | Enumeration)
        }
        Transform::EnumerationMap(_) => from == Enumeration && to == Enumeration,
    };
    if !ok {
        bail!(
            "{label}: a {} cannot be applied from {} to {}",
            t.describe(),
            from.name(),
            to.name()
        );
    }
    Ok(())
}

/// The SSD's component connectors against the FMUs: existence, kind and type.
fn check_connectors(system: &SystemStructure, lookup: &Lookup) -> Result<()> {
    for c in &system.components {
        for k in &c.connectors {
            if k.clock {
                let md = lookup.md(&c.name)?;
                let Some(clock) = md.clocks.iter().find(|x| x.name == k.name) else {
                    bail!(
                        "component {}: connector {} is declared a clock, and {} has no clock {}",
                        c.name,
                        k.name,
                        md.model_identifier,
                        k.name
                    );
                };
                if k.kind != clock.causality.name() {
                    bail!(
                        "component {}: clock connector {} is declared kind=\"{}\" but the FMU's clock is causality=\"{}\"",
                        c.name,
                        k.name,
                        k.kind,
                        clock.causality.name()
                    );
                }
                continue;
            }
            let v = if k.dims.is_empty() {
                lookup.variable(&c.name, &k.name).with_context(|| {
                    format!("component {} declares connector {}", c.name, k.name)
                })?
            } else {
                array_connector(lookup.md(&c.name)?, &c.name, k)?
            };
            if k.kind != v.causality.name() {
                bail!(
                    "component {}: connector {} is declared kind=\"{}\" but the FMU's variable is causality=\"{}\"",
                    c.name,
                    k.name,
                    k.kind,
                    v.causality.name()
                );
            }
            if k.var_type.is_some() && k.binary != is_binary(v) {
                bail!(
                    "component {}: connector {} is declared {} but the FMU's variable is {}",
                    c.name,
                    k.name,
                    if k.binary { "Binary" } else { "String" },
                    v.fmi3_type.map_or(v.var_type.name(), Fmi3Type::name)
                );
            }
            if let Some(t) = k.var_type
                && t != v.var_type
            {
                bail!(
                    "component {}: connector {} is declared {} but the FMU's variable is {}",
                    c.name,
                    k.name,
                    t.name(),
                    v.var_type.name()
                );
            }
        }
    }
    Ok(())
}

/// An SSP 2.0 array connector against the FMU: an array of that name and shape, whose first
/// element stands for the kind and type checks.
fn array_connector<'a>(
    md: &'a ModelDescription,
    component: &str,
    k: &super::Connector,
) -> Result<&'a ScalarVariable> {
    let declared: Vec<String> = k.dims.iter().map(u64::to_string).collect();
    let declared = declared.join(" x ");
    let Some(elements) = array_named(md, &k.name) else {
        bail!(
            "component {component}: connector {} is declared an array ({declared}), and {} has no array {}",
            k.name,
            md.model_identifier,
            k.name
        );
    };
    let shape = wires::shape(md, &elements);
    if shape != declared {
        bail!(
            "component {component}: connector {} is declared an array of {declared}, and the FMU's is {shape}",
            k.name
        );
    }
    let first = elements
        .first()
        .with_context(|| format!("{}: an empty array", k.name))?;
    Ok(&md.variables[*first])
}

/// The unit at a component end: the SSD connector's if it names one, else the FMU variable's.
fn endpoint_unit(
    system: &SystemStructure,
    lookup: &Lookup,
    component: &str,
    variable: &str,
) -> Result<Option<Unit>> {
    // An array element takes its array connector's unit.
    let array = variable.split_once('[').map(|(a, _)| a);
    let declared = system
        .components
        .iter()
        .find(|c| c.name == component)
        .and_then(|c| {
            c.connectors
                .iter()
                .find(|k| k.name == variable)
                .or_else(|| {
                    c.connectors
                        .iter()
                        .find(|k| !k.dims.is_empty() && Some(k.name.as_str()) == array)
                })
        })
        .and_then(|k| k.unit.clone());
    let md = lookup.md(component)?;
    let v = lookup.variable(component, variable)?;
    let fmu_unit = variable_unit(md, v);
    Ok(match declared {
        Some(mut u) => {
            if u.base.is_none() {
                u.base = md.unit(&u.name).and_then(|d| d.base.clone());
            }
            Some(u)
        }
        None => fmu_unit,
    })
}

/// Where a sink's data comes from, walking wires through system connectors.
enum Source {
    Variable(String, String),
    SystemValue(String),
}

impl Source {
    fn label(&self) -> String {
        match self {
            Source::Variable(c, v) => format!("{c}.{v}"),
            Source::SystemValue(s) => format!("the value bound to system connector {s}"),
        }
    }
}

/// Whether a wire end is a source and whether it is a sink (`None` for a system connector).
type Roles<'a> = dyn Fn(&Endpoint) -> Option<(bool, bool)> + 'a;

/// A start value with its precedence: (hierarchy level, binding order, value).
type Ranked = (usize, usize, Start);

/// `value` for `component.variable`, ranked as binding `a` (the `order`-th) is.
fn ranked(
    a: &Assignment,
    order: usize,
    (component, variable): (&str, &str),
    value: Value,
    origin: String,
) -> Ranked {
    let start = Start {
        component: component.to_string(),
        variable: variable.to_string(),
        value,
        origin,
    };
    (a.level, order, start)
}

/// The wires at each endpoint; every component end must name a variable of its FMU.
fn wires_by_endpoint<'s>(
    system: &'s SystemStructure,
    lookup: &Lookup,
) -> Result<HashMap<&'s Endpoint, Vec<usize>>> {
    let mut at: HashMap<&Endpoint, Vec<usize>> = HashMap::new();
    for (i, w) in system.wires.iter().enumerate() {
        for e in [&w.start, &w.end] {
            at.entry(e).or_default().push(i);
            if let Endpoint::Component {
                component,
                connector,
            } = e
            {
                lookup
                    .variable(component, connector)
                    .with_context(|| format!("connection {} -> {}", w.start, w.end))?;
            }
        }
    }
    Ok(at)
}

/// A wire between two FMU variables has exactly one output end.
fn check_directions(system: &SystemStructure, role: &Roles) -> Result<()> {
    for w in &system.wires {
        if let (Some(a), Some(b)) = (role(&w.start), role(&w.end)) {
            let label = format!("connection {} -> {}", w.start, w.end);
            if a.0 && b.0 {
                bail!("{label}: both ends are outputs");
            }
            if !(a.0 || b.0) {
                bail!("{label}: neither end is an output (both are inputs or parameters)");
            }
        }
    }
    Ok(())
}

/// The value bound to each system connector: the lowest level wins, then the latest binding.
fn bound_values(system: &SystemStructure) -> HashMap<&str, (usize, &Assignment)> {
    let mut bound: HashMap<&str, (usize, &Assignment)> = HashMap::new();
    for (order, a) in system.assignments.iter().enumerate() {
        if let Endpoint::System { connector } = &a.target
            && bound
                .get(connector.as_str())
                .is_none_or(|(_, best)| a.level <= best.level)
        {
            bound.insert(connector, (order, a));
        }
    }
    bound
}

/// Every source that reaches `sink`, breadth-first through system connectors, with the path's
/// wires in sink-to-source order.
fn sources_of(
    sink: &Endpoint,
    system: &SystemStructure,
    at: &HashMap<&Endpoint, Vec<usize>>,
    role: &Roles,
    bound: &HashMap<&str, (usize, &Assignment)>,
) -> Vec<(Source, Vec<usize>)> {
    let mut seen: HashSet<&Endpoint> = HashSet::from([sink]);
    let mut queue: VecDeque<(&Endpoint, Vec<usize>)> = VecDeque::from([(sink, Vec::new())]);
    let mut found = Vec::new();
    while let Some((node, path)) = queue.pop_front() {
        for &wi in at.get(node).map(Vec::as_slice).unwrap_or(&[]) {
            let w = &system.wires[wi];
            let other = if &w.start == node { &w.end } else { &w.start };
            if !seen.insert(other) {
                continue;
            }
            let mut p = path.clone();
            p.push(wi);
            match other {
                Endpoint::Component {
                    component: c,
                    connector: v,
                } => {
                    if role(other).is_some_and(|r| r.0) {
                        found.push((Source::Variable(c.clone(), v.clone()), p));
                    }
                }
                Endpoint::System { connector: s } => {
                    if bound.contains_key(s.as_str()) {
                        found.push((Source::SystemValue(s.clone()), p.clone()));
                    }
                    queue.push_back((other, p));
                }
            }
        }
    }
    found
}

/// The transformations along a path, source first, as one (linear ones compose).
fn path_transform(system: &SystemStructure, path: &[usize], label: &str) -> Result<Transform> {
    let transforms: Vec<&Transform> = path
        .iter()
        .rev()
        .map(|&i| &system.wires[i].transform)
        .filter(|t| **t != Transform::None)
        .collect();
    Ok(match transforms.as_slice() {
        [] => Transform::None,
        [one] => (*one).clone(),
        many => {
            let mut l = Linear::IDENTITY;
            for t in many {
                let Transform::Linear(x) = t else {
                    bail!("{label}: more than one transformation on the way, and not all linear");
                };
                l = x.after(l);
            }
            Transform::Linear(l)
        }
    })
}

/// An FMU-to-FMU connection from variable `from` to `to`, its types, transformation and units
/// checked.
fn connection(
    system: &SystemStructure,
    lookup: &Lookup,
    from: (String, String),
    to: (&str, &str),
    (transform, suppress): (Transform, bool),
    label: &str,
) -> Result<Connection> {
    let ((c, v), (component, connector)) = (from, to);
    let src_var = lookup.variable(&c, &v)?;
    let sink_var = lookup.variable(component, connector)?;
    if sink_var.causality == Causality::Parameter {
        bail!(
            "{label}: an output feeding a parameter (set once, at initialization) is not supported"
        );
    }
    if !convertible(src_var.var_type, sink_var.var_type) && transform == Transform::None {
        bail!(
            "{label}: type mismatch, {c}.{v} is {} but {component}.{connector} is {} (no conversion between them)",
            src_var.var_type.name(),
            sink_var.var_type.name()
        );
    }
    if is_binary(src_var) != is_binary(sink_var) {
        bail!(
            "{label}: type mismatch, a Binary connects to a Binary only ({c}.{v} is {}, {component}.{connector} is {})",
            src_var
                .fmi3_type
                .map_or(src_var.var_type.name(), Fmi3Type::name),
            sink_var
                .fmi3_type
                .map_or(sink_var.var_type.name(), Fmi3Type::name)
        );
    }
    check_transform(&transform, src_var.var_type, sink_var.var_type, label)?;
    let unit_conversion = if suppress || sink_var.var_type != VarType::Real {
        None
    } else {
        convert_or_warn(
            endpoint_unit(system, lookup, &c, &v)?.as_ref(),
            endpoint_unit(system, lookup, component, connector)?.as_ref(),
            label,
        )?
    };
    Ok(Connection {
        from: (c, v),
        to: (component.to_string(), connector.to_string()),
        transform,
        unit_conversion,
    })
}

/// Every wire path ending at an FMU input or parameter: an FMU-to-FMU connection, or a system
/// connector's bound value propagated to it (ranked like a binding).
fn trace_sinks(
    system: &SystemStructure,
    lookup: &Lookup,
    role: &Roles,
) -> Result<(Vec<Connection>, Vec<Ranked>)> {
    let at = wires_by_endpoint(system, lookup)?;
    check_directions(system, role)?;
    let bound = bound_values(system);
    let mut connections = Vec::new();
    let mut propagated = Vec::new();
    let mut sinks: Vec<&Endpoint> = at
        .keys()
        .copied()
        .filter(|e| role(e).is_some_and(|r| r.1))
        .collect();
    sinks.sort_by_key(|e| e.to_string());
    for sink in sinks {
        let Endpoint::Component {
            component,
            connector,
        } = sink
        else {
            continue;
        };
        let mut found = sources_of(sink, system, &at, role, &bound);
        if found.len() > 1 {
            let all: Vec<String> = found.iter().map(|(s, _)| s.label()).collect();
            bail!(
                "{component}.{connector} has more than one source: {}",
                all.join(", ")
            );
        }
        let Some((source, path)) = found.pop() else {
            continue;
        };
        let label = format!("connection {} -> {component}.{connector}", source.label());
        let transform = path_transform(system, &path, &label)?;
        let suppress = path
            .iter()
            .any(|&i| system.wires[i].suppress_unit_conversion);
        match source {
            Source::Variable(c, v) => connections.push(connection(
                system,
                lookup,
                (c, v),
                (component, connector),
                (transform, suppress),
                &label,
            )?),
            Source::SystemValue(s) => {
                let (order, a) = bound[s.as_str()];
                let value = super::ssv::apply(&transform, a.value.clone(), &label)?;
                let origin = format!("{} via system connector {s}", a.origin);
                propagated.push(ranked(a, order, (component, connector), value, origin));
            }
        }
    }
    Ok((connections, propagated))
}

/// The values bound to FMU variables, ranked, in the variable's unit; a name that matches no
/// variable joins `unmatched`.
fn component_bindings(
    system: &SystemStructure,
    lookup: &Lookup,
    unmatched: &mut Vec<String>,
) -> Result<Vec<Ranked>> {
    let mut bindings = Vec::new();
    for (order, a) in system.assignments.iter().enumerate() {
        let Endpoint::Component {
            component,
            connector,
        } = &a.target
        else {
            continue;
        };
        let md = lookup.md(component)?;
        if md.index_of(connector).is_none()
            && let Some(elements) = array_named(md, connector)
        {
            let values = match &a.value {
                Value::Array(values) => values.clone(),
                one => vec![one.clone()],
            };
            if values.len() != elements.len() {
                bail!(
                    "parameter {component}.{connector} ({}): the array {connector} has {} elements, and the parameter gives {} value(s)",
                    a.origin,
                    elements.len(),
                    values.len()
                );
            }
            for (vi, value) in elements.into_iter().zip(values) {
                let element = &md.variables[vi].name;
                let value = in_unit(system, lookup, a, (component, element), value)?;
                bindings.push(ranked(
                    a,
                    order,
                    (component, element),
                    value,
                    a.origin.clone(),
                ));
            }
            continue;
        }
        if md.index_of(connector).is_none() {
            let why = match md.not_exchanged.iter().find(|(n, _)| n == connector) {
                Some((_, why)) => format!("{connector} is {why}"),
                None => format!("{} has no variable {connector}", md.model_identifier),
            };
            unmatched.push(format!("{component}.{connector} ({}): {why}", a.origin));
            continue;
        }
        let value = in_unit(system, lookup, a, (component, connector), a.value.clone())?;
        bindings.push(ranked(
            a,
            order,
            (component, connector),
            value,
            a.origin.clone(),
        ));
    }
    Ok(bindings)
}

/// A bound Real in the unit of the variable it is bound to, where the binding names a unit.
fn in_unit(
    system: &SystemStructure,
    lookup: &Lookup,
    a: &Assignment,
    (component, variable): (&str, &str),
    value: Value,
) -> Result<Value> {
    Ok(match (&a.unit, value) {
        (Some(u), Value::Real(r)) => {
            let c = convert_or_warn(
                Some(u),
                endpoint_unit(system, lookup, component, variable)?.as_ref(),
                &format!("parameter {component}.{variable} ({})", a.origin),
            )?;
            Value::Real(c.map_or(r, |c| c.apply(r)))
        }
        (_, value) => value,
    })
}

/// Which of two bindings of one variable wins: the smaller key, the lowest level (the root
/// system's is 0), then the latest in document order.
pub fn precedence(level: usize, order: usize) -> (usize, usize) {
    (level, usize::MAX - order)
}

/// One start value per variable: the lowest level wins, then the latest binding; in binding
/// order, each checked settable and coerced to the variable's type.
fn choose_starts(lookup: &Lookup, ranked: Vec<Ranked>) -> Result<Vec<Start>> {
    let mut chosen: HashMap<(String, String), Ranked> = HashMap::new();
    for (level, order, s) in ranked {
        let key = (s.component.clone(), s.variable.clone());
        match chosen.get(&key) {
            Some((l, o, _)) if precedence(*l, *o) <= precedence(level, order) => {}
            _ => {
                chosen.insert(key, (level, order, s));
            }
        }
    }
    let mut starts: Vec<(usize, Start)> = chosen.into_values().map(|(_, o, s)| (o, s)).collect();
    starts.sort_by(|a, b| {
        (a.0, &a.1.component, &a.1.variable).cmp(&(b.0, &b.1.component, &b.1.variable))
    });
    starts
        .into_iter()
        .map(|(_, s)| {
            let md = lookup.md(&s.component)?;
            let v = lookup.variable(&s.component, &s.variable)?;
            let what = || format!("`{}.{}` ({})", s.component, s.variable, s.origin);
            check_settable(v).with_context(what)?;
            let value = coerce(md, v, &s.value).with_context(what)?;
            Ok(Start { value, ..s })
        })
        .collect()
}

/// Resolve `system` against its FMUs' model descriptions (in component order).
pub fn resolve(system: &SystemStructure, mds: &[&ModelDescription]) -> Result<Resolved> {
    let names: Vec<String> = system.components.iter().map(|c| c.name.clone()).collect();
    let lookup = Lookup::new(&names, mds);
    check_connectors(system, &lookup)?;
    let (clock_links, value_wires) = wires::split_clock_wires(system, &lookup)?;
    let (value_wires, expanded) = wires::expand_array_wires(value_wires, &lookup)?;
    // The value connections are traced without the clock wires, arrays element by element.
    let rewired;
    let system = if clock_links.is_empty() && !expanded {
        system
    } else {
        rewired = SystemStructure {
            name: system.name.clone(),
            components: system.components.clone(),
            system_connectors: system.system_connectors.clone(),
            wires: value_wires,
            assignments: system.assignments.clone(),
            unmatched: system.unmatched.clone(),
            start_time: system.start_time,
            stop_time: system.stop_time,
            step_size: system.step_size,
            algorithm: system.algorithm,
            power_bonds: system.power_bonds.clone(),
            _unpacked: None,
        };
        &rewired
    };
    // SSP 1.0 lets an importer ignore these; a misspelt name must not pass unnoticed.
    let mut unmatched: Vec<String> = system
        .unmatched
        .iter()
        .map(|u| {
            format!(
                "{} ({}) matches no variable or system connector",
                u.name, u.origin
            )
        })
        .collect();
    let role = |e: &Endpoint| -> Option<(bool, bool)> {
        match e {
            Endpoint::Component {
                component,
                connector,
            } => lookup
                .variable(component, connector)
                .ok()
                .map(|v| (is_source(v), is_sink(v))),
            Endpoint::System { .. } => None,
        }
    };
    let (connections, propagated) = trace_sinks(system, &lookup, &role)?;
    let mut ranked = component_bindings(system, &lookup, &mut unmatched)?;
    if !unmatched.is_empty() {
        bail!(
            "parameter values that match nothing (SSP would ignore them; cosim refuses them so that a misspelt name cannot pass unnoticed):\n  {}",
            unmatched.join("\n  ")
        );
    }
    ranked.extend(propagated);
    let starts = choose_starts(&lookup, ranked)?;
    Ok(Resolved {
        connections,
        clock_links,
        starts,
    })
}

/// The ordering constraints of the connections: `to` reads after `from` where the destination
/// FMU has an output depending directly on the connected input.
pub fn feedthrough_dependencies(
    names: &[String],
    mds: &[&ModelDescription],
    connections: &[Connection],
) -> Vec<crate::algorithm::Dependency> {
    let index = |n: &str| names.iter().position(|x| x == n);
    connections
        .iter()
        .filter_map(|k| {
            let (from, to) = (index(&k.from.0)?, index(&k.to.0)?);
            let input = mds[to].index_of(&k.to.1)?;
            mds[to]
                .has_feedthrough_from(input)
                .then(|| crate::algorithm::Dependency {
                    from,
                    to,
                    label: k.label(),
                })
        })
        .collect()
}

/// Before initialization an importer may set inputs and non-constant parameters (FMI 3.0:
/// structural parameters too, in Configuration Mode).
pub fn check_settable(v: &ScalarVariable) -> Result<()> {
    if v.variability == Variability::Constant
        || !matches!(
            v.causality,
            Causality::Parameter | Causality::Input | Causality::StructuralParameter
        )
    {
        bail!(
            "{} is {} {} {}: only parameters and inputs take start values",
            v.name,
            v.variability.name(),
            v.causality.name(),
            v.var_type.name()
        );
    }
    Ok(())
}

mod lookup;
mod wires;

#[cfg(test)]
mod tests;
