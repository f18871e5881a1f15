//! What the master needs from modelDescription.xml, read directly and leniently: unknown
//! attributes, namespaces, vendor annotations and missing optional parts are accepted (as FMPy
//! accepts them), while what would make the numbers wrong is refused with the element and the
//! attribute named: a variable without a valid valueReference, an unknown type element, a
//! ModelStructure index that names no output, dependencies that name no variable.
//!
//! A missing `dependencies` attribute means "depends on every input", an empty one "depends on
//! none" (the standard's rule).

use super::units::{BaseUnit, Unit};
use anyhow::{Context, Result, bail};
use roxmltree::Node;

/// The type of a ScalarVariable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    /// As FMI 2.0 writes it.
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }

    /// From the element name (`Real`, `Integer`, ...).
    pub fn parse(tag: &str) -> Option<VarType> {
        Some(match tag {
            "Real" => VarType::Real,
            "Integer" => VarType::Integer,
            "Boolean" => VarType::Boolean,
            "String" => VarType::String,
            "Enumeration" => VarType::Enumeration,
            _ => return None,
        })
    }
}

/// A ScalarVariable's causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
    /// FMI 3.0: set in Configuration Mode only; it may size arrays (`<Dimension valueReference>`).
    StructuralParameter,
}

impl Causality {
    /// As FMI 2.0 writes it.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
            Causality::StructuralParameter => "structuralParameter",
        }
    }
}

/// A ScalarVariable's variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    /// As FMI 2.0 writes it.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// One ScalarVariable.
#[derive(Debug, Clone)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub var_type: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<String>,
    /// The start attribute as written.
    pub start: Option<String>,
    pub unit: Option<String>,
    pub declared_type: Option<String>,
    pub description: Option<String>,
    /// Real `derivative` attribute: the 0-based index of the state this is the derivative of.
    pub derivative: Option<usize>,
    /// Real `nominal` attribute.
    pub nominal: Option<f64>,
    /// FMI 3.0: the exact type (the bus class above is the one its values travel in).
    pub fmi3_type: Option<Fmi3Type>,
    /// FMI 3.0: the value references of the clocks whose ticks it is set or read at (none: any time).
    pub clocks: Vec<u32>,
}

/// The FMI version a model description speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FmiVersion {
    #[default]
    V2,
    V3,
}

impl FmiVersion {
    pub fn name(self) -> &'static str {
        match self {
            FmiVersion::V2 => "FMI 2.0",
            FmiVersion::V3 => "FMI 3.0",
        }
    }
}

/// An enumeration type of TypeDefinitions.
#[derive(Debug, Clone)]
pub struct EnumerationType {
    pub name: String,
    pub items: Vec<(String, i64)>,
}

/// The CoSimulation element's capability flags that change how the master must drive the FMU.
#[derive(Debug, Clone, Default)]
pub struct Capabilities {
    pub can_handle_variable_step: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub needs_execution_tool: bool,
    pub can_get_and_set_state: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    /// FMI 3.0 Co-Simulation: the FMU's own fixed step, which FMPy samples at by default.
    pub fixed_internal_step_size: Option<f64>,
    /// FMI 3.0 Co-Simulation: can be run with Event Mode (the importer handles its events).
    pub has_event_mode: bool,
}

/// The interface an instance is driven through (FMI 3.0 adds Scheduled Execution).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
    ScheduledExecution,
}

impl Interface {
    /// As the standard writes it.
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "CoSimulation",
            Interface::ModelExchange => "ModelExchange",
            Interface::ScheduledExecution => "ScheduledExecution",
        }
    }
}

/// One of the `<CoSimulation>` / `<ModelExchange>` elements.
#[derive(Debug, Clone)]
pub struct InterfaceInfo {
    pub model_identifier: String,
    pub capabilities: Capabilities,
}

