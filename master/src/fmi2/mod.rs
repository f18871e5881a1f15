//! Importing FMI 2.0 Co-Simulation FMUs: archives unpacked safely, instances driven through the
//! `fmi` crate's raw C bindings with every symbol checked before the first call.

pub mod archive;
pub mod instance;

pub use instance::{Instance, Status};
