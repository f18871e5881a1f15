//! ECCO (Sadjina and Pedersen, "Energy conservation and coupling error reduction in non-iterative
//! co-simulations", 2020): the energy residual of each power bond over a communication step drives
//! a PI controller of the next step's size.
//!
//! The rule is libcosim's (its `ecco_algorithm` as libcosimpy 0.0.6 ships it), so that a system
//! configured for libcosim takes the same steps here: step sizes are whole nanoseconds (libcosim's
//! clock), a new size is the gain times the old one truncated to a nanosecond, the first steps keep
//! the initial size until the residual is nonzero. Each bond has two sides; a side's power is its
//! input times its output (effort times flow, as the bond's variables are paired).

/// The controller's settings (the names of an OSP `<EccoConfiguration>`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EccoParameters {
    pub safety_factor: f64,
    /// The first step (s).
    pub step_size: f64,
    pub min_step_size: f64,
    pub max_step_size: f64,
    /// Bounds of the factor one step's size may change by.
    pub min_change_rate: f64,
    pub max_change_rate: f64,
    pub abs_tolerance: f64,
    pub rel_tolerance: f64,
    pub p_gain: f64,
    pub i_gain: f64,
}

/// The tolerance a run gets where neither the system nor the user sets one (BENCHMARKS.md,
/// "ECCO"): on the quarter truck the loosest at which ECCO's positions are within 1e-3 of their
/// size, and 30 % closer than fixed step at as many steps.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

impl EccoParameters {
    /// The controller of the OSP quarter truck's configuration around a first step `h`: sizes
    /// within [h / 10, 100 h], the default tolerance.
    pub fn around(h: f64) -> EccoParameters {
        EccoParameters {
            safety_factor: 0.99,
            step_size: h,
            min_step_size: h / 10.0,
            max_step_size: h * 100.0,
            min_change_rate: 0.2,
            max_change_rate: 1.5,
            abs_tolerance: DEFAULT_TOLERANCE,
            rel_tolerance: DEFAULT_TOLERANCE,
            p_gain: 0.2,
            i_gain: 0.15,
        }
    }

    /// Every setting in its range, or which one is not (named as the OSP element).
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("SafetyFactor", self.safety_factor),
            ("StepSize", self.step_size),
            ("MinimumStepSize", self.min_step_size),
            ("MaximumStepSize", self.max_step_size),
            ("MinimumChangeRate", self.min_change_rate),
            ("MaximumChangeRate", self.max_change_rate),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("ECCO {name} must be positive, got {v}"));
            }
        }
        let non_negative = [
            ("AbsoluteTolerance", self.abs_tolerance),
            ("RelativeTolerance", self.rel_tolerance),
            ("ProportionalGain", self.p_gain),
            ("IntegralGain", self.i_gain),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("ECCO {name} must be zero or positive, got {v}"));
            }
        }
        if self.abs_tolerance == 0.0 && self.rel_tolerance == 0.0 {
            return Err("ECCO needs an absolute or a relative tolerance above zero".into());
        }
        if nanoseconds(self.min_step_size) < 1 {
            return Err(format!(
                "ECCO MinimumStepSize {} is below a nanosecond, the clock's resolution",
                self.min_step_size
            ));
        }
        if !(self.min_step_size <= self.step_size && self.step_size <= self.max_step_size) {
            return Err(format!(
                "the ECCO step {} must lie within MinimumStepSize {} and MaximumStepSize {}",
                self.step_size, self.min_step_size, self.max_step_size
            ));
        }
        if self.min_change_rate > self.max_change_rate {
            return Err(format!(
                "ECCO MinimumChangeRate {} is above MaximumChangeRate {}",
                self.min_change_rate, self.max_change_rate
            ));
        }
        Ok(())
    }
}

/// The run's own choices over the system's ECCO settings (`--ecco-*`); `None` keeps the system's
/// (or the default's).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EccoSettings {
    pub rel_tolerance: Option<f64>,
    pub abs_tolerance: Option<f64>,
    pub min_step_size: Option<f64>,
    pub max_step_size: Option<f64>,
    pub safety_factor: Option<f64>,
    pub min_change_rate: Option<f64>,
    pub max_change_rate: Option<f64>,
    pub p_gain: Option<f64>,
    pub i_gain: Option<f64>,
}

impl EccoSettings {
    /// The names [`set`](Self::set) takes (`cosim run`'s `--ecco-NAME`).
    pub const NAMES: [&str; 10] = [
        "tolerance",
        "rtol",
        "atol",
        "min_step",
        "max_step",
        "safety",
        "min_rate",
        "max_rate",
        "p_gain",
        "i_gain",
    ];

