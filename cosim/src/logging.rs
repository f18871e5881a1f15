//! FMU log messages go to the terminal through env_logger (target: the instance name), filtered by
//! -v/-q; each instance also keeps its own last lines (`FmuLog`, reached through the callback's
//! environment pointer) so that a failure report can quote what that FMU itself said, whatever the
//! terminal shows and however many simulations of the same system run in parallel (a sweep).

use std::collections::VecDeque;
use std::sync::Mutex;

const KEPT_LINES: usize = 20;

/// FMU callback messages carry this module path (`fmu_message` sets it).
pub const FMU_MESSAGES: &str = "logger";

/// The last lines one FMU instance logged. Owned by the instance; keyed by nothing global, so two
/// instances of the same name in two threads never see each other's lines.
#[derive(Debug, Default)]
pub struct FmuLog {
    lines: Mutex<VecDeque<String>>,
}

impl FmuLog {
    /// Keep one line, dropping the oldest beyond the last `KEPT_LINES`.
    pub fn push(&self, level: log::Level, text: &str) {
        if let Ok(mut lines) = self.lines.lock() {
            if lines.len() == KEPT_LINES {
                lines.pop_front();
            }
            lines.push_back(format!("[{level}] {text}"));
        }
    }

    /// The kept lines, oldest first.
    pub fn recent(&self) -> Vec<String> {
        self.lines
            .lock()
            .map(|l| l.iter().cloned().collect())
            .unwrap_or_default()
    }

    /// Forget the kept lines (e.g. after fmi2Reset, between the runs of a sweep).
    pub fn clear(&self) {
        if let Ok(mut lines) = self.lines.lock() {
            lines.clear();
        }
    }
}

/// One message of an FMU's logger callback (either FMI version): kept by its instance's log
/// where the FMU passed our environment back, and shown with the instance name as target.
pub(crate) fn fmu_message(
    kept: Option<&FmuLog>,
    instance: &str,
    level: log::Level,
    category: &str,
    message: &str,
) {
    let text = if category.is_empty() || category == "(NULL)" {
        message.to_string()
    } else {
        format!("[{category}] {message}")
    };
    if let Some(kept) = kept {
        kept.push(level, &text);
    }
    log::logger().log(
        &log::Record::builder()
            .args(format_args!("{text}"))
            .level(level)
            .module_path(Some(FMU_MESSAGES))
            .target(instance)
            .build(),
    );
}

/// Verbosity: -1 errors only, 0 warnings, 1 info, 2 debug, 3 trace; `COSIM_LOG` refines it.
pub fn init(verbosity: i8) {
    let level = match verbosity {
        i8::MIN..=-1 => log::LevelFilter::Error,
        0 => log::LevelFilter::Warn,
        1 => log::LevelFilter::Info,
        2 => log::LevelFilter::Debug,
        _ => log::LevelFilter::Trace,
    };
    // No timestamps: env_logger is built without them (its `humantime` feature).
    let _ = env_logger::Builder::new()
        .filter_level(level)
        .parse_env("COSIM_LOG")
        .try_init();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_last_lines_of_its_own_instance() {
        let (a, b) = (FmuLog::default(), FmuLog::default());
        for i in 0..KEPT_LINES + 3 {
            a.push(log::Level::Info, &format!("line {i}"));
        }
        b.push(log::Level::Error, "other");
        let lines = a.recent();
        assert_eq!(lines.len(), KEPT_LINES);
        assert_eq!(lines[0], "[INFO] line 3");
        assert_eq!(b.recent(), ["[ERROR] other"]);
        a.clear();
        assert!(a.recent().is_empty());
        assert_eq!(b.recent().len(), 1);
    }
}
