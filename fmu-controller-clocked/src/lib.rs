//! `SphereControllerClocked`: the paper's controller (`SphereController`) as an FMI 3.0 Model
//! Exchange FMU whose samples are taken at the ticks of a periodic input clock `sample`, the
//! interval of which is the parameter `sample_period`. The sample period becomes a declared
//! property of the controller instead of the master's communication step.
//!
//! Clocked variables can only be accessed while their clock ticks, which Co-Simulation without
//! Event Mode never does: this is a second FMU beside `SphereController.fmu`, which stays the
//! one for Co-Simulation and FMI 2.0 importers. Same model code; only the table grows.
#![forbid(unsafe_code)]

pub mod variables;

use fmi_export::codec::{DecodeError, Decoder, Encoder};
use fmi_export::{Model, ModelInfo, Notes, Values};
use sphere_controller::SphereController;

/// The controller, sampled at the clock's ticks (one sample per tick, committed by
/// fmi3UpdateDiscreteStates as one fmi2DoStep commits it).
#[derive(Debug, Clone, PartialEq)]
pub struct SphereControllerClocked(SphereController);

impl Model for SphereControllerClocked {
    fn info() -> &'static ModelInfo {
        &variables::INFO
    }

    fn check_real(vr: u32, value: f64, values: &Values) -> Result<(), String> {
        match vr {
            variables::SAMPLE_PERIOD if value <= 0.0 => {
                Err("sample_period must be > 0 (the interval between the clock's ticks)".into())
            }
            variables::SAMPLE_PERIOD => Ok(()),
            _ => SphereController::check_real(vr, value, values),
        }
    }

    fn check_integer(vr: u32, value: i32, values: &Values) -> Result<(), String> {
        SphereController::check_integer(vr, value, values)
    }

    fn initialize(values: &mut Values, start: f64, notes: &mut Notes) -> Result<Self, String> {
        SphereController::initialize(values, start, notes).map(SphereControllerClocked)
    }

    fn compute_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), String> {
        self.0.compute_outputs(values, time)
    }

    fn do_step(&mut self, values: &mut Values, time: f64, h: f64) -> Result<(), String> {
        self.0.do_step(values, time, h)
    }

    fn encode(&self, out: &mut Encoder) {
        self.0.encode(out);
    }

    fn decode(input: &mut Decoder, values: &Values) -> Result<Self, DecodeError> {
        SphereController::decode(input, values).map(SphereControllerClocked)
    }
}

fmi_export::export_fmi3!(crate::SphereControllerClocked);
