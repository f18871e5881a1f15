//! `sphere_cosim._native`: the cosim engine for Python. The Python package around it
//! (`python/sphere_cosim`) gives it FMPy's habits: numpy results, pandas sweeps, Dask.

mod describe;
mod errors;
mod record;
mod settings;
mod simulation;
mod sweep;

use cosim::execution::isolated::WorkerArgs;
use errors::{CosimError, error, not_ok};
use pyo3::prelude::*;

/// The worker of isolated FMUs: `python -m sphere_cosim._worker` serves one instance over its
/// standard streams until its master is done.
#[pyfunction]
#[pyo3(signature = (region=None, spin=None))]
fn serve_worker(region: Option<i32>, spin: Option<String>) -> PyResult<()> {
    let spin = spin
        .map(|s| s.parse())
        .transpose()
        .map_err(|e: String| error(&e, None))?;
    cosim::execution::isolated::worker_main(WorkerArgs { region, spin })
        .map_err(|e| not_ok(&e, None))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Warnings (an FMU's, the engine's) to stderr, as `cosim run` without -q; COSIM_LOG overrides.
    cosim::logging::init(0);
    m.add("CosimError", m.py().get_type::<CosimError>())?;
    m.add("KEYWORDS", settings::KEYWORDS.to_vec())?;
    m.add_class::<simulation::Simulation>()?;
    m.add_function(wrap_pyfunction!(describe::inspect, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(serve_worker, m)?)?;
    Ok(())
}
