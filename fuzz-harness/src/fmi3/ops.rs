//! What an FMI 3.0 fuzz input decodes to; the argument types are those of the FMI 2.0 harness.

use crate::ops::{Blob, Guid, Point, Real, Refs, Slot, StateRef, Text};
use arbitrary::Arbitrary;

#[derive(Arbitrary, Debug, Clone)]
pub enum Op3 {
    Instantiate {
        slot: Slot,
        model_exchange: bool,
        name: Text,
        token: Guid,
        resources: Option<Text>,
        event_mode_used: bool,
        required: u8,
        log: bool,
        logging_on: bool,
    },
    Free(Slot),
    SetDebugLogging {
        slot: Slot,
        on: bool,
        categories: Option<Vec<Text>>,
        count: u8,
    },
    EnterInitializationMode {
        slot: Slot,
        tolerance: Option<Real>,
        start: Real,
        stop: Option<Real>,
    },
    ExitInitializationMode(Slot),
    EnterEventMode(Slot),
    Terminate(Slot),
    Reset(Slot),
    GetFloat64 {
        slot: Slot,
        refs: Refs,
        count_error: i8,
        null_values: bool,
    },
    SetFloat64 {
        slot: Slot,
        refs: Refs,
        values: Vec<Real>,
        count_error: i8,
    },
    GetInt32 {
        slot: Slot,
        refs: Refs,
        null_values: bool,
    },
    SetInt32 {
        slot: Slot,
        refs: Refs,
        values: Vec<i32>,
    },
    /// A type the models have no variables of: Boolean get, UInt64 set, Clock get.
    OtherType {
        slot: Slot,
        refs: Refs,
        which: u8,
    },
    GetFmuState {
        slot: Slot,
        into: Option<u8>,
        null_pointer: bool,
    },
    SetFmuState(Slot, StateRef),
    FreeFmuState(Slot, StateRef),
    SerializedSize {
        slot: Slot,
        state: StateRef,
        null_size: bool,
    },
    Serialize {
        slot: Slot,
        state: StateRef,
        size_error: i8,
        null_buffer: bool,
    },
    Deserialize {
        slot: Slot,
        blob: Blob,
        into: Option<u8>,
    },
    Derivative {
        slot: Slot,
        adjoint: bool,
        unknowns: Refs,
        knowns: Refs,
        seed: Vec<Real>,
        seed_error: i8,
        sensitivity_error: i8,
    },
    DoStep {
        slot: Slot,
        point: Point,
        h: Real,
        null_flags: bool,
    },
    /// Many steps of one size.
    Run {
        slot: Slot,
        h: Real,
        steps: u8,
    },
    UpdateDiscreteStates {
        slot: Slot,
        null_flags: bool,
    },
    EnterContinuousTimeMode(Slot),
    CompletedIntegratorStep {
        slot: Slot,
        null_flags: bool,
    },
    SetTime(Slot, Point),
    SetContinuousStates {
        slot: Slot,
        values: Vec<Real>,
        count: Option<u8>,
        null_values: bool,
    },
    /// Derivatives, event indicators, states or nominals (`which`), with a count and NULL.
    GetVector {
        slot: Slot,
        which: u8,
        count: Option<u8>,
        null_values: bool,
    },
    /// Explicit Euler steps of Model Exchange: what a solver does.
    Integrate {
        slot: Slot,
        h: Real,
        steps: u8,
    },
    Unsupported(Slot, u8),
    Version,
}

/// The clock's ops, for a model with a sample clock, beside those of every model (`Op3`). A type
/// of its own, marked by a byte in the input: adding variants to `Op3` would renumber them, and
/// the committed corpora of the other targets would decode differently.
#[derive(Arbitrary, Debug, Clone)]
pub enum ClockOp3 {
    /// fmi3SetClock, fmi3GetClock, fmi3GetIntervalDecimal or fmi3GetShiftDecimal (`which`).
    Clock {
        slot: Slot,
        refs: Refs,
        which: u8,
        active: bool,
    },
    /// A whole tick of the sample clock as a Model Exchange master makes it, from Continuous-Time
    /// Mode to the next time: the clocked inputs set, the outputs read, the sample committed.
    Tick {
        slot: Slot,
        h: Real,
        inputs: Vec<Real>,
    },
}
