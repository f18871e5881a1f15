//! What a fuzz input decodes to: a sequence of FMI calls with arbitrary arguments. The argument
//! types lean towards values that reach deep states (plausible step sizes, the right GUID, known
//! value references) while still producing NaN, infinities, huge counts and NULL pointers.

use arbitrary::Arbitrary;

/// One of the two instances the harness juggles; an empty slot is passed as a NULL component.
#[derive(Arbitrary, Debug, Clone, Copy)]
pub struct Slot(pub u8);

#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Real {
    Raw(f64),
    /// k milliseconds: step sizes and times a master would use.
    Millis(u16),
    /// Small multiples of 1/4, for parameters and inputs.
    Quarter(i8),
    Zero,
    NegZero,
    NaN,
    Inf,
    NegInf,
    Max,
    Tiny,
    Huge,
}

impl Real {
    pub fn value(self) -> f64 {
        match self {
            Real::Raw(v) => v,
            Real::Millis(k) => f64::from(k) * 1e-3,
            Real::Quarter(k) => f64::from(k) * 0.25,
            Real::Zero => 0.0,
            Real::NegZero => -0.0,
            Real::NaN => f64::NAN,
            Real::Inf => f64::INFINITY,
            Real::NegInf => f64::NEG_INFINITY,
            Real::Max => f64::MAX,
            Real::Tiny => 5e-324,
            Real::Huge => 1e300,
        }
    }
}

#[derive(Arbitrary, Debug, Clone)]
pub enum Text {
    Some(String),
    Null,
}

#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Kind {
    CoSimulation,
    ModelExchange,
    Other(i32),
}

#[derive(Arbitrary, Debug, Clone)]
pub enum Guid {
    Right,
    Wrong(String),
    Null,
}

#[derive(Arbitrary, Debug, Clone)]
pub enum Resources {
    Null,
    /// A `file:` URI of a directory that exists.
    Existing,
    Text(String),
}

#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Callbacks {
    Logger,
    NoLogger,
    Null,
}

/// The `vr` array: indices into the model's variable list, raw numbers, or NULL with a count.
#[derive(Arbitrary, Debug, Clone)]
pub enum Refs {
    Known(Vec<u8>),
    Raw(Vec<u32>),
    Null(u8),
}

/// Which FMU state pointer to pass.
#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum StateRef {
    /// One of this instance's states.
    Own(u8),
    /// One of the other instance's states.
    Other(u8),
    /// A state this harness freed before: must be refused without being read.
    Freed(u8),
    Null,
}

#[derive(Arbitrary, Debug, Clone)]
pub enum Blob {
    /// A blob serialized earlier, with bytes flipped and possibly cut short.
    Saved {
        index: u8,
        flips: Vec<(u16, u8)>,
        cut: Option<u16>,
    },
    Raw(Vec<u8>),
    /// A NULL pointer with a non-zero size.
    Null(u16),
}

#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Point {
    /// The instance's current time plus an offset.
    Current(Real),
    Absolute(Real),
}

#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum StatusFn {
    Status,
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Arbitrary, Debug, Clone)]
pub enum Op {
    Instantiate {
        slot: Slot,
        name: Text,
        kind: Kind,
        guid: Guid,
        resources: Resources,
        callbacks: Callbacks,
        visible: bool,
        logging_on: bool,
    },
    Free(Slot),
    SetDebugLogging {
        slot: Slot,
        on: bool,
        categories: Option<Vec<Text>>,
        count: u8,
    },
    SetupExperiment {
        slot: Slot,
        tolerance: Option<Real>,
        start: Real,
        stop: Option<Real>,
    },
    EnterInitializationMode(Slot),
    ExitInitializationMode(Slot),
    Terminate(Slot),
    Reset(Slot),
    GetReal {
        slot: Slot,
        refs: Refs,
        null_values: bool,
    },
    GetInteger {
        slot: Slot,
        refs: Refs,
        null_values: bool,
    },
    GetBoolean(Slot, Refs),
    GetString(Slot, Refs),
    SetReal {
        slot: Slot,
        refs: Refs,
        values: Vec<Real>,
        null_values: bool,
    },
    SetInteger {
        slot: Slot,
        refs: Refs,
        values: Vec<i32>,
    },
    SetBoolean(Slot, Refs, Vec<i32>),
    SetString(Slot, Refs, Vec<Text>),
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
    Unsupported(Slot, u8),
    DoStep {
        slot: Slot,
        point: Point,
        h: Real,
        no_set_prior: bool,
    },
    /// Many steps of one size: reaches long simulated times quickly.
    Run {
        slot: Slot,
        h: Real,
        steps: u8,
    },
    GetStatus {
        slot: Slot,
        function: StatusFn,
        kind: i8,
        null_value: bool,
    },
    Versions,
}
