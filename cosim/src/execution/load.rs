//! From an FMU file to the slave the execution steps: the file checked, unpacked, its model
//! description read, and the implementation of [`Slave`] for its interface instantiated.

use super::cosimulation::CoSimulation2;
use super::fmu2;
use super::model_exchange::ModelExchange2;
use super::slave::{Choice, Slave};
use crate::fmi2::archive;
use crate::system::files::{self, FileKind};
use crate::system::model_description::{Interface, ModelDescription};
use anyhow::{Context, Result, bail};
use std::path::Path;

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
    let interface = match choice {
        Choice::Any => None,
        Choice::Only(interface) => Some(interface),
    };
    let (md, fmu) = fmu2::open(name, fmu, dir, md, interface, logging)?;
    let slave: Box<dyn Slave> = match md.interface {
        Interface::CoSimulation => Box::new(CoSimulation2::new(fmu)),
        Interface::ModelExchange => Box::new(ModelExchange2::new(fmu, &md)),
    };
    Ok((md, slave))
}
