//! An FMI 2.0 Co-Simulation FMU as a slave: its own solver, one `fmi2DoStep` per communication step.

use super::errors::Terminated;
use super::fmu_calls::{FmuCalls, delegate_calls};
use super::fmu2::Fmu2;
use super::slave::{Integration, Slave};
use crate::fmi2::Status;
use anyhow::Result;

pub(super) struct CoSimulation2 {
    fmu: Fmu2,
}

impl CoSimulation2 {
    pub(super) fn new(fmu: Fmu2) -> CoSimulation2 {
        CoSimulation2 { fmu }
    }
}

impl Slave for CoSimulation2 {
    delegate_calls!();

    fn reset(&mut self) -> Result<()> {
        self.fmu.reset()
    }

    fn exit_initialization(&mut self, t0: f64, _: &Integration) -> Result<()> {
        self.fmu.exit_initialization(t0)
    }

    #[inline]
    fn step(&mut self, t: f64, h: f64) -> Result<()> {
        match self.fmu.instance.do_step(t, h) {
            Status::Ok => Ok(()),
            other => self.step_not_ok(t, other),
        }
    }
}

impl CoSimulation2 {
    /// Out of line, so that the step above saves no registers for what seldom happens.
    #[cold]
    #[inline(never)]
    fn step_not_ok(&mut self, t: f64, r: Status) -> Result<()> {
        // fmi2Discard with fmi2Terminated set: the FMU ends the simulation (FMI 2.0, 4.2.3).
        if r == Status::Discard
            && let Some((true, last)) = self.fmu.instance.terminated()
        {
            return Err(anyhow::Error::new(Terminated {
                instance: self.fmu.name.clone(),
                time: last.unwrap_or(t),
                how: "fmi2Discard from fmi2DoStep, then fmi2Terminated",
            }));
        }
        self.fmu.check("fmi2DoStep", t, r)
    }
}
