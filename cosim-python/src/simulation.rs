//! `Simulation`: a system (or one FMU) built from a file, stepped from Python with the exchange
//! and checks of `cosim run`; `simulate` runs one through. The GIL is released while FMUs run,
//! and Ctrl-C is looked for between steps (every few milliseconds of stepping).

use crate::errors::{OnThisThread, error, not_ok};
use crate::record::Recorder;
use crate::settings::Settings;
use cosim::execution::stepping::Stepping;
use cosim::execution::{Execution, Observer};
use cosim::system::Value;
use cosim::system::files::{self, Loaded};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How long the FMUs step without the GIL before Ctrl-C is looked for.
const SLICE: Duration = Duration::from_millis(20);

#[pyclass(unsendable, module = "sphere_cosim._native")]
pub struct Simulation {
    execution: Execution,
    loaded: Loaded,
    path: PathBuf,
    stepping: Option<Stepping>,
    recorder: Recorder,
    stop: f64,
    step: f64,
    ended: bool,
}

/// The stop time and step of a run of `loaded`, as `cosim run` picks them where not given.
pub fn run_times(
    loaded: &Loaded,
    settings: &Settings,
    options: &cosim::execution::Options,
    path: &std::path::Path,
) -> anyhow::Result<(f64, f64)> {
    let stop = loaded.stop_time(settings.stop, path)?;
    Ok((
        stop,
        loaded.step_size(settings.step, stop, &options.interfaces),
    ))
}

/// The execution's columns as the user sees them (one FMU's bare).
pub fn column_names(loaded: &Loaded, execution: &Execution) -> Vec<String> {
    execution
        .columns()
        .iter()
        .map(|c| loaded.column_name(c).to_string())
        .collect()
}

impl Simulation {
    pub fn build(path: PathBuf, settings: &Settings) -> anyhow::Result<Simulation> {
        let loaded = files::load(&path)?;
        let single = loaded.single.as_ref().map(|(i, _)| i.clone());
        let options = settings.options(single.as_deref())?;
        let (stop, step) = run_times(&loaded, settings, &options, &path)?;
        let execution = Execution::new(&loaded.structure, &options)?;
        let names = column_names(&loaded, &execution);
        let recorder = Recorder::new(names, execution.column_kinds());
        Ok(Simulation {
            execution,
            loaded,
            path,
            stepping: None,
            recorder,
            stop,
            step,
            ended: false,
        })
    }

    fn single(&self) -> Option<&str> {
        self.loaded.single.as_ref().map(|(i, _)| i.as_str())
    }

    fn stepping(&mut self) -> PyResult<&mut Stepping> {
        self.stepping
            .as_mut()
            .ok_or_else(|| error("call initialize() first", None))
    }

    /// Points until `until` says stop (given the next point's time) or the run is over, the GIL
    /// released in slices; Ctrl-C between slices stops it there. Returns whether more follow.
    pub fn advance_while(&mut self, py: Python<'_>, until: &dyn Fn(f64) -> bool) -> PyResult<bool> {
        if self.stepping.is_none() {
            self.begin(py)?;
        }
        loop {
            let Simulation {
                execution,
                stepping,
                recorder,
                ..
            } = self;
            let stepping = stepping.as_mut().expect("begun above");
            let parts = OnThisThread((execution, &mut *stepping, recorder, until));
            let outcome = py.detach(move || {
                let (execution, stepping, recorder, until) = parts.into_inner();
                let started = Instant::now();
                let mut k = 0u32;
                loop {
                    if stepping.is_over() || !until(stepping.time()) {
                        return Ok(false);
                    }
                    execution.advance(stepping, Some(recorder as &mut dyn Observer))?;
                    k = k.wrapping_add(1);
                    if k.is_multiple_of(16) && started.elapsed() >= SLICE {
                        return Ok(true);
                    }
                }
            });
            let time = self.stepping.as_ref().map(Stepping::time);
            match outcome {
                Err(e) => return Err(not_ok(&e, time)),
                Ok(false) => return Ok(!self.stepping.as_ref().is_some_and(Stepping::is_over)),
                Ok(true) => py.check_signals()?,
            }
        }
    }

    /// Arrived at the stop time, its point (no step follows it) is exchanged and recorded too.
    fn land(&mut self, py: Python<'_>, more: bool) -> PyResult<bool> {
        let stepping = self.stepping()?;
        if more && stepping.at_last_point() {
            return self.advance_while(py, &|_| true);
        }
        Ok(more)
    }

    fn begin(&mut self, py: Python<'_>) -> PyResult<()> {
        if self.ended {
            return Err(error(
                "the simulation has ended (terminate() was called)",
                None,
            ));
        }
        let (stop, step) = (self.stop, self.step);
        let execution = OnThisThread(&mut self.execution);
        let begun = py.detach(move || execution.into_inner().begin(stop, step));
        let stepping = begun.map_err(|e| not_ok(&e, None))?;
        self.recorder.clear();
        self.recorder.reserve(stepping.steps() + 1);
        self.stepping = Some(stepping);
        Ok(())
    }
}

