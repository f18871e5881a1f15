//! What a file given to `cosim` is, told by its content rather than its name, and one FMU run on
//! its own as a system of one component (as `fmpy simulate` runs it).

use super::model_description::{Interface, ModelDescription};
use super::{Component, SystemStructure, ssp};
use anyhow::{Context, Result, bail};
use std::io::Read;
use std::path::Path;

/// What a file given to `cosim` holds, told by its content, not its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A zip archive with modelDescription.xml at its root.
    Fmu,
    /// A zip archive with SystemStructure.ssd at its root.
    Ssp,
    /// An XML file whose root element is ssd:SystemStructureDescription.
    Ssd,
}

impl FileKind {
    /// For messages: what the file is.
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::Fmu => "an FMU (a zip archive with modelDescription.xml)",
            FileKind::Ssp => "an SSP archive (a zip archive with SystemStructure.ssd)",
            FileKind::Ssd => "an SSD file (XML, <ssd:SystemStructureDescription>)",
        }
    }
}

/// The root element's local name of an XML text, or why it is not XML.
fn xml_root(text: &str) -> Result<String, roxmltree::Error> {
    let doc = roxmltree::Document::parse(text)?;
    Ok(doc.root_element().tag_name().name().to_string())
}

/// What `path` holds; a file of none of the three kinds gets a message saying what it is.
pub fn kind(path: &Path) -> Result<FileKind> {
    if !path.exists() {
        bail!("{} does not exist", path.display());
    }
    if path.is_dir() {
        bail!(
            "{} is a folder, not an FMU, SSP or SSD file",
            path.display()
        );
    }
    let mut head = [0u8; 4];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .with_context(|| format!("opening {}", path.display()))?;
    if head[..n] == *b"PK\x03\x04" || head[..n] == *b"PK\x05\x06" {
        let zip = zip::ZipArchive::new(std::fs::File::open(path)?).with_context(|| {
            format!(
                "{} starts like a zip archive but is not a readable one",
                path.display()
            )
        })?;
        let has = |name: &str| zip.index_for_name(name).is_some();
        return match (has("modelDescription.xml"), has("SystemStructure.ssd")) {
            (true, _) => Ok(FileKind::Fmu),
            (false, true) => Ok(FileKind::Ssp),
            (false, false) => bail!(
                "{} is a zip archive with neither modelDescription.xml (an FMU) nor SystemStructure.ssd (an SSP archive) at its root",
                path.display()
            ),
        };
    }
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let Ok(text) = std::str::from_utf8(&bytes) else {
        bail!(
            "{} is binary data, neither XML nor a zip archive: expected an FMU (.fmu), an SSP archive (.ssp) or an SSD file (.ssd)",
            path.display()
        );
    };
    match xml_root(text).as_deref() {
        Ok("SystemStructureDescription") => Ok(FileKind::Ssd),
        Ok("fmiModelDescription") => bail!(
            "{} is a bare model description: cosim runs an FMU, the zip archive of modelDescription.xml with its binaries",
            path.display()
        ),
        Ok(other) => bail!(
            "{} is XML with the root element <{other}>: expected an SSD file (<ssd:SystemStructureDescription>)",
            path.display()
        ),
        Err(e) => bail!(
            "{} is text but not well-formed XML ({e}): expected an FMU, an SSP archive or an SSD file",
            path.display()
        ),
    }
}

/// A system file (SSP or SSD); anything else, an FMU included, is refused saying what it is.
pub fn require_system(path: &Path) -> Result<FileKind> {
    match kind(path)? {
        FileKind::Fmu => bail!(
            "{} is {}, not a system: expected an SSP archive (.ssp) or an SSD file (.ssd)",
            path.display(),
            FileKind::Fmu.describe()
        ),
        k => Ok(k),
    }
}

/// An FMU's modelDescription.xml, read from the archive without unpacking it.
pub fn read_model_description(fmu: &Path) -> Result<ModelDescription> {
    if kind(fmu)? != FileKind::Fmu {
        bail!("{} is not an FMU", fmu.display());
    }
    model_description_in(fmu)
}

/// The model description of a file already known to be an FMU.
pub(crate) fn model_description_in(fmu: &Path) -> Result<ModelDescription> {
    ModelDescription::parse(&model_description_text(fmu)?)
        .with_context(|| fmu.display().to_string())
}

/// The text of an FMU's modelDescription.xml.
pub fn model_description_text(fmu: &Path) -> Result<String> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu)?)?;
    let mut text = String::new();
    zip.by_name("modelDescription.xml")?
        .read_to_string(&mut text)
        .with_context(|| format!("{}: reading modelDescription.xml", fmu.display()))?;
    Ok(text)
}

