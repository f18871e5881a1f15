//! The FMI 3.0 front end: the C ABI of FMI 3.0 over the same instances, state machine and models
//! as FMI 2.0. Co-Simulation (with Event Mode for clocked models) and Model Exchange; an instance
//! made here speaks FMI 3.0 names in its messages. Value references are those of [`references`].

pub mod clocks;
mod exchange;
pub mod ffi;
mod guard;
mod lifecycle;
pub mod macros;
pub mod references;
pub mod testkit;
mod values;
pub mod xml;

pub use exchange::*;
pub use guard::unsupported;
pub use lifecycle::*;
pub use values::*;
