//! Dormand-Prince 5(4) with the standard step control and the order-4 continuous
//! extension (Hairer, Norsett & Wanner, Solving ODEs I, section II.5 and II.6). One call to
//! [`Dopri5::step`] makes one accepted step, retrying rejected ones; the dense output between the
//! two ends is what the event location interpolates.

use anyhow::{Result, bail};

/// The right-hand side: fallible, because every evaluation is a sequence of FMU calls.
pub trait Rhs {
    /// `dx = f(t, x)`; an error stops the integration with it.
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()>;
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The step size fell below what the time's precision allows: the equations are too stiff for an
/// explicit method, or not smooth, or the solution blows up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTooSmall {
    pub t: f64,
    pub min_step: f64,
}

impl std::fmt::Display for StepTooSmall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the step size fell below {:e} at t = {}: the equations are too stiff or not smooth",
            self.min_step, self.t
        )
    }
}

impl std::error::Error for StepTooSmall {}

/// Hairer's stiffness test (DOPRI5): h |lambda| estimated from the last two stages, both at t + h;
/// this many accepted steps at the edge of the stability region (3.25 on the negative real axis),
/// with no run of `CALM_STEPS` steps inside it between them, and the problem counts as stiff.
const STIFF_STEPS: u32 = 15;
const CALM_STEPS: u32 = 6;
const STABILITY_EDGE: f64 = 3.25;

/// Counters for the report and the benchmarks.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Stats {
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
}

/// Dormand-Prince 5(4) with error control and dense output (for locating events).
pub struct Dopri5 {
    pub rtol: f64,
    /// Per state.
    pub atol: Vec<f64>,
    /// The step size to try next (kept across calls; 0: choose one).
    h: f64,
    /// The start of the last accepted step, its length, and the dense-output coefficients.
    t0: f64,
    last_h: f64,
    dense: [Vec<f64>; 5],
    k: [Vec<f64>; 7],
    /// `k[0]` holds f(t, x) for the current point (first same as last).
    fresh: bool,
    trial: Vec<f64>,
    /// Scratch for the stage arguments and the error estimate: no allocation per step.
    stage: Vec<f64>,
    err: Vec<f64>,
    /// The stiffness test: steps at the stability edge, and calm steps since the last one.
    at_edge: u32,
    calm: u32,
    stiff: bool,
    pub stats: Stats,
}

impl Dopri5 {
    /// For `n` states, relative tolerance `rtol` and one absolute tolerance per state.
    pub fn new(n: usize, rtol: f64, atol: Vec<f64>) -> Dopri5 {
        assert_eq!(atol.len(), n);
        let v = || vec![0.0; n];
        Dopri5 {
            rtol,
            atol,
            h: 0.0,
            t0: 0.0,
            last_h: 0.0,
            dense: [v(), v(), v(), v(), v()],
            k: [v(), v(), v(), v(), v(), v(), v()],
            fresh: false,
            trial: v(),
            stage: v(),
            err: v(),
            at_edge: 0,
            calm: 0,
            stiff: false,
            stats: Stats::default(),
        }
    }

    /// Forget the derivative at the current point: the states or the inputs changed (an event).
    pub fn restart(&mut self) {
        self.fresh = false;
    }

    fn eval(&mut self, rhs: &mut dyn Rhs, t: f64, x: &[f64], k: usize) -> Result<()> {
        self.stats.evaluations += 1;
        let mut out = std::mem::take(&mut self.k[k]);
        let r = rhs.derivatives(t, x, &mut out);
        self.k[k] = out;
        r
    }

    fn norm(&self, x0: &[f64], x1: &[f64], err: &[f64]) -> f64 {
        let n = err.len().max(1) as f64;
        let sum: f64 = err
            .iter()
            .zip(x0.iter().zip(x1))
            .zip(&self.atol)
            .map(|((e, (a, b)), atol)| {
                let scale = atol + self.rtol * a.abs().max(b.abs());
                (e / scale).powi(2)
            })
            .sum();
        (sum / n).sqrt()
    }

