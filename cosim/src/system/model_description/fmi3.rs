//! FMI 3.0 model descriptions, read into the same [`ModelDescription`] as FMI 2.0's so that the
//! system, the wiring and the observers need no version branches: every FMI 3.0 variable type is
//! read, and each scalar one travels in the bus class that holds it losslessly (Float32 and Float64
//! as Real; Int8 to Int64 and UInt8 to UInt64 as Integer, which is 64-bit signed (a UInt64 value
//! above 2^63 - 1 is refused by name when read or set); Enumeration; Boolean; String; Binary as
//! hexadecimal text), clocked ones with the clocks they tick with; arrays element by element;
//! clocks are listed apart (`clocks`). Arrays sized by structural parameters take the sizes
//! `parse` is given for them, else their start values. What cosim does not exchange (arrays whose
//! size has no value) is listed in `not_exchanged` with the reason, never dropped in silence.
//! Value references are unique across all types in FMI 3.0 and are checked to be.

use super::rules;
use super::types::{
    ArrayElement, Causality, Clock, EnumerationType, Fmi3Type, FmiVersion, ModelDescription,
    ScalarVariable, VarType, Variability,
};
use super::xml::{
    default_interface, element, elements, interface_info, interfaces, number,
    parse_default_experiment, parse_enumeration, parse_units,
};
use anyhow::{Context, Result, bail};
use roxmltree::Node;
use std::collections::{HashMap, HashSet};

/// What a declared type (TypeDefinitions) gives its variables.
#[derive(Default, Clone)]
struct Declared {
    unit: Option<String>,
    nominal: Option<f64>,
}

/// One ModelVariables element before it is split into exchanged and not exchanged.
struct Read<'a, 'i> {
    node: Node<'a, 'i>,
    name: String,
    value_reference: u32,
    ty: Fmi3Type,
}

