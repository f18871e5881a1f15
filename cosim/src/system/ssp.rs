//! Loading a system from SSP 1.0 or 2.0 (the same namespaces; 2.0 adds FMI 3.0's connector and
//! parameter types, clock and array connectors): a `.ssp` archive (SystemStructure.ssd at its root) or a bare `.ssd`
//! with the FMUs and parameter files beside it. Nested `ssd:System` elements are flattened: a
//! component of subsystem `sub` is named `sub.instance`, a connector of `sub` is the system
//! connector `sub.connector`, and parameter names at each level follow SSP's hierarchical naming.
//! Everything that could change the numbers is either implemented or refused by name.

use super::ssv::{
    MappingEntry, apply, boolean, element, elements, only_attributes, only_children,
    parameter_mapping, parameter_set, required, transform,
};
use super::units::Unit;
use super::{
    Assignment, Component, Connector, Endpoint, SystemConnector, SystemStructure, Unmatched, Wire,
};
use crate::archive;
use crate::system::model_description::{VarType, parse_units};
use anyhow::{Context, Result, bail};
use roxmltree::Node;
use std::path::{Path, PathBuf};

/// A system from a `.ssp` archive (unpacked into a temporary folder kept by the result) or a `.ssd` file.
pub fn load(path: &Path) -> Result<SystemStructure> {
    if !path.exists() {
        bail!(
            "system file {} does not exist (build it with ./run.sh or cargo run --release -p build-tools -- package)",
            path.display()
        );
    }
    // By content: an FMU or a stray file given as the system gets a message saying what it is.
    let is_archive = super::file_kind::require_system(path)? == super::file_kind::FileKind::Ssp;
    if is_archive {
        let dir = archive::unpack(path, "cosim-ssp")?;
        let ssd = dir.path().join("SystemStructure.ssd");
        if !ssd.exists() {
            bail!("{} has no SystemStructure.ssd at its root", path.display());
        }
        let text = std::fs::read_to_string(&ssd)
            .with_context(|| format!("{}: reading SystemStructure.ssd", path.display()))?;
        let mut system = parse(&text, dir.path(), Some(dir.path()))
            .with_context(|| format!("in {}", path.display()))?;
        system._unpacked = Some(dir);
        Ok(system)
    } else {
        load_ssd(path)
    }
}

/// A system from an `.ssd` file, its FMUs found relative to it.
pub fn load_ssd(path: &Path) -> Result<SystemStructure> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, &base, None).with_context(|| format!("in {}", path.display()))
}

/// Parse SSD text; `source` URIs resolve against `base`, and must stay inside `jail` (an archive).
pub fn parse(text: &str, base: &Path, jail: Option<&Path>) -> Result<SystemStructure> {
    let doc = roxmltree::Document::parse(text).context("not well-formed XML")?;
    let root = doc.root_element();
    if root.tag_name().name() != "SystemStructureDescription" {
        bail!(
            "root element is <{}>, not <ssd:SystemStructureDescription>",
            root.tag_name().name()
        );
    }
    only_attributes(root, &["name"], "<ssd:SystemStructureDescription>")?;
    match root.attribute("version") {
        Some("1.0" | "2.0") | None => {}
        Some(v) => bail!("SSP version {v} is not supported (1.0 and 2.0 are)"),
    }
    only_children(
        root,
        &["System", "Enumerations", "Units", "DefaultExperiment"],
        "<ssd:SystemStructureDescription>",
    )?;
    let system = element(root, "System").context("no <ssd:System> element")?;
    let mut reader = Reader {
        base,
        jail,
        units: parse_units(element(root, "Units"))?,
        out: SystemStructure::default(),
        order: 0,
    };
    reader.system(system, "", 0)?;
    if reader.out.components.is_empty() {
        bail!("the system has no components");
    }
    let mut out = reader.out;
    out.name = system.attribute("name").unwrap_or("system").to_string();
    if let Some(e) = element(root, "DefaultExperiment") {
        only_attributes(e, &["startTime", "stopTime"], "<ssd:DefaultExperiment>")?;
        only_children(e, &[], "<ssd:DefaultExperiment>")?;
        let attr = |name: &str| -> Result<Option<f64>> {
            e.attribute(name)
                .map(|v| {
                    v.trim().parse::<f64>().ok().with_context(|| {
                        format!("<ssd:DefaultExperiment {name}=\"{v}\">: not a number")
                    })
                })
                .transpose()
        };
        out.start_time = attr("startTime")?.unwrap_or(0.0);
        out.stop_time = attr("stopTime")?;
    }
    Ok(out)
}

