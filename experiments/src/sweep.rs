//! `cosim sweep`: a table of cases (SPEC section 8), each run to metrics, in parallel. Each worker
//! loads the system once and reuses its FMU instances through fmi2Reset. With isolation, a case
//! whose FMU crashes or hangs is `crashed` or `timeout`, and its thread loads the system afresh
//! (new worker processes) for the next case.

use anyhow::{Context, Result, bail};
use cosim::execution::isolated::Isolation;
use cosim::execution::{Observer, Options, Override};
use sphere_math::kinematics::{Actuation, Tracked};
use sphere_math::scenario::{Metrics, Record, STEP, Scenario, scenario};
use std::path::Path;

#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub scenario: Scenario,
    pub stop: f64,
    pub step: f64,
    pub overrides: Vec<Override>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Ok(Metrics),
    Error(String),
    Diverged(String),
    /// An isolated FMU's worker crashed (or its connection was lost).
    Crashed(String),
    /// An isolated FMU's call took longer than the timeout.
    Timeout(String),
}

impl Outcome {
    /// The results table's `status`.
    pub fn status(&self) -> &'static str {
        match self {
            Outcome::Ok(_) => "ok",
            Outcome::Error(_) => "error",
            Outcome::Diverged(_) => "diverged",
            Outcome::Crashed(_) => "crashed",
            Outcome::Timeout(_) => "timeout",
        }
    }
}

/// The columns a sweep needs from a run.
const RECORD: [(&str, &str); 8] = [
    ("plant", "x"),
    ("plant", "y"),
    ("controller", "e_x"),
    ("controller", "e_y"),
    ("controller", "e_psi"),
    ("controller", "e_beta"),
    ("controller", "motor1_speed"),
    ("controller", "motor2_speed"),
];

/// A position error beyond this, or a non-finite value, marks a run as diverged.
pub const DIVERGENCE_LIMIT: f64 = 10.0;

#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Divergence(String);

#[derive(Default)]
struct Collector {
    records: Vec<Record>,
}

impl Observer for Collector {
    fn record(&mut self, time: f64, v: &[f64]) -> Result<()> {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            let (instance, var) = RECORD[i];
            return Err(Divergence(format!("{instance}.{var} is {} at t = {time}", v[i])).into());
        }
        let position_error = v[2].hypot(v[3]);
        if position_error > DIVERGENCE_LIMIT {
            return Err(Divergence(format!(
                "position error {position_error:.3} m > {DIVERGENCE_LIMIT} m at t = {time}"
            ))
            .into());
        }
        self.records.push(Record {
            time,
            x: v[0],
            y: v[1],
            error: Tracked::new(v[2], v[3], v[4], v[5]),
            motor_speed: Actuation::new(v[6], v[7]),
        });
        Ok(())
    }
}

fn parse_number(text: &str, what: &str) -> Result<f64> {
    text.parse()
        .with_context(|| format!("{what}: `{text}` is not a number"))
}

/// Read a case table: `case`, `scenario`, optional `stop` and `step`, then `plant.VAR`/`controller.VAR`
/// columns; an empty cell leaves that value as the scenario sets it.
pub fn read_cases(path: &Path) -> Result<Vec<Case>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("reading {}", path.display()))?;
    let header: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    for required in ["case", "scenario"] {
        if !header.iter().any(|h| h == required) {
            bail!(
                "{}: the case table needs a `{required}` column (columns: {})",
                path.display(),
                header.join(", ")
            );
        }
    }
    for h in &header {
        if !matches!(h.as_str(), "case" | "scenario" | "stop" | "step") && !h.contains('.') {
            bail!(
                "{}: column `{h}` is neither case, scenario, stop, step nor INSTANCE.VARIABLE",
                path.display()
            );
        }
    }
    let mut cases = Vec::new();
    for (line, row) in reader.records().enumerate() {
        let row = row.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        let cell = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .and_then(|i| row.get(i))
                .filter(|v| !v.is_empty())
        };
        let what = format!("{}: row {}", path.display(), line + 2);
        let name = cell("case")
            .with_context(|| format!("{what}: empty case name"))?
            .to_string();
        let scenario_name = cell("scenario").with_context(|| format!("{what}: empty scenario"))?;
        let scenario = scenario(scenario_name)
            .with_context(|| format!("{what}: unknown scenario `{scenario_name}` (line, circle, line-noise, circle-noise)"))?;
        let stop = cell("stop")
            .map(|v| parse_number(v, &what))
            .transpose()?
            .unwrap_or(scenario.stop);
        let step = cell("step")
            .map(|v| parse_number(v, &what))
            .transpose()?
            .unwrap_or(STEP);
        let mut overrides = crate::overrides(&scenario);
        for (i, h) in header.iter().enumerate() {
            if let (Some((instance, variable)), Some(value)) =
                (h.split_once('.'), row.get(i).filter(|v| !v.is_empty()))
            {
                overrides.push(Override {
                    instance: instance.into(),
                    variable: variable.into(),
                    value: value.into(),
                });
            }
        }
        cases.push(Case {
            name,
            scenario,
            stop,
            step,
            overrides,
        });
    }
    if cases.is_empty() {
        bail!("{}: the case table has no rows", path.display());
    }
    Ok(cases)
}

