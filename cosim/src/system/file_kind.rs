//! What a file given to `cosim` is, told by its content rather than its name, and an FMU's model
//! description read from its archive.

use super::model_description::ModelDescription;
use anyhow::{Context, Result, bail};
use std::io::Read;
use std::path::Path;

/// The file name libcosim looks for in a folder given as the configuration.
pub const OSP_FILE_NAME: &str = "OspSystemStructure.xml";

/// What a file given to `cosim` holds, told by its content, not its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A zip archive with modelDescription.xml at its root.
    Fmu,
    /// A zip archive with SystemStructure.ssd at its root.
    Ssp,
    /// An XML file whose root element is ssd:SystemStructureDescription.
    Ssd,
    /// An OSP system configuration: `OspSystemStructure.xml` (libcosim's), or a folder holding it.
    Osp,
}

impl FileKind {
    /// For messages: what the file is.
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::Fmu => "an FMU (a zip archive with modelDescription.xml)",
            FileKind::Ssp => "an SSP archive (a zip archive with SystemStructure.ssd)",
            FileKind::Ssd => "an SSD file (XML, <ssd:SystemStructureDescription>)",
            FileKind::Osp => "an OSP system configuration (XML, <OspSystemStructure>)",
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
        if path.join(OSP_FILE_NAME).is_file() {
            return Ok(FileKind::Osp);
        }
        bail!(
            "{} is a folder without an {}, not an FMU, SSP or SSD file",
            path.display(),
            OSP_FILE_NAME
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
        Ok("OspSystemStructure") => Ok(FileKind::Osp),
        Ok("fmiModelDescription") => bail!(
            "{} is a bare model description: cosim runs an FMU, the zip archive of modelDescription.xml with its binaries",
            path.display()
        ),
        Ok(other) => bail!(
            "{} is XML with the root element <{other}>: expected an SSD file (<ssd:SystemStructureDescription>) or an OSP configuration (<OspSystemStructure>)",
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
            "{} is {}, not a system: expected an SSP archive (.ssp), an SSD file (.ssd) or an OSP configuration (OspSystemStructure.xml)",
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
