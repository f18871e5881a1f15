//! Numerical edge cases through the FMU: the stop, extreme step sizes, many turns, u2 near zero,
//! inputs that would overflow. Expected values are closed forms written out here.

// Tests compare against the platform's own math library.
#![allow(clippy::disallowed_methods)]
use fmi_export::fmi2::ffi::fmi2Status::*;
use fmi_export::fmi2::testkit::Slave;
use fmu_plant::SpherePlant;

type S = Slave<SpherePlant>;
const R: f64 = 0.3;
const BETA_MAX: f64 = 1.2;

fn plant(beta0: f64) -> S {
    let s = S::new("edge");
    assert_eq!(s.set("beta0", beta0), fmi2OK);
    assert_eq!(s.initialize(0.0), fmi2OK);
    s
}

fn drive(s: &S, u1: f64, u2: f64) {
    let vrs = [S::vr("motor1_speed"), S::vr("motor2_speed")];
    assert_eq!(s.set_real(&vrs, &[u1, u2]), fmi2OK);
}

fn pose(s: &S) -> [f64; 5] {
    ["x", "y", "psi", "beta", "phi"].map(|n| s.get(n))
}

/// beta constant, psi0 = 0, from the origin: psi = w t with w = u1 sin beta, and the centre runs on
/// a circle: x = R u1 cos(beta) (1 - cos w t) / w, y = -R u1 cos(beta) sin(w t) / w.
fn circle(u1: f64, beta: f64, t: f64) -> [f64; 3] {
    let w = u1 * beta.sin();
    let a = R * u1 * beta.cos() / w;
    [a * (1.0 - (w * t).cos()), -a * (w * t).sin(), w * t]
}

fn run(s: &S, t0: f64, h: f64, n: usize) -> f64 {
    for k in 0..n {
        assert_eq!(
            s.do_step(t0 + k as f64 * h, h),
            fmi2OK,
            "{}",
            s.last_message()
        );
    }
    t0 + n as f64 * h
}

#[test]
fn beta_driven_to_the_stop_is_held_there() {
    let s = plant(0.0);
    drive(&s, 1.0, 0.5);
    let t = run(&s, 0.0, 0.01, 1000);
    assert_eq!(s.get("beta"), BETA_MAX, "exactly at the stop");
    // Held at the stop for 1 s, psi turns by u1 sin(beta_max).
    let psi = s.get("psi");
    let t = run(&s, t, 0.01, 100);
    assert!((s.get("psi") - psi - BETA_MAX.sin()).abs() < 1e-12);
    assert_eq!(s.get("beta"), BETA_MAX);
    // Driving back leaves the stop at once, at the commanded rate.
    drive(&s, 1.0, -0.5);
    run(&s, t, 0.01, 100);
    assert!((s.get("beta") - (BETA_MAX - 0.5)).abs() < 1e-14);
    // And the other stop.
    drive(&s, 1.0, -5.0);
    run(&s, t + 1.0, 0.01, 100);
    assert_eq!(s.get("beta"), -BETA_MAX);
}

#[test]
fn huge_and_tiny_steps_follow_the_closed_form() {
    let (u1, beta) = (2.0, 0.3);
    for (h, n) in [
        (1e-12, 1000),
        (1e-9, 1000),
        (1e-6, 1000),
        (0.1, 100),
        (10.0, 10),
        (1e3, 3),
        (1e6, 1),
    ] {
        let s = plant(beta);
        drive(&s, u1, 0.0);
        let t = run(&s, 0.0, h, n);
        let [x, y, psi] = circle(u1, beta, t);
        let p = pose(&s);
        let tolerance = 1e-12 * (1.0 + psi.abs());
        assert!((p[0] - x).abs() < tolerance, "h = {h}: x {} vs {x}", p[0]);
        assert!((p[1] - y).abs() < tolerance, "h = {h}: y {} vs {y}", p[1]);
        assert!(
            (p[2] - psi).abs() <= 1e-14 * psi.abs(),
            "h = {h}: psi {} vs {psi}",
            p[2]
        );
        assert!((p[4] - u1 * t).abs() <= 1e-15 * u1 * t, "h = {h}: phi");
    }
}

#[test]
fn a_huge_step_through_the_stop_equals_small_steps() {
    // One step of 1000 s that drives beta into the stop after 2.4 s, against 10^5 steps of 0.01 s.
    let one = plant(0.0);
    drive(&one, 1.0, 0.5);
    run(&one, 0.0, 1000.0, 1);
    let many = plant(0.0);
    drive(&many, 1.0, 0.5);
    run(&many, 0.0, 0.01, 100_000);
    let (a, b) = (pose(&one), pose(&many));
    assert_eq!(a[3], BETA_MAX);
    for i in 0..5 {
        assert!(
            (a[i] - b[i]).abs() < 1e-9 * (1.0 + b[i].abs()),
            "{i}: {} vs {}",
            a[i],
            b[i]
        );
    }
}

#[test]
fn psi_after_many_turns_stays_accurate() {
    // 1e5 s at psi_dot = 2 sin(0.3): about 59,100 rad (9,400 turns) in 10^6 steps.
    let (u1, beta) = (2.0, 0.3);
    let s = plant(beta);
    drive(&s, u1, 0.0);
    let t = run(&s, 0.0, 0.1, 1_000_000);
    let [x, y, psi] = circle(u1, beta, t);
    let p = pose(&s);
    assert!((p[2] - psi).abs() < 1e-9, "psi {} vs {psi}", p[2]);
    assert!(
        (p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9,
        "({}, {}) vs ({x}, {y})",
        p[0],
        p[1]
    );
}

#[test]
fn u2_near_zero_is_continuous() {
    let straight = plant(0.4);
    drive(&straight, 1.5, 0.0);
    run(&straight, 0.0, 0.01, 500);
    let reference = pose(&straight);
    for u2 in [1e-300, 5e-324, 1e-15, -1e-15, 1e-12] {
        let s = plant(0.4);
        drive(&s, 1.5, u2);
        run(&s, 0.0, 0.01, 500);
        let p = pose(&s);
        for i in 0..5 {
            assert!(p[i].is_finite());
            // The lean moves by u2 t at most; everything else by O(u2).
            assert!(
                (p[i] - reference[i]).abs() < 1e-10 + 10.0 * u2.abs(),
                "u2 = {u2}: {i}"
            );
        }
    }
}

#[test]
fn inputs_that_would_overflow_are_refused_and_the_outputs_stay_finite() {
    let s = plant(0.3);
    drive(&s, 1.0, 0.0);
    run(&s, 0.0, 0.01, 10);
    let before = pose(&s);
    drive(&s, f64::MAX, 0.0);
    assert_eq!(s.do_step(0.1, 1e10), fmi2Error);
    assert!(
        s.last_message().contains("non-finite"),
        "{}",
        s.last_message()
    );
    assert_eq!(pose(&s), before, "nothing published from the refused step");
    assert_eq!(s.reset(), fmi2OK);
}
