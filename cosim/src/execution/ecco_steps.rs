//! A run whose communication step ECCO controls (`algorithm::ecco`): after each step the power
//! bonds' variables are read from the FMUs (inputs as set for the step, outputs as it left them,
//! as libcosim reads them), and their energy residual sets the next step. With rollback, a step
//! above the tolerance is taken again, smaller, from the FMU states saved before it. Clock ticks
//! inside a step stay exchange points of their own, as under fixed step.

use super::member::Member;
use super::{Execution, Observer};
use crate::algorithm::ecco::{BondPowers, EccoParameters, StepController, error_estimate};
use crate::system::PowerBond;
use crate::system::model_description::VarType;
use anyhow::{Context, Result, anyhow, bail};
use std::sync::Mutex;

/// A bond's variables as (member, value reference): side a's input and output, then side b's.
#[derive(Debug, Clone)]
pub(super) struct Bond {
    vars: [(usize, u32); 4],
}

/// The system's power bonds against its members: every variable a scalar Real of an instance.
pub(super) fn resolve_bonds(bonds: &[PowerBond], members: &[Member]) -> Result<Vec<Bond>> {
    let find = |bond: &str, (instance, variable): &(String, String)| -> Result<(usize, u32)> {
        let what = || format!("power bond {bond}: {instance}.{variable}");
        let ci = super::member::find_instance(instance, members).with_context(what)?;
        let vi = members[ci].variable(variable).with_context(what)?;
        let v = &members[ci].md.variables[vi];
        if v.var_type != VarType::Real {
            bail!(
                "{}: a bond's variables are Reals, it is {}",
                what(),
                v.var_type.name()
            );
        }
        Ok((ci, v.value_reference))
    };
    bonds
        .iter()
        .map(|b| {
            Ok(Bond {
                vars: [
                    find(&b.name, &b.a.input)?,
                    find(&b.name, &b.a.output)?,
                    find(&b.name, &b.b.input)?,
                    find(&b.name, &b.b.output)?,
                ],
            })
        })
        .collect()
}

/// What an ECCO run did: its steps, the smallest and largest, and those taken again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EccoReport {
    pub steps: usize,
    pub smallest: f64,
    pub largest: f64,
    pub retries: u64,
    pub params: EccoParameters,
}

/// Where an ECCO run stands: times are whole nanoseconds from the start (libcosim's clock).
#[derive(Debug, Clone)]
pub struct EccoRun {
    controller: StepController,
    start: f64,
    stop: f64,
    now: i64,
    end: i64,
    rollback: bool,
    /// Steps taken again at a smaller size (rollback).
    pub retries: u64,
    /// The smallest and largest step taken (s).
    pub smallest: f64,
    pub largest: f64,
}

impl EccoRun {
    pub(super) fn new(
        params: EccoParameters,
        start: f64,
        stop: f64,
        rollback: bool,
    ) -> Result<EccoRun> {
        let controller = StepController::new(params).map_err(|e| anyhow!(e))?;
        let end = ((stop - start) * 1e9).round();
        if !(end >= 1.0 && end < 9.2e18) {
            bail!("ECCO runs from {start} to {stop}: not a span of whole nanoseconds it can count");
        }
        Ok(EccoRun {
            controller,
            start,
            stop,
            now: 0,
            end: end as i64,
            rollback,
            retries: 0,
            smallest: f64::INFINITY,
            largest: 0.0,
        })
    }

    fn time_at(&self, ns: i64) -> f64 {
        if ns >= self.end {
            self.stop
        } else {
            self.start + ns as f64 / 1e9
        }
    }

    /// The time of the next point.
    pub fn time(&self) -> f64 {
        self.time_at(self.now)
    }

    /// The next point is the stop time.
    pub fn at_end(&self) -> bool {
        self.now >= self.end
    }

