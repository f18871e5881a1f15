//! OSP system configurations (`OspSystemStructure.xml`, libcosim's format, version 0.1) as libcosim
//! reads them: simulators with their sources and initial values, variable connections (with the
//! linear transformation functions between them), variable-group connections through the FMUs'
//! `<modelName>_OspModelDescription.xml`, the base step, start and end time, the algorithm with its
//! `<EccoConfiguration>`, and power bonds. What would change the numbers and cosim does not do
//! (Sum and VectorSum functions, a simulator's own step size) is refused by name.

use super::ssp::uri_path;
use super::ssv::{boolean, element, elements, only_attributes, only_children, required};
use super::units::Linear;
use super::{
    Assignment, BondSide, Component, Endpoint, PowerBond, SystemStructure, Transform, Value, Wire,
};
use crate::algorithm::Algorithm;
use crate::algorithm::ecco::EccoParameters;
use anyhow::{Context, Result, bail};
use roxmltree::Node;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod groups;
#[cfg(test)]
mod tests;

pub use super::file_kind::OSP_FILE_NAME as FILE_NAME;

/// The configuration file of `path`: the file itself, or `OspSystemStructure.xml` in a folder.
pub fn config_file(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.join(FILE_NAME)
    } else {
        path.to_path_buf()
    }
}

/// An OSP configuration file (or the folder holding `OspSystemStructure.xml`).
pub fn load(path: &Path) -> Result<SystemStructure> {
    let file = config_file(path);
    let text =
        std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
    let base = file.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, &base).with_context(|| format!("in {}", file.display()))
}

fn number(node: Node, what: &str) -> Result<f64> {
    let text = node.text().unwrap_or("").trim();
    text.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .with_context(|| format!("<{what}>{text}</{what}> is not a number"))
}

fn attribute_number(node: Node, name: &str, what: &str) -> Result<Option<f64>> {
    node.attribute(name)
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| format!("{what}: {name}=\"{v}\" is not a number"))
        })
        .transpose()
}

/// `simulator.variable` as a wire's end.
fn endpoint(simulator: &str, variable: &str) -> Endpoint {
    Endpoint::Component {
        component: simulator.to_string(),
        connector: variable.to_string(),
    }
}

/// Parse the text of an `OspSystemStructure.xml`; sources resolve against `base`.
pub fn parse(text: &str, base: &Path) -> Result<SystemStructure> {
    let doc = roxmltree::Document::parse(text).context("not well-formed XML")?;
    let root = doc.root_element();
    if root.tag_name().name() != "OspSystemStructure" {
        bail!(
            "root element is <{}>, not <OspSystemStructure>",
            root.tag_name().name()
        );
    }
    match root.attribute("version") {
        Some("0.1") => {}
        Some(v) => bail!("OspSystemStructure version {v} is not supported (0.1 is)"),
        None => bail!("<OspSystemStructure> has no version attribute (0.1)"),
    }
    only_attributes(root, &["version"], "<OspSystemStructure>")?;
    only_children(
        root,
        &[
            "StartTime",
            "EndTime",
            "BaseStepSize",
            "Algorithm",
            "Simulators",
            "Functions",
            "Connections",
            "EccoConfiguration",
        ],
        "<OspSystemStructure>",
    )?;
    let mut out = SystemStructure {
        name: base
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "OspSystemStructure".into()),
        ..SystemStructure::default()
    };
    if let Some(e) = element(root, "StartTime") {
        out.start_time = number(e, "StartTime")?;
    }
    if let Some(e) = element(root, "EndTime") {
        out.stop_time = Some(number(e, "EndTime")?);
        if out.stop_time <= Some(out.start_time) {
            bail!("<EndTime> is not after <StartTime>");
        }
    }
    let base_step = match element(root, "BaseStepSize") {
        Some(e) => {
            let h = number(e, "BaseStepSize")?;
            if h <= 0.0 {
                bail!("<BaseStepSize>{h}</BaseStepSize> must be positive");
            }
            Some(h)
        }
        None => None,
    };
    out.step_size = base_step;
    let simulators = element(root, "Simulators").context("no <Simulators> element")?;
    simulators_into(simulators, base, base_step, &mut out)?;
    let functions = match element(root, "Functions") {
        Some(f) => linear_functions(f)?,
        None => BTreeMap::new(),
    };
    if let Some(c) = element(root, "Connections") {
        connections_into(c, &functions, base, &mut out)?;
    } else if let Some(name) = functions.keys().next() {
        bail!("function {name} has no connections");
    }
    let algorithm = element(root, "Algorithm")
        .map(|a| a.text().unwrap_or("").trim().to_ascii_lowercase())
        .unwrap_or_else(|| "fixedstep".into());
    let ecco = element(root, "EccoConfiguration")
        .map(ecco_configuration)
        .transpose()?;
    out.algorithm = Some(match (algorithm.as_str(), ecco) {
        ("fixedstep", _) => Algorithm::FixedStep,
        ("ecco", Some(p)) => {
            out.step_size = Some(p.step_size);
            Algorithm::Ecco(p)
        }
        ("ecco", None) => {
            bail!("<Algorithm>ecco</Algorithm> needs an <EccoConfiguration> (as libcosim)")
        }
        (other, _) => bail!("<Algorithm>{other}</Algorithm>: expected fixedStep or ecco"),
    });
    Ok(out)
}

