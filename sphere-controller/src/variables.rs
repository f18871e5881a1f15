//! The controller's variable table (SPEC section 5): the source of modelDescription.xml.

use fmi_export::variables::concat;
use fmi_export::{Depends, ModelInfo, Variable};
use sphere_math::scenario::{DEFAULT_MAGNIFICATION, MOTORS, SHUNTING, SPHERE_RADIUS};

/// Real value references.
pub mod vr {
    pub const R: u32 = 0;
    pub const A: u32 = 1;
    pub const B: u32 = 2;
    pub const D: u32 = 3;
    pub const FX: u32 = 4;
    pub const FY: u32 = 5;
    pub const FPSI: u32 = 6;
    pub const FBETA: u32 = 7;
    pub const MOTOR1_MAX_SPEED: u32 = 8;
    pub const MOTOR1_MAX_ACCEL: u32 = 9;
    pub const MOTOR2_MAX_SPEED: u32 = 10;
    pub const MOTOR2_MAX_ACCEL: u32 = 11;
    pub const MOTOR1_SPEED0: u32 = 12;
    pub const MOTOR2_SPEED0: u32 = 13;
    pub const NOISE_SIGMA: u32 = 14;
    pub const LINE_X0: u32 = 15;
    pub const LINE_Y0: u32 = 16;
    pub const LINE_HEADING: u32 = 17;
    pub const LINE_SPEED: u32 = 18;
    pub const CIRCLE_CX: u32 = 19;
    pub const CIRCLE_CY: u32 = 20;
    pub const CIRCLE_RADIUS: u32 = 21;
    pub const CIRCLE_RATE: u32 = 22;
    pub const CIRCLE_PHASE: u32 = 23;
    /// Measured x, y, psi, beta: four consecutive references.
    pub const MEASURED: u32 = 24;
    /// x_ref_in ... beta_ref_in, then dx_ref_in ... dbeta_ref_in: eight consecutive references.
    pub const REFERENCE_IN: u32 = 28;
    pub const MOTOR1_SPEED: u32 = 36;
    pub const MOTOR2_SPEED: u32 = 37;
    pub const MOTOR1_SPEED_CMD: u32 = 38;
    pub const MOTOR2_SPEED_CMD: u32 = 39;
    /// x_ref, y_ref, psi_ref, beta_ref.
    pub const REFERENCE_OUT: u32 = 40;
    /// e_x, e_y, e_psi, e_beta.
    pub const ERROR: u32 = 44;
    pub const POSITION_ERROR: u32 = 48;
}

/// Integer value references.
pub mod vi {
    pub const NOISE_SEED: u32 = 0;
    pub const TRAJECTORY: u32 = 1;
}

pub const TRAJECTORY_EXTERNAL: i32 = 0;
pub const TRAJECTORY_LINE: i32 = 1;
pub const TRAJECTORY_CIRCLE: i32 = 2;

const MEASURED: [&str; 4] = ["x", "y", "psi", "beta"];
const REFERENCE_VALUES: [&str; 4] = ["x_ref_in", "y_ref_in", "psi_ref_in", "beta_ref_in"];
const REFERENCE_RATES: [&str; 4] = ["dx_ref_in", "dy_ref_in", "dpsi_ref_in", "dbeta_ref_in"];
const ALL_INPUTS: [&str; 12] =
    concat::<_, 8, 4, 12>(concat(MEASURED, REFERENCE_VALUES), REFERENCE_RATES);
/// The parameters that shape the built-in references.
const REFERENCE_PARAMETERS: [&str; 11] = [
    "R",
    "trajectory",
    "line_x0",
    "line_y0",
    "line_heading",
    "line_speed",
    "circle_cx",
    "circle_cy",
    "circle_radius",
    "circle_rate",
    "circle_phase",
];
/// The other parameters the first commands depend on (the acceleration limits do not: dt_0 = 0).
const LAW_PARAMETERS: [&str; 13] = [
    "A",
    "B",
    "D",
    "fx",
    "fy",
    "fpsi",
    "fbeta",
    "motor1_max_speed",
    "motor2_max_speed",
    "motor1_speed0",
    "motor2_speed0",
    "noise_sigma",
    "noise_seed",
];
/// In initialization mode the commands also depend on the exact-initial parameters.
const ALL_KNOWNS: [&str; 36] =
    concat::<_, 12, 24, 36>(ALL_INPUTS, concat(REFERENCE_PARAMETERS, LAW_PARAMETERS));
const REFERENCE_KNOWNS: [&str; 15] = concat(REFERENCE_PARAMETERS, REFERENCE_VALUES);

/// `unit` "" marks a dimensionless parameter.
const fn parameter(
    vr: u32,
    name: &'static str,
    start: f64,
    unit: &'static str,
    description: &'static str,
) -> Variable {
    let v = Variable::real_parameter(vr, name, start).describe(description);
    if unit.is_empty() { v } else { v.unit(unit) }
}

