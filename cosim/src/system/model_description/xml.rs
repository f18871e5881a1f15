//! Reading the parts of modelDescription.xml that FMI 2.0 and 3.0 write alike: the interface
//! elements and their flags, the default experiment, units, enumerations, and typed attributes.

use super::super::units::{BaseUnit, Unit};
use super::types::{Capabilities, DefaultExperiment, EnumerationType, Interface, InterfaceInfo};
use anyhow::{Context, Result, bail};
use roxmltree::Node;

pub(super) fn elements<'a, 'i>(
    node: Node<'a, 'i>,
    name: &'static str,
) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |n| n.is_element() && n.tag_name().name() == name)
}

pub(super) fn element<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> Option<Node<'a, 'i>> {
    elements(node, name).next()
}

pub(super) fn flag(node: Node, name: &str) -> Result<bool> {
    match node.attribute(name) {
        None | Some("false") | Some("0") => Ok(false),
        Some("true") | Some("1") => Ok(true),
        Some(other) => bail!(
            "<{}> attribute {name}=\"{other}\" is not a Boolean",
            node.tag_name().name()
        ),
    }
}

pub(super) fn number<T: std::str::FromStr>(
    node: Node,
    name: &str,
    what: &str,
) -> Result<Option<T>> {
    node.attribute(name)
        .map(|v| {
            v.trim()
                .parse::<T>()
                .ok()
                .with_context(|| format!("{what}: attribute {name}=\"{v}\" is not a valid number"))
        })
        .transpose()
}

pub(super) fn parse_unit(u: Node) -> Result<Unit> {
    let name = u
        .attribute("name")
        .context("UnitDefinitions: a <Unit> has no name")?
        .to_string();
    let what = format!("unit {name}");
    let base = element(u, "BaseUnit")
        .map(|b| -> Result<BaseUnit> {
            let e = |n| -> Result<i32> { Ok(number(b, n, &what)?.unwrap_or(0)) };
            Ok(BaseUnit {
                exponents: [
                    e("kg")?,
                    e("m")?,
                    e("s")?,
                    e("A")?,
                    e("K")?,
                    e("mol")?,
                    e("cd")?,
                    e("rad")?,
                ],
                factor: number(b, "factor", &what)?.unwrap_or(1.0),
                offset: number(b, "offset", &what)?.unwrap_or(0.0),
            })
        })
        .transpose()?;
    Ok(Unit { name, base })
}

/// `Unit` elements with a BaseUnit (FMI 2.0 UnitDefinitions and SSP ssd:Units look alike).
pub fn parse_units(list: Option<Node>) -> Result<Vec<Unit>> {
    list.into_iter()
        .flat_map(|l| elements(l, "Unit"))
        .map(parse_unit)
        .collect()
}

pub(super) fn parse_enumeration(t: Node, name: &str) -> Result<EnumerationType> {
    let mut items = Vec::new();
    for item in elements(t, "Item") {
        let n = item
            .attribute("name")
            .with_context(|| format!("enumeration type {name}: an <Item> has no name"))?;
        let v = number(item, "value", &format!("enumeration type {name}, item {n}"))?
            .with_context(|| format!("enumeration type {name}: item {n} has no value"))?;
        items.push((n.to_string(), v));
    }
    Ok(EnumerationType {
        name: name.to_string(),
        items,
    })
}

/// The `<CoSimulation>` and `<ModelExchange>` elements (the same in FMI 2.0 and 3.0).
pub(super) fn interfaces(root: Node) -> Result<(Option<InterfaceInfo>, Option<InterfaceInfo>)> {
    let co_simulation = element(root, "CoSimulation")
        .map(|n| interface_info(n, "<CoSimulation>"))
        .transpose()?;
    let model_exchange = element(root, "ModelExchange")
        .map(|n| interface_info(n, "<ModelExchange>"))
        .transpose()?;
    Ok((co_simulation, model_exchange))
}

/// The interface an FMU runs through by default: Co-Simulation where it has it, as FMPy and
/// OMSimulator choose, then Model Exchange, then (FMI 3.0) Scheduled Execution; `None` where it
/// has none.
pub(super) fn default_interface(
    co_simulation: &Option<InterfaceInfo>,
    model_exchange: &Option<InterfaceInfo>,
    scheduled_execution: &Option<InterfaceInfo>,
) -> Option<(Interface, InterfaceInfo)> {
    match (co_simulation, model_exchange, scheduled_execution) {
        (Some(cs), _, _) => Some((Interface::CoSimulation, cs.clone())),
        (None, Some(me), _) => Some((Interface::ModelExchange, me.clone())),
        (None, None, Some(se)) => Some((Interface::ScheduledExecution, se.clone())),
        (None, None, None) => None,
    }
}

/// `<DefaultExperiment>` (the same in FMI 2.0 and 3.0).
pub(super) fn parse_default_experiment(root: Node) -> Result<DefaultExperiment> {
    let Some(d) = element(root, "DefaultExperiment") else {
        return Ok(DefaultExperiment::default());
    };
    let what = "<DefaultExperiment>";
    Ok(DefaultExperiment {
        start: number(d, "startTime", what)?,
        stop: number(d, "stopTime", what)?,
        step: number(d, "stepSize", what)?,
        tolerance: number(d, "tolerance", what)?,
    })
}

/// An interface element's flags; FMI 3.0 spells one of them `canGetAndSetFMUState`.
pub(super) fn interface_info(node: Node, what: &str) -> Result<InterfaceInfo> {
    let model_identifier = node
        .attribute("modelIdentifier")
        .filter(|m| !m.is_empty())
        .with_context(|| format!("{what} has no modelIdentifier attribute"))?
        .to_string();
    let cs = node.tag_name().name() == "CoSimulation";
    let capabilities = Capabilities {
        // The master's own solver integrates a Model Exchange FMU over any step.
        can_handle_variable_step: !cs || flag(node, "canHandleVariableCommunicationStepSize")?,
        can_be_instantiated_only_once_per_process: flag(
            node,
            "canBeInstantiatedOnlyOncePerProcess",
        )?,
        needs_execution_tool: flag(node, "needsExecutionTool")?,
        can_get_and_set_state: flag(node, "canGetAndSetFMUstate")?
            || flag(node, "canGetAndSetFMUState")?,
        can_interpolate_inputs: flag(node, "canInterpolateInputs")?,
        max_output_derivative_order: number(node, "maxOutputDerivativeOrder", what)?.unwrap_or(0),
        fixed_internal_step_size: number(node, "fixedInternalStepSize", what)?,
        has_event_mode: cs && flag(node, "hasEventMode")?,
        provides_directional_derivatives: flag(node, "providesDirectionalDerivative")?
            || flag(node, "providesDirectionalDerivatives")?,
    };
    Ok(InterfaceInfo {
        model_identifier,
        capabilities,
    })
}
