//! The C ABI: pointer and length checks, panic containment, and the `export_fmi2!` macro that
//! gives a model crate all 44 FMI 2.0 functions (Co-Simulation and Model Exchange).

use crate::Model;
use crate::c_abi::{c_str, guarded, instance, null_array, panic_text, slice, slice_mut};
use crate::fmi2::ffi::fmi2Status::*;
use crate::fmi2::ffi::*;
use crate::instance::{Instance, Interface, Snapshot};
use crate::logging::Logger;
use crate::state::Function;
use std::ffi::{CStr, c_char};
use std::panic::catch_unwind;

pub use crate::uri::resource_path;

mod exchange;
pub use exchange::*;

pub fn types_platform() -> *const c_char {
    FMI2_TYPES_PLATFORM.as_ptr()
}

pub fn version() -> *const c_char {
    FMI2_VERSION.as_ptr()
}

/// # Safety
/// FMI 2.0 `fmi2Instantiate` contract: strings NUL-terminated or NULL, `functions` NULL or valid.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let id = M::info().model_identifier;
    let result = catch_unwind(|| {
        if functions.is_null() {
            eprintln!("{id}: fmi2Instantiate: callback functions are NULL");
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL, per contract a valid struct; copied.
        let functions = unsafe { *functions };
        if functions.logger.is_none() {
            eprintln!("{id}: fmi2Instantiate: the logger callback is NULL");
            return std::ptr::null_mut();
        }
        let name = unsafe { c_str(instance_name) }.map(CStr::to_owned);
        let name_for_log = name.clone().unwrap_or_else(|| c"?".to_owned());
        let logger = Logger::new(
            functions.logger,
            functions.componentEnvironment,
            name_for_log,
            logging_on != fmi2False,
        );
        let refuse = |message: String| {
            logger.log(
                crate::logging::Category::Error,
                &format!("fmi2Instantiate: {message}"),
            );
            std::ptr::null_mut()
        };
        match &name {
            None => return refuse("instanceName is NULL".into()),
            Some(n) if n.is_empty() => return refuse("instanceName is empty".into()),
            _ => {}
        }
        let interface = match fmu_type {
            t if t == fmi2CoSimulation => Interface::CoSimulation,
            t if t == fmi2ModelExchange && M::info().model_exchange => Interface::ModelExchange,
            t if t == fmi2ModelExchange => {
                return refuse(format!(
                    "fmuType fmi2ModelExchange requested; {id} is a Co-Simulation FMU only: it is a sampled system without continuous states"
                ));
            }
            other => {
                return refuse(format!(
                    "fmuType {other} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                ));
            }
        };
        let expected = M::info().guid();
        match unsafe { c_str(guid) } {
            None => return refuse(format!("fmuGUID is NULL; expected {expected}")),
            Some(g) if g.to_bytes() != expected.as_bytes() => {
                return refuse(format!(
                    "fmuGUID {} does not match this binary's {expected}: modelDescription.xml and binary are from different builds",
                    g.to_string_lossy()
                ));
            }
            _ => {}
        }
        let layout = match M::info().layout() {
            Ok(l) => l,
            Err(e) => return refuse(format!("inconsistent variable table: {e}")),
        };
        let resource_dir = match unsafe { c_str(resource_location) } {
            None => None,
            Some(uri) => match resource_path(&uri.to_string_lossy()) {
                Ok(p) => Some(p),
                Err(e) => {
                    if M::info().reads_resources {
                        logger.log(
                            crate::logging::Category::Warning,
                            &format!("fmi2Instantiate: {e}; ignored"),
                        );
                    }
                    None
                }
            },
        };
        let inst = Box::new(Instance::<M>::new(
            logger,
            (crate::api::Api::Fmi2, interface),
            layout,
            resource_dir,
        ));
        Box::into_raw(inst) as fmi2Component
    });
    result.unwrap_or_else(|payload| {
        eprintln!(
            "{id}: fmi2Instantiate: internal error: {}",
            panic_text(payload.as_ref())
        );
        std::ptr::null_mut()
    })
}

/// # Safety
/// `c` is NULL or from `fmi2Instantiate`; it is not used afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    unsafe { free_instance_as::<M>("fmi2FreeInstance", c) }
}

/// `fmi2FreeInstance` and `fmi3FreeInstance`, `name` the caller's.
///
/// # Safety
/// As for [`free_instance`].
pub(crate) unsafe fn free_instance_as<M: Model>(name: &str, c: fmi2Component) {
    let _ = catch_unwind(|| {
        if c.is_null() {
            return;
        }
        let Some(inst) = (unsafe { instance::<M>(c, name) }) else {
            return;
        };
        // Freeing is the one call a fatal instance still takes.
        if inst.machine != crate::state::Machine::Fatal && !inst.allowed(Function::Reset, name) {
            return;
        }
        inst.retire();
        // SAFETY: created by Box::into_raw in instantiate; retired so a second free is refused.
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) });
    });
}

