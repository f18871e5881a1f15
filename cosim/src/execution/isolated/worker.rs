//! The worker process: one FMU instance, loaded and instantiated as in the master's own process
//! (`load::describe`, `load::open`), each request made as the in-process slave would make it and
//! answered; the FMU's log lines sent ahead of the reply of the call they came from. A request
//! that does not fit the instance (a count that does not match, a call of the other FMI version)
//! is answered with a failure, never a panic.

use super::protocol::{
    Call, ChannelError, MAX_VALUES, Open, Reply, Request, Source, Stepped, VERSION, decode,
    read_frame, write_frame,
};
use crate::execution::errors::Terminated;
use crate::execution::fmu_calls::{
    CoSimulation2Calls, CoSimulation3Calls, FmuCalls, Interval, ModelExchangeCalls, ScheduledCalls,
    StepReport,
};
use crate::execution::load::{self, Opened};
use crate::execution::slave::Choice;
use anyhow::{Result, anyhow, bail};
use std::collections::HashMap;
use std::io::{BufReader, BufWriter, Read, Write};
use std::sync::{Arc, Mutex};

/// The channel's writing end, shared with the logger.
type Out = Arc<Mutex<BufWriter<Box<dyn Write + Send>>>>;

/// Serve one FMU instance over `input` and `output` until the master closes the channel or says
/// `Close`. The master's token, where it must present one, is `token`.
pub fn serve(
    input: Box<dyn Read + Send>,
    output: Box<dyn Write + Send>,
    token: Option<String>,
) -> Result<()> {
    let out: Out = Arc::new(Mutex::new(BufWriter::with_capacity(1 << 16, output)));
    let mut input = BufReader::with_capacity(1 << 16, input);
    let open = match decode::<Request>(&read_frame(&mut input).map_err(channel)?) {
        Ok(Request::Open(open)) => open,
        Ok(_) => bail!("the master's first message is not Open"),
        Err(e) => bail!("the master's first message: {e}"),
    };
    if open.version != VERSION {
        let why = format!(
            "this worker speaks protocol version {VERSION}, the master {}",
            open.version
        );
        send(&out, &Reply::Failed(why.clone()))?;
        bail!(why);
    }
    if token.is_some() && open.token != token {
        send(&out, &Reply::Failed("the token is not this host's".into()))?;
        bail!("a master presented a wrong token");
    }
    forward_log(out.clone(), open.log_level);
    let mut fmu = match opened(&open) {
        Ok((fmu, reply)) => {
            send(&out, &reply)?;
            fmu
        }
        Err(e) => {
            send(&out, &Reply::Failed(format!("{e:#}")))?;
            return Err(e);
        }
    };
    loop {
        // Answers go out together, once the requests that came with them are answered.
        if input.buffer().is_empty() {
            flush(&out)?;
        }
        let bytes = match read_frame(&mut input) {
            Ok(bytes) => bytes,
            // The master is gone: nothing to answer.
            Err(ChannelError::Closed) => return Ok(()),
            Err(e) => bail!("reading the master's request: {e}"),
        };
        let reply = match decode::<Request>(&bytes) {
            Ok(Request::Call(call)) => {
                // The replies of the calls done go out before the FMU runs again: if it
                // crashes now, the master reads them and names this call, not an earlier one.
                flush(&out)?;
                answer(&mut fmu, call)
            }
            Ok(Request::Close) => return Ok(()),
            Ok(Request::Open(_)) => Reply::Failed("a second Open".into()),
            Err(e) => Reply::Failed(format!("a request that is not one: {e}")),
        };
        queue(&out, &reply)?;
    }
}

fn channel(e: ChannelError) -> anyhow::Error {
    anyhow!("reading the master's first message: {e}")
}

fn queue(out: &Out, reply: &Reply) -> Result<()> {
    let mut w = out
        .lock()
        .map_err(|_| anyhow!("the channel's lock is poisoned"))?;
    write_frame(&mut *w, reply).map_err(|e| anyhow!("answering the master: {e}"))
}

fn flush(out: &Out) -> Result<()> {
    let mut w = out
        .lock()
        .map_err(|_| anyhow!("the channel's lock is poisoned"))?;
    w.flush().map_err(|e| anyhow!("answering the master: {e}"))
}