fn simulators_into(
    simulators: Node,
    base: &Path,
    base_step: Option<f64>,
    out: &mut SystemStructure,
) -> Result<()> {
    only_children(simulators, &["Simulator"], "<Simulators>")?;
    for s in elements(simulators, "Simulator") {
        let name = required(s, "name", "<Simulator>")?;
        let what = format!("<Simulator name=\"{name}\">");
        only_attributes(s, &["name", "source", "stepSize"], &what)?;
        only_children(s, &["InitialValues"], &what)?;
        if out.components.iter().any(|c| c.name == name) {
            bail!("{what}: a second simulator of that name");
        }
        let source = required(s, "source", &what)?;
        if source.starts_with("proxyfmu:") || source.starts_with("fmu-proxy:") {
            bail!(
                "{what}: source \"{source}\" is a libcosim proxy; cosim runs an FMU in a worker process of its own with --isolate (or on a host with cosim serve)"
            );
        }
        let path = uri_path(source, &what)?;
        let fmu = if path.is_absolute() {
            path
        } else {
            base.join(path)
        };
        if let Some(h) = attribute_number(s, "stepSize", &what)?
            && base_step.is_none_or(|b| (h - b).abs() > 1e-12 * b)
        {
            bail!(
                "{what}: stepSize=\"{h}\" differs from the base step; cosim steps every simulator at the system's one step"
            );
        }
        out.components.push(Component {
            name: name.to_string(),
            fmu,
            implementation: "CoSimulation".to_string(),
            connectors: Vec::new(),
            solver: None,
        });
        if let Some(values) = element(s, "InitialValues") {
            only_children(
                values,
                &["InitialValue"],
                &format!("{what}: <InitialValues>"),
            )?;
            for v in elements(values, "InitialValue") {
                out.assignments.push(initial_value(v, name, &what)?);
            }
        }
    }
    if out.components.is_empty() {
        bail!("<Simulators> has no <Simulator>");
    }
    Ok(())
}

fn initial_value(v: Node, simulator: &str, what: &str) -> Result<Assignment> {
    let variable = required(v, "variable", &format!("{what}: <InitialValue>"))?;
    let what = format!("{what}: <InitialValue variable=\"{variable}\">");
    only_attributes(v, &["variable"], &what)?;
    only_children(v, &["Real", "Integer", "Boolean", "String"], &what)?;
    let mut typed = v.children().filter(|n| n.is_element());
    let (Some(t), None) = (typed.next(), typed.next()) else {
        bail!("{what}: expected one <Real>, <Integer>, <Boolean> or <String>");
    };
    let tag = t.tag_name().name();
    only_attributes(t, &["value"], &what)?;
    let text = required(t, "value", &format!("{what}: <{tag}>"))?;
    let value = match tag {
        "Real" => Value::Real(
            text.trim()
                .parse()
                .ok()
                .with_context(|| format!("{what}: `{text}` is not a number"))?,
        ),
        // xs:int
        "Integer" => Value::Integer(
            text.trim()
                .parse::<i32>()
                .ok()
                .with_context(|| format!("{what}: `{text}` is not a 32-bit integer"))?
                .into(),
        ),
        "Boolean" => Value::Boolean(boolean(text, &what)?),
        _ => Value::String(text.to_string()),
    };
    Ok(Assignment {
        target: endpoint(simulator, variable),
        value,
        unit: None,
        level: 0,
        origin: format!("{FILE_NAME} initial value of {simulator}"),
    })
}

