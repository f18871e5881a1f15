//! FMUs out of the master's process: each isolated instance in a worker process of its own (or on
//! a remote host running `cosim serve`), driven through the same slaves as an instance in this
//! process, with a proxy for its calls (`proxy.rs`) over a checked protocol (`protocol.rs`). A
//! worker that crashes, hangs past the timeout or loses its connection ends the run with one
//! message naming the instance, the model, the call, the time and what happened; nothing else is
//! lost. No worker outlives the master: each dies with it (`PR_SET_PDEATHSIG`) and exits when
//! its channel closes.

mod channel;
pub mod protocol;
mod proxy;
mod ring;
mod worker;

pub use channel::FaultKind;
pub use proxy::WorkerFault;

use super::load::{self, Described, slave_of_v2, slave_of_v3};
use super::slave::{Choice, Slave};
use crate::system::model_description::{FmiVersion, ModelDescription};
use anyhow::{Context, Result, anyhow, bail};
use channel::{Channel, Peer, Polled};
use protocol::{Open, Request, Source, VERSION};
use proxy::{Proxy2, Proxy3, Worker};
pub use ring::Spin;
use ring::{Bells, Region};
use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::os::fd::{AsRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::Duration;

/// The environment variable a master presents as its token and a `cosim serve` asks for.
pub const TOKEN_VARIABLE: &str = "COSIM_TOKEN";
/// A command the worker runs under (e.g. `valgrind --error-exitcode=99`), for debugging.
pub const WRAPPER_VARIABLE: &str = "COSIM_WORKER_WRAPPER";

/// Which instances run out of the master's process, and how.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Isolation {
    /// Instances in a worker process of their own: every one, or those named.
    pub instances: Selection,
    /// The program a worker is (and its arguments): the `cosim` command runs itself as
    /// `cosim worker`. Needed where any instance is isolated.
    pub worker: Option<(PathBuf, Vec<String>)>,
    /// Instances on remote hosts: (instance, `HOST:PORT` of a `cosim serve`).
    pub remote: Vec<(String, String)>,
    /// What one call of an isolated FMU may take before its worker is killed.
    pub timeout: Option<Duration>,
    /// How many runs share the machine at once (a sweep's jobs): with more busy processes
    /// than cores, a side waiting for an answer gives its CPU away sooner.
    pub runs: usize,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub enum Selection {
    #[default]
    None,
    All,
    Named(Vec<String>),
}

impl Isolation {
    /// A per-call timeout given in seconds, for `isolated` FMUs only: `flag` and `isolate` name
    /// the setting and the one it needs in messages (`--timeout`, `--isolate`).
    pub fn call_timeout(
        seconds: Option<f64>,
        isolated: bool,
        flag: &str,
        isolate: &str,
    ) -> anyhow::Result<Option<Duration>> {
        let Some(t) = seconds else {
            return Ok(None);
        };
        if !isolated {
            anyhow::bail!("{flag} applies to isolated FMUs: give {isolate} too");
        }
        match Duration::try_from_secs_f64(t) {
            Ok(d) if d.is_zero() => anyhow::bail!("{flag} {t:e}: a call needs more time than that"),
            Ok(d) => Ok(Some(d)),
            Err(_) => anyhow::bail!("{flag} {t:e}: too long for a duration"),
        }
    }

    /// Whether instance `name` runs in this process (neither in a worker nor remote).
    pub fn in_this_process(&self, name: &str) -> bool {
        self.place(name) == Place::Here
    }

    pub(super) fn place(&self, name: &str) -> Place {
        if let Some((_, address)) = self.remote.iter().rev().find(|(n, _)| n == name) {
            return Place::Remote(address.clone());
        }
        match &self.instances {
            Selection::All => Place::Worker,
            Selection::Named(names) if names.iter().any(|n| n == name) => Place::Worker,
            _ => Place::Here,
        }
    }

    /// Every instance it names (to check that they exist).
    pub(super) fn named(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.remote.iter().map(|(n, _)| n.as_str()).collect();
        if let Selection::Named(list) = &self.instances {
            names.extend(list.iter().map(String::as_str));
        }
        names
    }
}

/// Where an instance runs.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Place {
    Here,
    Worker,
    Remote(String),
}

/// What to load for one component, as the in-process load takes it.
pub(super) struct Component<'a> {
    pub name: &'a str,
    pub fmu: &'a Path,
    pub choice: Choice,
    pub logging: bool,
    pub wants_event_mode: bool,
    pub sizes: &'a dyn Fn(&ModelDescription) -> Result<HashMap<String, u64>>,
}