pub(super) fn parse(root: Node, sizes: &HashMap<String, u64>) -> Result<ModelDescription> {
    let (co_simulation, model_exchange) = interfaces(root)?;
    let scheduled_execution = element(root, "ScheduledExecution")
        .map(|n| interface_info(n, "<ScheduledExecution>"))
        .transpose()?;
    let Some((interface, chosen)) =
        default_interface(&co_simulation, &model_exchange, &scheduled_execution)
    else {
        bail!(
            "the FMU has no <CoSimulation>, <ModelExchange> or <ScheduledExecution> element: it offers no interface cosim runs"
        );
    };
    let token = root
        .attribute("instantiationToken")
        .context("<fmiModelDescription> has no instantiationToken attribute")?
        .to_string();
    let units = parse_units(element(root, "UnitDefinitions"))?;
    let (enumerations, declared) = parse_type_definitions(root)?;
    let read = read_variables(root)?;
    let by_vr: HashMap<u32, usize> = read
        .iter()
        .enumerate()
        .map(|(i, r)| (r.value_reference, i))
        .collect();
    let clocks: Vec<Clock> = read
        .iter()
        .filter(|r| r.ty == Fmi3Type::Clock)
        .map(|r| clock::clock(r.node, &r.name, r.value_reference))
        .collect::<Result<_>>()?;
    let mut variables: Vec<ScalarVariable> = Vec::new();
    let mut not_exchanged = Vec::new();
    let mut array_elements = Vec::new();
    // Array elements get value references of their own past every real one.
    let mut next_vr = read
        .iter()
        .map(|r| r.value_reference)
        .max()
        .map_or(0, |m| m as u64 + 1);
    // Index in `read` -> indices in `variables` (one, or an array's elements).
    let mut exchanged: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, r) in read.iter().enumerate() {
        let aliases: Vec<Node> = elements(r.node, "Alias").collect();
        if r.ty == Fmi3Type::Clock {
            continue;
        }
        let types = (&enumerations[..], &declared, &clocks[..]);
        match scalar(r, (&read, &by_vr), types, sizes)? {
            Ok((v, Some((dims, resized)))) => {
                // Each element takes a value reference of its own: an array past what is left
                // is refused before any is made.
                let len = dims
                    .iter()
                    .try_fold(1u64, |a, &d| a.checked_mul(d))
                    .filter(|&len| next_vr + len <= u64::from(u32::MAX) + 1)
                    .with_context(|| {
                        format!(
                            "variable {}: an array of dimensions {dims:?} has more elements than value references are left (2^32 in all)",
                            r.name
                        )
                    })?;
                let starts: Vec<String> = match &v.start {
                    _ if resized => Vec::new(),
                    // One <Start value> per element: a String may hold spaces.
                    Some(_) if matches!(r.ty, Fmi3Type::String | Fmi3Type::Binary) => {
                        elements(r.node, "Start")
                            .filter_map(|s| s.attribute("value"))
                            .map(str::to_string)
                            .collect()
                    }
                    Some(s) => s.split_whitespace().map(str::to_string).collect(),
                    None => Vec::new(),
                };
                let mut indices = Vec::new();
                for flat in 0..len {
                    // In range: `len` was checked against the value references left.
                    let vr = next_vr as u32;
                    next_vr += 1;
                    indices.push(variables.len());
                    array_elements.push(ArrayElement {
                        value_reference: vr,
                        array: r.value_reference,
                        index: flat as usize,
                        len: len as usize,
                    });
                    variables.push(ScalarVariable {
                        name: element_name(&r.name, &dims, flat),
                        value_reference: vr,
                        start: starts.get(flat as usize).cloned(),
                        // Paired element by element with the state array's once all are read.
                        ..v.clone()
                    });
                }
                exchanged.insert(i, indices);
                for a in &aliases {
                    let alias = a.attribute("name").unwrap_or("");
                    not_exchanged.push((
                        alias.to_string(),
                        format!("an alias of the array {}", r.name),
                    ));
                }
            }
            Ok((v, None)) => {
                exchanged.insert(i, vec![variables.len()]);
                // An <Alias> is the same value under another name (its displayUnit changes how
                // a tool shows it, not the value), as FMI 2.0's aliases are.
                let named: Vec<ScalarVariable> = aliases
                    .iter()
                    .map(|a| alias_of(&v, a))
                    .collect::<Result<_>>()?;
                variables.push(v);
                variables.extend(named);
            }
            Err(why) => {
                for a in &aliases {
                    let alias = a.attribute("name").unwrap_or("");
                    not_exchanged
                        .push((alias.to_string(), format!("an alias of {}, {why}", r.name)));
                }
                not_exchanged.push((r.name.clone(), why));
            }
        }
    }
    // `derivative` was read as an index into `read`: the state's index in `variables`, or none
    // where the state is not exchanged (the derivative's own entry says it had one).
    let read_derivative: Vec<Option<usize>> = variables.iter().map(|v| v.derivative).collect();
    for v in &mut variables {
        v.derivative = v
            .derivative
            .and_then(|r| exchanged.get(&r).filter(|x| x.len() == 1).map(|x| x[0]));
    }
    let mut names = HashSet::new();
    for n in variables
        .iter()
        .map(|v| &v.name)
        .chain(not_exchanged.iter().map(|(n, _)| n))
    {
        if !names.insert(n) {
            bail!("two variables (or aliases) are named {n}");
        }
    }
    let indices_of_vr = |vr: u32| -> Vec<usize> {
        by_vr
            .get(&vr)
            .and_then(|i| exchanged.get(i))
            .cloned()
            .unwrap_or_default()
    };
    let structure = element(root, "ModelStructure");
    let (outputs, unlisted_outputs) = parse_outputs(structure, &variables, &by_vr, &indices_of_vr)?;
    let mut states = Vec::new();
    let mut state_dependencies = Vec::new();
    for u in structure
        .into_iter()
        .flat_map(|s| elements(s, "ContinuousStateDerivative"))
    {
        let vr = structure_vr(u, "ContinuousStateDerivative", &by_vr)?;
        let derivatives = indices_of_vr(vr);
        if let Some(&d) = derivatives.first()
            && read_derivative[d].is_none()
        {
            bail!(
                "ModelStructure/ContinuousStateDerivative valueReference=\"{vr}\" names {}, which has no derivative attribute",
                variables[d].name
            );
        }
        if let [d] = derivatives[..] {
            if let Some(state) = variables[d].derivative {
                states.push((state, d));
                // A hint for the Jacobian's sparsity: unknown where it names no variable.
                state_dependencies.push(u.attribute("dependencies").and_then(|list| {
                    let mut deps = Vec::new();
                    for vr in list.split_whitespace() {
                        let vr = vr.parse::<u32>().ok()?;
                        by_vr.get(&vr)?;
                        deps.extend(indices_of_vr(vr));
                    }
                    Some(deps)
                }));
            }
            continue;
        }
        // An array of derivatives: element by element with the state array of the same shape
        // (the FMU counts its states itself, fmi3GetNumberOfContinuousStates, and is asked).
        let Some(&first) = derivatives.first() else {
            continue;
        };
        let array_states = read_derivative[first]
            .and_then(|r| exchanged.get(&r))
            .filter(|xs| xs.len() == derivatives.len());
        if let Some(xs) = array_states.cloned() {
            for (&x, &d) in xs.iter().zip(&derivatives) {
                variables[d].derivative = Some(x);
                states.push((x, d));
                state_dependencies.push(None);
            }
        }
    }
    let number_of_event_indicators = structure
        .into_iter()
        .flat_map(|s| elements(s, "EventIndicator"))
        .count();
    let md = ModelDescription {
        fmi_version: FmiVersion::V3,
        model_name: root.attribute("modelName").unwrap_or("").to_string(),
        model_identifier: chosen.model_identifier,
        guid: token,
        generation_tool: root.attribute("generationTool").unwrap_or("").to_string(),
        description: root.attribute("description").unwrap_or("").to_string(),
        interface,
        co_simulation,
        model_exchange,
        scheduled_execution,
        capabilities: chosen.capabilities,
        number_of_event_indicators,
        states,
        state_dependencies,
        variables,
        enumerations,
        units,
        outputs,
        default_experiment: parse_default_experiment(root)?,
        violations: Vec::new(),
        not_exchanged,
        clocks,
        array_elements,
        array_sizes: array_sizes((&read, &by_vr), sizes)?,
    };
    rules::checked(md, &unlisted_outputs)
}

