//! Variable groups (OSP's MSMI `<modelName>_OspModelDescription.xml`, found beside the FMU or
//! beside the configuration, as libcosim looks): a group is any element with a `name` under
//! `<VariableGroups>`, holding `<Variable ref>`s and groups of its own. Two connected groups are
//! connected member by member: their nested groups pairwise in order, then their variables.

use crate::system::Component;
use crate::system::file_kind::read_model_description;
use anyhow::{Context, Result, bail};
use roxmltree::Node;
use std::collections::HashMap;
use std::path::Path;

/// A variable group: its kind (the element's name, as `Force` or `LinearMechanicalPort`), its
/// variables in order and its nested groups.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    pub name: String,
    pub kind: String,
    pub variables: Vec<String>,
    pub groups: Vec<Group>,
}

fn group(node: Node, file: &str) -> Result<Group> {
    let kind = node.tag_name().name().to_string();
    let name = node
        .attribute("name")
        .with_context(|| format!("{file}: a <{kind}> group without a name"))?
        .to_string();
    let mut out = Group {
        name,
        kind,
        variables: Vec::new(),
        groups: Vec::new(),
    };
    for c in node.children().filter(|n| n.is_element()) {
        if c.tag_name().name() == "Variable" {
            let r = c
                .attribute("ref")
                .with_context(|| format!("{file}: group {}: a <Variable> without ref", out.name))?;
            out.variables.push(r.to_string());
        } else {
            out.groups.push(group(c, file)?);
        }
    }
    Ok(out)
}

/// The top-level groups of an `_OspModelDescription.xml` text.
pub fn parse(text: &str, file: &str) -> Result<Vec<Group>> {
    let doc = roxmltree::Document::parse(text)
        .with_context(|| format!("{file} is not well-formed XML"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "OspModelDescription" {
        bail!(
            "{file}: root element is <{}>, not <OspModelDescription>",
            root.tag_name().name()
        );
    }
    let Some(groups) = root
        .children()
        .find(|n| n.is_element() && n.tag_name().name() == "VariableGroups")
    else {
        return Ok(Vec::new());
    };
    groups
        .children()
        .filter(|n| n.is_element())
        .map(|g| group(g, file))
        .collect()
}

/// Each simulator's groups, from the description file where there is one.
pub fn descriptions(components: &[Component], base: &Path) -> Result<HashMap<String, Vec<Group>>> {
    let mut out = HashMap::new();
    for c in components {
        let name = format!(
            "{}_OspModelDescription.xml",
            read_model_description(&c.fmu)?.model_name
        );
        let beside = c.fmu.parent().map(|d| d.join(&name));
        let file = beside
            .filter(|f| f.exists())
            .or_else(|| Some(base.join(&name)).filter(|f| f.exists()));
        if let Some(file) = file {
            let text = std::fs::read_to_string(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            out.insert(c.name.clone(), parse(&text, &file.display().to_string())?);
        }
    }
    Ok(out)
}

/// The group `name` at the top or, failing that, nested anywhere (libcosim's search).
fn find<'g>(groups: &'g [Group], name: &str) -> Option<&'g Group> {
    groups
        .iter()
        .find(|g| g.name == name)
        .or_else(|| groups.iter().find_map(|g| find(&g.groups, name)))
}

fn pairs_of(a: &Group, b: &Group, out: &mut Vec<(String, String)>) -> Result<()> {
    if a.groups.len() != b.groups.len() || a.variables.len() != b.variables.len() {
        bail!(
            "variable groups {} ({} groups, {} variables) and {} ({} groups, {} variables) differ in size",
            a.name,
            a.groups.len(),
            a.variables.len(),
            b.name,
            b.groups.len(),
            b.variables.len()
        );
    }
    for (x, y) in a.groups.iter().zip(&b.groups) {
        pairs_of(x, y, out)?;
    }
    out.extend(a.variables.iter().cloned().zip(b.variables.iter().cloned()));
    Ok(())
}

/// The variable pairs that connecting group `a` (simulator, group) with group `b` connects.
pub fn pairs(
    descriptions: &HashMap<String, Vec<Group>>,
    a: (&str, &str),
    b: (&str, &str),
) -> Result<Vec<(String, String)>> {
    let lookup = |(simulator, name): (&str, &str)| -> Result<&Group> {
        let groups = descriptions.get(simulator).with_context(|| {
            format!("simulator {simulator} has no _OspModelDescription.xml (beside its FMU or the configuration), so no variable group {name}")
        })?;
        find(groups, name).with_context(|| {
            format!("simulator {simulator}'s _OspModelDescription.xml has no variable group {name}")
        })
    };
    let mut out = Vec::new();
    pairs_of(lookup(a)?, lookup(b)?, &mut out)?;
    Ok(out)
}