fn send(out: &Out, reply: &Reply) -> Result<()> {
    queue(out, reply)?;
    flush(out)
}

/// The FMU of `open` loaded and instantiated, and the reply that says so.
fn opened(open: &Open) -> Result<(Opened, Reply)> {
    // An archive sent from another host: a file of its own until it is unpacked.
    let mut sent = None;
    let path = match &open.fmu {
        Source::Path(path) => std::path::PathBuf::from(path),
        Source::Archive(bytes) => {
            let mut file = tempfile::Builder::new()
                .prefix("cosim-remote")
                .suffix(".fmu")
                .tempfile()?;
            file.write_all(bytes)?;
            file.flush()?;
            sent.insert(file).path().to_path_buf()
        }
    };
    let choice: Choice = open.choice.parse().map_err(|e: String| anyhow!(e))?;
    let sizes: HashMap<String, u64> = open.sizes.iter().cloned().collect();
    let dir = load::unpack(&open.name, &path)?;
    let d = load::describe(
        &open.name,
        &path,
        dir,
        choice,
        open.wants_event_mode,
        &|_| Ok(sizes.clone()),
    )?;
    drop(sent);
    let fmu = load::open(
        &open.name,
        d.library,
        d.dir,
        &d.md,
        open.logging,
        d.event_mode,
    )?;
    let (directional, fmu_state) = match &fmu {
        Opened::V2(f) => (f.has_directional_derivatives(), false),
        Opened::V3(f) => (f.has_directional_derivatives(), f.has_fmu_state()),
    };
    let reply = Reply::Opened {
        model_identifier: d.md.model_identifier.clone(),
        directional_derivatives: directional,
        fmu_state,
    };
    Ok((fmu, reply))
}

/// A count the master sends before values the worker makes: checked before it is allocated.
fn count(n: u64) -> Result<usize> {
    usize::try_from(n)
        .ok()
        .filter(|&n| n <= MAX_VALUES)
        .ok_or_else(|| anyhow!("a count of {n} values, beyond the limit of {MAX_VALUES}"))
}

fn lengths(vrs: usize, values: usize) -> Result<()> {
    if vrs != values || vrs > MAX_VALUES {
        bail!("{vrs} value references with {values} values");
    }
    Ok(())
}

/// The reply to `call`: its values, or why it failed.
fn answer(fmu: &mut Opened, call: Call) -> Reply {
    let result = match fmu {
        Opened::V2(f) => match common(f.as_mut(), &call) {
            Ok(None) => v2(f.as_mut(), call),
            other => other.map(Option::unwrap_or_default),
        },
        Opened::V3(f) => match common(f.as_mut(), &call) {
            Ok(None) => v3(f.as_mut(), call),
            other => other.map(Option::unwrap_or_default),
        },
    };
    match result {
        Ok(reply) => reply,
        Err(e) => match e.downcast::<Terminated>() {
            Ok(t) => Reply::Terminated {
                instance: t.instance,
                time: t.time,
                how: t.how.to_string(),
            },
            Err(e) => Reply::Failed(format!("{e:#}")),
        },
    }
}

