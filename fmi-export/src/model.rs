//! The interface between the generic FMI 2.0 runtime and one model.

use crate::codec::{DecodeError, Decoder, Encoder};
use crate::{Layout, Values, Variable};
use std::sync::OnceLock;

/// Static facts of one FMU: written once in the model crate as a `static`.
pub struct ModelInfo {
    pub model_identifier: &'static str,
    pub model_name: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub variables: &'static [Variable],
    pub default_step: f64,
    pub default_stop: f64,
    /// Model Exchange as well as Co-Simulation: the model implements the continuous-time hooks of
    /// [`Model`] and the variable table holds the state derivatives.
    pub model_exchange: bool,
    pub event_indicators: usize,
    /// The model implements [`Model::jacobian`].
    pub directional_derivatives: bool,
    /// FMI 3.0: the samples are taken at the ticks of this input clock (Model Exchange only).
    pub sample_clock: Option<SampleClock>,
    /// The model reads files from the FMU's resources folder: only then is a resource location
    /// the importer passes checked, and a bad one warned of (every importer passes one, and a
    /// model that reads none would warn at every instantiation for nothing).
    pub reads_resources: bool,
    /// Cached without a heap allocation: a library's statics are never dropped, and what they
    /// point to would be lost at every `dlclose`.
    guid: OnceLock<GuidText>,
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`
pub const GUID_LEN: usize = 38;
struct GuidText([u8; GUID_LEN]);

impl ModelInfo {
    pub const fn new(
        model_identifier: &'static str,
        description: &'static str,
        variables: &'static [Variable],
        default_stop: f64,
        default_step: f64,
    ) -> ModelInfo {
        ModelInfo {
            model_identifier,
            model_name: model_identifier,
            description,
            version: env!("CARGO_PKG_VERSION"),
            variables,
            default_step,
            default_stop,
            model_exchange: false,
            event_indicators: 0,
            directional_derivatives: false,
            sample_clock: None,
            reads_resources: false,
            guid: OnceLock::new(),
        }
    }

    /// Offer Model Exchange too, with this many event indicators.
    pub const fn with_model_exchange(mut self, event_indicators: usize) -> ModelInfo {
        self.model_exchange = true;
        self.event_indicators = event_indicators;
        self
    }

    pub const fn with_directional_derivatives(mut self) -> ModelInfo {
        self.directional_derivatives = true;
        self
    }

    /// The model reads files from its resources folder ([`Instance::resource_dir`](crate::Instance::resource_dir)).
    pub const fn with_resources(mut self) -> ModelInfo {
        self.reads_resources = true;
        self
    }

    /// A sampled-data model (one sample per [`Model::do_step`]) whose samples are taken at the
    /// ticks of an input clock: an FMI 3.0 Model Exchange FMU without continuous states, whose
    /// inputs and outputs are clocked. Clocked variables can be accessed only while their clock
    /// ticks (FMI 3.0 chapter 2.2.9), so such an FMU cannot serve Co-Simulation without Event
    /// Mode, nor FMI 2.0: it is a second FMU beside the model's Co-Simulation one.
    pub const fn with_sample_clock(mut self, clock: SampleClock) -> ModelInfo {
        self.model_exchange = true;
        self.sample_clock = Some(clock);
        self
    }

    /// The checked value-reference layout (each instance keeps its own); an inconsistent table is
    /// a programming error that the model's own tests catch, and `fmi2Instantiate` reports
    /// instead of panicking.
    pub fn layout(&'static self) -> Result<Layout, String> {
        let layout = Layout::new(self.variables)?;
        if let Some(clock) = &self.sample_clock {
            clock.interval_reference(self)?;
        }
        Ok(layout)
    }

    /// The GUID is a hash of everything else the model description says, so it changes exactly
    /// when the interface does, and the XML and the binary agree by construction.
    pub fn guid(&'static self) -> &'static str {
        let text = self.guid.get_or_init(|| {
            let mut bytes = [0; GUID_LEN];
            bytes.copy_from_slice(crate::fmi2::xml::guid_of(self).as_bytes());
            GuidText(bytes)
        });
        std::str::from_utf8(&text.0).expect("the GUID is ASCII")
    }

    pub fn variable(&'static self, name: &str) -> Option<&'static Variable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

/// A time-based, periodic input clock whose interval is a fixed Real parameter of the model
/// (`intervalVariability="fixed"`, no `intervalDecimal`: the importer asks for it in
/// Initialization Mode). The first tick is at the start time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleClock {
    pub name: &'static str,
    pub description: &'static str,
    /// The name of the Real parameter holding the interval.
    pub interval: &'static str,
}

impl SampleClock {
    /// The Real value reference of the interval parameter, or why the table has none.
    pub fn interval_reference(&self, info: &'static ModelInfo) -> Result<u32, String> {
        match info.variable(self.interval) {
            Some(v)
                if v.value_type() == crate::Type::Real
                    && v.causality == crate::Causality::Parameter
                    && v.variability == crate::Variability::Fixed =>
            {
                Ok(v.value_reference)
            }
            _ => Err(format!(
                "the interval of clock `{}` must be a fixed Real parameter `{}`",
                self.name, self.interval
            )),
        }
    }

    /// Inputs and outputs tick with the clock; parameters and locals do not.
    pub fn clocks(&self, v: &crate::Variable) -> bool {
        matches!(
            v.causality,
            crate::Causality::Input | crate::Causality::Output
        )
    }
}

/// Messages a model hands back to the runtime, which forwards them to the importer's logger.
#[derive(Default)]
pub struct Notes {
    pub warnings: Vec<String>,
}

impl Notes {
    pub fn warn(&mut self, message: impl Into<String>) {
        self.warnings.push(message.into());
    }
}

/// What an event update tells the importer (`fmi2EventInfo` without the iteration flag: the
/// runtime asks again until nothing changes).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EventUpdate {
    pub states_changed: bool,
    pub terminate: bool,
    pub next_time_event: Option<f64>,
}

/// One FMU's behaviour. Implementations are plain safe Rust; the runtime owns the C boundary.
pub trait Model: Clone + Sized + 'static {
    fn info() -> &'static ModelInfo;

    /// Check one parameter value at `fmi2SetReal` time (range, sign); `values` holds the other
    /// current values. Inputs are only checked to be finite: they change at every step.
    fn check_real(_vr: u32, _value: f64, _values: &Values) -> Result<(), String> {
        Ok(())
    }

    /// Check one parameter value at `fmi2SetInteger` time.
    fn check_integer(_vr: u32, _value: i32, _values: &Values) -> Result<(), String> {
        Ok(())
    }

    /// Build the internal state from the parameters (validating those that depend on each other)
    /// and set the initial outputs. Called in initialization mode; may be called repeatedly.
    fn initialize(values: &mut Values, start_time: f64, notes: &mut Notes) -> Result<Self, String>;

    /// Compute the outputs that depend on inputs (direct feedthrough) at the current time. Must be
    /// idempotent: repeated calls with unchanged inputs give the same outputs.
    fn compute_outputs(&mut self, _values: &mut Values, _time: f64) -> Result<(), String> {
        Ok(())
    }

    /// Advance from `time` (the instance's time, at which the outputs were computed) by `h`, inputs
    /// held constant, and update the outputs.
    fn do_step(&mut self, values: &mut Values, time: f64, h: f64) -> Result<(), String>;

    // Model Exchange: only called when `ModelInfo::model_exchange` is set. The continuous state
    // vector is ordered as the derivatives are in the variable table.

    /// The continuous state vector.
    fn continuous_states(&self, _out: &mut [f64]) {}

    /// Take a new continuous state vector (finite, checked) and update the outputs it determines.
    fn set_continuous_states(&mut self, _values: &mut Values, _x: &[f64]) {}

    /// `dx/dt` at the current states, inputs and `time`.
    fn derivatives(&self, _values: &Values, _time: f64, _out: &mut [f64]) -> Result<(), String> {
        Err("no continuous states".into())
    }

    fn event_indicators(&self, _values: &Values, _time: f64, _out: &mut [f64]) {}

    /// The event iteration of `fmi2NewDiscreteStates`: the discrete state after an event.
    fn event_update(&mut self, _values: &mut Values, _time: f64) -> Result<EventUpdate, String> {
        Ok(EventUpdate::default())
    }

    /// Partial derivatives `d unknown / d known` for `fmi2GetDirectionalDerivative`, row-major
    /// (`out[i * knowns.len() + j]`); only called when `ModelInfo::directional_derivatives` is
    /// set, with unknowns among the outputs and derivatives, knowns among the inputs and states.
    fn jacobian(
        &self,
        _values: &Values,
        _unknowns: &[u32],
        _knowns: &[u32],
        _out: &mut [f64],
    ) -> Result<(), String> {
        Err("no directional derivatives".into())
    }

    /// Internal state beyond the variable values, as plain data.
    fn encode(&self, out: &mut Encoder);
    /// Read what `encode` wrote; `values` are the restored variable values (parameters included).
    fn decode(input: &mut Decoder, values: &Values) -> Result<Self, DecodeError>;
}