/// # Safety
/// FMI 2.0 contract for `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        set_debug_logging_as::<M>(
            "fmi2SetDebugLogging",
            c,
            logging_on != fmi2False,
            n,
            categories,
        )
    }
}

/// `fmi2SetDebugLogging` and `fmi3SetDebugLogging`, `name` the caller's.
///
/// # Safety
/// As for [`set_debug_logging`].
pub(crate) unsafe fn set_debug_logging_as<M: Model>(
    name: &str,
    c: fmi2Component,
    logging_on: bool,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::SetDebugLogging, |inst| {
            let Some(list) = slice(categories, n) else {
                return null_array(inst, name, "categories[]", n);
            };
            let mut names = Vec::with_capacity(n);
            for &p in list {
                match c_str(p) {
                    Some(s) => names.push(s.to_bytes()),
                    None => return inst.error(&format!("{name}: a category name is NULL")),
                }
            }
            inst.set_debug_logging(logging_on, &names)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    unsafe {
        guarded::<M>(
            c,
            "fmi2SetupExperiment",
            Function::SetupExperiment,
            |inst| inst.setup_experiment(start, (stop_defined != fmi2False).then_some(stop)),
        )
    }
}

macro_rules! simple {
    ($fn_name:ident, $c_name:literal, $function:expr, $method:ident) => {
        /// # Safety
        /// FMI 2.0 contract.
        pub unsafe fn $fn_name<M: Model>(c: fmi2Component) -> fmi2Status {
            unsafe { guarded::<M>(c, $c_name, $function, |inst| inst.$method()) }
        }
    };
}
simple!(
    enter_initialization_mode,
    "fmi2EnterInitializationMode",
    Function::EnterInitializationMode,
    enter_initialization_mode
);
simple!(
    exit_initialization_mode,
    "fmi2ExitInitializationMode",
    Function::ExitInitializationMode,
    exit_initialization_mode
);
simple!(terminate, "fmi2Terminate", Function::Terminate, terminate);
simple!(reset, "fmi2Reset", Function::Reset, reset);

macro_rules! getter {
    ($fn_name:ident, $c_name:literal, $t:ty, |$inst:ident, $vrs:ident, $out:ident| $body:expr) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` point to `nvr` elements each.
        pub unsafe fn $fn_name<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> fmi2Status {
            unsafe {
                guarded::<M>(c, $c_name, Function::GetValue, |$inst| {
                    let Some($vrs) = slice(vr, nvr) else {
                        return null_array($inst, $c_name, "vr[]", nvr);
                    };
                    let Some($out) = slice_mut(value, nvr) else {
                        return null_array($inst, $c_name, "value[]", nvr);
                    };
                    $body
                })
            }
        }
    };
}
getter!(get_real, "fmi2GetReal", fmi2Real, |inst, vrs, out| inst
    .get_real(vrs, out));
getter!(
    get_integer,
    "fmi2GetInteger",
    fmi2Integer,
    |inst, vrs, out| inst.get_integer(vrs, out)
);
getter!(
    get_boolean,
    "fmi2GetBoolean",
    fmi2Boolean,
    |inst, vrs, _out| inst.no_variables_of_type(vrs, "fmi2GetBoolean", "Boolean")
);
getter!(
    get_string,
    "fmi2GetString",
    fmi2String,
    |inst, vrs, _out| inst.no_variables_of_type(vrs, "fmi2GetString", "String")
);

macro_rules! setter {
    ($fn_name:ident, $c_name:literal, $t:ty, $function:expr, |$inst:ident, $vrs:ident, $vals:ident| $body:expr) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` point to `nvr` elements each.
        pub unsafe fn $fn_name<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> fmi2Status {
            unsafe {
                guarded::<M>(c, $c_name, $function, |$inst| {
                    let Some($vrs) = slice(vr, nvr) else {
                        return null_array($inst, $c_name, "vr[]", nvr);
                    };
                    let Some($vals) = slice(value, nvr) else {
                        return null_array($inst, $c_name, "value[]", nvr);
                    };
                    $body
                })
            }
        }
    };
}
setter!(
    set_real,
    "fmi2SetReal",
    fmi2Real,
    Function::SetReal,
    |inst, vrs, vals| inst.set_real(vrs, vals)
);
setter!(
    set_integer,
    "fmi2SetInteger",
    fmi2Integer,
    Function::SetOther,
    |inst, vrs, vals| inst.set_integer(vrs, vals)
);
setter!(
    set_boolean,
    "fmi2SetBoolean",
    fmi2Boolean,
    Function::SetOther,
    |inst, vrs, _vals| inst.no_variables_of_type(vrs, "fmi2SetBoolean", "Boolean")
);
setter!(
    set_string,
    "fmi2SetString",
    fmi2String,
    Function::SetOther,
    |inst, vrs, _vals| inst.no_variables_of_type(vrs, "fmi2SetString", "String")
);