    /// The steps left at the present step size (for progress and buffers).
    pub fn steps_left(&self) -> usize {
        let step = self.controller.step().max(1);
        usize::try_from((self.end - self.now).div_euclid(step) + 1).unwrap_or(usize::MAX)
    }

    pub fn params(&self) -> &EccoParameters {
        self.controller.params()
    }

    /// The report after `steps` steps.
    pub fn report(&self, steps: usize) -> EccoReport {
        EccoReport {
            steps,
            smallest: self.smallest,
            largest: self.largest,
            retries: self.retries,
            params: *self.controller.params(),
        }
    }
}

impl Execution {
    /// Every member's state saved (rollback), or the ones that cannot named.
    pub(super) fn check_rollback(&self) -> Result<()> {
        let cannot: Vec<String> = self
            .members
            .iter()
            .filter(|m| !m.slave.can_save_state())
            .map(|m| format!("{} ({})", m.name, m.md.model_identifier))
            .collect();
        if !cannot.is_empty() {
            bail!(
                "--rollback sets the FMUs back to their state before a step, and {} cannot (its model does not say canGetAndSetFMUstate, or it runs as Model Exchange, in Event Mode or in a worker process)",
                cannot.join(", ")
            );
        }
        if !self.clocked.is_empty() {
            bail!(
                "--rollback does not take steps with clock ticks inside them again: the system has clocks"
            );
        }
        Ok(())
    }

    fn read_real(&mut self, (ci, vr): (usize, u32), t: f64) -> Result<f64> {
        let read = Mutex::new(f64::NAN);
        self.lanes.each_of(&mut self.members, &[ci], |m| {
            let mut out = [0.0];
            m.slave.get_real(&[vr], &mut out, t)?;
            *read.lock().unwrap_or_else(|p| p.into_inner()) = out[0];
            Ok(())
        })?;
        Ok(read.into_inner().unwrap_or_else(|p| p.into_inner()))
    }

    /// Each bond's powers at `t`, read from the FMUs.
    fn bond_powers(&mut self, t: f64) -> Result<Vec<BondPowers>> {
        let mut out = Vec::with_capacity(self.bonds.len());
        for i in 0..self.bonds.len() {
            let [ua, ya, ub, yb] = self.bonds[i].vars;
            out.push(BondPowers {
                a: self.read_real(ua, t)? * self.read_real(ya, t)?,
                b: self.read_real(ub, t)? * self.read_real(yb, t)?,
            });
        }
        Ok(out)
    }

    /// The next point of an ECCO run: exchange and record it, then (unless it is the stop time)
    /// step at the controller's size, again smaller where rollback rejects it.
    pub(super) fn ecco_point(
        &mut self,
        run: &mut EccoRun,
        observer: Option<&mut dyn Observer>,
    ) -> Result<()> {
        let t = run.time();
        self.exchange_point(t)?;
        if let Some(o) = observer {
            self.record(t, o)?;
        }
        if run.at_end() {
            return Ok(());
        }
        let mut size = run.controller.step().min(run.end - run.now);
        loop {
            if run.rollback {
                self.lanes
                    .each(&mut self.members, |m| m.slave.save_state(t))?;
            }
            let to = run.time_at(run.now + size);
            let h = to - t;
            if self.clocked.is_empty() {
                self.step(t, h)?;
            } else {
                self.step_through_ticks(t, h)?;
            }
            let powers = self.bond_powers(to)?;
            let err = error_estimate(&powers, h, run.controller.params());
            if run.rollback
                && let Some(smaller) = run.controller.retry(err, size, h)
            {
                self.lanes
                    .each(&mut self.members, |m| m.slave.restore_state(t))?;
                log::debug!(
                    "t = {t}: step {h} s rejected (error {err:.3}), again at {} s",
                    smaller as f64 / 1e9
                );
                run.retries += 1;
                size = smaller;
                continue;
            }
            run.controller.accept(err, h);
            run.smallest = run.smallest.min(h);
            run.largest = run.largest.max(h);
            run.now += size;
            return Ok(());
        }
    }
}
