//! The BDF integrator on problems whose solutions are known: a decay, a linear system with
//! eigenvalues -1 and -1e6, Robertson's kinetics against the values of Hairer and Wanner's test set.

use super::*;
use anyhow::bail;

/// f and its exact Jacobian from closures.
struct Closure<F, J> {
    f: F,
    j: J,
}

impl<F: FnMut(f64, &[f64], &mut [f64]), J: FnMut(f64, &[f64], &mut [f64])> Rhs for Closure<F, J> {
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        (self.f)(t, x, dx);
        Ok(())
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64]), J: FnMut(f64, &[f64], &mut [f64])> Jacobian
    for Closure<F, J>
{
    fn jacobian(&mut self, t: f64, x: &[f64], _fx: &[f64], jac: &mut [f64]) -> Result<()> {
        (self.j)(t, x, jac);
        Ok(())
    }
}

fn solve(rhs: &mut dyn Jacobian, x: &mut [f64], t0: f64, t_end: f64, rtol: f64, atol: f64) -> Bdf {
    let mut s = Bdf::new(x.len(), rtol, vec![atol; x.len()]);
    let mut t = t0;
    while t < t_end {
        t = s.step(rhs, t, x, t_end).unwrap();
    }
    assert_eq!(t, t_end, "ends on the end point exactly");
    s
}

#[test]
fn the_error_follows_the_tolerance_on_a_decay() {
    for rtol in [1e-3, 1e-5, 1e-7, 1e-9] {
        let mut rhs = Closure {
            f: |_t, x: &[f64], dx: &mut [f64]| dx[0] = -x[0],
            j: |_t, _x: &[f64], j: &mut [f64]| j[0] = -1.0,
        };
        let mut x = [1.0];
        let s = solve(&mut rhs, &mut x, 0.0, 5.0, rtol, rtol);
        let error = (x[0] - (-5f64).exp()).abs();
        // The global error of a decay from 1 follows the tolerance (a few times it).
        assert!(error < 20.0 * rtol, "rtol {rtol}: {error:e}, {:?}", s.stats);
    }
}

/// x' = A x with A = P diag(-1, -1e6) P^-1, P = [[1, 1], [1, -1]]: the fast mode decays within
/// microseconds, the slow one over seconds.
fn stiff_linear() -> impl Jacobian {
    let (l1, l2) = (-1.0, -1e6);
    let a = [
        0.5 * (l1 + l2),
        0.5 * (l1 - l2),
        0.5 * (l1 - l2),
        0.5 * (l1 + l2),
    ];
    Closure {
        f: move |_t, x: &[f64], dx: &mut [f64]| {
            dx[0] = a[0] * x[0] + a[1] * x[1];
            dx[1] = a[2] * x[0] + a[3] * x[1];
        },
        j: move |_t, _x: &[f64], j: &mut [f64]| j.copy_from_slice(&a),
    }
}

fn stiff_exact(t: f64) -> [f64; 2] {
    // From x(0) = (2, 0): modes (1, 1) e^-t and (1, -1) e^-1e6 t.
    let (s, f) = ((-t).exp(), (-1e6 * t).exp());
    [s + f, s - f]
}

#[test]
fn a_stiff_linear_system_takes_few_steps_and_stays_within_the_tolerance() {
    let mut rhs = stiff_linear();
    let mut x = [2.0, 0.0];
    let mut s = Bdf::new(2, 1e-6, vec![1e-8; 2]);
    let mut t = 0.0;
    for point in [1e-6, 1e-5, 1e-3, 0.1, 0.5, 1.0, 2.0] {
        while t < point {
            t = s.step(&mut rhs, t, &mut x, point).unwrap();
        }
        let exact = stiff_exact(point);
        for i in 0..2 {
            let error = (x[i] - exact[i]).abs();
            assert!(
                error < 1e-5 * exact[i].abs().max(1e-3),
                "x{i} at {point}: {} against {}",
                x[i],
                exact[i]
            );
        }
    }
    // An explicit method needs h < 3.3e-6 throughout: some 600,000 steps to t = 2.
    assert!(s.stats.accepted < 1_000, "{:?}", s.stats);
    assert!(s.stats.jacobians <= 3, "{:?}", s.stats);
    assert!(s.order() > 1, "the order rises on a smooth solution");
}

/// Robertson's chemical kinetics as three ODEs.
fn robertson() -> impl Jacobian {
    Closure {
        f: |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
            dy[2] = 3e7 * y[1] * y[1];
            dy[1] = -dy[0] - dy[2];
        },
        j: |_t, y: &[f64], j: &mut [f64]| {
            j.copy_from_slice(&[
                -0.04,
                1e4 * y[2],
                1e4 * y[1],
                0.04,
                -1e4 * y[2] - 6e7 * y[1],
                -1e4 * y[1],
                0.0,
                6e7 * y[1],
                0.0,
            ]);
        },
    }
}

