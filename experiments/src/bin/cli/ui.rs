//! What the subcommands share: what they say besides errors (nothing under `-q`), progress bars,
//! the worker count, the packaged system's check.

use anyhow::{Result, bail};
use cosim::system::file_kind;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// `-q`: errors only.
static QUIET: AtomicBool = AtomicBool::new(false);

pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// `println!` for what a command reports besides its errors and its output files (a run's
/// summary, tolerances, counts): nothing under `-q`.
macro_rules! say {
    ($($arg:tt)*) => {
        if !$crate::ui::quiet() {
            println!($($arg)*);
        }
    };
}
pub(crate) use say;

/// The packaged system must exist, and be a system, before anything runs on it.
pub fn require_packaged(ssp_file: &Path) -> Result<()> {
    if !ssp_file.exists() {
        bail!(
            "{} not found: package the FMUs first (./run.sh or cargo run --release -p build-tools -- package)",
            ssp_file.display()
        );
    }
    file_kind::require_system(ssp_file).map(|_| ())
}

pub fn jobs_or_cpus(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

pub fn progress_bar(label: &str) -> ProgressBar {
    if quiet() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}")
            .expect("template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}
