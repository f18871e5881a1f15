//! The system structure: components (FMUs with start values), connections, default experiment.

pub mod model_description;
pub mod ssp;

use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
        }
    }
}

#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    pub fmu: PathBuf,
    /// Start values from the system description, applied before initialization.
    pub parameters: Vec<(String, Value)>,
}

/// `from` output feeds `to` input, each as (component, variable).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
}

#[derive(Debug)]
pub struct SystemStructure {
    pub name: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Keeps an unpacked .ssp archive alive as long as the structure.
    pub _unpacked: Option<tempfile::TempDir>,
}
