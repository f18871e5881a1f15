//! The FMI 3.0 modelDescription.xml, from the same variable table as the FMI 2.0 one. The
//! instantiation token is the FMI 2.0 GUID: both are a hash of the table. Units and nominal values
//! are given through declared types (`Float64Type`), which every importer reads; some (rust-fmi's
//! strict reader) refuse them as attributes of the variable, although the schema allows both.

use super::references::References;
use crate::fmi2::xml::{causality, escape, log_categories, unit_definitions, variability};
use crate::variables::{Causality, Depends, Start, Type};
use crate::{ModelInfo, Variable};
use std::fmt::Write;

/// FMI 3.0 value references of the variables named, ascending.
fn dependencies(info: &ModelInfo, refs: &References, depends: Depends) -> String {
    let Depends::On(names) = depends else {
        return String::new();
    };
    let mut vrs: Vec<u32> = names
        .iter()
        .filter_map(|n| info.variables.iter().find(|v| v.name == *n))
        .map(|v| refs.of_variable(v))
        .collect();
    vrs.sort_unstable();
    vrs.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")
}

fn interfaces(w: &mut String, info: &ModelInfo) {
    let common = format!(
        r#"modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="{d}" providesAdjointDerivatives="{d}" providesPerElementDependencies="false""#,
        info.model_identifier,
        d = info.directional_derivatives
    );
    if info.model_exchange {
        let _ = writeln!(
            w,
            r#"  <ModelExchange {common} needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>"#
        );
    }
    // Clocked variables are inaccessible in Step Mode: no Co-Simulation for a clocked model.
    if info.sample_clock.is_some() {
        return;
    }
    let _ = writeln!(
        w,
        r#"  <CoSimulation {common} canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#
    );
}

/// The declared type carrying a Float64 variable's unit and nominal value, by name.
fn declared_type(v: &Variable) -> Option<String> {
    if v.value_type() != Type::Real {
        return None;
    }
    match (v.unit, v.nominal) {
        (None, None) => None,
        (Some(u), None) => Some(u.to_string()),
        (Some(u), Some(n)) => Some(format!("{u}, nominal {n}")),
        (None, Some(n)) => Some(format!("nominal {n}")),
    }
}

