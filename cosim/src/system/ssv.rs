//! SSP 1.0 parameter sets (`.ssv`), parameter mappings (`.ssm`) and the common transformations
//! (`ssc:*Transformation`), with the XML helpers the SSD reader shares. Elements are matched by
//! local name, so any namespace prefix works. An element that would change the numbers and is not
//! implemented is refused by name; annotations and geometry are the only ones passed over.

use super::model_description::{Fmi3Type, parse_units};
use super::units::{Linear, Unit};
use super::{Transform, Value};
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

pub(super) fn required<'a>(node: Node<'a, '_>, attribute: &str, what: &str) -> Result<&'a str> {
    node.attribute(attribute)
        .with_context(|| format!("{what} has no `{attribute}` attribute"))
}

/// Elements that never change the numbers: annotations, geometry, graphics.
const PASSED_OVER: [&str; 7] = [
    "Annotations",
    "ElementGeometry",
    "ConnectorGeometry",
    "ConnectionGeometry",
    "SystemGeometry",
    "GraphicalElements",
    "MetaData",
];

/// Refuse any child element of `node` outside `allowed` (and the passed-over ones), by name.
pub(super) fn only_children(node: Node, allowed: &[&str], what: &str) -> Result<()> {
    for c in node.children().filter(|n| n.is_element()) {
        let name = c.tag_name().name();
        if !allowed.contains(&name) && !PASSED_OVER.contains(&name) {
            bail!("{what}: <{name}> is not supported by cosim (refused rather than ignored)");
        }
    }
    Ok(())
}

/// Refuse attributes (of no or the element's own namespace) outside `allowed`; attributes of
/// other namespaces (vendor extensions, xsi) are metadata.
pub(super) fn only_attributes(node: Node, allowed: &[&str], what: &str) -> Result<()> {
    let own = node.tag_name().namespace();
    for a in node.attributes() {
        let foreign = a.namespace().is_some() && a.namespace() != own;
        if !foreign && !allowed.contains(&a.name()) && !COMMON_ATTRIBUTES.contains(&a.name()) {
            bail!(
                "{what}: attribute {}=\"{}\" is not supported by cosim (refused rather than ignored)",
                a.name(),
                a.value()
            );
        }
    }
    Ok(())
}

/// ABaseElement and top-level metadata attributes, allowed everywhere.
const COMMON_ATTRIBUTES: [&str; 9] = [
    "id",
    "description",
    "author",
    "fileversion",
    "copyright",
    "license",
    "generationTool",
    "generationDateAndTime",
    "version",
];

fn real(text: &str, what: &str) -> Result<f64> {
    text.trim()
        .parse::<f64>()
        .ok()
        .with_context(|| format!("{what}: `{text}` is not a number"))
}

/// An integer of the parameter type `tag`, in its range (UInt64 only up to 2^63 - 1: cosim's
/// integers are 64-bit signed).
fn integer(text: &str, tag: &str, what: &str) -> Result<i64> {
    // SSP 1.0's Integer is 32 bits, as FMI 2.0's.
    let (min, max) = Fmi3Type::parse(tag)
        .and_then(Fmi3Type::integer_range)
        .unwrap_or((i32::MIN.into(), i32::MAX.into()));
    text.trim()
        .parse::<i128>()
        .ok()
        .filter(|v| (min..=max).contains(v))
        .and_then(|v| i64::try_from(v).ok())
        .with_context(|| format!("{what}: `{text}` is not an {tag} value ({min} to {max})"))
}

pub(super) fn boolean(text: &str, what: &str) -> Result<bool> {
    match text.trim() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        other => bail!("{what}: `{other}` is not a Boolean (true, false, 1, 0)"),
    }
}

fn map_entries<T>(
    node: Node,
    what: &str,
    parse: impl Fn(&str, &str) -> Result<T>,
) -> Result<Vec<(T, T)>> {
    only_children(node, &["MapEntry"], what)?;
    elements(node, "MapEntry")
        .map(|e| {
            Ok((
                parse(required(e, "source", what)?, what)?,
                parse(required(e, "target", what)?, what)?,
            ))
        })
        .collect()
}

