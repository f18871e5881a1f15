//! modelDescription.xml, generated from the variable table (the single source of truth).

use crate::logging::CATEGORIES;
use crate::variables::{Causality, Depends, Start, Variability};
use crate::{ModelInfo, Variable};
use std::fmt::Write;

pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// SI base-unit exponents of the units our models use.
pub(crate) fn base_unit(unit: &str) -> &'static str {
    match unit {
        "m" => r#"m="1""#,
        "rad" => r#"rad="1""#,
        "s" => r#"s="1""#,
        "m/s" => r#"m="1" s="-1""#,
        "rad/s" => r#"s="-1" rad="1""#,
        "rad/s2" => r#"s="-2" rad="1""#,
        _ => "",
    }
}

pub(crate) fn causality(v: &Variable) -> &'static str {
    match v.causality {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

pub(crate) fn variability(v: &Variable) -> &'static str {
    match v.variability {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Continuous => "continuous",
        Variability::Discrete => "discrete",
    }
}

/// The 1-based index of a variable in ModelVariables (the layout checked that it exists).
fn index_of(info: &ModelInfo, name: &str) -> usize {
    info.variables
        .iter()
        .position(|v| v.name == name)
        .map_or(0, |i| i + 1)
}

/// 1-based indices in ModelVariables, ascending, as ModelStructure wants them.
fn indices(info: &ModelInfo, depends: Depends) -> String {
    let Depends::On(names) = depends else {
        return String::new();
    };
    let mut idx: Vec<usize> = names
        .iter()
        .filter_map(|n| {
            info.variables
                .iter()
                .position(|v| v.name == *n)
                .map(|i| i + 1)
        })
        .collect();
    idx.sort_unstable();
    idx.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

/// UnitDefinitions of the units the variables use (FMI 2.0 and 3.0 write them alike).
pub(crate) fn unit_definitions(w: &mut String, info: &ModelInfo) {
    let mut units: Vec<&str> = info.variables.iter().filter_map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();
    if !units.is_empty() {
        let _ = writeln!(w, "  <UnitDefinitions>");
        for u in units {
            let _ = writeln!(
                w,
                r#"    <Unit name="{}"><BaseUnit {}/></Unit>"#,
                escape(u),
                base_unit(u)
            );
        }
        let _ = writeln!(w, "  </UnitDefinitions>");
    }
}

/// LogCategories, the same for both versions.
pub(crate) fn log_categories(w: &mut String) {
    let _ = writeln!(w, "  <LogCategories>");
    for (name, description) in CATEGORIES {
        let _ = writeln!(
            w,
            r#"    <Category name="{}" description="{}"/>"#,
            name.to_str().unwrap_or(""),
            escape(description)
        );
    }
    let _ = writeln!(w, "  </LogCategories>");
}

fn render(info: &ModelInfo, guid: &str) -> String {
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{guid}" description="{}" generationTool="sphere-fmu fmi-export" version="{}" variableNamingConvention="flat" numberOfEventIndicators="{}">"#,
        escape(info.model_name),
        escape(info.description),
        info.version,
        info.event_indicators
    );
    let common = format!(
        r#"modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="{}""#,
        info.model_identifier, info.directional_derivatives
    );
    if info.model_exchange {
        let _ = writeln!(
            w,
            r#"  <ModelExchange {common} completedIntegratorStepNotNeeded="true"/>"#
        );
    }
    let _ = writeln!(
        w,
        r#"  <CoSimulation {common} canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"/>"#
    );
    unit_definitions(w, info);
    log_categories(w);
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="0" stopTime="{}" stepSize="{}"/>"#,
        info.default_stop, info.default_step
    );
    let _ = writeln!(w, "  <ModelVariables>");
    for (i, v) in info.variables.iter().enumerate() {
        let initial = match v.initial() {
            "" => String::new(),
            s => format!(r#" initial="{s}""#),
        };
        let _ = writeln!(w, "    <!-- index {} -->", i + 1);
        let _ = writeln!(
            w,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{}"{initial}>"#,
            escape(v.name),
            v.value_reference,
            escape(v.description),
            causality(v),
            variability(v)
        );
        let mut attrs = String::new();
        match v.start {
            Start::Real(s) => {
                let _ = write!(attrs, r#" start="{s}""#);
            }
            Start::Integer(s) => {
                let _ = write!(attrs, r#" start="{s}""#);
            }
            Start::RealCalculated => {}
        }
        if let Some(u) = v.unit {
            let _ = write!(attrs, r#" unit="{}""#, escape(u));
        }
        if let Some(state) = v.derivative_of {
            let _ = write!(attrs, r#" derivative="{}""#, index_of(info, state));
        }
        if let Some(n) = v.nominal {
            let _ = write!(attrs, r#" nominal="{n}""#);
        }
        let integer = matches!(v.start, Start::Integer(_));
        for (key, value) in [("min", v.min), ("max", v.max)] {
            if let Some(m) = value {
                if integer {
                    let _ = write!(attrs, r#" {key}="{}""#, m as i64);
                } else {
                    let _ = write!(attrs, r#" {key}="{m}""#);
                }
            }
        }
        let element = if integer { "Integer" } else { "Real" };
        let _ = writeln!(w, "      <{element}{attrs}/>");
        let _ = writeln!(w, "    </ScalarVariable>");
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let indexed = || info.variables.iter().enumerate().map(|(i, v)| (i + 1, v));
    let outputs: Vec<(usize, &Variable)> = indexed()
        .filter(|(_, v)| v.causality == Causality::Output)
        .collect();
    let derivatives: Vec<(usize, &Variable)> = indexed()
        .filter(|(_, v)| v.derivative_of.is_some())
        .collect();
    let unknowns = |w: &mut String, list: &[(usize, &Variable)], initial: bool| {
        for (i, v) in list {
            let depends = if initial {
                v.initial_depends
            } else {
                v.output_depends
            };
            let _ = writeln!(
                w,
                r#"      <Unknown index="{i}" dependencies="{}"/>"#,
                indices(info, depends)
            );
        }
    };
    for (element, list) in [("Outputs", &outputs), ("Derivatives", &derivatives)] {
        if !list.is_empty() {
            let _ = writeln!(w, "    <{element}>");
            unknowns(w, list, false);
            let _ = writeln!(w, "    </{element}>");
        }
    }
    // Outputs, states and derivatives computed at initialization, in index order.
    let states: Vec<&str> = derivatives
        .iter()
        .filter_map(|(_, v)| v.derivative_of)
        .collect();
    let initial: Vec<(usize, &Variable)> = indexed()
        .filter(|(_, v)| {
            v.initial() == "calculated"
                && (v.causality == Causality::Output
                    || v.derivative_of.is_some()
                    || states.contains(&v.name))
        })
        .collect();
    if !initial.is_empty() {
        let _ = writeln!(w, "    <InitialUnknowns>");
        unknowns(w, &initial, true);
        let _ = writeln!(w, "    </InitialUnknowns>");
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

pub(crate) fn guid_of(info: &ModelInfo) -> String {
    // The FMI 2.0 text does not show a clock: it is hashed beside it.
    let mut body = render(info, "");
    if let Some(clock) = &info.sample_clock {
        body.push_str(&format!("{clock:?}"));
    }
    let bytes = body.as_bytes();
    let hi = crate::codec::fnv1a(bytes, crate::codec::FNV_OFFSET);
    let lo = crate::codec::fnv1a(bytes, hi ^ 0x9e37_79b9_7f4a_7c15);
    let hex = format!("{hi:016x}{lo:016x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The complete modelDescription.xml of a model.
pub fn model_description(info: &'static ModelInfo) -> String {
    render(info, info.guid())
}
