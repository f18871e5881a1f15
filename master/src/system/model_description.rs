//! What the master needs from modelDescription.xml, read directly: variables and the
//! ModelStructure's output dependencies, where a missing `dependencies` attribute means "depends on
//! every input" and an empty one means "depends on none" (the standard's rule).

use anyhow::{Context, Result, bail};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

#[derive(Debug, Clone)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub var_type: VarType,
    pub causality: String,
    pub variability: String,
}

#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub model_name: String,
    pub model_identifier: String,
    pub guid: String,
    pub variables: Vec<ScalarVariable>,
    /// (output variable index, the input variable indices it depends on).
    pub outputs: Vec<(usize, Vec<usize>)>,
}

impl ModelDescription {
    pub fn parse(xml: &str) -> Result<ModelDescription> {
        let doc = roxmltree::Document::parse(xml)
            .context("modelDescription.xml is not well-formed XML")?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            bail!(
                "modelDescription.xml: root element is <{}>, not <fmiModelDescription>",
                root.tag_name().name()
            );
        }
        if root.attribute("fmiVersion") != Some("2.0") {
            bail!(
                "only FMI 2.0 is supported; this FMU says fmiVersion=\"{}\"",
                root.attribute("fmiVersion").unwrap_or("")
            );
        }
        let child = |name: &str| root.children().find(|n| n.has_tag_name(name));
        let cs = child("CoSimulation")
            .context("the FMU has no <CoSimulation> element: it is not a Co-Simulation FMU")?;
        let mut variables = Vec::new();
        if let Some(list) = child("ModelVariables") {
            for sv in list.children().filter(|n| n.has_tag_name("ScalarVariable")) {
                let name = sv
                    .attribute("name")
                    .context("ScalarVariable without a name")?
                    .to_string();
                let vr = sv
                    .attribute("valueReference")
                    .and_then(|v| v.parse().ok())
                    .with_context(|| format!("variable {name} has no valid valueReference"))?;
                let typed = sv
                    .children()
                    .find(|n| n.is_element())
                    .with_context(|| format!("variable {name} has no type element"))?;
                let var_type = match typed.tag_name().name() {
                    "Real" => VarType::Real,
                    "Integer" => VarType::Integer,
                    "Boolean" => VarType::Boolean,
                    "String" => VarType::String,
                    "Enumeration" => VarType::Enumeration,
                    other => bail!("variable {name} has unknown type <{other}>"),
                };
                variables.push(ScalarVariable {
                    name,
                    value_reference: vr,
                    var_type,
                    causality: sv.attribute("causality").unwrap_or("local").to_string(),
                    variability: sv
                        .attribute("variability")
                        .unwrap_or("continuous")
                        .to_string(),
                });
            }
        }
        let inputs: Vec<usize> = (0..variables.len())
            .filter(|&i| variables[i].causality == "input")
            .collect();
        let mut outputs = Vec::new();
        let structure = child("ModelStructure");
        if let Some(list) = structure.and_then(|s| s.children().find(|n| n.has_tag_name("Outputs")))
        {
            for u in list.children().filter(|n| n.has_tag_name("Unknown")) {
                let index: usize = u
                    .attribute("index")
                    .and_then(|i| i.parse().ok())
                    .context("Outputs/Unknown without a valid index")?;
                let deps = match u.attribute("dependencies") {
                    None => inputs.clone(),
                    Some(list) => list
                        .split_whitespace()
                        .map(|d| {
                            d.parse::<usize>()
                                .ok()
                                .filter(|&d| d >= 1 && d <= variables.len())
                                .map(|d| d - 1)
                        })
                        .collect::<Option<Vec<_>>>()
                        .with_context(|| {
                            format!("Outputs/Unknown index {index}: bad dependencies \"{list}\"")
                        })?
                        .into_iter()
                        .filter(|d| inputs.contains(d))
                        .collect(),
                };
                if index == 0 || index > variables.len() {
                    bail!("Outputs/Unknown index {index} is out of range");
                }
                outputs.push((index - 1, deps));
            }
        } else {
            // No ModelStructure outputs: every output may depend on every input.
            for (i, v) in variables.iter().enumerate() {
                if v.causality == "output" {
                    outputs.push((i, inputs.clone()));
                }
            }
        }
        Ok(ModelDescription {
            model_name: root.attribute("modelName").unwrap_or("").to_string(),
            model_identifier: cs
                .attribute("modelIdentifier")
                .context("CoSimulation without modelIdentifier")?
                .to_string(),
            guid: root.attribute("guid").unwrap_or("").to_string(),
            variables,
            outputs,
        })
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Does any output depend directly on the input with this index?
    pub fn has_feedthrough_from(&self, input: usize) -> bool {
        self.outputs.iter().any(|(_, deps)| deps.contains(&input))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
      <CoSimulation modelIdentifier="m"/>
      <ModelVariables>
        <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
        <ScalarVariable name="v" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
        <ScalarVariable name="a" valueReference="2" causality="output"><Real/></ScalarVariable>
        <ScalarVariable name="b" valueReference="3" causality="output"><Real/></ScalarVariable>
        <ScalarVariable name="c" valueReference="4" causality="output"><Real/></ScalarVariable>
      </ModelVariables>
      <ModelStructure><Outputs>
        <Unknown index="3" dependencies=""/>
        <Unknown index="4" dependencies="2"/>
        <Unknown index="5"/>
      </Outputs></ModelStructure>
    </fmiModelDescription>"#;

    #[test]
    fn empty_and_missing_dependencies_differ() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.outputs, vec![(2, vec![]), (3, vec![1]), (4, vec![0, 1])]);
        assert!(md.has_feedthrough_from(0) && md.has_feedthrough_from(1));
    }

    #[test]
    fn refuses_what_it_cannot_run() {
        assert!(ModelDescription::parse("<x/>").is_err());
        let me = XML.replace("<CoSimulation modelIdentifier=\"m\"/>", "");
        assert!(
            ModelDescription::parse(&me)
                .unwrap_err()
                .to_string()
                .contains("not a Co-Simulation FMU")
        );
    }
}