/// The transformation element among `node`'s children, if any (at most one).
pub(super) fn transform(node: Node, what: &str) -> Result<Transform> {
    let mut found = Transform::None;
    let mut count = 0;
    for c in node.children().filter(|n| n.is_element()) {
        let t = match c.tag_name().name() {
            "LinearTransformation" => {
                only_attributes(c, &["factor", "offset"], what)?;
                let get = |a: &str, d: f64| -> Result<f64> {
                    c.attribute(a)
                        .map_or(Ok(d), |v| real(v, &format!("{what}: {a}")))
                };
                Transform::Linear(Linear {
                    factor: get("factor", 1.0)?,
                    offset: get("offset", 0.0)?,
                })
            }
            "BooleanMappingTransformation" => Transform::BooleanMap(map_entries(c, what, boolean)?),
            "IntegerMappingTransformation" => {
                Transform::IntegerMap(map_entries(c, what, |s, w| integer(s, "Int64", w))?)
            }
            "EnumerationMappingTransformation" => {
                Transform::EnumerationMap(map_entries(c, what, |s, _| Ok(s.to_string()))?)
            }
            _ => continue,
        };
        count += 1;
        found = t;
    }
    if count > 1 {
        bail!("{what}: more than one transformation");
    }
    Ok(found)
}

/// Apply a transformation to a parameter value (mapping entries act on values once; on an
/// array's, on each).
pub(super) fn apply(t: &Transform, value: Value, what: &str) -> Result<Value> {
    Ok(match (t, value) {
        (Transform::None, v) => v,
        (t, Value::Array(values)) => Value::Array(
            values
                .into_iter()
                .map(|v| apply(t, v, what))
                .collect::<Result<_>>()?,
        ),
        (Transform::Linear(l), Value::Real(v)) => Value::Real(l.apply(v)),
        (Transform::Linear(l), Value::Integer(v)) => Value::Real(l.apply(v as f64)),
        (Transform::BooleanMap(m), Value::Boolean(b)) => {
            Value::Boolean(m.iter().find(|(s, _)| *s == b).map_or(b, |(_, t)| *t))
        }
        (Transform::IntegerMap(m), Value::Integer(i)) => {
            Value::Integer(m.iter().find(|(s, _)| *s == i).map_or(i, |(_, t)| *t))
        }
        (Transform::EnumerationMap(m), Value::Enumeration(e)) => Value::Enumeration(
            m.iter()
                .find(|(s, _)| *s == e)
                .map_or(e.clone(), |(_, t)| t.clone()),
        ),
        (t, v) => bail!(
            "{what}: a {} cannot be applied to the value {v}",
            t.describe()
        ),
    })
}

/// An `xs:hexBinary` value (either case, two digits a byte) as a Binary.
fn binary(text: &str, what: &str) -> Result<Value> {
    super::hex_binary(text).map(Value::Binary).with_context(|| {
        format!("{what}: <Binary value=\"{text}\">: not hexadecimal bytes (two digits each)")
    })
}

/// The typed value element of an `ssv:Parameter`.
fn parameter_value(p: Node, units: &[Unit], what: &str) -> Result<(Value, Option<Unit>)> {
    let typed = p
        .children()
        .find(|n| n.is_element() && n.tag_name().name() != "Annotations")
        .with_context(|| format!("{what} has no value element"))?;
    let tag = typed.tag_name().name();
    let listed: Vec<&str> = elements(typed, "Value")
        .map(|v| required(v, "value", &format!("{what}: a <{tag}><Value>")))
        .collect::<Result<_>>()?;
    if !listed.is_empty() {
        if typed.attribute("value").is_some() {
            bail!(
                "{what}: <{tag}> has both a value attribute and <Value> elements (SSP 2.0 allows one)"
            );
        }
        let values = match tag {
            "String" => listed
                .iter()
                .map(|t| Value::String(t.to_string()))
                .collect(),
            "Enumeration" => listed
                .iter()
                .map(|t| Value::Enumeration(t.to_string()))
                .collect(),
            "Binary" => listed
                .iter()
                .map(|t| binary(t, what))
                .collect::<Result<_>>()?,
            other => bail!(
                "{what}: <Value> elements in <{other}> (SSP 2.0 has them in String, Enumeration and Binary only; numbers and Booleans are one list in `value`)"
            ),
        };
        return Ok((one_or_array(values, p, what)?, None));
    }
    let text = required(typed, "value", &format!("{what}: <{tag}>"))?;
    let mut unit = None;
    // SSP 2.0 writes an array parameter's numbers and Booleans as one list, row-major.
    let items: Vec<&str> = text.split_whitespace().collect();
    let each = |parse: &dyn Fn(&str) -> Result<Value>| -> Result<Value> {
        let values = items.iter().map(|t| parse(t)).collect::<Result<Vec<_>>>()?;
        if values.is_empty() {
            bail!("{what}: <{tag} value=\"\"> holds no value");
        }
        one_or_array(values, p, what)
    };
    let value = match tag {
        "Real" | "Float64" | "Float32" => {
            only_attributes(typed, &["value", "unit"], what)?;
            if let Some(u) = typed.attribute("unit") {
                unit = Some(units.iter().find(|x| x.name == u).cloned().unwrap_or(Unit {
                    name: u.to_string(),
                    base: None,
                }));
            }
            each(&|t| Ok(Value::Real(real(t, what)?)))?
        }
        "Integer" | "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "Int64" | "UInt32"
        | "UInt64" => each(&|t| Ok(Value::Integer(integer(t, tag, what)?)))?,
        "Boolean" => each(&|t| Ok(Value::Boolean(boolean(t, what)?)))?,
        "String" => Value::String(text.to_string()),
        // The item name; `name` (the enumeration type) is checked against the FMU later.
        "Enumeration" => Value::Enumeration(text.to_string()),
        "Binary" => {
            only_attributes(typed, &["value", "mime-type"], what)?;
            binary(text, what)?
        }
        other => bail!(
            "{what}: parameter type <{other}> is not supported (Real, Integer, Boolean, String, Enumeration; SSP 2.0: Float64, Float32, Int8 to Int64, UInt8 to UInt64)"
        ),
    };
    Ok((value, unit))
}

