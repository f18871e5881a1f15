//! The keyword arguments of `simulate`, `Simulation` and `sweep` as the engine's options: the
//! names FMPy uses where it has one (`stop_time`, `step_size`, `start_values`, `output`,
//! `relative_tolerance`), `cosim run`'s flags for the rest.

use anyhow::{Context, Result, bail};
use cosim::algorithm::ecco::EccoSettings;
use cosim::algorithm::{AlgorithmKind, Scheme};
use cosim::execution::isolated::{Isolation, Selection};
use cosim::execution::{Choice, LoopSettings, Options, Override, Solvers, Tolerances};
use cosim::solver::Method;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use std::path::PathBuf;

/// Every keyword the settings take (anything else is refused by name).
pub const KEYWORDS: &[&str] = &[
    "stop_time",
    "step_size",
    "start_values",
    "output",
    "interface",
    "relative_tolerance",
    "absolute_tolerance",
    "solver",
    "jacobi",
    "strict",
    "loop_tolerance",
    "loop_max_iterations",
    "event_mode",
    "threads",
    "isolate",
    "timeout",
    "fmu_logging",
    "worker",
    "algorithm",
    "ecco",
    "rollback",
];

/// A run's settings: its times, and the options of the engine before a system names the one FMU.
#[derive(Clone, Debug)]
pub struct Settings {
    pub stop: Option<f64>,
    pub step: Option<f64>,
    /// `NAME=VALUE` as text, the name as given (bare for one FMU).
    pub starts: Vec<(String, String)>,
    pub output: Option<Vec<String>>,
    /// As given: `cs|me|se|any` for every instance (an FMU's), or per instance.
    pub interfaces: Vec<(Option<String>, Choice)>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub solvers: Solvers,
    pub jacobi: bool,
    pub strict: bool,
    pub loops: LoopSettings,
    pub event_mode: bool,
    pub threads: Option<usize>,
    pub isolate: Selection,
    pub timeout: Option<f64>,
    pub fmu_logging: bool,
    /// The program isolated FMUs run in and its arguments (the Python package passes its own).
    pub worker: Option<(PathBuf, Vec<String>)>,
    pub algorithm: Option<AlgorithmKind>,
    pub ecco: EccoSettings,
    pub rollback: bool,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            stop: None,
            step: None,
            starts: Vec::new(),
            output: None,
            interfaces: Vec::new(),
            rtol: None,
            atol: None,
            solvers: Solvers::default(),
            jacobi: false,
            strict: false,
            loops: LoopSettings {
                tolerance: 1e-10,
                max_iterations: 100,
            },
            event_mode: false,
            threads: None,
            isolate: Selection::None,
            timeout: None,
            fmu_logging: true,
            worker: None,
            algorithm: None,
            ecco: EccoSettings::default(),
            rollback: false,
        }
    }
}

/// A start value as the engine parses it: Python's bool, int, float or str (a float's text
/// reads back to the same double).
pub fn value_text(value: &Bound<'_, PyAny>) -> Result<String> {
    if value.is_instance_of::<PyBool>() {
        return Ok(if value.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .to_string());
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(value.str()?.to_string());
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(format!("{:?}", value.extract::<f64>()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(value.extract::<String>()?);
    }
    // numpy scalars and the like: by their float value, else their text.
    if let Ok(number) = value.extract::<f64>() {
        return Ok(format!("{number:?}"));
    }
    Ok(value.str()?.to_string())
}

fn positive(name: &str, value: f64) -> Result<f64> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        bail!("{name}={value}: not a positive number")
    }
}

/// `"cs"` for every instance, or `{"plant": "me"}` per instance (and `solver` alike).
fn per_instance<T: std::str::FromStr<Err = String>>(
    key: &str,
    value: &Bound<'_, PyAny>,
) -> Result<Vec<(Option<String>, T)>> {
    let parse = |text: &str| text.parse::<T>().map_err(|e| anyhow::anyhow!("{key}: {e}"));
    if let Ok(text) = value.extract::<String>() {
        return Ok(vec![(None, parse(&text)?)]);
    }
    let dict = value
        .cast::<PyDict>()
        .map_err(|_| anyhow::anyhow!("{key}: a str, or a dict of instance names to str"))?;
    dict.iter()
        .map(|(k, v)| {
            Ok((
                Some(k.extract::<String>()?),
                parse(&v.extract::<String>()?)?,
            ))
        })
        .collect()
}

