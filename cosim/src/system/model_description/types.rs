//! The model description as the engine reads it, whatever the FMI version: variables with their
//! bus class, causality and variability, the interfaces and their capabilities, the model
//! structure, units, FMI 3.0 types, array elements and clocks; and the questions the engine asks
//! of it. Reading it from XML is `fmi2.rs` and `fmi3.rs`.

use super::super::units::Unit;
use anyhow::{Result, bail};

/// The type of a ScalarVariable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    /// As FMI 2.0 writes it.
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }

    /// From the element name (`Real`, `Integer`, ...).
    pub fn parse(tag: &str) -> Option<VarType> {
        Some(match tag {
            "Real" => VarType::Real,
            "Integer" => VarType::Integer,
            "Boolean" => VarType::Boolean,
            "String" => VarType::String,
            "Enumeration" => VarType::Enumeration,
            _ => return None,
        })
    }
}

/// A ScalarVariable's causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
    /// FMI 3.0: set in Configuration Mode only; it may size arrays (`<Dimension valueReference>`).
    StructuralParameter,
}

impl Causality {
    /// As FMI 2.0 writes it.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
            Causality::StructuralParameter => "structuralParameter",
        }
    }
}

/// A ScalarVariable's variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    /// As FMI 2.0 writes it.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// One ScalarVariable.
#[derive(Debug, Clone)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub var_type: VarType,
    pub causality: Causality,
    /// How cosim reads the variable's variability (FMI 2.0's default `continuous` on an Integer is
    /// read as discrete).
    pub variability: Variability,
    /// The variability the standard gives the description as written (its default where the
    /// attribute is absent): what the rules check.
    pub stated_variability: Variability,
    pub initial: Option<String>,
    /// The start attribute as written.
    pub start: Option<String>,
    pub unit: Option<String>,
    pub declared_type: Option<String>,
    pub description: Option<String>,
    /// Real `derivative` attribute: the 0-based index of the state this is the derivative of.
    pub derivative: Option<usize>,
    /// Real `nominal` attribute.
    pub nominal: Option<f64>,
    /// FMI 3.0: the exact type (the bus class above is the one its values travel in).
    pub fmi3_type: Option<Fmi3Type>,
    /// FMI 3.0: the value references of the clocks whose ticks it is set or read at (none: any time).
    pub clocks: Vec<u32>,
}

/// The FMI version a model description speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FmiVersion {
    #[default]
    V2,
    V3,
}

impl FmiVersion {
    pub fn name(self) -> &'static str {
        match self {
            FmiVersion::V2 => "FMI 2.0",
            FmiVersion::V3 => "FMI 3.0",
        }
    }
}

/// An enumeration type of TypeDefinitions.
#[derive(Debug, Clone)]
pub struct EnumerationType {
    pub name: String,
    pub items: Vec<(String, i64)>,
}

/// The CoSimulation element's capability flags that change how the master must drive the FMU.
#[derive(Debug, Clone, Default)]
pub struct Capabilities {
    pub can_handle_variable_step: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub needs_execution_tool: bool,
    pub can_get_and_set_state: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    /// FMI 3.0 Co-Simulation: the FMU's own fixed step, which FMPy samples at by default.
    pub fixed_internal_step_size: Option<f64>,
    /// FMI 3.0 Co-Simulation: can be run with Event Mode (the importer handles its events).
    pub has_event_mode: bool,
    /// `providesDirectionalDerivative` (FMI 2.0), `providesDirectionalDerivatives` (FMI 3.0).
    pub provides_directional_derivatives: bool,
}

/// The interface an instance is driven through (FMI 3.0 adds Scheduled Execution).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
    ScheduledExecution,
}

impl Interface {
    /// As the standard writes it.
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "CoSimulation",
            Interface::ModelExchange => "ModelExchange",
            Interface::ScheduledExecution => "ScheduledExecution",
        }
    }
}

/// One of the `<CoSimulation>` / `<ModelExchange>` elements.
#[derive(Debug, Clone)]
pub struct InterfaceInfo {
    pub model_identifier: String,
    pub capabilities: Capabilities,
}