/// What cosim reads of an FMI 2.0 modelDescription.xml, narrowed to one interface.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub fmi_version: FmiVersion,
    pub model_name: String,
    pub model_identifier: String,
    pub guid: String,
    pub generation_tool: String,
    pub description: String,
    /// The interface the fields `model_identifier` and `capabilities` describe (see `select`).
    pub interface: Interface,
    pub co_simulation: Option<InterfaceInfo>,
    pub model_exchange: Option<InterfaceInfo>,
    /// FMI 3.0 only.
    pub scheduled_execution: Option<InterfaceInfo>,
    pub capabilities: Capabilities,
    pub number_of_event_indicators: usize,
    /// Model Exchange: (state, derivative) variable indices in the order of the state vector.
    pub states: Vec<(usize, usize)>,
    pub variables: Vec<ScalarVariable>,
    pub enumerations: Vec<EnumerationType>,
    pub units: Vec<Unit>,
    /// (output variable index, the input variable indices it depends on).
    pub outputs: Vec<(usize, Vec<usize>)>,
    pub default_experiment: DefaultExperiment,
    /// The standard's rules the description breaks whose meaning is clear (warnings; `--strict`:
    /// errors).
    pub violations: Vec<Violation>,
    /// FMI 3.0 variables cosim reads but does not exchange yet: (name, what it is). Naming one
    /// (connection, `--set`, `--record`) is refused with this reason; loading warns once.
    pub not_exchanged: Vec<(String, String)>,
    /// FMI 3.0 clocks (not values on the bus: cosim activates the time-based input ones).
    pub clocks: Vec<Clock>,
    /// FMI 3.0 array elements (variables of their own, named `name[i,j]`).
    pub array_elements: Vec<ArrayElement>,
    /// FMI 3.0: the structural parameters that size arrays, with the size they were read at (the
    /// value the model description was read for (`parse_sized`), else their start value; none:
    /// the arrays it sizes are not exchanged).
    pub array_sizes: Vec<(String, Option<u64>)>,
}

/// `<DefaultExperiment>`: what the exporter suggests, each attribute where given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DefaultExperiment {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub tolerance: Option<f64>,
}

fn elements<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |n| n.is_element() && n.tag_name().name() == name)
}

fn element<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> Option<Node<'a, 'i>> {
    elements(node, name).next()
}

fn flag(node: Node, name: &str) -> Result<bool> {
    match node.attribute(name) {
        None | Some("false") | Some("0") => Ok(false),
        Some("true") | Some("1") => Ok(true),
        Some(other) => bail!(
            "<{}> attribute {name}=\"{other}\" is not a Boolean",
            node.tag_name().name()
        ),
    }
}

fn number<T: std::str::FromStr>(node: Node, name: &str, what: &str) -> Result<Option<T>> {
    node.attribute(name)
        .map(|v| {
            v.trim()
                .parse::<T>()
                .ok()
                .with_context(|| format!("{what}: attribute {name}=\"{v}\" is not a valid number"))
        })
        .transpose()
}

