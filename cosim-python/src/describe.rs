//! `inspect(path)`: an FMU's model description, or a system's components, connections, start
//! values and step order, as Python dicts and lists (the package makes objects of them).

use crate::errors::not_ok;
use cosim::inspect::system_view;
use cosim::system::file_kind::{FileKind, kind, read_model_description};
use cosim::system::model_description::ModelDescription;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

fn model<'py>(py: Python<'py>, md: &ModelDescription) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("fmi_version", md.fmi_version.name())?;
    d.set_item("model_name", &md.model_name)?;
    d.set_item("model_identifier", &md.model_identifier)?;
    d.set_item("guid", &md.guid)?;
    d.set_item("generation_tool", &md.generation_tool)?;
    d.set_item("description", &md.description)?;
    let interfaces: Vec<&str> = [
        (md.co_simulation.is_some(), "CoSimulation"),
        (md.model_exchange.is_some(), "ModelExchange"),
        (md.scheduled_execution.is_some(), "ScheduledExecution"),
    ]
    .iter()
    .filter(|(offered, _)| *offered)
    .map(|(_, name)| *name)
    .collect();
    d.set_item("interfaces", interfaces)?;
    let e = &md.default_experiment;
    d.set_item("default_experiment", (e.start, e.stop, e.step, e.tolerance))?;
    let variables = PyList::empty(py);
    for v in &md.variables {
        let var = PyDict::new(py);
        var.set_item("name", &v.name)?;
        var.set_item("value_reference", v.value_reference)?;
        var.set_item("type", v.fmi3_type.map_or(v.var_type.name(), |t| t.name()))?;
        var.set_item("causality", v.causality.name())?;
        var.set_item("variability", v.variability.name())?;
        var.set_item("initial", &v.initial)?;
        var.set_item("start", &v.start)?;
        var.set_item("unit", &v.unit)?;
        var.set_item("description", &v.description)?;
        variables.append(var)?;
    }
    d.set_item("variables", variables)?;
    Ok(d)
}

/// `{"kind": "fmu", "model": {...}}` or `{"kind": "system", "name", "components", "connections",
/// "start_values", "order"}`.
#[pyfunction]
pub fn inspect<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let is_fmu = kind(&path).map_err(|e| not_ok(&e, None))? == FileKind::Fmu;
    if is_fmu {
        let md = read_model_description(&path).map_err(|e| not_ok(&e, None))?;
        d.set_item("kind", "fmu")?;
        d.set_item("model", model(py, &md)?)?;
        return Ok(d);
    }
    let view = py
        .detach(|| system_view(&path))
        .map_err(|e| not_ok(&e, None))?;
    d.set_item("kind", "system")?;
    d.set_item("name", &view.system.name)?;
    let components = PyList::empty(py);
    for (c, md) in view.system.components.iter().zip(&view.models) {
        let cd = PyDict::new(py);
        cd.set_item("name", &c.name)?;
        cd.set_item("fmu", &c.fmu)?;
        cd.set_item("implementation", &c.implementation)?;
        cd.set_item("model", model(py, md)?)?;
        components.append(cd)?;
    }
    d.set_item("components", components)?;
    let connections = PyList::empty(py);
    for k in &view.resolved.connections {
        let transform =
            (k.transform != cosim::system::Transform::None).then(|| k.transform.describe());
        let units = k.unit_conversion.map(|u| (u.factor, u.offset));
        connections.append((
            format!("{}.{}", k.from.0, k.from.1),
            format!("{}.{}", k.to.0, k.to.1),
            transform,
            units,
        ))?;
    }
    d.set_item("connections", connections)?;
    let starts = PyList::empty(py);
    for s in &view.resolved.starts {
        starts.append((
            format!("{}.{}", s.component, s.variable),
            s.value.to_string(),
            &s.origin,
        ))?;
    }
    d.set_item("start_values", starts)?;
    let order = PyList::empty(py);
    for ((stage, is_loop), through) in view.stages.iter().zip(&view.loop_paths) {
        let names: Vec<&str> = stage
            .iter()
            .map(|&i| view.system.components[i].name.as_str())
            .collect();
        order.append((names, *is_loop, through))?;
    }
    d.set_item("order", order)?;
    Ok(d)
}