/// What cosim reads of an FMI 2.0 modelDescription.xml, narrowed to one interface.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub fmi_version: FmiVersion,
    pub model_name: String,
    pub model_identifier: String,
    pub guid: String,
    pub generation_tool: String,
    pub description: String,
    /// The interface the fields `model_identifier` and `capabilities` describe (see `select`).
    pub interface: Interface,
    pub co_simulation: Option<InterfaceInfo>,
    pub model_exchange: Option<InterfaceInfo>,
    /// FMI 3.0 only.
    pub scheduled_execution: Option<InterfaceInfo>,
    pub capabilities: Capabilities,
    pub number_of_event_indicators: usize,
    /// Model Exchange: (state, derivative) variable indices in the order of the state vector.
    pub states: Vec<(usize, usize)>,
    /// Per entry of `states`: the variables its derivative depends on (ModelStructure's
    /// `dependencies`, states and inputs); `None` where not stated (every one). The implicit
    /// solver's Jacobian is evaluated by these columns.
    pub state_dependencies: Vec<Option<Vec<usize>>>,
    pub variables: Vec<ScalarVariable>,
    pub enumerations: Vec<EnumerationType>,
    pub units: Vec<Unit>,
    /// (output variable index, the input variable indices it depends on).
    pub outputs: Vec<(usize, Vec<usize>)>,
    pub default_experiment: DefaultExperiment,
    /// The standard's rules the description breaks whose meaning is clear (warnings; `--strict`:
    /// errors).
    pub violations: Vec<Violation>,
    /// FMI 3.0 variables cosim reads but does not exchange yet: (name, what it is). Naming one
    /// (connection, `--set`, `--record`) is refused with this reason; loading warns once.
    pub not_exchanged: Vec<(String, String)>,
    /// FMI 3.0 clocks (not values on the bus: cosim activates the time-based input ones).
    pub clocks: Vec<Clock>,
    /// FMI 3.0 array elements (variables of their own, named `name[i,j]`).
    pub array_elements: Vec<ArrayElement>,
    /// FMI 3.0: the structural parameters that size arrays, with the size they were read at (the
    /// value the model description was read for (`parse_sized`), else their start value; none:
    /// the arrays it sizes are not exchanged).
    pub array_sizes: Vec<(String, Option<u64>)>,
}

/// `<DefaultExperiment>`: what the exporter suggests, each attribute where given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DefaultExperiment {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub tolerance: Option<f64>,
}

/// The type elements of FMI 3.0's ModelVariables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fmi3Type {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Enumeration,
    Clock,
}

impl Fmi3Type {
    const ALL: [Fmi3Type; 15] = [
        Fmi3Type::Float32,
        Fmi3Type::Float64,
        Fmi3Type::Int8,
        Fmi3Type::UInt8,
        Fmi3Type::Int16,
        Fmi3Type::UInt16,
        Fmi3Type::Int32,
        Fmi3Type::UInt32,
        Fmi3Type::Int64,
        Fmi3Type::UInt64,
        Fmi3Type::Boolean,
        Fmi3Type::String,
        Fmi3Type::Binary,
        Fmi3Type::Enumeration,
        Fmi3Type::Clock,
    ];

