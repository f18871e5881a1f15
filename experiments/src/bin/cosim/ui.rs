//! What the subcommands share: progress bars, the worker count, the packaged system's check.

use anyhow::{Result, bail};
use cosim::system::files;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

/// The packaged system must exist, and be a system, before anything runs on it.
pub fn require_packaged(ssp_file: &Path) -> Result<()> {
    if !ssp_file.exists() {
        bail!(
            "{} not found: package the FMUs first (./run.sh or cargo run --release -p build-tools -- package)",
            ssp_file.display()
        );
    }
    files::require_system(ssp_file).map(|_| ())
}

pub fn jobs_or_cpus(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

pub fn progress_bar(label: &str) -> ProgressBar {
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}")
            .expect("template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}
