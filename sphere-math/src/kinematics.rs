//! The rolling kinematics of the pendulum-driven sphere (SPEC section 2):
//! `p_dot = J(p) u`, `p = [x, y, psi, beta, phi]`, `u = [phi_dot, beta_dot]`.

use crate::trig::{sin_cos, small_sin_cos, tiny_sin_cos};
use nalgebra::{Matrix2x4, Matrix4x2, Matrix5x2, Vector2, Vector4, Vector5};

/// Configuration `[x, y, psi, beta, phi]`.
pub type Config = Vector5<f64>;
/// Tracked states `[x, y, psi, beta]`.
pub type Tracked = Vector4<f64>;
/// Actuation `[u1, u2] = [phi_dot, beta_dot]`.
pub type Actuation = Vector2<f64>;

/// The Jacobian `J(p)` of the kinematic model (depends on psi and beta only).
pub fn jacobian(psi: f64, beta: f64, radius: f64) -> Matrix5x2<f64> {
    let (sp, cp) = sin_cos(psi);
    let (sb, cb) = sin_cos(beta);
    Matrix5x2::new(
        radius * sp * cb,
        radius * cp,
        -radius * cp * cb,
        radius * sp,
        sb,
        0.0,
        0.0,
        1.0,
        1.0,
        0.0,
    )
}

/// `G(q)`: the first four rows of `J`, mapping actuation to the tracked states' rates.
pub fn tracked_jacobian(psi: f64, beta: f64, radius: f64) -> Matrix4x2<f64> {
    jacobian(psi, beta, radius).fixed_rows::<4>(0).into_owned()
}

/// Moore-Penrose pseudo-inverse of `G`. Its columns are orthogonal, so
/// `G^+ = diag(1 / (R^2 cos^2 beta + sin^2 beta), 1 / (1 + R^2)) G^T`.
pub fn tracked_pseudo_inverse(psi: f64, beta: f64, radius: f64) -> Matrix2x4<f64> {
    let (sp, cp) = sin_cos(psi);
    let (sb, cb) = sin_cos(beta);
    let r2 = radius * radius;
    let n1 = 1.0 / (r2 * cb * cb + sb * sb);
    let n2 = 1.0 / (1.0 + r2);
    Matrix2x4::new(
        n1 * radius * sp * cb,
        -n1 * radius * cp * cb,
        n1 * sb,
        0.0,
        n2 * radius * cp,
        n2 * radius * sp,
        0.0,
        n2,
    )
}

/// Inputs held over one communication step (zero-order hold).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Hold {
    pub u1: f64,
    pub u2: f64,
    pub slip_vx: f64,
    pub slip_vy: f64,
}

/// The part of `u2` that takes effect: none of it pushes beta beyond the mechanical stop.
pub fn effective_u2(beta: f64, u2: f64, beta_max: f64) -> f64 {
    if (beta >= beta_max && u2 > 0.0) || (beta <= -beta_max && u2 < 0.0) {
        0.0
    } else {
        u2
    }
}

/// `p_dot` with the stop and the slip inputs: the ODE the exact step solves.
pub fn rate(p: &Config, hold: &Hold, radius: f64, beta_max: f64) -> Config {
    let u = Actuation::new(hold.u1, effective_u2(p[3], hold.u2, beta_max));
    let mut v = jacobian(p[2], p[3], radius) * u;
    v[0] += hold.slip_vx;
    v[1] += hold.slip_vy;
    v
}

/// sin(x)/x given sin(x), accurate down to x = 0.
#[inline]
fn sinc(x: f64, sin_x: f64) -> f64 {
    if x.abs() < 1e-4 {
        let x2 = x * x;
        1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0))
    } else {
        sin_x / x
    }
}

/// sin and cos of the lean at the start of a stretch; later leans by angle addition.
#[derive(Clone, Copy)]
struct Lean {
    sin: f64,
    cos: f64,
}

