//! What the master and an FMU's worker process say to each other: one request per call the
//! in-process slave makes on its FMU, one reply each (log lines the FMU writes come before it), in
//! frames of a length and a postcard-encoded message. Everything read is checked: a frame longer
//! than the limit, truncated, or whose message does not decode is an error with a message, and no
//! length a peer claims is allocated before its bytes have arrived.

use serde::{Deserialize, Serialize};
use std::io::{Read, Write};

/// The protocol's version: a master and a worker of different versions refuse each other.
pub const VERSION: u32 = 1;

/// The largest frame either side reads: an FMU archive for a remote host fits, anything larger
/// is refused before it is read.
pub const MAX_FRAME: usize = 1 << 30;

/// The most values one call may carry (the FMI functions' counts are 32-bit at most).
pub const MAX_VALUES: usize = 1 << 24;

/// Where the worker finds the FMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Source {
    /// A file on the worker's own machine.
    Path(String),
    /// The archive's bytes (a worker on another host).
    Archive(Vec<u8>),
}

/// The first request: what to load, as the in-process load would.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Open {
    pub version: u32,
    /// What a remote host asks of the master (`COSIM_TOKEN`); `None` for a local worker.
    pub token: Option<String>,
    pub name: String,
    pub fmu: Source,
    /// The structural parameters' values that size arrays.
    pub sizes: Vec<(String, u64)>,
    /// `any`, `CoSimulation`, `ModelExchange` or `ScheduledExecution`.
    pub choice: String,
    pub wants_event_mode: bool,
    /// Ask the FMU for its info messages too.
    pub logging: bool,
    /// The most verbose log level the master shows (1 error ... 5 trace): the worker forwards
    /// nothing beyond it.
    pub log_level: u8,
}

/// One call of the in-process slave on its FMU, with the simulation time it is made at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Call {
    GetReal {
        vrs: Vec<u32>,
        t: f64,
    },
    GetInteger {
        vrs: Vec<u32>,
        t: f64,
    },
    GetBoolean {
        vrs: Vec<u32>,
        t: f64,
    },
    GetString {
        vrs: Vec<u32>,
        t: f64,
    },
    SetReal {
        vrs: Vec<u32>,
        values: Vec<f64>,
        t: f64,
    },
    SetInteger {
        vrs: Vec<u32>,
        values: Vec<i64>,
        t: f64,
    },
    SetBoolean {
        vrs: Vec<u32>,
        values: Vec<i32>,
        t: f64,
    },
    SetString {
        vrs: Vec<u32>,
        values: Vec<String>,
        t: f64,
    },
    Setup {
        tolerance: Option<f64>,
        t0: f64,
        stop: f64,
    },
    ConfigurationMode {
        entering: bool,
        t0: f64,
    },
    EnterInitialization {
        t0: f64,
    },
    ExitInitialization {
        t0: f64,
    },
    Reset,
    Terminate {
        t: f64,
    },
    Sizes {
        states: u64,
        indicators: u64,
        t: f64,
    },
    SetTime {
        t: f64,
    },
    SetContinuousStates {
        x: Vec<f64>,
        t: f64,
    },
    GetContinuousStates {
        n: u64,
        t: f64,
    },
    GetDerivatives {
        n: u64,
        t: f64,
    },
    GetEventIndicators {
        n: u64,
        t: f64,
    },
    GetNominals {
        n: u64,
        t: f64,
    },
    DirectionalDerivative {
        unknowns: Vec<u32>,
        knowns: Vec<u32>,
        seed: Vec<f64>,
        t: f64,
    },
    EnterEventMode {
        t: f64,
    },
    UpdateDiscreteStates {
        t: f64,
    },
    EnterContinuousTimeMode {
        t: f64,
    },
    CompletedIntegratorStep {
        t: f64,
    },
    ActivateClocks {
        vrs: Vec<u32>,
        t: f64,
    },
    TickingOutputClocks {
        vrs: Vec<u32>,
        t: f64,
    },
    ClockInterval {
        vr: u32,
        t: f64,
    },
    ClockShift {
        vr: u32,
        t: f64,
    },
    /// The step, and then the reals `then_read` (what the master read first after the last
    /// step: answered with the step, it saves a round trip).
    DoStep2 {
        t: f64,
        h: f64,
        then_read: Vec<u32>,
    },
    DoStep3 {
        t: f64,
        h: f64,
        then_read: Vec<u32>,
    },
    EnterStepMode {
        t: f64,
    },
    TryStep {
        t: f64,
        h: f64,
    },
    ActivateModelPartition {
        clock: u32,
        t: f64,
    },
}