#[test]
fn robertson_at_its_tolerance_matches_the_reference_solution() {
    // Hairer and Wanner's test set (the reference at t = 40).
    let reference = [
        0.715_827_068_719_380_6,
        9.185_534_764_557_256e-6,
        0.284_163_745_745_854_8,
    ];
    let mut y = [1.0, 0.0, 0.0];
    let s = solve(&mut robertson(), &mut y, 0.0, 40.0, 1e-4, 1e-8);
    for i in 0..3 {
        let relative = (y[i] - reference[i]).abs() / reference[i];
        assert!(
            relative < 2.5e-3,
            "y{} = {} against {} ({relative:e})",
            i + 1,
            y[i],
            reference[i]
        );
    }
    assert!(s.stats.accepted < 200, "{:?}", s.stats);
    // To 1e8 s in a few hundred steps (an explicit method needs millions).
    let mut y = [1.0, 0.0, 0.0];
    let s = solve(&mut robertson(), &mut y, 0.0, 1e8, 1e-4, 1e-8);
    assert!(s.stats.accepted < 1_000, "{:?}", s.stats);
    assert!(
        (y.iter().sum::<f64>() - 1.0).abs() < 1e-6,
        "mass is conserved: {y:?}"
    );
    assert!(y[0] > 0.0 && y[0] < 1e-4, "{y:?}");
}

#[test]
fn the_dense_output_follows_the_solution_inside_a_step() {
    let mut rhs = Closure {
        f: |t: f64, _x: &[f64], dx: &mut [f64]| dx[0] = t.cos(),
        j: |_t, _x: &[f64], j: &mut [f64]| j[0] = 0.0,
    };
    let mut s = Bdf::new(1, 1e-8, vec![1e-8]);
    let mut x = [0.0];
    let mut t = 0.0;
    // A few steps, so that the order is above 1.
    while t < 1.0 {
        let t_old = t;
        t = s.step(&mut rhs, t, &mut x, 1.0).unwrap();
        let mut y = [0.0];
        for f in [0.0, 0.25, 0.5, 0.9, 1.0] {
            let at = t_old + f * (t - t_old);
            s.interpolate(at, &mut y);
            assert!(
                (y[0] - at.sin()).abs() < 1e-6,
                "at {at}: {} ({:?})",
                y[0],
                s.stats
            );
        }
    }
}

#[test]
fn a_restart_starts_again_at_order_one() {
    let mut rhs = stiff_linear();
    let mut x = [2.0, 0.0];
    let mut s = Bdf::new(2, 1e-6, vec![1e-8; 2]);
    let mut t = 0.0;
    while t < 0.5 {
        t = s.step(&mut rhs, t, &mut x, 0.5).unwrap();
    }
    assert!(s.order() > 1);
    // An event moved the state: the history is of another solution.
    x = [1.0, 1.0];
    s.restart();
    t = s.step(&mut rhs, t, &mut x, 1.0).unwrap();
    assert_eq!(s.order(), 1);
    assert!(
        t > 0.5 && (x[0] - (-(t - 0.5)).exp()).abs() < 1e-4,
        "{t}: {x:?}"
    );
}

#[test]
fn a_failing_right_hand_side_stops_the_step() {
    struct Fails;
    impl Rhs for Fails {
        fn derivatives(&mut self, t: f64, _x: &[f64], _dx: &mut [f64]) -> Result<()> {
            bail!("no derivatives at {t}")
        }
    }
    impl Jacobian for Fails {
        fn jacobian(&mut self, _t: f64, _x: &[f64], _fx: &[f64], _jac: &mut [f64]) -> Result<()> {
            Ok(())
        }
    }
    let mut s = Bdf::new(1, 1e-6, vec![1e-6]);
    let e = s.step(&mut Fails, 0.0, &mut [1.0], 1.0).unwrap_err();
    assert_eq!(e.to_string(), "no derivatives at 0");
}

#[test]
fn a_solution_that_blows_up_ends_with_a_step_too_small() {
    let mut rhs = Closure {
        f: |_t, x: &[f64], dx: &mut [f64]| dx[0] = x[0] * x[0],
        j: |_t, x: &[f64], j: &mut [f64]| j[0] = 2.0 * x[0],
    };
    let mut s = Bdf::new(1, 1e-6, vec![1e-6]);
    let mut x = [1.0];
    let mut t = 0.0;
    // x = 1 / (1 - t) blows up at t = 1.
    let e = loop {
        match s.step(&mut rhs, t, &mut x, 2.0) {
            Ok(next) => t = next,
            Err(e) => break e,
        }
    };
    assert!(e.downcast_ref::<StepTooSmall>().is_some(), "{e}");
    assert!((t - 1.0).abs() < 1e-2, "gave up at {t}");
}
