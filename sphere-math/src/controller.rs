//! The paper's four-state tracking controller (Li & Zhan 2019, section 3; SPEC section 3):
//! errors `e = q_d - q`, magnification `E = F e`, one shunting neuron per tracked state,
//! control law `u = G(q)^+ (q_d_dot + Vs)`, then the motor speed/acceleration limiter (section 3.4).

use crate::kinematics::{Actuation, Tracked, tracked_pseudo_inverse};
use crate::noise::Noise;
use crate::reference::Desired;
use std::f64::consts::{PI, TAU};

/// Shunting model `Vs_dot = -A Vs + (B - Vs) f(E) - (D + Vs) g(E)`, f = max(E, 0), g = max(-E, 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shunting {
    /// Passive decay rate.
    pub a: f64,
    /// Upper bound of the neural activity.
    pub b: f64,
    /// Lower bound (as -D) of the neural activity.
    pub d: f64,
}

impl Shunting {
    /// Advance one neuron over `dt` with its input `e` held. The equation is then linear,
    /// `Vs_dot = -a Vs + a Vinf` with `a = A + |E|`, so the step is exact.
    pub fn step(&self, vs: f64, e: f64, dt: f64) -> f64 {
        let (f, g) = (e.max(0.0), (-e).max(0.0));
        let a = self.a + e.abs();
        if a == 0.0 {
            return vs;
        }
        let v_inf = (self.b * f - self.d * g) / a;
        v_inf + (vs - v_inf) * libm::exp(-a * dt)
    }
}

/// One motor's limits (section 3.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLimit {
    pub max_speed: f64,
    pub max_accel: f64,
}

impl MotorLimit {
    /// `w_k = clamp(clamp(u_cmd, w_{k-1} - amax dt, w_{k-1} + amax dt), -wmax, wmax)`.
    pub fn apply(&self, previous: f64, command: f64, dt: f64) -> f64 {
        let dw = self.max_accel * dt;
        let rate_limited = command.max(previous - dw).min(previous + dw);
        rate_limited.max(-self.max_speed).min(self.max_speed)
    }
}

/// The distance of the position errors, sqrt(e_x^2 + e_y^2): hypot without its scaling (about
/// 50 instructions), which is needed only where the squares overflow or underflow.
pub fn position_error(error: &Tracked) -> f64 {
    let (x, y) = (error[0], error[1]);
    let d = (x * x + y * y).sqrt();
    if d.is_finite() && d > 1e-150 {
        d
    } else {
        libm::hypot(x, y)
    }
}

/// Wrap an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        // The common case (a tracking error), and exactly what the formula below gives.
        return a;
    }
    let w = a - TAU * ((a + PI) / TAU).floor();
    // floor maps a = pi to -pi; the interval is closed at +pi.
    if w <= -PI { w + TAU } else { w }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams {
    pub sphere_radius: f64,
    pub shunting: Shunting,
    /// Magnification factors `F = diag(fx, fy, fpsi, fbeta)`.
    pub magnification: Tracked,
    pub motors: [MotorLimit; 2],
    pub noise_sigma: f64,
}

/// What persists from one sample to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerState {
    pub vs: Tracked,
    pub motor_speed: Actuation,
    /// t_{k-1}; `None` before the first sample (dt_0 = 0).
    pub last_sample: Option<f64>,
    pub noise: Noise,
}

impl ControllerState {
    pub fn new(initial_motor_speed: Actuation, noise_seed: i64) -> Self {
        ControllerState {
            vs: Tracked::zeros(),
            motor_speed: initial_motor_speed,
            last_sample: None,
            noise: Noise::seeded(noise_seed),
        }
    }
}

/// Sample k, computed from the measurement without changing the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub time: f64,
    pub desired: Desired,
    /// True tracking error (no noise), e_psi wrapped.
    pub error: Tracked,
    pub vs: Tracked,
    pub command: Actuation,
    pub motor_speed: Actuation,
    noise_after: Noise,
}

impl ControllerParams {
    pub fn sample(
        &self,
        state: &ControllerState,
        q: &Tracked,
        desired: &Desired,
        time: f64,
    ) -> Sample {
        let dt = state.last_sample.map_or(0.0, |t| (time - t).max(0.0));
        let mut error = desired.q - q;
        error[2] = wrap_angle(error[2]);
        let mut noise = state.noise;
        // Without noise the generator is left alone: the draws would be multiplied by zero.
        let fed_back = if self.noise_sigma == 0.0 {
            error
        } else {
            let (n0, n1) = noise.normal_pair();
            let (n2, n3) = noise.normal_pair();
            error + Tracked::new(n0, n1, n2, n3) * self.noise_sigma
        };
        let magnified = self.magnification.component_mul(&fed_back);
        let vs = Tracked::from_fn(|i, _| self.shunting.step(state.vs[i], magnified[i], dt));
        let command = tracked_pseudo_inverse(q[2], q[3], self.sphere_radius) * (desired.q_dot + vs);
        let motor_speed =
            Actuation::from_fn(|i, _| self.motors[i].apply(state.motor_speed[i], command[i], dt));
        Sample {
            time,
            desired: *desired,
            error,
            vs,
            command,
            motor_speed,
            noise_after: noise,
        }
    }
}

impl ControllerState {
    /// Make sample k the past for sample k+1.
    pub fn commit(&mut self, sample: &Sample) {
        self.vs = sample.vs;
        self.motor_speed = sample.motor_speed;
        self.last_sample = Some(sample.time);
        self.noise = sample.noise_after;
    }
}
