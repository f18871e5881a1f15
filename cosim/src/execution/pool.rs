//! The threads an execution steps its FMUs on: lane 0 is the master's own thread, lanes 1.. are
//! threads of their own, each the only thread that ever calls the instances placed on it (it
//! instantiated them, and frees them). A job is handed to a lane through two counters: a lane
//! spins briefly for its next job (the exchange and the step of a communication point follow
//! each other within microseconds) and then parks, so an idle pool costs no CPU.

use anyhow::{Result, anyhow};
use std::cell::UnsafeCell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::SeqCst};
use std::thread::{self, JoinHandle, Thread};
use std::time::{Duration, Instant};

/// How long a lane (or the master, waiting for one) spins before it parks. Long enough that a
/// run's hand-overs never park: a parked thread woken on a virtual machine tends to be pulled onto
/// the waker's core, and then every hand-over waits for a time slice (seen here: 20-70 µs per
/// step instead of 2 for ten light FMUs).
const SPIN: Duration = Duration::from_millis(2);

/// The spin where there are more lanes than cores: a spinning lane would take a core from one
/// that works.
const SPIN_OVERSUBSCRIBED: Duration = Duration::from_micros(20);

/// A job for every lane that has work: `job(lane)`, borrowed for the call only.
type Job<'a> = &'a (dyn Fn(usize) -> Result<()> + Sync);

struct Shared {
    posted: AtomicU64,
    done: AtomicU64,
    /// The job of the last post, its lifetime erased: `run` waits for it to finish before the
    /// borrow ends, whatever happens.
    job: UnsafeCell<Option<Job<'static>>>,
    /// Written by the lane before `done`, read by the master after it.
    result: UnsafeCell<Result<()>>,
    lane_parked: AtomicBool,
    master_parked: AtomicBool,
    master: UnsafeCell<Option<Thread>>,
    quit: AtomicBool,
    spin: Duration,
}

// SAFETY: `job`, `result` and `master` are written by one side and read by the other only across
// the `posted`/`done` counters (SeqCst), never at the same time.
unsafe impl Sync for Shared {}

struct Lane {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

/// Lanes 1..threads, started once and kept for the execution's life.
pub(super) struct Pool {
    lanes: Vec<Lane>,
}

/// Spin until `ready`, then park (woken by the other side's `unpark` once `parked` is seen).
fn wait(ready: &dyn Fn() -> bool, parked: &AtomicBool, spin: Duration) {
    let started = Instant::now();
    let mut spins = 0u32;
    while !ready() {
        spins = spins.wrapping_add(1);
        if !spins.is_multiple_of(64) || started.elapsed() < spin {
            std::hint::spin_loop();
            continue;
        }
        parked.store(true, SeqCst);
        if !ready() {
            thread::park();
        }
        parked.store(false, SeqCst);
    }
}

fn lane_loop(shared: &Shared, lane: usize) {
    let mut seen = 0u64;
    loop {
        wait(
            &|| shared.posted.load(SeqCst) > seen || shared.quit.load(SeqCst),
            &shared.lane_parked,
            shared.spin,
        );
        if shared.quit.load(SeqCst) {
            return;
        }
        seen += 1;
        // SAFETY: the master wrote the job before `posted` and waits for `done` before ending
        // the borrow or writing again.
        let job = unsafe { (*shared.job.get()).expect("a job is posted with its counter") };
        let result = catch_unwind(AssertUnwindSafe(|| job(lane)))
            .unwrap_or_else(|_| Err(anyhow!("internal: a job panicked on thread {lane}")));
        // SAFETY: the master reads the result only after `done`, and writes its handle only
        // before a post: both are this lane's until `done`, and not touched after it.
        let master = unsafe {
            *shared.result.get() = result;
            (*shared.master.get()).clone()
        };
        shared.done.store(seen, SeqCst);
        if shared.master_parked.load(SeqCst)
            && let Some(master) = master
        {
            master.unpark();
        }
    }
}

impl Pool {
    /// A pool of `threads` lanes in all (the master's included): `threads - 1` threads started.
    pub(super) fn new(threads: usize) -> Result<Pool> {
        let cores = thread::available_parallelism().map_or(1, |n| n.get());
        let spin = if threads <= cores {
            SPIN
        } else {
            SPIN_OVERSUBSCRIBED
        };
        let mut lanes = Vec::new();
        for lane in 1..threads.max(1) {
            let shared = Arc::new(Shared {
                posted: AtomicU64::new(0),
                done: AtomicU64::new(0),
                job: UnsafeCell::new(None),
                result: UnsafeCell::new(Ok(())),
                lane_parked: AtomicBool::new(false),
                master_parked: AtomicBool::new(false),
                master: UnsafeCell::new(None),
                quit: AtomicBool::new(false),
                spin,
            });
            let theirs = shared.clone();
            let thread = thread::Builder::new()
                .name(format!("cosim-lane-{lane}"))
                .spawn(move || lane_loop(&theirs, lane))
                .map_err(|e| anyhow!("cannot start thread {lane} of {threads}: {e}"))?;
            lanes.push(Lane {
                shared,
                thread: Some(thread),
            });
        }
        Ok(Pool { lanes })
    }

    /// The lanes, the master's included.
    pub(super) fn threads(&self) -> usize {
        self.lanes.len() + 1
    }

