//! `cosim`: run FMI 2.0 Co-Simulation systems described in SSP, and the paper's experiments.

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use master::algorithm::Scheme;
use master::execution::{Choice, Execution, Observer, Options, Override, Tolerances};
use master::experiments::{self, plots};
use master::observer::CsvObserver;
use master::system::files;
use sphere_math::scenario::{STEP, paper_scenarios};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "cosim",
    version,
    about = "Co-simulation master for FMI 2.0 Co-Simulation FMUs",
    long_about = "Couples FMI 2.0 Co-Simulation FMUs described by an SSP 1.0 system (a .ssp archive, or a \
                  .ssd file with the FMUs beside it), steps them at a fixed communication step in an order \
                  derived from their direct feedthrough, and writes every communication point to CSV.\n\n\
                  Examples:\n  cosim run target/fmu/SphereRobot.ssp --stop 60 --step 0.01 --out run.csv\n  \
                  cosim run SYSTEM.ssp --stop 60 --step 0.01 --out run.csv --set plant.R=0.35 --set controller.fbeta=6\n  \
                  cosim paper --out-dir results\n  \
                  cosim sweep cases.csv --out results.csv --jobs 2\n  \
                  cosim tune line --bounds fx=0.5:3,fbeta=1:8 --out tuning"
)]
struct Cli {
    /// More output: -v shows the FMUs' info messages, -vv debug, -vvv trace.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Only errors.
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone)]
struct Coupling {
    /// Start value INSTANCE.VARIABLE=VALUE (for one FMU: VARIABLE=VALUE), applied before
    /// initialization (repeatable).
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    set: Vec<String>,
    /// Step all FMUs in parallel from the previous values (Jacobi) instead of in feedthrough order.
    #[arg(long)]
    jacobi: bool,
    /// Warnings become errors: start values the FMU does not hold after initialization, and
    /// model descriptions that break FMI 2.0's rules.
    #[arg(long)]
    strict: bool,
    /// Algebraic loops: converged when no value changes by more than TOL * max(1, |value|).
    #[arg(long, value_name = "TOL", default_value_t = 1e-10)]
    loop_tolerance: f64,
    /// Algebraic loops: passes allowed per communication point before the run stops.
    #[arg(long, value_name = "N", default_value_t = 100)]
    loop_max_iterations: usize,
    #[command(flatten)]
    interfaces: InterfaceArgs,
    /// Relative tolerance for every FMU: given to fmi2SetupExperiment (Co-Simulation and Model
    /// Exchange) and to the solver of Model Exchange FMUs [default: each model's DefaultExperiment
    /// tolerance; where it has none, Co-Simulation FMUs get none and the solver 1e-6].
    #[arg(long, value_name = "TOL", value_parser = positive)]
    rtol: Option<f64>,
    /// Model Exchange FMUs: absolute tolerance of a state of nominal 1 (scaled by each state's
    /// nominal value) [default: --rtol, as FMPy does].
    #[arg(long, value_name = "TOL", value_parser = positive)]
    atol: Option<f64>,
}

#[derive(Args, Clone)]
struct InterfaceArgs {
    /// Run INSTANCE through this interface: cs (CoSimulation), me (ModelExchange) or any;
    /// overrides the system's implementation attribute (repeatable; for one FMU: cs|me|any).
    #[arg(long = "interface", value_name = "INSTANCE=cs|me|any", value_parser = interface_choice)]
    interface: Vec<(String, Choice)>,
}

/// `INSTANCE=cs|me|any`, or a bare choice (the instance left empty: one FMU run alone).
fn interface_choice(s: &str) -> Result<(String, Choice), String> {
    match s.split_once('=') {
        Some((name, choice)) => Ok((name.trim().to_string(), choice.trim().parse()?)),
        None => Ok((String::new(), s.trim().parse()?)),
    }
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
                bail!("--interface: name the instance (INSTANCE=cs|me|any) for a system")
            }
            (false, _) => Ok((name.clone(), *choice)),
        })
        .collect()
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

#[derive(Subcommand)]
enum Command {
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
        /// Record only these variables (comma-separated INSTANCE.VAR; for one FMU: VAR)
        /// [default: every output].
        #[arg(long, value_delimiter = ',')]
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
        #[arg(long, default_value_t = master::experiments::noise::DEFAULT_SEEDS)]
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
        #[arg(long, default_value_t = master::experiments::noise::DEFAULT_SEEDS)]
        noise_seeds: usize,
        #[command(flatten)]
        coupling: Coupling,
    },
}

/// The packaged system must exist, and be a system, before anything runs on it.
fn require_packaged(ssp_file: &Path) -> Result<()> {
    if !ssp_file.exists() {
        bail!(
            "{} not found: package the FMUs first (./run.sh or cargo run --release -p build-tools -- package)",
            ssp_file.display()
        );
    }
    files::require_system(ssp_file).map(|_| ())
}

