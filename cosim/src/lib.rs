//! A co-simulation master for FMI 2.0 Co-Simulation FMUs (built on the `fmi` crate), laid out by
//! concept: the system structure and its SSP loader, the stepping algorithm, the execution, the
//! observers, and the paper's experiments.

pub mod algorithm;
pub mod execution;
pub mod fmi2;
pub mod inspect;
pub mod logging;
pub mod observer;
pub mod solver;
pub mod system;
