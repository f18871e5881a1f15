//! A Model Exchange FMU (FMI 2.0 or 3.0) as a co-simulation slave: integrated by the embedded
//! solver (Dormand-Prince, BDF, or the one that starts explicit and moves to BDF where the model
//! is stiff) over each communication step with its inputs held, with state events
//! (event-indicator sign changes located on the solver's dense output), time events
//! (`nextEventTime`), step events (from the completed-integrator-step call) and the event
//! iteration, as chapter 3 of both standards describes. The implicit solver's Jacobian comes from
//! the FMU's directional derivatives where it provides them (`jacobian.rs`).

use super::clocked_values::clocked_values;
use super::clocks::{Clocks, output_clock_ticked};
use super::errors::Terminated;
use super::fmu_calls::{ModelExchangeCalls, delegate_phases, settle};
use super::jacobian::JacobianPlan;
use super::slave::{Integration, Slave};
use super::tolerance::DEFAULT_ME_RTOL;
use crate::solver::{Integrator, Jacobian, Report, Rhs};
use crate::system::model_description::ModelDescription;
use anyhow::{Result, anyhow, bail};

/// A Model Exchange instance and, from the end of its initialization on, its integration state.
pub(super) struct ModelExchange<F> {
    fmu: F,
    /// The state derivatives' names, in the order of the state vector (for messages).
    derivative_names: Vec<String>,
    event_indicators: usize,
    /// What the Jacobian is evaluated by (made when the number of states is known).
    md: ModelDescription,
    jacobian: Option<JacobianPlan>,
    continuous: Option<Continuous>,
    /// FMI 3.0 clocks: input clocks activated at their ticks, output clocks read at events.
    clocks: Option<Clocks>,
}

impl<F: ModelExchangeCalls> ModelExchange<F> {
    pub(super) fn new(fmu: F, md: &ModelDescription) -> ModelExchange<F> {
        ModelExchange {
            fmu,
            derivative_names: md
                .states
                .iter()
                .map(|&(_, derivative)| md.variables[derivative].name.clone())
                .collect(),
            event_indicators: md.number_of_event_indicators,
            md: md.clone(),
            jacobian: None,
            continuous: None,
            clocks: Clocks::of(md),
        }
    }
}

impl<F: ModelExchangeCalls> Slave for ModelExchange<F> {
    delegate_phases!();
    clocked_values!();

    fn reset(&mut self) -> Result<()> {
        if let Some(c) = &mut self.clocks {
            c.reset();
        }
        self.fmu.reset()
    }

    fn clocks(&self) -> Option<&Clocks> {
        self.clocks.as_ref()
    }

    fn clocks_mut(&mut self) -> Option<&mut Clocks> {
        self.clocks.as_mut()
    }

    fn exit_initialization(&mut self, t0: f64, integration: &Integration) -> Result<()> {
        if let Some(c) = &mut self.clocks {
            c.initialize(&mut self.fmu, t0)?;
        }
        self.fmu.exit_initialization(t0)?;
        let rtol = integration.tolerance.unwrap_or(DEFAULT_ME_RTOL);
        let declared = (self.derivative_names.len(), self.event_indicators);
        let (nx, nz) = self.fmu.sizes(declared, t0)?;
        if nx != self.derivative_names.len() {
            // Array states (FMI 3.0): the model description names fewer than the FMU has.
            self.derivative_names = (0..nx).map(|i| format!("derivative [{i}]")).collect();
        }
        let directional = self.md.capabilities.provides_directional_derivatives
            && self.fmu.has_directional_derivatives();
        self.jacobian = Some(JacobianPlan::new(&self.md, nx, directional));
        self.continuous = Some(Continuous::start(self, nx, nz, t0, rtol, integration)?);
        if let Some(c) = &mut self.clocks {
            c.initialized();
        }
        Ok(())
    }

    fn inputs_are_events(&self) -> bool {
        true
    }

    fn before_inputs(&mut self, t: f64) -> Result<()> {
        // An output clock's tick stopped the step here, in Event Mode.
        if self.stopped_at().is_none() {
            self.fmu.enter_event_mode(t)?;
        }
        if let Some(c) = &mut self.clocks {
            c.activate_due(&mut self.fmu, t)?;
        }
        Ok(())
    }

    fn after_inputs(&mut self, t: f64) -> Result<()> {
        if let Some(c) = &mut self.clocks {
            // A linked output clock that ticks now waits for another exchange at `t`.
            if c.read_output_clocks(&mut self.fmu, t)? {
                return Ok(());
            }
            c.before_update(&mut self.fmu, t)?;
        }
        self.with_continuous(t, |c, me| finish_event(me, c, t))
    }

    fn step(&mut self, t: f64, h: f64) -> Result<()> {
        self.with_continuous(t, |c, me| c.advance(me, t, t + h))
    }

    fn solver_report(&self) -> Option<(Report, u64)> {
        let c = self.continuous.as_ref()?;
        let mut report = c.solver.report();
        if let Some(plan) = &self.jacobian {
            report.jacobian_by = Some(plan.describe());
            report.jacobian_calls = plan.calls;
        }
        Some((report, c.events))
    }
}

