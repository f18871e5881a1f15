//! The same importer on every platform: built for linux64 it loads `binaries/linux64/*.so`, built
//! for win64 (and run under wine in the tests) it loads `binaries/win64/*.dll`. Its outputs are
//! text, so the tests compare the platforms byte for byte.
//!
//!   platform-check circle PLANT_DIR CONTROLLER_DIR OUT.csv [--save-at K FILE] [--restore K FILE]
//!                           [--unchecked]
//!   platform-check table FMU_DIR OUT.txt
//!
//! The FMU folders are unpacked .fmu archives. `circle` runs the circle scenario's closed loop
//! (failing unless it equals the pure math bit for bit), optionally writing both FMU states at
//! communication point K or starting from such a file; `--unchecked` skips the comparison with the pure
//! math (to measure an older build whose math differs). `table` writes the state-machine table
//! and the hostile calls, failing on any mismatch with the standard.

use platform_check::{circle, library, table};

use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: platform-check circle PLANT_DIR CONTROLLER_DIR OUT.csv [--save-at K FILE] [--restore K FILE] [--unchecked]\n       platform-check table FMU_DIR OUT.txt";

fn at_point(args: &[String], flag: &str) -> Result<Option<(usize, PathBuf)>, String> {
    match args.iter().position(|a| a == flag) {
        None => Ok(None),
        Some(i) => {
            let k = args
                .get(i + 1)
                .and_then(|k| k.parse().ok())
                .ok_or(format!("{flag} needs a communication point index"))?;
            let file = args.get(i + 2).ok_or(format!("{flag} needs a file"))?;
            Ok(Some((k, PathBuf::from(file))))
        }
    }
}

fn run(args: &[String]) -> Result<(), String> {
    match args.first().map(String::as_str) {
        Some("circle") if args.len() >= 4 => {
            let plant = library::Fmu::load(args[1].as_ref())?;
            let controller = library::Fmu::load(args[2].as_ref())?;
            let options = circle::Options {
                unchecked: args.iter().any(|a| a == "--unchecked"),
                save_at: at_point(args, "--save-at")?,
                restore: at_point(args, "--restore")?,
            };
            let csv = circle::run(&plant, &controller, &options)?;
            std::fs::write(&args[3], csv).map_err(|e| format!("{}: {e}", args[3]))
        }
        Some("table") if args.len() == 3 => {
            let fmu = library::Fmu::load(args[1].as_ref())?;
            let mut report = table::Report {
                lines: Vec::new(),
                failures: Vec::new(),
            };
            table::state_machine(&fmu, &mut report);
            table::hostile(&fmu, &mut report);
            let mut text = report.lines.join("\n");
            text.push('\n');
            std::fs::write(&args[2], text).map_err(|e| format!("{}: {e}", args[2]))?;
            if report.failures.is_empty() {
                println!(
                    "{}: {} calls as the standard says",
                    fmu.model_identifier,
                    report.lines.len()
                );
                Ok(())
            } else {
                Err(report.failures.join("\n"))
            }
        }
        _ => Err(USAGE.to_string()),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("platform-check: {e}");
            ExitCode::FAILURE
        }
    }
}
