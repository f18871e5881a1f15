//! The mathematics of the pendulum-driven spherical robot (Li & Zhan 2019), as plain Rust over
//! nalgebra: no FFI, no FMI. The FMU crates wrap it.

pub mod controller;
/// The grid lives in its own crate so that the co-simulation engine shares it without the sphere.
pub mod grid {
    pub use step_grid::Grid;
}
pub mod hybrid;
pub mod kinematics;
pub mod noise;
pub mod ode;
pub mod reference;
pub mod scenario;
pub mod trig;
