//! What the master needs from modelDescription.xml, read directly and leniently: unknown
//! attributes, namespaces, vendor annotations and missing optional parts are accepted (as FMPy
//! accepts them), while what would make the numbers wrong is refused with the element and the
//! attribute named: a variable without a valid valueReference, an unknown type element, a
//! ModelStructure index that names no output, dependencies that name no variable.
//!
//! A missing `dependencies` attribute means "depends on every input", an empty one "depends on
//! none" (the standard's rule).

mod fmi2;
mod fmi3;
mod rules;
mod types;
mod xml;

pub use fmi3::array_shape;
pub use types::{
    ArrayElement, Capabilities, Causality, Clock, ClockTiming, DefaultExperiment, EnumerationType,
    Fmi3Type, FmiVersion, Interface, InterfaceInfo, ModelDescription, ScalarVariable, VarType,
    Variability, Violation,
};
pub use xml::parse_units;

use anyhow::{Context, Result, bail};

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
            Some("2.0") => fmi2::parse(root),
            Some(v) if v.starts_with("3.") => fmi3::parse(root, sizes),
            other => bail!(
                "cosim reads FMI 2.0 and 3.0; this FMU says fmiVersion=\"{}\"",
                other.unwrap_or("")
            ),
        }
    }
}

#[cfg(test)]
mod tests;
