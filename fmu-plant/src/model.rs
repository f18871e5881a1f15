//! The plant: `p_dot = J(p) u` (SPEC section 2), advanced exactly over each communication step
//! with the inputs held, the lean `beta` kept within the mechanical stop `beta_max`.
#![forbid(unsafe_code)]

use fmi2_slave::codec::{DecodeError, Decoder, Encoder};
use fmi2_slave::{
    Depends, Model, ModelInfo, Notes, Values, Variable, all_finite, decode_finite_array,
};
use sphere_math::kinematics::{CompensatedConfig, Config, Hold, advance};
use std::f64::consts::FRAC_PI_2;

/// Real value references.
pub mod vr {
    pub const R: u32 = 0;
    pub const BETA_MAX: u32 = 1;
    pub const X0: u32 = 2;
    pub const Y0: u32 = 3;
    pub const PSI0: u32 = 4;
    pub const BETA0: u32 = 5;
    pub const PHI0: u32 = 6;
    pub const MOTOR1_SPEED: u32 = 7;
    pub const MOTOR2_SPEED: u32 = 8;
    pub const SLIP_VX: u32 = 9;
    pub const SLIP_VY: u32 = 10;
    pub const X: u32 = 11;
    pub const Y: u32 = 12;
    pub const PSI: u32 = 13;
    pub const BETA: u32 = 14;
    pub const PHI: u32 = 15;
}

const fn output(vr: u32, name: &'static str, initial: &'static [&'static str]) -> Variable {
    Variable::real_output(vr, name).depends(Depends::Nothing, Depends::On(initial))
}

pub static VARIABLES: [Variable; 16] = [
    Variable::real_parameter(vr::R, "R", 0.3)
        .unit("m")
        .describe("Radius of the spherical shell (> 0)"),
    Variable::real_parameter(vr::BETA_MAX, "beta_max", 1.2)
        .unit("rad")
        .describe("Mechanical stop of the lean angle, 0 < beta_max < pi/2"),
    Variable::real_parameter(vr::X0, "x0", 0.0)
        .unit("m")
        .describe("Initial x of the sphere's centre"),
    Variable::real_parameter(vr::Y0, "y0", 0.0)
        .unit("m")
        .describe("Initial y of the sphere's centre"),
    Variable::real_parameter(vr::PSI0, "psi0", 0.0)
        .unit("rad")
        .describe("Initial yaw (heading) psi"),
    Variable::real_parameter(vr::BETA0, "beta0", 0.0)
        .unit("rad")
        .describe("Initial lean beta, |beta0| <= beta_max"),
    Variable::real_parameter(vr::PHI0, "phi0", 0.0)
        .unit("rad")
        .describe("Initial roll phi"),
    Variable::real_input(vr::MOTOR1_SPEED, "motor1_speed")
        .unit("rad/s")
        .describe("u1 = phi_dot: drive motor speed (rolls the shell)"),
    Variable::real_input(vr::MOTOR2_SPEED, "motor2_speed")
        .unit("rad/s")
        .describe("u2 = beta_dot: steer motor speed (leans the shell)"),
    Variable::real_input(vr::SLIP_VX, "slip_vx")
        .unit("m/s")
        .describe("Ground drift added to x_dot"),
    Variable::real_input(vr::SLIP_VY, "slip_vy")
        .unit("m/s")
        .describe("Ground drift added to y_dot"),
    output(vr::X, "x", &["x0"])
        .unit("m")
        .describe("x of the sphere's centre"),
    output(vr::Y, "y", &["y0"])
        .unit("m")
        .describe("y of the sphere's centre"),
    output(vr::PSI, "psi", &["psi0"])
        .unit("rad")
        .describe("Yaw psi (not wrapped)"),
    output(vr::BETA, "beta", &["beta0"])
        .unit("rad")
        .describe("Lean beta"),
    output(vr::PHI, "phi", &["phi0"])
        .unit("rad")
        .describe("Roll phi"),
];

pub static INFO: ModelInfo = ModelInfo::new(
    "SpherePlant",
    "Rolling kinematics of a spherical mobile robot driven by a 2-DOF pendulum (Li & Zhan 2019)",
    &VARIABLES,
    60.0,
    0.01,
);

#[derive(Debug, Clone, PartialEq)]
pub struct SpherePlant {
    configuration: CompensatedConfig,
}

const _: () = assert!(
    vr::Y == vr::X + 1 && vr::PSI == vr::X + 2 && vr::BETA == vr::X + 3 && vr::PHI == vr::X + 4
);

impl SpherePlant {
    /// x, y, psi, beta, phi are consecutive value references.
    fn publish(p: &Config, values: &mut Values) {
        values.set_block(vr::X, p.as_slice());
    }
}

impl Model for SpherePlant {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn check_real(vr: u32, value: f64, _values: &Values) -> Result<(), String> {
        match vr {
            vr::R if value <= 0.0 => Err("R must be > 0".into()),
            vr::BETA_MAX if !(value > 0.0 && value < FRAC_PI_2) => {
                Err("beta_max must lie in (0, pi/2): at pi/2 the shaft is vertical and the sphere cannot translate".into())
            }
            _ => Ok(()),
        }
    }

    fn initialize(values: &mut Values, _start: f64, _notes: &mut Notes) -> Result<Self, String> {
        let (beta0, beta_max) = (values.r(vr::BETA0), values.r(vr::BETA_MAX));
        if beta0.abs() > beta_max {
            return Err(format!(
                "beta0 = {beta0} lies beyond the stop beta_max = {beta_max}"
            ));
        }
        let p = Config::new(
            values.r(vr::X0),
            values.r(vr::Y0),
            values.r(vr::PSI0),
            beta0,
            values.r(vr::PHI0),
        );
        let plant = SpherePlant {
            configuration: CompensatedConfig::new(p),
        };
        SpherePlant::publish(&p, values);
        Ok(plant)
    }

    fn do_step(&mut self, values: &mut Values, _time: f64, h: f64) -> Result<(), String> {
        let hold = Hold {
            u1: values.r(vr::MOTOR1_SPEED),
            u2: values.r(vr::MOTOR2_SPEED),
            slip_vx: values.r(vr::SLIP_VX),
            slip_vy: values.r(vr::SLIP_VY),
        };
        let mut next = self.configuration;
        advance(&mut next, &hold, values.r(vr::R), values.r(vr::BETA_MAX), h);
        let p = next.value();
        // Refused before anything is published: the outputs keep the last finite configuration.
        if !all_finite(p.as_slice()) {
            return Err(format!(
                "the configuration would become non-finite with motor speeds ({}, {}) over h = {h}",
                hold.u1, hold.u2
            ));
        }
        self.configuration = next;
        SpherePlant::publish(&p, values);
        Ok(())
    }

    fn encode(&self, out: &mut Encoder) {
        let (sum, compensation) = self.configuration.parts();
        sum.iter()
            .chain(compensation.iter())
            .for_each(|v| out.f64(*v));
    }

    fn decode(input: &mut Decoder, _values: &Values) -> Result<Self, DecodeError> {
        let [a, b, c, d, e, f, g, h, i, j] = decode_finite_array::<10>(input)?;
        Ok(SpherePlant {
            configuration: CompensatedConfig::from_parts(
                Config::new(a, b, c, d, e),
                Config::new(f, g, h, i, j),
            ),
        })
    }
}
