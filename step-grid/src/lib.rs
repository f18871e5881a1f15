//! The communication grid of a fixed-step co-simulation: t_k = t0 + k h from the step count (so
//! time never drifts), the last point the stop time itself. The master steps on it, and the
//! pure-math loop (`scenario::simulate`) and the test importers follow the same points.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub start: f64,
    pub stop: f64,
    pub h: f64,
    pub steps: usize,
    /// The interval is not a whole number of steps: the last one is shorter.
    pub shortened: bool,
}

impl Grid {
    pub fn new(start: f64, stop: f64, h: f64) -> Result<Grid, String> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!("the step size must be positive, got {h}"));
        }
        if !(start.is_finite() && stop.is_finite()) {
            return Err(format!(
                "start and stop time must be finite, got {start} and {stop}"
            ));
        }
        let span = stop - start;
        if span.is_nan() || span <= 0.0 {
            return Err(format!(
                "the stop time {stop} must be after the start time {start}"
            ));
        }
        let ratio = span / h;
        if ratio > 1e15 {
            return Err(format!(
                "{ratio:e} steps of {h} s from {start} to {stop} are too many"
            ));
        }
        let whole = ratio.round();
        let (steps, shortened) =
            if whole >= 1.0 && (whole * h - span).abs() <= 1e-9 * span.abs().max(h) {
                (whole as usize, false)
            } else {
                (ratio.floor() as usize + 1, true)
            };
        Ok(Grid {
            start,
            stop,
            h,
            steps,
            shortened,
        })
    }

    /// Communication point k; the last is the stop time exactly.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        if k >= self.steps {
            self.stop
        } else {
            self.start + k as f64 * self.h
        }
    }

    /// The step from point k: h, except that the last one ends exactly at the stop time.
    #[inline]
    pub fn step(&self, k: usize) -> f64 {
        let t = self.time(k);
        if k + 1 >= self.steps && t + self.h != self.stop {
            self.stop - t
        } else {
            self.h
        }
    }
}
