//! An FMI 2.0 instance as both FMI 2.0 slaves use it: unpacked, instantiated for the interface its
//! model description was narrowed to, and the status check of every call.

use crate::fmi2::{Instance, Status};
use crate::system::model_description::ModelDescription;
use anyhow::{Result, anyhow};
use std::path::Path;

/// One instantiated FMI 2.0 FMU.
pub(super) struct Fmu2 {
    pub(super) name: String,
    pub(super) model_identifier: String,
    pub(super) instance: Instance,
    /// The unpacked FMU (its binary and resources), alive as long as the instance.
    _unpacked: tempfile::TempDir,
}

impl Fmu2 {
    /// The status of one call: OK passes straight through, everything else is looked at out of line.
    #[inline]
    pub(super) fn check(&self, function: &str, time: f64, status: Status) -> Result<()> {
        match status {
            Status::Ok => Ok(()),
            other => self.check_unusual(function, time, other),
        }
    }

    #[cold]
    #[inline(never)]
    fn check_unusual(&self, function: &str, time: f64, status: Status) -> Result<()> {
        match status {
            Status::Ok => Ok(()),
            Status::Warning => {
                log::warn!(target: &self.name, "{function} at t = {time} returned fmi2Warning");
                Ok(())
            }
            other => Err(self.failure(function, time, other)),
        }
    }

    fn failure(&self, function: &str, time: f64, status: Status) -> anyhow::Error {
        let what = match status {
            Status::Pending => "fmi2Pending (asynchronous steps are not supported)".to_string(),
            other => other.name(),
        };
        super::slave::call_failed(
            &self.name,
            &self.model_identifier,
            function,
            time,
            &what,
            &self.instance.log().recent(),
        )
    }

    /// What both interfaces do the same way: the experiment, initialization mode, reset, terminate.
    pub(super) fn setup(&mut self, tolerance: Option<f64>, t0: f64, stop: f64) -> Result<()> {
        let r = self.instance.setup_experiment(tolerance, t0, stop);
        self.check("fmi2SetupExperiment", t0, r)
    }

    pub(super) fn enter_initialization(&mut self, t0: f64) -> Result<()> {
        let r = self.instance.enter_initialization_mode();
        self.check("fmi2EnterInitializationMode", t0, r)
    }

    pub(super) fn exit_initialization(&mut self, t0: f64) -> Result<()> {
        let r = self.instance.exit_initialization_mode();
        self.check("fmi2ExitInitializationMode", t0, r)
    }

    pub(super) fn reset(&mut self) -> Result<()> {
        let r = self.instance.reset();
        self.check("fmi2Reset", 0.0, r)?;
        self.instance.log().clear();
        Ok(())
    }

    pub(super) fn terminate(&mut self, t: f64) -> Result<()> {
        let r = self.instance.terminate();
        self.check("fmi2Terminate", t, r)
    }
}

/// The `Slave` functions both FMI 2.0 interfaces share, for a slave whose `fmu` field is its
/// [`Fmu2`]: one checked fmi2Get/fmi2Set call per value function, and the experiment,
/// initialization mode, reset and terminate as [`Fmu2`] does them.
macro_rules! fmi2_shared {
    () => {
        fn setup(&mut self, tolerance: Option<f64>, t0: f64, stop: f64) -> anyhow::Result<()> {
            self.fmu.setup(tolerance, t0, stop)
        }
        fn enter_initialization(&mut self, t0: f64) -> anyhow::Result<()> {
            self.fmu.enter_initialization(t0)
        }
        fn reset(&mut self) -> anyhow::Result<()> {
            self.fmu.reset()
        }
        fn terminate(&mut self, t: f64) -> anyhow::Result<()> {
            self.fmu.terminate(t)
        }
        #[inline]
        fn get_real(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.get_real(vrs, out);
            self.fmu.check("fmi2GetReal", t, r)
        }
        #[inline]
        fn get_integer(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.get_integer(vrs, out);
            self.fmu.check("fmi2GetInteger", t, r)
        }
        #[inline]
        fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.get_boolean(vrs, out);
            self.fmu.check("fmi2GetBoolean", t, r)
        }
        fn get_string(&mut self, vrs: &[u32], out: &mut [String], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.get_string(vrs, out);
            self.fmu.check("fmi2GetString", t, r)
        }
        #[inline]
        fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.set_real(vrs, values);
            self.fmu.check("fmi2SetReal", t, r)
        }
        #[inline]
        fn set_integer(&mut self, vrs: &[u32], values: &[i32], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.set_integer(vrs, values);
            self.fmu.check("fmi2SetInteger", t, r)
        }
        #[inline]
        fn set_boolean(&mut self, vrs: &[u32], values: &[i32], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.set_boolean(vrs, values);
            self.fmu.check("fmi2SetBoolean", t, r)
        }
        fn set_string(&mut self, vrs: &[u32], values: &[String], t: f64) -> anyhow::Result<()> {
            let r = self.fmu.instance.set_string(vrs, values)?;
            self.fmu.check("fmi2SetString", t, r)
        }
    };
}
pub(super) use fmi2_shared;

/// Instantiate the FMI 2.0 binary `library` of the unpacked `dir` for `md`'s interface.
pub(super) fn open(
    name: &str,
    library: &Path,
    dir: tempfile::TempDir,
    md: &ModelDescription,
    logging: bool,
) -> Result<Fmu2> {
    let instance = Instance::instantiate(
        library,
        md.interface,
        name,
        &md.guid,
        &dir.path().join("resources"),
        logging,
    )
    .map_err(|e| anyhow!("component {name} ({}): {e:#}", md.model_identifier))?;
    Ok(Fmu2 {
        name: name.to_string(),
        model_identifier: md.model_identifier.clone(),
        instance,
        _unpacked: dir,
    })
}
