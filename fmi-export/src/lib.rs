//! The FMI export runtime of this project's FMUs: FMI 2.0 (`fmi2`, the `export_fmi2!` macro) and
//! FMI 3.0 (`fmi3`, `export_fmi3!`), Co-Simulation and Model Exchange, as two front ends over one
//! [`Instance`] and one [`Model`]. A model implements [`Model`] in safe Rust and calls the export
//! macros; this crate supplies the C ABI, the state machine with one allowed-state mask per
//! function, argument checks, logging, FMU state (de)serialization and the modelDescription.xml
//! that matches the binary. The version shows only in the names an instance speaks (`api`).

pub mod api;
mod c_abi;
pub mod codec;
pub mod fmi2;
pub mod fmi3;
mod instance;
pub mod logging;
mod model;
pub mod state;
pub mod uri;
mod values;
pub mod variables;

pub use instance::{Instance, Interface, Snapshot, decode_finite_array};
pub use model::{EventUpdate, Model, ModelInfo, Notes, SampleClock};
pub use state::State;
pub use values::{Values, all_finite};
pub use variables::{Causality, Depends, Layout, Start, Type, Variability, Variable};