/// How long a side waits busily for an answer, for `workers` worker processes of each of the
/// isolation's runs: spinning pays where every busy process has a core of its own; where they
/// share cores a spinner takes the CPU its peer needs, so it yields instead, and where they are
/// many it sleeps at once.
pub(super) fn spin_for(isolation: &Isolation, workers: usize) -> Spin {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let processes = isolation.runs.max(1) * (1 + workers);
    if processes <= cores {
        Spin::BUSY
    } else if processes <= 2 * cores {
        Spin::DEFAULT
    } else {
        Spin::NONE
    }
}

/// Component `c` in a worker (`Place::Worker`) or on a remote host: its model description
/// (read here too, for the wiring) and a slave whose calls go to it.
pub(super) fn load(
    place: &Place,
    isolation: &Isolation,
    c: &Component,
    spin: Spin,
) -> Result<(ModelDescription, Box<dyn Slave>)> {
    let Component {
        name,
        fmu,
        choice,
        logging,
        wants_event_mode,
        sizes,
    } = *c;
    // Described here for the wiring, and by the worker, at the same sizes, for its instance.
    let Described {
        md,
        event_mode,
        sizes,
        ..
    } = load::describe(
        name,
        fmu,
        load::unpack(name, fmu)?,
        choice,
        wants_event_mode,
        sizes,
    )?;
    let open = |source: Source, token: Option<String>| {
        Request::Open(Box::new(Open {
            version: VERSION,
            token,
            name: name.to_string(),
            fmu: source,
            sizes: sizes.clone().into_iter().collect(),
            choice: choice_name(choice).to_string(),
            wants_event_mode,
            logging,
            // Warnings and errors always: a fault's message ends with the FMU's last words.
            log_level: (log::max_level() as u8).max(log::LevelFilter::Warn as u8),
        }))
    };
    let fmi3 = md.fmi_version == FmiVersion::V3;
    let channel = match place {
        Place::Here => bail!("internal: component {name} loaded as isolated but placed here"),
        Place::Worker => spawn(isolation, name, spin)?,
        Place::Remote(address) => connect(address, isolation.timeout)
            .with_context(|| format!("component {name}: connecting to {address}"))?,
    };
    let source = match place {
        Place::Remote(_) => Source::Archive(
            std::fs::read(fmu).with_context(|| format!("reading {}", fmu.display()))?,
        ),
        _ => Source::Path(
            std::path::absolute(fmu)
                .unwrap_or_else(|_| fmu.to_path_buf())
                .to_string_lossy()
                .into_owned(),
        ),
    };
    let token = match place {
        Place::Remote(_) => std::env::var(TOKEN_VARIABLE).ok(),
        _ => None,
    };
    let worker = Worker::start(name, fmi3, channel, open(source, token))?;
    let slave = if fmi3 {
        slave_of_v3(Proxy3 { worker }, &md, event_mode)?
    } else {
        slave_of_v2(Proxy2 { worker }, &md)?
    };
    Ok((md, slave))
}

fn choice_name(choice: Choice) -> &'static str {
    match choice {
        Choice::Any => "any",
        Choice::Only(i) => i.name(),
    }
}

/// How a local worker and its master exchange frames: through the shared rings (the default),
/// or through the pipes alone. `COSIM_TRANSPORT` chooses, for the measurements of
/// BENCHMARKS.md.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transport {
    Pipes,
    /// With the spin given, or the one that fits the machine (`spin_for`).
    Ring(Option<Spin>),
}

/// The environment variable that chooses the transport: `ring` (the default), `ring:BUSY:YIELD`
/// (the spin before sleeping, in µs) or `pipes`.
pub const TRANSPORT_VARIABLE: &str = "COSIM_TRANSPORT";

impl Transport {
    fn from_environment() -> Result<Transport> {
        match std::env::var(TRANSPORT_VARIABLE) {
            Ok(text) => text
                .parse()
                .map_err(|e: String| anyhow!("{TRANSPORT_VARIABLE}: {e}")),
            Err(_) => Ok(Transport::Ring(None)),
        }
    }
}

