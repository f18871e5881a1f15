//! From an FMU file to the slave the execution steps: the file checked, unpacked, its model
//! description read, and the implementation of [`Slave`] for its interface instantiated.

use super::cosimulation::CoSimulation2;
use super::cosimulation3::CoSimulation3;
use super::fmu2;
use super::fmu3::Fmu3;
use super::model_exchange::ModelExchange;
use super::slave::{Choice, Slave};
use crate::fmi2::archive;
use crate::system::files::{self, FileKind};
use crate::system::model_description::{FmiVersion, Interface, ModelDescription};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// Component `name` from `fmu`, through the interface `choice` asks for (`any`: Co-Simulation
/// where the FMU has it, the FMU's own solver, as FMPy and OMSimulator choose).
pub(super) fn load(
    name: &str,
    fmu: &Path,
    choice: Choice,
    logging: bool,
) -> Result<(ModelDescription, Box<dyn Slave>)> {
    if !fmu.exists() {
        bail!(
            "component {name}: FMU file {} does not exist",
            fmu.display()
        );
    }
    let kind = files::kind(fmu).with_context(|| format!("component {name}"))?;
    if kind != FileKind::Fmu {
        bail!(
            "component {name}: {} is {}, not an FMU",
            fmu.display(),
            kind.describe()
        );
    }
    let dir = archive::unpack(fmu, "cosim-fmu").with_context(|| format!("component {name}"))?;
    let xml =
        std::fs::read_to_string(dir.path().join("modelDescription.xml")).with_context(|| {
            format!(
                "component {name}: {} has no modelDescription.xml",
                fmu.display()
            )
        })?;
    let md = ModelDescription::parse(&xml)
        .with_context(|| format!("component {name} ({})", fmu.display()))?;
    let mut md = md;
    if let Choice::Only(interface) = choice {
        md.select(interface)
            .with_context(|| format!("component {name} ({})", fmu.display()))?;
    }
    if md.fmi_version == FmiVersion::V3 && md.interface == Interface::CoSimulation {
        md.set_clocked_aside(
            "cosim activates clocks in Model Exchange only, and runs FMI 3.0 Co-Simulation without Event Mode",
        );
    }
    let library = binary(name, fmu, dir.path(), &md)?;
    if md.capabilities.needs_execution_tool {
        log::warn!(
            "component {name} ({}): needsExecutionTool=\"true\": the FMU needs its exporting tool installed on this machine",
            md.model_identifier
        );
    }
    let slave: Box<dyn Slave> = match (md.fmi_version, md.interface) {
        (FmiVersion::V2, Interface::CoSimulation) => Box::new(CoSimulation2::new(fmu2::open(
            name, &library, dir, &md, logging,
        )?)),
        (FmiVersion::V2, Interface::ModelExchange) => {
            let fmu = fmu2::open(name, &library, dir, &md, logging)?;
            Box::new(ModelExchange::new(fmu, &md))
        }
        (FmiVersion::V3, Interface::CoSimulation) => Box::new(CoSimulation3::new(Fmu3::open(
            name, &library, dir, &md, logging,
        )?)),
        (FmiVersion::V3, Interface::ModelExchange) => {
            let fmu = Fmu3::open(name, &library, dir, &md, logging)?;
            Box::new(ModelExchange::new(fmu, &md))
        }
    };
    Ok((md, slave))
}

/// The binary of the unpacked FMU for this platform, in the folder its FMI version names.
fn binary(name: &str, fmu: &Path, dir: &Path, md: &ModelDescription) -> Result<PathBuf> {
    let folder = match md.fmi_version {
        FmiVersion::V2 => platform_folder_fmi2().to_string(),
        FmiVersion::V3 => platform_folder_fmi3(),
    };
    let library = dir.join("binaries").join(folder).join(format!(
        "{}{}",
        md.model_identifier,
        std::env::consts::DLL_SUFFIX
    ));
    if !library.exists() {
        bail!(
            "component {name}: {} has no binary for this platform ({})",
            fmu.display(),
            library.strip_prefix(dir).unwrap_or(&library).display()
        );
    }
    Ok(library)
}

fn platform_folder_fmi2() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("windows", "x86") => "win32",
        ("windows", _) => "win64",
        ("macos", _) => "darwin64",
        ("linux", "x86") => "linux32",
        _ => "linux64",
    }
}

/// FMI 3.0's `<arch>-<os>` platform tuple.
fn platform_folder_fmi3() -> String {
    let os = match std::env::consts::OS {
        "macos" => "darwin",
        other => other,
    };
    format!("{}-{os}", std::env::consts::ARCH)
}