fn jobs_or_cpus(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The noise study into `out_dir`; returns its Markdown.
fn noise_study(
    out_dir: &Path,
    ssp_file: &Path,
    scenarios: &[String],
    periods: &[f64],
    seeds: usize,
    jobs: Option<usize>,
) -> Result<String> {
    use master::experiments::noise::{self, PERIODS, Study};
    require_packaged(ssp_file)?;
    let periods = if periods.is_empty() {
        PERIODS.to_vec()
    } else {
        periods.to_vec()
    };
    let study = Study::new(scenarios, &periods, seeds)?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let jobs = jobs_or_cpus(jobs);
    let total = study.scenarios.len() * study.periods.len() * (study.seeds + 1);
    let bar = progress_bar("noise study");
    bar.set_length(total as u64);
    let started = std::time::Instant::now();
    let runner = master::experiments::sweep::Runner::new(jobs)?;
    let runs = noise::run(&study, ssp_file, &runner, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let (csv, md, png) = noise::output_paths(out_dir);
    noise::write_csv(&csv, &runs)?;
    let summary = noise::summarise(&study, &runs);
    plots::noise_study(&png, &summary)?;
    let text = noise::markdown(&study, &summary);
    std::fs::write(&md, &text).with_context(|| format!("writing {}", md.display()))?;
    println!(
        "noise study: {total} runs on {jobs} workers in {:.1} s -> {}, {}, {}",
        started.elapsed().as_secs_f64(),
        csv.display(),
        md.display(),
        png.display()
    );
    Ok(text)
}

/// FMUs log (so that warnings such as an unstable gain choice reach the user) unless -q. `single`
/// is the instance of one FMU run alone: bare variable names refer to it.
fn options(c: &Coupling, quiet: bool, single: Option<&str>) -> Result<Options> {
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
        loops: master::execution::LoopSettings {
            tolerance: c.loop_tolerance,
            max_iterations: c.loop_max_iterations.max(2),
        },
        interfaces: interfaces_for(&c.interfaces.interface, single)?,
        tolerances: Tolerances {
            rtol: c.rtol,
            atol: c.atol,
        },
    })
}