/// The state behind `state` when `inst` handed it out and has not freed it; never reads
/// through any other pointer.
fn snapshot<'a, M: Model>(
    inst: &Instance<M>,
    state: fmi2FMUstate,
    function: &str,
) -> Result<&'a mut Snapshot<M>, fmi2Status> {
    if state.is_null() {
        return Err(inst.error(&format!("{function}: FMUstate is NULL")));
    }
    let state = state as *mut Snapshot<M>;
    if !inst.owns(state) {
        return Err(inst.error(&format!(
            "{function}: FMUstate is not a live state of this instance (freed, or from another instance)"
        )));
    }
    // SAFETY: a live Box owned by the instance, separate from the instance's own memory.
    Ok(unsafe { &mut *state })
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { get_fmu_state_as::<M>("fmi2GetFMUstate", c, state) }
}

/// [`get_fmu_state`] for both versions, `name` the caller's.
///
/// # Safety
/// As for [`get_fmu_state`].
pub(crate) unsafe fn get_fmu_state_as<M: Model>(
    name: &str,
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::FmuState, |inst| {
            if state.is_null() {
                return inst.error(&format!("{name}: FMUstate pointer is NULL"));
            }
            if (*state).is_null() {
                let snapshot = inst.snapshot();
                *state = inst.adopt(snapshot) as fmi2FMUstate;
                return fmi2OK;
            }
            match snapshot::<M>(inst, *state, name) {
                Ok(s) => {
                    inst.overwrite_snapshot(s);
                    fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe { set_fmu_state_as::<M>("fmi2SetFMUstate", c, state) }
}

/// [`set_fmu_state`] for both versions, `name` the caller's.
///
/// # Safety
/// As for [`set_fmu_state`].
pub(crate) unsafe fn set_fmu_state_as<M: Model>(
    name: &str,
    c: fmi2Component,
    state: fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::FmuState, |inst| {
            match snapshot::<M>(inst, state, name) {
                Ok(s) => inst.restore(s),
                Err(status) => status,
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { free_fmu_state_as::<M>("fmi2FreeFMUstate", c, state) }
}

/// [`free_fmu_state`] for both versions, `name` the caller's.
///
/// # Safety
/// As for [`free_fmu_state`].
pub(crate) unsafe fn free_fmu_state_as<M: Model>(
    name: &str,
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::FmuState, |inst| {
            if state.is_null() {
                return inst.error(&format!("{name}: FMUstate pointer is NULL"));
            }
            if (*state).is_null() {
                return fmi2OK;
            }
            match snapshot::<M>(inst, *state, name) {
                Ok(s) => {
                    inst.release(s);
                    *state = std::ptr::null_mut();
                    fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe { serialized_fmu_state_size_as::<M>("fmi2SerializedFMUstateSize", c, state, size) }
}

/// [`serialized_fmu_state_size`] for both versions, `name` the caller's.
///
/// # Safety
/// As for [`serialized_fmu_state_size`].
pub(crate) unsafe fn serialized_fmu_state_size_as<M: Model>(
    name: &str,
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::FmuState, |inst| {
            if size.is_null() {
                return inst.error(&format!("{name}: size pointer is NULL"));
            }
            match snapshot::<M>(inst, state, name) {
                Ok(s) => {
                    *size = inst.serialize(s).len();
                    fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract: `bytes` holds `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe { serialize_fmu_state_as::<M>("fmi2SerializeFMUstate", c, state, bytes, size) }
}

/// [`serialize_fmu_state`] for both versions, `name` the caller's.
///
/// # Safety
/// As for [`serialize_fmu_state`].
pub(crate) unsafe fn serialize_fmu_state_as<M: Model>(
    name: &str,
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::FmuState, |inst| {
            let s = match snapshot::<M>(inst, state, name) {
                Ok(s) => s,
                Err(status) => return status,
            };
            let data = inst.serialize(s);
            if size != data.len() {
                let size_function = name.replace("SerializeFMU", "SerializedFMU") + "Size";
                return inst.error(&format!(
                    "{name}: size is {size}, {size_function} says {}",
                    data.len()
                ));
            }
            let Some(out) = slice_mut(bytes as *mut u8, size) else {
                return inst.error(&format!("{name}: serializedState is NULL"));
            };
            out.copy_from_slice(&data);
            fmi2OK
        })
    }
}

/// # Safety
/// FMI 2.0 contract: `bytes` holds `size` readable bytes.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe { deserialize_fmu_state_as::<M>("fmi2DeSerializeFMUstate", c, bytes, size, state) }
}

/// [`deserialize_fmu_state`] for both versions, `name` the caller's.
///
/// # Safety
/// As for [`deserialize_fmu_state`].
pub(crate) unsafe fn deserialize_fmu_state_as<M: Model>(
    name: &str,
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::FmuState, |inst| {
            if state.is_null() {
                return inst.error(&format!("{name}: FMUstate pointer is NULL"));
            }
            let Some(data) = slice(bytes as *const u8, size) else {
                return inst.error(&format!("{name}: serializedState is NULL"));
            };
            let decoded = match inst.deserialize(data) {
                Ok(d) => d,
                Err(e) => return inst.error(&format!("{name}: {e}")),
            };
            if (*state).is_null() {
                *state = inst.adopt(decoded) as fmi2FMUstate;
                return fmi2OK;
            }
            match snapshot::<M>(inst, *state, name) {
                Ok(s) => {
                    *s = *decoded;
                    fmi2OK
                }
                Err(status) => status,
            }
        })
    }
}

/// The functions this FMU declares it does not provide: legal in their states, refused with a reason.
///
/// # Safety
/// As for [`guarded`].
pub unsafe fn unsupported<M: Model>(
    c: fmi2Component,
    name: &str,
    function: Function,
    reason: &str,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, function, |inst| {
            inst.error(&format!("{name}: not supported: {reason}"))
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn do_step<M: Model>(c: fmi2Component, point: fmi2Real, h: fmi2Real) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2DoStep", Function::DoStep, |inst| {
            inst.do_step(point, h)
        })
    }
}

/// `fmi2GetXxxStatus`: only fmi2LastSuccessfulTime (Real) and fmi2Terminated (Boolean) are answered.
///
/// # Safety
/// FMI 2.0 contract: `value` is NULL or writable.
pub unsafe fn get_status<M: Model, T>(
    c: fmi2Component,
    name: &str,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, name, Function::GetStatus, |inst| {
            if value.is_null() {
                return inst.error(&format!("{name}: value pointer is NULL"));
            }
            match answer(inst, kind) {
                Some(v) => {
                    *value = v;
                    fmi2OK
                }
                None => fmi2Discard,
            }
        })
    }
}

pub fn real_status<M: Model>(inst: &Instance<M>, kind: fmi2StatusKind) -> Option<fmi2Real> {
    (kind == fmi2LastSuccessfulTime).then(|| inst.time())
}

pub fn boolean_status<M: Model>(_inst: &Instance<M>, kind: fmi2StatusKind) -> Option<fmi2Boolean> {
    (kind == fmi2Terminated).then_some(fmi2False)
}

pub fn no_status<M: Model, T>(_inst: &Instance<M>, _kind: fmi2StatusKind) -> Option<T> {
    None
}
