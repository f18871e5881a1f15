//! The paper's experiments (SPEC section 6) and their metrics.

use crate::controller::{ControllerParams, ControllerState, MotorLimit, Shunting};
use crate::grid::Grid;
use crate::kinematics::{Actuation, CompensatedConfig, Config, Hold, Tracked, advance};
use crate::reference::{Reference, Trajectory};
use std::f64::consts::FRAC_PI_4;

pub const SPHERE_RADIUS: f64 = 0.3;
pub const SHUNTING: Shunting = Shunting {
    a: 10.0,
    b: 1.0,
    d: 1.0,
};
pub const MOTORS: [MotorLimit; 2] = [
    MotorLimit {
        max_speed: 3.0,
        max_accel: 5.0,
    },
    MotorLimit {
        max_speed: 1.0,
        max_accel: 2.0,
    },
];
pub const DEFAULT_MAGNIFICATION: [f64; 4] = [1.5, 1.5, 1.0, 5.0];
pub const STEP: f64 = 0.01;

/// The coupled system's wiring, as (from instance, from variable, to instance, to variable):
/// the plant's tracked states into the controller, the limited motor speeds back.
pub const CONNECTIONS: [(&str, &str, &str, &str); 6] = [
    ("plant", "x", "controller", "x"),
    ("plant", "y", "controller", "y"),
    ("plant", "psi", "controller", "psi"),
    ("plant", "beta", "controller", "beta"),
    ("controller", "motor1_speed", "plant", "motor1_speed"),
    ("controller", "motor2_speed", "plant", "motor2_speed"),
];

#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: &'static str,
    pub trajectory: Trajectory,
    /// Plant initial configuration [x0, y0, psi0, beta0, phi0].
    pub initial: Config,
    pub magnification: Tracked,
    pub stop: f64,
    pub noise_sigma: f64,
    pub noise_seed: i64,
}

pub fn line_trajectory() -> Trajectory {
    Trajectory::Line {
        x0: 0.0,
        y0: 0.0,
        heading: FRAC_PI_4,
        speed: 0.3,
    }
}

pub fn circle_trajectory() -> Trajectory {
    Trajectory::Circle {
        cx: 0.0,
        cy: 0.0,
        radius: 2.0,
        rate: 0.15,
        phase: 0.0,
    }
}

pub fn paper_scenarios() -> Vec<Scenario> {
    let line = Scenario {
        name: "line",
        trajectory: line_trajectory(),
        initial: Config::new(
            -0.5 * libm::sin(FRAC_PI_4),
            0.5 * libm::cos(FRAC_PI_4),
            3.0 * FRAC_PI_4 - 0.3,
            0.0,
            0.0,
        ),
        magnification: Tracked::new(1.0, 1.0, 4.0, 3.0),
        stop: 120.0,
        noise_sigma: 0.0,
        noise_seed: 1,
    };
    let circle = Scenario {
        name: "circle",
        trajectory: circle_trajectory(),
        initial: Config::new(2.5, 0.0, std::f64::consts::PI + 0.3, 0.0, 0.0),
        magnification: Tracked::from(DEFAULT_MAGNIFICATION),
        stop: 300.0,
        noise_sigma: 0.0,
        noise_seed: 1,
    };
    let noisy = |s: &Scenario, name| Scenario {
        name,
        noise_sigma: 0.1,
        ..s.clone()
    };
    let (line_noise, circle_noise) = (noisy(&line, "line-noise"), noisy(&circle, "circle-noise"));
    vec![line, circle, line_noise, circle_noise]
}

pub fn scenario(name: &str) -> Option<Scenario> {
    paper_scenarios().into_iter().find(|s| s.name == name)
}

/// One recorded communication point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    pub time: f64,
    pub x: f64,
    pub y: f64,
    pub error: Tracked,
    pub motor_speed: Actuation,
}

/// The control law's parameters in a scenario: the paper's common settings with its factors and noise.
pub fn controller_params(s: &Scenario) -> ControllerParams {
    ControllerParams {
        sphere_radius: SPHERE_RADIUS,
        shunting: SHUNTING,
        magnification: s.magnification,
        motors: MOTORS,
        noise_sigma: s.noise_sigma,
    }
}

/// The closed loop in the paper's zero-delay order: plant outputs, controller sample, both step.
/// Pure math; the FMU tests compare against it.
pub fn simulate(s: &Scenario, step: f64) -> Vec<Record> {
    let params = controller_params(s);
    let mut controller = ControllerState::new(Actuation::zeros(), s.noise_seed);
    let mut plant = CompensatedConfig::new(s.initial);
    let reference = Reference::new(s.trajectory, SPHERE_RADIUS);
    // The master's grid: the last step ends exactly at the stop time (never past it).
    let grid = Grid::new(0.0, s.stop, step).expect("a scenario's stop time and a positive step");
    let n = grid.steps;
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        // As an FMU sees it: t_k = (currentCommunicationPoint + h) of the last step, with the
        // master's points t_j = j h computed from the step count.
        let t = match k {
            0 => 0.0,
            _ => grid.time(k - 1) + grid.step(k - 1),
        };
        let p = plant.value();
        let q = Tracked::new(p[0], p[1], p[2], p[3]);
        let sample = params.sample(&controller, &q, &reference.at(t), t);
        // Recorded at the master's communication point k h; sampled at the FMU's own time t.
        out.push(Record {
            time: grid.time(k),
            x: p[0],
            y: p[1],
            error: sample.error,
            motor_speed: sample.motor_speed,
        });
        if k == n {
            break;
        }
        controller.commit(&sample);
        let hold = Hold {
            u1: sample.motor_speed[0],
            u2: sample.motor_speed[1],
            ..Hold::default()
        };
        advance(&mut plant, &hold, SPHERE_RADIUS, 1.2, grid.step(k));
    }
    out
}

