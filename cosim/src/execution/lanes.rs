//! Where each member's calls run: the lane (thread) it was placed on before it was instantiated,
//! for its whole life. Members are placed in contiguous blocks of the system's order (a chain
//! crosses lanes only at block ends); those that allow one instance per process stay on the
//! master's lane. With one lane, every call is a plain call on the master's thread.

use super::member::Member;
use super::pool::Pool;
use anyhow::Result;

/// FMUs per core from which the default shares a system out: a hand-over between threads costs
/// about a microsecond (and on a busy virtual machine now and then far more), more than a light
/// FMU's step, and how heavy an FMU is cannot be known before it is placed.
pub(super) const DEFAULT_PER_CORE: usize = 16;

/// How many lanes a system runs on whose `members` FMUs may go to any: `requested` (at most one
/// per member), or by default the machine's cores where each gets `DEFAULT_PER_CORE` FMUs.
/// Clocked systems run on one (their exchange points arise inside the step).
pub(super) fn threads(requested: Option<usize>, members: usize, clocked: bool) -> usize {
    if clocked || members < 2 {
        return 1;
    }
    match requested {
        Some(t) => t.clamp(1, members),
        None => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            if members >= DEFAULT_PER_CORE * cores {
                cores
            } else {
                1
            }
        }
    }
}

/// Contiguous blocks of the members that may move, one per lane; `pinned` ones on lane 0.
pub(super) fn place(pinned: &[bool], threads: usize) -> Vec<usize> {
    let movable = pinned.iter().filter(|p| !**p).count().max(1);
    let mut k = 0;
    pinned
        .iter()
        .map(|&p| {
            if p {
                return 0;
            }
            let lane = k * threads / movable;
            k += 1;
            lane
        })
        .collect()
}

/// A slice handed to the lanes for one job: each lane takes only the elements placed on it.
pub(super) struct Shared<T> {
    start: *mut T,
    len: usize,
}

// SAFETY: lanes touch disjoint elements (those placed on them), and the slice's borrow outlives
// the job (`Pool::run` returns only when every lane is done).
unsafe impl<T: Send> Send for Shared<T> {}
unsafe impl<T: Send> Sync for Shared<T> {}

impl<T> Shared<T> {
    pub(super) fn new(items: &mut [T]) -> Shared<T> {
        Shared {
            start: items.as_mut_ptr(),
            len: items.len(),
        }
    }

    /// # Safety
    /// No other lane uses element `i` during the job.
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn get(&self, i: usize) -> &mut T {
        assert!(i < self.len, "internal: element {i} of {}", self.len);
        // SAFETY: in bounds; exclusive by the caller's promise.
        unsafe { &mut *self.start.add(i) }
    }
}

pub(super) struct Lanes {
    pool: Pool,
    of: Vec<usize>,
    all: Vec<usize>,
    busy: Vec<usize>,
}

impl Lanes {
    pub(super) fn new(threads: usize, of: Vec<usize>) -> Result<Lanes> {
        let mut busy = of.clone();
        busy.sort_unstable();
        busy.dedup();
        Ok(Lanes {
            pool: Pool::new(threads)?,
            all: (0..of.len()).collect(),
            of,
            busy,
        })
    }

    pub(super) fn threads(&self) -> usize {
        self.pool.threads()
    }

    pub(super) fn serial(&self) -> bool {
        self.pool.threads() == 1
    }

    /// The lane of each member.
    pub(super) fn of(&self) -> &[usize] {
        &self.of
    }

    /// The lanes that have members.
    pub(super) fn busy(&self) -> &[usize] {
        &self.busy
    }

    pub(super) fn pool(&self) -> &Pool {
        &self.pool
    }

    /// `f` on every member, each on its lane (in order within a lane, lanes at once); the
    /// error of the lowest lane that failed.
    #[inline]
    pub(super) fn each<F>(&self, members: &mut [Member], f: F) -> Result<()>
    where
        F: Fn(&mut Member) -> Result<()> + Sync,
    {
        if self.serial() {
            return members.iter_mut().try_for_each(f);
        }
        self.each_of(members, &self.all, f)
    }

    /// `f` on the members `which` (in that order within a lane).
    #[inline]
    pub(super) fn each_of<F>(&self, members: &mut [Member], which: &[usize], f: F) -> Result<()>
    where
        F: Fn(&mut Member) -> Result<()> + Sync,
    {
        if self.serial() {
            for &i in which {
                f(&mut members[i])?;
            }
            return Ok(());
        }
        let shared = Shared::new(members);
        self.pool.run(&self.busy, &|lane| {
            for &i in which.iter().filter(|&&i| self.of[i] == lane) {
                // SAFETY: member i is on this lane alone.
                f(unsafe { shared.get(i) })?;
            }
            Ok(())
        })
    }

    /// `items[i]` (member i's, an instance among them) dropped on member i's lane.
    pub(super) fn free<T: Send>(&self, items: Vec<T>) {
        if self.serial() {
            return;
        }
        let mut slots: Vec<Option<T>> = items.into_iter().map(Some).collect();
        let shared = Shared::new(&mut slots);
        let freed = self.pool.run(&self.busy, &|lane| {
            for i in (0..shared.len).filter(|&i| self.of.get(i) == Some(&lane)) {
                // SAFETY: slot i is on this lane alone.
                drop(unsafe { shared.get(i) }.take());
            }
            Ok(())
        });
        if let Err(e) = freed {
            log::warn!("freeing the instances: {e:#}");
        }
    }
}

/// Members and their lanes before an execution owns them: where building it fails, each
/// instance is freed on its own lane.
pub(super) struct Placed {
    pub(super) members: Vec<Member>,
    /// `None` once `into_parts` took them.
    pub(super) lanes: Option<Lanes>,
}

impl Placed {
    pub(super) fn new(members: Vec<Member>, lanes: Lanes) -> Placed {
        Placed {
            members,
            lanes: Some(lanes),
        }
    }

    /// The members and lanes for an owner that frees them so itself.
    pub(super) fn into_parts(mut self) -> (Vec<Member>, Lanes) {
        let lanes = self
            .lanes
            .take()
            .expect("the lanes stay until `into_parts`");
        (std::mem::take(&mut self.members), lanes)
    }
}

impl Drop for Placed {
    fn drop(&mut self) {
        if let Some(lanes) = &self.lanes {
            lanes.free(std::mem::take(&mut self.members));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_are_contiguous_and_pinned_members_stay_on_the_master() {
        assert_eq!(place(&[false; 5], 2), vec![0, 0, 0, 1, 1]);
        assert_eq!(place(&[false; 8], 3), vec![0, 0, 0, 1, 1, 1, 2, 2]);
        assert_eq!(place(&[false, true, false], 2), vec![0, 0, 1]);
        assert_eq!(place(&[true], 2), vec![0]);
    }

    #[test]
    fn the_default_shares_out_only_where_every_core_gets_its_share() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let enough = DEFAULT_PER_CORE * cores;
        assert_eq!(threads(None, enough, false), cores);
        assert_eq!(threads(None, enough - 1, false), 1);
        assert_eq!(threads(Some(3), 2, false), 2);
        assert_eq!(threads(Some(8), 100, true), 1);
        assert_eq!(threads(Some(0), 10, false), 1);
    }
}
