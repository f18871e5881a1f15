//! The plant: `p_dot = J(p) u` with the ground drift added, the lean `beta` kept within the
//! mechanical stop `beta_max`. As a Co-Simulation FMU it advances exactly over each
//! communication step with the inputs held; as a Model Exchange FMU it hands the importer's
//! solver the hybrid ODE of `sphere_math::hybrid` (the stop as a discrete mode).
#![forbid(unsafe_code)]

use fmi_export::codec::{DecodeError, Decoder, Encoder};
use fmi_export::{
    Depends, EventUpdate, Model, ModelInfo, Notes, Values, Variable, all_finite,
    decode_finite_array,
};
use sphere_math::hybrid::{self, LeanMode};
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
    pub const DER_X: u32 = 16;
    pub const DER_PHI: u32 = 20;
    /// The inputs, in the column order of `hybrid::input_jacobian`.
    pub const INPUTS: [u32; 4] = [MOTOR1_SPEED, MOTOR2_SPEED, SLIP_VX, SLIP_VY];
}

const fn output(vr: u32, name: &'static str, initial: &'static [&'static str]) -> Variable {
    Variable::real_output(vr, name).depends(Depends::Nothing, Depends::On(initial))
}

const fn derivative(
    vr: u32,
    name: &'static str,
    state: &'static str,
    (step, initial): (&'static [&'static str], &'static [&'static str]),
) -> Variable {
    Variable::real_derivative(vr, name, state, step, initial)
}

pub static VARIABLES: [Variable; 21] = [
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
        .nominal(1.0)
        .unit("m")
        .describe("x of the sphere's centre"),
    output(vr::Y, "y", &["y0"])
        .nominal(1.0)
        .unit("m")
        .describe("y of the sphere's centre"),
    output(vr::PSI, "psi", &["psi0"])
        .nominal(1.0)
        .unit("rad")
        .describe("Yaw psi (not wrapped)"),
    output(vr::BETA, "beta", &["beta0"])
        .nominal(1.0)
        .unit("rad")
        .describe("Lean beta"),
    output(vr::PHI, "phi", &["phi0"])
        .unit("rad")
        .describe("Roll phi")
        .nominal(1.0),
    // x_dot = R sin(psi) cos(beta) u1 + R cos(psi) u2 + slip_vx, y_dot likewise, psi_dot =
    // sin(beta) u1, beta_dot = u2 (0 while held at a stop), phi_dot = u1.
    derivative(
        vr::DER_X,
        "der(x)",
        "x",
        (
            &["psi", "beta", "motor1_speed", "motor2_speed", "slip_vx"],
            &["psi0", "beta0", "motor1_speed", "motor2_speed", "slip_vx"],
        ),
    )
    .unit("m/s")
    .describe("x_dot"),
    derivative(
        vr::DER_X + 1,
        "der(y)",
        "y",
        (
            &["psi", "beta", "motor1_speed", "motor2_speed", "slip_vy"],
            &["psi0", "beta0", "motor1_speed", "motor2_speed", "slip_vy"],
        ),
    )
    .unit("m/s")
    .describe("y_dot"),
    derivative(
        vr::DER_X + 2,
        "der(psi)",
        "psi",
        (&["beta", "motor1_speed"], &["beta0", "motor1_speed"]),
    )
    .unit("rad/s")
    .describe("psi_dot"),
    derivative(
        vr::DER_X + 3,
        "der(beta)",
        "beta",
        (&["motor2_speed"], &["motor2_speed"]),
    )
    .unit("rad/s")
    .describe("beta_dot: motor2_speed, or 0 while the lean is held at a stop"),
    derivative(
        vr::DER_PHI,
        "der(phi)",
        "phi",
        (&["motor1_speed"], &["motor1_speed"]),
    )
    .unit("rad/s")
    .describe("phi_dot"),
];

pub static INFO: ModelInfo = ModelInfo::new(
    "SpherePlant",
    "Rolling kinematics of a spherical mobile robot driven by a 2-DOF pendulum (Li & Zhan 2019)",
    &VARIABLES,
    60.0,
    0.01,
)
.with_model_exchange(2)
.with_directional_derivatives();

#[derive(Debug, Clone, PartialEq)]
pub struct SpherePlant {
    configuration: CompensatedConfig,
    /// Model Exchange only: where the lean is with respect to its stop (between events).
    mode: LeanMode,
}

const _: () = assert!(
    vr::Y == vr::X + 1 && vr::PSI == vr::X + 2 && vr::BETA == vr::X + 3 && vr::PHI == vr::X + 4
);
const _: () = assert!(vr::DER_PHI == vr::DER_X + 4);

impl SpherePlant {
    /// x, y, psi, beta, phi are consecutive value references.
    fn publish(p: &Config, values: &mut Values) {
        values.set_block(vr::X, p.as_slice());
    }

    fn hold(values: &Values) -> Hold {
        Hold {
            u1: values.r(vr::MOTOR1_SPEED),
            u2: values.r(vr::MOTOR2_SPEED),
            slip_vx: values.r(vr::SLIP_VX),
            slip_vy: values.r(vr::SLIP_VY),
        }
    }