/// SPEC section 6 metrics of one run; the steady window is t >= T/2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    pub final_position_error: f64,
    pub steady_max_position_error: f64,
    pub steady_rms_position_error: f64,
    pub mean_path_distance: f64,
    pub steady_max_path_distance: f64,
    pub steady_max_abs_e_psi: f64,
    pub steady_max_abs_e_beta: f64,
    pub max_abs_motor1_speed: f64,
    pub max_abs_motor2_speed: f64,
    pub max_abs_motor1_accel: f64,
    pub max_abs_motor2_accel: f64,
}

impl Metrics {
    pub const NAMES: [&'static str; 11] = [
        "final_position_error",
        "steady_max_position_error",
        "steady_rms_position_error",
        "mean_path_distance",
        "steady_max_path_distance",
        "steady_max_abs_e_psi",
        "steady_max_abs_e_beta",
        "max_abs_motor1_speed",
        "max_abs_motor2_speed",
        "max_abs_motor1_accel",
        "max_abs_motor2_accel",
    ];

    pub fn values(&self) -> [f64; 11] {
        [
            self.final_position_error,
            self.steady_max_position_error,
            self.steady_rms_position_error,
            self.mean_path_distance,
            self.steady_max_path_distance,
            self.steady_max_abs_e_psi,
            self.steady_max_abs_e_beta,
            self.max_abs_motor1_speed,
            self.max_abs_motor2_speed,
            self.max_abs_motor1_accel,
            self.max_abs_motor2_accel,
        ]
    }

    pub fn of(records: &[Record], path: &Trajectory) -> Metrics {
        let stop = records.last().map_or(0.0, |r| r.time);
        let steady: Vec<&Record> = records.iter().filter(|r| r.time >= stop / 2.0).collect();
        let pos = |r: &Record| crate::controller::position_error(&r.error);
        let max_of = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0, f64::max);
        let accel = |i: usize| {
            records
                .windows(2)
                .map(|w| {
                    (w[1].motor_speed[i] - w[0].motor_speed[i]).abs() / (w[1].time - w[0].time)
                })
                .fold(0.0, f64::max)
        };
        Metrics {
            final_position_error: records.last().map_or(0.0, pos),
            steady_max_position_error: max_of(&mut steady.iter().map(|r| pos(r))),
            steady_rms_position_error: (steady.iter().map(|r| pos(r).powi(2)).sum::<f64>()
                / steady.len().max(1) as f64)
                .sqrt(),
            mean_path_distance: records
                .iter()
                .map(|r| path.path_distance(r.x, r.y))
                .sum::<f64>()
                / records.len().max(1) as f64,
            steady_max_path_distance: max_of(
                &mut steady.iter().map(|r| path.path_distance(r.x, r.y)),
            ),
            steady_max_abs_e_psi: max_of(&mut steady.iter().map(|r| r.error[2].abs())),
            steady_max_abs_e_beta: max_of(&mut steady.iter().map(|r| r.error[3].abs())),
            max_abs_motor1_speed: max_of(&mut records.iter().map(|r| r.motor_speed[0].abs())),
            max_abs_motor2_speed: max_of(&mut records.iter().map(|r| r.motor_speed[1].abs())),
            max_abs_motor1_accel: accel(0),
            max_abs_motor2_accel: accel(1),
        }
    }
}

/// A start value for one FMU variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartValue {
    Real(f64),
    Integer(i32),
}

/// The start values that set a scenario up in the coupled system, as (instance, variable, value)
/// with instances `plant` and `controller`: the one place SSP files and the master take them from.
pub fn settings(s: &Scenario) -> Vec<(&'static str, &'static str, StartValue)> {
    use StartValue::{Integer, Real};
    let mut v = vec![
        ("plant", "R", Real(SPHERE_RADIUS)),
        ("plant", "x0", Real(s.initial[0])),
        ("plant", "y0", Real(s.initial[1])),
        ("plant", "psi0", Real(s.initial[2])),
        ("plant", "beta0", Real(s.initial[3])),
        ("plant", "phi0", Real(s.initial[4])),
        ("controller", "R", Real(SPHERE_RADIUS)),
        ("controller", "A", Real(SHUNTING.a)),
        ("controller", "B", Real(SHUNTING.b)),
        ("controller", "D", Real(SHUNTING.d)),
        ("controller", "fx", Real(s.magnification[0])),
        ("controller", "fy", Real(s.magnification[1])),
        ("controller", "fpsi", Real(s.magnification[2])),
        ("controller", "fbeta", Real(s.magnification[3])),
        ("controller", "noise_sigma", Real(s.noise_sigma)),
        ("controller", "noise_seed", Integer(s.noise_seed as i32)),
    ];
    match s.trajectory {
        Trajectory::Line {
            x0,
            y0,
            heading,
            speed,
        } => v.extend([
            ("controller", "trajectory", Integer(1)),
            ("controller", "line_x0", Real(x0)),
            ("controller", "line_y0", Real(y0)),
            ("controller", "line_heading", Real(heading)),
            ("controller", "line_speed", Real(speed)),
        ]),
        Trajectory::Circle {
            cx,
            cy,
            radius,
            rate,
            phase,
        } => v.extend([
            ("controller", "trajectory", Integer(2)),
            ("controller", "circle_cx", Real(cx)),
            ("controller", "circle_cy", Real(cy)),
            ("controller", "circle_radius", Real(radius)),
            ("controller", "circle_rate", Real(rate)),
            ("controller", "circle_phase", Real(phase)),
        ]),
    }
    v
}
