//! The master's side of an FMU in a worker: the calls the in-process instance answers
//! ([`FmuCalls`], [`ModelExchangeCalls`] and each interface's own), each sent to the worker. Calls
//! that return no values (the setters) are sent without waiting: their replies are read, in
//! order, with the next call that waits, and the first failure among them is that call's. A worker
//! that ends unasked (a crash, a timeout, a lost connection) is a [`WorkerFault`] naming the
//! instance, the model, the call it was in, the time and what happened; every later call gets it
//! again, and `terminate` asks nothing of it.

use super::channel::{Channel, Ended, FaultKind};
use super::protocol::{Call, Reply, Request};
use crate::execution::errors::Terminated;
use crate::execution::fmu_calls::{
    CoSimulation2Calls, CoSimulation3Calls, DiscreteStates, FmuCalls, Interval, ModelExchangeCalls,
    ScheduledCalls, StateCalls, StepReport,
};
use crate::execution::fmu2::Fmu2;
use crate::execution::fmu3::Fmu3;
use crate::logging::FmuLog;
use anyhow::{Result, anyhow, bail};
use std::collections::VecDeque;

/// A worker that ended unasked: what the run reports, and what a sweep records as the case's
/// status (`crashed` or `timeout`).
#[derive(Debug, Clone)]
pub struct WorkerFault {
    pub instance: String,
    pub model_identifier: String,
    pub function: &'static str,
    pub time: Option<f64>,
    pub kind: FaultKind,
    pub what: String,
    /// The FMU's last log lines before it.
    pub logged: Vec<String>,
}

impl std::fmt::Display for WorkerFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}): {}",
            self.instance, self.model_identifier, self.function
        )?;
        if let Some(t) = self.time {
            write!(f, " at t = {t}")?;
        }
        write!(f, " failed: {}", self.what)?;
        if self.logged.is_empty() {
            write!(f, " (the FMU logged nothing)")
        } else {
            write!(f, "; the FMU logged:\n    {}", self.logged.join("\n    "))
        }
    }
}

impl std::error::Error for WorkerFault {}

/// What may be sent while calls are unanswered: well below the smallest channel's capacity (a
/// pipe holds 64 kB, a ring `ring::CAPACITY`).
const IN_FLIGHT: usize = 16 << 10;

/// A call sent and not yet answered.
#[derive(Clone, Copy)]
struct Pending {
    function: &'static str,
    time: Option<f64>,
    /// A step asked to read reals after it.
    reading: bool,
}

/// The reals read right after a step, asked for with the next step so that its reply brings
/// them: a round trip saved where the master reads an FMU's outputs right after its step (and
/// sets nothing first). A prefetch that goes unused three times in a row stops: the FMU is then
/// asked only what the master asks.
#[derive(Default)]
struct Prefetch {
    /// The references of the first read after the last step.
    vrs: Vec<u32>,
    /// The last step asked for them, and they are not yet used.
    asked: bool,
    values: Option<Vec<f64>>,
    misses: u8,
    /// The last call was a step: the next read's references are recorded.
    after_step: bool,
}

impl Prefetch {
    const GIVE_UP: u8 = 3;

    /// What the next step reads after it.
    fn then_read(&self) -> Vec<u32> {
        if self.misses >= Self::GIVE_UP {
            Vec::new()
        } else {
            self.vrs.clone()
        }
    }

    /// Any call but the read it was for: an unused prefetch is a miss. The first read after a
    /// step is the one to prefetch.
    fn before(&mut self, call: &Call) {
        if self.asked {
            self.asked = false;
            self.values = None;
            self.misses = self.misses.saturating_add(1);
        }
        if self.after_step {
            self.after_step = false;
            if let Call::GetReal { vrs, .. } = call {
                self.vrs.clone_from(vrs);
            }
        }
    }

    /// The prefetched values, where `vrs` is what was prefetched.
    fn take(&mut self, vrs: &[u32]) -> Option<Vec<f64>> {
        if !self.asked || self.vrs != vrs {
            return None;
        }
        self.asked = false;
        self.after_step = false;
        let values = self.values.take();
        if values.is_some() {
            self.misses = 0;
        }
        values
    }
}