fn parse_unit(u: Node) -> Result<Unit> {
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

fn parse_enumeration(t: Node, name: &str) -> Result<EnumerationType> {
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

impl ModelDescription {
    /// Read `modelDescription.xml`: refused where its meaning is unclear, rule violations kept in `violations`.
    pub fn parse(xml: &str) -> Result<ModelDescription> {
        ModelDescription::parse_sized(xml, &std::collections::HashMap::new())
    }

    /// As [`parse`](Self::parse), with FMI 3.0 arrays sized by the structural parameters named in
    /// `sizes` at those values instead of their start values (cosim sets them in Configuration
    /// Mode); an array so resized has no start values (the description's are for its old size).
    pub fn parse_sized(
        xml: &str,
        sizes: &std::collections::HashMap<String, u64>,
    ) -> Result<ModelDescription> {
        let doc = roxmltree::Document::parse(xml)
            .context("modelDescription.xml is not well-formed XML")?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            bail!(
                "modelDescription.xml: root element is <{}>, not <fmiModelDescription>",
                root.tag_name().name()
            );
        }
        match root.attribute("fmiVersion").map(str::trim) {
            Some("2.0") => {}
            Some(v) if v.starts_with("3.") => return fmi3::parse(root, sizes),
            other => bail!(
                "cosim reads FMI 2.0 and 3.0; this FMU says fmiVersion=\"{}\"",
                other.unwrap_or("")
            ),
        }
        let (co_simulation, model_exchange) = interfaces(root)?;
        let Some((interface, chosen)) = default_interface(&co_simulation, &model_exchange, &None)
        else {
            bail!(
                "the FMU has neither a <CoSimulation> nor a <ModelExchange> element: it offers no FMI 2.0 interface"
            );
        };
        let number_of_event_indicators =
            number(root, "numberOfEventIndicators", "<fmiModelDescription>")?.unwrap_or(0);
        let guid = root
            .attribute("guid")
            .context("<fmiModelDescription> has no guid attribute")?
            .to_string();
        let units = parse_units(element(root, "UnitDefinitions"))?;
        let mut enumerations = Vec::new();
        let mut type_units: Vec<(String, String)> = Vec::new();
        for t in element(root, "TypeDefinitions")
            .into_iter()
            .flat_map(|d| elements(d, "SimpleType"))
        {
            let name = t
                .attribute("name")
                .context("TypeDefinitions: a <SimpleType> has no name")?;
            if let Some(e) = element(t, "Enumeration") {
                enumerations.push(parse_enumeration(e, name)?);
            }
            if let Some(unit) = element(t, "Real").and_then(|r| r.attribute("unit")) {
                type_units.push((name.to_string(), unit.to_string()));
            }
        }
        let variables = parse_variables(root, &enumerations, &type_units)?;
        let (outputs, unlisted_outputs) = parse_outputs(root, &variables)?;
        let states = parse_states(root, &variables)?;
        let default_experiment = parse_default_experiment(root)?;
        let md = ModelDescription {
            fmi_version: FmiVersion::V2,
            model_name: root.attribute("modelName").unwrap_or("").to_string(),
            model_identifier: chosen.model_identifier,
            guid,
            generation_tool: root.attribute("generationTool").unwrap_or("").to_string(),
            description: root.attribute("description").unwrap_or("").to_string(),
            interface,
            co_simulation,
            model_exchange,
            scheduled_execution: None,
            capabilities: chosen.capabilities,
            number_of_event_indicators,
            states,
            variables,
            enumerations,
            units,
            outputs,
            default_experiment,
            violations: Vec::new(),
            not_exchanged: Vec::new(),
            clocks: Vec::new(),
            array_elements: Vec::new(),
            array_sizes: Vec::new(),
        };
        md.with_rules_checked(&unlisted_outputs)
    }

    /// The standard's rules checked (`unlisted_outputs`: outputs ModelStructure leaves out): the
    /// clear violations kept in `violations`, refused where one leaves no sound reading.
    fn with_rules_checked(mut self, unlisted_outputs: &[usize]) -> Result<ModelDescription> {
        let (clear, unclear): (Vec<_>, Vec<_>) = rules::check(&self, unlisted_outputs)
            .into_iter()
            .partition(|v| v.clear);
        if !unclear.is_empty() {
            let list: Vec<String> = unclear.iter().map(|v| v.to_string()).collect();
            bail!(
                "the model description breaks {} rules and cannot be read soundly:\n  {}",
                self.fmi_version.name(),
                list.join("\n  ")
            );
        }
        self.violations = clear;
        Ok(self)
    }

    /// Drive the FMU through `interface`: its model identifier (the binary's name) and flags.
    pub fn select(&mut self, interface: Interface) -> Result<()> {
        let info = match interface {
            Interface::CoSimulation => &self.co_simulation,
            Interface::ModelExchange => &self.model_exchange,
            Interface::ScheduledExecution => &self.scheduled_execution,
        };
        let Some(info) = info.clone() else {
            bail!(
                "{} has no <{}> element: it offers {} only",
                self.model_identifier,
                interface.name(),
                self.interface.name()
            );
        };
        self.interface = interface;
        self.model_identifier = info.model_identifier;
        self.capabilities = info.capabilities;
        Ok(())
    }

    /// The clocked variables set aside as not exchanged, with `why` (an interface that cannot
    /// activate clocks: FMI 3.0 Co-Simulation of an FMU without Event Mode); indices re-counted.
    pub fn set_clocked_aside(&mut self, why: &str) {
        if self.variables.iter().all(|v| v.clocks.is_empty()) {
            return;
        }
        let mut new_index = Vec::with_capacity(self.variables.len());
        let mut kept = Vec::new();
        for v in std::mem::take(&mut self.variables) {
            if v.clocks.is_empty() {
                new_index.push(Some(kept.len()));
                kept.push(v);
            } else {
                new_index.push(None);
                self.not_exchanged
                    .push((v.name.clone(), format!("clocked; {why}")));
            }
        }
        for v in &mut kept {
            v.derivative = v.derivative.and_then(|d| new_index[d]);
        }
        self.variables = kept;
        self.outputs = std::mem::take(&mut self.outputs)
            .into_iter()
            .filter_map(|(o, deps)| {
                let deps = deps.into_iter().filter_map(|d| new_index[d]).collect();
                Some((new_index[o]?, deps))
            })
            .collect();
        self.states = std::mem::take(&mut self.states)
            .into_iter()
            .filter_map(|(x, dx)| Some((new_index[x]?, new_index[dx]?)))
            .collect();
    }

    /// The index of the variable named `name` in `variables`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Does any output depend directly on the input with this index?
    pub fn has_feedthrough_from(&self, input: usize) -> bool {
        self.outputs.iter().any(|(_, deps)| deps.contains(&input))
    }

    /// The inputs output `output` (a variable index) depends on; none when it is not an output.
    pub fn dependencies_of(&self, output: usize) -> &[usize] {
        self.outputs
            .iter()
            .find(|(o, _)| *o == output)
            .map_or(&[], |(_, d)| d.as_slice())
    }

    /// Why `instance.name` cannot be used: a variable cosim reads but does not exchange (with the
    /// reason), or no variable at all (with the ones there are).
    pub fn unknown_variable(&self, instance: &str, name: &str) -> anyhow::Error {
        if let Some(c) = self.clocks.iter().find(|c| c.name == name) {
            return anyhow::anyhow!(
                "`{instance}.{name}` ({}) is a clock ({}), not a value: cosim activates input clocks at their ticks",
                self.model_identifier,
                c.timing.describe()
            );
        }
        if let Some((_, why)) = self.not_exchanged.iter().find(|(n, _)| n == name) {
            return anyhow::anyhow!(
                "`{instance}.{name}` ({}) is {why}: it cannot be connected, set or recorded",
                self.model_identifier
            );
        }
        if let Some((array, _)) = name.split_once('[') {
            let elements: Vec<&str> = self
                .variables
                .iter()
                .map(|v| v.name.as_str())
                .filter(|n| n.strip_prefix(array).is_some_and(|r| r.starts_with('[')))
                .collect();
            if !elements.is_empty() {
                let sizes: Vec<String> = self
                    .array_sizes
                    .iter()
                    .filter_map(|(n, v)| Some(format!("{n} = {}", (*v)?)))
                    .collect();
                let sized = if sizes.is_empty() {
                    String::new()
                } else {
                    format!("; arrays sized by {}", sizes.join(", "))
                };
                return anyhow::anyhow!(
                    "`{instance}.{name}` ({}) is no element of the array {array}, which has {}{sized}",
                    self.model_identifier,
                    elements.join(", ")
                );
            }
        }
        let mut known: Vec<&str> = self.variables.iter().map(|v| v.name.as_str()).collect();
        known.sort_unstable();
        anyhow::anyhow!(
            "unknown variable `{instance}.{name}` ({} has: {})",
            self.model_identifier,
            known.join(", ")
        )
    }

    /// A declared enumeration type by name.
    pub fn enumeration(&self, name: &str) -> Option<&EnumerationType> {
        self.enumerations.iter().find(|e| e.name == name)
    }

    /// A declared unit by name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.units.iter().find(|u| u.name == name)
    }
}

