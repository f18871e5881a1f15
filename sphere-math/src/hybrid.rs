//! The plant as a hybrid ODE, the form a Model Exchange solver integrates (issue 13's export side):
//! `p_dot = J(p) u_eff + slip`, with the lean stop as a discrete mode held between events instead
//! of a test on beta at every evaluation (which would chatter at the stop).
//!
//! - `Free`: `u_eff = u`. Event indicators `beta_max - beta` (reaching the upper stop) and
//!   `beta + beta_max` (the lower one).
//! - `AtUpperStop` / `AtLowerStop`: beta is held at the stop and `u2` has no effect (`u_eff = [u1, 0]`).
//!   The indicator of the stop becomes the drive itself (`u2`, resp. `-u2`): it changes sign when
//!   the drive reverses, and the mode is left then.
//!
//! [`update_mode`] is the event iteration: it returns the mode and the lean after an event.

use crate::kinematics::{Actuation, Config, Hold, jacobian};
use crate::trig::sin_cos;
use nalgebra::{Matrix5, Matrix5x4};

/// The lean stop's discrete state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LeanMode {
    #[default]
    Free,
    AtUpperStop,
    AtLowerStop,
}

impl LeanMode {
    /// The steering rate that takes effect in this mode.
    fn effective_u2(self, u2: f64) -> f64 {
        match self {
            LeanMode::Free => u2,
            LeanMode::AtUpperStop | LeanMode::AtLowerStop => 0.0,
        }
    }
}

/// `p_dot` in the given mode.
pub fn derivatives(p: &Config, hold: &Hold, mode: LeanMode, radius: f64) -> Config {
    let u = Actuation::new(hold.u1, mode.effective_u2(hold.u2));
    let mut v = jacobian(p[2], p[3], radius) * u;
    v[0] += hold.slip_vx;
    v[1] += hold.slip_vy;
    v
}

/// `d p_dot / d p` (5 x 5): only psi and beta enter `J`.
pub fn state_jacobian(p: &Config, hold: &Hold, mode: LeanMode, radius: f64) -> Matrix5<f64> {
    let (sp, cp) = sin_cos(p[2]);
    let (sb, cb) = sin_cos(p[3]);
    let (u1, u2) = (hold.u1, mode.effective_u2(hold.u2));
    let mut m = Matrix5::zeros();
    // x_dot = R sp cb u1 + R cp u2
    m[(0, 2)] = radius * (cp * cb * u1 - sp * u2);
    m[(0, 3)] = -radius * sp * sb * u1;
    // y_dot = -R cp cb u1 + R sp u2
    m[(1, 2)] = radius * (sp * cb * u1 + cp * u2);
    m[(1, 3)] = radius * cp * sb * u1;
    // psi_dot = sb u1
    m[(2, 3)] = cb * u1;
    m
}

/// `d p_dot / d [u1, u2, slip_vx, slip_vy]` (5 x 4).
pub fn input_jacobian(p: &Config, mode: LeanMode, radius: f64) -> Matrix5x4<f64> {
    let j = jacobian(p[2], p[3], radius);
    let mut m = Matrix5x4::zeros();
    m.fixed_view_mut::<5, 1>(0, 0).copy_from(&j.column(0));
    if mode == LeanMode::Free {
        m.fixed_view_mut::<5, 1>(0, 1).copy_from(&j.column(1));
    }
    m[(0, 2)] = 1.0;
    m[(1, 3)] = 1.0;
    m
}

/// The two event indicators of the mode (see the module text); an event is a sign change.
pub fn event_indicators(p: &Config, hold: &Hold, mode: LeanMode, beta_max: f64) -> [f64; 2] {
    let beta = p[3];
    match mode {
        LeanMode::Free => [beta_max - beta, beta + beta_max],
        LeanMode::AtUpperStop => [hold.u2, beta + beta_max],
        LeanMode::AtLowerStop => [beta_max - beta, -hold.u2],
    }
}

