//! The backward differentiation formulas of orders 1 to 5 with variable step and variable order, for
//! stiff equations: the quasi-constant step size form of Shampine and Reichelt ("The MATLAB ODE
//! Suite", SIAM J. Sci. Comput. 18, 1997; the form SciPy's `BDF` has), the solution kept as backward
//! differences that a step size change re-expresses on the new grid. Each step solves its implicit
//! equation by a simplified Newton iteration with the iteration matrix I - c J factorized once per
//! step size, the Jacobian J evaluated again only where the iteration does not converge. The
//! interpolating polynomial of the last step is the dense output event location bisects on.
//!
//! Pure BDF (no NDF correction): the formulas CVODE uses, so that its results at a tolerance
//! compare with what FMPy, OMSimulator and fmusim give.

use super::dopri5::{Rhs, StepTooSmall};
use super::lu::Lu;
use anyhow::Result;

/// Orders 1 to 5 (beyond 5 the formulas are not zero-stable).
const MAX_ORDER: usize = 5;
/// Newton iterations per attempt before the step counts as not converging.
const NEWTON_MAXITER: usize = 4;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;

/// gamma_k = sum_{j=1..k} 1/j; for pure BDF the alpha of Shampine and Reichelt equal them.
const GAMMA: [f64; MAX_ORDER + 2] = [
    0.0,
    1.0,
    1.5,
    1.5 + 1.0 / 3.0,
    1.5 + 1.0 / 3.0 + 0.25,
    1.5 + 1.0 / 3.0 + 0.25 + 0.2,
    1.5 + 1.0 / 3.0 + 0.25 + 0.2 + 1.0 / 6.0,
];

/// The local error constant of order k: 1 / (k + 1).
fn error_constant(k: usize) -> f64 {
    1.0 / (k as f64 + 1.0)
}

/// A right-hand side whose Jacobian the solver can ask for.
pub trait Jacobian: Rhs {
    /// df/dx at (`t`, `x`) into `jac`, row-major (row i: the derivatives of dx_i); `fx` is f(t, x),
    /// for a finite-difference Jacobian.
    fn jacobian(&mut self, t: f64, x: &[f64], fx: &[f64], jac: &mut [f64]) -> Result<()>;
}

/// Counters for the report and the benchmarks.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct BdfStats {
    pub accepted: u64,
    pub rejected: u64,
    /// Right-hand-side evaluations, those of finite-difference Jacobians not included.
    pub evaluations: u64,
    pub jacobians: u64,
    pub factorizations: u64,
    pub newton_iterations: u64,
}

/// The interpolating polynomial of the last accepted step, for the dense output.
#[derive(Debug, Clone, Default)]
struct LastStep {
    t: f64,
    h: f64,
    order: usize,
    /// The backward differences D[0..=order] at `t`.
    d: Vec<Vec<f64>>,
}

/// The variable-order BDF integrator; one call to [`Bdf::step`] makes one accepted step.
pub struct Bdf {
    pub rtol: f64,
    /// Per state.
    pub atol: Vec<f64>,
    n: usize,
    /// Backward differences of the solution at the current point, on the grid of step `h`: D[0]
    /// the solution, D[1] = h f there, ... (MAX_ORDER + 3 rows).
    d: Vec<Vec<f64>>,
    order: usize,
    /// The step to try next (0: choose one).
    h: f64,
    n_equal_steps: usize,
    /// `d` holds the history of the current point; false after `restart`.
    fresh: bool,
    jac: Vec<f64>,
    /// The Jacobian was evaluated at the current point (a convergence failure then reduces the
    /// step instead of asking for it again).
    jac_current: bool,
    /// The Jacobian was evaluated at all since the last restart.
    jac_valid: bool,
    /// I - c J factorized, and the c it was factorized for.
    lu: Option<(f64, Lu)>,
    newton_tol: f64,
    last: LastStep,
    // Scratch: no allocation per step.
    y_predict: Vec<f64>,
    psi: Vec<f64>,
    correction: Vec<f64>,
    y_new: Vec<f64>,
    f: Vec<f64>,
    rhs_vec: Vec<f64>,
    dy: Vec<f64>,
    scale: Vec<f64>,
    pub stats: BdfStats,
}