impl Call {
    /// The FMI function a call stands for (the first one of a sequence), for fault messages.
    pub fn function(&self, fmi3: bool) -> &'static str {
        let v = |two: &'static str, three: &'static str| if fmi3 { three } else { two };
        match self {
            Call::GetReal { .. } => v("fmi2GetReal", "fmi3GetFloat64"),
            Call::GetInteger { .. } => v("fmi2GetInteger", "fmi3GetInt32"),
            Call::GetBoolean { .. } => v("fmi2GetBoolean", "fmi3GetBoolean"),
            Call::GetString { .. } => v("fmi2GetString", "fmi3GetString"),
            Call::SetReal { .. } => v("fmi2SetReal", "fmi3SetFloat64"),
            Call::SetInteger { .. } => v("fmi2SetInteger", "fmi3SetInt32"),
            Call::SetBoolean { .. } => v("fmi2SetBoolean", "fmi3SetBoolean"),
            Call::SetString { .. } => v("fmi2SetString", "fmi3SetString"),
            Call::Setup { .. } => v("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
            Call::ConfigurationMode { entering: true, .. } => "fmi3EnterConfigurationMode",
            Call::ConfigurationMode { .. } => "fmi3ExitConfigurationMode",
            Call::EnterInitialization { .. } => {
                v("fmi2EnterInitializationMode", "fmi3EnterInitializationMode")
            }
            Call::ExitInitialization { .. } => {
                v("fmi2ExitInitializationMode", "fmi3ExitInitializationMode")
            }
            Call::Reset => v("fmi2Reset", "fmi3Reset"),
            Call::Terminate { .. } => v("fmi2Terminate", "fmi3Terminate"),
            Call::Sizes { .. } => "fmi3GetNumberOfContinuousStates",
            Call::SetTime { .. } => v("fmi2SetTime", "fmi3SetTime"),
            Call::SetContinuousStates { .. } => {
                v("fmi2SetContinuousStates", "fmi3SetContinuousStates")
            }
            Call::GetContinuousStates { .. } => {
                v("fmi2GetContinuousStates", "fmi3GetContinuousStates")
            }
            Call::GetDerivatives { .. } => {
                v("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives")
            }
            Call::GetEventIndicators { .. } => {
                v("fmi2GetEventIndicators", "fmi3GetEventIndicators")
            }
            Call::GetNominals { .. } => v(
                "fmi2GetNominalsOfContinuousStates",
                "fmi3GetNominalsOfContinuousStates",
            ),
            Call::DirectionalDerivative { .. } => v(
                "fmi2GetDirectionalDerivative",
                "fmi3GetDirectionalDerivative",
            ),
            Call::EnterEventMode { .. } => v("fmi2EnterEventMode", "fmi3EnterEventMode"),
            Call::UpdateDiscreteStates { .. } => {
                v("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates")
            }
            Call::EnterContinuousTimeMode { .. } => {
                v("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode")
            }
            Call::CompletedIntegratorStep { .. } => {
                v("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep")
            }
            Call::ActivateClocks { .. } => "fmi3SetClock",
            Call::TickingOutputClocks { .. } => "fmi3GetClock",
            Call::ClockInterval { .. } => "fmi3GetIntervalDecimal",
            Call::ClockShift { .. } => "fmi3GetShiftDecimal",
            Call::DoStep2 { .. } => "fmi2DoStep",
            Call::DoStep3 { .. } => "fmi3DoStep",
            Call::EnterStepMode { .. } => "fmi3EnterStepMode",
            Call::TryStep { .. } => "fmi3GetFMUState",
            Call::ActivateModelPartition { .. } => "fmi3ActivateModelPartition",
        }
    }

    /// The simulation time the call is made at (`None`: a reset, which has none).
    pub fn time(&self) -> Option<f64> {
        match *self {
            Call::Reset => None,
            Call::GetReal { t, .. }
            | Call::GetInteger { t, .. }
            | Call::GetBoolean { t, .. }
            | Call::GetString { t, .. }
            | Call::SetReal { t, .. }
            | Call::SetInteger { t, .. }
            | Call::SetBoolean { t, .. }
            | Call::SetString { t, .. }
            | Call::Terminate { t }
            | Call::Sizes { t, .. }
            | Call::SetTime { t }
            | Call::SetContinuousStates { t, .. }
            | Call::GetContinuousStates { t, .. }
            | Call::GetDerivatives { t, .. }
            | Call::GetEventIndicators { t, .. }
            | Call::GetNominals { t, .. }
            | Call::DirectionalDerivative { t, .. }
            | Call::EnterEventMode { t }
            | Call::UpdateDiscreteStates { t }
            | Call::EnterContinuousTimeMode { t }
            | Call::CompletedIntegratorStep { t }
            | Call::ActivateClocks { t, .. }
            | Call::TickingOutputClocks { t, .. }
            | Call::ClockInterval { t, .. }
            | Call::ClockShift { t, .. }
            | Call::DoStep2 { t, .. }
            | Call::DoStep3 { t, .. }
            | Call::EnterStepMode { t }
            | Call::TryStep { t, .. }
            | Call::ActivateModelPartition { t, .. } => Some(t),
            Call::Setup { t0, .. }
            | Call::ConfigurationMode { t0, .. }
            | Call::EnterInitialization { t0 }
            | Call::ExitInitialization { t0 } => Some(t0),
        }
    }
}

/// The master's messages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Request {
    Open(Box<Open>),
    Call(Call),
    /// Free the instance and exit.
    Close,
}

