//! The controller's pieces (SPEC section 3) without any FFI.
use proptest::prelude::*;
use sphere_math::controller::*;
use sphere_math::kinematics::{Actuation, Tracked};
use sphere_math::reference::Trajectory;
use std::f64::consts::PI;

const SH: Shunting = Shunting {
    a: 10.0,
    b: 1.0,
    d: 1.0,
};

fn rk4_shunting(s: &Shunting, mut v: f64, e: f64, dt: f64, n: usize) -> f64 {
    let f = |v: f64| -s.a * v + (s.b - v) * e.max(0.0) - (s.d + v) * (-e).max(0.0);
    let h = dt / n as f64;
    for _ in 0..n {
        let k1 = f(v);
        let k2 = f(v + 0.5 * h * k1);
        let k3 = f(v + 0.5 * h * k2);
        let k4 = f(v + h * k3);
        v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    v
}

#[test]
fn exact_shunting_step_matches_a_fine_integration() {
    let s = Shunting {
        a: 10.0,
        b: 1.0,
        d: 2.0,
    };
    for &(v0, e, dt) in &[
        (0.0, 0.3, 0.01),
        (0.5, -4.0, 0.2),
        (-1.5, 7.0, 1.0),
        (0.9, 0.0, 0.5),
    ] {
        let exact = s.step(v0, e, dt);
        let fine = rk4_shunting(&s, v0, e, dt, 20_000);
        assert!(
            (exact - fine).abs() < 1e-12,
            "{v0} {e} {dt}: {exact} vs {fine}"
        );
    }
    assert_eq!(
        Shunting {
            a: 0.0,
            b: 1.0,
            d: 1.0
        }
        .step(0.4, 0.0, 1.0),
        0.4
    );
}

proptest! {
    #[test]
    fn shunting_activity_stays_within_minus_d_and_b(
        inputs in prop::collection::vec((-1e3f64..1e3, 0.0f64..5.0), 1..200),
        a in 0.0f64..50.0, b in 0.0f64..5.0, d in 0.0f64..5.0,
    ) {
        let s = Shunting { a, b, d };
        let mut v = 0.0;
        for (e, dt) in inputs {
            v = s.step(v, e, dt);
            prop_assert!(v >= -d - 1e-12 && v <= b + 1e-12, "v = {}", v);
        }
    }

    #[test]
    fn limiter_respects_rate_and_speed(
        commands in prop::collection::vec((-100.0f64..100.0, 0.0f64..0.5), 1..200),
        max_speed in 0.0f64..10.0, max_accel in 0.0f64..10.0, w0 in -1.0f64..1.0,
    ) {
        let m = MotorLimit { max_speed, max_accel };
        let mut w = w0.clamp(-max_speed, max_speed);
        for (u, dt) in commands {
            let next = m.apply(w, u, dt);
            prop_assert!(next.abs() <= max_speed);
            prop_assert!((next - w).abs() <= max_accel * dt + 1e-12);
            w = next;
        }
    }

    #[test]
    fn wrapped_angles_lie_in_minus_pi_to_pi(a in -1e6f64..1e6) {
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI);
        prop_assert!(((a - w) / (2.0 * PI)).round() * 2.0 * PI - (a - w) < 1e-6);
    }
}

#[test]
fn wrap_angle_edges() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
}

fn params(r: f64) -> ControllerParams {
    ControllerParams {
        sphere_radius: r,
        shunting: SH,
        magnification: Tracked::new(1.5, 1.5, 1.0, 5.0),
        motors: [
            MotorLimit {
                max_speed: 30.0,
                max_accel: 1e9,
            },
            MotorLimit {
                max_speed: 10.0,
                max_accel: 1e9,
            },
        ],
        noise_sigma: 0.0,
    }
}

#[test]
fn zero_error_commands_the_feed_forward() {
    let r = 0.3;
    let paths = [
        Trajectory::Line {
            x0: 0.0,
            y0: 0.0,
            heading: 0.785,
            speed: 0.3,
        },
        Trajectory::Circle {
            cx: 0.0,
            cy: 0.0,
            radius: 2.0,
            rate: 0.15,
            phase: 0.0,
        },
        Trajectory::Circle {
            cx: 1.0,
            cy: 0.0,
            radius: 1.0,
            rate: -0.3,
            phase: 1.0,
        },
    ];
    for path in paths {
        let p = params(r);
        let mut state = ControllerState::new(Actuation::zeros(), 1);
        for k in 0..5 {
            let t = k as f64 * 0.7;
            let d = path.at(t, r);
            let s = p.sample(&state, &d.q, &d, t);
            assert!(s.error.norm() < 1e-15);
            let ff = path.feed_forward(r);
            assert!(
                (s.command - ff).norm() < 1e-12,
                "{path:?}: {} vs {}",
                s.command,
                ff
            );
            state.commit(&s);
        }
    }
}

#[test]
fn first_sample_outputs_the_initial_motor_speeds() {
    let mut p = params(0.3);
    p.motors = [
        MotorLimit {
            max_speed: 3.0,
            max_accel: 5.0,
        },
        MotorLimit {
            max_speed: 1.0,
            max_accel: 2.0,
        },
    ];
    let path = Trajectory::Line {
        x0: 0.0,
        y0: 0.0,
        heading: 0.0,
        speed: 0.3,
    };
    let state = ControllerState::new(Actuation::new(0.5, -0.2), 1);
    let d = path.at(0.0, 0.3);
    let s = p.sample(&state, &Tracked::new(1.0, 1.0, 0.0, 0.0), &d, 0.0);
    assert_eq!(s.motor_speed, Actuation::new(0.5, -0.2));
    assert_eq!(s.vs, Tracked::zeros());
}

#[test]
fn noise_is_reproducible_and_normal() {
    use sphere_math::noise::Noise;
    let mut a = Noise::seeded(7);
    let mut b = Noise::seeded(7);
    let draws: Vec<f64> = (0..50_000)
        .flat_map(|_| {
            let (x, y) = a.normal_pair();
            assert_eq!((x, y), b.normal_pair());
            [x, y]
        })
        .collect();
    let n = draws.len() as f64;
    let mean = draws.iter().sum::<f64>() / n;
    let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    assert!(
        mean.abs() < 0.02 && (var - 1.0).abs() < 0.02,
        "mean {mean} var {var}"
    );
    assert_ne!(
        Noise::seeded(1).normal_pair(),
        Noise::seeded(2).normal_pair()
    );
}
