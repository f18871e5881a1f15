//! Any file given to `cosim` loaded as a system: an SSP archive or SSD file as it is, one FMU on
//! its own as a system of one component (as `fmpy simulate` runs it), and its default step.

use super::file_kind::{FileKind, kind, model_description_in};
use super::model_description::{Interface, ModelDescription};
use super::{Component, SystemStructure, osp, ssp};
use crate::execution::Choice;
use anyhow::Result;
use std::path::Path;

/// What was loaded: a system, or one FMU wrapped as a system of one instance.
pub struct Loaded {
    pub structure: SystemStructure,
    /// For one FMU: its instance name (bare variable names refer to it) and its model description.
    pub single: Option<(String, ModelDescription)>,
}

/// An FMU, an SSP archive or an SSD file, whichever `path` holds.
pub fn load(path: &Path) -> Result<Loaded> {
    match kind(path)? {
        FileKind::Fmu => {}
        FileKind::Osp | FileKind::Ssp | FileKind::Ssd => {
            return Ok(Loaded {
                structure: load_system(path)?,
                single: None,
            });
        }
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
            solver: None,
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

/// A system file (SSP archive, SSD file or OSP configuration) as it is; an FMU is refused.
pub fn load_system(path: &Path) -> Result<SystemStructure> {
    match super::file_kind::require_system(path)? {
        FileKind::Osp => osp::load(path),
        _ => ssp::load(path),
    }
}

/// A system's communication step where neither the run nor the system gives one.
pub const SYSTEM_STEP: f64 = 0.01;

impl Loaded {
    /// The run's stop time: `given`, else the system's (the model's DefaultExperiment) stopTime,
    /// else for one FMU start + 1 s (as `fmpy simulate`).
    pub fn stop_time(&self, given: Option<f64>, path: &Path) -> Result<f64> {
        match (given.or(self.structure.stop_time), &self.single) {
            (Some(s), _) => Ok(s),
            (None, Some(_)) => Ok(self.structure.start_time + 1.0),
            (None, None) => anyhow::bail!(
                "no stop time given and {} has no DefaultExperiment stopTime",
                path.display()
            ),
        }
    }

    /// The run's communication step: `given`, else for one FMU [`default_step`] through the
    /// interface it runs through (as `interfaces`, the run's `--interface` choices, pick it, else
    /// its own), else the system's (OSP `BaseStepSize`, ECCO's first step), else [`SYSTEM_STEP`].
    pub fn step_size(&self, given: Option<f64>, stop: f64, interfaces: &[(String, Choice)]) -> f64 {
        match (given, &self.single) {
            (Some(h), _) => h,
            (None, Some((instance, md))) => {
                let chosen = interfaces.iter().find(|(n, _)| n == instance);
                let interface = match chosen {
                    Some((_, Choice::Only(interface))) => *interface,
                    _ => md.interface,
                };
                default_step(md, interface, self.structure.start_time, stop)
            }
            (None, None) => self.structure.step_size.unwrap_or(SYSTEM_STEP),
        }
    }

    /// A column's name as the user sees it: one FMU's without its instance (as fmpy writes it).
    pub fn column_name<'c>(&self, column: &'c str) -> &'c str {
        match &self.single {
            Some((instance, _)) => column
                .strip_prefix(instance.as_str())
                .and_then(|c| c.strip_prefix('.'))
                .unwrap_or(column),
            None => column,
        }
    }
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