/// The calls both versions answer alike; `None` where `call` is none of them.
fn common<F: ModelExchangeCalls>(f: &mut F, call: &Call) -> Result<Option<Reply>> {
    Ok(Some(match call {
        Call::GetReal { vrs, t } => {
            let mut out = vec![0.0; count(vrs.len() as u64)?];
            f.get_real(vrs, &mut out, *t)?;
            Reply::Reals(out)
        }
        Call::GetInteger { vrs, t } => {
            let mut out = vec![0; count(vrs.len() as u64)?];
            f.get_integer(vrs, &mut out, *t)?;
            Reply::Integers(out)
        }
        Call::GetBoolean { vrs, t } => {
            let mut out = vec![0; count(vrs.len() as u64)?];
            f.get_boolean(vrs, &mut out, *t)?;
            Reply::Booleans(out)
        }
        Call::GetString { vrs, t } => {
            let mut out = vec![String::new(); count(vrs.len() as u64)?];
            f.get_string(vrs, &mut out, *t)?;
            Reply::Strings(out)
        }
        Call::SetReal { vrs, values, t } => {
            lengths(vrs.len(), values.len())?;
            f.set_real(vrs, values, *t)?;
            Reply::Done
        }
        Call::SetInteger { vrs, values, t } => {
            lengths(vrs.len(), values.len())?;
            f.set_integer(vrs, values, *t)?;
            Reply::Done
        }
        Call::SetBoolean { vrs, values, t } => {
            lengths(vrs.len(), values.len())?;
            f.set_boolean(vrs, values, *t)?;
            Reply::Done
        }
        Call::SetString { vrs, values, t } => {
            lengths(vrs.len(), values.len())?;
            f.set_string(vrs, values, *t)?;
            Reply::Done
        }
        Call::Setup {
            tolerance,
            t0,
            stop,
        } => {
            f.setup(*tolerance, *t0, *stop)?;
            Reply::Done
        }
        Call::ConfigurationMode { entering, t0 } => {
            f.configuration_mode(*entering, *t0)?;
            Reply::Done
        }
        Call::EnterInitialization { t0 } => {
            f.enter_initialization(*t0)?;
            Reply::Done
        }
        Call::ExitInitialization { t0 } => {
            f.exit_initialization(*t0)?;
            Reply::Done
        }
        Call::Reset => {
            f.reset()?;
            Reply::Done
        }
        Call::Terminate { t } => {
            f.terminate(*t)?;
            Reply::Done
        }
        Call::Sizes {
            states,
            indicators,
            t,
        } => {
            let (nx, nz) = f.sizes((count(*states)?, count(*indicators)?), *t)?;
            Reply::Sizes(nx as u64, nz as u64)
        }
        Call::SetTime { t } => {
            f.set_time(*t)?;
            Reply::Done
        }
        Call::SetContinuousStates { x, t } => {
            count(x.len() as u64)?;
            f.set_continuous_states(x, *t)?;
            Reply::Done
        }
        Call::GetContinuousStates { n, t } => {
            let mut x = vec![0.0; count(*n)?];
            f.get_continuous_states(&mut x, *t)?;
            Reply::Reals(x)
        }
        Call::GetDerivatives { n, t } => {
            let mut dx = vec![0.0; count(*n)?];
            f.get_derivatives(&mut dx, *t)?;
            Reply::Reals(dx)
        }
        Call::GetEventIndicators { n, t } => {
            let mut z = vec![0.0; count(*n)?];
            f.get_event_indicators(&mut z, *t)?;
            Reply::Reals(z)
        }
        Call::GetNominals { n, t } => {
            let mut x = vec![0.0; count(*n)?];
            f.get_nominals(&mut x, *t)?;
            Reply::Reals(x)
        }
        Call::DirectionalDerivative {
            unknowns,
            knowns,
            seed,
            t,
        } => {
            lengths(knowns.len(), seed.len())?;
            if !f.has_directional_derivatives() {
                bail!("the FMU's binary has no directional derivatives");
            }
            let mut out = vec![0.0; count(unknowns.len() as u64)?];
            f.directional_derivative(unknowns, knowns, seed, &mut out, *t)?;
            Reply::Reals(out)
        }
        Call::EnterEventMode { t } => {
            f.enter_event_mode(*t)?;
            Reply::Done
        }
        Call::UpdateDiscreteStates { t } => {
            let d = f.update_discrete_states(*t)?;
            Reply::DiscreteStates {
                again: d.again,
                terminate: d.terminate,
                nominals_changed: d.nominals_changed,
                next_time_event: d.next_time_event,
            }
        }
        Call::EnterContinuousTimeMode { t } => {
            f.enter_continuous_time_mode(*t)?;
            Reply::Done
        }
        Call::CompletedIntegratorStep { t } => {
            let (enter_event_mode, terminate) = f.completed_integrator_step(*t)?;
            Reply::CompletedStep {
                enter_event_mode,
                terminate,
            }
        }
        _ => return Ok(None),
    }))
}

