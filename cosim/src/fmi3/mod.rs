//! Importing FMI 3.0 FMUs: instances driven through the `fmi` crate's raw C bindings (the archive
//! is unpacked by `archive`, as for FMI 2.0), every symbol the chosen interface needs checked before the first
//! call.

mod exchange;
pub mod instance;
mod per_step;

pub use exchange::Qualifier;
pub use instance::{Instance, Status, StepOutcome, Use};