/// psi's change after time `s` with u held: u1 * (cos beta0 - cos(beta0 + u2 s)) / u2, written as
/// `u1 s sin(beta0 + u2 s / 2) sinc(u2 s / 2)` so it has no cancellation and no special case at u2 = 0.
/// Also returns sin and cos of `u2 s / 2`, from which the caller gets beta(s). `sc` is the
/// sin/cos routine valid for the angles at hand.
#[inline(always)]
fn psi_increment(
    lean: Lean,
    u1: f64,
    u2: f64,
    s: f64,
    sc: impl Fn(f64) -> (f64, f64),
) -> (f64, (f64, f64)) {
    let half = 0.5 * u2 * s;
    let (sh, ch) = sc(half);
    let sin_mid = lean.sin * ch + lean.cos * sh;
    (u1 * s * sin_mid * sinc(half, sh), (sh, ch))
}

/// Gauss-Legendre nodes and weights on [-1, 1] (positive half; symmetric).
const GL3: [(f64, f64); 2] = [(0.0, 8.0 / 9.0), (0.774_596_669_241_483_4, 5.0 / 9.0)];
const GL5: [(f64, f64); 3] = [
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// Beyond this many 8-node panels per step (phase changes over 1000 rad) accuracy is given up.
const MAX_PANELS: f64 = 1000.0;

/// One stretch of constant (u1, u2) with beta inside the stops. Returns (dx, dy, dpsi).
/// The centre velocity is `R e^{i psi} (u2 - i u1 cos beta)` (as x + i y), so with psi = psi0 + dpsi(s):
/// dx + i dy = R e^{i psi0} * integral of e^{i dpsi(s)} (u2 - i u1 cos(beta0 + u2 s)) ds.
fn segment(psi0: f64, beta0: f64, u1: f64, u2: f64, radius: f64, tau: f64) -> (f64, f64, f64) {
    let (sin, cos) = sin_cos(beta0);
    let lean = Lean { sin, cos };
    let (re, im) = if u2 == 0.0 {
        constant_lean(lean, u1, tau)
    } else {
        quadrature(lean, u1, u2, tau)
    };
    let (sp, cp) = sin_cos(psi0);
    let dx = radius * (cp * re - sp * im);
    let dy = radius * (sp * re + cp * im);
    (dx, dy, psi_increment(lean, u1, u2, tau, sin_cos).0)
}

/// With beta constant psi turns at w = u1 sin beta and the centre runs on a circle:
/// the integral of -i u1 cos(beta) e^{i w s} over [0, tau] in closed form, exact for any tau
/// (this is also the stretch held at the stop).
fn constant_lean(lean: Lean, u1: f64, tau: f64) -> (f64, f64) {
    let half = 0.5 * u1 * lean.sin * tau;
    let (sh, ch) = sin_cos(half);
    let amplitude = u1 * lean.cos * tau * sinc(half, sh);
    (amplitude * sh, -amplitude * ch)
}

/// The same integral while beta moves, by Gauss-Legendre quadrature.
fn quadrature(lean: Lean, u1: f64, u2: f64, tau: f64) -> (f64, f64) {
    // Rule and panel count from the largest phase change over the stretch; each tier keeps the
    // Gauss-Legendre error bound below 1e-19 of the displacement. The node angles (u2 s / 2 and
    // psi's change) are at most theta, so the first two tiers use short sin/cos series.
    let theta = (u1.abs() + u2.abs()) * tau;
    if theta <= 0.02 {
        panels(lean, u1, u2, tau, &GL3, 1, tiny_sin_cos)
    } else if theta <= 0.2 {
        panels(lean, u1, u2, tau, &GL5, 1, small_sin_cos)
    } else {
        // Capped so that absurd inputs cost bounded time instead of hanging the importer.
        let count = theta.ceil().min(MAX_PANELS) as usize;
        panels(lean, u1, u2, tau, &GL8, count, sin_cos)
    }
}

/// `count` equal panels of one Gauss-Legendre rule over [0, tau].
#[inline(always)]
fn panels(
    lean: Lean,
    u1: f64,
    u2: f64,
    tau: f64,
    rule: &[(f64, f64)],
    count: usize,
    sc: impl Fn(f64) -> (f64, f64) + Copy,
) -> (f64, f64) {
    let width = tau / count as f64;
    let (mut re, mut im) = (0.0, 0.0);
    let mut integrand = |s: f64, w: f64| {
        let (d, (sh, ch)) = psi_increment(lean, u1, u2, s, sc);
        let (sd, cd) = sc(d);
        // cos(beta0 + u2 s) by angle addition, with the double angle of u2 s / 2.
        let cb = lean.cos * (1.0 - 2.0 * sh * sh) - lean.sin * (2.0 * sh * ch);
        re += w * (u2 * cd + u1 * cb * sd);
        im += w * (u2 * sd - u1 * cb * cd);
    };
    for k in 0..count {
        let mid = (k as f64 + 0.5) * width;
        let half = 0.5 * width;
        for &(x, w) in rule {
            if x == 0.0 {
                integrand(mid, w * half);
            } else {
                integrand(mid - x * half, w * half);
                integrand(mid + x * half, w * half);
            }
        }
    }
    (re, im)
}

/// The exact change of the configuration over a step of length `h` with the inputs held.
/// Returns the increments of [x, y, psi, beta, phi]; beta's is exact to the stop.
pub fn step_increment(p: &Config, hold: &Hold, radius: f64, beta_max: f64, h: f64) -> Config {
    let (psi0, beta0) = (p[2], p[3]);
    let u1 = hold.u1;
    let u2 = effective_u2(beta0, hold.u2, beta_max);
    // When beta reaches the stop inside the step, split there: beta is then held.
    let stop = beta_max.copysign(u2);
    let to_stop = if u2 != 0.0 {
        (stop - beta0) / u2
    } else {
        f64::INFINITY
    };
    let (dx, dy, dpsi, dbeta) = if to_stop < h {
        let (dx1, dy1, dpsi1) = segment(psi0, beta0, u1, u2, radius, to_stop);
        let (dx2, dy2, dpsi2) = segment(psi0 + dpsi1, stop, u1, 0.0, radius, h - to_stop);
        (dx1 + dx2, dy1 + dy2, dpsi1 + dpsi2, stop - beta0)
    } else {
        let (dx, dy, dpsi) = segment(psi0, beta0, u1, u2, radius, h);
        (dx, dy, dpsi, u2 * h)
    };
    Config::new(
        dx + hold.slip_vx * h,
        dy + hold.slip_vy * h,
        dpsi,
        dbeta,
        u1 * h,
    )
}

/// The configuration as a compensated (Neumaier) sum of increments, so that 10^6 small steps
/// do not lose accuracy to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompensatedConfig {
    sum: Config,
    compensation: Config,
}