/// The root-mean-square norm of `v` scaled by `scale`.
fn norm(v: &[f64], scale: &[f64]) -> f64 {
    let n = v.len().max(1) as f64;
    (v.iter()
        .zip(scale)
        .map(|(v, s)| (v / s).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// R of the step-size change: `order + 1` square, row-major (Shampine and Reichelt, eq. 2.2).
fn compute_r(order: usize, factor: f64) -> [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] {
    let mut r = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    r[0][..=order].fill(1.0);
    for i in 1..=order {
        let (done, rest) = r.split_at_mut(i);
        for (j, value) in rest[0].iter_mut().enumerate().take(order + 1) {
            let m = if j == 0 {
                0.0
            } else {
                (i as f64 - 1.0 - factor * j as f64) / i as f64
            };
            *value = done[i - 1][j] * m;
        }
    }
    r
}

/// The differences `d[..=order]` re-expressed on a grid of `factor` times the step.
fn change_differences(d: &mut [Vec<f64>], order: usize, factor: f64) {
    let r = compute_r(order, factor);
    let u = compute_r(order, 1.0);
    // RU = R U; D <- (RU)^T D.
    let mut ru = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    for i in 0..=order {
        for j in 0..=order {
            ru[i][j] = (0..=order).map(|k| r[i][k] * u[k][j]).sum();
        }
    }
    let n = d[0].len();
    let mut column = [0.0; MAX_ORDER + 1];
    #[allow(clippy::needless_range_loop)] // c indexes the rows of several differences
    for c in 0..n {
        for (i, value) in column.iter_mut().enumerate().take(order + 1) {
            *value = (0..=order).map(|k| ru[k][i] * d[k][c]).sum();
        }
        for (i, value) in column.iter().enumerate().take(order + 1) {
            d[i][c] = *value;
        }
    }
}

impl Bdf {
    /// For `n` states, relative tolerance `rtol` and one absolute tolerance per state.
    pub fn new(n: usize, rtol: f64, atol: Vec<f64>) -> Bdf {
        assert_eq!(atol.len(), n);
        let v = || vec![0.0; n];
        Bdf {
            rtol,
            atol,
            n,
            d: (0..MAX_ORDER + 3).map(|_| v()).collect(),
            order: 1,
            h: 0.0,
            n_equal_steps: 0,
            fresh: false,
            jac: vec![0.0; n * n],
            jac_current: false,
            jac_valid: false,
            lu: None,
            newton_tol: (10.0 * f64::EPSILON / rtol).max(0.03_f64.min(rtol.sqrt())),
            last: LastStep::default(),
            y_predict: v(),
            psi: v(),
            correction: v(),
            y_new: v(),
            f: v(),
            rhs_vec: v(),
            dy: v(),
            scale: v(),
            stats: BdfStats::default(),
        }
    }

    /// Forget the history: the states or the inputs changed (an event). The next step starts
    /// again at order 1 with a step of its own.
    pub fn restart(&mut self) {
        self.fresh = false;
    }

    /// The order the next step uses.
    pub fn order(&self) -> usize {
        self.order
    }

    fn eval(&mut self, rhs: &mut dyn Jacobian, t: f64, x: &[f64]) -> Result<()> {
        self.stats.evaluations += 1;
        let mut f = std::mem::take(&mut self.f);
        let r = rhs.derivatives(t, x, &mut f);
        self.f = f;
        r
    }

    fn evaluate_jacobian(&mut self, rhs: &mut dyn Jacobian, t: f64, y: &[f64]) -> Result<()> {
        // f at the point the Jacobian is taken at, for a finite-difference one.
        self.eval(rhs, t, y)?;
        self.stats.jacobians += 1;
        let mut jac = std::mem::take(&mut self.jac);
        let r = rhs.jacobian(t, y, &self.f, &mut jac);
        self.jac = jac;
        self.jac_current = true;
        self.jac_valid = true;
        self.lu = None;
        r
    }

    /// The history at (`t`, `x`): order 1, and a first step from the derivative (Hairer's
    /// estimate for a method of order 1).
    fn start(&mut self, rhs: &mut dyn Jacobian, t: f64, x: &[f64], span: f64) -> Result<()> {
        self.eval(rhs, t, x)?;
        let f0 = self.f.clone();
        let scale: Vec<f64> = x
            .iter()
            .zip(&self.atol)
            .map(|(x, a)| a + self.rtol * x.abs())
            .collect();
        let d0 = norm(x, &scale);
        let d1 = norm(&f0, &scale);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(span);
        let probe: Vec<f64> = x.iter().zip(&f0).map(|(x, f)| x + h0 * f).collect();
        self.eval(rhs, t + h0, &probe)?;
        let diff: Vec<f64> = self.f.iter().zip(&f0).map(|(a, b)| (a - b) / h0).collect();
        let d2 = norm(&diff, &scale);
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(0.5)
        };
        let h = (100.0 * h0).min(h1).min(span);
        for row in self.d.iter_mut() {
            row.fill(0.0);
        }
        self.d[0].copy_from_slice(x);
        for (d, f) in self.d[1].iter_mut().zip(&f0) {
            *d = h * f;
        }
        self.h = h;
        self.order = 1;
        self.n_equal_steps = 0;
        self.lu = None;
        self.jac_current = false;
        self.fresh = true;
        Ok(())
    }

    /// One accepted step from `(t, x)` towards `t_end` (never past it); `x` becomes the new
    /// state. Returns the new time.
    pub fn step(
        &mut self,
        rhs: &mut dyn Jacobian,
        t: f64,
        x: &mut [f64],
        t_end: f64,
    ) -> Result<f64> {
        let span = t_end - t;
        if span.is_nan() || span <= 0.0 {
            anyhow::bail!("internal: step from {t} to {t_end}");
        }
        if !self.fresh {
            self.start(rhs, t, x, span)?;
        }
        let min_step = 10.0 * (t.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
        let n = self.n;
        loop {
            let mut h = self.h;
            if h < min_step {
                return Err(anyhow::Error::new(StepTooSmall { t, min_step }));
            }
            let mut t_new = t + h;
            if t_new >= t_end || t_end - t_new < 1e-3 * h {
                // Land on t_end rather than leave a sliver for the next step.
                t_new = t_end;
                let factor = (t_new - t) / h;
                change_differences(&mut self.d, self.order, factor);
                self.n_equal_steps = 0;
                self.lu = None;
                h = t_new - t;
                self.h = h;
            }
            let order = self.order;
            for i in 0..n {
                self.y_predict[i] = (0..=order).map(|k| self.d[k][i]).sum();
                self.scale[i] = self.atol[i] + self.rtol * self.y_predict[i].abs();
                self.psi[i] =
                    (1..=order).map(|k| self.d[k][i] * GAMMA[k]).sum::<f64>() / GAMMA[order];
            }
            let c = h / GAMMA[order];
            let (converged, iterations) = loop {
                if !self.jac_valid {
                    let y = self.y_predict.clone();
                    self.evaluate_jacobian(rhs, t_new, &y)?;
                }
                if self.lu.as_ref().is_none_or(|(lc, _)| *lc != c) {
                    let mut m = vec![0.0; n * n];
                    for i in 0..n {
                        for j in 0..n {
                            m[i * n + j] = -c * self.jac[i * n + j];
                        }
                        m[i * n + i] += 1.0;
                    }
                    self.stats.factorizations += 1;
                    self.lu = Lu::factorize(n, m).map(|lu| (c, lu));
                }
                let result = match self.lu.is_some() {
                    true => self.newton(rhs, t_new, c)?,
                    // A singular iteration matrix: as a failure to converge.
                    false => (false, 0),
                };
                if result.0 || self.jac_current {
                    break result;
                }
                let y = self.y_predict.clone();
                self.evaluate_jacobian(rhs, t_new, &y)?;
            };
            self.stats.newton_iterations += iterations as u64;
            if !converged {
                self.stats.rejected += 1;
                self.h *= 0.5;
                change_differences(&mut self.d, order, 0.5);
                self.n_equal_steps = 0;
                self.lu = None;
                continue;
            }
            let safety =
                0.9 * (2 * NEWTON_MAXITER + 1) as f64 / (2 * NEWTON_MAXITER + iterations) as f64;
            for i in 0..n {
                self.scale[i] = self.atol[i] + self.rtol * self.y_new[i].abs();
                self.dy[i] = error_constant(order) * self.correction[i];
            }
            let error_norm = norm(&self.dy, &self.scale);
            // A NaN norm is a rejection too.
            if error_norm.is_nan() || error_norm > 1.0 {
                self.stats.rejected += 1;
                let factor = if error_norm.is_finite() {
                    MIN_FACTOR.max(safety * error_norm.powf(-1.0 / (order as f64 + 1.0)))
                } else {
                    MIN_FACTOR
                };
                self.h *= factor;
                change_differences(&mut self.d, order, factor);
                self.n_equal_steps = 0;
                // The iteration converged: the Jacobian stays, the matrix follows the new c.
                continue;
            }
            self.stats.accepted += 1;
            self.n_equal_steps += 1;
            self.jac_current = false;
            // The new differences: D^{k+1} y_n = D^k y_n - D^k y_{n-1}, with the correction
            // being D^{order+1} y_n.
            for i in 0..n {
                self.d[order + 2][i] = self.correction[i] - self.d[order + 1][i];
                self.d[order + 1][i] = self.correction[i];
            }
            for k in (0..=order).rev() {
                for i in 0..n {
                    self.d[k][i] += self.d[k + 1][i];
                }
            }
            self.last = LastStep {
                t: t_new,
                h,
                order,
                d: self.d[..=order].to_vec(),
            };
            x.copy_from_slice(&self.d[0]);
            if self.n_equal_steps > order {
                self.choose_order_and_step(order, error_norm, safety);
            }
            return Ok(t_new);
        }
    }

    /// After `order + 1` steps of one size: the order whose error estimate allows the longest
    /// next step (one lower, the same or one higher), and that step.
    fn choose_order_and_step(&mut self, order: usize, error_norm: f64, safety: f64) {
        let n = self.n;
        let estimate = |k: usize, row: usize, me: &Bdf| {
            let e: Vec<f64> = (0..n).map(|i| error_constant(k) * me.d[row][i]).collect();
            norm(&e, &me.scale)
        };
        let lower = if order > 1 {
            estimate(order - 1, order, self)
        } else {
            f64::INFINITY
        };
        let higher = if order < MAX_ORDER {
            estimate(order + 1, order + 2, self)
        } else {
            f64::INFINITY
        };
        let factors = [
            lower.powf(-1.0 / order as f64),
            error_norm.powf(-1.0 / (order as f64 + 1.0)),
            higher.powf(-1.0 / (order as f64 + 2.0)),
        ];
        let (best, largest) =
            factors.iter().enumerate().fold(
                (1, factors[1]),
                |b, (i, f)| if *f > b.1 { (i, *f) } else { b },
            );
        let new_order = order + best - 1;
        let factor = MAX_FACTOR.min(safety * largest);
        self.order = new_order;
        self.h *= factor;
        change_differences(&mut self.d, new_order, factor);
        self.n_equal_steps = 0;
        self.lu = None;
    }

    /// The simplified Newton iteration of the step to `t_new`; (converged, iterations). The
    /// solution is left in `y_new`, the correction to the prediction in `correction`.
    fn newton(&mut self, rhs: &mut dyn Jacobian, t_new: f64, c: f64) -> Result<(bool, usize)> {
        let n = self.n;
        self.correction.fill(0.0);
        self.y_new.copy_from_slice(&self.y_predict);
        let mut previous: Option<f64> = None;
        for k in 0..NEWTON_MAXITER {
            let y = std::mem::take(&mut self.y_new);
            let r = self.eval(rhs, t_new, &y);
            self.y_new = y;
            r?;
            if self.f.iter().any(|f| !f.is_finite()) {
                return Ok((false, k + 1));
            }
            for i in 0..n {
                self.rhs_vec[i] = c * self.f[i] - self.psi[i] - self.correction[i];
            }
            let Some((_, lu)) = &self.lu else {
                return Ok((false, k + 1));
            };
            lu.solve(&self.rhs_vec, &mut self.dy);
            let dy_norm = norm(&self.dy, &self.scale);
            let rate = previous.map(|p| dy_norm / p);
            if let Some(rate) = rate
                && (rate >= 1.0
                    || rate.powi((NEWTON_MAXITER - k) as i32) / (1.0 - rate) * dy_norm
                        > self.newton_tol)
            {
                return Ok((false, k + 1));
            }
            for i in 0..n {
                self.y_new[i] += self.dy[i];
                self.correction[i] += self.dy[i];
            }
            if dy_norm == 0.0
                || rate.is_some_and(|rate| rate / (1.0 - rate) * dy_norm < self.newton_tol)
            {
                return Ok((true, k + 1));
            }
            previous = Some(dy_norm);
        }
        Ok((false, NEWTON_MAXITER))
    }

    /// The state at `t` within the last accepted step, from its interpolating polynomial.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let last = &self.last;
        let mut p = 1.0;
        out.copy_from_slice(&last.d[0]);
        for j in 1..=last.order {
            // The grid points t_new, t_new - h, ...: p_j = prod_{i<j} (t - t_i) / (h (i + 1)).
            let shift = last.t - last.h * (j as f64 - 1.0);
            p *= (t - shift) / (last.h * j as f64);
            for (o, d) in out.iter_mut().zip(&last.d[j]) {
                *o += d * p;
            }
        }
    }
}

#[cfg(test)]
mod tests;
