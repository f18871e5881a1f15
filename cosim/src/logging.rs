//! FMU log messages (fmi2::instance forwards them to `log` with the instance name as target) go to
//! the terminal through env_logger, filtered by -v/-q; the last lines of each instance are kept so
//! that a failure report can quote what the FMU itself said.

use std::collections::{HashMap, VecDeque};
use std::sync::{Mutex, OnceLock};

const KEPT_LINES: usize = 20;

struct CapturingLogger {
    terminal: env_logger::Logger,
    recent: Mutex<HashMap<String, VecDeque<String>>>,
}

static LOGGER: OnceLock<&'static CapturingLogger> = OnceLock::new();

/// FMU callback messages carry this module path (fmi2::instance sets it).
pub const FMU_MESSAGES: &str = "logger";

fn is_fmu_message(record: &log::Record) -> bool {
    record.module_path() == Some(FMU_MESSAGES)
}

impl log::Log for CapturingLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::max_level()
    }

    fn log(&self, record: &log::Record) {
        if is_fmu_message(record)
            && let Ok(mut recent) = self.recent.lock()
        {
            let lines = recent.entry(record.target().to_string()).or_default();
            if lines.len() == KEPT_LINES {
                lines.pop_front();
            }
            lines.push_back(format!("[{}] {}", record.level(), record.args()));
        }
        if self.terminal.matches(record) {
            self.terminal.log(record);
        }
    }

    fn flush(&self) {
        log::Log::flush(&self.terminal);
    }
}

/// Verbosity: -1 errors only, 0 warnings, 1 info, 2 debug, 3 trace.
pub fn init(verbosity: i8) {
    let level = match verbosity {
        i8::MIN..=-1 => log::LevelFilter::Error,
        0 => log::LevelFilter::Warn,
        1 => log::LevelFilter::Info,
        2 => log::LevelFilter::Debug,
        _ => log::LevelFilter::Trace,
    };
    let terminal = env_logger::Builder::new()
        .filter_level(level)
        .format_timestamp(None)
        .parse_env("COSIM_LOG")
        .build();
    let logger: &'static CapturingLogger = Box::leak(Box::new(CapturingLogger {
        terminal,
        recent: Mutex::new(HashMap::new()),
    }));
    if log::set_logger(logger).is_ok() {
        // FMU messages are captured even when the terminal shows fewer.
        log::set_max_level(level.max(log::LevelFilter::Info));
        let _ = LOGGER.set(logger);
    }
}

/// The last lines an FMU instance logged, oldest first.
pub fn recent(instance: &str) -> Vec<String> {
    LOGGER
        .get()
        .and_then(|l| {
            l.recent.lock().ok().map(|r| {
                r.get(instance)
                    .map(|v| v.iter().cloned().collect())
                    .unwrap_or_default()
            })
        })
        .unwrap_or_default()
}

/// Forget what an instance logged (e.g. between the runs of a sweep).
pub fn clear(instance: &str) {
    if let Some(l) = LOGGER.get()
        && let Ok(mut r) = l.recent.lock()
    {
        r.remove(instance);
    }
}