/// FMI 2.0's own call: the step.
fn v2<F: CoSimulation2Calls>(f: &mut F, call: Call) -> Result<Reply> {
    match call {
        Call::DoStep2 { t, h, then_read } => {
            f.do_step(t, h)?;
            Ok(Reply::Stepped2(read_then(f, &then_read, t + h)))
        }
        other => bail!(
            "internal: {} asked of an FMI 2.0 instance",
            other.function(true)
        ),
    }
}

/// FMI 3.0's own calls: clocks, the step with its flags, Scheduled Execution.
fn v3<F: CoSimulation3Calls + ScheduledCalls>(f: &mut F, call: Call) -> Result<Reply> {
    Ok(match call {
        Call::ActivateClocks { vrs, t } => {
            count(vrs.len() as u64)?;
            f.activate_clocks(&vrs, t)?;
            Reply::Done
        }
        Call::TickingOutputClocks { vrs, t } => {
            let mut active = vec![false; count(vrs.len() as u64)?];
            f.ticking_output_clocks(&vrs, &mut active, t)?;
            Reply::Flags(active)
        }
        Call::ClockInterval { vr, t } => match f.clock_interval(vr, t)? {
            Interval::NotYetKnown => Reply::Interval(0, 0.0),
            Interval::Unchanged(v) => Reply::Interval(1, v),
            Interval::Changed(v) => Reply::Interval(2, v),
        },
        Call::ClockShift { vr, t } => Reply::Time(f.clock_shift(vr, t)?),
        Call::DoStep3 { t, h, then_read } => {
            let report = f.do_step(t, h)?;
            // Read only where the step ended plainly: an event is handled first.
            let then = if report.event_handling_needed || report.early_return || report.terminate {
                None
            } else {
                read_then(f, &then_read, t + h)
            };
            Reply::Stepped(stepped(report, then))
        }
        Call::EnterStepMode { t } => {
            f.enter_step_mode(t)?;
            Reply::Done
        }
        Call::TryStep { t, h } => Reply::Stepped(stepped(f.try_step(t, h)?, None)),
        Call::ActivateModelPartition { clock, t } => {
            Reply::Partition(f.activate_model_partition(clock, t)?)
        }
        other => bail!(
            "internal: {} asked of an FMI 3.0 instance",
            other.function(false)
        ),
    })
}

fn stepped(s: StepReport, then: Option<Vec<f64>>) -> Stepped {
    Stepped {
        event_handling_needed: s.event_handling_needed,
        terminate: s.terminate,
        early_return: s.early_return,
        last_successful_time: s.last_successful_time,
        then,
    }
}

/// The reals a step was asked to read after it; none where there are none or the FMU refuses
/// (the master then asks itself, and gets the FMU's answer to that).
fn read_then<F: FmuCalls>(f: &mut F, vrs: &[u32], t: f64) -> Option<Vec<f64>> {
    if vrs.is_empty() || vrs.len() > MAX_VALUES {
        return None;
    }
    let mut out = vec![0.0; vrs.len()];
    f.get_real(vrs, &mut out, t).ok().map(|()| out)
}

/// The worker's `log` records go to the master, as `Reply::Log` frames ahead of the reply.
struct Forward {
    out: Out,
    level: log::LevelFilter,
}

impl log::Log for Forward {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= self.level
    }

    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let reply = Reply::Log {
            level: record.level() as u8,
            target: record.target().to_string(),
            message: record.args().to_string(),
        };
        // Sent at once: the FMU may crash right after it logged why.
        if let Ok(mut w) = self.out.lock() {
            let _ = write_frame(&mut *w, &reply);
            let _ = w.flush();
        }
    }

    fn flush(&self) {
        if let Ok(mut w) = self.out.lock() {
            let _ = w.flush();
        }
    }
}

fn forward_log(out: Out, level: u8) {
    let level = match level {
        0 => log::LevelFilter::Off,
        1 => log::LevelFilter::Error,
        2 => log::LevelFilter::Warn,
        3 => log::LevelFilter::Info,
        4 => log::LevelFilter::Debug,
        _ => log::LevelFilter::Trace,
    };
    if log::set_boxed_logger(Box::new(Forward { out, level })).is_ok() {
        log::set_max_level(level);
    }
}
