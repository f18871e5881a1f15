//! From an FMU file to the slave the execution steps: the file checked, unpacked, its model
//! description read, and the implementation of [`Slave`] for its interface instantiated.

use super::cosimulation2::CoSimulation2;
use super::cosimulation3::CoSimulation3;
use super::fmu_calls::{
    CoSimulation2Calls, CoSimulation3Calls, ModelExchangeCalls, ScheduledCalls,
};
use super::fmu2;
use super::fmu3::Fmu3;
use super::model_exchange::ModelExchange;
use super::scheduled::ScheduledExecution;
use super::slave::{Choice, Slave};
use crate::archive;
use crate::system::file_kind::{self, FileKind};
use crate::system::model_description::{FmiVersion, Interface, ModelDescription};
use anyhow::{Context, Result, bail};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// An FMU unpacked and described as a run drives it: its model description read at the sizes
/// its structural parameters are given, narrowed to the interface asked for, and whether an FMI
/// 3.0 Co-Simulation FMU runs in Event Mode. The same for an FMU in this process and in a worker.
pub(super) struct Described {
    pub(super) md: ModelDescription,
    pub(super) event_mode: bool,
    pub(super) library: PathBuf,
    /// The unpacked FMU (its binary and resources), alive as long as the instance.
    pub(super) dir: Arc<tempfile::TempDir>,
    /// The values of the structural parameters that size its arrays.
    pub(super) sizes: HashMap<String, u64>,
}

/// FMU `fmu` of component `name` checked and unpacked into a folder of its own; instances of the
/// same FMU may share it (its binary is then loaded once).
pub(super) fn unpack(name: &str, fmu: &Path) -> Result<Arc<tempfile::TempDir>> {
    if !fmu.exists() {
        bail!(
            "component {name}: FMU file {} does not exist",
            fmu.display()
        );
    }
    let kind = file_kind::kind(fmu).with_context(|| format!("component {name}"))?;
    if kind != FileKind::Fmu {
        bail!(
            "component {name}: {} is {}, not an FMU",
            fmu.display(),
            kind.describe()
        );
    }
    // Other platforms' binaries are never loaded here: not unpacked (they are most of an FMU
    // that ships several).
    let ours = [platform_folder_fmi2().to_string(), platform_folder_fmi3()];
    let wanted = |entry: &Path| {
        let mut parts = entry.components();
        let top = parts.next().map(|c| c.as_os_str());
        let platform = parts.next().map(|c| c.as_os_str().to_string_lossy());
        match (top, platform) {
            (Some(top), Some(platform)) if top == "binaries" && entry.components().count() > 2 => {
                ours.iter().any(|o| *o == platform)
            }
            _ => true,
        }
    };
    let dir = archive::unpack_where(fmu, "cosim-fmu", &wanted)
        .with_context(|| format!("component {name}"))?;
    Ok(Arc::new(dir))
}