#[pymethods]
impl Simulation {
    /// Simulation(path, **settings): load a system (.ssp, .ssd) or one FMU and instantiate its
    /// FMUs; the settings are `simulate`'s.
    #[new]
    #[pyo3(signature = (path, **settings))]
    fn new(path: PathBuf, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Simulation> {
        let settings = Settings::from_kwargs(settings).map_err(|e| not_ok(&e, None))?;
        Simulation::build(path, &settings).map_err(|e| not_ok(&e, None))
    }

    /// Set up, apply the start values and initialize every FMU; the next point is the start time.
    fn initialize(&mut self, py: Python<'_>) -> PyResult<()> {
        if self.stepping.is_some() {
            return Err(error("already initialized", None));
        }
        self.begin(py)
    }

    /// One communication step: the values at the current point exchanged (and recorded), then
    /// every FMU stepped to the next. Arriving at the stop time, that last point is exchanged and
    /// recorded too. Returns whether steps remain.
    fn step(&mut self, py: Python<'_>) -> PyResult<bool> {
        let left = std::cell::Cell::new(1usize);
        let more = self.advance_while(py, &|_| left.replace(0) > 0)?;
        self.land(py, more)
    }

    /// Steps until the next communication point is at or after `time` (or the stop time).
    fn step_until(&mut self, py: Python<'_>, time: f64) -> PyResult<bool> {
        // A point within a billionth of a step of `time` is at it.
        let near = 1e-9 * self.step;
        let more = self.advance_while(py, &|t| t < time - near)?;
        self.land(py, more)
    }

    /// Runs to the stop time (initializing first if needed).
    fn run(&mut self, py: Python<'_>) -> PyResult<()> {
        self.advance_while(py, &|_| true).map(|_| ())
    }

    /// Ends the run at the current point: every FMU terminated (once; freed with the object).
    fn terminate(&mut self, py: Python<'_>) -> PyResult<()> {
        if self.ended {
            return Ok(());
        }
        self.ended = true;
        let Some(stepping) = self.stepping.take() else {
            return Ok(());
        };
        let execution = OnThisThread(&mut self.execution);
        let time = stepping.time();
        py.detach(move || execution.into_inner().end(&stepping, None))
            .map_err(|e| not_ok(&e, Some(time)))
    }

    /// The value an FMU holds now: `INSTANCE.VARIABLE` (one FMU's: the bare name).
    fn get<'py>(&mut self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let full = Settings::full_name(name, self.single());
        let time = self.stepping()?.time();
        let value = self
            .execution
            .value(&full, time)
            .map_err(|e| not_ok(&e, Some(time)))?;
        Ok(match value {
            Value::Real(v) => v.into_pyobject(py)?.into_any(),
            Value::Integer(v) => v.into_pyobject(py)?.into_any(),
            Value::Boolean(v) => pyo3::types::PyBool::new(py, v).to_owned().into_any(),
            Value::String(v) | Value::Binary(v) => v.into_pyobject(py)?.into_any(),
            other => other.to_string().into_pyobject(py)?.into_any(),
        })
    }

    /// Sets an input no connection feeds (or a tunable parameter) before the next step.
    fn set(&mut self, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let full = Settings::full_name(name, self.single());
        let text = crate::settings::value_text(value).map_err(|e| not_ok(&e, None))?;
        let time = self.stepping()?.time();
        self.execution
            .set_value(&full, &text, time)
            .map_err(|e| not_ok(&e, Some(time)))
    }

    /// What has been recorded: `(fields, rows, texts)` (`Recorder::to_python`; the package makes
    /// the structured array of it).
    #[allow(clippy::type_complexity)]
    fn columns_data<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Vec<(String, &'static str)>,
        Bound<'py, pyo3::types::PyByteArray>,
        Bound<'py, pyo3::types::PyList>,
    )> {
        self.recorder.to_python(py)
    }

    /// The last recorded row, in column order (without time).
    fn last_row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyList>> {
        self.recorder.last_row(py)
    }

    /// The time of the next communication point (the start time before the first step).
    #[getter]
    fn time(&self) -> f64 {
        self.stepping
            .as_ref()
            .map_or(self.execution.start_time, Stepping::time)
    }

    #[getter]
    fn stop_time(&self) -> f64 {
        self.stop
    }

    #[getter]
    fn step_size(&self) -> f64 {
        self.step
    }

    /// The recorded variables, named as in the CSV.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.recorder.names.clone()
    }

    #[getter]
    fn instances(&self) -> Vec<String> {
        self.execution
            .instances()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// The step order, a loop as `{a, b}`.
    #[getter]
    fn order(&self) -> Vec<String> {
        self.execution.order()
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// Whether the last point has been recorded (or an FMU ended the run).
    #[getter]
    fn finished(&self) -> bool {
        self.stepping.as_ref().is_some_and(Stepping::is_over)
    }
}