/// One `<ssc:Dimension size="N">` of an array connector (a size given by another connector is
/// refused by name).
fn dimension_size(d: Node, what: &str) -> Result<u64> {
    only_attributes(d, &["size"], &format!("{what}: <Dimension>"))?;
    let size = required(d, "size", &format!("{what}: <Dimension>"))?;
    size.trim()
        .parse::<u64>()
        .ok()
        .filter(|n| *n > 0)
        .with_context(|| format!("{what}: <Dimension size=\"{size}\"> is not a positive size"))
}

/// The bus class of a connector type: SSP 1.0's (Real, Integer, ...) and SSP 2.0's FMI 3.0 ones
/// where cosim exchanges them.
fn connector_type(tag: &str) -> Result<VarType, String> {
    if let Some(t) = VarType::parse(tag) {
        return Ok(t);
    }
    match tag {
        "Float64" | "Float32" => Ok(VarType::Real),
        "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "Int64" | "UInt32" | "UInt64" => {
            Ok(VarType::Integer)
        }
        // Flagged as Binary by the caller: only a Binary variable matches.
        "Binary" => Ok(VarType::String),
        other => Err(format!(
            "type <{other}> is not an SSP 1.0 or 2.0 connector type"
        )),
    }
}

struct Reader<'a> {
    base: &'a Path,
    jail: Option<&'a Path>,
    units: Vec<Unit>,
    out: SystemStructure,
    /// Bindings in document order (later ones win at the same level).
    order: usize,
}

/// A binding's parameter values before their names are matched: (name, value, unit, origin).
type Bound = Vec<(String, super::Value, Option<Unit>, String)>;