impl std::str::FromStr for Transport {
    type Err = String;
    fn from_str(text: &str) -> Result<Transport, String> {
        match text {
            "pipes" => Ok(Transport::Pipes),
            "ring" => Ok(Transport::Ring(None)),
            _ => match text.strip_prefix("ring:") {
                Some(spin) => spin.parse().map(|s| Transport::Ring(Some(s))),
                None => Err(format!(
                    "`{text}` is none of pipes, ring, ring:BUSY:YIELD (µs)"
                )),
            },
        }
    }
}

/// The descriptor a worker finds the shared region at.
const REGION_FD: i32 = 3;

/// A worker process of this machine: its stdin and stdout are the channel (or, with the shared
/// rings, their doorbells).
fn spawn(isolation: &Isolation, name: &str, spin: Spin) -> Result<Channel> {
    let Some((program, args)) = &isolation.worker else {
        bail!("component {name}: isolated, but no worker program is given");
    };
    let transport = match Transport::from_environment()? {
        Transport::Ring(None) => Transport::Ring(Some(spin)),
        chosen => chosen,
    };
    let region = match transport {
        Transport::Ring(_) => Some(Arc::new(
            Region::create().context("creating the worker's shared memory")?,
        )),
        Transport::Pipes => None,
    };
    let wrapper: Vec<String> = std::env::var(WRAPPER_VARIABLE)
        .map(|w| w.split_whitespace().map(str::to_string).collect())
        .unwrap_or_default();
    let mut command = match wrapper.split_first() {
        Some((first, rest)) => {
            let mut c = Command::new(first);
            c.args(rest).arg(program);
            c
        }
        None => Command::new(program),
    };
    command.args(args);
    if let Transport::Ring(Some(spin)) = transport {
        command.args([
            "--region".to_string(),
            REGION_FD.to_string(),
            "--spin".to_string(),
            format!("{}:{}", spin.busy.as_micros(), spin.yielding.as_micros()),
        ]);
    }
    command
        // A token is what a remote master presents: a local worker asks for none.
        .env_remove(TOKEN_VARIABLE)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    let parent = std::process::id();
    let region_fd = region.as_ref().map(|r| r.fd().as_raw_fd());
    // SAFETY: between fork and exec only async-signal-safe calls (prctl, getppid, dup2, fcntl,
    // _exit).
    unsafe {
        use std::os::unix::process::CommandExt;
        command.pre_exec(move || {
            // The worker dies with the master, however the master ends.
            #[cfg(target_os = "linux")]
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            if libc::getppid() as u32 != parent {
                libc::_exit(1);
            }
            if let Some(fd) = region_fd {
                // dup2 onto itself keeps close-on-exec: cleared by hand then.
                if fd == REGION_FD {
                    libc::fcntl(fd, libc::F_SETFD, 0);
                } else if libc::dup2(fd, REGION_FD) < 0 {
                    libc::_exit(1);
                }
            }
            Ok(())
        });
    }
    let mut child = command.spawn().with_context(|| {
        format!(
            "component {name}: starting its worker {}",
            program.display()
        )
    })?;
    let stdin = child
        .stdin
        .take()
        .ok_or_else(|| anyhow!("no stdin of the worker"))?;
    let stdout = child
        .stdout
        .take()
        .ok_or_else(|| anyhow!("no stdout of the worker"))?;
    let peer = Peer::Process(child);
    Ok(match (transport, region) {
        (Transport::Ring(Some(spin)), Some(region)) => {
            let bells = Bells::new(stdout.into(), stdin.into());
            let (reader, mut writer) = ring::ends(region, bells, true, spin);
            writer.timeout = isolation.timeout;
            Channel::new(Box::new(reader), Box::new(writer), peer, isolation.timeout)
        }
        _ => {
            let fd = stdout.as_raw_fd();
            let reader = Polled {
                inner: stdout,
                fd,
                until: None,
            };
            Channel::new(Box::new(reader), Box::new(stdin), peer, isolation.timeout)
        }
    })
}

/// A connection to a `cosim serve` at `address`.
fn connect(address: &str, timeout: Option<Duration>) -> Result<Channel> {
    use std::net::ToSocketAddrs;
    let target = address
        .to_socket_addrs()?
        .next()
        .ok_or_else(|| anyhow!("{address} names no address"))?;
    let stream = TcpStream::connect_timeout(&target, Duration::from_secs(10))?;
    stream.set_nodelay(true)?;
    // A host that stops reading is a fault after the time a call may take, as one that stops
    // answering is.
    stream.set_write_timeout(timeout)?;
    let reader = stream.try_clone()?;
    let fd = reader.as_raw_fd();
    let reader = Polled {
        inner: reader,
        fd,
        until: None,
    };
    Ok(Channel::new(
        Box::new(reader),
        Box::new(stream),
        Peer::Host(address.to_string()),
        timeout,
    ))
}