fn parse_variables(
    root: Node,
    enumerations: &[EnumerationType],
    type_units: &[(String, String)],
) -> Result<Vec<ScalarVariable>> {
    let mut variables: Vec<ScalarVariable> = Vec::new();
    let mut names = std::collections::HashSet::new();
    let list = element(root, "ModelVariables");
    for (i, sv) in list
        .into_iter()
        .flat_map(|l| elements(l, "ScalarVariable"))
        .enumerate()
    {
        let name = sv
            .attribute("name")
            .with_context(|| format!("ScalarVariable number {} has no name", i + 1))?
            .to_string();
        let what = format!("variable {name}");
        let value_reference = number::<u32>(sv, "valueReference", &what)?
            .with_context(|| format!("{what} has no valueReference attribute"))?;
        let typed = sv
            .children()
            .find(|n| n.is_element() && VarType::parse(n.tag_name().name()).is_some())
            .with_context(|| {
                let found: Vec<String> = sv
                    .children()
                    .filter(|n| n.is_element())
                    .map(|n| format!("<{}>", n.tag_name().name()))
                    .collect();
                format!(
                    "{what} has no type element (Real, Integer, Boolean, String, Enumeration){}",
                    if found.is_empty() {
                        String::new()
                    } else {
                        format!("; found {}", found.join(", "))
                    }
                )
            })?;
        let var_type = VarType::parse(typed.tag_name().name()).expect("filtered above");
        let causality = match sv.attribute("causality").unwrap_or("local") {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            other => bail!("{what}: causality=\"{other}\" is not an FMI 2.0 causality"),
        };
        let variability = match sv.attribute("variability") {
            Some("constant") => Variability::Constant,
            Some("fixed") => Variability::Fixed,
            Some("tunable") => Variability::Tunable,
            Some("discrete") => Variability::Discrete,
            Some("continuous") => Variability::Continuous,
            // The standard's default is continuous, which only Real may be.
            None if var_type == VarType::Real => Variability::Continuous,
            None => Variability::Discrete,
            Some(other) => bail!("{what}: variability=\"{other}\" is not an FMI 2.0 variability"),
        };
        let declared_type = typed.attribute("declaredType").map(str::to_string);
        if var_type == VarType::Enumeration {
            let t = declared_type
                .as_deref()
                .with_context(|| format!("{what}: <Enumeration> has no declaredType"))?;
            if !enumerations.iter().any(|e| e.name == t) {
                bail!("{what}: declaredType=\"{t}\" is not an enumeration in TypeDefinitions");
            }
        }
        let unit = typed.attribute("unit").map(str::to_string).or_else(|| {
            declared_type.as_ref().and_then(|t| {
                type_units
                    .iter()
                    .find(|(n, _)| n == t)
                    .map(|(_, u)| u.clone())
            })
        });
        if !names.insert(name.clone()) {
            bail!("two variables are named {name}");
        }
        variables.push(ScalarVariable {
            name,
            value_reference,
            var_type,
            causality,
            variability,
            initial: sv.attribute("initial").map(str::to_string),
            start: typed.attribute("start").map(str::to_string),
            unit,
            declared_type,
            description: sv.attribute("description").map(str::to_string),
            derivative: number::<usize>(typed, "derivative", &what)?
                .map(|d| {
                    d.checked_sub(1)
                        .with_context(|| format!("{what}: derivative=\"0\" names no variable"))
                })
                .transpose()?,
            nominal: number(typed, "nominal", &what)?,
            fmi3_type: None,
            clocks: Vec::new(),
        });
    }
    for v in &variables {
        if let Some(d) = v.derivative
            && d >= variables.len()
        {
            bail!(
                "variable {}: derivative=\"{}\" names no variable (there are {})",
                v.name,
                d + 1,
                variables.len()
            );
        }
    }
    Ok(variables)
}