/// Enumeration types, and the unit and nominal of each Float32Type/Float64Type.
fn parse_type_definitions(root: Node) -> Result<(Vec<EnumerationType>, HashMap<String, Declared>)> {
    let mut enumerations = Vec::new();
    let mut declared = HashMap::new();
    for t in element(root, "TypeDefinitions")
        .into_iter()
        .flat_map(|d| d.children().filter(|n| n.is_element()))
    {
        let tag = t.tag_name().name();
        let name = t
            .attribute("name")
            .with_context(|| format!("TypeDefinitions: a <{tag}> has no name"))?;
        match tag {
            "EnumerationType" => enumerations.push(parse_enumeration(t, name)?),
            "Float32Type" | "Float64Type" => {
                let what = format!("type {name}");
                declared.insert(
                    name.to_string(),
                    Declared {
                        unit: t.attribute("unit").map(str::to_string),
                        nominal: number(t, "nominal", &what)?,
                    },
                );
            }
            _ => {}
        }
    }
    Ok((enumerations, declared))
}

fn read_variables<'a, 'i>(root: Node<'a, 'i>) -> Result<Vec<Read<'a, 'i>>> {
    let mut read = Vec::new();
    let (mut names, mut vrs) = (HashSet::new(), HashMap::new());
    for (i, node) in element(root, "ModelVariables")
        .into_iter()
        .flat_map(|l| l.children().filter(|n| n.is_element()))
        .enumerate()
    {
        let tag = node.tag_name().name();
        let name = node
            .attribute("name")
            .with_context(|| format!("variable number {} (<{tag}>) has no name", i + 1))?
            .to_string();
        let what = format!("variable {name}");
        let ty = Fmi3Type::parse(tag).with_context(|| {
            format!("{what}: <{tag}> is not an FMI 3.0 variable type (Float64, Int32, Boolean, String, Binary, Enumeration, Clock, ...)")
        })?;
        let value_reference = number::<u32>(node, "valueReference", &what)?
            .with_context(|| format!("{what} has no valueReference attribute"))?;
        if !names.insert(name.clone()) {
            bail!("two variables are named {name}");
        }
        if let Some(other) = vrs.insert(value_reference, name.clone()) {
            bail!(
                "{what}: valueReference=\"{value_reference}\" is also {other}'s (FMI 3.0 value references are unique)"
            );
        }
        read.push(Read {
            node,
            name,
            value_reference,
            ty,
        });
    }
    Ok(read)
}

