//! An independent reference solution of the plant ODE: adaptive Dormand-Prince 5(4) integration,
//! used to check the exact step (tests, accuracy benchmarks).

use crate::kinematics::{Config, Hold, rate};

const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Integrate `p_dot = J(p) u + slip` over `h` with the inputs held, to the given tolerance.
pub fn integrate(p0: &Config, hold: &Hold, radius: f64, beta_max: f64, h: f64, tol: f64) -> Config {
    let f = |p: &Config| rate(p, hold, radius, beta_max);
    let mut p = *p0;
    let mut t = 0.0;
    let mut dt = h;
    while t < h {
        dt = dt.min(h - t);
        let mut k = [Config::zeros(); 7];
        k[0] = f(&p);
        for s in 1..7 {
            let mut y = p;
            for (j, kj) in k.iter().enumerate().take(s) {
                y += kj * (A[s][j] * dt);
            }
            k[s] = f(&y);
        }
        let mut high = p;
        let mut err = Config::zeros();
        for s in 0..7 {
            high += k[s] * (B5[s] * dt);
            err += k[s] * ((B5[s] - B4[s]) * dt);
        }
        let scale = err
            .iter()
            .zip(p.iter())
            .map(|(e, y)| e.abs() / (tol * (1.0 + y.abs())))
            .fold(0.0, f64::max);
        if scale <= 1.0 {
            t += dt;
            p = high;
        }
        dt *= (0.9 * libm::pow(scale.max(1e-10), -0.2)).clamp(0.2, 5.0);
    }
    p
}