/// What was loaded: a system, or one FMU wrapped as a system of one instance.
pub struct Loaded {
    pub structure: SystemStructure,
    /// For one FMU: its instance name (bare variable names refer to it) and its model description.
    pub single: Option<(String, ModelDescription)>,
}

/// An FMU, an SSP archive or an SSD file, whichever `path` holds.
pub fn load(path: &Path) -> Result<Loaded> {
    if kind(path)? != FileKind::Fmu {
        return Ok(Loaded {
            structure: ssp::load(path)?,
            single: None,
        });
    }
    let md = model_description_in(path)?;
    let instance = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| md.model_name.clone());
    let structure = SystemStructure {
        name: md.model_name.clone(),
        components: vec![Component {
            name: instance.clone(),
            fmu: path.to_path_buf(),
            implementation: "any".to_string(),
            connectors: Vec::new(),
        }],
        start_time: md.default_experiment.start.unwrap_or(0.0),
        stop_time: md.default_experiment.stop,
        ..SystemStructure::default()
    };
    Ok(Loaded {
        structure,
        single: Some((instance, md)),
    })
}

/// The communication step for one FMU alone run through `interface`, as `fmpy simulate` picks its
/// output interval where none is given: for Co-Simulation the FMU's `fixedInternalStepSize` (FMI 3.0) or else the
/// model's `stepSize`, doubled while the run would take more than 1000 steps; without either, a
/// round interval giving 500 to 1000 steps.
pub fn default_step(md: &ModelDescription, interface: Interface, start: f64, stop: f64) -> f64 {
    let span = stop - start;
    // FMPy's order for Co-Simulation: the FMU's fixed internal step, then the model's step.
    let fixed = md
        .co_simulation
        .as_ref()
        .filter(|_| interface == Interface::CoSimulation)
        .and_then(|cs| cs.capabilities.fixed_internal_step_size);
    match fixed.or(md.default_experiment.step) {
        Some(step) if step > 0.0 && step.is_finite() => {
            let mut h = step;
            while span / h > 1000.0 {
                h *= 2.0;
            }
            h
        }
        _ => round_interval(span),
    }
}

/// FMPy's `auto_interval`: 10^(round(log10 t) - 3), scaled into 500 to 1000 steps.
fn round_interval(span: f64) -> f64 {
    let span = if span > 0.0 { span } else { 1.0 };
    let h = 10f64.powf(span.log10().round() - 3.0);
    let n = span / h;
    if n >= 2500.0 {
        h * 5.0
    } else if n >= 2000.0 {
        h * 4.0
    } else if n >= 1000.0 {
        h * 2.0
    } else if n <= 200.0 {
        h / 5.0
    } else if n <= 250.0 {
        h / 4.0
    } else if n <= 500.0 {
        h / 2.0
    } else {
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CS: Interface = Interface::CoSimulation;

    fn md(experiment: &str) -> ModelDescription {
        ModelDescription::parse(&format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><CoSimulation modelIdentifier="m"/>{experiment}<ModelVariables/></fmiModelDescription>"#
        ))
        .unwrap()
    }

    #[test]
    fn the_step_is_fmpys_output_interval() {
        // The model's step while it gives at most 1000 steps, doubled beyond.
        let bouncing = md(r#"<DefaultExperiment startTime="0" stopTime="3" stepSize="1e-2"/>"#);
        assert_eq!(default_step(&bouncing, CS, 0.0, 3.0), 0.01);
        let vdp = md(r#"<DefaultExperiment stopTime="20" stepSize="1e-2"/>"#);
        assert_eq!(default_step(&vdp, CS, 0.0, 20.0), 0.02);
        // Without one: 500 to 1000 round steps (FMPy's auto_interval).
        let none = md("");
        assert_eq!(default_step(&none, CS, 0.0, 1.0), 0.002);
        assert_eq!(default_step(&none, CS, 0.0, 2.0), 0.004);
        assert_eq!(default_step(&none, CS, 0.0, 10.0), 0.02);
        assert_eq!(none.default_experiment, Default::default());
    }

    #[test]
    fn an_fmi3_fixed_internal_step_comes_first_for_co_simulation_only() {
        let fixed = ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
            <ModelExchange modelIdentifier="m"/>
            <CoSimulation modelIdentifier="m" fixedInternalStepSize="0.1"/>
            <DefaultExperiment stopTime="2" stepSize="0.004"/><ModelVariables/></fmiModelDescription>"#,
        )
        .unwrap();
        assert_eq!(default_step(&fixed, CS, 0.0, 2.0), 0.1);
        assert_eq!(
            default_step(&fixed, Interface::ModelExchange, 0.0, 2.0),
            0.004
        );
    }
}
