//! A Model Exchange FMU as a co-simulation slave: integrated by the embedded solver over each
//! communication step with its inputs held, with state events (event-indicator sign changes
//! located on the solver's dense output), time events (`nextEventTime`), step events (from
//! `fmi2CompletedIntegratorStep`) and the event iteration, as FMI 2.0 chapter 3 describes.

use super::Terminated;
use super::slave::{Slave, check};
use crate::solver::{Dopri5, Rhs};
use anyhow::{Result, anyhow, bail};

/// Rounds of `fmi2NewDiscreteStates` before an event iteration counts as not settling.
const MAX_EVENT_ROUNDS: usize = 100;

/// The integration state of one Model Exchange slave between calls.
pub(super) struct Continuous {
    x: Vec<f64>,
    z: Vec<f64>,
    z_trial: Vec<f64>,
    solver: Dopri5,
    rtol: f64,
    /// For a state of nominal 1; `None`: `rtol`.
    atol: Option<f64>,
    next_time_event: Option<f64>,
    pub(super) events: u64,
}

/// The FMU as the solver's right-hand side: set time and states, get the derivatives.
struct FmuRhs<'a> {
    slave: &'a mut Slave,
}

impl Rhs for FmuRhs<'_> {
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        let s = &mut *self.slave;
        put(s, t, x)?;
        let r = s.instance.get_derivatives(dx);
        check(s, "fmi2GetDerivatives", t, r)?;
        if let Some(i) = dx.iter().position(|d| !d.is_finite()) {
            let name = &s.md.variables[s.md.states[i].1].name;
            bail!(
                "{} ({}): fmi2GetDerivatives at t = {t} returned {name} = {}: the derivatives must be finite",
                s.name,
                s.md.model_identifier,
                dx[i]
            );
        }
        Ok(())
    }
}

/// Time and states into the FMU.
fn put(slave: &mut Slave, t: f64, x: &[f64]) -> Result<()> {
    let r = slave.instance.set_time(t);
    check(slave, "fmi2SetTime", t, r)?;
    let r = slave.instance.set_continuous_states(x);
    check(slave, "fmi2SetContinuousStates", t, r)
}

/// Did any indicator change its domain (z > 0 against z <= 0, as FMI 2.0 defines an event)? An
/// indicator exactly zero where the integration starts (an event just put the state there, as
/// a bounce or leaving a stop does) is not an event when it moves off zero, as in CVODE.
fn crossed(before: &[f64], after: &[f64]) -> bool {
    before
        .iter()
        .zip(after)
        .any(|(a, b)| *a != 0.0 && (*a > 0.0) != (*b > 0.0))
}

fn read_states(slave: &mut Slave, c: &mut Continuous, t: f64) -> Result<()> {
    let r = slave.instance.get_continuous_states(&mut c.x);
    check(slave, "fmi2GetContinuousStates", t, r)?;
    let r = slave.instance.get_event_indicators(&mut c.z);
    check(slave, "fmi2GetEventIndicators", t, r)
}

/// `fmi2NewDiscreteStates` until nothing more changes. Returns whether the states changed.
fn event_iteration(slave: &mut Slave, c: &mut Continuous, t: f64) -> Result<()> {
    c.events += 1;
    for _ in 0..MAX_EVENT_ROUNDS {
        let (r, info) = slave.instance.new_discrete_states();
        check(slave, "fmi2NewDiscreteStates", t, r)?;
        if info.terminate {
            return Err(anyhow::Error::new(Terminated {
                instance: slave.name.clone(),
                time: t,
            }));
        }
        c.next_time_event = info.next_time_event;
        if info.nominals_changed {
            set_tolerances(slave, c, t)?;
        }
        if !info.again {
            return Ok(());
        }
    }
    Err(anyhow!(
        "{} ({}): fmi2NewDiscreteStates at t = {t}: the event iteration did not settle in {MAX_EVENT_ROUNDS} rounds (newDiscreteStatesNeeded stayed true)",
        slave.name,
        slave.md.model_identifier
    ))
}

fn set_tolerances(slave: &mut Slave, c: &mut Continuous, t: f64) -> Result<()> {
    let mut nominals = vec![1.0; c.x.len()];
    if !nominals.is_empty() {
        let r = slave.instance.get_nominals(&mut nominals);
        check(slave, "fmi2GetNominalsOfContinuousStates", t, r)?;
    }
    let atol = c.atol.unwrap_or(c.rtol);
    // A nonsensical nominal (zero, negative, NaN) falls back to 1.
    c.solver.atol = nominals
        .iter()
        .map(|n| atol * if n.is_finite() && *n > 0.0 { *n } else { 1.0 })
        .collect();
    Ok(())
}

/// Leave event mode: event iteration, continuous-time mode, the states and indicators re-read.
fn finish_event(slave: &mut Slave, c: &mut Continuous, t: f64) -> Result<()> {
    event_iteration(slave, c, t)?;
    let r = slave.instance.enter_continuous_time_mode();
    check(slave, "fmi2EnterContinuousTimeMode", t, r)?;
    read_states(slave, c, t)?;
    c.solver.restart();
    Ok(())
}

