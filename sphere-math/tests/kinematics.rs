//! The exact zero-order-hold step against an independent ODE solution (SPEC section 2).

// Tests compare against the platform's own math library.
#![allow(clippy::disallowed_methods)]
use nalgebra::Matrix4x2;
use sphere_math::kinematics::*;
use sphere_math::ode::integrate;
use sphere_math::reference::Trajectory;

const R: f64 = 0.3;
const BETA_MAX: f64 = 1.2;

/// Time-varying inputs, sampled and held at each step start.
fn sine_inputs(t: f64) -> Hold {
    Hold {
        u1: 0.5 + 2.0 * (0.5 * t).sin(),
        u2: 0.1 * (0.3 * t).sin(),
        slip_vx: 0.0,
        slip_vy: 0.0,
    }
}

/// Max position error of the exact step against the DP5(4) reference at tolerance 1e-12.
fn position_error(h: f64, duration: f64, p0: Config, inputs: impl Fn(f64) -> Hold) -> f64 {
    let n = (duration / h).round() as usize;
    let mut exact = CompensatedConfig::new(p0);
    let mut reference = CompensatedConfig::new(p0);
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let hold = inputs(k as f64 * h);
        advance(&mut exact, &hold, R, BETA_MAX, h);
        let r0 = reference.value();
        let r1 = integrate(&r0, &hold, R, BETA_MAX, h, 1e-12);
        reference.add(&(r1 - r0));
        let (e, r) = (exact.value(), reference.value());
        worst = worst.max((e[0] - r[0]).hypot(e[1] - r[1]));
    }
    worst
}

#[test]
fn exact_step_matches_reference_at_every_step_size() {
    let p0 = Config::new(0.1, -0.2, 1e3, 0.05, 0.0);
    for h in [1e-4, 1e-3, 1e-2, 0.1] {
        let err = position_error(h, 60.0, p0, sine_inputs);
        eprintln!("h = {h}: max position error {err:e} m");
        assert!(err <= 1e-9, "h = {h}: {err:e}");
    }
}

#[test]
fn beta_stops_at_the_mechanical_stop_and_holds() {
    let mut p = CompensatedConfig::new(Config::new(0.0, 0.0, 0.0, 1.0, 0.0));
    let hold = Hold {
        u1: 1.0,
        u2: 0.5,
        ..Hold::default()
    };
    // beta reaches 1.2 at t = 0.4 inside the second 0.3 s step.
    for _ in 0..10 {
        advance(&mut p, &hold, R, BETA_MAX, 0.3);
    }
    let v = p.value();
    assert_eq!(v[3], BETA_MAX);
    // psi: closed form up to the stop, then u1 sin(beta_max) per second.
    let psi_at_stop = -(1.0 / 0.5) * ((BETA_MAX).cos() - 1.0f64.cos());
    let expected = psi_at_stop + (3.0 - 0.4) * BETA_MAX.sin();
    assert!((v[2] - expected).abs() < 1e-13, "{} vs {expected}", v[2]);
    // Against the ODE with the same stop rule.
    let err = position_error(0.05, 6.0, Config::new(0.0, 0.0, 0.0, 1.0, 0.0), |_| hold);
    assert!(err < 1e-9, "{err:e}");
    // Driving back out of the stop works at once.
    advance(
        &mut p,
        &Hold {
            u1: 1.0,
            u2: -0.5,
            ..Hold::default()
        },
        R,
        BETA_MAX,
        0.2,
    );
    assert!((p.value()[3] - 1.1).abs() < 1e-14);
    // And the lower stop.
    let mut q = CompensatedConfig::new(Config::zeros());
    advance(
        &mut q,
        &Hold {
            u1: 0.0,
            u2: -2.0,
            ..Hold::default()
        },
        R,
        BETA_MAX,
        1.0,
    );
    assert_eq!(q.value()[3], -BETA_MAX);
}

#[test]
fn psi_closed_form_is_smooth_as_u2_goes_to_zero() {
    // Series of u1 * integral of sin(beta0 + u2 s) ds over [0, h]: exact to ~1e-20 for |u2 h| <= 1e-4.
    let (beta0, u1, h) = (0.4f64, 2.0, 0.1);
    let series = |u2: f64| {
        let (sb, cb) = beta0.sin_cos();
        u1 * (h * sb + u2 * h * h / 2.0 * cb
            - u2 * u2 * h.powi(3) / 6.0 * sb
            - u2.powi(3) * h.powi(4) / 24.0 * cb)
    };
    let p0 = Config::new(0.0, 0.0, 0.3, beta0, 0.0);
    for u2 in [1e-3, 1e-6, 1e-9, 1e-12, 0.0, -1e-12, -1e-5] {
        let d = step_increment(
            &p0,
            &Hold {
                u1,
                u2,
                ..Hold::default()
            },
            R,
            BETA_MAX,
            h,
        )[2];
        assert!(
            (d - series(u2)).abs() < 1e-16,
            "u2 = {u2}: {d} vs {}",
            series(u2)
        );
    }
}

