//! A run one communication point at a time, for a caller that acts between points (a controller
//! or a learning agent in Python, a loop that checks for Ctrl-C), and the members' variables read
//! and written by name between points. `Execution::run` is this loop without the pauses.

use super::ecco_run::EccoRun;
use super::{Execution, Grid, Observer, Terminated, resolve, wiring};
use crate::algorithm::ecco::EccoParameters;
use crate::algorithm::{Algorithm, AlgorithmKind};
use crate::system::Value;
use crate::system::model_description::{Causality, Variability};
use anyhow::{Context, Result, anyhow, bail};
use std::sync::Mutex;

/// How the points of a run are placed.
#[derive(Debug, Clone)]
enum Plan {
    /// On a fixed grid.
    Grid(Grid),
    /// Where ECCO's step-size control puts them.
    Ecco(Box<EccoRun>),
}

/// Where a run stands: how its points are placed and the next one.
#[derive(Debug, Clone)]
pub struct Stepping {
    plan: Plan,
    /// The next point to exchange and record (its index).
    next: usize,
    /// Set once the last point is recorded or an FMU ended the run.
    over: bool,
}

impl Stepping {
    /// The time of the next communication point (after the last: the time the run ended at).
    pub fn time(&self) -> f64 {
        match &self.plan {
            Plan::Grid(grid) => grid.time(self.next.min(grid.steps)),
            Plan::Ecco(run) => run.time(),
        }
    }

    /// Points exchanged and recorded so far.
    pub fn points(&self) -> usize {
        self.next
    }

    /// The run's communication steps (under ECCO: those taken and those left at the present step
    /// size, an estimate).
    pub fn steps(&self) -> usize {
        match &self.plan {
            Plan::Grid(grid) => grid.steps,
            Plan::Ecco(run) => self.next + run.steps_left() - 1,
        }
    }

    /// The next point is the stop time (no step follows it).
    pub fn at_last_point(&self) -> bool {
        match &self.plan {
            Plan::Grid(grid) => self.next == grid.steps,
            Plan::Ecco(run) => run.at_end(),
        }
    }

    /// The ECCO run's state (its step sizes, retries), where ECCO places the points.
    pub fn ecco(&self) -> Option<&EccoRun> {
        match &self.plan {
            Plan::Ecco(run) => Some(run),
            Plan::Grid(_) => None,
        }
    }

    /// Whether the last point has been recorded (or an FMU ended the run).
    pub fn is_over(&self) -> bool {
        self.over
    }
}

impl Execution {
    /// The run's algorithm: the run's choice, else the system's, ECCO's settings over the
    /// system's (or [`EccoParameters::around`] the step `h`), its first step `h`.
    pub fn algorithm(&self, h: f64) -> Result<Algorithm> {
        let system = self.system_algorithm;
        let kind = self.algorithm.unwrap_or(match system {
            Some(Algorithm::Ecco(_)) => AlgorithmKind::Ecco,
            _ => AlgorithmKind::FixedStep,
        });
        Ok(match kind {
            AlgorithmKind::FixedStep => Algorithm::FixedStep,
            AlgorithmKind::Ecco => {
                let base = match system {
                    Some(Algorithm::Ecco(p)) => p,
                    _ => EccoParameters::around(h),
                };
                Algorithm::Ecco(self.ecco.over(base, h))
            }
        })
    }

    /// Checks the grid (or ECCO's settings) and initializes every FMU: the next point is the
    /// start time.
    pub fn begin(&mut self, stop: f64, h: f64) -> Result<Stepping> {
        let plan = match self.algorithm(h)? {
            Algorithm::FixedStep => {
                if self.rollback {
                    bail!("--rollback applies to ECCO's steps: give --algorithm ecco too");
                }
                Plan::Grid(self.grid(stop, h)?)
            }
            Algorithm::Ecco(params) => {
                if self.bonds.is_empty() {
                    bail!(
                        "ECCO steps by the energy its power bonds exchange, and the system has none (an OSP configuration's powerBond connections, or cosim's SSP annotation: see the book's ECCO chapter)"
                    );
                }
                if !self.fixed_step.is_empty() {
                    bail!(
                        "ECCO varies the communication step, and {} cannot handle variable communication step sizes",
                        self.fixed_step.join(", ")
                    );
                }
                if self.rollback {
                    self.check_rollback()?;
                }
                let run =
                    EccoRun::new(params, self.start_time, stop, self.rollback).context("ECCO")?;
                Plan::Ecco(Box::new(run))
            }
        };
        self.initialize(stop)?;
        Ok(Stepping {
            plan,
            next: 0,
            over: false,
        })
    }