/// A variable cosim exchanges (with an array's dimensions, and whether a structural parameter
/// resized it), or why it does not (yet).
type Reading = std::result::Result<(ScalarVariable, Option<(Vec<u64>, bool)>), String>;

/// Every variable read, and the index of each value reference among them.
type Variables<'r, 'a, 'i> = (&'r [Read<'a, 'i>], &'r HashMap<u32, usize>);

fn scalar(
    r: &Read,
    (read, by_vr): Variables,
    (enumerations, declared, clocks): (&[EnumerationType], &HashMap<String, Declared>, &[Clock]),
    sizes: &HashMap<String, u64>,
) -> Result<Reading> {
    let node = r.node;
    let what = format!("variable {}", r.name);
    let causality = match node.attribute("causality").unwrap_or("local") {
        "parameter" => Causality::Parameter,
        "calculatedParameter" => Causality::CalculatedParameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        "independent" => Causality::Independent,
        "structuralParameter" => Causality::StructuralParameter,
        other => bail!("{what}: causality=\"{other}\" is not an FMI 3.0 causality"),
    };
    let stated_variability = match node.attribute("variability") {
        Some("constant") => Variability::Constant,
        Some("fixed") => Variability::Fixed,
        Some("tunable") => Variability::Tunable,
        Some("discrete") => Variability::Discrete,
        Some("continuous") => Variability::Continuous,
        // The standard's defaults (2.4.7.4): parameters fixed, other floats continuous.
        None if matches!(
            causality,
            Causality::Parameter | Causality::CalculatedParameter | Causality::StructuralParameter
        ) =>
        {
            Variability::Fixed
        }
        None if r.ty.is_float() => Variability::Continuous,
        None => Variability::Discrete,
        Some(other) => bail!("{what}: variability=\"{other}\" is not an FMI 3.0 variability"),
    };
    // Only floats may be continuous: any other type so stated is read as discrete.
    let variability = match stated_variability {
        Variability::Continuous if !r.ty.is_float() => Variability::Discrete,
        v => v,
    };
    let dimensions: Vec<Node> = elements(node, "Dimension").collect();
    let shape = if dimensions.is_empty() {
        None
    } else {
        let dims: Vec<std::result::Result<Size, String>> = dimensions
            .iter()
            .map(|d| dimension(d, (read, by_vr), sizes, &what))
            .collect::<Result<_>>()?;
        let described: Vec<String> = dims
            .iter()
            .map(|s| match s {
                Ok(n) => n.size.to_string(),
                Err(name) => name.clone(),
            })
            .collect();
        let fixed: Option<Vec<Size>> = dims.iter().map(|s| s.as_ref().ok().copied()).collect();
        match fixed {
            Some(dims) => {
                let resized = dims.iter().any(|d| d.resized);
                Some((dims.iter().map(|d| d.size).collect(), resized))
            }
            None => {
                let unsized_by: Vec<&str> = dims
                    .iter()
                    .filter_map(|d| d.as_ref().err().map(String::as_str))
                    .collect();
                return Ok(Err(format!(
                    "an array ({} [{}]) sized by a structural parameter without a value (give {} one: --set or a parameter binding)",
                    r.ty.name(),
                    described.join(", "),
                    unsized_by.join(", ")
                )));
            }
        }
    };
    let clocked_by = match node.attribute("clocks") {
        None => Vec::new(),
        Some(list) => list
            .split_whitespace()
            .map(|c| {
                c.parse::<u32>()
                    .ok()
                    .filter(|vr| clocks.iter().any(|k| k.value_reference == *vr))
                    .with_context(|| {
                        format!("{what}: clocks=\"{list}\": `{c}` is no Clock's valueReference")
                    })
            })
            .collect::<Result<_>>()?,
    };
    let Some(class) = r.ty.class() else {
        return Ok(Err(format!(
            "type {}; cosim does not exchange {} values yet",
            r.ty.name(),
            r.ty.name()
        )));
    };
    let declared_type = node.attribute("declaredType").map(str::to_string);
    let from_type = declared_type
        .as_ref()
        .and_then(|t| declared.get(t))
        .cloned()
        .unwrap_or_default();
    if class == VarType::Enumeration {
        let t = declared_type
            .as_deref()
            .with_context(|| format!("{what}: <Enumeration> has no declaredType"))?;
        if !enumerations.iter().any(|e| e.name == t) {
            bail!("{what}: declaredType=\"{t}\" is not an EnumerationType in TypeDefinitions");
        }
    }
    let start = match node.attribute("start") {
        Some(s) => Some(s.to_string()),
        None => element(node, "Start")
            .and_then(|s| s.attribute("value"))
            .map(str::to_string),
    };
    let derivative = match number::<u32>(node, "derivative", &what)? {
        None => None,
        Some(vr) => Some(*by_vr.get(&vr).with_context(|| {
            format!("{what}: derivative=\"{vr}\" is no variable's valueReference")
        })?),
    };
    Ok(Ok((
        ScalarVariable {
            name: r.name.clone(),
            value_reference: r.value_reference,
            var_type: class,
            causality,
            variability,
            stated_variability,
            initial: node.attribute("initial").map(str::to_string),
            start,
            unit: node
                .attribute("unit")
                .map(str::to_string)
                .or(from_type.unit),
            declared_type,
            description: node.attribute("description").map(str::to_string),
            // An index into `read` for now; `parse` makes it one into `variables`.
            derivative,
            nominal: number(node, "nominal", &what)?.or(from_type.nominal),
            fmi3_type: Some(r.ty),
            clocks: clocked_by,
        },
        shape,
    )))
}

