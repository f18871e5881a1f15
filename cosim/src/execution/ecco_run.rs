//! What an ECCO run keeps between its points: the power bonds resolved to the members' variables,
//! the step-size controller and the clock in whole nanoseconds, and its report.

use super::member::Member;
use crate::algorithm::ecco::{EccoParameters, StepController};
use crate::system::PowerBond;
use crate::system::model_description::VarType;
use anyhow::{Context, Result, anyhow, bail};

/// A bond's variables as (member, value reference): side a's input and output, then side b's.
#[derive(Debug, Clone)]
pub(super) struct Bond {
    pub(super) vars: [(usize, u32); 4],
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
    pub(super) controller: StepController,
    pub(super) start: f64,
    pub(super) stop: f64,
    pub(super) now: i64,
    pub(super) end: i64,
    pub(super) rollback: bool,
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
        if !(1.0..9.2e18).contains(&end) {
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

    pub(super) fn time_at(&self, ns: i64) -> f64 {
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
