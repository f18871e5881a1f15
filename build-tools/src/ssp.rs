//! SphereRobot.ssp: both FMUs, their connections and a scenario's start values, in SSP 1.0
//! (no Enumerations: some third-party masters abort on them). The same system for the FMI 2.0 and
//! the FMI 3.0 FMUs: SSP 1.0 takes either.

use crate::standard::Standard;
use anyhow::{Context, Result};
use sphere_math::scenario::{CONNECTIONS, Scenario, StartValue, settings};
use std::io::Write;
use std::path::{Path, PathBuf};

/// (instance, modelIdentifier).
pub const COMPONENTS: [(&str, &str); 2] =
    [("plant", "SpherePlant"), ("controller", "SphereController")];

/// The SSP 1.0 connector type of a model description's type element.
fn connector_type(element: &str) -> &str {
    match element {
        "Float64" | "Float32" => "Real",
        "Int32" => "Integer",
        other => other,
    }
}

/// name -> (causality, SSP type) from a modelDescription.xml of either version.
fn variables(xml: &str, standard: Standard) -> Result<Vec<(String, String, String)>> {
    let doc = roxmltree::Document::parse(xml)?;
    let model_variables = doc
        .root_element()
        .children()
        .find(|n| n.has_tag_name("ModelVariables"))
        .context("no ModelVariables")?;
    Ok(model_variables
        .children()
        .filter(|n| n.is_element())
        .filter_map(|v| {
            let typed = match standard {
                Standard::Fmi2 => v.children().find(|c| c.is_element())?,
                Standard::Fmi3 => v,
            };
            let ty = connector_type(typed.tag_name().name()).to_string();
            Some((
                v.attribute("name")?.to_string(),
                v.attribute("causality").unwrap_or("local").to_string(),
                ty,
            ))
        })
        .collect())
}

pub fn system_description(root: &Path, standard: Standard, scenario: &Scenario) -> Result<String> {
    let values = settings(scenario);
    let mut s = String::new();
    s.push_str(r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="SphereRobot">
  <ssd:System name="SphereRobot" description="Spherical robot: kinematic plant and four-state tracking controller">
    <ssd:Elements>
"#);
    for (instance, id) in COMPONENTS {
        let xml_path = standard.model_description(root, id);
        let xml = std::fs::read_to_string(&xml_path)
            .with_context(|| format!("reading {}", xml_path.display()))?;
        let vars = variables(&xml, standard)?;
        let find = |name: &str| {
            vars.iter()
                .find(|v| v.0 == name)
                .with_context(|| format!("{id} has no variable {name}"))
        };
        s.push_str(&format!(
            "      <ssd:Component name=\"{instance}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{id}.fmu\">\n        <ssd:Connectors>\n"
        ));
        let mut connectors: Vec<&str> = CONNECTIONS
            .iter()
            .flat_map(|(a, av, b, bv)| [(*a, *av), (*b, *bv)])
            .filter(|(i, _)| *i == instance)
            .map(|(_, v)| v)
            .collect();
        connectors.extend(
            values
                .iter()
                .filter(|(i, _, _)| *i == instance)
                .map(|(_, v, _)| *v),
        );
        connectors.dedup();
        for name in connectors {
            let (_, causality, ty) = find(name)?;
            s.push_str(&format!("          <ssd:Connector name=\"{name}\" kind=\"{causality}\"><ssc:{ty}/></ssd:Connector>\n"));
        }
        s.push_str("        </ssd:Connectors>\n        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
        s.push_str(&format!("              <ssv:ParameterSet version=\"1.0\" name=\"{}-{instance}\">\n                <ssv:Parameters>\n", scenario.name));
        for (_, name, value) in values.iter().filter(|(i, _, _)| *i == instance) {
            let typed = match value {
                StartValue::Real(v) => format!("<ssv:Real value=\"{v:?}\"/>"),
                StartValue::Integer(v) => format!("<ssv:Integer value=\"{v}\"/>"),
            };
            s.push_str(&format!(
                "                  <ssv:Parameter name=\"{name}\">{typed}</ssv:Parameter>\n"
            ));
        }
        s.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n      </ssd:Component>\n");
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (a, av, b, bv) in CONNECTIONS {
        s.push_str(&format!(
            "      <ssd:Connection startElement=\"{a}\" startConnector=\"{av}\" endElement=\"{b}\" endConnector=\"{bv}\"/>\n"
        ));
    }
    s.push_str(&format!(
        "    </ssd:Connections>\n  </ssd:System>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\"/>\n</ssd:SystemStructureDescription>\n",
        scenario.stop
    ));
    Ok(s)
}

/// The archive: SystemStructure.ssd at the root, the FMUs under resources/.
pub fn write_archive(
    root: &Path,
    standard: Standard,
    fmu_dir: &Path,
    scenario: &Scenario,
) -> Result<PathBuf> {
    let ssd = system_description(root, standard, scenario)?;
    let path = fmu_dir.join("SphereRobot.ssp");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path)?);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("SystemStructure.ssd", options)?;
    zip.write_all(ssd.as_bytes())?;
    for (_, id) in COMPONENTS {
        let fmu = fmu_dir.join(format!("{id}.fmu"));
        zip.start_file(format!("resources/{id}.fmu"), options)?;
        zip.write_all(&std::fs::read(&fmu).with_context(|| format!("reading {}", fmu.display()))?)?;
    }
    zip.finish()?;
    Ok(path)
}
