//! `sweep`: cases of start values over one system on worker threads, each thread loading the
//! system once and resetting its FMUs between cases (as `cosim sweep`); outcomes in the cases'
//! order. Ctrl-C stops the workers between steps.

use crate::errors::{OnThisThread, error, not_ok};
use crate::record::Recorder;
use crate::settings::Settings;
use crate::simulation::Simulation;
use cosim::execution::isolated::{FaultKind, WorkerFault};
use cosim::execution::{Observer, Override};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Duration;

/// How a case ended: its recording, or its status and message.
type Outcome = Result<Recorder, (&'static str, String)>;

fn status_of(e: &anyhow::Error) -> &'static str {
    match e.downcast_ref::<WorkerFault>().map(|f| f.kind) {
        Some(FaultKind::Timeout) => "timeout",
        Some(FaultKind::Crashed) => "crashed",
        Some(FaultKind::Lost) => "lost",
        None => "error",
    }
}

/// Set once Ctrl-C is seen: the workers stop between steps.
struct Stop(AtomicBool);

/// One case on a loaded simulation (`fresh`: just built, no reset needed).
fn run_case(
    sim: &mut Simulation,
    fresh: bool,
    starts: &[Override],
    stop: &Stop,
) -> anyhow::Result<Option<Recorder>> {
    let (execution, recorder) = sim.parts();
    if !fresh {
        execution.reset()?;
    }
    execution.set_overrides(starts)?;
    recorder.clear();
    let (stop_time, step) = sim.times();
    let (execution, recorder) = sim.parts();
    let mut stepping = execution.begin(stop_time, step)?;
    let mut k = 0u32;
    while execution.advance(&mut stepping, Some(recorder as &mut dyn Observer))? {
        k = k.wrapping_add(1);
        if k.is_multiple_of(64) && stop.0.load(Ordering::Relaxed) {
            return Ok(None);
        }
    }
    execution.end(&stepping, None)?;
    Ok(Some(recorder.take()))
}

/// One worker: cases taken in turn from `next` until none are left (or Ctrl-C).
fn worker(
    path: &std::path::Path,
    settings: &Settings,
    cases: &[Vec<Override>],
    next: &AtomicUsize,
    outcomes: &[Mutex<Option<Outcome>>],
    stop: &Stop,
    names: &Mutex<Option<Vec<String>>>,
) {
    let mut loaded: Option<Simulation> = None;
    loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= cases.len() || stop.0.load(Ordering::Relaxed) {
            return;
        }
        let fresh = loaded.is_none();
        let outcome = match loaded
            .take()
            .map_or_else(|| Simulation::build(path.to_path_buf(), settings), Ok)
        {
            Err(e) => Err((status_of(&e), format!("{e:#}"))),
            Ok(mut sim) => {
                names
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert_with(|| sim.column_names());
                let starts: Vec<Override> = sim
                    .base_overrides()
                    .iter()
                    .chain(&cases[i])
                    .cloned()
                    .collect();
                match run_case(&mut sim, fresh, &starts, stop) {
                    Ok(Some(recording)) => {
                        loaded = Some(sim);
                        Ok(recording)
                    }
                    Ok(None) => return,
                    // A failed case's FMUs are in no state to reset: the next loads anew.
                    Err(e) => Err((status_of(&e), format!("{e:#}"))),
                }
            }
        };
        *outcomes[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(outcome);
    }
}

/// `(columns, [(status, message, data)])`: the recorded columns (None if no case loaded), and per
/// case in the cases' order: data is the last row (`full=False`) or every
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
    // The cases' start values in the engine's form, checked by name when each case runs.
    let single = cosim::system::files::load(&path)
        .map_err(|e| not_ok(&e, None))?
        .single
        .map(|(instance, _)| instance);
    let mut parsed = Vec::with_capacity(cases.len());
    for case in &cases {
        let mut starts = Vec::new();
        for (name, value) in case.iter() {
            let name: String = name.extract()?;
            let text = crate::settings::value_text(&value).map_err(|e| not_ok(&e, None))?;
            let full_name = Settings::full_name(&name, single.as_deref());
            let o = format!("{full_name}={text}")
                .parse::<Override>()
                .map_err(|e| error(&format!("case {name}: {e}"), None))?;
            starts.push(o);
        }
        parsed.push(starts);
    }
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, parsed.len().max(1));
    let shared = Arc::new((
        path,
        settings,
        parsed,
        AtomicUsize::new(0),
        (0..cases.len())
            .map(|_| Mutex::new(None))
            .collect::<Vec<_>>(),
        Stop(AtomicBool::new(false)),
        Mutex::new(None),
    ));
    let (done_tx, done_rx) = mpsc::channel::<()>();
    let handles: Vec<_> = (0..jobs)
        .map(|_| {
            let shared = Arc::clone(&shared);
            let done = done_tx.clone();
            std::thread::spawn(move || {
                let (path, settings, cases, next, outcomes, stop, names) = &*shared;
                worker(path, settings, cases, next, outcomes, stop, names);
                let _ = done.send(());
            })
        })
        .collect();
    drop(done_tx);
    let mut finished = 0;
    let mut interrupted = None;
    while finished < jobs {
        let rx = OnThisThread(&done_rx);
        let waited = py.detach(move || rx.into_inner().recv_timeout(Duration::from_millis(50)));
        match waited {
            Ok(()) => finished += 1,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if interrupted.is_none()
                    && let Err(e) = py.check_signals()
                {
                    shared.5.0.store(true, Ordering::Relaxed);
                    interrupted = Some(e);
                }
            }
        }
    }
    for h in handles {
        let joined = py.detach(|| h.join());
        if joined.is_err() {
            return Err(error("internal: a sweep worker panicked", None));
        }
    }
    if let Some(e) = interrupted {
        return Err(e);
    }
    let list = PyList::empty(py);
    for slot in &shared.4 {
        let outcome = slot.lock().unwrap_or_else(|p| p.into_inner()).take();
        match outcome {
            Some(Ok(recording)) => {
                let data = if full {
                    recording.to_python(py)?.into_any()
                } else {
                    recording.last_row(py)?.into_any()
                };
                list.append(("ok", py.None(), data))?;
            }
            Some(Err((status, message))) => list.append((status, message, py.None()))?,
            None => list.append(("error", "not run", py.None()))?,
        }
    }
    let names = shared.6.lock().unwrap_or_else(|p| p.into_inner()).take();
    Ok((names, list))
}