impl CompensatedConfig {
    pub fn new(p: Config) -> Self {
        CompensatedConfig {
            sum: p,
            compensation: Config::zeros(),
        }
    }

    pub fn from_parts(sum: Config, compensation: Config) -> Self {
        CompensatedConfig { sum, compensation }
    }

    pub fn parts(&self) -> (Config, Config) {
        (self.sum, self.compensation)
    }

    pub fn value(&self) -> Config {
        self.sum + self.compensation
    }

    pub fn add(&mut self, d: &Config) {
        for i in 0..5 {
            let (s, x) = (self.sum[i], d[i]);
            let t = s + x;
            self.compensation[i] += if s.abs() >= x.abs() {
                (s - t) + x
            } else {
                (x - t) + s
            };
            self.sum[i] = t;
        }
    }

    /// Put beta exactly on the stop when rounding carried it a hair beyond.
    pub fn clamp_beta(&mut self, beta_max: f64) {
        let beta = self.sum[3] + self.compensation[3];
        if beta.abs() > beta_max {
            self.sum[3] = beta_max.copysign(beta);
            self.compensation[3] = 0.0;
        }
    }
}

/// Advance the plant by one communication step with its inputs held.
pub fn advance(state: &mut CompensatedConfig, hold: &Hold, radius: f64, beta_max: f64, h: f64) {
    let d = step_increment(&state.value(), hold, radius, beta_max, h);
    state.add(&d);
    state.clamp_beta(beta_max);
}
