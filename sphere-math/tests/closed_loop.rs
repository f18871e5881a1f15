//! The paper's claims on the model-level closed loop (SPEC section 6).
use sphere_math::scenario::{MOTORS, Metrics, STEP, scenario, simulate};

fn run(name: &str) -> Metrics {
    let s = scenario(name).expect("scenario");
    let m = Metrics::of(&simulate(&s, STEP), &s.trajectory);
    eprintln!("{name}: {m:?}");
    m
}

fn assert_motors_within_limits(m: &Metrics) {
    let tol = 1e-9;
    assert!(m.max_abs_motor1_speed <= MOTORS[0].max_speed + tol);
    assert!(m.max_abs_motor2_speed <= MOTORS[1].max_speed + tol);
    assert!(m.max_abs_motor1_accel <= MOTORS[0].max_accel + tol);
    assert!(m.max_abs_motor2_accel <= MOTORS[1].max_accel + tol);
}

#[test]
fn line_meets_the_papers_claims() {
    let m = run("line");
    assert!(m.steady_max_position_error < 0.035, "{m:?}");
    assert_motors_within_limits(&m);
}

#[test]
fn circle_meets_the_papers_claims() {
    let m = run("circle");
    assert!(m.steady_max_position_error < 0.03, "{m:?}");
    assert_motors_within_limits(&m);
}

#[test]
fn noisy_runs_stay_bounded() {
    for name in ["line-noise", "circle-noise"] {
        let m = run(name);
        assert!(m.values().iter().all(|v| v.is_finite()));
        assert!(m.steady_max_position_error < 0.5, "{name}: {m:?}");
        assert_motors_within_limits(&m);
    }
}