    /// As FMI 3.0 writes it.
    pub fn name(self) -> &'static str {
        match self {
            Fmi3Type::Float32 => "Float32",
            Fmi3Type::Float64 => "Float64",
            Fmi3Type::Int8 => "Int8",
            Fmi3Type::UInt8 => "UInt8",
            Fmi3Type::Int16 => "Int16",
            Fmi3Type::UInt16 => "UInt16",
            Fmi3Type::Int32 => "Int32",
            Fmi3Type::UInt32 => "UInt32",
            Fmi3Type::Int64 => "Int64",
            Fmi3Type::UInt64 => "UInt64",
            Fmi3Type::Boolean => "Boolean",
            Fmi3Type::String => "String",
            Fmi3Type::Binary => "Binary",
            Fmi3Type::Enumeration => "Enumeration",
            Fmi3Type::Clock => "Clock",
        }
    }

    pub fn parse(tag: &str) -> Option<Fmi3Type> {
        Fmi3Type::ALL.into_iter().find(|t| t.name() == tag)
    }

    /// The values an integer type holds on cosim's bus (its Integer class is 64-bit signed, so a
    /// UInt64 only up to 2^63 - 1); `None` for the other types.
    pub fn integer_range(self) -> Option<(i128, i128)> {
        Some(match self {
            Fmi3Type::Int8 => (i8::MIN.into(), i8::MAX.into()),
            Fmi3Type::UInt8 => (0, u8::MAX.into()),
            Fmi3Type::Int16 => (i16::MIN.into(), i16::MAX.into()),
            Fmi3Type::UInt16 => (0, u16::MAX.into()),
            Fmi3Type::Int32 => (i32::MIN.into(), i32::MAX.into()),
            Fmi3Type::UInt32 => (0, u32::MAX.into()),
            Fmi3Type::Int64 => (i64::MIN.into(), i64::MAX.into()),
            Fmi3Type::UInt64 => (0, i64::MAX.into()),
            _ => return None,
        })
    }

    /// The bus class whose values hold this type's losslessly, where cosim exchanges it.
    pub fn class(self) -> Option<VarType> {
        Some(match self {
            Fmi3Type::Float32 | Fmi3Type::Float64 => VarType::Real,
            Fmi3Type::Int8
            | Fmi3Type::UInt8
            | Fmi3Type::Int16
            | Fmi3Type::UInt16
            | Fmi3Type::Int32
            | Fmi3Type::UInt32
            | Fmi3Type::Int64
            | Fmi3Type::UInt64 => VarType::Integer,
            Fmi3Type::Enumeration => VarType::Enumeration,
            Fmi3Type::Boolean => VarType::Boolean,
            // Binary travels as its bytes in hexadecimal (so it is written to CSV as hex).
            Fmi3Type::String | Fmi3Type::Binary => VarType::String,
            Fmi3Type::Clock => return None,
        })
    }

    pub(super) fn is_float(self) -> bool {
        matches!(self, Fmi3Type::Float32 | Fmi3Type::Float64)
    }
}

/// One element of an FMI 3.0 array variable, exchanged as a scalar of its own (`name[i,j]`) under
/// a value reference cosim gives it; the FMU is called with the array's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArrayElement {
    pub value_reference: u32,
    pub array: u32,
    /// Row-major position in the array, and the array's number of elements.
    pub index: usize,
    pub len: usize,
}

/// When an FMI 3.0 clock ticks (its `intervalVariability`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockTiming {
    /// Periodic with an interval and shift the description states.
    Constant { interval: f64, shift: f64 },
    /// Periodic; interval and shift asked of the FMU in Initialization Mode.
    Fixed,
    /// Periodic; the interval may change at an event (asked again after each).
    Tunable,
    /// Aperiodic; the interval asked again after each event.
    Changing,
    /// The FMU announces the time to the next tick at an event.
    Countdown,
    /// Ticks when something triggers it (another FMU's output clock; the FMU itself for outputs).
    Triggered,
}

impl ClockTiming {
    pub fn describe(self) -> String {
        match self {
            ClockTiming::Constant { interval, shift } => {
                format!("periodic, interval {interval} s, shift {shift} s")
            }
            ClockTiming::Fixed => "periodic, interval fixed by the FMU".into(),
            ClockTiming::Tunable => "periodic, interval tunable".into(),
            ClockTiming::Changing => "interval changing at events".into(),
            ClockTiming::Countdown => "countdown".into(),
            ClockTiming::Triggered => "triggered".into(),
        }
    }

    /// Ticks at times the master can know (an input clock of this kind is activated by cosim).
    pub fn is_time_based(self) -> bool {
        !matches!(self, ClockTiming::Triggered)
    }
}

/// One `<Clock>` variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Clock {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub timing: ClockTiming,
    /// Scheduled Execution: the order partitions run in at one time (lower first).
    pub priority: Option<u32>,
}

impl ModelDescription {
    /// Drive the FMU through `interface`: its model identifier (the binary's name) and flags.
    pub fn select(&mut self, interface: Interface) -> Result<()> {
        let info = match interface {
            Interface::CoSimulation => &self.co_simulation,
            Interface::ModelExchange => &self.model_exchange,
            Interface::ScheduledExecution => &self.scheduled_execution,
        };
        let Some(info) = info.clone() else {
            bail!(
                "{} has no <{}> element: it offers {} only",
                self.model_identifier,
                interface.name(),
                self.interface.name()
            );
        };
        self.interface = interface;
        self.model_identifier = info.model_identifier;
        self.capabilities = info.capabilities;
        Ok(())
    }

