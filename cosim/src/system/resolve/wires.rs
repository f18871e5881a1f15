//! The wires that are not one value each: between clocks (clock links, checked: an output
//! clock to a triggered input clock, no transformation, one source per input clock) and between
//! FMI 3.0 arrays (one wire per element, in row-major order, the shapes checked).

use super::lookup::{Lookup, array_named};
use crate::system::model_description::{Causality, ModelDescription, array_shape};
use crate::system::{Connection, Endpoint, SystemStructure, Transform, Wire};
use anyhow::{Result, bail};

/// The wires between clocks, as clock links (output clock -> triggered input clock), checked;
/// and the other wires.
pub(super) fn split_clock_wires(
    system: &SystemStructure,
    lookup: &Lookup,
) -> Result<(Vec<Connection>, Vec<Wire>)> {
    let clock_of = |e: &Endpoint| match e {
        Endpoint::Component {
            component,
            connector,
        } => lookup.md(component).ok().and_then(|md| {
            md.clocks
                .iter()
                .find(|c| &c.name == connector)
                .map(|c| (md, c))
        }),
        Endpoint::System { .. } => None,
    };
    let mut links: Vec<Connection> = Vec::new();
    let mut others = Vec::new();
    for w in &system.wires {
        let label = format!("connection {} -> {}", w.start, w.end);
        let (a, b) = (clock_of(&w.start), clock_of(&w.end));
        if a.is_none() && b.is_none() {
            others.push(w.clone());
            continue;
        }
        let (Some(a), Some(b)) = (a, b) else {
            let (clock, other) = if a.is_some() {
                (&w.start, &w.end)
            } else {
                (&w.end, &w.start)
            };
            bail!(
                "{label}: {clock} is a clock and {other} is not: a clock connects only to a clock of another FMU (clock connections through system connectors are not supported)"
            );
        };
        let ((from_md, _), (to_md, to), from_end, to_end) = match (a.1.causality, b.1.causality) {
            (Causality::Output, Causality::Input) => (a, b, &w.start, &w.end),
            (Causality::Input, Causality::Output) => (b, a, &w.end, &w.start),
            (x, y) => bail!(
                "{label}: the clocks are {} and {}: a clock connection goes from an output clock to an input clock",
                x.name(),
                y.name()
            ),
        };
        if to.timing.is_time_based() {
            bail!(
                "{label}: {to_end} ({}) is a time-based input clock ({}), which cosim activates at its own ticks; only a triggered input clock (intervalVariability=\"triggered\") takes the ticks of {from_end} ({})",
                to_md.model_identifier,
                to.timing.describe(),
                from_md.model_identifier
            );
        }
        if !matches!(w.transform, Transform::None) {
            bail!("{label}: a clock connection carries no value, so it takes no transformation");
        }
        let (
            Endpoint::Component {
                component: fc,
                connector: fk,
            },
            Endpoint::Component {
                component: tc,
                connector: tk,
            },
        ) = (from_end, to_end)
        else {
            unreachable!("clocks are component connectors");
        };
        let link = Connection::plain((fc, fk), (tc, tk));
        if let Some(other) = links.iter().find(|l| l.to == link.to) {
            bail!(
                "{tc}.{tk} has more than one source clock: {}.{} and {fc}.{fk}",
                other.from.0,
                other.from.1
            );
        }
        links.push(link);
    }
    Ok((links, others))
}

/// A component end that names an FMI 3.0 array (no scalar of that name): its elements' names.
fn array_end(e: &Endpoint, lookup: &Lookup) -> Option<(Vec<String>, String)> {
    let Endpoint::Component {
        component,
        connector,
    } = e
    else {
        return None;
    };
    let md = lookup.md(component).ok()?;
    if md.index_of(connector).is_some() {
        return None;
    }
    let elements = array_named(md, connector)?;
    let names: Vec<String> = elements
        .iter()
        .map(|&i| md.variables[i].name.clone())
        .collect();
    Some((names, shape(md, &elements)))
}

/// An array's shape (`3 x 2`) from its last element's indices (`elements` in row-major order).
pub(super) fn shape(md: &ModelDescription, elements: &[usize]) -> String {
    elements
        .last()
        .map_or(String::new(), |&i| array_shape(&md.variables[i].name).1)
}

/// Why an array end cannot be wired to `other`, an end that is no array.
fn unmatched(array: &Endpoint, shape: &str, other: &Endpoint) -> String {
    let why = match other {
        Endpoint::System { .. } => "array connections through system connectors are not supported: connect the two FMUs' arrays directly, or their elements".to_string(),
        _ => format!("{other} is not an array"),
    };
    format!("{array} is an array ({shape}); {why}")
}

/// Each wire between two FMI 3.0 arrays of one shape as one wire per element (row-major), with
/// the wire's transformation and unit handling; whether any was. An array wired to a scalar or
/// to a system connector, or arrays of different shapes, are refused by name.
pub(super) fn expand_array_wires(wires: Vec<Wire>, lookup: &Lookup) -> Result<(Vec<Wire>, bool)> {
    let mut out = Vec::with_capacity(wires.len());
    let mut expanded = false;
    for w in wires {
        let label = format!("connection {} -> {}", w.start, w.end);
        match (array_end(&w.start, lookup), array_end(&w.end, lookup)) {
            (None, None) => out.push(w),
            (Some((xs, xshape)), Some((ys, yshape))) => {
                if xshape != yshape {
                    bail!("{label}: the arrays' shapes differ ({xshape} and {yshape})");
                }
                let (
                    Endpoint::Component { component: a, .. },
                    Endpoint::Component { component: b, .. },
                ) = (&w.start, &w.end)
                else {
                    unreachable!("array ends are component ends");
                };
                for (x, y) in xs.iter().zip(&ys) {
                    out.push(Wire {
                        start: Endpoint::Component {
                            component: a.clone(),
                            connector: x.clone(),
                        },
                        end: Endpoint::Component {
                            component: b.clone(),
                            connector: y.clone(),
                        },
                        transform: w.transform.clone(),
                        suppress_unit_conversion: w.suppress_unit_conversion,
                    });
                }
                expanded = true;
            }
            (Some((_, shape)), None) => bail!("{label}: {}", unmatched(&w.start, &shape, &w.end)),
            (None, Some((_, shape))) => bail!("{label}: {}", unmatched(&w.end, &shape, &w.start)),
        }
    }
    Ok((out, expanded))
}