#[test]
fn slip_adds_to_the_centre_velocity() {
    let mut p = CompensatedConfig::new(Config::zeros());
    advance(
        &mut p,
        &Hold {
            slip_vx: 0.2,
            slip_vy: -0.1,
            ..Hold::default()
        },
        R,
        BETA_MAX,
        2.0,
    );
    let v = p.value();
    assert!((v[0] - 0.4).abs() < 1e-15 && (v[1] + 0.2).abs() < 1e-15);
}

fn open_loop_error(path: Trajectory, h: f64, duration: f64) -> f64 {
    let d0 = path.at(0.0, R);
    let mut p = CompensatedConfig::new(Config::new(d0.q[0], d0.q[1], d0.q[2], d0.q[3], 0.0));
    let u = path.feed_forward(R);
    let hold = Hold {
        u1: u[0],
        u2: u[1],
        ..Hold::default()
    };
    let n = (duration / h).round() as usize;
    let mut worst: f64 = 0.0;
    for k in 1..=n {
        advance(&mut p, &hold, R, BETA_MAX, h);
        let d = path.at(k as f64 * h, R);
        let v = p.value();
        worst = worst
            .max((v[0] - d.q[0]).hypot(v[1] - d.q[1]))
            .max((v[2] - d.q[2]).abs());
    }
    worst
}

#[test]
fn feed_forward_reproduces_both_references() {
    let line = Trajectory::Line {
        x0: 1.0,
        y0: -2.0,
        heading: 0.7,
        speed: 0.3,
    };
    let ccw = Trajectory::Circle {
        cx: 0.5,
        cy: 0.0,
        radius: 2.0,
        rate: 0.15,
        phase: 0.3,
    };
    let cw = Trajectory::Circle {
        cx: 0.0,
        cy: 1.0,
        radius: 1.5,
        rate: -0.2,
        phase: 2.0,
    };
    for (name, path) in [("line", line), ("ccw circle", ccw), ("cw circle", cw)] {
        for h in [0.01, 0.1] {
            let err = open_loop_error(path, h, 60.0);
            assert!(err < 1e-9, "{name} h = {h}: {err:e}");
        }
    }
}

#[test]
fn circle_lean_satisfies_tan_beta_equals_r_over_rp() {
    for (rp, rate) in [(2.0, 0.15), (0.8, -0.4)] {
        let c = Trajectory::Circle {
            cx: 0.0,
            cy: 0.0,
            radius: rp,
            rate,
            phase: 0.0,
        };
        let beta = c.at(0.0, R).q[3];
        assert!((beta.tan().abs() - R / rp).abs() < 1e-15);
        assert_eq!(beta.signum(), rate.signum());
    }
}

#[test]
fn pseudo_inverse_matches_svd_and_columns_are_orthogonal() {
    for &(psi, beta) in &[(0.0, 0.0), (1.0, 0.3), (-2.5, -1.1), (40.0, 1.5)] {
        let g: Matrix4x2<f64> = tracked_jacobian(psi, beta, R);
        let gtg = g.transpose() * g;
        assert!(gtg[(0, 1)].abs() < 1e-15, "columns orthogonal");
        let svd = g.pseudo_inverse(1e-14).unwrap();
        let closed = tracked_pseudo_inverse(psi, beta, R);
        assert!((svd - closed).abs().max() < 1e-13, "psi {psi} beta {beta}");
    }
}

#[test]
fn absurd_inputs_take_bounded_work() {
    // Once looped for ceil(u1 h) panels: 1e305 of them. Now capped; the result is only finite or not.
    let p = Config::new(0.0, 0.0, 1.0, 0.2, 0.0);
    for u1 in [1e300, -1e300, f64::MAX] {
        let d = step_increment(
            &p,
            &Hold {
                u1,
                u2: 0.5,
                ..Hold::default()
            },
            R,
            BETA_MAX,
            0.5,
        );
        assert_eq!(d[3], 0.25, "beta is still exact");
    }
}