/// One value, or an array's values; an array's `<ssc:Dimension size>` elements must hold as many.
fn one_or_array(mut values: Vec<Value>, parameter: Node, what: &str) -> Result<Value> {
    let dimensions: Vec<Node> = elements(parameter, "Dimension").collect();
    if !dimensions.is_empty() {
        let mut size: u64 = 1;
        for d in &dimensions {
            let s = required(*d, "size", &format!("{what}: a <Dimension>"))?;
            let n = s
                .trim()
                .parse::<u64>()
                .ok()
                .with_context(|| format!("{what}: <Dimension size=\"{s}\"> is not a size"))?;
            // Saturated: a product past u64 is a length mismatch, never an overflow.
            size = size.saturating_mul(n);
        }
        if size != values.len() as u64 {
            bail!(
                "{what}: its <Dimension> elements make {size} elements, and it gives {} values",
                values.len()
            );
        }
        return Ok(Value::Array(values));
    }
    Ok(if values.len() == 1 {
        values.remove(0)
    } else {
        Value::Array(values)
    })
}

/// An `ssv:ParameterSet` root: (name, value, unit) in file order.
pub(super) fn parameter_set(set: Node, what: &str) -> Result<Vec<(String, Value, Option<Unit>)>> {
    if set.tag_name().name() != "ParameterSet" {
        bail!(
            "{what}: root element is <{}>, not <ssv:ParameterSet>",
            set.tag_name().name()
        );
    }
    only_children(set, &["Parameters", "Enumerations", "Units"], what)?;
    let units = parse_units(element(set, "Units"))?;
    let mut out = Vec::new();
    for p in element(set, "Parameters")
        .into_iter()
        .flat_map(|ps| elements(ps, "Parameter"))
    {
        let name = required(p, "name", &format!("{what}: a <Parameter>"))?;
        let (value, unit) = parameter_value(p, &units, &format!("{what}: parameter {name}"))?;
        out.push((name.to_string(), value, unit));
    }
    Ok(out)
}

/// An `ssm:MappingEntry`.
#[derive(Debug, Clone)]
pub(super) struct MappingEntry {
    pub source: String,
    pub target: String,
    pub transform: Transform,
}

/// An `ssm:ParameterMapping` root.
pub(super) fn parameter_mapping(root: Node, what: &str) -> Result<Vec<MappingEntry>> {
    if root.tag_name().name() != "ParameterMapping" {
        bail!(
            "{what}: root element is <{}>, not <ssm:ParameterMapping>",
            root.tag_name().name()
        );
    }
    only_children(root, &["MappingEntry"], what)?;
    elements(root, "MappingEntry")
        .map(|e| {
            only_attributes(e, &["source", "target", "suppressUnitConversion"], what)?;
            let source = required(e, "source", &format!("{what}: a <MappingEntry>"))?;
            Ok(MappingEntry {
                source: source.to_string(),
                target: required(e, "target", &format!("{what}: <MappingEntry {source}>"))?
                    .to_string(),
                transform: transform(e, &format!("{what}: mapping {source}"))?,
            })
        })
        .collect()
}
