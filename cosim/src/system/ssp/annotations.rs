//! cosim's own SSP annotations (type `org.sphere-fmu.cosim`): a component's Model Exchange solver,
//! and a system's power bonds for ECCO. Other annotations are passed over; one of cosim's type is
//! read whole, anything else in it refused by name.

use super::super::ssv::{element, elements, only_attributes, required};
use super::super::{BondSide, PowerBond};
use anyhow::{Context, Result, bail};
use roxmltree::Node;

/// The type of cosim's own SSP annotations.
pub const ANNOTATION_TYPE: &str = "org.sphere-fmu.cosim";

/// The Model Exchange solver a component's annotation of cosim's type names:
/// `<ssd:Annotations><ssc:Annotation type="org.sphere-fmu.cosim"><cosim:Solver method="bdf"/>`.
/// Other annotations are passed over; one of cosim's type is read whole, anything else in it
/// refused by name.
pub(super) fn solver(c: Node, what: &str) -> Result<Option<String>> {
    let mut found = None;
    for annotation in ours(c) {
        let what = format!("{what}: annotation {ANNOTATION_TYPE}");
        for e in annotation.children().filter(|n| n.is_element()) {
            if e.tag_name().name() != "Solver" {
                bail!(
                    "{what}: <{}> is not one of cosim's annotations (Solver)",
                    e.tag_name().name()
                );
            }
            only_attributes(e, &["method"], &what)?;
            let method = required(e, "method", &format!("{what}: <Solver>"))?;
            if !matches!(method, "dopri5" | "bdf" | "auto") {
                bail!("{what}: <Solver method=\"{method}\"> is not one of dopri5, bdf, auto");
            }
            found = Some(method.to_string());
        }
    }
    Ok(found)
}

/// cosim's annotations of `node` (a component or a system).
fn ours<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    element(node, "Annotations")
        .into_iter()
        .flat_map(|a| elements(a, "Annotation"))
        .filter(|a| a.attribute("type") == Some(ANNOTATION_TYPE))
}

/// `component.variable` of a bond side, the component within the system at `prefix`.
fn full_name(text: &str, prefix: &str, what: &str) -> Result<(String, String)> {
    let (component, variable) = text
        .split_once('.')
        .with_context(|| format!("{what}: `{text}` is not COMPONENT.VARIABLE"))?;
    Ok((format!("{prefix}{component}"), variable.to_string()))
}

/// A system's power bonds: `<cosim:PowerBond name="N">` with two `<cosim:Side input="c.u"
/// output="c.y"/>`, each side's power its input times its output (as libcosim pairs a bond).
pub(super) fn power_bonds(system: Node, prefix: &str, what: &str) -> Result<Vec<PowerBond>> {
    let mut out = Vec::new();
    for annotation in ours(system) {
        let what = format!("{what}: annotation {ANNOTATION_TYPE}");
        for e in annotation.children().filter(|n| n.is_element()) {
            if e.tag_name().name() != "PowerBond" {
                bail!(
                    "{what}: <{}> is not one of a system's cosim annotations (PowerBond)",
                    e.tag_name().name()
                );
            }
            only_attributes(e, &["name"], &what)?;
            let name = required(e, "name", &format!("{what}: <PowerBond>"))?;
            let bond = format!("{what}: <PowerBond name=\"{name}\">");
            let mut sides = Vec::new();
            for side in e.children().filter(|n| n.is_element()) {
                if side.tag_name().name() != "Side" {
                    bail!("{bond}: <{}> is not a <Side>", side.tag_name().name());
                }
                only_attributes(side, &["input", "output"], &bond)?;
                sides.push(BondSide {
                    input: full_name(required(side, "input", &bond)?, prefix, &bond)?,
                    output: full_name(required(side, "output", &bond)?, prefix, &bond)?,
                });
            }
            let [a, b]: [BondSide; 2] = sides.try_into().map_err(|s: Vec<BondSide>| {
                anyhow::anyhow!("{bond}: {} sides, a bond has two", s.len())
            })?;
            out.push(PowerBond {
                name: format!("{prefix}{name}"),
                a,
                b,
            });
        }
    }
    Ok(out)
}