/// The configuration's LinearTransformation functions by name (Sum and VectorSum are refused).
fn linear_functions(f: Node) -> Result<BTreeMap<String, Linear>> {
    for c in f.children().filter(|n| n.is_element()) {
        let tag = c.tag_name().name();
        if tag != "LinearTransformation" {
            bail!(
                "<Functions>: <{tag} name=\"{}\"> is not supported by cosim (only LinearTransformation is; refused rather than ignored)",
                c.attribute("name").unwrap_or("")
            );
        }
    }
    let mut out = BTreeMap::new();
    for l in elements(f, "LinearTransformation") {
        let name = required(l, "name", "<LinearTransformation>")?;
        let what = format!("<LinearTransformation name=\"{name}\">");
        only_attributes(l, &["name", "factor", "offset"], &what)?;
        let linear = Linear {
            factor: attribute_number(l, "factor", &what)?.unwrap_or(1.0),
            offset: attribute_number(l, "offset", &what)?.unwrap_or(0.0),
        };
        if out.insert(name.to_string(), linear).is_some() {
            bail!("{what}: a second function of that name");
        }
    }
    Ok(out)
}

/// A `<Variable>` (or `<VariableGroup>`) end: simulator, name, and the causality written on it.
struct End<'a> {
    simulator: &'a str,
    name: &'a str,
    causality: Option<&'a str>,
}

fn end<'a>(v: Node<'a, '_>, what: &str) -> Result<End<'a>> {
    only_attributes(v, &["simulator", "name", "causality"], what)?;
    Ok(End {
        simulator: required(v, "simulator", what)?,
        name: required(v, "name", what)?,
        causality: v.attribute("causality"),
    })
}

/// The two ends of a connection element, `<tag>` each.
fn two_ends<'a>(c: Node<'a, '_>, tag: &'static str, what: &str) -> Result<[End<'a>; 2]> {
    only_children(c, &[tag], what)?;
    let ends: Vec<Node> = elements(c, tag).collect();
    let [a, b] = ends.as_slice() else {
        bail!(
            "{what}: expected two <{tag}> elements, found {}",
            ends.len()
        );
    };
    Ok([end(*a, what)?, end(*b, what)?])
}

fn connections_into(
    c: Node,
    functions: &BTreeMap<String, Linear>,
    base: &Path,
    out: &mut SystemStructure,
) -> Result<()> {
    only_children(
        c,
        &[
            "VariableConnection",
            "VariableGroupConnection",
            "SignalConnection",
            "SignalGroupConnection",
        ],
        "<Connections>",
    )?;
    // Power bonds: (name, [connection's two ends]) in file order.
    let mut bonds: Vec<(String, [End; 2])> = Vec::new();
    let mut signals: Vec<(End, &str, &str)> = Vec::new();
    let mut group_links = Vec::new();
    for (i, k) in c.children().filter(|n| n.is_element()).enumerate() {
        let tag = k.tag_name().name();
        let what = format!("<Connections>: <{tag}> {}", i + 1);
        match tag {
            "VariableConnection" => {
                only_attributes(k, &["powerBond"], &what)?;
                let [a, b] = two_ends(k, "Variable", &what)?;
                out.wires.push(Wire {
                    start: endpoint(a.simulator, a.name),
                    end: endpoint(b.simulator, b.name),
                    transform: Transform::None,
                    suppress_unit_conversion: false,
                });
                if let Some(bond) = k.attribute("powerBond") {
                    bonds.push((bond.to_string(), [a, b]));
                }
            }
            "VariableGroupConnection" => {
                if let Some(bond) = k.attribute("powerBond") {
                    bail!(
                        "{what}: powerBond=\"{bond}\" on a variable group is not supported (bond two VariableConnections)"
                    );
                }
                only_attributes(k, &[], &what)?;
                let [a, b] = two_ends(k, "VariableGroup", &what)?;
                group_links.push(((a.simulator, a.name), (b.simulator, b.name), what));
            }
            "SignalConnection" => {
                only_attributes(k, &[], &what)?;
                only_children(k, &["Variable", "Signal"], &what)?;
                let v = element(k, "Variable").with_context(|| format!("{what}: no <Variable>"))?;
                let s = element(k, "Signal").with_context(|| format!("{what}: no <Signal>"))?;
                only_attributes(s, &["function", "name"], &what)?;
                let function = required(s, "function", &what)?;
                let signal = required(s, "name", &what)?;
                signals.push((end(v, &what)?, function, signal));
            }
            _ => bail!(
                "{what}: signal groups feed VectorSum functions, which cosim does not support (refused rather than ignored)"
            ),
        }
    }
    for (name, linear) in functions {
        let find = |signal: &str| {
            let mut found = signals.iter().filter(|(_, f, s)| f == name && *s == signal);
            match (found.next(), found.next()) {
                (Some((v, _, _)), None) => Ok(v),
                (None, _) => bail!("function {name}: no SignalConnection to its `{signal}`"),
                (Some(_), Some(_)) => {
                    bail!("function {name}: more than one SignalConnection to its `{signal}`")
                }
            }
        };
        let (from, to) = (find("in")?, find("out")?);
        out.wires.push(Wire {
            start: endpoint(from.simulator, from.name),
            end: endpoint(to.simulator, to.name),
            transform: Transform::Linear(*linear),
            suppress_unit_conversion: false,
        });
    }
    for (_, function, signal) in &signals {
        if !functions.contains_key(*function) {
            bail!(
                "a SignalConnection to {function}.{signal}: no LinearTransformation of that name"
            );
        }
        if !matches!(*signal, "in" | "out") {
            bail!(
                "a SignalConnection to {function}.{signal}: a LinearTransformation has `in` and `out`"
            );
        }
    }
    if !group_links.is_empty() {
        let descriptions = groups::descriptions(&out.components, base)?;
        for (a, b, what) in group_links {
            for (x, y) in groups::pairs(&descriptions, a, b).with_context(|| what.clone())? {
                out.wires.push(Wire {
                    start: endpoint(a.0, &x),
                    end: endpoint(b.0, &y),
                    transform: Transform::None,
                    suppress_unit_conversion: false,
                });
            }
        }
    }
    out.power_bonds = power_bonds(bonds)?;
    Ok(())
}