/// How `cosim worker` talks to its master.
#[derive(Debug, Clone, Copy, Default)]
pub struct WorkerArgs {
    /// The descriptor of the shared region (none: the frames go through stdin and stdout).
    pub region: Option<i32>,
    /// The spin before sleeping, `BUSY:YIELD` in µs.
    pub spin: Option<Spin>,
}

/// `cosim worker`: serve one FMU instance over stdin and stdout, or over the shared rings with
/// stdin and stdout their doorbells (for `cosim serve`, over the connection, asking the master
/// for the token in `COSIM_TOKEN`). The channel's ends are taken out of the standard streams
/// first: what the FMU prints goes to stderr, and it reads nothing.
pub fn worker_main(args: WorkerArgs) -> Result<()> {
    let token = std::env::var(TOKEN_VARIABLE).ok().filter(|t| !t.is_empty());
    // SAFETY: plain descriptor calls on the process's own standard streams.
    let (input, output) = unsafe {
        let input = libc::fcntl(0, libc::F_DUPFD_CLOEXEC, 3);
        let output = libc::fcntl(1, libc::F_DUPFD_CLOEXEC, 3);
        if input < 0 || output < 0 || libc::dup2(2, 1) < 0 {
            bail!("setting up the worker's channel");
        }
        let null = libc::open(c"/dev/null".as_ptr(), libc::O_RDONLY);
        if null >= 0 {
            libc::dup2(null, 0);
            libc::close(null);
        }
        (input, output)
    };
    // SAFETY: both descriptors were just duplicated and are owned here alone; the region's is
    // the master's gift, owned by this process once.
    let (input, output, region) = unsafe {
        use std::os::fd::FromRawFd;
        (
            OwnedFd::from_raw_fd(input),
            OwnedFd::from_raw_fd(output),
            args.region.map(|fd| OwnedFd::from_raw_fd(fd)),
        )
    };
    match region {
        Some(fd) => {
            let region = Region::open(fd).context("the master's shared memory")?;
            let bells = Bells::new(input, output);
            let (reader, writer) = ring::ends(
                Arc::new(region),
                bells,
                false,
                args.spin.unwrap_or(Spin::DEFAULT),
            );
            worker::serve(Box::new(reader), Box::new(writer), token)
        }
        None => worker::serve(
            Box::new(std::fs::File::from(input)) as Box<dyn Read + Send>,
            Box::new(std::fs::File::from(output)) as Box<dyn Write + Send>,
            token,
        ),
    }
}

/// `cosim serve`: instances for masters on other hosts. Each connection is served by a worker
/// process of its own (`worker` runs it), which asks the master for `token`. `listening` is told
/// the address once it is bound (a port 0 in `listen` is chosen then).
pub fn serve(
    listen: &str,
    worker: (&Path, &[String]),
    token: &str,
    listening: &dyn Fn(std::net::SocketAddr),
) -> Result<()> {
    let listener =
        std::net::TcpListener::bind(listen).with_context(|| format!("listening on {listen}"))?;
    listening(listener.local_addr()?);
    for stream in listener.incoming() {
        let stream = match stream {
            Ok(s) => s,
            Err(e) => {
                log::warn!("accepting a connection: {e}");
                continue;
            }
        };
        let peer = stream
            .peer_addr()
            .map_or("?".to_string(), |a| a.to_string());
        let _ = stream.set_nodelay(true);
        let input: std::os::fd::OwnedFd = stream.try_clone()?.into();
        let output: std::os::fd::OwnedFd = stream.into();
        match Command::new(worker.0)
            .args(worker.1)
            .env(TOKEN_VARIABLE, token)
            .stdin(Stdio::from(input))
            .stdout(Stdio::from(output))
            .stderr(Stdio::inherit())
            .spawn()
        {
            Ok(mut child) => {
                log::info!("{peer}: worker {}", child.id());
                // Reaped in the background: a server runs for long.
                std::thread::spawn(move || {
                    let _ = child.wait();
                });
            }
            Err(e) => log::warn!("{peer}: starting a worker: {e}"),
        }
    }
    Ok(())
}
