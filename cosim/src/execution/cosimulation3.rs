//! An FMI 3.0 Co-Simulation FMU as a slave: instantiated without Event Mode (the FMU handles its
//! events inside the step, FMPy's default), one `fmi3DoStep` per communication step.

use super::fmu_calls::{FmuCalls, delegate_calls};
use super::fmu3::Fmu3;
use super::slave::{Slave, Terminated};
use crate::fmi3::Status;
use anyhow::Result;

pub(super) struct CoSimulation3 {
    fmu: Fmu3,
    /// A step that completed with terminateSimulation: its end point's values are valid and
    /// recorded (as FMPy does); the run ends at the next step.
    terminate_requested: Option<f64>,
}

impl CoSimulation3 {
    pub(super) fn new(fmu: Fmu3) -> CoSimulation3 {
        CoSimulation3 {
            fmu,
            terminate_requested: None,
        }
    }
}

impl Slave for CoSimulation3 {
    delegate_calls!();

    fn exit_initialization(&mut self, t0: f64, _: Option<f64>, _: Option<f64>) -> Result<()> {
        self.fmu.exit_initialization(t0)
    }

    #[inline]
    fn step(&mut self, t: f64, h: f64) -> Result<()> {
        if let Some(time) = self.terminate_requested {
            return Err(anyhow::Error::new(Terminated {
                instance: self.fmu.name().to_string(),
                time,
                how: "terminateSimulation from fmi3DoStep",
            }));
        }
        let outcome = self.fmu.instance.do_step(t, h);
        if outcome.status == Status::Ok && !outcome.terminate {
            return Ok(());
        }
        self.fmu.check("fmi3DoStep", t, outcome.status)?;
        if outcome.terminate {
            self.terminate_requested = Some(t + h);
        }
        Ok(())
    }

    fn reset(&mut self) -> Result<()> {
        self.terminate_requested = None;
        self.fmu.reset()
    }
}
