//! Importing FMI 2.0 FMUs (Co-Simulation and Model Exchange): instances driven through the `fmi`
//! crate's raw C bindings with every symbol checked before the first call.

mod exchange;
pub mod instance;

pub use instance::{Instance, Status};
