//! `SphereController`: the paper's four-state tracking controller (shunting-model neurodynamics,
//! magnification matrix, pseudo-inverse control law, motor limiter) as a model of the `fmi-export`
//! runtime, in safe Rust. It exports no C function: a library crate that links it can export its
//! own FMU (`fmu-controller` for Co-Simulation, `fmu-controller-clocked` for the clocked form)
//! without two sets of `fmi2`/`fmi3` symbols in one binary.
#![forbid(unsafe_code)]

pub mod model;
pub mod variables;

pub use model::SphereController;