/// One FMU instance in a worker.
pub struct Worker {
    name: String,
    model_identifier: String,
    fmi3: bool,
    channel: Channel,
    /// Calls sent and not yet answered, oldest first.
    outstanding: VecDeque<Pending>,
    /// The bytes of the calls sent since every reply was last read.
    in_flight: usize,
    prefetch: Prefetch,
    fault: Option<WorkerFault>,
    log: FmuLog,
    pub directional: bool,
    pub fmu_state: bool,
}

impl Worker {
    /// The worker at the end of `channel`, once `open` is answered.
    pub fn start(name: &str, fmi3: bool, mut channel: Channel, open: Request) -> Result<Worker> {
        let mut worker = Worker {
            name: name.to_string(),
            model_identifier: String::new(),
            fmi3,
            channel: {
                channel
                    .send(&open)
                    .map_err(|e| anyhow!("component {name}: {}", e.what))?;
                channel
            },
            outstanding: VecDeque::from([Pending {
                function: if fmi3 {
                    "fmi3Instantiate"
                } else {
                    "fmi2Instantiate"
                },
                time: None,
                reading: false,
            }]),
            in_flight: 0,
            prefetch: Prefetch::default(),
            fault: None,
            log: FmuLog::default(),
            directional: false,
            fmu_state: false,
        };
        match worker.wait()? {
            Reply::Opened {
                model_identifier,
                directional_derivatives,
                fmu_state,
            } => {
                worker.model_identifier = model_identifier;
                worker.directional = directional_derivatives;
                worker.fmu_state = fmu_state;
                Ok(worker)
            }
            other => bail!("component {name}: the worker answered Open with {other:?}"),
        }
    }

    /// Send `call` without waiting for its reply.
    fn send(&mut self, call: Call) -> Result<()> {
        if let Some(fault) = &self.fault {
            return Err(anyhow::Error::new(fault.clone()));
        }
        self.prefetch.before(&call);
        let reading = match &call {
            Call::DoStep2 { then_read, .. } | Call::DoStep3 { then_read, .. } => {
                self.prefetch.after_step = true;
                self.prefetch.asked = !then_read.is_empty();
                self.prefetch.asked
            }
            _ => false,
        };
        let entry = Pending {
            function: call.function(self.fmi3),
            time: call.time(),
            reading,
        };
        let frame = match self.channel.encode(&Request::Call(call)) {
            Ok(frame) => frame,
            Err(e) => return Err(self.fault(e)),
        };
        // While calls are unanswered the worker may be writing their replies and log lines,
        // which the master reads only when it waits: what it sends meanwhile must fit into the
        // channel beside them, or each side would wait for the other to read.
        if !self.outstanding.is_empty() && self.in_flight + frame.len() > IN_FLIGHT {
            self.wait()?;
        }
        self.in_flight += frame.len();
        let sent = self.channel.send_frame(&frame);
        self.outstanding.push_back(entry);
        sent.map_err(|e| self.fault(e))
    }

    /// Send `call` and wait for its reply (and those of the calls sent before it).
    fn call(&mut self, call: Call) -> Result<Reply> {
        self.send(call)?;
        self.wait()
    }

    /// Send what is queued: the worker starts on it while the master goes on.
    fn go(&mut self) -> Result<()> {
        self.channel.flush().map_err(|e| self.fault(e))
    }

    /// The reals `vrs`: from the last step's reply where it brought them, else asked for.
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()> {
        if self.prefetch.asked && self.prefetch.vrs == vrs && !self.outstanding.is_empty() {
            self.wait()?;
        }
        if let Some(got) = self.prefetch.take(vrs) {
            return values(Reply::Reals(got), out, reals);
        }
        let reply = self.call(Call::GetReal {
            vrs: vrs.to_vec(),
            t,
        })?;
        values(reply, out, reals)
    }