    /// The clocked variables set aside as not exchanged, with `why` (an interface that cannot
    /// activate clocks: FMI 3.0 Co-Simulation of an FMU without Event Mode); indices re-counted.
    pub fn set_clocked_aside(&mut self, why: &str) {
        if self.variables.iter().all(|v| v.clocks.is_empty()) {
            return;
        }
        let mut new_index = Vec::with_capacity(self.variables.len());
        let mut kept = Vec::new();
        for v in std::mem::take(&mut self.variables) {
            if v.clocks.is_empty() {
                new_index.push(Some(kept.len()));
                kept.push(v);
            } else {
                new_index.push(None);
                self.not_exchanged
                    .push((v.name.clone(), format!("clocked; {why}")));
            }
        }
        for v in &mut kept {
            v.derivative = v.derivative.and_then(|d| new_index[d]);
        }
        self.variables = kept;
        self.outputs = std::mem::take(&mut self.outputs)
            .into_iter()
            .filter_map(|(o, deps)| {
                let deps = deps.into_iter().filter_map(|d| new_index[d]).collect();
                Some((new_index[o]?, deps))
            })
            .collect();
        let (states, dependencies) = std::mem::take(&mut self.states)
            .into_iter()
            .zip(std::mem::take(&mut self.state_dependencies))
            .filter_map(|((x, dx), deps)| {
                let deps = deps.map(|d| d.into_iter().filter_map(|i| new_index[i]).collect());
                Some(((new_index[x]?, new_index[dx]?), deps))
            })
            .unzip();
        self.states = states;
        self.state_dependencies = dependencies;
    }

    /// The index of the variable named `name` in `variables`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Does any output depend directly on the input with this index?
    pub fn has_feedthrough_from(&self, input: usize) -> bool {
        self.outputs.iter().any(|(_, deps)| deps.contains(&input))
    }

    /// The inputs output `output` (a variable index) depends on; none when it is not an output.
    pub fn dependencies_of(&self, output: usize) -> &[usize] {
        self.outputs
            .iter()
            .find(|(o, _)| *o == output)
            .map_or(&[], |(_, d)| d.as_slice())
    }

    /// Why `instance.name` cannot be used: a variable cosim reads but does not exchange (with the
    /// reason), or no variable at all (with the ones there are).
    pub fn unknown_variable(&self, instance: &str, name: &str) -> anyhow::Error {
        if let Some(c) = self.clocks.iter().find(|c| c.name == name) {
            return anyhow::anyhow!(
                "`{instance}.{name}` ({}) is a clock ({}), not a value: cosim activates input clocks at their ticks",
                self.model_identifier,
                c.timing.describe()
            );
        }
        if let Some((_, why)) = self.not_exchanged.iter().find(|(n, _)| n == name) {
            return anyhow::anyhow!(
                "`{instance}.{name}` ({}) is {why}: it cannot be connected, set or recorded",
                self.model_identifier
            );
        }
        if let Some((array, _)) = name.split_once('[') {
            let elements: Vec<&str> = self
                .variables
                .iter()
                .map(|v| v.name.as_str())
                .filter(|n| n.strip_prefix(array).is_some_and(|r| r.starts_with('[')))
                .collect();
            if !elements.is_empty() {
                let sizes: Vec<String> = self
                    .array_sizes
                    .iter()
                    .filter_map(|(n, v)| Some(format!("{n} = {}", (*v)?)))
                    .collect();
                let sized = if sizes.is_empty() {
                    String::new()
                } else {
                    format!("; arrays sized by {}", sizes.join(", "))
                };
                return anyhow::anyhow!(
                    "`{instance}.{name}` ({}) is no element of the array {array}, which has {}{sized}",
                    self.model_identifier,
                    elements.join(", ")
                );
            }
        }
        let mut known: Vec<&str> = self.variables.iter().map(|v| v.name.as_str()).collect();
        known.sort_unstable();
        anyhow::anyhow!(
            "unknown variable `{instance}.{name}` ({} has: {})",
            self.model_identifier,
            known.join(", ")
        )
    }

    /// A declared enumeration type by name.
    pub fn enumeration(&self, name: &str) -> Option<&EnumerationType> {
        self.enumerations.iter().find(|e| e.name == name)
    }

    /// A declared unit by name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.units.iter().find(|u| u.name == name)
    }
}

/// One broken rule: the variable (when it concerns one), the rule, and how the FMU is read.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    pub variable: Option<String>,
    pub rule: String,
    /// Can the FMU run anyway (the reading is in `rule`)?
    pub clear: bool,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.variable {
            Some(v) => write!(f, "variable `{v}`: {}", self.rule),
            None => write!(f, "{}", self.rule),
        }
    }
}