fn alias_of(v: &ScalarVariable, a: &Node) -> Result<ScalarVariable> {
    let name = a
        .attribute("name")
        .with_context(|| format!("variable {}: an <Alias> has no name", v.name))?;
    Ok(ScalarVariable {
        name: name.to_string(),
        description: a.attribute("description").map(str::to_string),
        ..v.clone()
    })
}

/// A `<Dimension>`'s size, and whether it differs from the one its start values are for.
#[derive(Debug, Clone, Copy)]
struct Size {
    size: u64,
    resized: bool,
}

/// A `<Dimension>`'s size: fixed, or the value of the structural parameter that sets it (from
/// `sizes`, else its start value); `Err(name)` where that parameter has neither.
fn dimension(
    d: &Node,
    (read, by_vr): Variables,
    sizes: &HashMap<String, u64>,
    what: &str,
) -> Result<std::result::Result<Size, String>> {
    if let Some(size) = number::<u64>(*d, "start", what)? {
        return Ok(Ok(Size {
            size,
            resized: false,
        }));
    }
    let parameter = sizing_parameter(d, (read, by_vr), what)?;
    let start = number::<u64>(parameter.node, "start", what)?;
    Ok(match (sizes.get(&parameter.name), start) {
        (Some(&size), _) => Ok(Size {
            size,
            resized: start != Some(size),
        }),
        (None, Some(size)) => Ok(Size {
            size,
            resized: false,
        }),
        (None, None) => Err(parameter.name.clone()),
    })
}

/// The structural parameter a `<Dimension valueReference>` names.
fn sizing_parameter<'r, 'a, 'i>(
    d: &Node,
    (read, by_vr): Variables<'r, 'a, 'i>,
    what: &str,
) -> Result<&'r Read<'a, 'i>> {
    let vr = number::<u32>(*d, "valueReference", what)?
        .with_context(|| format!("{what}: a <Dimension> has neither start nor valueReference"))?;
    let i = by_vr.get(&vr).with_context(|| {
        format!("{what}: <Dimension valueReference=\"{vr}\"> names no variable")
    })?;
    Ok(&read[*i])
}

