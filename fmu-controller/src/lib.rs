//! `SphereController`: the paper's four-state tracking controller (shunting-model neurodynamics,
//! magnification matrix, pseudo-inverse control law, motor limiter) as an FMI 2.0 and 3.0 Co-Simulation FMU (one binary).
//! The model is safe Rust in `model.rs` and `variables.rs`; the C ABI comes from `fmi2-slave`.

pub mod model;
pub mod variables;

pub use model::SphereController;

fmi2_slave::export_fmi2!(crate::model::SphereController);
fmi2_slave::export_fmi3!(crate::model::SphereController);
