//! A generic FMI 2.0 export runtime (Co-Simulation, and Model Exchange for models that have
//! continuous states). A model implements [`Model`] in safe Rust and
//! calls [`export_fmi2!`]; this crate supplies the C ABI, the state machine with one allowed-state
//! mask per function, argument checks, logging, FMU state (de)serialization and the
//! modelDescription.xml that matches the binary.

pub mod api;
pub mod codec;
pub mod export;
pub mod ffi;
pub mod ffi3;
pub mod fmi3;
mod instance;
pub mod logging;
mod macros;
mod model;
pub mod state;
pub mod uri;
mod values;
pub mod variables;
pub mod xml;

pub use instance::{Instance, Interface, Snapshot, decode_finite_array};
pub use model::{EventUpdate, Model, ModelInfo, Notes, SampleClock};
pub use state::State;
pub use values::{Values, all_finite};
pub use variables::{Causality, Depends, Layout, Start, Type, Variability, Variable};
pub mod testkit;
pub mod testkit3;
