//! The local transport between the master and a worker: two byte rings in one shared-memory
//! region (a memfd both map), one each way, with the worker's stdin and stdout pipes as
//! doorbells. A side with nothing to read spins for a moment (the answer to a call usually
//! comes within microseconds), then sleeps in `poll` on its doorbell; a side that publishes
//! bytes rings the bell only if its peer sleeps. The pipes also carry the peer's end: a closed
//! pipe is a worker (or master) that is gone.
//!
//! The region is shared with a process that runs untrusted code, so nothing in it is believed:
//! a position that runs backwards or past the ring's capacity is an error, and what the bytes
//! say is checked by the framing above (`protocol.rs`).

use rustix::event::{PollFd, PollFlags, poll};
use rustix::fs::{MemfdFlags, fstat, ftruncate, memfd_create};
use rustix::mm::{MapFlags, ProtFlags, mmap, munmap};
use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsFd, OwnedFd};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Each ring's bytes: a frame larger than this streams through it.
pub const CAPACITY: usize = 1 << 18;
const MAGIC: u64 = 0x636f_7369_6d72_6e67; // "cosimrng"

/// How long a side spins for bytes before it sleeps on its doorbell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spin {
    /// Busy-waiting with the CPU's pause hint.
    pub busy: Duration,
    /// Then giving the CPU away (`sched_yield`) between looks, for a machine with fewer cores
    /// than busy processes.
    pub yielding: Duration,
}

impl Spin {
    /// Where every busy process has a core of its own.
    pub const BUSY: Spin = Spin {
        busy: Duration::from_micros(50),
        yielding: Duration::from_micros(500),
    };
    /// Where they share cores (measured on two cores with two workers: BENCHMARKS.md).
    pub const DEFAULT: Spin = Spin {
        busy: Duration::ZERO,
        yielding: Duration::from_micros(500),
    };
    pub const NONE: Spin = Spin {
        busy: Duration::ZERO,
        yielding: Duration::ZERO,
    };
}

impl std::str::FromStr for Spin {
    type Err = String;
    /// `BUSY:YIELD`, in µs.
    fn from_str(text: &str) -> Result<Spin, String> {
        let microseconds = |t: &str| {
            t.parse::<u64>()
                .map(Duration::from_micros)
                .map_err(|_| format!("`{t}` is not a whole number of µs"))
        };
        let (busy, yielding) = text
            .split_once(':')
            .ok_or_else(|| format!("`{text}` is not BUSY:YIELD (µs)"))?;
        Ok(Spin {
            busy: microseconds(busy)?,
            yielding: microseconds(yielding)?,
        })
    }
}

/// One side's position and whether it sleeps, on a cache line of its own.
#[repr(C, align(64))]
struct Side {
    position: AtomicU64,
    sleeping: AtomicU32,
}

#[repr(C)]
struct Control {
    writer: Side,
    reader: Side,
}

#[repr(C, align(64))]
struct Header {
    magic: AtomicU64,
    capacity: AtomicU64,
}

const CONTROL: usize = size_of::<Control>();
const DATA: usize = size_of::<Header>() + 2 * CONTROL;
const LENGTH: usize = DATA + 2 * CAPACITY;

/// The mapped region.
pub struct Region {
    base: *mut u8,
    fd: OwnedFd,
}

// SAFETY: the region is only accessed through atomics (control words) and through byte copies
// of the parts the protocol hands to one side at a time.
unsafe impl Send for Region {}
unsafe impl Sync for Region {}

impl Region {
    /// A new region, for a worker to be started with it.
    pub fn create() -> std::io::Result<Region> {
        let fd = memfd_create("cosim-worker", MemfdFlags::CLOEXEC)?;
        ftruncate(&fd, LENGTH as u64)?;
        let region = Region::map(fd)?;
        region
            .header()
            .capacity
            .store(CAPACITY as u64, Ordering::Relaxed);
        region.header().magic.store(MAGIC, Ordering::Release);
        Ok(region)
    }

    /// The region a master created, from its descriptor: its size and header checked.
    pub fn open(fd: OwnedFd) -> std::io::Result<Region> {
        let size = fstat(&fd)?.st_size;
        if usize::try_from(size).ok() != Some(LENGTH) {
            return Err(std::io::Error::other(format!(
                "the shared region has {size} bytes, not {LENGTH}"
            )));
        }
        let region = Region::map(fd)?;
        let header = region.header();
        if header.magic.load(Ordering::Acquire) != MAGIC
            || header.capacity.load(Ordering::Relaxed) != CAPACITY as u64
        {
            return Err(std::io::Error::other(
                "the shared region is not a cosim worker's",
            ));
        }
        Ok(region)
    }