impl Reader<'_> {
    fn system(&mut self, system: Node, prefix: &str, level: usize) -> Result<()> {
        let name = required(system, "name", "an <ssd:System>")?;
        let what = format!("system {}{name}", prefix);
        only_attributes(system, &["name"], &what)?;
        only_children(
            system,
            &["Connectors", "Elements", "Connections", "ParameterBindings"],
            &what,
        )?;
        let bonds = annotations::power_bonds(system, prefix, &what)?;
        self.out.power_bonds.extend(bonds);
        for c in self.connectors(system, &what)? {
            self.out.system_connectors.push(SystemConnector {
                name: format!("{prefix}{}", c.name),
                connector: c,
            });
        }
        let mut subsystems = Vec::new();
        let mut components = Vec::new();
        if let Some(list) = element(system, "Elements") {
            only_children(list, &["Component", "System"], &what)?;
            for e in list.children().filter(|n| n.is_element()) {
                match e.tag_name().name() {
                    "Component" => components.push(self.component(e, prefix, level)?),
                    "System" => {
                        let sub = required(e, "name", &format!("{what}: a nested <ssd:System>"))?;
                        subsystems.push(sub.to_string());
                        self.system(e, &format!("{prefix}{sub}."), level + 1)?;
                    }
                    _ => {}
                }
            }
        }
        let mut seen = std::collections::HashSet::new();
        for n in components.iter().chain(subsystems.iter()) {
            if !seen.insert(n.clone()) {
                bail!("{what}: two elements are named {n}");
            }
        }
        for k in element(system, "Connections")
            .into_iter()
            .flat_map(|c| elements(c, "Connection"))
        {
            let wire = self.connection(k, prefix, &components, &subsystems, &what)?;
            self.out.wires.push(wire);
        }
        // System-level values, named hierarchically from this system.
        let bound = self.bindings(system, &what)?;
        for (pname, value, unit, origin) in bound {
            let full = format!("{prefix}{pname}");
            let mut targets = Vec::new();
            if self.out.system_connectors.iter().any(|c| c.name == full) {
                targets.push(Endpoint::System {
                    connector: full.clone(),
                });
            }
            for c in self
                .out
                .components
                .iter()
                .filter(|c| c.name.starts_with(prefix))
            {
                if let Some(var) = full.strip_prefix(&format!("{}.", c.name)) {
                    targets.push(Endpoint::Component {
                        component: c.name.clone(),
                        connector: var.to_string(),
                    });
                }
            }
            if targets.is_empty() {
                self.out.unmatched.push(Unmatched {
                    name: full.clone(),
                    origin: origin.clone(),
                });
            }
            for target in targets {
                self.out.assignments.push(Assignment {
                    target,
                    value: value.clone(),
                    unit: unit.clone(),
                    level,
                    origin: origin.clone(),
                });
            }
        }
        Ok(())
    }

    fn component(&mut self, c: Node, prefix: &str, level: usize) -> Result<String> {
        let local = required(c, "name", "a <ssd:Component>")?;
        let name = format!("{prefix}{local}");
        let what = format!("component {name}");
        only_attributes(c, &["name", "source", "type", "implementation"], &what)?;
        only_children(c, &["Connectors", "ParameterBindings"], &what)?;
        match c.attribute("type") {
            None | Some("application/x-fmu-sharedlibrary") => {}
            Some(other) => bail!(
                "{what}: type=\"{other}\" is not supported (only FMUs, application/x-fmu-sharedlibrary)"
            ),
        }
        let implementation = c.attribute("implementation").unwrap_or("any");
        // SSP 2.0 adds ScheduledExecution (FMI 3.0).
        if !matches!(
            implementation,
            "any" | "CoSimulation" | "ModelExchange" | "ScheduledExecution"
        ) {
            bail!(
                "{what}: implementation=\"{implementation}\" is not one of any, CoSimulation, ModelExchange, ScheduledExecution"
            );
        }
        let source = required(c, "source", &what)?;
        let fmu = self.resolve(source, &what)?;
        let connectors = self.connectors(c, &what)?;
        let solver = annotations::solver(c, &what)?;
        if self.out.components.iter().any(|x| x.name == name) {
            bail!("two components are named {name}");
        }
        self.out.components.push(Component {
            name: name.clone(),
            fmu,
            implementation: implementation.to_string(),
            connectors,
            solver,
        });
        for (var, value, unit, origin) in self.bindings(c, &what)? {
            self.out.assignments.push(Assignment {
                target: Endpoint::Component {
                    component: name.clone(),
                    connector: var,
                },
                value,
                unit,
                level: level + 1,
                origin,
            });
        }
        Ok(local.to_string())
    }

    fn connectors(&self, node: Node, what: &str) -> Result<Vec<Connector>> {
        let mut out: Vec<Connector> = Vec::new();
        let Some(list) = element(node, "Connectors") else {
            return Ok(out);
        };
        only_children(list, &["Connector"], what)?;
        for c in elements(list, "Connector") {
            let name = required(c, "name", &format!("{what}: a <ssd:Connector>"))?;
            let cw = format!("{what}: connector {name}");
            only_attributes(c, &["name", "kind"], &cw)?;
            let kind = required(c, "kind", &cw)?;
            if !matches!(
                kind,
                "input" | "output" | "parameter" | "calculatedParameter" | "inout" | "local"
            ) {
                bail!("{cw}: kind=\"{kind}\" is not supported");
            }
            let mut var_type = None;
            let mut unit = None;
            let (mut clock, mut binary) = (false, false);
            let mut dims = Vec::new();
            for t in c.children().filter(|n| n.is_element()) {
                let tag = t.tag_name().name();
                if matches!(tag, "Annotations" | "ConnectorGeometry") {
                    continue;
                }
                // SSP 2.0 array connectors: <ssc:Dimension size> in the type (or beside it).
                let dimensions: Vec<_> = if tag == "Dimension" {
                    vec![t]
                } else {
                    elements(t, "Dimension").collect()
                };
                for d in &dimensions {
                    dims.push(dimension_size(*d, &cw)?);
                }
                if tag == "Dimension" {
                    continue;
                }
                if tag == "Clock" {
                    // The FMU's own clock: checked against it; its timing comes from the FMU.
                    clock = true;
                    continue;
                }
                var_type = Some(connector_type(tag).map_err(|why| anyhow::anyhow!("{cw}: {why}"))?);
                binary = tag == "Binary";
                only_attributes(t, &["unit", "name", "mime-type"], &cw)?;
                if let Some(u) = t.attribute("unit") {
                    unit = Some(self.unit(u));
                }
            }
            if out.iter().any(|x| x.name == name) {
                bail!("{what}: two connectors are named {name}");
            }
            out.push(Connector {
                name: name.to_string(),
                kind: kind.to_string(),
                var_type,
                unit,
                clock,
                binary,
                dims,
            });
        }
        Ok(out)
    }

    fn unit(&self, name: &str) -> Unit {
        self.units
            .iter()
            .find(|u| u.name == name)
            .cloned()
            .unwrap_or(Unit {
                name: name.to_string(),
                base: None,
            })
    }

    fn connection(
        &self,
        k: Node,
        prefix: &str,
        components: &[String],
        subsystems: &[String],
        what: &str,
    ) -> Result<Wire> {
        only_attributes(
            k,
            &[
                "startElement",
                "startConnector",
                "endElement",
                "endConnector",
                "suppressUnitConversion",
            ],
            &format!("{what}: a <ssd:Connection>"),
        )?;
        only_children(
            k,
            &[
                "LinearTransformation",
                "BooleanMappingTransformation",
                "IntegerMappingTransformation",
                "EnumerationMappingTransformation",
            ],
            &format!("{what}: a <ssd:Connection>"),
        )?;
        let end = |element: &str, connector: &str| -> Result<Endpoint> {
            let c = required(k, connector, &format!("{what}: a <ssd:Connection>"))?;
            // An empty element name (OMSimulator writes startElement="") is the system itself,
            // as an absent one is.
            Ok(
                match k.attribute(element).filter(|e| !e.trim().is_empty()) {
                    None => Endpoint::System {
                        connector: format!("{prefix}{c}"),
                    },
                    Some(e) if components.iter().any(|x| x == e) => Endpoint::Component {
                        component: format!("{prefix}{e}"),
                        connector: c.to_string(),
                    },
                    Some(e) if subsystems.iter().any(|x| x == e) => Endpoint::System {
                        connector: format!("{prefix}{e}.{c}"),
                    },
                    Some(e) => bail!(
                        "{what}: a <ssd:Connection> names {element}=\"{e}\", which is no element of this system (it has: {})",
                        components
                            .iter()
                            .chain(subsystems)
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                },
            )
        };
        let start = end("startElement", "startConnector")?;
        let stop = end("endElement", "endConnector")?;
        let label = format!("{what}: connection {start} -> {stop}");
        for e in [&start, &stop] {
            if let Endpoint::System { connector } = e
                && !self
                    .out
                    .system_connectors
                    .iter()
                    .any(|c| &c.name == connector)
            {
                bail!("{label}: {e} is not declared in <ssd:Connectors>");
            }
        }
        Ok(Wire {
            start,
            end: stop,
            transform: transform(k, &label)?,
            suppress_unit_conversion: match k.attribute("suppressUnitConversion") {
                Some(v) => boolean(v, &label)?,
                None => false,
            },
        })
    }

    /// A `source` URI: relative to the SSD (or a plain path), `file:` URIs too; inside an archive
    /// it must not climb out.
    fn resolve(&self, source: &str, what: &str) -> Result<PathBuf> {
        let decoded = uri_path(source, what)?;
        let p = decoded.as_path();
        let full = if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base.join(p)
        };
        if let Some(jail) = self.jail {
            let mut depth = 0i32;
            for part in p.components() {
                match part {
                    std::path::Component::ParentDir => depth -= 1,
                    std::path::Component::Normal(_) => depth += 1,
                    std::path::Component::RootDir | std::path::Component::Prefix(_) => depth = -100,
                    _ => {}
                }
                if depth < 0 {
                    bail!(
                        "{what}: source \"{source}\" points outside the archive ({})",
                        jail.display()
                    );
                }
            }
        }
        Ok(full)
    }

    fn read_xml(&self, source: &str, what: &str) -> Result<(PathBuf, String)> {
        let path = self.resolve(source, what)?;
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{what}: reading {}", path.display()))?;
        Ok((path, text))
    }

    /// Every `ssd:ParameterBinding` of `node`, mapped and prefixed, in document order.
    fn bindings(&mut self, node: Node, what: &str) -> Result<Bound> {
        let mut out = Vec::new();
        let Some(list) = element(node, "ParameterBindings") else {
            return Ok(out);
        };
        only_children(list, &["ParameterBinding"], what)?;
        for b in elements(list, "ParameterBinding") {
            self.order += 1;
            let bw = format!("{what}: a <ssd:ParameterBinding>");
            only_attributes(b, &["type", "source", "sourceBase", "prefix"], &bw)?;
            only_children(b, &["ParameterValues", "ParameterMapping"], &bw)?;
            match b.attribute("type") {
                None | Some("application/x-ssp-parameter-set") => {}
                Some(t) => bail!("{bw}: type=\"{t}\" is not supported (SSP parameter sets only)"),
            }
            if let Some(base) = b.attribute("sourceBase").filter(|b| *b != "SSD") {
                bail!("{bw}: sourceBase=\"{base}\" is not supported (only SSD)");
            }
            let (origin, values) = match (b.attribute("source"), element(b, "ParameterValues")) {
                (Some(_), Some(_)) => bail!("{bw}: both a source and inline ParameterValues"),
                (Some(src), None) => {
                    let (path, text) = self.read_xml(src, &bw)?;
                    let doc = roxmltree::Document::parse(&text).with_context(|| {
                        format!("{bw}: {} is not well-formed XML", path.display())
                    })?;
                    let origin = format!("{}", path.display());
                    let v = parameter_set(doc.root_element(), &origin)?;
                    (origin, v)
                }
                (None, Some(inline)) => {
                    only_children(inline, &["ParameterSet"], &bw)?;
                    let set = element(inline, "ParameterSet")
                        .with_context(|| format!("{bw}: ParameterValues without a ParameterSet"))?;
                    let origin = format!("{what} (inline parameter set)");
                    (origin.clone(), parameter_set(set, &origin)?)
                }
                (None, None) => bail!("{bw}: neither a source nor inline ParameterValues"),
            };
            let mapping = match element(b, "ParameterMapping") {
                None => None,
                Some(m) => Some(self.mapping(m, &bw)?),
            };
            let prefix = b.attribute("prefix").unwrap_or("");
            for (name, value, unit) in values {
                let name = format!("{prefix}{name}");
                let (name, value) = match &mapping {
                    None => (name, value),
                    // With a mapping only the mapped values apply (SSP 1.0).
                    Some(entries) => match entries.iter().find(|e| e.source == name) {
                        Some(e) => (
                            e.target.clone(),
                            apply(&e.transform, value, &format!("{origin}: mapping {name}"))?,
                        ),
                        None => continue,
                    },
                };
                out.push((name, value, unit, origin.clone()));
            }
        }
        Ok(out)
    }

    fn mapping(&self, m: Node, what: &str) -> Result<Vec<MappingEntry>> {
        only_attributes(m, &["type", "source", "sourceBase"], what)?;
        match m.attribute("type") {
            None | Some("application/x-ssp-parameter-mapping") => {}
            Some(t) => bail!("{what}: ParameterMapping type=\"{t}\" is not supported"),
        }
        if let Some(base) = m.attribute("sourceBase").filter(|b| *b != "SSD") {
            bail!("{what}: ParameterMapping sourceBase=\"{base}\" is not supported (only SSD)");
        }
        match m.attribute("source") {
            Some(src) => {
                let (path, text) = self.read_xml(src, what)?;
                let doc = roxmltree::Document::parse(&text).with_context(|| {
                    format!("{what}: {} is not well-formed XML", path.display())
                })?;
                parameter_mapping(doc.root_element(), &path.display().to_string())
            }
            None => {
                only_children(m, &["ParameterMapping"], what)?;
                let inline = element(m, "ParameterMapping")
                    .with_context(|| format!("{what}: an empty <ssd:ParameterMapping>"))?;
                parameter_mapping(inline, &format!("{what} (inline mapping)"))
            }
        }
    }
}

/// The path of a relative or `file:` URI (percent-decoded); other schemes are refused.
pub(super) fn uri_path(source: &str, what: &str) -> Result<PathBuf> {
    if let Some((scheme, _)) = source.split_once(':')
        && scheme.len() > 1
        && scheme != "file"
    {
        bail!("{what}: source \"{source}\": only relative and file: URIs are supported");
    }
    let s = source
        .strip_prefix("file://")
        .or_else(|| source.strip_prefix("file:"))
        .unwrap_or(source);
    Ok(PathBuf::from(percent_decode(s)))
}

fn percent_decode(s: &str) -> String {
    let hex = |b: u8| (b as char).to_digit(16).map(|d| d as u8);
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match (
            bytes[i],
            bytes.get(i + 1).and_then(|&b| hex(b)),
            bytes.get(i + 2).and_then(|&b| hex(b)),
        ) {
            (b'%', Some(hi), Some(lo)) => {
                out.push(hi * 16 + lo);
                i += 3;
            }
            (b, _, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

mod annotations;
#[cfg(test)]
mod tests;

pub use annotations::ANNOTATION_TYPE;