impl Continuous {
    /// After `fmi2ExitInitializationMode` (the FMU is in event mode): the initial event iteration.
    pub(super) fn start(
        slave: &mut Slave,
        t0: f64,
        rtol: f64,
        atol: Option<f64>,
    ) -> Result<Continuous> {
        let (nx, nz) = (slave.md.states.len(), slave.md.number_of_event_indicators);
        let mut c = Continuous {
            x: vec![0.0; nx],
            z: vec![0.0; nz],
            z_trial: vec![0.0; nz],
            solver: Dopri5::new(nx, rtol, vec![rtol; nx]),
            rtol,
            atol,
            next_time_event: None,
            events: 0,
        };
        set_tolerances(slave, &mut c, t0)?;
        finish_event(slave, &mut c, t0)?;
        Ok(c)
    }

    /// Before the inputs are set at a communication point (connected inputs change there: each
    /// communication point is an event for an instance that has them).
    pub(super) fn before_inputs(&mut self, slave: &mut Slave, t: f64) -> Result<()> {
        if slave.receives_inputs {
            let r = slave.instance.enter_event_mode();
            check(slave, "fmi2EnterEventMode", t, r)?;
        }
        Ok(())
    }

    /// After the inputs are set: the new inputs are an event.
    pub(super) fn after_inputs(&mut self, slave: &mut Slave, t: f64) -> Result<()> {
        if slave.receives_inputs {
            finish_event(slave, self, t)?;
        }
        Ok(())
    }

    /// Integrate from `t` to `t_end` with the inputs held, handling every event on the way. The
    /// FMU is left at `t_end` with the states there, so its outputs are read at `t_end`.
    pub(super) fn advance(&mut self, slave: &mut Slave, t_start: f64, t_end: f64) -> Result<()> {
        let mut t = t_start;
        while t < t_end {
            // A time event closer than the solver can step is taken where it is due.
            let close = 1e-13 * t.abs().max(1.0);
            if let Some(te) = self.next_time_event
                && te <= t + close
            {
                let at = te.max(t);
                self.put(slave, at)?;
                log::debug!("{}: time event at t = {at}", slave.name);
                self.handle_event(slave, at)?;
                t = at;
                continue;
            }
            let target = match self.next_time_event {
                Some(te) if te < t_end => te,
                _ => t_end,
            };
            // Without continuous states there is nothing to integrate: time just passes.
            let t_new = if self.x.is_empty() {
                target
            } else {
                self.solver
                    .step(&mut FmuRhs { slave }, t, &mut self.x, target)
                    .map_err(|e| with_context(slave, e, t))?
            };
            self.put(slave, t_new)?;
            let r = slave.instance.get_event_indicators(&mut self.z_trial);
            check(slave, "fmi2GetEventIndicators", t_new, r)?;
            if crossed(&self.z, &self.z_trial) {
                let at = self.locate(slave, t, t_new)?;
                log::info!("{}: state event at t = {at}", slave.name);
                self.handle_event(slave, at)?;
                t = at;
                continue;
            }
            std::mem::swap(&mut self.z, &mut self.z_trial);
            t = t_new;
            let (r, step_event, terminate) = slave.instance.completed_integrator_step();
            check(slave, "fmi2CompletedIntegratorStep", t, r)?;
            if terminate {
                return Err(anyhow::Error::new(Terminated {
                    instance: slave.name.clone(),
                    time: t,
                }));
            }
            let time_event = self.next_time_event.is_some_and(|te| t >= te);
            if step_event || time_event {
                let kind = if step_event { "step" } else { "time" };
                log::debug!("{}: {kind} event at t = {t}", slave.name);
                self.handle_event(slave, t)?;
            }
        }
        Ok(())
    }

    /// Time and states into the FMU (after an accepted step, the solver's last call may have been
    /// a rejected trial).
    fn put(&mut self, slave: &mut Slave, t: f64) -> Result<()> {
        put(slave, t, &self.x)
    }

    /// The earliest domain change in `(lo, hi]` by bisection on the dense output; the FMU and
    /// `x` are left just after it (where the indicator has changed), as the event needs.
    fn locate(&mut self, slave: &mut Slave, lo: f64, hi: f64) -> Result<f64> {
        let (mut lo, mut hi) = (lo, hi);
        let width = 1e-13 * hi.abs().max(1.0);
        let interpolate = |solver: &Dopri5, t: f64, x: &mut [f64]| {
            if !x.is_empty() {
                solver.interpolate(t, x);
            }
        };
        while hi - lo > width {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            interpolate(&self.solver, mid, &mut self.x);
            self.put(slave, mid)?;
            let r = slave.instance.get_event_indicators(&mut self.z_trial);
            check(slave, "fmi2GetEventIndicators", mid, r)?;
            if crossed(&self.z, &self.z_trial) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        interpolate(&self.solver, hi, &mut self.x);
        self.put(slave, hi)?;
        Ok(hi)
    }

    fn handle_event(&mut self, slave: &mut Slave, t: f64) -> Result<()> {
        let r = slave.instance.enter_event_mode();
        check(slave, "fmi2EnterEventMode", t, r)?;
        finish_event(slave, self, t)
    }

    pub(super) fn solver_stats(&self) -> crate::solver::Stats {
        self.solver.stats
    }
}

/// A solver failure that is not already an FMU call's message names the FMU and the time.
fn with_context(slave: &Slave, e: anyhow::Error, t: f64) -> anyhow::Error {
    if e.to_string().starts_with(&slave.name) {
        e
    } else {
        anyhow!(
            "{} ({}): integrating from t = {t}: {e:#}",
            slave.name,
            slave.md.model_identifier
        )
    }
}
