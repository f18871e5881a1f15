//! An FMI 2.0 Co-Simulation FMU as a slave: its own solver, one `fmi2DoStep` per communication step.

use super::fmu_calls::{CoSimulation2Calls, delegate_calls};
use super::slave::{Integration, Slave};
use anyhow::Result;

pub(super) struct CoSimulation2<F> {
    fmu: F,
}

impl<F: CoSimulation2Calls> CoSimulation2<F> {
    pub(super) fn new(fmu: F) -> CoSimulation2<F> {
        CoSimulation2 { fmu }
    }
}

impl<F: CoSimulation2Calls> Slave for CoSimulation2<F> {
    delegate_calls!();

    fn reset(&mut self) -> Result<()> {
        self.fmu.reset()
    }

    fn exit_initialization(&mut self, t0: f64, _: &Integration) -> Result<()> {
        self.fmu.exit_initialization(t0)
    }

    #[inline]
    fn step(&mut self, t: f64, h: f64) -> Result<()> {
        self.fmu.do_step(t, h)
    }

    fn can_save_state(&self) -> bool {
        self.fmu.can_save_state()
    }

    fn save_state(&mut self, t: f64) -> Result<()> {
        self.fmu.save_state(t)
    }

    fn restore_state(&mut self, t: f64) -> Result<()> {
        self.fmu.restore_state(t)
    }
}
