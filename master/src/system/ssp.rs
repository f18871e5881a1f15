//! Loading a system from SSP 1.0: a `.ssp` archive (SystemStructure.ssd at its root) or a bare `.ssd`
//! with the FMUs beside it. Elements are matched by local name, so any namespace prefix works.

use super::{Component, Connection, SystemStructure, Value};
use anyhow::{Context, Result, bail};
use roxmltree::Node;
use std::path::{Path, PathBuf};

fn children<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |n| n.is_element() && n.tag_name().name() == name)
}

fn child<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> Option<Node<'a, 'i>> {
    children(node, name).next()
}

fn required<'a>(node: Node<'a, '_>, attribute: &str, what: &str) -> Result<&'a str> {
    node.attribute(attribute)
        .with_context(|| format!("{what} has no `{attribute}` attribute"))
}

pub fn load(path: &Path) -> Result<SystemStructure> {
    if !path.exists() {
        bail!(
            "system file {} does not exist (build it with ./run.sh or cargo run --release -p build-tools -- package)",
            path.display()
        );
    }
    let is_archive = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"));
    if is_archive {
        let dir = tempfile::Builder::new().prefix("cosim-ssp").tempdir()?;
        let file = std::fs::File::open(path)?;
        zip::ZipArchive::new(file)
            .with_context(|| format!("{} is not a zip archive", path.display()))?
            .extract(dir.path())
            .with_context(|| format!("unpacking {}", path.display()))?;
        let ssd = dir.path().join("SystemStructure.ssd");
        let mut system = load_ssd(&ssd).with_context(|| format!("in {}", path.display()))?;
        system._unpacked = Some(dir);
        Ok(system)
    } else {
        load_ssd(path)
    }
}

pub fn load_ssd(path: &Path) -> Result<SystemStructure> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, &base).with_context(|| format!("in {}", path.display()))
}

fn parse_value(node: Node, what: &str) -> Result<Value> {
    let typed = node
        .children()
        .find(|n| n.is_element())
        .with_context(|| format!("{what} has no value"))?;
    let text = required(typed, "value", what)?;
    Ok(match typed.tag_name().name() {
        "Real" => Value::Real(
            text.parse()
                .with_context(|| format!("{what}: `{text}` is not a number"))?,
        ),
        "Integer" => Value::Integer(
            text.parse()
                .with_context(|| format!("{what}: `{text}` is not an integer"))?,
        ),
        "Boolean" => Value::Boolean(matches!(text, "true" | "1")),
        other => bail!("{what}: parameter type {other} is not supported (Real, Integer, Boolean)"),
    })
}

fn parameter_set(set: Node, into: &mut Vec<(String, Value)>, what: &str) -> Result<()> {
    for p in child(set, "Parameters")
        .into_iter()
        .flat_map(|ps| children(ps, "Parameter"))
    {
        let name = required(p, "name", what)?;
        into.push((
            name.to_string(),
            parse_value(p, &format!("{what}: parameter {name}"))?,
        ));
    }
    Ok(())
}

fn parse(text: &str, base: &Path) -> Result<SystemStructure> {
    let doc = roxmltree::Document::parse(text).context("not well-formed XML")?;
    let root = doc.root_element();
    if root.tag_name().name() != "SystemStructureDescription" {
        bail!(
            "root element is <{}>, not <ssd:SystemStructureDescription>",
            root.tag_name().name()
        );
    }
    let system = child(root, "System").context("no <ssd:System> element")?;
    let mut components = Vec::new();
    for c in child(system, "Elements")
        .into_iter()
        .flat_map(|e| children(e, "Component"))
    {
        let name = required(c, "name", "a Component")?.to_string();
        let source = required(c, "source", &format!("component {name}"))?;
        let mut parameters = Vec::new();
        for binding in child(c, "ParameterBindings")
            .into_iter()
            .flat_map(|b| children(b, "ParameterBinding"))
        {
            let what = format!("component {name}");
            if let Some(values) = child(binding, "ParameterValues") {
                for set in children(values, "ParameterSet") {
                    parameter_set(set, &mut parameters, &what)?;
                }
            } else if let Some(src) = binding.attribute("source") {
                let ssv_path = base.join(src);
                let ssv = std::fs::read_to_string(&ssv_path)
                    .with_context(|| format!("{what}: reading {}", ssv_path.display()))?;
                let ssv_doc = roxmltree::Document::parse(&ssv)
                    .with_context(|| format!("{what}: {} is not XML", ssv_path.display()))?;
                parameter_set(ssv_doc.root_element(), &mut parameters, &what)?;
            }
        }
        components.push(Component {
            name,
            fmu: resolve(base, source),
            parameters,
        });
    }
    if components.is_empty() {
        bail!("the system has no components");
    }
    let mut connections = Vec::new();
    for k in child(system, "Connections")
        .into_iter()
        .flat_map(|c| children(c, "Connection"))
    {
        let end = |element: &str, connector: &str| -> Result<(String, String)> {
            let e = required(k, element, "a Connection")?;
            let c = required(k, connector, "a Connection")?;
            Ok((e.to_string(), c.to_string()))
        };
        connections.push(Connection {
            from: end("startElement", "startConnector")?,
            to: end("endElement", "endConnector")?,
        });
    }
    let experiment = child(root, "DefaultExperiment");
    let attr = |name| {
        experiment
            .and_then(|e| e.attribute(name))
            .and_then(|v: &str| v.parse::<f64>().ok())
    };
    Ok(SystemStructure {
        name: system.attribute("name").unwrap_or("system").to_string(),
        components,
        connections,
        start_time: attr("startTime").unwrap_or(0.0),
        stop_time: attr("stopTime"),
        _unpacked: None,
    })
}

/// `source` is a URI relative to the SSD; plain relative paths and `file:` URIs are accepted.
fn resolve(base: &Path, source: &str) -> PathBuf {
    let s = source
        .strip_prefix("file://")
        .or_else(|| source.strip_prefix("file:"))
        .unwrap_or(source);
    let p = Path::new(s);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_components_parameters_connections() {
        let ssd = r#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
              xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="S">
          <ssd:System name="S"><ssd:Elements>
            <ssd:Component name="a" source="resources/A.fmu"><ssd:ParameterBindings><ssd:ParameterBinding>
              <ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
                <ssv:Parameter name="k"><ssv:Real value="2.5"/></ssv:Parameter>
                <ssv:Parameter name="n"><ssv:Integer value="3"/></ssv:Parameter>
              </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>
            </ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component>
            <ssd:Component name="b" source="B.fmu"/>
          </ssd:Elements><ssd:Connections>
            <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
          </ssd:Connections></ssd:System>
          <ssd:DefaultExperiment startTime="0" stopTime="10"/>
        </ssd:SystemStructureDescription>"#;
        let s = parse(ssd, Path::new("/base")).unwrap();
        assert_eq!(s.components[0].fmu, PathBuf::from("/base/resources/A.fmu"));
        assert_eq!(
            s.components[0].parameters,
            vec![
                ("k".into(), Value::Real(2.5)),
                ("n".into(), Value::Integer(3))
            ]
        );
        assert_eq!(s.connections[0].to, ("b".to_string(), "u".to_string()));
        assert_eq!(s.stop_time, Some(10.0));
    }
}