    fn map(fd: OwnedFd) -> std::io::Result<Region> {
        // SAFETY: a fresh shared mapping of the whole file, at an address the kernel chooses.
        let base = unsafe {
            mmap(
                std::ptr::null_mut(),
                LENGTH,
                ProtFlags::READ | ProtFlags::WRITE,
                MapFlags::SHARED,
                &fd,
                0,
            )?
        };
        Ok(Region {
            base: base.cast(),
            fd,
        })
    }

    pub fn fd(&self) -> std::os::fd::BorrowedFd<'_> {
        self.fd.as_fd()
    }

    fn header(&self) -> &Header {
        // SAFETY: the mapping starts with the header, aligned to the page.
        unsafe { &*self.base.cast::<Header>() }
    }

    fn control(&self, ring: usize) -> &Control {
        // SAFETY: two control blocks follow the header, inside the mapping, 64-byte aligned.
        unsafe {
            &*self
                .base
                .add(size_of::<Header>() + ring * CONTROL)
                .cast::<Control>()
        }
    }

    fn data(&self, ring: usize) -> *mut u8 {
        // SAFETY: inside the mapping: DATA + 2 * CAPACITY == LENGTH.
        unsafe { self.base.add(DATA + ring * CAPACITY) }
    }
}

impl Drop for Region {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `map`, unmapped once.
        unsafe {
            let _ = munmap(self.base.cast(), LENGTH);
        }
    }
}

/// The two pipes: this side sleeps on `incoming` and rings the peer through `outgoing`. A side's
/// reader and writer share them, so one thread uses a side at a time (the proxy and the worker
/// each do): a ring is meant for the one flag that was set.
pub struct Bells {
    incoming: File,
    outgoing: File,
}

impl Bells {
    pub fn new(incoming: OwnedFd, outgoing: OwnedFd) -> Arc<Bells> {
        // Drained without blocking: a wake-up whose byte is already gone is looked at, not slept on.
        let _ = rustix::io::ioctl_fionbio(&incoming, true);
        Arc::new(Bells {
            incoming: File::from(incoming),
            outgoing: File::from(outgoing),
        })
    }

    fn ring(&self) {
        // A full pipe already holds a ring; a closed one is a peer that is gone (seen when
        // this side next waits).
        let _ = (&self.outgoing).write(&[1]);
    }

    /// Sleep until the peer rings, the deadline passes or the peer is gone.
    fn sleep(&self, until: Option<Instant>) -> std::io::Result<Waking> {
        let timeout = until.map(|u| {
            let left = u.saturating_duration_since(Instant::now());
            rustix::event::Timespec {
                tv_sec: left.as_secs() as i64,
                tv_nsec: i64::from(left.subsec_nanos()),
            }
        });
        let mut fds = [PollFd::new(&self.incoming, PollFlags::IN)];
        loop {
            match poll(&mut fds, timeout.as_ref()) {
                Ok(0) => return Ok(Waking::TimedOut),
                Ok(_) => break,
                Err(rustix::io::Errno::INTR) => continue,
                Err(e) => return Err(e.into()),
            }
        }
        let revents = fds[0].revents();
        if revents.contains(PollFlags::IN) {
            let mut drained = [0u8; 64];
            // Whatever bytes there are: one ring or many mean the same.
            match (&self.incoming).read(&mut drained) {
                Ok(0) => return Ok(Waking::Gone),
                Ok(_) => return Ok(Waking::Rung),
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(Waking::Rung),
                Err(e) => return Err(e),
            }
        }
        Ok(Waking::Gone)
    }
}

enum Waking {
    Rung,
    TimedOut,
    Gone,
}

/// This side of one ring.
struct End {
    region: Arc<Region>,
    ring: usize,
    bells: Arc<Bells>,
    spin: Spin,
}

impl End {
    fn control(&self) -> &Control {
        self.region.control(self.ring)
    }