    /// The replies of every call sent, the last one's returned; the first failure among them is
    /// the result.
    fn wait(&mut self) -> Result<Reply> {
        if let Err(e) = self.channel.flush() {
            return Err(self.fault(e));
        }
        let mut first_error: Option<anyhow::Error> = None;
        loop {
            let reply = match self.channel.receive() {
                Ok(reply) => reply,
                Err(e) => return Err(self.fault(e)),
            };
            let reply = match reply {
                Reply::Log {
                    level,
                    target,
                    message,
                } => {
                    self.relay_log(level, &target, &message);
                    continue;
                }
                other => other,
            };
            let pending = self.outstanding.pop_front();
            let reply = match reply {
                // A step's reply, with the reals read after it.
                Reply::Stepped2(then) => {
                    self.keep_prefetched(pending, then);
                    Reply::Done
                }
                Reply::Stepped(mut s) => {
                    self.keep_prefetched(pending, s.then.take());
                    Reply::Stepped(s)
                }
                other => other,
            };
            let (reply, error) = match reply {
                Reply::Failed(text) => (Reply::Done, Some(anyhow!(text))),
                Reply::Terminated {
                    instance,
                    time,
                    how,
                } => (
                    Reply::Done,
                    Some(anyhow::Error::new(Terminated {
                        instance,
                        time,
                        how: known_how(&how),
                    })),
                ),
                other => (other, None),
            };
            if first_error.is_none() {
                first_error = error;
            }
            if self.outstanding.is_empty() {
                self.in_flight = 0;
                return match first_error {
                    Some(e) => Err(e),
                    None => Ok(reply),
                };
            }
        }
    }

    fn keep_prefetched(&mut self, pending: Option<Pending>, then: Option<Vec<f64>>) {
        if pending.is_some_and(|p| p.reading) && self.prefetch.asked {
            self.prefetch.values = then;
        }
    }

    /// A line the FMU logged in the worker: shown as if it were logged here, and kept for a
    /// fault's message.
    fn relay_log(&self, level: u8, target: &str, message: &str) {
        let level = match level {
            1 => log::Level::Error,
            2 => log::Level::Warn,
            3 => log::Level::Info,
            4 => log::Level::Debug,
            _ => log::Level::Trace,
        };
        if target == self.name {
            self.log.push(level, message);
        }
        // The worker sends warnings even where this run shows only errors (for the fault's
        // message): shown as this run's level says.
        if level > log::max_level() {
            return;
        }
        log::logger().log(
            &log::Record::builder()
                .args(format_args!("{message}"))
                .level(level)
                .module_path(Some(crate::logging::FMU_MESSAGES))
                .target(target)
                .build(),
        );
    }

    /// The worker ended unasked: the fault, kept for every later call.
    fn fault(&mut self, ended: Ended) -> anyhow::Error {
        let (function, time) = self
            .outstanding
            .front()
            .map_or(("(none)", None), |p| (p.function, p.time));
        let fault = WorkerFault {
            instance: self.name.clone(),
            model_identifier: if self.model_identifier.is_empty() {
                "not yet loaded".to_string()
            } else {
                self.model_identifier.clone()
            },
            function,
            time,
            kind: ended.kind,
            what: ended.what,
            logged: self.log.recent(),
        };
        self.outstanding.clear();
        self.fault = Some(fault.clone());
        anyhow::Error::new(fault)
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        if self.fault.is_none() {
            self.channel.close();
        }
    }
}

/// `Terminated::how` is a name the slaves give; the worker's copy is mapped back to it.
fn known_how(how: &str) -> &'static str {
    const KNOWN: [&str; 6] = [
        "fmi2Discard from fmi2DoStep, then fmi2Terminated",
        <Fmu2 as ModelExchangeCalls>::TERMINATED_IN_UPDATE,
        <Fmu2 as ModelExchangeCalls>::TERMINATED_IN_COMPLETED_STEP,
        <Fmu3 as ModelExchangeCalls>::TERMINATED_IN_UPDATE,
        <Fmu3 as ModelExchangeCalls>::TERMINATED_IN_COMPLETED_STEP,
        "terminateSimulation from fmi3DoStep",
    ];
    KNOWN
        .iter()
        .copied()
        .find(|k| *k == how)
        .unwrap_or("the FMU asked to terminate")
}