    /// One setting by its name in [`NAMES`](Self::NAMES) (`tolerance` sets both tolerances).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        if !(value.is_finite() && value >= 0.0) {
            return Err(format!("ECCO {name} = {value}: not a number of at least 0"));
        }
        let v = Some(value);
        match name {
            "tolerance" => (self.rel_tolerance, self.abs_tolerance) = (v, v),
            "rtol" => self.rel_tolerance = v,
            "atol" => self.abs_tolerance = v,
            "min_step" => self.min_step_size = v,
            "max_step" => self.max_step_size = v,
            "safety" => self.safety_factor = v,
            "min_rate" => self.min_change_rate = v,
            "max_rate" => self.max_change_rate = v,
            "p_gain" => self.p_gain = v,
            "i_gain" => self.i_gain = v,
            other => {
                return Err(format!(
                    "`{other}` is not an ECCO setting (known: {})",
                    Self::NAMES.join(", ")
                ));
            }
        }
        Ok(())
    }

    /// `base` with these choices over it, its first step `h`.
    pub fn over(&self, base: EccoParameters, h: f64) -> EccoParameters {
        EccoParameters {
            step_size: h,
            rel_tolerance: self.rel_tolerance.unwrap_or(base.rel_tolerance),
            abs_tolerance: self.abs_tolerance.unwrap_or(base.abs_tolerance),
            min_step_size: self.min_step_size.unwrap_or(base.min_step_size),
            max_step_size: self.max_step_size.unwrap_or(base.max_step_size),
            safety_factor: self.safety_factor.unwrap_or(base.safety_factor),
            min_change_rate: self.min_change_rate.unwrap_or(base.min_change_rate),
            max_change_rate: self.max_change_rate.unwrap_or(base.max_change_rate),
            p_gain: self.p_gain.unwrap_or(base.p_gain),
            i_gain: self.i_gain.unwrap_or(base.i_gain),
        }
    }
}

/// Seconds as whole nanoseconds, truncated (libcosim's `to_duration`).
pub fn nanoseconds(seconds: f64) -> i64 {
    (seconds * 1e9) as i64
}

/// One bond's powers after a step: side a's input times output, and side b's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondPowers {
    pub a: f64,
    pub b: f64,
}

/// The error estimate of a step of `dt` seconds: the root mean square over the bonds of each
/// energy residual |P_a - P_b| dt against the tolerance at the largest residual's level. 1 is
/// "at the tolerance"; 0 where no energy is exchanged (or there are no bonds).
pub fn error_estimate(bonds: &[BondPowers], dt: f64, p: &EccoParameters) -> f64 {
    if bonds.is_empty() {
        return 0.0;
    }
    let residuals = bonds.iter().map(|b| (b.a - b.b).abs());
    let level = residuals.clone().fold(0.0, f64::max) * dt;
    let scale = p.abs_tolerance + p.rel_tolerance * level;
    let mean_square = residuals.map(|r| (r * dt / scale).powi(2)).sum::<f64>() / bonds.len() as f64;
    mean_square.sqrt()
}

/// The step-size controller: the size of the next step, from the last accepted step's error and
/// the one before it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepController {
    params: EccoParameters,
    /// The next step (ns).
    step: i64,
    min: i64,
    max: i64,
    /// The last accepted step's error; libcosim starts as if it were 1 and keeps it through
    /// steps without residual.
    previous: f64,
}

impl StepController {
    pub fn new(params: EccoParameters) -> Result<StepController, String> {
        params.check()?;
        Ok(StepController {
            step: nanoseconds(params.step_size),
            min: nanoseconds(params.min_step_size),
            max: nanoseconds(params.max_step_size),
            params,
            previous: 1.0,
        })
    }

    /// The size of the next step (ns).
    pub fn step(&self) -> i64 {
        self.step
    }

    pub fn params(&self) -> &EccoParameters {
        &self.params
    }

    /// The PI gain for an error `err` after the previous one, within the change rates.
    fn gain(&self, err: f64) -> f64 {
        let p = &self.params;
        let gain =
            p.safety_factor * err.powf(-(p.i_gain + p.p_gain)) * self.previous.powf(p.p_gain);
        gain.clamp(p.min_change_rate, p.max_change_rate)
    }

    fn scaled(&self, gain: f64, dt: f64) -> i64 {
        nanoseconds(gain * dt).clamp(self.min, self.max)
    }

    /// A step of `dt` seconds was taken with error `err`: the next step's size.
    pub fn accept(&mut self, err: f64, dt: f64) -> i64 {
        if err == 0.0 {
            return self.step;
        }
        let gain = self.gain(err);
        self.previous = err;
        self.step = self.scaled(gain, dt);
        self.step
    }