    /// Column of a known (state or input) in `[A | B]`, row of an unknown (output or derivative).
    fn column(known: u32) -> Option<usize> {
        match known {
            vr::X..=vr::PHI => Some((known - vr::X) as usize),
            _ => vr::INPUTS.iter().position(|v| *v == known).map(|i| 5 + i),
        }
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
            // Set by the initial event iteration (Model Exchange); unused by Co-Simulation.
            mode: LeanMode::Free,
        };
        SpherePlant::publish(&p, values);
        Ok(plant)
    }

    fn do_step(&mut self, values: &mut Values, _time: f64, h: f64) -> Result<(), String> {
        let hold = SpherePlant::hold(values);
        let before = self.configuration;
        advance(
            &mut self.configuration,
            &hold,
            values.r(vr::R),
            values.r(vr::BETA_MAX),
            h,
        );
        let p = self.configuration.value();
        // Refused before anything is published: the state and outputs keep the last finite
        // configuration.
        if !all_finite(p.as_slice()) {
            self.configuration = before;
            return Err(format!(
                "the configuration would become non-finite with motor speeds ({}, {}) over h = {h}",
                hold.u1, hold.u2
            ));
        }
        SpherePlant::publish(&p, values);
        Ok(())
    }

    fn continuous_states(&self, out: &mut [f64]) {
        out.copy_from_slice(self.configuration.value().as_slice());
    }

    fn set_continuous_states(&mut self, values: &mut Values, x: &[f64]) {
        let p = Config::from_column_slice(x);
        self.configuration = CompensatedConfig::new(p);
        SpherePlant::publish(&p, values);
    }

    fn derivatives(&self, values: &Values, _time: f64, out: &mut [f64]) -> Result<(), String> {
        let p = self.configuration.value();
        let d = hybrid::derivatives(&p, &SpherePlant::hold(values), self.mode, values.r(vr::R));
        out.copy_from_slice(d.as_slice());
        Ok(())
    }

    fn event_indicators(&self, values: &Values, _time: f64, out: &mut [f64]) {
        let p = self.configuration.value();
        let z = hybrid::event_indicators(
            &p,
            &SpherePlant::hold(values),
            self.mode,
            values.r(vr::BETA_MAX),
        );
        out.copy_from_slice(&z);
    }

    fn event_update(&mut self, values: &mut Values, _time: f64) -> Result<EventUpdate, String> {
        let mut p = self.configuration.value();
        let hold = SpherePlant::hold(values);
        let (mode, beta) = hybrid::update_mode(&p, &hold, self.mode, values.r(vr::BETA_MAX));
        self.mode = mode;
        let states_changed = beta != p[3];
        if states_changed {
            p[3] = beta;
            self.configuration = CompensatedConfig::new(p);
            SpherePlant::publish(&p, values);
        }
        Ok(EventUpdate {
            states_changed,
            ..EventUpdate::default()
        })
    }

    fn jacobian(
        &self,
        values: &Values,
        unknowns: &[u32],
        knowns: &[u32],
        out: &mut [f64],
    ) -> Result<(), String> {
        let p = self.configuration.value();
        let radius = values.r(vr::R);
        let a = hybrid::state_jacobian(&p, &SpherePlant::hold(values), self.mode, radius);
        let b = hybrid::input_jacobian(&p, self.mode, radius);
        let columns: Vec<usize> = knowns
            .iter()
            .map(|k| SpherePlant::column(*k).ok_or(format!("value reference {k} is no known")))
            .collect::<Result<_, _>>()?;
        for (i, unknown) in unknowns.iter().enumerate() {
            let row = &mut out[i * knowns.len()..(i + 1) * knowns.len()];
            for (slot, c) in row.iter_mut().zip(&columns) {
                *slot = match *unknown {
                    // An output is its state: the identity on the states, no input dependence.
                    vr::X..=vr::PHI => f64::from(u8::from(*c == (unknown - vr::X) as usize)),
                    vr::DER_X..=vr::DER_PHI => {
                        let r = (unknown - vr::DER_X) as usize;
                        if *c < 5 { a[(r, *c)] } else { b[(r, *c - 5)] }
                    }
                    other => return Err(format!("value reference {other} is no unknown")),
                };
            }
        }
        Ok(())
    }

    fn encode(&self, out: &mut Encoder) {
        let (sum, compensation) = self.configuration.parts();
        sum.iter()
            .chain(compensation.iter())
            .for_each(|v| out.f64(*v));
        out.u8(match self.mode {
            LeanMode::Free => 0,
            LeanMode::AtUpperStop => 1,
            LeanMode::AtLowerStop => 2,
        });
    }

    fn decode(input: &mut Decoder, _values: &Values) -> Result<Self, DecodeError> {
        let [a, b, c, d, e, f, g, h, i, j] = decode_finite_array::<10>(input)?;
        let mode = match input.u8()? {
            0 => LeanMode::Free,
            1 => LeanMode::AtUpperStop,
            2 => LeanMode::AtLowerStop,
            other => {
                return Err(DecodeError(format!(
                    "invalid state data: lean mode {other}"
                )));
            }
        };
        Ok(SpherePlant {
            configuration: CompensatedConfig::from_parts(
                Config::new(a, b, c, d, e),
                Config::new(f, g, h, i, j),
            ),
            mode,
        })
    }
}
