//! The system structure: FMU components, the wires between their connectors and the connectors of
//! the (nested) systems around them, the parameter values bound at each level, the default
//! experiment. `ssp` reads it from SSP 1.0; `resolve` turns it into FMU-to-FMU connections and start
//! values once the FMUs' model descriptions are known.

mod builder;
pub mod file_kind;
pub mod files;
pub mod model_description;
pub mod osp;
pub mod resolve;
pub mod ssp;
mod ssv;
pub mod units;

use std::path::PathBuf;
use units::{Linear, Unit};

/// A start or parameter value of one of FMI 2.0's types (an Integer holds any of FMI 3.0's
/// integer types but UInt64 values above `i64::MAX`).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(String),
    /// An enumeration item by name (SSV) or by its number as text (command line).
    Enumeration(String),
    /// SSP 2.0 `ssv:Binary`: bytes as lowercase hexadecimal (as Binaries travel on the bus); only
    /// a Binary variable takes one.
    Binary(String),
    /// An SSP 2.0 array parameter's values, row-major as FMI 3.0 orders an array's elements:
    /// bound to an FMI 3.0 array, it sets each element.
    Array(Vec<Value>),
}

/// Text as a Binary value: `xs:hexBinary` (two digits a byte, either case) trimmed and in lowercase,
/// as Binaries travel on the bus; `None` where it is not.
pub(crate) fn hex_binary(text: &str) -> Option<String> {
    let t = text.trim();
    (t.len().is_multiple_of(2) && t.bytes().all(|b| b.is_ascii_hexdigit()))
        .then(|| t.to_ascii_lowercase())
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => write!(f, "\"{v}\""),
            Value::Enumeration(v) => write!(f, "{v}"),
            Value::Binary(v) => write!(f, "0x{v}"),
            Value::Array(values) => {
                let list: Vec<String> = values.iter().map(Value::to_string).collect();
                write!(f, "[{}]", list.join(", "))
            }
        }
    }
}

/// A transformation on a connection or a parameter mapping entry (SSP 1.0 ssc:*Transformation).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Transform {
    #[default]
    None,
    Linear(Linear),
    BooleanMap(Vec<(bool, bool)>),
    IntegerMap(Vec<(i64, i64)>),
    EnumerationMap(Vec<(String, String)>),
}

impl Transform {
    /// For `cosim inspect`.
    pub fn describe(&self) -> String {
        match self {
            Transform::None => String::new(),
            Transform::Linear(l) => format!("linear: {} * x + {}", l.factor, l.offset),
            Transform::BooleanMap(m) => format!("boolean map {m:?}"),
            Transform::IntegerMap(m) => format!("integer map {m:?}"),
            Transform::EnumerationMap(m) => format!("enumeration map {m:?}"),
        }
    }
}

/// An `ssd:Connector` as declared: its kind and, when given, its type and unit.
#[derive(Debug, Clone)]
pub struct Connector {
    pub name: String,
    pub kind: String,
    pub var_type: Option<model_description::VarType>,
    pub unit: Option<Unit>,
    /// SSP 2.0 `ssc:Clock`: the connector is one of the FMU's clocks, not a value.
    pub clock: bool,
    /// SSP 2.0 `ssc:Binary`: a Binary value (its bus class is String's, as hexadecimal text).
    pub binary: bool,
    /// SSP 2.0 `<ssc:Dimension size>`s: an FMI 3.0 array of this shape (empty: a scalar).
    pub dims: Vec<u64>,
}

/// An FMU instance of the system.
#[derive(Debug, Clone)]
pub struct Component {
    /// The name in the flattened system: `subsystem.instance` for nested systems.
    pub name: String,
    pub fmu: PathBuf,
    /// SSP `implementation`: `any`, `CoSimulation` or `ModelExchange`.
    pub implementation: String,
    pub connectors: Vec<Connector>,
    /// The Model Exchange solver the system asks for (cosim's own annotation: `dopri5`, `bdf` or
    /// `auto`); `None`: the run's.
    pub solver: Option<String>,
}

/// One end of a wire: a component's connector, or a connector of a system (flattened name).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Endpoint {
    Component {
        component: String,
        connector: String,
    },
    System {
        connector: String,
    },
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Endpoint::Component {
                component,
                connector,
            } => write!(f, "{component}.{connector}"),
            Endpoint::System { connector } if connector.contains('.') => {
                write!(f, "system connector {connector}")
            }
            Endpoint::System { connector } => write!(f, "root system connector {connector}"),
        }
    }
}

/// An `ssd:Connection`: start and end as written (they say nothing about the direction of flow).
#[derive(Debug, Clone)]
pub struct Wire {
    pub start: Endpoint,
    pub end: Endpoint,
    pub transform: Transform,
    pub suppress_unit_conversion: bool,
}

/// A system connector, flattened: `sub.connector` for a subsystem's.
#[derive(Debug, Clone)]
pub struct SystemConnector {
    pub name: String,
    pub connector: Connector,
}

/// A parameter value bound to a component variable or a system connector.
#[derive(Debug, Clone)]
pub struct Assignment {
    pub target: Endpoint,
    pub value: Value,
    /// The unit the value is given in (an `ssv:Real unit`), to convert into the variable's.
    pub unit: Option<Unit>,
    /// 0 for the root system's bindings, larger below: lower numbers take precedence.
    pub level: usize,
    /// Where it came from, for messages.
    pub origin: String,
}

/// A binding name that matched no component and no system connector when read (kept to report).
#[derive(Debug, Clone)]
pub struct Unmatched {
    pub name: String,
    pub origin: String,
}

/// A `(component, variable)` pair: one FMU-to-FMU data flow after resolution.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
    pub transform: Transform,
    /// Unit conversion, then the SSP transformation (the standard's order).
    pub unit_conversion: Option<Linear>,
}

impl Connection {
    /// A connection without transformation or unit conversion.
    pub fn plain(from: (&str, &str), to: (&str, &str)) -> Connection {
        Connection {
            from: (from.0.into(), from.1.into()),
            to: (to.0.into(), to.1.into()),
            transform: Transform::None,
            unit_conversion: None,
        }
    }

    /// `a.x -> b.u`, for messages.
    pub fn label(&self) -> String {
        format!(
            "{}.{} -> {}.{}",
            self.from.0, self.from.1, self.to.0, self.to.1
        )
    }
}

/// One side of a power bond: its power is the input times the output (effort times flow), each
/// `(component, variable)`.
#[derive(Debug, Clone, PartialEq)]
pub struct BondSide {
    pub input: (String, String),
    pub output: (String, String),
}

/// A power bond between two subsystems: ECCO steps so that what side a gives and side b takes
/// stay within its tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerBond {
    pub name: String,
    pub a: BondSide,
    pub b: BondSide,
}

/// A system as read from SSP or OSP (or built in code): components, wires, bound values,
/// experiment.
#[derive(Debug, Default)]
pub struct SystemStructure {
    pub name: String,
    pub components: Vec<Component>,
    pub system_connectors: Vec<SystemConnector>,
    pub wires: Vec<Wire>,
    pub assignments: Vec<Assignment>,
    pub unmatched: Vec<Unmatched>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// The system's communication step (OSP `BaseStepSize`, or ECCO's first step).
    pub step_size: Option<f64>,
    /// The system's own algorithm (OSP `<Algorithm>`); `None`: fixed step unless the run asks.
    pub algorithm: Option<crate::algorithm::Algorithm>,
    pub power_bonds: Vec<PowerBond>,
    /// Keeps an unpacked .ssp archive alive as long as the structure.
    pub _unpacked: Option<tempfile::TempDir>,
}
