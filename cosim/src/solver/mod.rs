//! The embedded ODE solver for Model Exchange FMUs: an error-controlled explicit Runge-Kutta
//! method with dense output, over a fallible right-hand side (each evaluation is FMU calls).

mod dopri5;

pub use dopri5::{Dopri5, Rhs, Stats};
