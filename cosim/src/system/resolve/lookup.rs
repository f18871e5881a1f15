//! Finding a component's model description and variables by name while a system is resolved, and
//! the elements of an FMI 3.0 array by the array's name.

use crate::system::model_description::{ModelDescription, ScalarVariable};
use anyhow::{Context, Result};

/// The components' names and model descriptions, in the system's order.
pub(super) struct Lookup<'a> {
    names: &'a [String],
    mds: &'a [&'a ModelDescription],
    /// Component name to index: a system of a thousand instances looks each one up many times.
    index: std::collections::HashMap<&'a str, usize>,
}

impl<'a> Lookup<'a> {
    pub(super) fn new(names: &'a [String], mds: &'a [&'a ModelDescription]) -> Lookup<'a> {
        let mut index = std::collections::HashMap::with_capacity(names.len());
        for (i, n) in names.iter().enumerate() {
            // The first of a repeated name, as the search in order found it.
            index.entry(n.as_str()).or_insert(i);
        }
        Lookup { names, mds, index }
    }

    pub(super) fn md(&self, component: &str) -> Result<&'a ModelDescription> {
        self.index
            .get(component)
            .map(|&i| self.mds[i])
            .with_context(|| {
                format!(
                    "unknown component `{component}` (the system has: {})",
                    self.names.join(", ")
                )
            })
    }

    pub(super) fn variable(&self, component: &str, name: &str) -> Result<&'a ScalarVariable> {
        let md = self.md(component)?;
        md.index_of(name)
            .map(|i| &md.variables[i])
            .ok_or_else(|| md.unknown_variable(component, name))
    }
}

/// The elements of the FMI 3.0 array `name`, as variable indices in row-major order.
pub(super) fn array_named(md: &ModelDescription, name: &str) -> Option<Vec<usize>> {
    let first = md.variables.iter().find(|v| {
        v.name
            .strip_prefix(name)
            .is_some_and(|r| r.starts_with('['))
            && md
                .array_elements
                .iter()
                .any(|e| e.value_reference == v.value_reference)
    })?;
    let array = md
        .array_elements
        .iter()
        .find(|e| e.value_reference == first.value_reference)?
        .array;
    let mut elements: Vec<(usize, usize)> = md
        .array_elements
        .iter()
        .filter(|e| e.array == array)
        .filter_map(|e| {
            let vi = md
                .variables
                .iter()
                .position(|v| v.value_reference == e.value_reference)?;
            Some((e.index, vi))
        })
        .collect();
    elements.sort_unstable();
    Some(elements.into_iter().map(|(_, vi)| vi).collect())
}