    /// `job(lane)` on every lane in `lanes` at once (lane 0 on this thread), returning when all
    /// have finished: the error of the lowest lane that failed, if any.
    pub(super) fn run(&self, lanes: &[usize], job: Job<'_>) -> Result<()> {
        // SAFETY: the borrow's lifetime is erased for the lanes; this function does not return
        // (or unwind) before every lane it posted to has finished with it.
        let erased: Job<'static> = unsafe { std::mem::transmute::<Job<'_>, Job<'static>>(job) };
        let mut posted = Vec::with_capacity(lanes.len());
        for &lane in lanes.iter().filter(|&&l| l > 0) {
            let shared = &self.lanes[lane - 1].shared;
            // SAFETY: the lane is idle (its last job is done), so nothing reads these now.
            unsafe {
                *shared.job.get() = Some(erased);
                // The execution may have moved to another thread since the last post.
                *shared.master.get() = Some(thread::current());
            }
            shared.posted.fetch_add(1, SeqCst);
            if shared.lane_parked.load(SeqCst)
                && let Some(t) = &self.lanes[lane - 1].thread
            {
                t.thread().unpark();
            }
            posted.push(lane);
        }
        let here = if lanes.contains(&0) {
            catch_unwind(AssertUnwindSafe(|| job(0)))
        } else {
            Ok(Ok(()))
        };
        let mut results = Vec::with_capacity(posted.len() + 1);
        for &lane in &posted {
            let shared = &self.lanes[lane - 1].shared;
            let target = shared.posted.load(SeqCst);
            wait(
                &|| shared.done.load(SeqCst) >= target,
                &shared.master_parked,
                shared.spin,
            );
            // SAFETY: the lane is done with this job; it writes the result again only after the
            // next post.
            results.push(std::mem::replace(
                unsafe { &mut *shared.result.get() },
                Ok(()),
            ));
            unsafe { *shared.job.get() = None };
        }
        let here = here.unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        std::iter::once(here)
            .chain(results)
            .find_map(Result::err)
            .map_or(Ok(()), Err)
    }

    /// `job()` on lane `lane` alone, waiting for it.
    #[cfg(test)]
    pub(super) fn on<T: Send>(
        &self,
        lane: usize,
        job: impl FnOnce() -> Result<T> + Send,
    ) -> Result<T> {
        let slot = std::sync::Mutex::new((Some(job), None));
        self.run(&[lane], &|_| {
            let mut slot = slot
                .lock()
                .map_err(|_| anyhow!("internal: a job slot is poisoned"))?;
            let job = slot
                .0
                .take()
                .ok_or_else(|| anyhow!("internal: a job ran twice"))?;
            slot.1 = Some(job()?);
            Ok(())
        })?;
        let value = slot.into_inner().ok().and_then(|s| s.1);
        value.ok_or_else(|| anyhow!("internal: a job returned nothing"))
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        for lane in &self.lanes {
            lane.shared.quit.store(true, SeqCst);
        }
        for lane in &mut self.lanes {
            if let Some(t) = lane.thread.take() {
                t.thread().unpark();
                let _ = t.join();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn every_lane_runs_its_job_on_its_own_thread_every_time() {
        let pool = Pool::new(3).unwrap();
        let seen: Vec<Mutex<Vec<thread::ThreadId>>> = (0..3).map(|_| Mutex::new(vec![])).collect();
        for _ in 0..200 {
            pool.run(&[0, 1, 2], &|lane| {
                seen[lane].lock().unwrap().push(thread::current().id());
                Ok(())
            })
            .unwrap();
        }
        let ids: Vec<Vec<_>> = seen.into_iter().map(|m| m.into_inner().unwrap()).collect();
        for (lane, ids) in ids.iter().enumerate() {
            assert_eq!(ids.len(), 200);
            assert!(
                ids.iter().all(|id| *id == ids[0]),
                "lane {lane} changed thread"
            );
        }
        assert_eq!(ids[0][0], thread::current().id());
        assert_ne!(ids[1][0], ids[2][0]);
        assert_ne!(ids[1][0], ids[0][0]);
    }

    #[test]
    fn the_lowest_failing_lane_is_reported_and_a_panic_is_an_error() {
        let pool = Pool::new(3).unwrap();
        let e = pool
            .run(&[0, 1, 2], &|lane| {
                if lane == 0 {
                    Ok(())
                } else {
                    Err(anyhow!("lane {lane} failed"))
                }
            })
            .unwrap_err();
        assert_eq!(e.to_string(), "lane 1 failed");
        let e = pool
            .run(&[2], &|_| -> Result<()> { panic!("boom") })
            .unwrap_err();
        assert!(e.to_string().contains("panicked on thread 2"), "{e}");
        // The pool still works after both.
        assert_eq!(pool.on(2, || Ok(41 + 1)).unwrap(), 42);
    }

    #[test]
    fn a_lane_that_parked_is_woken_by_the_next_job() {
        let pool = Pool::new(2).unwrap();
        pool.on(1, || Ok(())).unwrap();
        thread::sleep(Duration::from_millis(20));
        let t = pool
            .on(1, || Ok(thread::current().name().map(str::to_string)))
            .unwrap();
        assert_eq!(t.as_deref(), Some("cosim-lane-1"));
        // The master parks while a long job runs, and is woken at its end.
        pool.on(1, || {
            thread::sleep(Duration::from_millis(20));
            Ok(())
        })
        .unwrap();
    }
}