    /// A first step size from the derivative at the start (Hairer's HINIT, one extra evaluation).
    fn initial_step(&mut self, rhs: &mut dyn Rhs, t: f64, x: &[f64], span: f64) -> Result<f64> {
        let d0 = self.norm(x, x, x);
        let d1 = self.norm(x, x, &self.k[0]);
        let mut h = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h = h.min(span);
        let probe: Vec<f64> = x.iter().zip(&self.k[0]).map(|(a, f)| a + h * f).collect();
        self.eval(rhs, t + h, &probe, 1)?;
        let diff: Vec<f64> = self.k[1]
            .iter()
            .zip(&self.k[0])
            .map(|(a, b)| (a - b) / h)
            .collect();
        let d2 = self.norm(x, x, &diff);
        let h1 = if d1.max(d2) <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(0.2)
        };
        Ok((100.0 * h).min(h1).min(span))
    }

    /// One accepted step from `(t, x)` towards `t_end` (never past it); `x` becomes the new
    /// state. Returns the new time.
    pub fn step(&mut self, rhs: &mut dyn Rhs, t: f64, x: &mut [f64], t_end: f64) -> Result<f64> {
        let span = t_end - t;
        if span.is_nan() || span <= 0.0 {
            bail!("internal: step from {t} to {t_end}");
        }
        if !self.fresh {
            self.eval(rhs, t, x, 0)?;
            self.fresh = true;
        }
        if self.h <= 0.0 {
            self.h = self.initial_step(rhs, t, x, span)?;
        }
        let min_h = 1e-14 * t.abs().max(1.0);
        loop {
            let mut h = self.h.min(span);
            // Land on t_end rather than leave a sliver for the next step.
            if span - h < 1e-3 * h {
                h = span;
            }
            if h < min_h {
                return Err(anyhow::Error::new(StepTooSmall { t, min_step: min_h }));
            }
            self.stages(rhs, t, x, h)?;
            let n = x.len();
            let mut err = std::mem::take(&mut self.err);
            for i in 0..n {
                let k = &self.k;
                err[i] = h
                    * (E1 * k[0][i]
                        + E3 * k[2][i]
                        + E4 * k[3][i]
                        + E5 * k[4][i]
                        + E6 * k[5][i]
                        + E7 * k[6][i]);
            }
            let e = self.norm(x, &self.trial, &err);
            self.err = err;
            if !e.is_finite() {
                self.stats.rejected += 1;
                self.h = h * 0.2;
                continue;
            }
            let factor = if e == 0.0 {
                10.0
            } else {
                (0.9 * e.powf(-0.2)).clamp(0.2, 10.0)
            };
            if e <= 1.0 {
                self.stats.accepted += 1;
                self.test_stiffness(h);
                self.set_dense(x, h);
                self.t0 = t;
                self.last_h = h;
                x.copy_from_slice(&self.trial);
                // First same as last: f at the new point.
                self.k.swap(0, 6);
                // A shortened final step says nothing about the next step size.
                if h == self.h.min(span) || factor < 1.0 {
                    self.h = h * factor;
                }
                return Ok(if h == span { t_end } else { t + h });
            }
            self.stats.rejected += 1;
            self.h = h * factor.min(1.0);
        }
    }

    /// Whether the stiffness test found the problem stiff (it stays so once found).
    pub fn stiffness_detected(&self) -> bool {
        self.stiff
    }

    /// After an accepted step of `h`: stage 6's argument is in `stage`, the solution in `trial`,
    /// f at both in k[5] and k[6].
    fn test_stiffness(&mut self, h: f64) {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..self.trial.len() {
            num += (self.k[6][i] - self.k[5][i]).powi(2);
            den += (self.trial[i] - self.stage[i]).powi(2);
        }
        if den <= 0.0 {
            return;
        }
        if h * (num / den).sqrt() > STABILITY_EDGE {
            self.calm = 0;
            self.at_edge += 1;
            if self.at_edge >= STIFF_STEPS {
                self.stiff = true;
            }
        } else {
            self.calm += 1;
            if self.calm == CALM_STEPS {
                self.at_edge = 0;
            }
        }
    }

    fn stages(&mut self, rhs: &mut dyn Rhs, t: f64, x: &[f64], h: f64) -> Result<()> {
        let mut y = std::mem::take(&mut self.stage);
        let r = self.stages_with(rhs, t, x, h, &mut y);
        self.stage = y;
        r
    }

    fn stages_with(
        &mut self,
        rhs: &mut dyn Rhs,
        t: f64,
        x: &[f64],
        h: f64,
        y: &mut [f64],
    ) -> Result<()> {
        let n = x.len();
        macro_rules! stage {
            ($k:expr, $c:expr, |$i:ident| $sum:expr) => {
                for $i in 0..n {
                    y[$i] = x[$i] + h * $sum;
                }
                self.eval(rhs, t + $c * h, y, $k)?;
            };
        }
        stage!(1, C2, |i| A21 * self.k[0][i]);
        stage!(2, C3, |i| A31 * self.k[0][i] + A32 * self.k[1][i]);
        stage!(3, C4, |i| A41 * self.k[0][i]
            + A42 * self.k[1][i]
            + A43 * self.k[2][i]);
        stage!(4, C5, |i| A51 * self.k[0][i]
            + A52 * self.k[1][i]
            + A53 * self.k[2][i]
            + A54 * self.k[3][i]);
        stage!(5, 1.0, |i| A61 * self.k[0][i]
            + A62 * self.k[1][i]
            + A63 * self.k[2][i]
            + A64 * self.k[3][i]
            + A65 * self.k[4][i]);
        for i in 0..n {
            let k = &self.k;
            self.trial[i] = x[i]
                + h * (A71 * k[0][i]
                    + A73 * k[2][i]
                    + A74 * k[3][i]
                    + A75 * k[4][i]
                    + A76 * k[5][i]);
        }
        let trial = std::mem::take(&mut self.trial);
        let r = self.eval(rhs, t + h, &trial, 6);
        self.trial = trial;
        r
    }

    fn set_dense(&mut self, x: &[f64], h: f64) {
        for i in 0..x.len() {
            let k = &self.k;
            let dx = self.trial[i] - x[i];
            let bspl = h * k[0][i] - dx;
            self.dense[0][i] = x[i];
            self.dense[1][i] = dx;
            self.dense[2][i] = bspl;
            self.dense[3][i] = dx - h * k[6][i] - bspl;
            self.dense[4][i] = h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }

    /// The state at `t` within the last accepted step, from the continuous extension.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let theta = ((t - self.t0) / self.last_h).clamp(0.0, 1.0);
        let theta1 = 1.0 - theta;
        let d = &self.dense;
        for (i, o) in out.iter_mut().enumerate() {
            *o = d[0][i]
                + theta * (d[1][i] + theta1 * (d[2][i] + theta * (d[3][i] + theta1 * d[4][i])));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Closure<F: FnMut(f64, &[f64], &mut [f64])>(F);
    impl<F: FnMut(f64, &[f64], &mut [f64])> Rhs for Closure<F> {
        fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
            (self.0)(t, x, dx);
            Ok(())
        }
    }

    fn solve(rhs: &mut dyn Rhs, x: &mut [f64], t_end: f64, rtol: f64) -> Dopri5 {
        let mut s = Dopri5::new(x.len(), rtol, vec![rtol; x.len()]);
        let mut t = 0.0;
        while t < t_end {
            t = s.step(rhs, t, x, t_end).unwrap();
        }
        assert_eq!(t, t_end, "ends on the end point exactly");
        s
    }

    #[test]
    fn the_error_follows_the_tolerance_on_a_rotation() {
        for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let mut rhs = Closure(|_t, x: &[f64], dx: &mut [f64]| {
                dx[0] = x[1];
                dx[1] = -x[0];
            });
            let mut x = [1.0, 0.0];
            let s = solve(&mut rhs, &mut x, 10.0, rtol);
            let error = (x[0] - 10f64.cos()).abs().max((x[1] + 10f64.sin()).abs());
            assert!(
                error < 50.0 * rtol,
                "rtol {rtol}: error {error:e} ({:?})",
                s.stats
            );
            assert!(s.stats.accepted > 3);
        }
    }

    #[test]
    fn the_dense_output_is_accurate_inside_a_step() {
        let mut rhs = Closure(|t, _x: &[f64], dx: &mut [f64]| dx[0] = t.cos());
        let mut s = Dopri5::new(1, 1e-9, vec![1e-9]);
        let mut x = [0.0];
        let t1 = s.step(&mut rhs, 0.0, &mut x, 1.0).unwrap();
        assert!(t1 > 0.0 && (x[0] - t1.sin()).abs() < 1e-9);
        let mut y = [0.0];
        for f in [0.1, 0.37, 0.5, 0.9] {
            s.interpolate(f * t1, &mut y);
            assert!(
                (y[0] - (f * t1).sin()).abs() < 1e-8,
                "at {}: {}",
                f * t1,
                y[0]
            );
        }
    }

    #[test]
    fn a_failing_right_hand_side_stops_the_step() {
        struct Fails;
        impl Rhs for Fails {
            fn derivatives(&mut self, t: f64, _x: &[f64], _dx: &mut [f64]) -> Result<()> {
                bail!("no derivatives at {t}")
            }
        }
        let mut s = Dopri5::new(1, 1e-6, vec![1e-6]);
        let e = s.step(&mut Fails, 0.0, &mut [1.0], 1.0).unwrap_err();
        assert_eq!(e.to_string(), "no derivatives at 0");
    }

    #[test]
    fn non_finite_derivatives_shrink_the_step_until_it_gives_up() {
        let mut rhs = Closure(|_t, x: &[f64], dx: &mut [f64]| dx[0] = x[0] * x[0]);
        let mut s = Dopri5::new(1, 1e-6, vec![1e-6]);
        let mut x = [1.0];
        let mut t = 0.0;
        // x = 1 / (1 - t) blows up at t = 1.
        let e = loop {
            match s.step(&mut rhs, t, &mut x, 2.0) {
                Ok(next) => t = next,
                Err(e) => break e,
            }
        };
        assert!(e.to_string().contains("step size fell below"), "{e}");
        assert!((t - 1.0).abs() < 1e-3, "gave up at {t}");
    }
}
