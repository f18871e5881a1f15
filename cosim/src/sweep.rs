//! Many runs of one system: cases on worker threads, each thread loading the system once and
//! resetting its FMUs between cases (`fmi2Reset`, `fmi3Reset`), outcomes in the cases' order.
//! What a case sets and what it keeps of its run is the caller's: `cosim sweep` computes the
//! sphere's metrics, the Python package keeps the recorded values. A case that fails leaves its
//! thread to load the system afresh for the next one (its FMUs may be in an error state; an
//! isolated one's worker process is gone).

use crate::execution::isolated::{FaultKind, WorkerFault};
use crate::execution::{Execution, Options};
use crate::system::files::{self, Loaded};
use anyhow::Result;
use rayon::prelude::*;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// What a worker thread holds between cases.
pub struct Loading {
    // Before `loaded`: the FMUs are freed before the unpacked system's folder goes.
    pub execution: Execution,
    pub loaded: Loaded,
    /// Whether this case is the first since loading (nothing to reset).
    pub fresh: bool,
}

struct Cached {
    runner: u64,
    system_file: PathBuf,
    loading: Loading,
}

thread_local! {
    // FMU instances stay on the thread that made them: each worker keeps its own.
    static CACHE: RefCell<Option<Cached>> = const { RefCell::new(None) };
}

/// Tells runners apart in the threads' caches (their options differ).
static RUNNERS: AtomicU64 = AtomicU64::new(0);

/// Worker threads that keep their loaded systems for as long as the runner lives (a tuning loop
/// runs a few cases at a time without loading again).
pub struct Runner {
    pool: rayon::ThreadPool,
    options: Options,
    id: u64,
    /// Systems already looked at: whether one of their FMUs can be instantiated only once per
    /// process and runs in this one (their cases then run one at a time).
    once_per_process: std::sync::Mutex<Vec<(PathBuf, bool)>>,
}

impl Drop for Runner {
    /// Every loaded system freed on its thread before the runner is gone (the pool's threads end
    /// later, on their own): a caller sees its FMUs terminated and freed when the runner is.
    fn drop(&mut self) {
        let id = self.id;
        self.pool.broadcast(|_| {
            CACHE.with_borrow_mut(|cache| {
                if cache.as_ref().is_some_and(|c| c.runner == id) {
                    *cache = None;
                }
            })
        });
    }
}

/// The status a sweep's table gives a failed case: `timeout` or `crashed` where an isolated
/// FMU's worker failed (`lost`: its connection), else `error`.
pub fn status_of(e: &anyhow::Error) -> &'static str {
    match e.downcast_ref::<WorkerFault>().map(|f| f.kind) {
        Some(FaultKind::Timeout) => "timeout",
        Some(FaultKind::Crashed) => "crashed",
        Some(FaultKind::Lost) => "lost",
        None => "error",
    }
}

impl Runner {
    /// `jobs` threads loading systems with `options` (the start values are each case's).
    pub fn new(jobs: usize, mut options: Options) -> Result<Runner> {
        // Isolated instances: as many worker processes at once as threads.
        options.isolation.runs = jobs.max(1);
        Ok(Runner {
            pool: rayon::ThreadPoolBuilder::new()
                .num_threads(jobs.max(1))
                .build()?,
            options,
            id: RUNNERS.fetch_add(1, Ordering::Relaxed),
            once_per_process: std::sync::Mutex::new(Vec::new()),
        })
    }

    pub fn jobs(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// `each` on every case, on the threads, with the system at `system_file` (an FMU, an SSP
    /// archive or an SSD file) loaded for it; `done` after each case. Outcomes in the cases'
    /// order.
    pub fn run<C: Sync, R: Send>(
        &self,
        system_file: &Path,
        cases: &[C],
        each: &(dyn Fn(&mut Loading, &C) -> Result<R> + Sync),
        done: &(dyn Fn() + Sync),
    ) -> Vec<Result<R>> {
        let one = |case: &C| {
            let outcome = self.run_one(system_file, case, each);
            done();
            outcome
        };
        if self.jobs() > 1 && self.only_once(system_file) {
            log::info!(
                "{}: an FMU that can be instantiated only once per process runs in this one: its cases run one at a time",
                system_file.display()
            );
            return self.pool.install(|| cases.iter().map(one).collect());
        }
        self.pool.install(|| cases.par_iter().map(one).collect())
    }

    /// Whether a component of the system at `system_file` says canBeInstantiatedOnlyOncePerProcess
    /// and is not isolated (a system that does not load says no: its cases fail on their own).
    fn only_once(&self, system_file: &Path) -> bool {
        let mut known = self
            .once_per_process
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        if let Some((_, once)) = known.iter().find(|(p, _)| p == system_file) {
            return *once;
        }
        let once = files::load(system_file).is_ok_and(|loaded| {
            loaded.structure.components.iter().any(|c| {
                self.options.isolation.in_this_process(&c.name)
                    && crate::system::file_kind::read_model_description(&c.fmu)
                        .is_ok_and(|md| md.capabilities.can_be_instantiated_only_once_per_process)
            })
        });
        known.push((system_file.to_path_buf(), once));
        once
    }

    fn run_one<C, R>(
        &self,
        system_file: &Path,
        case: &C,
        each: &(dyn Fn(&mut Loading, &C) -> Result<R> + Sync),
    ) -> Result<R> {
        CACHE.with_borrow_mut(|cache| {
            let stale = cache
                .as_ref()
                .is_some_and(|c| c.runner != self.id || c.system_file != system_file);
            if stale {
                *cache = None;
            }
            let outcome = (|| {
                match cache.as_mut() {
                    Some(c) => {
                        c.loading.execution.reset()?;
                        c.loading.fresh = false;
                    }
                    None => {
                        let loaded = files::load(system_file)?;
                        let execution = Execution::new(&loaded.structure, &self.options)?;
                        *cache = Some(Cached {
                            runner: self.id,
                            system_file: system_file.to_path_buf(),
                            loading: Loading {
                                execution,
                                loaded,
                                fresh: true,
                            },
                        });
                    }
                }
                let c = cache.as_mut().expect("loaded above");
                each(&mut c.loading, case)
            })();
            if outcome.is_err() {
                // In no state to reset: the next case loads afresh.
                *cache = None;
            }
            outcome
        })
    }
}
