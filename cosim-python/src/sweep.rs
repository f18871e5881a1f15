//! `sweep`: cases of start values over one system on the engine's sweep runner (each thread
//! loads the system once and resets its FMUs between cases, as `cosim sweep`); outcomes in the
//! cases' order. Ctrl-C stops the cases between steps.

use crate::errors::{OnThisThread, error, not_ok};
use crate::record::Recorder;
use crate::settings::Settings;
use crate::simulation::{column_names, run_times};
use cosim::execution::{Observer, Override};
use cosim::sweep::{Loading, Runner, status_of};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A case left when Ctrl-C was seen.
#[derive(Debug)]
struct Interrupted;

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted")
    }
}

impl std::error::Error for Interrupted {}

/// One case: the shared and the case's start values, the run to `stop_time` at `step` recorded.
fn run_case(
    loading: &mut Loading,
    starts: &[Override],
    (stop_time, step): (f64, f64),
    stop: &AtomicBool,
) -> anyhow::Result<Recorder> {
    let Loading {
        execution, loaded, ..
    } = loading;
    execution.set_overrides(starts)?;
    let mut recorder = Recorder::new(column_names(loaded, execution), execution.column_kinds());
    let mut stepping = execution.begin(stop_time, step)?;
    recorder.reserve(stepping.steps() + 1);
    let mut k = 0u32;
    while execution.advance(&mut stepping, Some(&mut recorder as &mut dyn Observer))? {
        k = k.wrapping_add(1);
        if k.is_multiple_of(64) && stop.load(Ordering::Relaxed) {
            return Err(Interrupted.into());
        }
    }
    execution.end(&stepping, None)?;
    Ok(recorder)
}

/// `(columns, [(status, message, data)])`: the recorded columns (None if no case ran), and per
/// case in the cases' order its status, message, and data: the last row (`full=False`) or every
/// column of the run (`full=True`, as `Simulation.columns_data`), None where the case failed.
#[pyfunction]
#[pyo3(signature = (path, cases, jobs=None, full=false, **settings))]
pub fn sweep<'py>(
    py: Python<'py>,
    path: PathBuf,
    cases: Vec<Bound<'py, PyDict>>,
    jobs: Option<usize>,
    full: bool,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Option<Vec<String>>, Bound<'py, PyList>)> {
    let settings = Settings::from_kwargs(settings).map_err(|e| not_ok(&e, None))?;
    // Read once here for the names and times every case shares (each runner thread loads its own).
    let loaded = cosim::system::files::load(&path).map_err(|e| not_ok(&e, None))?;
    let single = loaded.single.as_ref().map(|(instance, _)| instance.clone());
    let options = settings
        .options(single.as_deref())
        .map_err(|e| not_ok(&e, None))?;
    let times = run_times(&loaded, &settings, &options, &path).map_err(|e| not_ok(&e, None))?;
    drop(loaded);
    // Each case: the settings' start values, then its own (later ones win).
    let mut starts = Vec::with_capacity(cases.len());
    for case in &cases {
        let mut these = options.overrides.clone();
        for (name, value) in case.iter() {
            let name: String = name.extract()?;
            let text = crate::settings::value_text(&value).map_err(|e| not_ok(&e, None))?;
            let full_name = Settings::full_name(&name, single.as_deref());
            let o = format!("{full_name}={text}")
                .parse::<Override>()
                .map_err(|e| error(&format!("case {name}: {e}"), None))?;
            these.push(o);
        }
        starts.push(these);
    }
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, starts.len().max(1));
    let runner = Runner::new(jobs, options).map_err(|e| not_ok(&e, None))?;
    let stop = AtomicBool::new(false);
    let each = |loading: &mut Loading, case: &Vec<Override>| run_case(loading, case, times, &stop);
    let mut interrupted = None;
    let work = OnThisThread((&runner, &path, &starts, &each, &stop, &mut interrupted));
    let outcomes = py.detach(move || {
        let (runner, path, starts, each, stop, interrupted) = work.into_inner();
        std::thread::scope(|scope| {
            let cases = scope.spawn(|| runner.run(path, starts, each, &|| {}));
            // Ctrl-C is seen on this (the main) thread only: looked for while the cases run.
            while !cases.is_finished() {
                std::thread::sleep(Duration::from_millis(20));
                if interrupted.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    stop.store(true, Ordering::Relaxed);
                    *interrupted = Some(e);
                }
            }
            cases.join()
        })
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    let outcomes = outcomes.map_err(|_| error("internal: the sweep's runner panicked", None))?;
    let list = PyList::empty(py);
    let mut names = None;
    for outcome in outcomes {
        match outcome {
            Ok(recording) => {
                names.get_or_insert_with(|| recording.names.clone());
                let data = if full {
                    recording.to_python(py)?.into_pyobject(py)?.into_any()
                } else {
                    recording.last_row(py)?.into_any()
                };
                list.append(("ok", py.None(), data))?;
            }
            Err(e) => list.append((status_of(&e), format!("{e:#}"), py.None()))?,
        }
    }
    Ok((names, list))
}
