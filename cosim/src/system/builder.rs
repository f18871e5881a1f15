//! A system built in code, without an SSP: components, connections and start values by name.

use super::{Assignment, Component, Endpoint, SystemStructure, Transform, Value, Wire};
use anyhow::{Context, Result};
use std::path::PathBuf;

/// `instance.variable` split at the first dot (an instance built in code has none in its name).
fn endpoint(name: &str) -> Result<Endpoint> {
    let (component, connector) = name
        .split_once('.')
        .with_context(|| format!("`{name}`: expected INSTANCE.VARIABLE"))?;
    Ok(Endpoint::Component {
        component: component.to_string(),
        connector: connector.to_string(),
    })
}

impl SystemStructure {
    /// An empty system, to be filled with [`component`](Self::component),
    /// [`connect`](Self::connect) and [`start`](Self::start).
    pub fn new(name: &str) -> SystemStructure {
        SystemStructure {
            name: name.to_string(),
            ..SystemStructure::default()
        }
    }

    /// The FMU file `fmu` as instance `name`, through Co-Simulation where it has it (else Model
    /// Exchange), as an SSP component with `implementation="any"`.
    pub fn component(&mut self, name: &str, fmu: impl Into<PathBuf>) -> &mut SystemStructure {
        self.component_through(name, fmu, "any")
    }

    /// As [`component`](Self::component), through `implementation` (`CoSimulation`,
    /// `ModelExchange` or `any`, as SSP names them).
    pub fn component_through(
        &mut self,
        name: &str,
        fmu: impl Into<PathBuf>,
        implementation: &str,
    ) -> &mut SystemStructure {
        self.components.push(Component {
            name: name.to_string(),
            fmu: fmu.into(),
            implementation: implementation.to_string(),
            connectors: Vec::new(),
            solver: None,
        });
        self
    }

    /// Output `from` feeds input `to`, both `instance.variable`; checked against the FMUs when the
    /// execution is built.
    pub fn connect(&mut self, from: &str, to: &str) -> Result<&mut SystemStructure> {
        self.wires.push(Wire {
            start: endpoint(from)?,
            end: endpoint(to)?,
            transform: Transform::None,
            suppress_unit_conversion: false,
        });
        Ok(self)
    }

    /// A start value for `instance.variable`, set before initialization.
    pub fn start(&mut self, variable: &str, value: Value) -> Result<&mut SystemStructure> {
        self.assignments.push(Assignment {
            target: endpoint(variable)?,
            value,
            unit: None,
            level: 0,
            origin: "set in code".to_string(),
        });
        Ok(self)
    }
}