/// One case on a loaded system: its start values, its run recorded to metrics.
fn run_case(loading: &mut cosim::sweep::Loading, case: &Case) -> Result<Metrics> {
    loading.execution.set_overrides(&case.overrides)?;
    let mut collector = Collector::default();
    loading
        .execution
        .run(case.stop, case.step, Some(&mut collector), &|_, _| {})?;
    Ok(Metrics::of(&collector.records, &case.scenario.trajectory))
}

fn outcome(result: Result<Metrics>) -> Outcome {
    match result {
        Ok(m) => Outcome::Ok(m),
        Err(e) => {
            if let Some(d) = e.downcast_ref::<Divergence>() {
                return Outcome::Diverged(d.0.clone());
            }
            let message = format!("{e:#}");
            match cosim::sweep::status_of(&e) {
                "timeout" => Outcome::Timeout(message),
                "crashed" | "lost" => Outcome::Crashed(message),
                _ => Outcome::Error(message),
            }
        }
    }
}

/// Worker threads that keep their loaded systems for as long as the runner lives (the engine's
/// sweep runner, recording the columns the metrics need).
pub struct Runner(cosim::sweep::Runner);

impl Runner {
    pub fn new(jobs: usize) -> Result<Runner> {
        Runner::isolated(jobs, Isolation::default())
    }

    /// With FMUs out of this process as `isolation` says.
    pub fn isolated(jobs: usize, isolation: Isolation) -> Result<Runner> {
        let options = Options {
            record: Some(
                RECORD
                    .iter()
                    .map(|(i, v)| (i.to_string(), v.to_string()))
                    .collect(),
            ),
            isolation,
            ..Options::default()
        };
        Ok(Runner(cosim::sweep::Runner::new(jobs, options)?))
    }

    /// Run every case; outcomes come back in the table's order.
    pub fn run(
        &self,
        system_file: &Path,
        cases: &[Case],
        done: &(dyn Fn() + Sync),
    ) -> Vec<Outcome> {
        self.0
            .run(system_file, cases, &run_case, done)
            .into_iter()
            .map(outcome)
            .collect()
    }
}

/// Run every case on `jobs` threads; outcomes come back in the table's order.
pub fn run_cases(
    system_file: &Path,
    cases: &[Case],
    jobs: usize,
    isolation: Isolation,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>> {
    Ok(Runner::isolated(jobs, isolation)?.run(system_file, cases, done))
}

/// `case,status,message,<metrics>`; metric cells empty unless ok.
pub fn write_results(path: &Path, cases: &[Case], outcomes: &[Outcome]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    let mut header = vec!["case", "status", "message"];
    header.extend(Metrics::NAMES);
    w.write_record(&header)?;
    for (case, outcome) in cases.iter().zip(outcomes) {
        let mut row = vec![case.name.clone()];
        match outcome {
            Outcome::Ok(m) => {
                row.extend(["ok".to_string(), String::new()]);
                row.extend(m.values().iter().map(|v| format!("{v:?}")));
            }
            Outcome::Error(msg)
            | Outcome::Diverged(msg)
            | Outcome::Crashed(msg)
            | Outcome::Timeout(msg) => {
                row.extend([outcome.status().to_string(), msg.replace('\n', " ")]);
                row.extend(std::iter::repeat_n(String::new(), Metrics::NAMES.len()));
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}