fn type_definitions(w: &mut String, info: &ModelInfo) {
    let mut types: Vec<(String, &Variable)> = info
        .variables
        .iter()
        .filter_map(|v| Some((declared_type(v)?, v)))
        .collect();
    types.sort_by(|a, b| a.0.cmp(&b.0));
    types.dedup_by(|a, b| a.0 == b.0);
    if types.is_empty() {
        return;
    }
    let _ = writeln!(w, "  <TypeDefinitions>");
    for (name, v) in types {
        let mut attrs = format!(r#"name="{}""#, escape(&name));
        if let Some(u) = v.unit {
            let _ = write!(attrs, r#" unit="{}""#, escape(u));
        }
        if let Some(n) = v.nominal {
            let _ = write!(attrs, r#" nominal="{n}""#);
        }
        let _ = writeln!(w, "    <Float64Type {attrs}/>");
    }
    let _ = writeln!(w, "  </TypeDefinitions>");
}

fn units_and_categories(w: &mut String, info: &ModelInfo) {
    unit_definitions(w, info);
    type_definitions(w, info);
    log_categories(w);
}

fn variable(w: &mut String, info: &ModelInfo, refs: &References, v: &Variable) {
    let clocked = info.sample_clock.is_some_and(|c| c.clocks(v));
    let mut attrs = format!(
        r#"name="{}" valueReference="{}" description="{}" causality="{}" variability="{}""#,
        escape(v.name),
        refs.of_variable(v),
        escape(v.description),
        causality(v),
        if clocked { "discrete" } else { variability(v) }
    );
    if clocked {
        let _ = write!(attrs, r#" clocks="{}""#, refs.clock());
    }
    if !v.initial().is_empty() {
        let _ = write!(attrs, r#" initial="{}""#, v.initial());
    }
    match v.start {
        Start::Real(s) => {
            let _ = write!(attrs, r#" start="{s}""#);
        }
        Start::Integer(s) => {
            let _ = write!(attrs, r#" start="{s}""#);
        }
        Start::RealCalculated => {}
    }
    if let Some(t) = declared_type(v) {
        let _ = write!(attrs, r#" declaredType="{}""#, escape(&t));
    }
    if let Some(state) = v
        .derivative_of
        .and_then(|s| info.variables.iter().find(|x| x.name == s))
    {
        let _ = write!(attrs, r#" derivative="{}""#, refs.of_variable(state));
    }
    let integer = v.value_type() == Type::Integer;
    for (key, value) in [("min", v.min), ("max", v.max)] {
        match value {
            Some(m) if integer => {
                let _ = write!(attrs, r#" {key}="{}""#, m as i64);
            }
            Some(m) => {
                let _ = write!(attrs, r#" {key}="{m}""#);
            }
            None => {}
        }
    }
    let element = if integer { "Int32" } else { "Float64" };
    let _ = writeln!(w, "    <{element} {attrs}/>");
}

fn model_structure(w: &mut String, info: &ModelInfo, refs: &References) {
    let unknown = |w: &mut String, element: &str, v: &Variable, depends: Depends| {
        let mut list = dependencies(info, refs, depends);
        // A clocked output is computed at the ticks of its clock.
        if element == "Output" && info.sample_clock.is_some_and(|c| c.clocks(v)) {
            list = format!("{list} {}", refs.clock()).trim_start().to_string();
        }
        let _ = writeln!(
            w,
            r#"    <{element} valueReference="{}" dependencies="{list}"/>"#,
            refs.of_variable(v)
        );
    };
    let _ = writeln!(w, "  <ModelStructure>");
    for v in info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
    {
        unknown(w, "Output", v, v.output_depends);
    }
    for v in info.variables.iter().filter(|v| v.derivative_of.is_some()) {
        unknown(w, "ContinuousStateDerivative", v, v.output_depends);
    }
    // Outputs, states and derivatives computed at initialization, as for FMI 2.0.
    let states: Vec<&str> = info
        .variables
        .iter()
        .filter_map(|v| v.derivative_of)
        .collect();
    // Clocked outputs get their values at the first tick (FMI 3.0 makes them optional here).
    for v in info.variables.iter().filter(|v| {
        v.initial() == "calculated"
            && !info.sample_clock.is_some_and(|c| c.clocks(v))
            && (v.causality == Causality::Output
                || v.derivative_of.is_some()
                || states.contains(&v.name))
    }) {
        unknown(w, "InitialUnknown", v, v.initial_depends);
    }
    // The model does not say what its event indicators depend on: no list means all.
    for i in 0..info.event_indicators {
        let _ = writeln!(
            w,
            r#"    <EventIndicator valueReference="{}"/>"#,
            refs.indicator(i)
        );
    }
    let _ = writeln!(w, "  </ModelStructure>");
}

/// The complete FMI 3.0 modelDescription.xml of a model.
pub fn model_description(info: &'static ModelInfo) -> String {
    let refs = References::of(info);
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" generationTool="sphere-fmu fmi-export" version="{}" variableNamingConvention="flat">"#,
        escape(info.model_name),
        info.guid(),
        escape(info.description),
        info.version
    );
    interfaces(w, info);
    units_and_categories(w, info);
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="0" stopTime="{}" stepSize="{}"/>"#,
        info.default_stop, info.default_step
    );
    let _ = writeln!(w, "  <ModelVariables>");
    let _ = writeln!(
        w,
        r#"    <Float64 name="time" valueReference="{}" causality="independent" variability="continuous" description="Simulation time"/>"#,
        refs.time()
    );
    for v in info.variables {
        variable(w, info, &refs, v);
    }
    for i in 0..info.event_indicators {
        let _ = writeln!(
            w,
            r#"    <Float64 name="eventIndicator{i}" valueReference="{}" causality="local" variability="continuous" initial="calculated" description="Event indicator {i}: an event where it crosses zero"/>"#,
            refs.indicator(i)
        );
    }
    if let Some(clock) = &info.sample_clock {
        let _ = writeln!(
            w,
            r#"    <Clock name="{}" valueReference="{}" description="{}" causality="input" intervalVariability="fixed"/>"#,
            escape(clock.name),
            refs.clock(),
            escape(clock.description)
        );
    }
    let _ = writeln!(w, "  </ModelVariables>");
    model_structure(w, info, &refs);
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}