/// The structural parameters that size arrays, each once, at the size the arrays were read at.
fn array_sizes(
    (read, by_vr): Variables,
    sizes: &HashMap<String, u64>,
) -> Result<Vec<(String, Option<u64>)>> {
    let mut out: Vec<(String, Option<u64>)> = Vec::new();
    for r in read {
        let what = format!("variable {}", r.name);
        for d in elements(r.node, "Dimension").filter(|d| d.attribute("start").is_none()) {
            let parameter = sizing_parameter(&d, (read, by_vr), &what)?;
            if out.iter().any(|(n, _)| *n == parameter.name) {
                continue;
            }
            let size = dimension(&d, (read, by_vr), sizes, &what)?;
            out.push((parameter.name.clone(), size.ok().map(|s| s.size)));
        }
    }
    Ok(out)
}

/// `name[i,j]` (1-based, row-major, as FMI 3.0's structured names) of element `flat`.
fn element_name(name: &str, dims: &[u64], flat: u64) -> String {
    let mut rest = flat;
    let mut index = vec![0; dims.len()];
    for (k, d) in dims.iter().enumerate().rev() {
        index[k] = rest % d + 1;
        rest /= d;
    }
    let list: Vec<String> = index.iter().map(u64::to_string).collect();
    format!("{name}[{}]", list.join(","))
}

/// An array's name and shape (`2 x 3`) from its last element's name (`A[2,3]`, as
/// `element_name` writes it).
pub fn array_shape(last_element: &str) -> (&str, String) {
    let (array, indices) = last_element.split_once('[').unwrap_or((last_element, ""));
    (array, indices.trim_end_matches(']').replace(',', " x "))
}

fn structure_vr(u: Node, list: &str, by_vr: &HashMap<u32, usize>) -> Result<u32> {
    let raw = u.attribute("valueReference").unwrap_or("");
    raw.trim()
        .parse::<u32>()
        .ok()
        .filter(|vr| by_vr.contains_key(vr))
        .with_context(|| {
            format!("ModelStructure/{list}: valueReference=\"{raw}\" names no variable")
        })
}

/// ModelStructure Outputs with their dependencies (as variable indices of exchanged inputs), and
/// the outputs it leaves out, which depend on every input (the safe reading).
type Outputs = (Vec<(usize, Vec<usize>)>, Vec<usize>);
fn parse_outputs(
    structure: Option<Node>,
    variables: &[ScalarVariable],
    by_vr: &HashMap<u32, usize>,
    indices_of_vr: &dyn Fn(u32) -> Vec<usize>,
) -> Result<Outputs> {
    let inputs: Vec<usize> = (0..variables.len())
        .filter(|&i| variables[i].causality == Causality::Input)
        .collect();
    let mut outputs = Vec::new();
    for u in structure.into_iter().flat_map(|s| elements(s, "Output")) {
        let vr = structure_vr(u, "Output", by_vr)?;
        let deps = match u.attribute("dependencies") {
            None => inputs.clone(),
            Some(list) => {
                let mut deps = Vec::new();
                for d in list.split_whitespace() {
                    let dep = d
                        .parse::<u32>()
                        .ok()
                        .filter(|d| by_vr.contains_key(d))
                        .with_context(|| {
                            format!(
                                "ModelStructure/Output valueReference=\"{vr}\" has dependencies=\"{list}\", and `{d}` names no variable"
                            )
                        })?;
                    deps.extend(
                        indices_of_vr(dep)
                            .into_iter()
                            .filter(|&i| variables[i].causality == Causality::Input),
                    );
                }
                deps
            }
        };
        for index in indices_of_vr(vr) {
            let v = &variables[index];
            if v.causality != Causality::Output {
                bail!(
                    "ModelStructure/Output valueReference=\"{vr}\" names {}, which is {}, not an output",
                    v.name,
                    v.causality.name()
                );
            }
            outputs.push((index, deps.clone()));
        }
    }
    let mut unlisted = Vec::new();
    for (i, v) in variables.iter().enumerate() {
        if v.causality == Causality::Output && !outputs.iter().any(|(o, _)| *o == i) {
            outputs.push((i, inputs.clone()));
            unlisted.push(i);
        }
    }
    Ok((outputs, unlisted))
}

mod clock;

#[cfg(test)]
mod tests;