    /// The next point: exchange, record (if observed), and step to the point after it unless it
    /// is the last. Returns whether another point follows. An FMU that ends the run (FMI 3.0
    /// `terminateSimulation`) ends it here, after the last whole point, as `run` does.
    #[inline]
    pub fn advance(
        &mut self,
        stepping: &mut Stepping,
        observer: Option<&mut dyn Observer>,
    ) -> Result<bool> {
        if stepping.over {
            return Ok(false);
        }
        let t = stepping.time();
        let last = stepping.at_last_point();
        let done = match &mut stepping.plan {
            Plan::Grid(grid) => {
                let k = stepping.next;
                let step = (k < grid.steps).then(|| grid.step(k));
                self.point(t, step, observer)
            }
            Plan::Ecco(run) => self.ecco_point(run, observer),
        };
        match done {
            Err(e) if e.downcast_ref::<Terminated>().is_some() => {
                log::warn!("{e}; the run ends at t = {t}");
                self.terminated = Some(t);
                stepping.over = true;
                return Ok(false);
            }
            other => other?,
        }
        stepping.next += 1;
        stepping.over = last;
        Ok(!stepping.over)
    }

    /// The observer's rows stored, then `fmi2Terminate` (or its like) at the time the run ended.
    pub fn end(&mut self, stepping: &Stepping, observer: Option<&mut dyn Observer>) -> Result<()> {
        if let Some(observer) = observer {
            observer.finish()?;
        }
        let t = self.terminated.unwrap_or_else(|| stepping.time());
        self.terminate(t)
    }

    /// The member and variable index of `INSTANCE.VARIABLE`.
    fn find(&self, name: &str) -> Result<(usize, usize)> {
        let (instance, variable) = name
            .split_once('.')
            .with_context(|| format!("`{name}`: expected INSTANCE.VARIABLE"))?;
        let (ci, var) = wiring::split_name(&self.members, instance, variable)?;
        let vi = self.members[ci].variable(&var)?;
        Ok((ci, vi))
    }

    /// The value an FMU holds now for `INSTANCE.VARIABLE` (any causality), read from the FMU on
    /// its own thread: between points, the outputs after the last step.
    pub fn value(&mut self, name: &str, time: f64) -> Result<Value> {
        let (ci, vi) = self.find(name)?;
        let read = Mutex::new(None);
        self.lanes.each_of(&mut self.members, &[ci], |m| {
            let value = m.get_value(vi, time)?;
            *read.lock().unwrap_or_else(|p| p.into_inner()) = Some(value);
            Ok(())
        })?;
        let value = read.into_inner().unwrap_or_else(|p| p.into_inner());
        value.ok_or_else(|| anyhow!("internal: {name} was not read"))
    }

    /// Sets `INSTANCE.VARIABLE` to `text` (parsed as its type) between points: an input no
    /// connection feeds, or a tunable parameter; the next step sees it.
    pub fn set_value(&mut self, name: &str, text: &str, time: f64) -> Result<()> {
        let (ci, vi) = self.find(name)?;
        let m = &self.members[ci];
        let v = &m.md.variables[vi];
        let connected = self
            .connected_inputs
            .iter()
            .any(|&(dst, vr)| dst == ci && vr == v.value_reference);
        if connected {
            bail!("{name}: a connection feeds it, so the next exchange would overwrite it");
        }
        let settable = v.causality == Causality::Input
            || (v.causality == Causality::Parameter && v.variability == Variability::Tunable);
        if !settable {
            bail!(
                "{name}: only inputs and tunable parameters can be set during a run (it is a {} {})",
                v.variability.name(),
                v.causality.name()
            );
        }
        if !v.clocks.is_empty() {
            bail!("{name}: a clocked variable is set at its clock's ticks only");
        }
        if m.slave.has_clocks() {
            bail!(
                "{name}: {} has clocks, whose inputs are set in the exchanges at their ticks only",
                m.name
            );
        }
        let value = resolve::parse_text(&m.md, v, text)
            .with_context(|| format!("{name} is {}", v.var_type.name()))?;
        self.lanes.each_of(&mut self.members, &[ci], |m| {
            // Where new inputs are an event (Model Exchange, Event Mode), this is one at `time`,
            // handled as an exchange's: the solver restarts from it.
            let event = m.slave.inputs_are_events();
            if event {
                m.slave.before_inputs(time)?;
            }
            m.set_value(vi, &value, time)
                .with_context(|| format!("setting {name} = {value}"))?;
            if event {
                m.slave.after_inputs(time)?;
            }
            Ok(())
        })
    }

    /// The instances, in the system's order.
    pub fn instances(&self) -> Vec<&str> {
        self.members.iter().map(|m| m.name.as_str()).collect()
    }
}
