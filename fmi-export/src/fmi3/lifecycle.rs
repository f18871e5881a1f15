//! The FMI 3.0 calls of an instance's life: instantiation of each interface, Initialization
//! Mode, the step, and the calls that only change its state.

use super::guard::guarded3;
use crate::Model;
use crate::api::Api;
use crate::c_abi::{c_str, panic_text};
use crate::fmi2::ffi::fmi2Status;
use crate::fmi3::ffi::*;
use crate::instance::{Instance, Interface};
use crate::logging::{Category, Logger};
use crate::state::Function;
use std::ffi::CStr;
use std::panic::catch_unwind;
use std::path::PathBuf;

pub fn version() -> *const std::ffi::c_char {
    FMI3_VERSION.as_ptr()
}

/// What the three `fmi3Instantiate...` functions share.
pub struct Request {
    pub function: &'static str,
    pub interface: Interface,
    pub instance_name: fmi3String,
    pub token: fmi3String,
    pub resource_path: fmi3String,
    pub logging_on: fmi3Boolean,
    pub environment: fmi3InstanceEnvironment,
    pub log: fmi3LogMessageCallback,
}

/// # Safety
/// FMI 3.0 instantiation contract: strings NUL-terminated or NULL, `log` NULL or valid.
/// `refusal`: a reason the interface's own arguments rule the instance out.
pub unsafe fn instantiate<M: Model>(r: Request, refusal: Option<String>) -> fmi3Instance {
    let id = M::info().model_identifier;
    let function = r.function;
    let result = catch_unwind(|| {
        let name = unsafe { c_str(r.instance_name) }.map(CStr::to_owned);
        let logger = Logger::fmi3(
            r.log,
            r.environment,
            name.clone().unwrap_or_else(|| c"?".to_owned()),
            r.logging_on != fmi3False,
        );
        let refuse = |message: String| {
            // With no logMessage the reason would be lost: say it on stderr as well.
            if r.log.is_none() {
                eprintln!("{id}: {function}: {message}");
            }
            logger.log(Category::Error, &format!("{function}: {message}"));
            std::ptr::null_mut()
        };
        match &name {
            None => return refuse("instanceName is NULL".into()),
            Some(n) if n.is_empty() => return refuse("instanceName is empty".into()),
            _ => {}
        }
        if r.interface == Interface::ModelExchange && !M::info().model_exchange {
            return refuse(format!(
                "{id} is a Co-Simulation FMU only: it is a sampled system without continuous states"
            ));
        }
        if r.interface == Interface::CoSimulation
            && let Some(clock) = &M::info().sample_clock
        {
            return refuse(format!(
                "{id} is a Model Exchange FMU only: its inputs and outputs are clocked by `{}`, which ticks in Event Mode only",
                clock.name
            ));
        }
        if let Some(reason) = refusal {
            return refuse(reason);
        }
        let expected = M::info().guid();
        match unsafe { c_str(r.token) } {
            None => return refuse(format!("instantiationToken is NULL; expected {expected}")),
            Some(t) if t.to_bytes() != expected.as_bytes() => {
                return refuse(format!(
                    "instantiationToken {} does not match this binary's {expected}: modelDescription.xml and binary are from different builds",
                    t.to_string_lossy()
                ));
            }
            _ => {}
        }
        let layout = match M::info().layout() {
            Ok(l) => l,
            Err(e) => return refuse(format!("inconsistent variable table: {e}")),
        };
        // FMI 3.0 passes a native path (with a trailing separator), not a URI.
        let resource_dir = unsafe { c_str(r.resource_path) }
            .map(|p| PathBuf::from(p.to_string_lossy().into_owned()));
        if M::info().reads_resources
            && let Some(dir) = &resource_dir
            && !dir.is_dir()
        {
            logger.log(
                Category::Warning,
                &format!("{function}: resourcePath {} is not a folder", dir.display()),
            );
        }
        let inst = Instance::<M>::new(logger, (Api::Fmi3, r.interface), layout, resource_dir);
        Box::into_raw(Box::new(inst)) as fmi3Instance
    });
    result.unwrap_or_else(|payload| {
        eprintln!(
            "{id}: {function}: internal error: {}",
            panic_text(payload.as_ref())
        );
        std::ptr::null_mut()
    })
}

/// `fmi3InstantiateCoSimulation`'s own arguments: what this FMU cannot honour.
pub fn co_simulation_refusal(
    event_mode_used: fmi3Boolean,
    n_required_intermediate: usize,
) -> Option<String> {
    if event_mode_used != fmi3False {
        return Some(
            "eventModeUsed = true, but this FMU has no Event Mode in Co-Simulation (hasEventMode=\"false\")"
                .into(),
        );
    }
    if n_required_intermediate > 0 {
        return Some(format!(
            "{n_required_intermediate} required intermediate variables, but this FMU provides no intermediate update (providesIntermediateUpdate=\"false\")"
        ));
    }
    None
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> fmi3Status {
    unsafe {
        guarded3::<M>(
            c,
            "fmi3EnterInitializationMode",
            Function::EnterInitializationMode,
            |inst| {
                let stop = (stop_defined != fmi3False).then_some(stop);
                match inst.setup_experiment(start, stop) {
                    fmi2Status::fmi2OK => inst.enter_initialization_mode(),
                    refused => refused,
                }
            },
        )
    }
}

macro_rules! simple {
    ($fn_name:ident, $c_name:literal, $function:expr, $method:ident) => {
        /// # Safety
        /// FMI 3.0 contract.
        pub unsafe fn $fn_name<M: Model>(c: fmi3Instance) -> fmi3Status {
            unsafe { guarded3::<M>(c, $c_name, $function, |inst| inst.$method()) }
        }
    };
}
simple!(
    exit_initialization_mode,
    "fmi3ExitInitializationMode",
    Function::ExitInitializationMode,
    exit_initialization_mode
);
simple!(
    enter_event_mode,
    "fmi3EnterEventMode",
    Function::EnterEventModeFmi3,
    enter_event_mode
);
simple!(terminate, "fmi3Terminate", Function::Terminate, terminate);
simple!(reset, "fmi3Reset", Function::Reset, reset);
simple!(
    enter_continuous_time_mode,
    "fmi3EnterContinuousTimeMode",
    Function::EnterContinuousTimeMode,
    enter_continuous_time_mode
);

#[cold]
#[inline(never)]
fn null_flags<M: Model>(inst: &Instance<M>) -> fmi2Status {
    inst.error(
        "fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
    )
}

/// # Safety
/// FMI 3.0 contract: the four out-pointers are writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    point: fmi3Float64,
    h: fmi3Float64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, "fmi3DoStep", Function::DoStep, |inst| {
            let flags = [event_handling_needed, terminate_simulation, early_return];
            // The least of the four addresses is 0 if any is NULL: a few scalar instructions at
            // every step, where four tests are turned into vector code longer than that.
            let least = [flags[0].addr(), flags[1].addr(), flags[2].addr()]
                .into_iter()
                .fold(last_successful_time.addr(), usize::min);
            if least == 0 {
                return null_flags(inst);
            }
            // No events and no early return in Co-Simulation (written before the step, so that
            // the step keeps fewer pointers); the time reached either way.
            for flag in flags {
                *flag = fmi3False;
            }
            let result = inst.do_step(point, h);
            *last_successful_time = inst.time();
            result
        })
    }
}