/// The `<CoSimulation>` and `<ModelExchange>` elements (the same in FMI 2.0 and 3.0).
fn interfaces(root: Node) -> Result<(Option<InterfaceInfo>, Option<InterfaceInfo>)> {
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
fn default_interface(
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
fn parse_default_experiment(root: Node) -> Result<DefaultExperiment> {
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
fn interface_info(node: Node, what: &str) -> Result<InterfaceInfo> {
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
    };
    Ok(InterfaceInfo {
        model_identifier,
        capabilities,
    })
}

/// The 0-based variable index an `<Unknown index="...">` of ModelStructure/`list` names, and the
/// attribute as written.
fn unknown_index<'a>(
    u: Node<'a, '_>,
    list: &str,
    variables: &[ScalarVariable],
) -> Result<(usize, &'a str)> {
    let raw = u.attribute("index").unwrap_or("");
    let index = raw
        .trim()
        .parse::<usize>()
        .ok()
        .filter(|&i| i >= 1 && i <= variables.len())
        .with_context(|| {
            format!(
                "ModelStructure/{list}: <Unknown index=\"{raw}\"> names no variable (there are {})",
                variables.len()
            )
        })?;
    Ok((index - 1, raw))
}

/// The continuous states, from ModelStructure/Derivatives (their order is the state vector's).
fn parse_states(root: Node, variables: &[ScalarVariable]) -> Result<Vec<(usize, usize)>> {
    let list = element(root, "ModelStructure").and_then(|s| element(s, "Derivatives"));
    let mut states = Vec::new();
    for u in list.into_iter().flat_map(|l| elements(l, "Unknown")) {
        let (index, raw) = unknown_index(u, "Derivatives", variables)?;
        let v = &variables[index];
        let state = v.derivative.with_context(|| {
            format!(
                "ModelStructure/Derivatives: <Unknown index=\"{raw}\"> names {}, which has no derivative attribute",
                v.name
            )
        })?;
        states.push((state, index));
    }
    Ok(states)
}

/// (output variable index, the input variable indices it depends on), per output.
type Outputs = Vec<(usize, Vec<usize>)>;

/// ModelStructure/Outputs with their dependencies, and the outputs it leaves out (added as
/// depending on every input, the safe reading).
fn parse_outputs(root: Node, variables: &[ScalarVariable]) -> Result<(Outputs, Vec<usize>)> {
    let inputs: Vec<usize> = (0..variables.len())
        .filter(|&i| variables[i].causality == Causality::Input)
        .collect();
    let structure = element(root, "ModelStructure");
    let Some(list) = structure.and_then(|s| element(s, "Outputs")) else {
        // No ModelStructure outputs: every output may depend on every input.
        let all = variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(i, _)| (i, inputs.clone()))
            .collect();
        return Ok((all, Vec::new()));
    };
    let mut outputs = Vec::new();
    for u in elements(list, "Unknown") {
        let (index, raw) = unknown_index(u, "Outputs", variables)?;
        let v = &variables[index];
        if v.causality != Causality::Output {
            bail!(
                "ModelStructure/Outputs: <Unknown index=\"{raw}\"> names {}, which is {}, not an output",
                v.name,
                v.causality.name()
            );
        }
        let deps = match u.attribute("dependencies") {
            None => inputs.clone(),
            Some(list) => {
                let mut deps = Vec::new();
                for d in list.split_whitespace() {
                    let i = d
                        .parse::<usize>()
                        .ok()
                        .filter(|&d| d >= 1 && d <= variables.len())
                        .with_context(|| {
                            format!(
                                "ModelStructure/Outputs: output {} has dependencies=\"{list}\", and `{d}` names no variable",
                                v.name
                            )
                        })?
                        - 1;
                    // States and other unknowns are not inputs: they do not order the exchange.
                    if variables[i].causality == Causality::Input {
                        deps.push(i);
                    }
                }
                deps
            }
        };
        outputs.push((index, deps));
    }
    // Outputs the list forgot still exist; they may depend on anything.
    let mut unlisted = Vec::new();
    for (i, v) in variables.iter().enumerate() {
        if v.causality == Causality::Output && !outputs.iter().any(|(o, _)| *o == i) {
            outputs.push((i, inputs.clone()));
            unlisted.push(i);
        }
    }
    Ok((outputs, unlisted))
}

mod fmi3;
mod rules;
pub use fmi3::{ArrayElement, Clock, ClockTiming, Fmi3Type, array_shape};
pub use rules::Violation;

#[cfg(test)]
mod tests;