/// libcosim's reading of two bonded connections: of the first, the end written `causality="input"`
/// is side a's input and the `output` one side b's output; of the second, the input is side b's
/// and the output side a's.
fn power_bonds(connections: Vec<(String, [End; 2])>) -> Result<Vec<PowerBond>> {
    let mut names: Vec<&String> = connections.iter().map(|(n, _)| n).collect();
    names.sort();
    names.dedup();
    let mut out = Vec::new();
    for name in names {
        let pair: Vec<&[End; 2]> = connections
            .iter()
            .filter(|(n, _)| n == name)
            .map(|(_, e)| e)
            .collect();
        let [first, second] = pair.as_slice() else {
            bail!(
                "power bond {name}: on {} connections; a bond is exactly two VariableConnections",
                pair.len()
            );
        };
        let roles = |ends: &[End; 2]| -> Result<((String, String), (String, String))> {
            let full = |e: &End| (e.simulator.to_string(), e.name.to_string());
            match (ends[0].causality, ends[1].causality) {
                (Some("input"), Some("output")) => Ok((full(&ends[0]), full(&ends[1]))),
                (Some("output"), Some("input")) => Ok((full(&ends[1]), full(&ends[0]))),
                (x, y) => bail!(
                    "power bond {name}: {}.{} <-> {}.{} needs causality=\"input\" on one end and \"output\" on the other (found {} and {})",
                    ends[0].simulator,
                    ends[0].name,
                    ends[1].simulator,
                    ends[1].name,
                    x.unwrap_or("none"),
                    y.unwrap_or("none")
                ),
            }
        };
        let (input_a, output_b) = roles(first)?;
        let (input_b, output_a) = roles(second)?;
        out.push(PowerBond {
            name: name.clone(),
            a: BondSide {
                input: input_a,
                output: output_a,
            },
            b: BondSide {
                input: input_b,
                output: output_b,
            },
        });
    }
    Ok(out)
}

/// An `<EccoConfiguration>`: every one of its ten settings, as libcosim requires.
fn ecco_configuration(e: Node) -> Result<EccoParameters> {
    const NAMES: [&str; 10] = [
        "SafetyFactor",
        "StepSize",
        "MinimumStepSize",
        "MaximumStepSize",
        "MinimumChangeRate",
        "MaximumChangeRate",
        "ProportionalGain",
        "IntegralGain",
        "RelativeTolerance",
        "AbsoluteTolerance",
    ];
    only_children(e, &NAMES, "<EccoConfiguration>")?;
    let get = |name: &'static str| -> Result<f64> {
        let mut found = elements(e, name);
        match (found.next(), found.next()) {
            (Some(n), None) => number(n, name),
            (None, _) => bail!("<EccoConfiguration> has no <{name}>"),
            _ => bail!("<EccoConfiguration> has more than one <{name}>"),
        }
    };
    let p = EccoParameters {
        safety_factor: get("SafetyFactor")?,
        step_size: get("StepSize")?,
        min_step_size: get("MinimumStepSize")?,
        max_step_size: get("MaximumStepSize")?,
        min_change_rate: get("MinimumChangeRate")?,
        max_change_rate: get("MaximumChangeRate")?,
        p_gain: get("ProportionalGain")?,
        i_gain: get("IntegralGain")?,
        rel_tolerance: get("RelativeTolerance")?,
        abs_tolerance: get("AbsoluteTolerance")?,
    };
    p.check()
        .map_err(|e| anyhow::anyhow!("<EccoConfiguration>: {e}"))?;
    Ok(p)
}