fn progress_bar(label: &str) -> ProgressBar {
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}")
            .expect("template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

fn parse_record(list: &[String], single: Option<&str>) -> Result<Option<Vec<(String, String)>>> {
    if list.is_empty() {
        return Ok(None);
    }
    list.iter()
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

fn run(
    system: &Path,
    stop: Option<f64>,
    step: Option<f64>,
    out: Option<&Path>,
    record: &[String],
    coupling: &Coupling,
    quiet: bool,
) -> Result<()> {
    let loaded = files::load(system)?;
    let structure = loaded.structure;
    let single = loaded
        .single
        .as_ref()
        .map(|(instance, _)| instance.as_str());
    let stop = match (stop.or(structure.stop_time), single) {
        (Some(s), _) => s,
        // As fmpy simulate: one second when the model suggests nothing.
        (None, Some(_)) => structure.start_time + 1.0,
        (None, None) => bail!(
            "no --stop given and {} has no DefaultExperiment stopTime",
            system.display()
        ),
    };
    let step = match (step, &loaded.single) {
        (Some(h), _) => h,
        (None, Some((_, md))) => files::default_step(md, structure.start_time, stop),
        (None, None) => STEP,
    };
    let opts = options(coupling, quiet, single)?;
    if out.is_none() && !record.is_empty() {
        bail!("--record needs --out (the file to record into)");
    }
    let opts = Options {
        // Without a file only the connected outputs are read.
        record: if out.is_none() {
            Some(Vec::new())
        } else {
            parse_record(record, single)?
        },
        ..opts
    };
    let mut execution = Execution::new(&structure, &opts)?;
    // One FMU alone: columns by the bare variable names, as fmpy writes them.
    let columns: Vec<String> = match single {
        Some(instance) => execution
            .columns()
            .iter()
            .map(|c| c[instance.len() + 1..].to_string())
            .collect(),
        None => execution.columns().to_vec(),
    };
    let mut csv = match out {
        Some(out) => Some(CsvObserver::create_typed(
            out,
            &columns,
            execution.column_kinds(),
        )?),
        None => None,
    };
    for (name, tolerance, origin) in execution.tolerance_report() {
        match tolerance {
            Some(t) => println!("{name}: relative tolerance {t} ({})", origin.describe()),
            None => println!(
                "{name}: no tolerance ({}; fmi2SetupExperiment with toleranceDefined = false)",
                origin.describe()
            ),
        }
    }
    let bar = progress_bar("simulating");
    let observer = csv.as_mut().map(|c| c as &mut dyn Observer);
    let result = execution.run(stop, step, observer, &|k, n| {
        bar.set_length(n as u64);
        bar.set_position(k as u64);
    });
    bar.finish_and_clear();
    if let Some(csv) = csv.as_mut() {
        csv.finish()?;
    }
    let elapsed = result.with_context(|| match out {
        Some(out) => format!(
            "the run stopped; the rows computed so far are in {}",
            out.display()
        ),
        None => "the run stopped".to_string(),
    })?;
    let steps = execution.steps(stop, step)?;
    for (name, stats, events) in execution.solver_report() {
        println!(
            "{name}: Model Exchange, Dormand-Prince 5(4): {} steps ({} rejected), {} derivative evaluations, {events} event iterations",
            stats.accepted, stats.rejected, stats.evaluations
        );
    }
    if execution.has_loops() {
        let l = execution.loop_stats();
        println!(
            "algebraic loops: {} solves, {:.2} iterations on average, {} at most",
            l.solves,
            l.iterations as f64 / l.solves.max(1) as f64,
            l.max_iterations
        );
    }
    println!(
        "{}: {} steps of {step} s to t = {stop} in {:.0} ns per step ({} order: {}), {} columns -> {}",
        system.display(),
        steps,
        elapsed.as_secs_f64() * 1e9 / steps as f64,
        if opts.scheme == Scheme::Jacobi {
            "Jacobi"
        } else {
            "Gauss-Seidel"
        },
        execution.order().join(", "),
        execution.columns().len(),
        out.map_or("not recorded (no --out)".to_string(), |o| o
            .display()
            .to_string())
    );
    Ok(())
}

fn paper(
    out_dir: &Path,
    ssp_file: &Path,
    step: f64,
    noise_seeds: usize,
    opts: Options,
) -> Result<()> {
    require_packaged(ssp_file)?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let mut runs = Vec::new();
    for s in paper_scenarios() {
        let csv = out_dir.join(format!("{}.csv", s.name));
        let bar = progress_bar(s.name);
        let run = experiments::run_scenario(ssp_file, &s, step, &csv, &opts, &|k, n| {
            bar.set_length(n as u64);
            bar.set_position(k as u64);
        })?;
        bar.finish_and_clear();
        let figures = plots::scenario_figures(out_dir, s.name, &run.table)?;
        let m = &run.metrics;
        println!(
            "{:>12}: steady max position error {:.2} mm, mean path distance {:.2} mm, max |u1| {:.3} rad/s, max |u2| {:.3} rad/s -> {} + {} plots",
            s.name,
            m.steady_max_position_error * 1e3,
            m.mean_path_distance * 1e3,
            m.max_abs_motor1_speed,
            m.max_abs_motor2_speed,
            csv.display(),
            figures.len()
        );
        runs.push(run);
    }
    let table = experiments::markdown(&runs);
    let claims = experiments::claims(&runs);
    let text = format!(
        "# The paper's experiments\n\nStep {step} s, {} scheme. Metrics as the README defines them (The model, experiments and metrics; steady window t >= T/2).\n\n{table}\n## The paper's claims\n\n{claims}",
        if opts.scheme == Scheme::Jacobi {
            "Jacobi"
        } else {
            "Gauss-Seidel (zero-delay)"
        }
    );
    let md = out_dir.join("metrics.md");
    std::fs::write(&md, &text).with_context(|| format!("writing {}", md.display()))?;
    println!("\n{table}\n{claims}\nwritten: {}", md.display());
    if noise_seeds > 0 {
        let study = noise_study(
            out_dir,
            ssp_file,
            &["line".to_string(), "circle".to_string()],
            &[],
            noise_seeds,
            None,
        )?;
        println!("\n{study}");
    }
    Ok(())
}

fn sweep(cases_file: &Path, out: &Path, jobs: Option<usize>, ssp_file: &Path) -> Result<()> {
    use master::experiments::sweep::{Outcome, read_cases, run_cases, write_results};
    require_packaged(ssp_file)?;
    let cases = read_cases(cases_file)?;
    let jobs = jobs_or_cpus(jobs);
    let bar = progress_bar("cases");
    bar.set_length(cases.len() as u64);
    let started = std::time::Instant::now();
    let outcomes = run_cases(ssp_file, &cases, jobs, &|| bar.inc(1))?;
    let seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    write_results(out, &cases, &outcomes)?;
    let count = |f: fn(&Outcome) -> bool| outcomes.iter().filter(|o| f(o)).count();
    println!(
        "{} cases on {jobs} workers in {seconds:.2} s ({:.1} simulations/s): {} ok, {} error, {} diverged -> {}",
        cases.len(),
        cases.len() as f64 / seconds,
        count(|o| matches!(o, Outcome::Ok(_))),
        count(|o| matches!(o, Outcome::Error(_))),
        count(|o| matches!(o, Outcome::Diverged(_))),
        out.display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn tune(
    objective: &str,
    bounds: &str,
    seeds: usize,
    metric: &str,
    grid: usize,
    iterations: u64,
    out: &Path,
    jobs: Option<usize>,
    ssp_file: &Path,
) -> Result<()> {
    use master::experiments::tune::{
        Bounds, FACTORS, Tuner, metric_index, output_paths, parse_objective, write_candidates,
    };
    let metric_number = metric_index(metric)?;
    let terms = parse_objective(objective)?;
    if terms.is_empty() {
        bail!("no scenario given");
    }
    let bounds = Bounds::parse(bounds)?;
    require_packaged(ssp_file)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let bar = progress_bar("candidates");
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} {pos} evaluated {elapsed}").expect("template"),
    );
    let started = std::time::Instant::now();
    let tuner = Tuner {
        ssp: ssp_file,
        terms,
        seeds,
        metric: metric_number,
        runner: master::experiments::sweep::Runner::new(jobs_or_cpus(jobs))?,
        bounds,
        candidates: Default::default(),
        progress: &|n| bar.set_position(n as u64),
    };
    let best = master::experiments::tune::tune(&tuner, grid, iterations)?;
    bar.finish_and_clear();
    let candidates = tuner
        .candidates
        .into_inner()
        .map_err(|_| anyhow::anyhow!("candidate list poisoned"))?;
    let (csv_path, md_path) = output_paths(out);
    write_candidates(&csv_path, &candidates)?;
    let count = |s: &str| candidates.iter().filter(|c| c.status == s).count();
    let summary = format!(
        "{} candidates in {:.1} s: {} ok, {} unstable (fbeta <= fy, not run), {} diverged, {} error",
        candidates.len(),
        started.elapsed().as_secs_f64(),
        count("ok"),
        count("unstable"),
        count("diverged"),
        count("error")
    );
    let Some(best) = best else {
        bail!(
            "{summary}: no candidate could be scored (see {})",
            csv_path.display()
        );
    };
    let factors: Vec<String> = FACTORS
        .iter()
        .zip(best.factors)
        .map(|(n, v)| format!("{n} = {v:.4}"))
        .collect();
    let mut text = format!(
        "# Tuning `{objective}`\n\n{summary}.\n\nBest ({} phase): {}; objective ({metric}, averaged over {seeds} seed(s) in noisy scenarios) {:.6}.\n",
        best.phase,
        factors.join(", "),
        best.objective.unwrap_or(f64::NAN)
    );
    if let Some(m) = best.metrics {
        text.push_str("\n| metric | value |\n|---|---:|\n");
        for (n, v) in sphere_math::scenario::Metrics::NAMES.iter().zip(m.values()) {
            text.push_str(&format!("| {n} | {v:.6} |\n"));
        }
    }
    std::fs::write(&md_path, &text).with_context(|| format!("writing {}", md_path.display()))?;
    println!(
        "{text}\ncandidates: {}\nbest: {}",
        csv_path.display(),
        md_path.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        eprintln!("cosim: internal error: {info}");
    }));
    let cli = Cli::parse();
    master::logging::init(if cli.quiet { -1 } else { cli.verbose as i8 });
    let result = match &cli.command {
        Command::Run {
            system,
            stop,
            step,
            out,
            record,
            coupling,
        } => run(
            system,
            *stop,
            *step,
            out.as_deref(),
            record,
            coupling,
            cli.quiet,
        ),
        Command::Inspect { path, interfaces } => {
            master::inspect::inspect(path, &interfaces.interface).map(|text| print!("{text}"))
        }
        Command::Sweep {
            cases,
            out,
            jobs,
            ssp,
        } => sweep(cases, out, *jobs, ssp),
        Command::Tune {
            scenario,
            bounds,
            seeds,
            metric,
            grid,
            iterations,
            out,
            jobs,
            ssp,
        } => tune(
            scenario,
            bounds,
            *seeds,
            metric,
            *grid,
            *iterations,
            out,
            *jobs,
            ssp,
        ),
        Command::Paper {
            out_dir,
            ssp,
            step,
            noise_seeds,
            coupling,
        } => options(coupling, cli.quiet, None)
            .and_then(|opts| paper(out_dir, ssp, *step, *noise_seeds, opts)),
        Command::NoiseStudy {
            scenarios,
            out_dir,
            seeds,
            periods,
            jobs,
            ssp,
        } => noise_study(out_dir, ssp, scenarios, periods, *seeds, *jobs)
            .map(|text| print!("{text}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
