//! The master's end of a worker: the process (or the connection to a remote host), the frames
//! to and from it with the time a call may take, and what happened when it ends unasked: the
//! signal that killed it, its exit status, a timeout, a lost connection.

use super::protocol::{
    ChannelError, Reply, Request, decode, encode_frame, io_error, read_frame, write_frame,
};
use super::ring::RingReader;
use std::io::{BufReader, BufWriter, Read, Write};
use std::os::fd::RawFd;
use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

/// How a worker ended without being asked to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// Killed by a signal (a segfault, an abort, a kill from outside) or exited.
    Crashed,
    /// A call took longer than the limit: the worker was killed.
    Timeout,
    /// The connection to a remote host was lost, or the worker sent what is not a message.
    Lost,
}

/// Where the worker runs.
pub enum Peer {
    /// A process of this machine, its stdin and stdout the channel.
    Process(Child),
    /// A `cosim serve` on another host.
    Host(String),
}

/// A channel's reading end: reads that wait at most until a deadline.
pub trait Incoming: Read + Send {
    fn set_deadline(&mut self, until: Option<Instant>);
}

/// A pipe or a socket: `poll` before each read of the file descriptor.
pub struct Polled<R> {
    pub inner: R,
    pub fd: RawFd,
    pub until: Option<Instant>,
}

impl<R: Read + Send> Incoming for Polled<R> {
    fn set_deadline(&mut self, until: Option<Instant>) {
        self.until = until;
    }
}

impl<R: Read> Read for Polled<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if let Some(until) = self.until {
            let left = until.saturating_duration_since(Instant::now());
            let mut fds = libc::pollfd {
                fd: self.fd,
                events: libc::POLLIN,
                revents: 0,
            };
            let ms = i32::try_from(left.as_millis()).unwrap_or(i32::MAX);
            // SAFETY: one valid pollfd, for the duration of the call.
            let ready = unsafe { libc::poll(&mut fds, 1, ms) };
            if ready == 0 {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::TimedOut,
                    "timed out",
                ));
            }
        }
        self.inner.read(buf)
    }
}

impl Incoming for RingReader {
    fn set_deadline(&mut self, until: Option<Instant>) {
        self.until = until;
    }
}

pub struct Channel {
    reader: BufReader<Box<dyn Incoming>>,
    writer: BufWriter<Box<dyn Write + Send>>,
    pub peer: Peer,
    /// What each call may take.
    pub timeout: Option<Duration>,
}

/// Why the channel ended, told as a fault message says it.
pub struct Ended {
    pub kind: FaultKind,
    pub what: String,
}

impl Channel {
    pub fn new(
        reader: Box<dyn Incoming>,
        writer: Box<dyn Write + Send>,
        peer: Peer,
        timeout: Option<Duration>,
    ) -> Channel {
        Channel {
            reader: BufReader::with_capacity(1 << 16, reader),
            writer: BufWriter::new(writer),
            peer,
            timeout,
        }
    }

    /// Queue `request` (sent with the next flush).
    pub fn send(&mut self, request: &Request) -> Result<(), Ended> {
        write_frame(&mut self.writer, request).map_err(|e| self.ended(e))
    }

    /// `request` as the frame `send_frame` sends.
    pub fn encode(&mut self, request: &Request) -> Result<Vec<u8>, Ended> {
        encode_frame(request).map_err(|e| self.ended(e))
    }

    /// Queue a frame from `encode`.
    pub fn send_frame(&mut self, frame: &[u8]) -> Result<(), Ended> {
        self.writer
            .write_all(frame)
            .map_err(|e| self.ended(io_error(e)))
    }

    pub fn flush(&mut self) -> Result<(), Ended> {
        self.writer.flush().map_err(|e| self.ended(io_error(e)))
    }

    /// The next message, waited for at most the timeout.
    pub fn receive(&mut self) -> Result<Reply, Ended> {
        let until = self.timeout.map(|t| Instant::now() + t);
        self.reader.get_mut().set_deadline(until);
        let frame = read_frame(&mut self.reader);
        self.reader.get_mut().set_deadline(None);
        match frame {
            Ok(bytes) => decode::<Reply>(&bytes).map_err(|e| self.ended(e)),
            Err(e) => Err(self.ended(e)),
        }
    }

    /// What ended the channel: the process's end (waited for, or forced after a timeout or a
    /// malformed message), or the connection's.
    fn ended(&mut self, e: ChannelError) -> Ended {
        let timed_out = e == ChannelError::TimedOut;
        let malformed = matches!(e, ChannelError::Malformed(_));
        match &mut self.peer {
            Peer::Process(child) => {
                if timed_out || malformed {
                    let _ = child.kill();
                }
                let status = wait_briefly(child);
                let kind = if timed_out {
                    FaultKind::Timeout
                } else if malformed {
                    FaultKind::Lost
                } else {
                    FaultKind::Crashed
                };
                let what = if timed_out {
                    format!(
                        "it did not return within {} s (--timeout): the worker process was killed",
                        self.timeout.map_or(0.0, |t| t.as_secs_f64())
                    )
                } else if malformed {
                    format!("the worker process sent {e}: it was killed")
                } else {
                    describe_exit(status)
                };
                Ended { kind, what }
            }
            Peer::Host(address) => Ended {
                kind: if timed_out {
                    FaultKind::Timeout
                } else {
                    FaultKind::Lost
                },
                what: if timed_out {
                    format!(
                        "it did not return within {} s (--timeout): the connection to {address} was dropped",
                        self.timeout.map_or(0.0, |t| t.as_secs_f64())
                    )
                } else {
                    format!("the connection to {address} was lost ({e})")
                },
            },
        }
    }

    /// Close the channel and let the worker go: `Close`, then its end waited for a moment, then
    /// killed.
    pub fn close(&mut self) {
        let _ = write_frame(&mut self.writer, &Request::Close);
        let _ = self.writer.flush();
        if let Peer::Process(child) = &mut self.peer
            && wait_for(child, Duration::from_secs(2)).is_none()
        {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// The process's status once it has ended (killed if it does not within a few seconds).
fn wait_briefly(child: &mut Child) -> Option<ExitStatus> {
    wait_for(child, Duration::from_secs(5)).or_else(|| {
        let _ = child.kill();
        child.wait().ok()
    })
}

fn wait_for(child: &mut Child, limit: Duration) -> Option<ExitStatus> {
    let until = Instant::now() + limit;
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Some(status),
            Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(5)),
            _ => return None,
        }
    }
}

/// How a process ended, in words: the signal by name, or the exit status.
pub fn describe_exit(status: Option<ExitStatus>) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status {
        Some(s) if s.signal().is_some() => {
            let signal = s.signal().unwrap_or(0);
            format!(
                "the worker process was killed by {}{}",
                crate::execution::crash::signal_name(signal)
                    .map_or_else(|| format!("signal {signal}"), str::to_string),
                if s.core_dumped() {
                    " (core dumped)"
                } else {
                    ""
                }
            )
        }
        Some(s) => match s.code() {
            Some(code) => format!("the worker process exited with status {code}"),
            None => "the worker process ended".to_string(),
        },
        None => "the worker process ended and its status could not be read".to_string(),
    }
}