/// What `fmi3DoStep` reported, its status checked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stepped {
    pub event_handling_needed: bool,
    pub terminate: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
    /// The reals the step's `then_read` asked for (none where they could not be read).
    pub then: Option<Vec<f64>>,
}

/// A worker's messages.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum Reply {
    /// Loaded and instantiated: what the master's slave needs to know of the FMU.
    Opened {
        model_identifier: String,
        directional_derivatives: bool,
        fmu_state: bool,
    },
    #[default]
    Done,
    Reals(Vec<f64>),
    /// An FMI 2.0 step done, and the reals it was asked to read then (none where they could
    /// not be read).
    Stepped2(Option<Vec<f64>>),
    Integers(Vec<i64>),
    Booleans(Vec<i32>),
    Strings(Vec<String>),
    Flags(Vec<bool>),
    Sizes(u64, u64),
    DiscreteStates {
        again: bool,
        terminate: bool,
        nominals_changed: bool,
        next_time_event: Option<f64>,
    },
    CompletedStep {
        enter_event_mode: bool,
        terminate: bool,
    },
    /// A clock's interval: 0 not yet known, 1 unchanged, 2 changed.
    Interval(u8, f64),
    Time(f64),
    Stepped(Stepped),
    Partition(bool),
    /// The call failed: its message names the instance, the model, the call and the time.
    Failed(String),
    /// The FMU ended the simulation.
    Terminated {
        instance: String,
        time: f64,
        how: String,
    },
    /// A line the FMU (or the worker) logged, before the reply of the call it came from: its level
    /// (1 error ... 5 trace), target (the instance's name for the FMU's own lines) and text.
    Log {
        level: u8,
        target: String,
        message: String,
    },
}

/// An error of the channel itself: the peer is gone, or what it sent is not a message.
#[derive(Debug, Clone, PartialEq)]
pub enum ChannelError {
    /// The peer closed the channel (no bytes of a next frame).
    Closed,
    /// A frame that did not arrive whole, is too long, or does not decode.
    Malformed(String),
    /// No frame came within the time a call may take.
    TimedOut,
    /// Reading or writing failed.
    Io(String),
}

pub fn io_error(e: std::io::Error) -> ChannelError {
    if e.kind() == std::io::ErrorKind::TimedOut {
        ChannelError::TimedOut
    } else {
        ChannelError::Io(e.to_string())
    }
}

impl std::fmt::Display for ChannelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChannelError::Closed => write!(f, "the channel was closed"),
            ChannelError::Malformed(why) => write!(f, "a malformed message: {why}"),
            ChannelError::TimedOut => write!(f, "no answer in time"),
            ChannelError::Io(why) => write!(f, "{why}"),
        }
    }
}

/// `message` as one frame: its length, then its bytes.
pub fn encode_frame<T: Serialize>(message: &T) -> Result<Vec<u8>, ChannelError> {
    let mut frame = postcard::to_extend(message, vec![0u8; 4])
        .map_err(|e| ChannelError::Malformed(e.to_string()))?;
    let length = frame.len() - 4;
    if length > MAX_FRAME {
        return Err(ChannelError::Malformed(format!(
            "a message of {length} bytes is longer than {MAX_FRAME}"
        )));
    }
    frame[..4].copy_from_slice(&(length as u32).to_le_bytes());
    Ok(frame)
}

/// `message` as one frame, written.
pub fn write_frame<T: Serialize>(out: &mut impl Write, message: &T) -> Result<(), ChannelError> {
    out.write_all(&encode_frame(message)?).map_err(io_error)
}

/// The next frame's bytes. Its length is checked against the limit, and the bytes are read as
/// they come (a peer claiming a long frame it does not send gets no allocation of that length).
pub fn read_frame(input: &mut impl Read) -> Result<Vec<u8>, ChannelError> {
    let mut length = [0u8; 4];
    let mut got = 0;
    while got < 4 {
        match input.read(&mut length[got..]) {
            Ok(0) if got == 0 => return Err(ChannelError::Closed),
            Ok(0) => return Err(ChannelError::Malformed("a truncated frame length".into())),
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(io_error(e)),
        }
    }
    let length = u32::from_le_bytes(length) as usize;
    if length > MAX_FRAME {
        return Err(ChannelError::Malformed(format!(
            "a frame of {length} bytes is longer than {MAX_FRAME}"
        )));
    }
    let mut bytes = Vec::with_capacity(length.min(1 << 16));
    input
        .take(length as u64)
        .read_to_end(&mut bytes)
        .map_err(io_error)?;
    if bytes.len() != length {
        return Err(ChannelError::Malformed(format!(
            "a frame of {length} bytes ended after {}",
            bytes.len()
        )));
    }
    Ok(bytes)
}

/// A message from a frame's bytes; nothing may follow it.
pub fn decode<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, ChannelError> {
    let (message, rest) = postcard::take_from_bytes::<T>(bytes)
        .map_err(|e| ChannelError::Malformed(format!("{e}")))?;
    if !rest.is_empty() {
        return Err(ChannelError::Malformed(format!(
            "{} bytes after the message",
            rest.len()
        )));
    }
    Ok(message)
}

#[cfg(test)]
mod tests;