fn values<T>(
    reply: Reply,
    out: &mut [T],
    take: impl FnOnce(Reply) -> Option<Vec<T>>,
) -> Result<()> {
    let Some(got) = take(reply) else {
        bail!("the worker answered with other values than asked for");
    };
    if got.len() != out.len() {
        bail!(
            "the worker answered {} values where {} were asked for",
            got.len(),
            out.len()
        );
    }
    for (o, g) in out.iter_mut().zip(got) {
        *o = g;
    }
    Ok(())
}

fn reals(reply: Reply) -> Option<Vec<f64>> {
    match reply {
        Reply::Reals(v) => Some(v),
        _ => None,
    }
}

/// The calls every version shares, for a proxy type whose field `worker` is its [`Worker`].
macro_rules! proxy_calls {
    ($proxy:ty, $local:ty) => {
        impl FmuCalls for $proxy {
            fn name(&self) -> &str {
                &self.worker.name
            }
            fn model_identifier(&self) -> &str {
                &self.worker.model_identifier
            }
            fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()> {
                self.worker.get_real(vrs, out, t)
            }
            fn get_integer(&mut self, vrs: &[u32], out: &mut [i64], t: f64) -> Result<()> {
                let reply = self.worker.call(Call::GetInteger {
                    vrs: vrs.to_vec(),
                    t,
                })?;
                values(reply, out, |r| match r {
                    Reply::Integers(v) => Some(v),
                    _ => None,
                })
            }
            fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> Result<()> {
                let reply = self.worker.call(Call::GetBoolean {
                    vrs: vrs.to_vec(),
                    t,
                })?;
                values(reply, out, |r| match r {
                    Reply::Booleans(v) => Some(v),
                    _ => None,
                })
            }
            fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> Result<()> {
                let reply = self.worker.call(Call::GetString {
                    vrs: vrs.to_vec(),
                    t,
                })?;
                values(reply, out, |r| match r {
                    Reply::Strings(v) => Some(v),
                    _ => None,
                })
            }
            fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<()> {
                self.worker.send(Call::SetReal {
                    vrs: vrs.to_vec(),
                    values: values.to_vec(),
                    t,
                })
            }
            fn set_integer(&mut self, vrs: &[u32], values: &[i64], t: f64) -> Result<()> {
                self.worker.send(Call::SetInteger {
                    vrs: vrs.to_vec(),
                    values: values.to_vec(),
                    t,
                })
            }
            fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> Result<()> {
                self.worker.send(Call::SetBoolean {
                    vrs: vrs.to_vec(),
                    values: values.to_vec(),
                    t,
                })
            }
            fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> Result<()> {
                self.worker.send(Call::SetString {
                    vrs: vrs.to_vec(),
                    values: values.to_vec(),
                    t,
                })
            }
            fn setup(&mut self, tolerance: Option<f64>, t0: f64, stop: f64) -> Result<()> {
                self.worker
                    .call(Call::Setup {
                        tolerance,
                        t0,
                        stop,
                    })
                    .map(drop)
            }
            fn enter_initialization(&mut self, t0: f64) -> Result<()> {
                self.worker.call(Call::EnterInitialization { t0 }).map(drop)
            }
            fn exit_initialization(&mut self, t0: f64) -> Result<()> {
                self.worker.call(Call::ExitInitialization { t0 }).map(drop)
            }
            fn configuration_mode(&mut self, entering: bool, t0: f64) -> Result<()> {
                self.worker
                    .call(Call::ConfigurationMode { entering, t0 })
                    .map(drop)
            }
            fn reset(&mut self) -> Result<()> {
                self.worker.call(Call::Reset).map(drop)
            }
            fn terminate(&mut self, t: f64) -> Result<()> {
                // A worker that ended has nothing left to terminate.
                if self.worker.fault.is_some() {
                    return Ok(());
                }
                self.worker.call(Call::Terminate { t }).map(drop)
            }
        }

        impl ModelExchangeCalls for $proxy {
            const GET_DERIVATIVES: &'static str = <$local as ModelExchangeCalls>::GET_DERIVATIVES;
            const UPDATE_DISCRETE_STATES: &'static str =
                <$local as ModelExchangeCalls>::UPDATE_DISCRETE_STATES;
            const UPDATE_AGAIN_FLAG: &'static str =
                <$local as ModelExchangeCalls>::UPDATE_AGAIN_FLAG;
            const TERMINATED_IN_UPDATE: &'static str =
                <$local as ModelExchangeCalls>::TERMINATED_IN_UPDATE;
            const TERMINATED_IN_COMPLETED_STEP: &'static str =
                <$local as ModelExchangeCalls>::TERMINATED_IN_COMPLETED_STEP;

            fn sizes(&mut self, declared: (usize, usize), t: f64) -> Result<(usize, usize)> {
                match self.worker.call(Call::Sizes {
                    states: declared.0 as u64,
                    indicators: declared.1 as u64,
                    t,
                })? {
                    Reply::Sizes(nx, nz) => Ok((
                        usize::try_from(nx)?.min(super::protocol::MAX_VALUES),
                        usize::try_from(nz)?.min(super::protocol::MAX_VALUES),
                    )),
                    other => bail!("the worker answered Sizes with {other:?}"),
                }
            }
            fn set_time(&mut self, t: f64) -> Result<()> {
                self.worker.send(Call::SetTime { t })
            }
            fn set_continuous_states(&mut self, x: &[f64], t: f64) -> Result<()> {
                self.worker
                    .send(Call::SetContinuousStates { x: x.to_vec(), t })
            }
            fn get_continuous_states(&mut self, x: &mut [f64], t: f64) -> Result<()> {
                let reply = self.worker.call(Call::GetContinuousStates {
                    n: x.len() as u64,
                    t,
                })?;
                values(reply, x, reals)
            }
            fn get_derivatives(&mut self, dx: &mut [f64], t: f64) -> Result<()> {
                let reply = self.worker.call(Call::GetDerivatives {
                    n: dx.len() as u64,
                    t,
                })?;
                values(reply, dx, reals)
            }
            fn get_event_indicators(&mut self, z: &mut [f64], t: f64) -> Result<()> {
                let reply = self.worker.call(Call::GetEventIndicators {
                    n: z.len() as u64,
                    t,
                })?;
                values(reply, z, reals)
            }
            fn get_nominals(&mut self, x: &mut [f64], t: f64) -> Result<()> {
                let reply = self.worker.call(Call::GetNominals {
                    n: x.len() as u64,
                    t,
                })?;
                values(reply, x, reals)
            }
            fn has_directional_derivatives(&self) -> bool {
                self.worker.directional
            }
            fn directional_derivative(
                &mut self,
                unknowns: &[u32],
                knowns: &[u32],
                seed: &[f64],
                sensitivity: &mut [f64],
                t: f64,
            ) -> Result<()> {
                let reply = self.worker.call(Call::DirectionalDerivative {
                    unknowns: unknowns.to_vec(),
                    knowns: knowns.to_vec(),
                    seed: seed.to_vec(),
                    t,
                })?;
                values(reply, sensitivity, reals)
            }
            fn enter_event_mode(&mut self, t: f64) -> Result<()> {
                self.worker.call(Call::EnterEventMode { t }).map(drop)
            }
            fn update_discrete_states(&mut self, t: f64) -> Result<DiscreteStates> {
                match self.worker.call(Call::UpdateDiscreteStates { t })? {
                    Reply::DiscreteStates {
                        again,
                        terminate,
                        nominals_changed,
                        next_time_event,
                    } => Ok(DiscreteStates {
                        again,
                        terminate,
                        nominals_changed,
                        next_time_event,
                    }),
                    other => bail!("the worker answered the discrete-state update with {other:?}"),
                }
            }
            fn enter_continuous_time_mode(&mut self, t: f64) -> Result<()> {
                self.worker
                    .call(Call::EnterContinuousTimeMode { t })
                    .map(drop)
            }
            fn completed_integrator_step(&mut self, t: f64) -> Result<(bool, bool)> {
                match self.worker.call(Call::CompletedIntegratorStep { t })? {
                    Reply::CompletedStep {
                        enter_event_mode,
                        terminate,
                    } => Ok((enter_event_mode, terminate)),
                    other => bail!("the worker answered the completed step with {other:?}"),
                }
            }
            fn activate_clocks(&mut self, vrs: &[u32], t: f64) -> Result<()> {
                self.worker
                    .call(Call::ActivateClocks {
                        vrs: vrs.to_vec(),
                        t,
                    })
                    .map(drop)
            }
            fn ticking_output_clocks(
                &mut self,
                vrs: &[u32],
                active: &mut [bool],
                t: f64,
            ) -> Result<()> {
                let reply = self.worker.call(Call::TickingOutputClocks {
                    vrs: vrs.to_vec(),
                    t,
                })?;
                values(reply, active, |r| match r {
                    Reply::Flags(v) => Some(v),
                    _ => None,
                })
            }
            fn clock_interval(&mut self, vr: u32, t: f64) -> Result<Interval> {
                match self.worker.call(Call::ClockInterval { vr, t })? {
                    Reply::Interval(0, _) => Ok(Interval::NotYetKnown),
                    Reply::Interval(1, v) => Ok(Interval::Unchanged(v)),
                    Reply::Interval(2, v) => Ok(Interval::Changed(v)),
                    other => bail!("the worker answered a clock's interval with {other:?}"),
                }
            }
            fn clock_shift(&mut self, vr: u32, t: f64) -> Result<f64> {
                match self.worker.call(Call::ClockShift { vr, t })? {
                    Reply::Time(v) => Ok(v),
                    other => bail!("the worker answered a clock's shift with {other:?}"),
                }
            }
        }
    };
}

