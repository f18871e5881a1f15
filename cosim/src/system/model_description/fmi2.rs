//! FMI 2.0 model descriptions: ScalarVariables with their type elements, TypeDefinitions, and
//! ModelStructure (outputs with their dependencies, derivatives).

use super::rules;
use super::types::{
    Causality, EnumerationType, FmiVersion, ModelDescription, ScalarVariable, VarType, Variability,
};
use super::xml::{
    default_interface, element, elements, interfaces, number, parse_default_experiment,
    parse_enumeration, parse_units,
};
use anyhow::{Context, Result, bail};
use roxmltree::Node;

/// An FMI 2.0 `<fmiModelDescription>` (its version already checked).
pub(super) fn parse(root: Node) -> Result<ModelDescription> {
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
    let (states, state_dependencies) = parse_states(root, &variables)?;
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
        state_dependencies,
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
    rules::checked(md, &unlisted_outputs)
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
        let stated_variability = match sv.attribute("variability") {
            Some("constant") => Variability::Constant,
            Some("fixed") => Variability::Fixed,
            Some("tunable") => Variability::Tunable,
            Some("discrete") => Variability::Discrete,
            // The standard's default (2.2.7), whatever the type.
            Some("continuous") | None => Variability::Continuous,
            Some(other) => bail!("{what}: variability=\"{other}\" is not an FMI 2.0 variability"),
        };
        // Only Real may be continuous: any other type so stated (or defaulted) is read as discrete.
        let variability = match stated_variability {
            Variability::Continuous if var_type != VarType::Real => Variability::Discrete,
            v => v,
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
            stated_variability,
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

/// The continuous states, from ModelStructure/Derivatives (their order is the state vector's),
/// with what each derivative depends on (0-based variable indices; `None` where the attribute is
/// absent or names no variable: a sparsity pattern read leniently, as a hint).
type States = (Vec<(usize, usize)>, Vec<Option<Vec<usize>>>);

fn parse_states(root: Node, variables: &[ScalarVariable]) -> Result<States> {
    let list = element(root, "ModelStructure").and_then(|s| element(s, "Derivatives"));
    let mut states = Vec::new();
    let mut dependencies = Vec::new();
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
        dependencies.push(u.attribute("dependencies").and_then(|list| {
            list.split_whitespace()
                .map(|d| {
                    d.parse::<usize>()
                        .ok()
                        .filter(|&d| d >= 1 && d <= variables.len())
                        .map(|d| d - 1)
                })
                .collect::<Option<Vec<usize>>>()
        }));
    }
    Ok((states, dependencies))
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
