//! The clocked controller's table: the controller's, and the clock's interval.

use fmi_export::variables::concat;
use fmi_export::{ModelInfo, SampleClock, Variable};
use sphere_controller::variables::TABLE;

/// The Real value reference of `sample_period`: after the controller's Reals.
pub const SAMPLE_PERIOD: u32 = sphere_controller::variables::vr::POSITION_ERROR + 1;

/// The controller's sample period of the paper's experiments (SPEC: h = 0.01 s).
pub const DEFAULT_SAMPLE_PERIOD: f64 = 0.01;

pub static VARIABLES: [Variable; 52] = concat(
    TABLE,
    [
        Variable::real_parameter(SAMPLE_PERIOD, "sample_period", DEFAULT_SAMPLE_PERIOD)
            .unit("s")
            .describe("Interval between the ticks of the clock `sample` (> 0); the first tick is at the start time"),
    ],
);

pub static INFO: ModelInfo = ModelInfo::new(
    "SphereControllerClocked",
    "The SphereController (Li & Zhan 2019 four-state tracking controller with motor limiter) sampling at the ticks of a periodic input clock whose interval is the parameter sample_period; FMI 3.0 Model Exchange, inputs and outputs clocked",
    &VARIABLES,
    300.0,
    DEFAULT_SAMPLE_PERIOD,
)
.with_sample_clock(SampleClock {
    name: "sample",
    description: "Sample clock of the controller: at each tick it reads the measured state, computes and holds the motor commands",
    interval: "sample_period",
});
