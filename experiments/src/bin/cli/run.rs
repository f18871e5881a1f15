//! `cosim run`: a system, or one FMU alone, to CSV, with what each FMU got and how the run went.

use crate::args::{Coupling, options, parse_record};
use crate::ui::{progress_bar, say};
use anyhow::{Context, Result, bail};
use cosim::algorithm::Scheme;
use cosim::execution::{Execution, Observer, Options, Origin};
use cosim::observer::CsvObserver;
use cosim::solver::Report;
use cosim::system::files;
use std::path::Path;

pub fn run(
    system: &Path,
    stop: Option<f64>,
    step: Option<f64>,
    out: Option<&Path>,
    record: &[String],
    coupling: &Coupling,
    quiet: bool,
) -> Result<()> {
    let loaded = files::load(system)?;
    let structure = &loaded.structure;
    let single = loaded
        .single
        .as_ref()
        .map(|(instance, _)| instance.as_str());
    let stop = loaded.stop_time(stop, system)?;
    let opts = options(coupling, quiet, single)?;
    let step = loaded.step_size(step, stop, &opts.interfaces);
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
    let mut execution = Execution::new(structure, &opts)?;
    // One FMU alone: columns by the bare variable names, as fmpy writes them.
    let columns: Vec<String> = execution
        .columns()
        .iter()
        .map(|c| loaded.column_name(c).to_string())
        .collect();
    let mut csv = match out {
        Some(out) => Some(CsvObserver::create_typed(
            out,
            &columns,
            execution.column_kinds(),
        )?),
        None => None,
    };
    say_tolerances(&execution.tolerance_report());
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
    let ecco = execution.ecco_report();
    let steps = match ecco {
        Some(r) => r.steps,
        None => execution.steps(stop, step)?,
    };
    say_solvers(&execution.solver_report(), steps as u64);
    if let Some(r) = ecco {
        say!(
            "ECCO: {} steps of {:e} to {:e} s (tolerances rel {:e}, abs {:e}; bounds {:e} to {:e} s), {} taken again",
            r.steps,
            r.smallest,
            r.largest,
            r.params.rel_tolerance,
            r.params.abs_tolerance,
            r.params.min_step_size,
            r.params.max_step_size,
            r.retries
        );
    }
    if execution.has_loops() {
        let l = execution.loop_stats();
        say!(
            "algebraic loops: {} solves, {:.2} iterations on average, {} at most",
            l.solves,
            l.iterations as f64 / l.solves.max(1) as f64,
            l.max_iterations
        );
    }
    say!(
        "{}: {} steps {} to t = {stop} in {:.0} ns per step ({} order: {}), {} columns -> {}",
        system.display(),
        steps,
        if ecco.is_some() {
            "(ECCO's)".to_string()
        } else {
            format!("of {step} s")
        },
        elapsed.as_secs_f64() * 1e9 / steps.max(1) as f64,
        if execution.scheme() == Scheme::Jacobi {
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

/// Up to this many FMUs the report has a line for each; above, one line per kind of line.
const HANDFUL: usize = 5;

/// Each FMU's tolerance and where it came from; a large system's as counts per kind.
fn say_tolerances(report: &[(String, Option<f64>, Origin)]) {
    let line = |tolerance: &Option<f64>, origin: &Origin| match tolerance {
        Some(t) => format!("relative tolerance {t} ({})", origin.describe()),
        None => format!(
            "no tolerance ({}; toleranceDefined = false: the FMU keeps its own)",
            origin.describe()
        ),
    };
    if report.len() <= HANDFUL {
        for (name, tolerance, origin) in report {
            say!("{name}: {}", line(tolerance, origin));
        }
        return;
    }
    for (what, names) in grouped(report.iter().map(|(n, t, o)| (line(t, o), n))) {
        say!("{} FMUs ({}): {what}", names.len(), first_names(&names));
    }
}

/// The Model Exchange solvers' counts, per instance or summed over a large system, and where a
/// solver took far more steps than the communication grid has: the sign of a stiff model under an
/// explicit method, or of one that chatters.
fn say_solvers(report: &[(String, Report, u64)], communication_steps: u64) {
    let described = |r: &Report| {
        let method = match r.switched_at {
            Some(t) => format!("{} (from Dormand-Prince 5(4), stiff at t = {t})", r.method),
            None => r.method.to_string(),
        };
        let jacobians = match (r.jacobians, r.jacobian_by) {
            (0, _) => String::new(),
            (n, Some(by)) => format!(", {n} Jacobians ({by}: {} calls)", r.jacobian_calls),
            (n, None) => format!(", {n} Jacobians"),
        };
        format!(
            "{method}: {} steps ({} rejected), {} derivative evaluations{jacobians}",
            r.accepted, r.rejected, r.evaluations
        )
    };
    if report.len() <= HANDFUL {
        for (name, r, events) in report {
            say!(
                "{name}: Model Exchange, {}, {events} event iterations",
                described(r)
            );
        }
    } else {
        let sum = |f: fn(&Report) -> u64| report.iter().map(|(_, r, _)| f(r)).sum::<u64>();
        let events: u64 = report.iter().map(|(_, _, e)| e).sum();
        let bdf = report.iter().filter(|(_, r, _)| r.method == "BDF").count();
        say!(
            "{} Model Exchange FMUs ({bdf} with BDF): {} steps ({} rejected), {} derivative evaluations, {} Jacobians, {events} event iterations in all",
            report.len(),
            sum(|r| r.accepted),
            sum(|r| r.rejected),
            sum(|r| r.evaluations),
            sum(|r| r.jacobians)
        );
    }
    for (name, r, _) in report {
        if r.accepted > 10_000 && r.accepted > 100 * communication_steps.max(1) {
            say!(
                "{name}: its solver took {} steps for {communication_steps} communication steps: a stiff model under an explicit method (try --solver bdf), or one that chatters",
                r.accepted
            );
        }
    }
}

/// Names by the line they would have had, in the order each line first appears.
fn grouped<'a>(lines: impl Iterator<Item = (String, &'a String)>) -> Vec<(String, Vec<&'a str>)> {
    let mut groups: Vec<(String, Vec<&str>)> = Vec::new();
    for (line, name) in lines {
        match groups.iter_mut().find(|(l, _)| *l == line) {
            Some((_, names)) => names.push(name),
            None => groups.push((line, vec![name])),
        }
    }
    groups
}

/// The first few names of a group, and how many more there are.
fn first_names(names: &[&str]) -> String {
    let shown = names[..names.len().min(3)].join(", ");
    match names.len() {
        n if n > 3 => format!("{shown} and {} more", n - 3),
        _ => shown,
    }
}