impl<F: ModelExchangeCalls> ModelExchange<F> {
    /// `f` on the integration state and the instance, the state taken out for the call.
    #[inline]
    fn with_continuous(
        &mut self,
        t: f64,
        f: impl FnOnce(&mut Continuous, &mut ModelExchange<F>) -> Result<()>,
    ) -> Result<()> {
        let Some(mut c) = self.continuous.take() else {
            bail!(
                "{} ({}): internal: t = {t} before the end of initialization",
                self.fmu.name(),
                self.fmu.model_identifier()
            );
        };
        let result = f(&mut c, self);
        self.continuous = Some(c);
        result
    }
}

/// The integration state of one Model Exchange slave between calls.
struct Continuous {
    x: Vec<f64>,
    z: Vec<f64>,
    z_trial: Vec<f64>,
    solver: Integrator,
    rtol: f64,
    /// For a state of nominal 1; `None`: `rtol`.
    atol: Option<f64>,
    next_time_event: Option<f64>,
    events: u64,
}

/// The FMU as the solver's right-hand side: set time and states, get the derivatives; and their
/// Jacobian.
struct FmuRhs<'a, F> {
    me: &'a mut ModelExchange<F>,
}

impl<F: ModelExchangeCalls> Jacobian for FmuRhs<'_, F> {
    fn jacobian(&mut self, t: f64, x: &[f64], fx: &[f64], jac: &mut [f64]) -> Result<()> {
        let me = &mut *self.me;
        put(me, t, x)?;
        let Some(plan) = me.jacobian.as_mut() else {
            bail!(
                "{} ({}): internal: a Jacobian asked before the end of initialization",
                me.fmu.name(),
                me.fmu.model_identifier()
            );
        };
        plan.evaluate(&mut me.fmu, t, x, fx, jac)
    }
}

impl<F: ModelExchangeCalls> Rhs for FmuRhs<'_, F> {
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        let me = &mut *self.me;
        put(me, t, x)?;
        me.fmu.get_derivatives(dx, t)?;
        if let Some(i) = dx.iter().position(|d| !d.is_finite()) {
            bail!(
                "{} ({}): {} at t = {t} returned {} = {}: the derivatives must be finite",
                me.fmu.name(),
                me.fmu.model_identifier(),
                F::GET_DERIVATIVES,
                me.derivative_names[i],
                dx[i]
            );
        }
        Ok(())
    }
}