/// Component `name` from `fmu` (unpacked in `dir`), through the interface `choice` asks for (`any`:
/// Co-Simulation where the FMU has it, the FMU's own solver, as FMPy and OMSimulator choose). An
/// FMI 3.0 Co-Simulation FMU with Event Mode runs in it where it has clocks (they need it) or where
/// `wants_event_mode` asks for it. FMI 3.0 arrays are sized by the structural parameters `sizes`
/// gives values (from the description as written), the others by their start values.
pub(super) fn describe(
    name: &str,
    fmu: &Path,
    dir: Arc<tempfile::TempDir>,
    choice: Choice,
    wants_event_mode: bool,
    sizes: &dyn Fn(&ModelDescription) -> Result<HashMap<String, u64>>,
) -> Result<Described> {
    let xml =
        std::fs::read_to_string(dir.path().join("modelDescription.xml")).with_context(|| {
            format!(
                "component {name}: {} has no modelDescription.xml",
                fmu.display()
            )
        })?;
    let mut md = ModelDescription::parse(&xml)
        .with_context(|| format!("component {name} ({})", fmu.display()))?;
    let sizes = sizes(&md)?;
    if !sizes.is_empty() {
        let mut listed: Vec<String> = sizes.iter().map(|(n, v)| format!("{n} = {v}")).collect();
        listed.sort();
        log::info!("component {name}: arrays sized by {}", listed.join(", "));
        // The rules are the description's as written (a resized array has no start values).
        let violations = std::mem::take(&mut md.violations);
        md = ModelDescription::parse_sized(&xml, &sizes)
            .with_context(|| format!("component {name} ({})", fmu.display()))?;
        md.violations = violations;
    }
    if let Choice::Only(interface) = choice {
        md.select(interface)
            .with_context(|| format!("component {name} ({})", fmu.display()))?;
    }
    let co_simulation3 =
        md.fmi_version == FmiVersion::V3 && md.interface == Interface::CoSimulation;
    let event_mode = co_simulation3
        && md.capabilities.has_event_mode
        && (wants_event_mode || !md.clocks.is_empty());
    if co_simulation3 && wants_event_mode && !md.capabilities.has_event_mode {
        log::warn!(
            "component {name} ({}): Event Mode asked for, but the FMU has none in Co-Simulation (no hasEventMode=\"true\"): it handles its events inside fmi3DoStep",
            md.model_identifier
        );
    }
    if co_simulation3 && !event_mode {
        md.set_clocked_aside(
            "the FMU has no Event Mode in Co-Simulation (hasEventMode), which cosim activates clocks in",
        );
    }
    let library = binary(name, fmu, dir.path(), &md)?;
    if md.capabilities.needs_execution_tool {
        log::warn!(
            "component {name} ({}): needsExecutionTool=\"true\": the FMU needs its exporting tool installed on this machine",
            md.model_identifier
        );
    }
    Ok(Described {
        md,
        event_mode,
        library,
        dir,
        sizes,
    })
}

/// The described FMU's implementation of [`Slave`], instantiated (on the thread that will make
/// every call to it).
pub(super) fn instantiate(
    name: &str,
    d: Described,
    logging: bool,
) -> Result<(ModelDescription, Box<dyn Slave>)> {
    let slave = match open(name, d.library, d.dir, &d.md, logging, d.event_mode)? {
        Opened::V2(fmu) => slave_of_v2(*fmu, &d.md),
        Opened::V3(fmu) => slave_of_v3(*fmu, &d.md, d.event_mode),
    };
    Ok((d.md, slave?))
}

/// An instance of either version, in this process.
pub(super) enum Opened {
    V2(Box<fmu2::Fmu2>),
    V3(Box<Fmu3>),
}

/// The FMU's binary instantiated for `md`'s interface.
pub(super) fn open(
    name: &str,
    library: PathBuf,
    dir: Arc<tempfile::TempDir>,
    md: &ModelDescription,
    logging: bool,
    event_mode: bool,
) -> Result<Opened> {
    Ok(match md.fmi_version {
        FmiVersion::V2 => Opened::V2(Box::new(fmu2::open(name, &library, dir, md, logging)?)),
        FmiVersion::V3 => Opened::V3(Box::new(Fmu3::open(
            name, &library, dir, md, logging, event_mode,
        )?)),
    })
}

/// The slave of an FMI 2.0 instance (in this process or a worker's) for `md`'s interface.
pub(super) fn slave_of_v2<F>(fmu: F, md: &ModelDescription) -> Result<Box<dyn Slave>>
where
    F: CoSimulation2Calls + ModelExchangeCalls + 'static,
{
    Ok(match md.interface {
        Interface::CoSimulation => Box::new(CoSimulation2::new(fmu)),
        Interface::ModelExchange => Box::new(ModelExchange::new(fmu, md)),
        Interface::ScheduledExecution => {
            bail!("FMI 2.0 has no Scheduled Execution")
        }
    })
}

/// The slave of an FMI 3.0 instance (in this process or a worker's) for `md`'s interface.
pub(super) fn slave_of_v3<F>(
    fmu: F,
    md: &ModelDescription,
    event_mode: bool,
) -> Result<Box<dyn Slave>>
where
    F: CoSimulation3Calls + ScheduledCalls + 'static,
{
    Ok(match md.interface {
        Interface::CoSimulation => Box::new(CoSimulation3::new(fmu, md, event_mode)),
        Interface::ModelExchange => Box::new(ModelExchange::new(fmu, md)),
        Interface::ScheduledExecution => Box::new(ScheduledExecution::new(fmu, md)),
    })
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
