//! The embedded ODE solvers for Model Exchange FMUs, over a fallible right-hand side (each
//! evaluation is FMU calls): the explicit Dormand-Prince 5(4) for non-stiff equations, the
//! implicit BDF of orders 1 to 5 for stiff ones, and [`Integrator`], which runs the one chosen or,
//! in `auto`, starts explicit and moves to BDF where the explicit method finds the problem stiff.

mod bdf;
mod dopri5;
mod lu;

pub use bdf::{Bdf, BdfStats, Jacobian};
pub use dopri5::{Dopri5, Rhs, Stats, StepTooSmall};
pub use lu::Lu;

use anyhow::Result;

/// Which method integrates a Model Exchange FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    Dopri5,
    Bdf,
    /// Dormand-Prince until its stiffness test fires or its step collapses, then BDF.
    #[default]
    Auto,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Dopri5 => "dopri5",
            Method::Bdf => "bdf",
            Method::Auto => "auto",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        match s {
            "dopri5" => Ok(Method::Dopri5),
            "bdf" => Ok(Method::Bdf),
            "auto" => Ok(Method::Auto),
            other => Err(format!(
                "`{other}` is not a solver: use dopri5 (explicit Dormand-Prince 5(4)), bdf (implicit, for stiff models) or auto"
            )),
        }
    }
}

/// What an integration took, for the run's report.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Report {
    /// The method that integrates now, and where `auto` moved to it (None: from the start).
    pub method: &'static str,
    pub switched_at: Option<f64>,
    /// Over both methods where `auto` moved.
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
    pub jacobians: u64,
    /// How a Jacobian is evaluated, where the caller says (e.g. "directional derivatives"), and
    /// the FMU calls that took (perturbed derivative evaluations or directional derivatives).
    pub jacobian_by: Option<&'static str>,
    pub jacobian_calls: u64,
}

enum Active {
    Explicit(Dopri5),
    Implicit(Bdf),
}

/// One Model Exchange FMU's solver between calls.
pub struct Integrator {
    active: Active,
    auto: bool,
    rtol: f64,
    atol: Vec<f64>,
    /// Where `auto` moved to BDF, and what Dormand-Prince had taken until then.
    switched: Option<(f64, Stats)>,
}

impl Integrator {
    /// For `n` states at relative tolerance `rtol` and absolute ones `atol`, by `method`.
    pub fn new(method: Method, n: usize, rtol: f64, atol: Vec<f64>) -> Integrator {
        let active = match method {
            Method::Bdf => Active::Implicit(Bdf::new(n, rtol, atol.clone())),
            Method::Dopri5 | Method::Auto => Active::Explicit(Dopri5::new(n, rtol, atol.clone())),
        };
        Integrator {
            active,
            auto: method == Method::Auto,
            rtol,
            atol,
            switched: None,
        }
    }

    /// One accepted step from `(t, x)` towards `t_end`, never past it; the new time. In `auto`, a
    /// stiff problem moves to BDF (said once, with `who` and the time) and the step is taken by it.
    pub fn step<R: Jacobian>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &mut [f64],
        t_end: f64,
        who: &str,
    ) -> Result<f64> {
        match &mut self.active {
            Active::Implicit(bdf) => bdf.step(rhs, t, x, t_end),
            Active::Explicit(dopri) => match dopri.step(rhs, t, x, t_end) {
                Ok(next) => {
                    if self.auto && dopri.stiffness_detected() {
                        self.move_to_bdf(
                            next,
                            who,
                            "Dormand-Prince is held at its stability limit",
                        );
                    }
                    Ok(next)
                }
                Err(e) if self.auto && e.downcast_ref::<StepTooSmall>().is_some() => {
                    self.move_to_bdf(t, who, "Dormand-Prince's step collapsed");
                    self.step(rhs, t, x, t_end, who)
                }
                Err(e) => Err(e),
            },
        }
    }

    fn move_to_bdf(&mut self, t: f64, who: &str, why: &str) {
        let Active::Explicit(dopri) = &self.active else {
            return;
        };
        log::warn!(target: who, "stiff at t = {t} ({why}): integrating with BDF from here on");
        self.switched = Some((t, dopri.stats));
        let n = self.atol.len();
        self.active = Active::Implicit(Bdf::new(n, self.rtol, self.atol.clone()));
    }

    /// The state at `t` within the last accepted step.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        match &self.active {
            Active::Explicit(d) => d.interpolate(t, out),
            Active::Implicit(b) => b.interpolate(t, out),
        }
    }

    /// The states or inputs changed (an event): forget what was derived from the old ones.
    pub fn restart(&mut self) {
        match &mut self.active {
            Active::Explicit(d) => d.restart(),
            Active::Implicit(b) => b.restart(),
        }
    }

    /// New absolute tolerances (the states' nominal values changed).
    pub fn set_atol(&mut self, atol: Vec<f64>) {
        match &mut self.active {
            Active::Explicit(d) => d.atol = atol.clone(),
            Active::Implicit(b) => b.atol = atol.clone(),
        }
        self.atol = atol;
    }

    pub fn report(&self) -> Report {
        let before = self.switched.map(|(_, s)| s).unwrap_or_default();
        let (method, mut report) = match &self.active {
            Active::Explicit(d) => (
                "Dormand-Prince 5(4)",
                Report {
                    accepted: d.stats.accepted,
                    rejected: d.stats.rejected,
                    evaluations: d.stats.evaluations,
                    ..Report::default()
                },
            ),
            Active::Implicit(b) => (
                "BDF",
                Report {
                    accepted: b.stats.accepted + before.accepted,
                    rejected: b.stats.rejected + before.rejected,
                    evaluations: b.stats.evaluations + before.evaluations,
                    jacobians: b.stats.jacobians,
                    ..Report::default()
                },
            ),
        };
        report.method = method;
        report.switched_at = self.switched.map(|(t, _)| t);
        report
    }
}
