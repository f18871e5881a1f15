//! `cosim`: run systems of FMI 2.0 and 3.0 FMUs described in SSP, or one FMU alone, and the paper's
//! experiments.

mod args;
mod run;
mod studies;
mod ui;

use args::{Cli, Command, options};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        eprintln!("cosim: internal error: {info}");
    }));
    let cli = Cli::parse();
    cosim::logging::init(if cli.quiet { -1 } else { cli.verbose as i8 });
    ui::set_quiet(cli.quiet);
    let result = match &cli.command {
        Command::Run {
            system,
            stop,
            step,
            out,
            record,
            coupling,
        } => run::run(
            system,
            *stop,
            *step,
            out.as_deref(),
            record,
            coupling,
            cli.quiet,
        ),
        Command::Inspect { path, interfaces } => {
            cosim::inspect::inspect(path, &interfaces.interface).map(|text| print!("{text}"))
        }
        Command::Sweep {
            cases,
            out,
            jobs,
            ssp,
        } => studies::sweep(cases, out, *jobs, ssp),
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
        } => studies::tune(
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
            .and_then(|opts| studies::paper(out_dir, ssp, *step, *noise_seeds, opts)),
        Command::NoiseStudy {
            scenarios,
            out_dir,
            seeds,
            periods,
            jobs,
            ssp,
        } => studies::noise_study(out_dir, ssp, scenarios, periods, *seeds, *jobs)
            .map(|text| ui::say!("{text}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