impl Settings {
    /// From the keyword arguments of a call (`None` values are left at their defaults).
    pub fn from_kwargs(kwargs: Option<&Bound<'_, PyDict>>) -> Result<Settings> {
        let mut s = Settings::default();
        let Some(kwargs) = kwargs else {
            return Ok(s);
        };
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            if value.is_none() {
                if !KEYWORDS.contains(&key.as_str()) {
                    bail!(
                        "unknown keyword argument `{key}` (known: {})",
                        KEYWORDS.join(", ")
                    );
                }
                continue;
            }
            let ctx = || format!("{key}={value}");
            match key.as_str() {
                "stop_time" => s.stop = Some(value.extract().with_context(ctx)?),
                "step_size" => {
                    s.step = Some(positive("step_size", value.extract().with_context(ctx)?)?)
                }
                "start_values" => {
                    let dict = value
                        .cast::<PyDict>()
                        .map_err(|_| anyhow::anyhow!("start_values: a dict of names to values"))?;
                    for (name, v) in dict.iter() {
                        s.starts.push((name.extract()?, value_text(&v)?));
                    }
                }
                "output" => {
                    let names: Vec<String> = if let Ok(one) = value.extract::<String>() {
                        vec![one]
                    } else {
                        value.extract().with_context(ctx)?
                    };
                    s.output = Some(names);
                }
                "interface" => s.interfaces = per_instance("interface", &value)?,
                "relative_tolerance" => {
                    s.rtol = Some(positive(&key, value.extract().with_context(ctx)?)?)
                }
                "absolute_tolerance" => {
                    s.atol = Some(positive(&key, value.extract().with_context(ctx)?)?)
                }
                "solver" => {
                    for (name, method) in per_instance::<Method>("solver", &value)? {
                        match name {
                            None => s.solvers.default = method,
                            Some(n) => s.solvers.per_instance.push((n, method)),
                        }
                    }
                }
                "jacobi" => s.jacobi = value.extract().with_context(ctx)?,
                "algorithm" => {
                    let text: String = value.extract().with_context(ctx)?;
                    s.algorithm = Some(
                        text.parse()
                            .map_err(|e| anyhow::anyhow!("algorithm: {e}"))?,
                    );
                }
                "ecco" => {
                    let dict = value.cast::<PyDict>().map_err(|_| {
                        anyhow::anyhow!(
                            "ecco: a dict of settings ({}) to numbers",
                            EccoSettings::NAMES.join(", ")
                        )
                    })?;
                    for (name, v) in dict.iter() {
                        let name: String = name.extract()?;
                        let number: f64 = v.extract().with_context(|| format!("ecco {name}"))?;
                        s.ecco.set(&name, number).map_err(|e| anyhow::anyhow!(e))?;
                    }
                }
                "rollback" => s.rollback = value.extract().with_context(ctx)?,
                "strict" => s.strict = value.extract().with_context(ctx)?,
                "loop_tolerance" => {
                    s.loops.tolerance = positive(&key, value.extract().with_context(ctx)?)?
                }
                "loop_max_iterations" => {
                    s.loops.max_iterations = value.extract::<usize>().with_context(ctx)?.max(2)
                }
                "event_mode" => s.event_mode = value.extract().with_context(ctx)?,
                "threads" => {
                    let n: usize = value.extract().with_context(ctx)?;
                    if !(1..=1024).contains(&n) {
                        bail!("threads={n}: from 1 to 1024");
                    }
                    s.threads = Some(n);
                }
                "isolate" => {
                    s.isolate = if let Ok(all) = value.extract::<bool>() {
                        if all { Selection::All } else { Selection::None }
                    } else if let Ok(one) = value.extract::<String>() {
                        Selection::Named(vec![one])
                    } else {
                        Selection::Named(value.extract().with_context(ctx)?)
                    }
                }
                "timeout" => s.timeout = Some(positive(&key, value.extract().with_context(ctx)?)?),
                "fmu_logging" => s.fmu_logging = value.extract().with_context(ctx)?,
                "worker" => {
                    let mut parts: Vec<String> = value.extract().with_context(ctx)?;
                    if parts.is_empty() {
                        bail!("worker: the program and its arguments");
                    }
                    let program = PathBuf::from(parts.remove(0));
                    s.worker = Some((program, parts));
                }
                _ => bail!(
                    "unknown keyword argument `{key}` (known: {})",
                    KEYWORDS.join(", ")
                ),
            }
        }
        Ok(s)
    }

    /// The full `INSTANCE.VARIABLE` of a name as given: one FMU's names are bare.
    pub fn full_name(name: &str, single: Option<&str>) -> String {
        match single {
            Some(instance) => format!("{instance}.{name}"),
            None => name.to_string(),
        }
    }

    /// The engine's options for the loaded system (`single`: the instance of one FMU alone).
    pub fn options(&self, single: Option<&str>) -> Result<Options> {
        let overrides = self
            .starts
            .iter()
            .map(|(name, value)| {
                let full = Settings::full_name(name, single);
                format!("{full}={value}")
                    .parse::<Override>()
                    .map_err(|e| anyhow::anyhow!("start_values: {e}"))
            })
            .collect::<Result<Vec<_>>>()?;
        let interfaces = self
            .interfaces
            .iter()
            .map(|(name, choice)| match (name, single) {
                (Some(n), _) => Ok((n.clone(), *choice)),
                (None, Some(instance)) => Ok((instance.to_string(), *choice)),
                (None, None) => bail!("interface: a system needs a dict of instance names"),
            })
            .collect::<Result<Vec<_>>>()?;
        let record = match &self.output {
            None => None,
            Some(names) => Some(
                names
                    .iter()
                    .map(|n| {
                        let full = Settings::full_name(n, single);
                        full.split_once('.')
                            .map(|(i, v)| (i.to_string(), v.to_string()))
                            .with_context(|| format!("output {n}: expected INSTANCE.VARIABLE"))
                    })
                    .collect::<Result<Vec<_>>>()?,
            ),
        };
        let timeout = Isolation::call_timeout(
            self.timeout,
            self.isolate != Selection::None,
            "timeout",
            "isolate",
        )?;
        if self.isolate != Selection::None && self.worker.is_none() {
            bail!("isolate: no worker program given");
        }
        Ok(Options {
            scheme: if self.jacobi {
                Scheme::Jacobi
            } else {
                Scheme::GaussSeidel
            },
            overrides,
            record,
            fmu_logging: self.fmu_logging,
            strict: self.strict,
            loops: self.loops,
            interfaces,
            tolerances: Tolerances {
                rtol: self.rtol,
                atol: self.atol,
            },
            solvers: self.solvers.clone(),
            isolation: Isolation {
                instances: self.isolate.clone(),
                worker: self.worker.clone(),
                remote: Vec::new(),
                timeout,
                runs: 1,
            },
            event_mode: self.event_mode,
            threads: self.threads,
            algorithm: self.algorithm,
            ecco: self.ecco,
            rollback: self.rollback,
        })
    }
}
