//! `cosim`: a co-simulation engine for FMI 2.0 and 3.0 FMUs from any exporter (Co-Simulation, Model
//! Exchange integrated by its own solver with events, FMI 3.0 Scheduled Execution, clocks and
//! arrays), coupled in systems described in SSP 1.0 or 2.0, or built in code.
//!
//! The pieces, by concept: [`system`] (what a system is: SSP loading, model descriptions, units,
//! the resolution into FMU-to-FMU connections), [`algorithm`] (the stepping order), [`execution`]
//! (a run: every FMU stepped through one slave interface, values exchanged over preallocated
//! buffers), [`solver`], [`observer`] (what a run is recorded into), [`inspect`], [`sweep`] (many
//! runs of one system on threads). See
//! ARCHITECTURE.md in the repository for the crate graph.
//!
//! # Run an SSP and read values through an observer
//!
//! ```
//! use cosim::execution::{Execution, Options};
//! use cosim::observer::Table;
//! use cosim::system::ssp;
//!
//! # fn main() -> anyhow::Result<()> {
//! # let ssp_file = concat!(env!("CARGO_MANIFEST_DIR"), "/../target/fmu/SphereRobot.ssp");
//! // SphereRobot.ssp: the sphere's plant and its tracking controller, on the circle.
//! let system = ssp::load(std::path::Path::new(ssp_file))?;
//! let mut execution = Execution::new(&system, &Options::default())?;
//! let mut table = Table::new(execution.columns());
//! execution.run(10.0, 0.01, Some(&mut table), &|_, _| {})?;
//!
//! assert_eq!(table.time.len(), 1001); // t = 0, 0.01, ..., 10 exactly
//! assert_eq!(*table.time.last().unwrap(), 10.0);
//! let error = table.column("controller.position_error").unwrap();
//! assert!(error.last().unwrap() < &error[0], "the controller closes in on the reference");
//! # Ok(())
//! # }
//! ```
//!
//! # Step a run from outside, acting between points
//!
//! ```
//! use cosim::execution::{Execution, Observer, Options};
//! use cosim::observer::Table;
//! use cosim::system::ssp;
//!
//! # fn main() -> anyhow::Result<()> {
//! # let ssp_file = concat!(env!("CARGO_MANIFEST_DIR"), "/../target/fmu/SphereRobot.ssp");
//! let system = ssp::load(std::path::Path::new(ssp_file))?;
//! let mut execution = Execution::new(&system, &Options::default())?;
//! let mut stepped = Table::new(execution.columns());
//! let mut stepping = execution.begin(2.0, 0.01)?;
//! while execution.advance(&mut stepping, Some(&mut stepped as &mut dyn Observer))? {
//!     // Between points: the FMUs' values by name (inputs no connection feeds may be set).
//!     let x = execution.value("plant.x", stepping.time())?;
//!     assert!(matches!(x, cosim::system::Value::Real(_)));
//! }
//! execution.end(&stepping, None)?;
//!
//! // The same points as a run without pauses.
//! execution.reset()?;
//! let mut whole = Table::new(execution.columns());
//! execution.run(2.0, 0.01, Some(&mut whole), &|_, _| {})?;
//! assert_eq!(stepped.time, whole.time);
//! assert_eq!(stepped.values, whole.values);
//! assert!(matches!(
//!     execution.set_value("plant.motor1_speed", "1", 2.0),
//!     Err(e) if e.to_string().contains("a connection feeds it")
//! ));
//! # Ok(())
//! # }
//! ```
//!
//! # Couple two FMUs in code, without an SSP
//!
//! ```
//! use cosim::execution::{Execution, Options};
//! use cosim::observer::Table;
//! use cosim::system::{SystemStructure, Value};
//!
//! # fn main() -> anyhow::Result<()> {
//! # let fmu = |name: &str| format!("{}/../target/fmu/{name}.fmu", env!("CARGO_MANIFEST_DIR"));
//! let mut system = SystemStructure::new("robot");
//! system
//!     .component("plant", fmu("SpherePlant"))
//!     .component("controller", fmu("SphereController"));
//! for state in ["x", "y", "psi", "beta"] {
//!     system.connect(&format!("plant.{state}"), &format!("controller.{state}"))?;
//! }
//! system.connect("controller.motor1_speed", "plant.motor1_speed")?;
//! system.connect("controller.motor2_speed", "plant.motor2_speed")?;
//! // The paper's circle: the sphere starts 0.5 m outside it, facing away.
//! system.start("plant.x0", Value::Real(2.5))?;
//! system.start("plant.psi0", Value::Real(3.441592653589793))?;
//! system.start("controller.trajectory", Value::Integer(2))?;
//!
//! let options = Options {
//!     record: Some(vec![("controller".into(), "position_error".into())]),
//!     ..Options::default()
//! };
//! let mut execution = Execution::new(&system, &options)?;
//! let mut table = Table::new(execution.columns());
//! execution.run(300.0, 0.01, Some(&mut table), &|_, _| {})?;
//!
//! // The paper's claim: below 3 cm once it has settled (the second half of the run).
//! let error = table.column("controller.position_error").unwrap();
//! let steady = error[error.len() / 2..].iter().fold(0.0_f64, |m, e| m.max(*e));
//! assert!(steady < 0.03, "steady max position error {steady} m");
//! # Ok(())
//! # }
//! ```

pub mod algorithm;
mod archive;
mod c_text;
pub mod execution;
mod fmi2;
mod fmi3;
pub mod inspect;
pub mod logging;
pub mod observer;
pub mod solver;
pub mod sweep;
pub mod system;