/// Time and states into the FMU.
fn put<F: ModelExchangeCalls>(me: &mut ModelExchange<F>, t: f64, x: &[f64]) -> Result<()> {
    me.fmu.set_time(t)?;
    me.fmu.set_continuous_states(x, t)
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

fn read_states<F: ModelExchangeCalls>(
    me: &mut ModelExchange<F>,
    c: &mut Continuous,
    t: f64,
) -> Result<()> {
    me.fmu.get_continuous_states(&mut c.x, t)?;
    me.fmu.get_event_indicators(&mut c.z, t)
}

/// The discrete-state update until nothing more changes.
fn event_iteration<F: ModelExchangeCalls>(
    me: &mut ModelExchange<F>,
    c: &mut Continuous,
    t: f64,
) -> Result<()> {
    c.events += 1;
    let jacobian = &mut me.jacobian;
    settle(&mut me.fmu, t, |fmu, info| {
        c.next_time_event = info.next_time_event;
        if info.nominals_changed {
            set_tolerances(fmu, jacobian.as_mut(), c, t)?;
        }
        Ok(())
    })
}

fn set_tolerances<F: ModelExchangeCalls>(
    fmu: &mut F,
    jacobian: Option<&mut JacobianPlan>,
    c: &mut Continuous,
    t: f64,
) -> Result<()> {
    let mut nominals = vec![1.0; c.x.len()];
    if !nominals.is_empty() {
        fmu.get_nominals(&mut nominals, t)?;
    }
    let atol = c.atol.unwrap_or(c.rtol);
    // A nonsensical nominal (zero, negative, NaN) falls back to 1.
    let atol: Vec<f64> = nominals
        .iter()
        .map(|n| atol * if n.is_finite() && *n > 0.0 { *n } else { 1.0 })
        .collect();
    if let Some(plan) = jacobian {
        plan.set_typical(atol.iter().map(|a| a / c.rtol).collect());
    }
    c.solver.set_atol(atol);
    Ok(())
}

/// Leave event mode: event iteration, continuous-time mode, the states and indicators re-read.
fn finish_event<F: ModelExchangeCalls>(
    me: &mut ModelExchange<F>,
    c: &mut Continuous,
    t: f64,
) -> Result<()> {
    event_iteration(me, c, t)?;
    if let Some(clocks) = &mut me.clocks {
        clocks.after_event(&mut me.fmu, t)?;
    }
    me.fmu.enter_continuous_time_mode(t)?;
    read_states(me, c, t)?;
    c.solver.restart();
    Ok(())
}

impl Continuous {
    /// After the exit from initialization mode (the FMU is in event mode): the initial event
    /// iteration.
    fn start<F: ModelExchangeCalls>(
        me: &mut ModelExchange<F>,
        nx: usize,
        nz: usize,
        t0: f64,
        rtol: f64,
        integration: &Integration,
    ) -> Result<Continuous> {
        let mut c = Continuous {
            x: vec![0.0; nx],
            z: vec![0.0; nz],
            z_trial: vec![0.0; nz],
            solver: Integrator::new(integration.method, nx, rtol, vec![rtol; nx]),
            rtol,
            atol: integration.atol,
            next_time_event: None,
            events: 0,
        };
        set_tolerances(&mut me.fmu, me.jacobian.as_mut(), &mut c, t0)?;
        if !output_clock_ticked(&mut me.clocks, &mut me.fmu, t0)? {
            finish_event(me, &mut c, t0)?;
        }
        Ok(c)
    }

    /// Integrate from `t` to `t_end` with the inputs held, handling every event on the way. The
    /// FMU is left at `t_end` with the states there, so its outputs are read at `t_end`; or, where
    /// a linked output clock ticks, in Event Mode at that event (`Clocks::waiting_at`).
    fn advance<F: ModelExchangeCalls>(
        &mut self,
        me: &mut ModelExchange<F>,
        t_start: f64,
        t_end: f64,
    ) -> Result<()> {
        let mut t = t_start;
        while t < t_end {
            // A time event closer than the solver can step is taken where it is due.
            let close = 1e-13 * t.abs().max(1.0);
            if let Some(te) = self.next_time_event
                && te <= t + close
            {
                let at = te.max(t);
                self.put(me, at)?;
                log::debug!("{}: time event at t = {at}", me.fmu.name());
                if !self.handle_event(me, at)? {
                    return Ok(());
                }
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
                let who = me.fmu.name().to_string();
                self.solver
                    .step(&mut FmuRhs { me }, t, &mut self.x, target, &who)
                    .map_err(|e| with_context(me, e, t))?
            };
            self.put(me, t_new)?;
            me.fmu.get_event_indicators(&mut self.z_trial, t_new)?;
            if crossed(&self.z, &self.z_trial) {
                let at = self.locate(me, t, t_new)?;
                log::info!("{}: state event at t = {at}", me.fmu.name());
                if !self.handle_event(me, at)? {
                    return Ok(());
                }
                t = at;
                continue;
            }
            std::mem::swap(&mut self.z, &mut self.z_trial);
            t = t_new;
            let (step_event, terminate) = me.fmu.completed_integrator_step(t)?;
            if terminate {
                return Err(anyhow::Error::new(Terminated {
                    instance: me.fmu.name().to_string(),
                    time: t,
                    how: F::TERMINATED_IN_COMPLETED_STEP,
                }));
            }
            let time_event = self.next_time_event.is_some_and(|te| t >= te);
            if step_event || time_event {
                let kind = if step_event { "step" } else { "time" };
                log::debug!("{}: {kind} event at t = {t}", me.fmu.name());
                if !self.handle_event(me, t)? {
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// Time and states into the FMU (after an accepted step, the solver's last call may have been
    /// a rejected trial).
    fn put<F: ModelExchangeCalls>(&mut self, me: &mut ModelExchange<F>, t: f64) -> Result<()> {
        put(me, t, &self.x)
    }

    /// The earliest domain change in `(lo, hi]` by bisection on the dense output; the FMU and
    /// `x` are left just after it (where the indicator has changed), as the event needs.
    fn locate<F: ModelExchangeCalls>(
        &mut self,
        me: &mut ModelExchange<F>,
        lo: f64,
        hi: f64,
    ) -> Result<f64> {
        let (mut lo, mut hi) = (lo, hi);
        let width = 1e-13 * hi.abs().max(1.0);
        let interpolate = |solver: &Integrator, t: f64, x: &mut [f64]| {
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
            self.put(me, mid)?;
            me.fmu.get_event_indicators(&mut self.z_trial, mid)?;
            if crossed(&self.z, &self.z_trial) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        interpolate(&self.solver, hi, &mut self.x);
        self.put(me, hi)?;
        Ok(hi)
    }

    /// The event at `t`; false where a linked output clock ticks in it and the FMU waits in
    /// Event Mode for the system's exchange (the step ends there).
    fn handle_event<F: ModelExchangeCalls>(
        &mut self,
        me: &mut ModelExchange<F>,
        t: f64,
    ) -> Result<bool> {
        me.fmu.enter_event_mode(t)?;
        if output_clock_ticked(&mut me.clocks, &mut me.fmu, t)? {
            return Ok(false);
        }
        finish_event(me, self, t)?;
        Ok(true)
    }
}

/// A solver failure that is not already an FMU call's message names the FMU and the time.
fn with_context<F: ModelExchangeCalls>(
    me: &ModelExchange<F>,
    e: anyhow::Error,
    t: f64,
) -> anyhow::Error {
    if e.to_string().starts_with(me.fmu.name()) {
        e
    } else {
        anyhow!(
            "{} ({}): integrating from t = {t}: {e:#}",
            me.fmu.name(),
            me.fmu.model_identifier()
        )
    }
}