/// Event iteration: the mode (and the lean, put exactly on a stop that was reached or crossed)
/// after an event at configuration `p` with inputs `hold`. Stable: applying it twice changes nothing.
pub fn update_mode(p: &Config, hold: &Hold, mode: LeanMode, beta_max: f64) -> (LeanMode, f64) {
    let (beta, u2) = (p[3], hold.u2);
    let mut mode = mode;
    let mut beta_new = beta;
    // At most two passes: leaving a stop, then (never in the same instant) reaching the other.
    for _ in 0..2 {
        let next = match mode {
            LeanMode::AtUpperStop if u2 < 0.0 => LeanMode::Free,
            LeanMode::AtLowerStop if u2 > 0.0 => LeanMode::Free,
            LeanMode::Free if beta_new >= beta_max && u2 > 0.0 => LeanMode::AtUpperStop,
            LeanMode::Free if beta_new <= -beta_max && u2 < 0.0 => LeanMode::AtLowerStop,
            m => m,
        };
        beta_new = match next {
            LeanMode::AtUpperStop => beta_max,
            LeanMode::AtLowerStop => -beta_max,
            // Overshot while the drive already turned back: back onto the stop, free to leave.
            LeanMode::Free => beta_new.clamp(-beta_max, beta_max),
        };
        if next == mode {
            break;
        }
        mode = next;
    }
    (mode, beta_new)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{CompensatedConfig, advance};

    const R: f64 = 0.3;
    const BETA_MAX: f64 = 1.2;

    fn hold(u1: f64, u2: f64) -> Hold {
        Hold {
            u1,
            u2,
            slip_vx: 0.05,
            slip_vy: -0.02,
        }
    }

    #[test]
    fn jacobians_match_central_differences() {
        let modes = [LeanMode::Free, LeanMode::AtUpperStop, LeanMode::AtLowerStop];
        for (i, mode) in modes.into_iter().enumerate() {
            let p = Config::new(0.3, -1.1, 0.7 + i as f64, 0.4 - 0.3 * i as f64, 2.0);
            let h = hold(1.3, -0.4);
            let eps = 1e-6;
            let a = state_jacobian(&p, &h, mode, R);
            for k in 0..5 {
                let mut hi = p;
                let mut lo = p;
                hi[k] += eps;
                lo[k] -= eps;
                let fd =
                    (derivatives(&hi, &h, mode, R) - derivatives(&lo, &h, mode, R)) / (2.0 * eps);
                assert!((a.column(k) - fd).amax() < 1e-8, "{mode:?} d/dp{k}");
            }
            let b = input_jacobian(&p, mode, R);
            let inputs = [h.u1, h.u2, h.slip_vx, h.slip_vy];
            let with = |v: [f64; 4]| Hold {
                u1: v[0],
                u2: v[1],
                slip_vx: v[2],
                slip_vy: v[3],
            };
            for k in 0..4 {
                let (mut hi, mut lo) = (inputs, inputs);
                hi[k] += eps;
                lo[k] -= eps;
                let fd = (derivatives(&p, &with(hi), mode, R)
                    - derivatives(&p, &with(lo), mode, R))
                    / (2.0 * eps);
                assert!((b.column(k) - fd).amax() < 1e-8, "{mode:?} d/du{k}");
            }
        }
    }

    #[test]
    fn the_mode_changes_only_at_real_events_and_is_stable() {
        let at = |beta: f64| Config::new(0.0, 0.0, 0.0, beta, 0.0);
        use LeanMode::*;
        assert_eq!(
            update_mode(&at(1.2), &hold(1.0, 0.5), Free, BETA_MAX),
            (AtUpperStop, 1.2)
        );
        assert_eq!(
            update_mode(&at(1.2000001), &hold(1.0, 0.5), Free, BETA_MAX),
            (AtUpperStop, 1.2)
        );
        assert_eq!(
            update_mode(&at(1.2), &hold(1.0, -0.5), AtUpperStop, BETA_MAX),
            (Free, 1.2)
        );
        assert_eq!(
            update_mode(&at(1.2), &hold(1.0, 0.0), AtUpperStop, BETA_MAX),
            (AtUpperStop, 1.2)
        );
        assert_eq!(
            update_mode(&at(-1.2), &hold(1.0, -0.1), Free, BETA_MAX),
            (AtLowerStop, -1.2)
        );
        assert_eq!(
            update_mode(&at(-1.2), &hold(1.0, 0.1), AtLowerStop, BETA_MAX),
            (Free, -1.2)
        );
        assert_eq!(
            update_mode(&at(0.3), &hold(1.0, 0.1), Free, BETA_MAX),
            (Free, 0.3)
        );
        for (beta, u2, mode) in [
            (1.2, 0.5, Free),
            (1.2, -0.5, AtUpperStop),
            (-1.3, -0.2, Free),
        ] {
            let (m1, b1) = update_mode(&at(beta), &hold(1.0, u2), mode, BETA_MAX);
            assert_eq!(update_mode(&at(b1), &hold(1.0, u2), m1, BETA_MAX), (m1, b1));
        }
        // At the stop with the drive pushing, nothing moves the lean: no chattering.
        let d = derivatives(&at(1.2), &hold(1.0, 0.5), AtUpperStop, R);
        assert_eq!(d[3], 0.0);
        assert!(event_indicators(&at(1.2), &hold(1.0, 0.5), AtUpperStop, BETA_MAX)[0] > 0.0);
    }

    /// Classical RK4 with the event located by bisection on the indicators: a small hybrid
    /// integrator, independent of the exact step it is checked against.
    fn integrate_hybrid(
        p: &mut Config,
        mode: &mut LeanMode,
        h: &Hold,
        tau: f64,
        n: usize,
    ) -> Vec<f64> {
        let rk4 = |p: &Config, m: LeanMode, dt: f64| {
            let f = |q: &Config| derivatives(q, h, m, R);
            let k1 = f(p);
            let k2 = f(&(p + k1 * (dt / 2.0)));
            let k3 = f(&(p + k2 * (dt / 2.0)));
            let k4 = f(&(p + k3 * dt));
            p + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
        };
        let mut events = Vec::new();
        let dt = tau / n as f64;
        let mut t = 0.0;
        while t < tau - 1e-15 {
            let step = dt.min(tau - t);
            let z0 = event_indicators(p, h, *mode, BETA_MAX);
            let next = rk4(p, *mode, step);
            let z1 = event_indicators(&next, h, *mode, BETA_MAX);
            let crossed = (0..2).any(|i| z0[i] > 0.0 && z1[i] <= 0.0);
            if crossed {
                let (mut lo, mut hi) = (0.0, step);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    let z = event_indicators(&rk4(p, *mode, mid), h, *mode, BETA_MAX);
                    if (0..2).any(|i| z0[i] > 0.0 && z[i] <= 0.0) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                *p = rk4(p, *mode, hi);
                t += hi;
                events.push(t);
                let (m, beta) = update_mode(p, h, *mode, BETA_MAX);
                *mode = m;
                p[3] = beta;
            } else {
                *p = next;
                t += step;
            }
        }
        events
    }

    #[test]
    fn the_hybrid_ode_reproduces_the_exact_step_through_the_stop() {
        // Lean from 1.0 at 0.2 rad/s for 3 s: the stop at 1.2 is reached at t = 1 s, then held;
        // then the drive reverses for 2 s and the lean leaves the stop at once.
        let p0 = Config::new(0.5, -0.2, 0.3, 1.0, 0.0);
        let pieces = [
            (hold(1.5, 0.2), 3.0, Some(1.0)),
            (hold(1.5, -0.3), 2.0, None),
        ];
        let mut exact = CompensatedConfig::new(p0);
        let mut p = p0;
        let (mut mode, _) = update_mode(&p, &pieces[0].0, LeanMode::Free, BETA_MAX);
        for (h, tau, event) in pieces {
            // A new input is an event too: the mode is updated before integrating.
            let (m, beta) = update_mode(&p, &h, mode, BETA_MAX);
            mode = m;
            p[3] = beta;
            let events = integrate_hybrid(&mut p, &mut mode, &h, tau, 3000);
            advance(&mut exact, &h, R, BETA_MAX, tau);
            match event {
                Some(at) => {
                    assert_eq!(events.len(), 1, "{events:?}");
                    assert!(
                        (events[0] - at).abs() < 1e-9,
                        "stop reached at {}",
                        events[0]
                    );
                    assert_eq!(mode, LeanMode::AtUpperStop);
                }
                None => {
                    assert!(events.is_empty(), "{events:?}");
                    assert_eq!(mode, LeanMode::Free);
                }
            }
            let e = exact.value();
            assert!((p - e).amax() < 1e-9, "hybrid {p:?} exact {e:?}");
        }
    }
}