    /// Rollback: should a step of `dt` seconds (`taken` ns) with error `err` be taken again, and
    /// at which size? Only above the tolerance (`err > 1`) and above the smallest step; the retry is
    /// at most the safety factor of the step, at least the smallest change rate.
    pub fn retry(&self, err: f64, taken: i64, dt: f64) -> Option<i64> {
        if err.is_nan() || err <= 1.0 || taken <= self.min {
            return None;
        }
        let p = &self.params;
        let gain = self
            .gain(err)
            .min(p.safety_factor)
            .max(p.min_change_rate)
            .min(1.0);
        Some(self.scaled(gain, dt).min(taken - 1).max(self.min))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truck(tol: f64, min: f64) -> EccoParameters {
        EccoParameters {
            safety_factor: 0.99,
            step_size: 1e-4,
            min_step_size: min,
            max_step_size: 1e-2,
            min_change_rate: 0.2,
            max_change_rate: 1.5,
            abs_tolerance: tol,
            rel_tolerance: tol,
            p_gain: 0.2,
            i_gain: 0.15,
        }
    }

    #[test]
    fn the_error_is_the_residual_energy_against_the_tolerance() {
        let p = truck(1e-4, 1e-5);
        let bond = [BondPowers { a: -3.0, b: -1.0 }];
        // |dP| dt / (atol + rtol |dP| dt)
        let e = 2.0 * 1e-3 / (1e-4 + 1e-4 * 2.0 * 1e-3);
        assert!((error_estimate(&bond, 1e-3, &p) - e).abs() < 1e-12 * e);
        assert_eq!(error_estimate(&[], 1e-3, &p), 0.0);
        let balanced = [BondPowers { a: 5.0, b: 5.0 }];
        assert_eq!(error_estimate(&balanced, 1e-3, &p), 0.0);
        // Two bonds: the root mean square, scaled at the larger residual.
        let two = [BondPowers { a: 1.0, b: 0.0 }, BondPowers { a: 0.0, b: 3.0 }];
        let scale: f64 = 1e-4 + 1e-4 * 3.0 * 0.1;
        let rms = (((0.1 / scale).powi(2) + (0.3 / scale).powi(2)) / 2.0).sqrt();
        assert!((error_estimate(&two, 0.1, &p) - rms).abs() < 1e-12 * rms);
    }

    #[test]
    fn steps_follow_libcosims_rule() {
        let mut c = StepController::new(truck(1e-4, 1e-4)).unwrap();
        assert_eq!(c.step(), 100_000);
        // No residual yet: the step stays.
        assert_eq!(c.accept(0.0, 1e-4), 100_000);
        // Small errors grow it by at most the largest change rate.
        assert_eq!(c.accept(2.8e-4, 1e-4), 150_000);
        let gain: f64 = 0.99 * 0.5f64.powf(-0.35) * 2.8e-4f64.powf(0.2);
        assert_eq!(c.accept(0.5, 1.5e-4), 100_000, "clamped to the minimum");
        let mut free = StepController::new(truck(1e-4, 1e-5)).unwrap();
        free.accept(2.8e-4, 1e-4);
        assert_eq!(
            free.accept(0.5, 1.5e-4),
            (gain.clamp(0.2, 1.5) * 1.5e-4 * 1e9) as i64
        );
        // Large ones shrink it by at most the smallest, never below the minimum step.
        assert_eq!(c.accept(1e9, 1e-4), 100_000);
        // ... or above the maximum.
        let mut c = StepController::new(truck(1e-4, 1e-5)).unwrap();
        for _ in 0..40 {
            c.accept(1e-12, c.step() as f64 * 1e-9);
        }
        assert_eq!(c.step(), 10_000_000);
    }

    #[test]
    fn a_retry_is_smaller_and_only_above_the_tolerance() {
        let c = StepController::new(truck(1e-4, 1e-5)).unwrap();
        assert_eq!(c.retry(0.9, 100_000, 1e-4), None);
        let again = c.retry(30.0, 100_000, 1e-4).unwrap();
        assert!((10_000..=99_000).contains(&again), "{again}");
        assert_eq!(c.retry(1e12, 100_000, 1e-4), Some(20_000));
        assert_eq!(c.retry(30.0, 10_000, 1e-5), None);
    }

    #[test]
    fn settings_out_of_range_are_named() {
        let mut p = truck(1e-4, 1e-5);
        p.min_step_size = 1e-3;
        assert!(p.check().unwrap_err().contains("MinimumStepSize"));
        let mut p = truck(1e-4, 1e-5);
        p.min_step_size = 1e-12;
        assert!(p.check().unwrap_err().contains("nanosecond"));
        let mut p = truck(0.0, 1e-5);
        assert!(p.check().unwrap_err().contains("tolerance"));
        p = truck(1e-4, 1e-5);
        p.safety_factor = f64::NAN;
        assert!(p.check().unwrap_err().contains("SafetyFactor"));
        assert!(EccoParameters::around(0.01).check().is_ok());
    }
}