const fn input(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    description: &'static str,
) -> Variable {
    Variable::real_input(vr, name)
        .unit(unit)
        .describe(description)
}

const fn output(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    step: &'static [&'static str],
    initial: &'static [&'static str],
) -> Variable {
    Variable::real_output(vr, name)
        .unit(unit)
        .describe(description)
        .depends(Depends::On(step), Depends::On(initial))
}

/// The reference outputs depend on their own external input (trajectory 0) or on parameters only.
const fn reference_out(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    own: &'static [&'static str],
) -> Variable {
    Variable::real_output(vr, name)
        .unit(unit)
        .describe("Reference q_d at the current sample")
        .depends(Depends::On(own), Depends::On(&REFERENCE_KNOWNS))
}

/// The table as a constant, for models built on this one (the clocked controller).
pub const TABLE: [Variable; 51] = [
    parameter(
        vr::R,
        "R",
        SPHERE_RADIUS,
        "m",
        "Sphere radius used by the control law (> 0)",
    ),
    parameter(
        vr::A,
        "A",
        SHUNTING.a,
        "",
        "Shunting model: passive decay rate (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::B,
        "B",
        SHUNTING.b,
        "",
        "Shunting model: upper bound of the activity (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::D,
        "D",
        SHUNTING.d,
        "",
        "Shunting model: lower bound -D of the activity (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::FX,
        "fx",
        DEFAULT_MAGNIFICATION[0],
        "",
        "Magnification of the x error",
    ),
    parameter(
        vr::FY,
        "fy",
        DEFAULT_MAGNIFICATION[1],
        "",
        "Magnification of the y error",
    ),
    parameter(
        vr::FPSI,
        "fpsi",
        DEFAULT_MAGNIFICATION[2],
        "",
        "Magnification of the psi error",
    ),
    parameter(
        vr::FBETA,
        "fbeta",
        DEFAULT_MAGNIFICATION[3],
        "",
        "Magnification of the beta error (stable lateral loop needs fbeta > fy)",
    ),
    parameter(
        vr::MOTOR1_MAX_SPEED,
        "motor1_max_speed",
        MOTORS[0].max_speed,
        "rad/s",
        "Drive motor speed limit (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::MOTOR1_MAX_ACCEL,
        "motor1_max_accel",
        MOTORS[0].max_accel,
        "rad/s2",
        "Drive motor acceleration limit (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::MOTOR2_MAX_SPEED,
        "motor2_max_speed",
        MOTORS[1].max_speed,
        "rad/s",
        "Steer motor speed limit (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::MOTOR2_MAX_ACCEL,
        "motor2_max_accel",
        MOTORS[1].max_accel,
        "rad/s2",
        "Steer motor acceleration limit (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::MOTOR1_SPEED0,
        "motor1_speed0",
        0.0,
        "rad/s",
        "Drive motor speed before the first sample",
    ),
    parameter(
        vr::MOTOR2_SPEED0,
        "motor2_speed0",
        0.0,
        "rad/s",
        "Steer motor speed before the first sample",
    ),
    parameter(
        vr::NOISE_SIGMA,
        "noise_sigma",
        0.0,
        "",
        "Standard deviation of the noise added to each fed-back error (>= 0)",
    )
    .min(0.0),
    parameter(
        vr::LINE_X0,
        "line_x0",
        0.0,
        "m",
        "Line reference: x at t = 0",
    ),
    parameter(
        vr::LINE_Y0,
        "line_y0",
        0.0,
        "m",
        "Line reference: y at t = 0",
    ),
    parameter(
        vr::LINE_HEADING,
        "line_heading",
        0.0,
        "rad",
        "Line reference: direction of travel",
    ),
    parameter(
        vr::LINE_SPEED,
        "line_speed",
        0.3,
        "m/s",
        "Line reference: speed",
    ),
    parameter(
        vr::CIRCLE_CX,
        "circle_cx",
        0.0,
        "m",
        "Circle reference: centre x",
    ),
    parameter(
        vr::CIRCLE_CY,
        "circle_cy",
        0.0,
        "m",
        "Circle reference: centre y",
    ),
    parameter(
        vr::CIRCLE_RADIUS,
        "circle_radius",
        2.0,
        "m",
        "Circle reference: radius (> 0)",
    ),
    parameter(
        vr::CIRCLE_RATE,
        "circle_rate",
        0.15,
        "rad/s",
        "Circle reference: angular rate, > 0 counter-clockwise",
    ),
    parameter(
        vr::CIRCLE_PHASE,
        "circle_phase",
        0.0,
        "rad",
        "Circle reference: angle at t = 0",
    ),
    input(vr::MEASURED, "x", "m", "Measured x of the sphere's centre"),
    input(
        vr::MEASURED + 1,
        "y",
        "m",
        "Measured y of the sphere's centre",
    ),
    input(vr::MEASURED + 2, "psi", "rad", "Measured yaw psi"),
    input(vr::MEASURED + 3, "beta", "rad", "Measured lean beta"),
    input(
        vr::REFERENCE_IN,
        "x_ref_in",
        "m",
        "External reference x_d (trajectory = 0)",
    ),
    input(
        vr::REFERENCE_IN + 1,
        "y_ref_in",
        "m",
        "External reference y_d (trajectory = 0)",
    ),
    input(
        vr::REFERENCE_IN + 2,
        "psi_ref_in",
        "rad",
        "External reference psi_d (trajectory = 0)",
    ),
    input(
        vr::REFERENCE_IN + 3,
        "beta_ref_in",
        "rad",
        "External reference beta_d (trajectory = 0)",
    ),
    input(
        vr::REFERENCE_IN + 4,
        "dx_ref_in",
        "m/s",
        "External reference derivative dx_d/dt (trajectory = 0)",
    ),
    input(
        vr::REFERENCE_IN + 5,
        "dy_ref_in",
        "m/s",
        "External reference derivative dy_d/dt (trajectory = 0)",
    ),
    input(
        vr::REFERENCE_IN + 6,
        "dpsi_ref_in",
        "rad/s",
        "External reference derivative dpsi_d/dt (trajectory = 0)",
    ),
    input(
        vr::REFERENCE_IN + 7,
        "dbeta_ref_in",
        "rad/s",
        "External reference derivative dbeta_d/dt (trajectory = 0)",
    ),
    output(
        vr::MOTOR1_SPEED,
        "motor1_speed",
        "rad/s",
        "Drive motor speed u1 after the limiter",
        &ALL_INPUTS,
        &["motor1_speed0"],
    ),
    output(
        vr::MOTOR2_SPEED,
        "motor2_speed",
        "rad/s",
        "Steer motor speed u2 after the limiter",
        &ALL_INPUTS,
        &["motor2_speed0"],
    ),
    output(
        vr::MOTOR1_SPEED_CMD,
        "motor1_speed_cmd",
        "rad/s",
        "Commanded u1 before the limiter",
        &ALL_INPUTS,
        &ALL_KNOWNS,
    ),
    output(
        vr::MOTOR2_SPEED_CMD,
        "motor2_speed_cmd",
        "rad/s",
        "Commanded u2 before the limiter",
        &ALL_INPUTS,
        &ALL_KNOWNS,
    ),
    reference_out(vr::REFERENCE_OUT, "x_ref", "m", &["x_ref_in"]),
    reference_out(vr::REFERENCE_OUT + 1, "y_ref", "m", &["y_ref_in"]),
    reference_out(vr::REFERENCE_OUT + 2, "psi_ref", "rad", &["psi_ref_in"]),
    reference_out(vr::REFERENCE_OUT + 3, "beta_ref", "rad", &["beta_ref_in"]),
    output(
        vr::ERROR,
        "e_x",
        "m",
        "True error x_d - x (no noise)",
        &["x", "x_ref_in"],
        &ALL_KNOWNS,
    ),
    output(
        vr::ERROR + 1,
        "e_y",
        "m",
        "True error y_d - y (no noise)",
        &["y", "y_ref_in"],
        &ALL_KNOWNS,
    ),
    output(
        vr::ERROR + 2,
        "e_psi",
        "rad",
        "True error psi_d - psi, wrapped to (-pi, pi]",
        &["psi", "psi_ref_in"],
        &ALL_KNOWNS,
    ),
    output(
        vr::ERROR + 3,
        "e_beta",
        "rad",
        "True error beta_d - beta (no noise)",
        &["beta", "beta_ref_in"],
        &ALL_KNOWNS,
    ),
    output(
        vr::POSITION_ERROR,
        "position_error",
        "m",
        "hypot(e_x, e_y)",
        &["x", "y", "x_ref_in", "y_ref_in"],
        &ALL_KNOWNS,
    ),
    Variable::integer_parameter(vi::NOISE_SEED, "noise_seed", 1)
        .describe("Seed of the deterministic noise generator"),
    Variable::integer_parameter(vi::TRAJECTORY, "trajectory", TRAJECTORY_CIRCLE)
        .range(0.0, 2.0)
        .describe("Reference: 0 = external (inputs *_ref_in), 1 = line, 2 = circle"),
];

pub static VARIABLES: [Variable; 51] = TABLE;

pub static INFO: ModelInfo = ModelInfo::new(
    "SphereController",
    "Four-state trajectory tracking controller of a pendulum-driven spherical robot (Li & Zhan 2019): shunting-model neurodynamics, magnification matrix, pseudo-inverse control law, motor speed and acceleration limiter",
    &VARIABLES,
    300.0,
    0.01,
);
