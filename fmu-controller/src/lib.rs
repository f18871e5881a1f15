//! The `SphereController` FMU: the model of `sphere-controller` exported as an FMI 2.0 and 3.0
//! Co-Simulation FMU (one binary). The C ABI comes from `fmi-export`.
#![forbid(unsafe_code)]

pub use sphere_controller::{SphereController, model, variables};

fmi_export::export_fmi2!(sphere_controller::SphereController);
fmi_export::export_fmi3!(sphere_controller::SphereController);
