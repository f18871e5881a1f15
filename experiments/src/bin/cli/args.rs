//! The command line: subcommands, the coupling flags shared by `run` and `paper`, and their
//! translation into the engine's [`Options`].

use crate::numbers::positive;
use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use cosim::algorithm::Scheme;
use cosim::execution::isolated::{Isolation, Selection};
use cosim::execution::{Choice, LoopSettings, Options, Override, Solvers, Tolerances};
use cosim::solver::Method;
use sphere_math::scenario::STEP;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "cosim",
    version,
    about = "Co-simulation master for FMI 2.0 and 3.0 FMUs (Co-Simulation and Model Exchange)",
    long_about = "Couples FMI 2.0 and 3.0 FMUs (Co-Simulation, or Model Exchange with its own solver) described \
                  by an SSP 1.0 or 2.0 system (a .ssp archive, or a .ssd file with the FMUs beside it), steps \
                  them at a fixed communication step in an order derived from their direct feedthrough, and \
                  writes every communication point to CSV.\n\n\
                  Examples:\n  cosim run target/fmu/SphereRobot.ssp --stop 60 --step 0.01 --out run.csv\n  \
                  cosim run SYSTEM.ssp --stop 60 --step 0.01 --out run.csv --set plant.R=0.35 --set controller.fbeta=6\n  \
                  cosim paper --out-dir results\n  \
                  cosim sweep cases.csv --out results.csv --jobs 2\n  \
                  cosim tune line --bounds fx=0.5:3,fbeta=1:8 --out tuning"
)]
pub struct Cli {
    /// More output: -v shows the FMUs' info messages, -vv debug, -vvv trace.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Only errors.
    #[arg(short, long, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Args, Clone)]
pub struct Coupling {
    /// Start value INSTANCE.VARIABLE=VALUE (for one FMU: VARIABLE=VALUE), applied before
    /// initialization (repeatable).
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    pub set: Vec<String>,
    /// Step all FMUs in parallel from the previous values (Jacobi) instead of in feedthrough order.
    #[arg(long)]
    pub jacobi: bool,
    /// Warnings become errors: start values the FMU does not hold after initialization, and
    /// model descriptions that break FMI 2.0's rules.
    #[arg(long)]
    pub strict: bool,
    /// Algebraic loops: converged when no value changes by more than TOL * max(1, |value|).
    #[arg(long, value_name = "TOL", default_value_t = 1e-10)]
    pub loop_tolerance: f64,
    /// Algebraic loops: passes allowed per communication point before the run stops.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub loop_max_iterations: usize,
    #[command(flatten)]
    pub interfaces: InterfaceArgs,
    /// Relative tolerance for every FMU: given to fmi2SetupExperiment (Co-Simulation and Model
    /// Exchange) and to the solver of Model Exchange FMUs [default: each model's DefaultExperiment
    /// tolerance; where it has none, Co-Simulation FMUs get none and the solver 1e-6].
    #[arg(long, value_name = "TOL", value_parser = positive)]
    pub rtol: Option<f64>,
    /// Model Exchange FMUs: absolute tolerance of a state of nominal 1 (scaled by each state's
    /// nominal value) [default: --rtol, as FMPy does].
    #[arg(long, value_name = "TOL", value_parser = positive)]
    pub atol: Option<f64>,
    /// Model Exchange FMUs: dopri5 (explicit Dormand-Prince 5(4)), bdf (implicit, variable order
    /// 1-5, for stiff models) or auto (Dormand-Prince, moving to BDF where the model turns out
    /// stiff); for every instance, or INSTANCE=METHOD for one (repeatable) [default: auto].
    #[arg(long = "solver", value_name = "[INSTANCE=]dopri5|bdf|auto", value_parser = solver_choice)]
    pub solver: Vec<(String, Method)>,
    /// FMI 3.0 Co-Simulation FMUs with Event Mode run in it, with early return: fmi3DoStep stops
    /// at each of the FMU's events and cosim handles it there [default: only FMUs with clocks,
    /// which need it; the others handle their events inside fmi3DoStep, as FMPy runs them].
    #[arg(long)]
    pub event_mode: bool,
    /// Threads the FMUs step on, each instance always on the thread that instantiated it (1:
    /// one after the other on this thread). The CSV is the same for every N [default: the
    /// machine's cores where the system has at least 16 FMUs per core, else 1].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    #[command(flatten)]
    pub isolation: IsolationArgs,
    #[command(flatten)]
    pub ecco: crate::ecco_args::EccoArgs,
}

#[derive(Args, Clone, Default)]
pub struct IsolationArgs {
    /// Run FMU instances in worker processes of their own: every instance, or those named
    /// (comma-separated). A crash or hang of an FMU then ends the run with a message naming it,
    /// and every point computed before stays recorded.
    #[arg(long, value_name = "INSTANCE,...", num_args = 0..=1, default_missing_value = "*")]
    pub isolate: Option<String>,
    /// Isolated FMUs: what one FMI call may take before its worker is killed, in s.
    #[arg(long, value_name = "SECONDS", value_parser = positive)]
    pub timeout: Option<f64>,
    /// Run INSTANCE on the host running `cosim serve` at HOST:PORT (repeatable); the token the
    /// host asks for is taken from COSIM_TOKEN.
    #[arg(long, value_name = "INSTANCE=HOST:PORT")]
    pub remote: Vec<String>,
}

impl IsolationArgs {
    /// The engine's isolation: worker processes run this program as `cosim worker`.
    pub fn isolation(&self, single: Option<&str>) -> Result<Isolation> {
        let instances = match self.isolate.as_deref() {
            None => Selection::None,
            Some("*") => Selection::All,
            Some(list) => Selection::Named(
                list.split(',')
                    .map(|n| n.trim().to_string())
                    .filter(|n| !n.is_empty())
                    .collect(),
            ),
        };
        let remote = self
            .remote
            .iter()
            .map(|r| match (r.split_once('='), single) {
                (Some((name, address)), _) => {
                    Ok((name.trim().to_string(), address.trim().to_string()))
                }
                (None, Some(instance)) => Ok((instance.to_string(), r.trim().to_string())),
                (None, None) => bail!("--remote {r}: expected INSTANCE=HOST:PORT"),
            })
            .collect::<Result<Vec<_>>>()?;
        let timeout = Isolation::call_timeout(
            self.timeout,
            instances != Selection::None || !remote.is_empty(),
            "--timeout",
            "--isolate (or --remote)",
        )?;
        let program =
            std::env::current_exe().context("finding the cosim program for its workers")?;
        Ok(Isolation {
            instances,
            worker: Some((program, vec!["worker".to_string()])),
            remote,
            timeout,
            runs: 1,
        })
    }
}

#[derive(Args, Clone)]
pub struct InterfaceArgs {
    /// Run INSTANCE through this interface: cs (CoSimulation), me (ModelExchange), se
    /// (ScheduledExecution, FMI 3.0) or any; overrides the system's implementation attribute
    /// (repeatable; for one FMU: cs|me|se|any).
    #[arg(long = "interface", value_name = "INSTANCE=cs|me|se|any", value_parser = interface_choice)]
    pub interface: Vec<(String, Choice)>,
}

/// `INSTANCE=cs|me|se|any`, or a bare choice (the instance left empty: one FMU run alone).
fn interface_choice(s: &str) -> Result<(String, Choice), String> {
    match s.split_once('=') {
        Some((name, choice)) => Ok((name.trim().to_string(), choice.trim().parse()?)),
        None => Ok((String::new(), s.trim().parse()?)),
    }
}

/// `INSTANCE=METHOD`, or a bare method (every instance; the instance left empty).
fn solver_choice(s: &str) -> Result<(String, Method), String> {
    match s.split_once('=') {
        Some((name, method)) => Ok((name.trim().to_string(), method.trim().parse()?)),
        None => Ok((String::new(), s.trim().parse()?)),
    }
}

/// `--solver` as the engine takes it: a bare method for every instance, named ones per instance.
fn solvers(list: &[(String, Method)]) -> Solvers {
    let mut solvers = Solvers::default();
    for (name, method) in list {
        if name.is_empty() {
            solvers.default = *method;
        } else {
            solvers.per_instance.push((name.clone(), *method));
        }
    }
    solvers
}

/// Bare `--interface` choices belong to the one FMU; a system needs the instance named.
fn interfaces_for(
    list: &[(String, Choice)],
    single: Option<&str>,
) -> Result<Vec<(String, Choice)>> {
    list.iter()
        .map(|(name, choice)| match (name.is_empty(), single) {
            (true, Some(instance)) => Ok((instance.to_string(), *choice)),
            (true, None) => {
                bail!("--interface: name the instance (INSTANCE=cs|me|se|any) for a system")
            }
            (false, _) => Ok((name.clone(), *choice)),
        })
        .collect()
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate a system, or one FMU alone, and write every communication point to CSV.
    Run {
        /// The system (a .ssp archive or a .ssd file) or one FMU (.fmu).
        system: PathBuf,
        /// Stop time in s [default: the DefaultExperiment stopTime; for an FMU without one,
        /// start + 1 s, as fmpy simulate].
        #[arg(long)]
        stop: Option<f64>,
        /// Communication step in s [default: a system 0.01; an FMU its DefaultExperiment
        /// stepSize, else 10^(round(log10(stop - start)) - 3), as fmpy simulate].
        #[arg(long)]
        step: Option<f64>,
        /// The CSV file to write; without it nothing is recorded (a timing run).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Record only these variables (comma-separated INSTANCE.VAR; for one FMU: VAR; an
        /// array element as VAR[i,j]) [default: every output].
        #[arg(long)]
        record: Vec<String>,
        #[command(flatten)]
        coupling: Coupling,
    },
    /// Show an FMU's variables and capabilities, or a system's components, connections (with
    /// their transformations), step order and algebraic loops.
    Inspect {
        /// An .fmu, or a .ssp/.ssd system.
        path: PathBuf,
        #[command(flatten)]
        interfaces: InterfaceArgs,
    },
    /// Run a table of cases (CSV: case, scenario, [stop], [step], plant.VAR..., controller.VAR...) to
    /// metrics, in parallel; one row per case, in the table's order.
    Sweep {
        /// The case table.
        cases: PathBuf,
        /// The results CSV: case, status (ok/error/diverged), message, metrics.
        #[arg(long)]
        out: PathBuf,
        /// Parallel workers [default: the number of CPUs].
        #[arg(long)]
        jobs: Option<usize>,
        /// The coupled system.
        #[arg(long, default_value = "target/fmu/SphereRobot.ssp")]
        ssp: PathBuf,
        #[command(flatten)]
        isolation: IsolationArgs,
    },
    /// Choose the magnification factors (fx, fy, fpsi, fbeta) that minimise the mean path distance:
    /// a coarse grid, then Nelder-Mead within the bounds; every candidate is written to CSV.
    Tune {
        /// The objective: a scenario, or a weighted sum such as `line:1,circle:0.5`.
        scenario: String,
        /// Search ranges, e.g. fx=0.5:3,fbeta=1:8 [default: fx, fy 0.5:3, fpsi 0.5:5, fbeta 1:8].
        #[arg(long, default_value = "", hide_default_value = true)]
        bounds: String,
        /// Noise seeds averaged in noisy scenarios (seeds 1..N).
        #[arg(long, default_value_t = 1)]
        seeds: usize,
        /// The metric to minimise (a SPEC section 6 metric, e.g. steady_max_position_error).
        #[arg(long, default_value = "mean_path_distance")]
        metric: String,
        /// Grid points per factor.
        #[arg(long, default_value_t = 3)]
        grid: usize,
        /// Nelder-Mead iterations after the grid (0: grid only).
        #[arg(long, default_value_t = 30)]
        iterations: u64,
        /// Where candidates.csv and best.md go.
        #[arg(long)]
        out: PathBuf,
        /// Parallel workers [default: the number of CPUs].
        #[arg(long)]
        jobs: Option<usize>,
        /// The coupled system.
        #[arg(long, default_value = "target/fmu/SphereRobot.ssp")]
        ssp: PathBuf,
    },
    /// Serve FMU instances to masters on other hosts (`cosim run ... --remote INSTANCE=HOST:PORT`):
    /// each connection gets a worker process of its own. The token masters must present is taken
    /// from COSIM_TOKEN (never from the command line).
    Serve {
        /// Where to listen [default: loopback only].
        #[arg(long, default_value = "127.0.0.1:7411")]
        listen: String,
    },
    /// A worker process: one FMU instance, driven by the master over stdin and stdout (started by
    /// cosim itself for --isolate and by `cosim serve`).
    #[command(hide = true)]
    Worker {
        /// The descriptor of the shared memory the master made (none: frames on stdin/stdout).
        #[arg(long)]
        region: Option<i32>,
        /// The spin before sleeping, BUSY:YIELD in µs.
        #[arg(long)]
        spin: Option<cosim::execution::isolated::Spin>,
    },
    /// How the noise claim depends on the controller period: line and circle with sigma = 0.1 over
    /// periods h and seeds, run in parallel; writes noise_study.{csv,md,png} into the folder.
    NoiseStudy {
        /// line, circle, or both.
        #[arg(default_values_t = ["line".to_string(), "circle".to_string()])]
        scenarios: Vec<String>,
        /// Where noise_study.csv, noise_study.md and noise_study.png go.
        #[arg(long, default_value = "results")]
        out_dir: PathBuf,
        /// Seeds per period (1..N).
        #[arg(long, default_value_t = experiments::noise::DEFAULT_SEEDS)]
        seeds: usize,
        /// Controller periods in s [default: 0.001,0.002,0.005,0.01,0.02,0.05,0.1].
        #[arg(long, value_delimiter = ',')]
        periods: Vec<f64>,
        /// Parallel workers [default: the number of CPUs].
        #[arg(long)]
        jobs: Option<usize>,
        /// The coupled system.
        #[arg(long, default_value = "target/fmu/SphereRobot.ssp")]
        ssp: PathBuf,
    },
    /// Run the paper's four scenarios (line, circle, line-noise, circle-noise): CSV, plots, metrics;
    /// then the noise study (see noise-study).
    Paper {
        /// Where the CSV files, PNG plots and metrics.md go.
        #[arg(long, default_value = "results")]
        out_dir: PathBuf,
        /// The coupled system.
        #[arg(long, default_value = "target/fmu/SphereRobot.ssp")]
        ssp: PathBuf,
        /// Communication step in s.
        #[arg(long, default_value_t = STEP)]
        step: f64,
        /// Seeds per period in the noise study (0: no study).
        #[arg(long, default_value_t = experiments::noise::DEFAULT_SEEDS)]
        noise_seeds: usize,
        #[command(flatten)]
        coupling: Coupling,
    },
}

/// FMUs log (so that warnings such as an unstable gain choice reach the user) unless -q. `single`
/// is the instance of one FMU run alone: bare variable names refer to it.
pub fn options(c: &Coupling, quiet: bool, single: Option<&str>) -> Result<Options> {
    let overrides = c
        .set
        .iter()
        .map(|text| match single {
            Some(instance) => {
                let (name, value) = text
                    .split_once('=')
                    .with_context(|| format!("--set {text}: expected VARIABLE=VALUE"))?;
                Ok(Override {
                    instance: instance.to_string(),
                    variable: name.trim().to_string(),
                    value: value.trim().to_string(),
                })
            }
            None => text
                .parse::<Override>()
                .map_err(|e| anyhow::anyhow!("--set {e}")),
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Options {
        scheme: if c.jacobi {
            Scheme::Jacobi
        } else {
            Scheme::GaussSeidel
        },
        overrides,
        record: None,
        fmu_logging: !quiet,
        strict: c.strict,
        loops: LoopSettings {
            tolerance: c.loop_tolerance,
            max_iterations: c.loop_max_iterations.max(2),
        },
        interfaces: interfaces_for(&c.interfaces.interface, single)?,
        tolerances: Tolerances {
            rtol: c.rtol,
            atol: c.atol,
        },
        solvers: solvers(&c.solver),
        isolation: c.isolation.isolation(single)?,
        event_mode: c.event_mode,
        threads: c.threads.map(usize::from),
        algorithm: c.ecco.algorithm,
        ecco: c.ecco.settings(),
        rollback: c.ecco.rollback,
    })
}

/// `a.x,b.A[1,2]` into `a.x` and `b.A[1,2]`: commas inside an array index do not separate.
fn split_outside_brackets(list: &str) -> Vec<String> {
    let (mut parts, mut current, mut depth) = (Vec::new(), String::new(), 0usize);
    for c in list.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth = depth.saturating_sub(1),
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    parts.push(current);
    parts
}

pub fn parse_record(
    list: &[String],
    single: Option<&str>,
) -> Result<Option<Vec<(String, String)>>> {
    if list.is_empty() {
        return Ok(None);
    }
    list.iter()
        .flat_map(|r| split_outside_brackets(r))
        .map(|r| {
            if let Some(instance) = single {
                return Ok((instance.to_string(), r.trim().to_string()));
            }
            r.split_once('.')
                .map(|(i, v)| (i.trim().to_string(), v.trim().to_string()))
                .with_context(|| format!("--record {r}: expected INSTANCE.VARIABLE"))
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}
