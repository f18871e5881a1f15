//! `cosim`: run systems of FMI 2.0 and 3.0 FMUs described in SSP, or one FMU alone, and the paper's
//! experiments.

mod args;
mod ecco_args;
mod numbers;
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
    if let Command::Worker { region, spin } = cli.command {
        // Its log lines go to the master, not to a terminal: it installs its own logger.
        let args = cosim::execution::isolated::WorkerArgs { region, spin };
        return match cosim::execution::isolated::worker_main(args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("cosim worker: {e:#}");
                ExitCode::FAILURE
            }
        };
    }
    cosim::execution::crash::install();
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
            isolation,
        } => isolation
            .isolation(None)
            .and_then(|isolation| studies::sweep(cases, out, *jobs, ssp, isolation)),
        Command::Serve { listen } => serve(listen),
        Command::Worker { .. } => Err(anyhow::anyhow!(
            "internal: the worker is served before logging starts"
        )),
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

/// `cosim serve`: the token from the environment, never the command line.
fn serve(listen: &str) -> anyhow::Result<()> {
    let token = std::env::var(cosim::execution::isolated::TOKEN_VARIABLE)
        .ok()
        .filter(|t| !t.is_empty());
    let Some(token) = token else {
        anyhow::bail!(
            "cosim serve: set {} to the token masters must present",
            cosim::execution::isolated::TOKEN_VARIABLE
        );
    };
    let program = std::env::current_exe()?;
    cosim::execution::isolated::serve(
        listen,
        (&program, &["worker".to_string()]),
        &token,
        &|address| eprintln!("cosim serve: serving FMU instances on {address}"),
    )
}