/// An FMI 2.0 instance in a worker.
pub struct Proxy2 {
    pub worker: Worker,
}

/// An FMI 3.0 instance in a worker.
pub struct Proxy3 {
    pub worker: Worker,
}

proxy_calls!(Proxy2, Fmu2);
proxy_calls!(Proxy3, Fmu3);

/// Rollback does not reach into a worker: the defaults refuse.
impl StateCalls for Proxy2 {}

impl CoSimulation2Calls for Proxy2 {
    /// Sent without waiting: an FMI 2.0 step returns nothing but its status, and the reply (a
    /// failure included) is read with the next call, which every run makes before it records
    /// the next point. So the workers step side by side.
    fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let then_read = self.worker.prefetch.then_read();
        self.worker.send(Call::DoStep2 { t, h, then_read })?;
        self.worker.go()
    }
}

fn stepped(reply: Reply) -> Result<StepReport> {
    match reply {
        Reply::Stepped(s) => Ok(StepReport {
            event_handling_needed: s.event_handling_needed,
            terminate: s.terminate,
            early_return: s.early_return,
            last_successful_time: s.last_successful_time,
        }),
        other => bail!("the worker answered a step with {other:?}"),
    }
}

impl StateCalls for Proxy3 {}

impl CoSimulation3Calls for Proxy3 {
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport> {
        let then_read = self.worker.prefetch.then_read();
        stepped(self.worker.call(Call::DoStep3 { t, h, then_read })?)
    }
    fn enter_step_mode(&mut self, t: f64) -> Result<()> {
        self.worker.call(Call::EnterStepMode { t }).map(drop)
    }
    fn has_fmu_state(&self) -> bool {
        self.worker.fmu_state
    }
    fn try_step(&mut self, t: f64, h: f64) -> Result<StepReport> {
        stepped(self.worker.call(Call::TryStep { t, h })?)
    }
}

impl ScheduledCalls for Proxy3 {
    fn activate_model_partition(&mut self, clock: u32, t: f64) -> Result<bool> {
        match self
            .worker
            .call(Call::ActivateModelPartition { clock, t })?
        {
            Reply::Partition(updated) => Ok(updated),
            other => bail!("the worker answered a model partition with {other:?}"),
        }
    }
}
