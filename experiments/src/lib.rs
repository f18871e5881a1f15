//! The paper's four experiments (SPEC section 6) on `SphereRobot.ssp`: runs, metrics, plots.

pub mod noise;
pub mod plots;
pub mod sweep;
pub mod tune;

use anyhow::{Context, Result};
use cosim::execution::{Execution, Observer, Options, Override};
use cosim::observer::{CsvObserver, Table, Tee};
use sphere_math::kinematics::{Actuation, Tracked};
use sphere_math::reference::Trajectory;
use sphere_math::scenario::{Metrics, Record, Scenario, StartValue, settings};
use std::path::Path;

/// The scenario's start values as command-line style overrides.
pub fn overrides(s: &Scenario) -> Vec<Override> {
    settings(s)
        .into_iter()
        .map(|(instance, variable, value)| Override {
            instance: instance.into(),
            variable: variable.into(),
            value: match value {
                StartValue::Real(v) => format!("{v:?}"),
                StartValue::Integer(v) => v.to_string(),
            },
        })
        .collect()
}

fn column(table: &Table, name: &str) -> Result<Vec<f64>> {
    table
        .column(name)
        .with_context(|| format!("the run did not record {name}"))
}

/// SPEC section 6 metrics from the recorded columns.
pub fn metrics_of(table: &Table, path: &Trajectory) -> Result<Metrics> {
    let c = |n| column(table, n);
    let (x, y) = (c("plant.x")?, c("plant.y")?);
    let e = [
        c("controller.e_x")?,
        c("controller.e_y")?,
        c("controller.e_psi")?,
        c("controller.e_beta")?,
    ];
    let w = [c("controller.motor1_speed")?, c("controller.motor2_speed")?];
    let records: Vec<Record> = (0..table.time.len())
        .map(|k| Record {
            time: table.time[k],
            x: x[k],
            y: y[k],
            error: Tracked::new(e[0][k], e[1][k], e[2][k], e[3][k]),
            motor_speed: Actuation::new(w[0][k], w[1][k]),
        })
        .collect();
    Ok(Metrics::of(&records, path))
}

pub struct ScenarioRun {
    pub scenario: Scenario,
    pub table: Table,
    pub metrics: Metrics,
}

/// Run one scenario on the system file, writing its CSV.
pub fn run_scenario(
    system_file: &Path,
    scenario: &Scenario,
    step: f64,
    csv: &Path,
    base: &Options,
    progress: &dyn Fn(usize, usize),
) -> Result<ScenarioRun> {
    let system = cosim::system::files::load_system(system_file)?;
    let mut options = base.clone();
    let mut all = overrides(scenario);
    all.extend(base.overrides.iter().cloned());
    options.overrides = all;
    let mut execution = Execution::new(&system, &options)?;
    let mut file = CsvObserver::create(csv, execution.columns())?;
    let mut table = Table::new(execution.columns());
    let result = execution.run(
        scenario.stop,
        step,
        Some(&mut Tee(&mut file as &mut dyn Observer, &mut table)),
        progress,
    );
    file.finish()?;
    result.with_context(|| {
        format!(
            "scenario {} (rows so far are in {})",
            scenario.name,
            csv.display()
        )
    })?;
    let metrics = metrics_of(&table, &scenario.trajectory)?;
    Ok(ScenarioRun {
        scenario: scenario.clone(),
        table,
        metrics,
    })
}

/// The metrics of several runs as a Markdown table, one row per scenario.
pub fn markdown(runs: &[ScenarioRun]) -> String {
    let mut s = String::from("| scenario | ");
    s.push_str(&Metrics::NAMES.join(" | "));
    s.push_str(" |\n|---|");
    s.push_str(&"---:|".repeat(Metrics::NAMES.len()));
    s.push('\n');
    for r in runs {
        s.push_str(&format!("| {} |", r.scenario.name));
        for v in r.metrics.values() {
            s.push_str(&format!(" {v:.6} |"));
        }
        s.push('\n');
    }
    s
}

/// The paper's claims against the noise-free runs, and what the noisy ones gave.
pub fn claims(runs: &[ScenarioRun]) -> String {
    let mut s = String::new();
    for r in runs {
        let m = &r.metrics;
        let limit = match r.scenario.name {
            "line" => Some(0.035),
            "circle" => Some(0.03),
            _ => None,
        };
        let within = m.max_abs_motor1_speed <= 3.0 + 1e-12
            && m.max_abs_motor2_speed <= 1.0 + 1e-12
            && m.max_abs_motor1_accel <= 5.0 + 1e-9
            && m.max_abs_motor2_accel <= 2.0 + 1e-9;
        let verdict = match limit {
            Some(l) if m.steady_max_position_error < l && within => {
                format!("meets the claim (< {:.1} cm)", l * 100.0)
            }
            Some(l) => format!(
                "MISSES the claim (< {:.1} cm, motor limits held: {within})",
                l * 100.0
            ),
            None => format!(
                "noise sigma {}: reported as measured",
                r.scenario.noise_sigma
            ),
        };
        s.push_str(&format!(
            "- {}: steady max position error {:.2} cm, motor limits respected: {within}; {verdict}\n",
            r.scenario.name,
            m.steady_max_position_error * 100.0
        ));
    }
    s
}
