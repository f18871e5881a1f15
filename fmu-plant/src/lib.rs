//! `SpherePlant`: the rolling kinematics of the pendulum-driven spherical robot as an FMI 2.0 and 3.0
//! FMU (Co-Simulation and Model Exchange, one binary). The model is safe Rust in `model.rs`; the C ABI comes from `fmi-export`.

pub mod model;

pub use model::SpherePlant;

fmi_export::export_fmi2!(crate::model::SpherePlant);
fmi_export::export_fmi3!(crate::model::SpherePlant);