    /// The bytes between the positions, checked: a peer that wrote nonsense is an error.
    fn filled(&self) -> std::io::Result<usize> {
        let c = self.control();
        // Sequentially consistent: a sleeper's flag and its last look must not be reordered.
        let written = c.writer.position.load(Ordering::SeqCst);
        let read = c.reader.position.load(Ordering::SeqCst);
        match written.checked_sub(read) {
            Some(n) if n <= CAPACITY as u64 => Ok(n as usize),
            _ => Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "the shared ring's positions are inconsistent (written {written}, read {read})"
                ),
            )),
        }
    }

    /// Wait until `ready` (looked at after each spin and each ring), sleeping on the bell with
    /// `sleeping` set.
    fn wait(
        &self,
        sleeping: &AtomicU32,
        until: Option<Instant>,
        ready: &dyn Fn(&End) -> std::io::Result<bool>,
    ) -> std::io::Result<bool> {
        if ready(self)? {
            return Ok(true);
        }
        let start = Instant::now();
        let mut looks = 0u32;
        let mut yielding = false;
        loop {
            looks = looks.wrapping_add(1);
            if yielding {
                rustix::thread::sched_yield();
            } else {
                std::hint::spin_loop();
            }
            if yielding || looks.is_multiple_of(16) {
                let spun = start.elapsed();
                if spun >= self.spin.busy + self.spin.yielding {
                    break;
                }
                yielding = spun >= self.spin.busy;
            }
            if ready(self)? {
                return Ok(true);
            }
        }
        loop {
            sleeping.store(1, Ordering::SeqCst);
            // Looked at again with the flag set: a peer that published before it saw no
            // sleeper, so no ring would come.
            if ready(self)? {
                sleeping.store(0, Ordering::SeqCst);
                return Ok(true);
            }
            let waking = self.bells.sleep(until);
            sleeping.store(0, Ordering::SeqCst);
            match waking? {
                Waking::Rung => {
                    if ready(self)? {
                        return Ok(true);
                    }
                }
                Waking::TimedOut => {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::TimedOut,
                        "timed out",
                    ));
                }
                // What is in the ring is still read; then the end.
                Waking::Gone => return ready(self),
            }
        }
    }
}

/// The reading side of a ring: `Read` that waits at most until a deadline.
pub struct RingReader {
    end: End,
    pub until: Option<Instant>,
}

/// The writing side of a ring: a ring the peer does not empty within `timeout` is an error.
pub struct RingWriter {
    end: End,
    pub timeout: Option<Duration>,
}

/// The master's ends (it writes ring 0 and reads ring 1) or the worker's.
pub fn ends(
    region: Arc<Region>,
    bells: Arc<Bells>,
    master: bool,
    spin: Spin,
) -> (RingReader, RingWriter) {
    let (read, write) = if master { (1, 0) } else { (0, 1) };
    let end = |ring| End {
        region: region.clone(),
        ring,
        bells: bells.clone(),
        spin,
    };
    (
        RingReader {
            end: end(read),
            until: None,
        },
        RingWriter {
            end: end(write),
            timeout: None,
        },
    )
}

impl Read for RingReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        let end = &self.end;
        let c = end.control();
        let filled = |e: &End| e.filled().map(|n| n > 0);
        if !end.wait(&c.reader.sleeping, self.until, &filled)? {
            return Ok(0);
        }
        let filled = end.filled()?;
        let read = c.reader.position.load(Ordering::Relaxed);
        let at = (read % CAPACITY as u64) as usize;
        let n = filled.min(buf.len()).min(CAPACITY - at);
        // SAFETY: `at + n <= CAPACITY` inside this ring's data; the writer does not touch the
        // bytes between the positions until the reader's position passes them.
        unsafe {
            std::ptr::copy_nonoverlapping(end.region.data(end.ring).add(at), buf.as_mut_ptr(), n)
        };
        c.reader.position.store(read + n as u64, Ordering::SeqCst);
        if c.writer.sleeping.load(Ordering::SeqCst) != 0 {
            end.bells.ring();
        }
        Ok(n)
    }
}

impl Write for RingWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        let end = &self.end;
        let c = end.control();
        let room = |e: &End| e.filled().map(|n| n < CAPACITY);
        let until = self.timeout.map(|t| Instant::now() + t);
        if !end.wait(&c.writer.sleeping, until, &room)? {
            return Err(std::io::Error::new(
                std::io::ErrorKind::BrokenPipe,
                "the peer is gone",
            ));
        }
        let free = CAPACITY - end.filled()?;
        let written = c.writer.position.load(Ordering::Relaxed);
        let at = (written % CAPACITY as u64) as usize;
        let n = free.min(buf.len()).min(CAPACITY - at);
        // SAFETY: `at + n <= CAPACITY`; the reader reads none of these bytes until the
        // position below is published.
        unsafe {
            std::ptr::copy_nonoverlapping(buf.as_ptr(), end.region.data(end.ring).add(at), n)
        };
        c.writer
            .position
            .store(written + n as u64, Ordering::SeqCst);
        if c.reader.sleeping.load(Ordering::SeqCst) != 0 {
            end.bells.ring();
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests;
