//! One FMI 2.0 Co-Simulation instance over the `fmi` crate's raw C bindings. The crate's own
//! import parses modelDescription.xml with a strict schema (it refuses Dymola's `xmlns:xsi`), so it
//! must not decide what loads: the master reads the XML itself and only borrows the bindings and
//! the crate's variadic logger callback here. Every function the master calls is looked up before
//! the first call (a missing symbol would panic in the bindings), and every slice length is checked.

use crate::c_text::{c_strings, copy_out, lossy};
use crate::logging::FmuLog;
use crate::system::model_description::Interface;
use anyhow::{Result, anyhow, bail};
use fmi::fmi2::binding;
use std::ffi::{CString, c_char};
use std::path::Path;

/// The status of one call, as FMI 2.0 names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A value outside the standard's enumeration.
    Unknown(u32),
}

impl Status {
    #[inline]
    pub(super) fn from_raw(s: binding::fmi2Status) -> Status {
        match s {
            binding::fmi2Status_fmi2OK => Status::Ok,
            binding::fmi2Status_fmi2Warning => Status::Warning,
            binding::fmi2Status_fmi2Discard => Status::Discard,
            binding::fmi2Status_fmi2Error => Status::Error,
            binding::fmi2Status_fmi2Fatal => Status::Fatal,
            binding::fmi2Status_fmi2Pending => Status::Pending,
            other => Status::Unknown(other),
        }
    }

    pub fn name(self) -> String {
        match self {
            Status::Ok => "fmi2OK".into(),
            Status::Warning => "fmi2Warning".into(),
            Status::Discard => "fmi2Discard".into(),
            Status::Error => "fmi2Error".into(),
            Status::Fatal => "fmi2Fatal".into(),
            Status::Pending => "fmi2Pending".into(),
            Status::Unknown(v) => format!("an unknown status {v}"),
        }
    }
}

/// The FMI 2.0 functions of `interface` the master calls that `binding` lacks.
fn missing_symbols(b: &binding::Fmi2Binding, interface: Interface) -> Vec<&'static str> {
    macro_rules! missing {
        ($($f:ident),*) => {{
            let mut missing = Vec::new();
            $(if b.$f.is_err() {
                missing.push(stringify!($f));
            })*
            missing
        }};
    }
    let common = missing!(
        fmi2Instantiate,
        fmi2FreeInstance,
        fmi2SetupExperiment,
        fmi2EnterInitializationMode,
        fmi2ExitInitializationMode,
        fmi2Terminate,
        fmi2Reset,
        fmi2GetReal,
        fmi2GetInteger,
        fmi2GetBoolean,
        fmi2GetString,
        fmi2SetReal,
        fmi2SetInteger,
        fmi2SetBoolean,
        fmi2SetString,
        fmi2SetDebugLogging
    );
    let specific = match interface {
        Interface::CoSimulation => missing!(fmi2DoStep),
        Interface::ModelExchange => missing!(
            fmi2EnterEventMode,
            fmi2NewDiscreteStates,
            fmi2EnterContinuousTimeMode,
            fmi2CompletedIntegratorStep,
            fmi2SetTime,
            fmi2SetContinuousStates,
            fmi2GetEventIndicators,
            fmi2GetContinuousStates,
            fmi2GetDerivatives,
            fmi2GetNominalsOfContinuousStates
        ),
        // Refused at instantiation: FMI 2.0 has no such interface.
        Interface::ScheduledExecution => Vec::new(),
    };
    common.into_iter().chain(specific).collect()
}

/// A file path as the `file:` URI that fmi2Instantiate expects for the resources folder.
pub fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for byte in path.to_string_lossy().bytes() {
        match byte {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' => {
                uri.push(byte as char)
            }
            other => uri.push_str(&format!("%{other:02X}")),
        }
    }
    uri
}

/// fmi2GetX / fmi2SetX over slices of one length.
macro_rules! get_set {
    ($get:ident, $set:ident, $t:ty, $fget:ident, $fset:ident) => {
        #[inline]
        pub fn $get(&mut self, vrs: &[u32], out: &mut [$t]) -> Status {
            assert_eq!(
                vrs.len(),
                out.len(),
                concat!(stringify!($fget), ": lengths differ")
            );
            // SAFETY: both slices hold vrs.len() elements.
            Status::from_raw(unsafe {
                (self.per_step.$get)(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
            })
        }

        #[inline]
        pub fn $set(&mut self, vrs: &[u32], values: &[$t]) -> Status {
            assert_eq!(
                vrs.len(),
                values.len(),
                concat!(stringify!($fset), ": lengths differ")
            );
            // SAFETY: both slices hold vrs.len() elements.
            Status::from_raw(unsafe {
                (self.per_step.$set)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
            })
        }
    };
}

/// The functions called at every communication step, copied out of the binding once: a call is
/// then one indirect jump, without the binding's per-call check that the symbol was found.
struct PerStep {
    get_real: Get<f64>,
    set_real: Set<f64>,
    get_integer: Get<i32>,
    set_integer: Set<i32>,
    get_boolean: Get<i32>,
    set_boolean: Set<i32>,
    do_step: DoStep,
}

type Component = binding::fmi2Component;
type Get<T> = unsafe extern "C" fn(Component, *const u32, usize, *mut T) -> binding::fmi2Status;
type Set<T> = unsafe extern "C" fn(Component, *const u32, usize, *const T) -> binding::fmi2Status;
type DoStep = unsafe extern "C" fn(Component, f64, f64, i32) -> binding::fmi2Status;

/// fmi2DoStep of a Model Exchange FMU, which need not export one: never called by the slaves,
/// and an error if it were.
unsafe extern "C" fn no_do_step(_: Component, _: f64, _: f64, _: i32) -> binding::fmi2Status {
    binding::fmi2Status_fmi2Error
}

impl PerStep {
    /// `None` where the binding lacks one of them (`missing_symbols` says which).
    fn of(b: &binding::Fmi2Binding) -> Option<PerStep> {
        Some(PerStep {
            get_real: *b.fmi2GetReal.as_ref().ok()?,
            set_real: *b.fmi2SetReal.as_ref().ok()?,
            get_integer: *b.fmi2GetInteger.as_ref().ok()?,
            set_integer: *b.fmi2SetInteger.as_ref().ok()?,
            get_boolean: *b.fmi2GetBoolean.as_ref().ok()?,
            set_boolean: *b.fmi2SetBoolean.as_ref().ok()?,
            do_step: b.fmi2DoStep.as_ref().map_or(no_do_step as DoStep, |f| *f),
        })
    }
}

pub struct Instance {
    pub(super) binding: binding::Fmi2Binding,
    pub(super) component: binding::fmi2Component,
    per_step: PerStep,
    /// fmi2Instantiate keeps a pointer to these for the instance's life.
    _callbacks: Box<binding::fmi2CallbackFunctions>,
    /// What this instance logged; the callbacks' environment points here (boxed: a fixed address).
    log: Box<FmuLog>,
    /// The FMU state `save_state` took last (null: none), freed before the instance.
    saved: binding::fmi2FMUstate,
}

// The instance is used by one thread at a time (the sweep workers each own theirs); FMI 2.0 asks
// no more of an importer.
unsafe impl Send for Instance {}

impl Instance {
    /// Load the library and instantiate it for `interface`.
    pub fn instantiate(
        library: &Path,
        interface: Interface,
        name: &str,
        guid: &str,
        resources: &Path,
        logging: bool,
    ) -> Result<Instance> {
        // SAFETY: loading a shared library runs its initializers; that is what importing an FMU is.
        let binding = unsafe { binding::Fmi2Binding::new(library) }
            .map_err(|e| anyhow!("cannot load {}: {e}", library.display()))?;
        let missing = missing_symbols(&binding, interface);
        let per_step = PerStep::of(&binding);
        let (true, Some(per_step)) = (missing.is_empty(), per_step) else {
            bail!(
                "{} does not export {}",
                library.display(),
                missing.join(", ")
            );
        };
        let log = Box::new(FmuLog::default());
        let callbacks = Box::new(binding::fmi2CallbackFunctions {
            logger: Some(cosim_fmi2_logger),
            allocateMemory: Some(libc_calloc),
            freeMemory: Some(libc_free),
            stepFinished: None,
            componentEnvironment: std::ptr::from_ref::<FmuLog>(&log).cast_mut().cast(),
        });
        let c_name = CString::new(name).map_err(|_| anyhow!("instance name contains NUL"))?;
        let c_guid = CString::new(guid).map_err(|_| anyhow!("the GUID contains NUL"))?;
        let c_resources = CString::new(file_uri(resources))
            .map_err(|_| anyhow!("the resource path contains NUL"))?;
        let kind = match interface {
            Interface::CoSimulation => binding::fmi2Type_fmi2CoSimulation,
            Interface::ModelExchange => binding::fmi2Type_fmi2ModelExchange,
            Interface::ScheduledExecution => bail!("FMI 2.0 has no Scheduled Execution"),
        };
        // SAFETY: all pointers are valid C strings; the callbacks outlive the instance.
        let component = unsafe {
            binding.fmi2Instantiate(
                c_name.as_ptr(),
                kind,
                c_guid.as_ptr(),
                c_resources.as_ptr(),
                &*callbacks,
                0,
                i32::from(logging),
            )
        };
        if component.is_null() {
            bail!(
                "fmi2Instantiate returned NULL; the FMU logged: {:?}",
                log.recent()
            );
        }
        Ok(Instance {
            binding,
            component,
            per_step,
            _callbacks: callbacks,
            log,
            saved: std::ptr::null_mut(),
        })
    }

    /// The last lines this instance logged.
    pub fn log(&self) -> &FmuLog {
        &self.log
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: f64) -> Status {
        // SAFETY: a live component of this binding.
        Status::from_raw(unsafe {
            self.binding.fmi2SetupExperiment(
                self.component,
                i32::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                1,
                stop,
            )
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        // SAFETY: a live component.
        Status::from_raw(unsafe { self.binding.fmi2EnterInitializationMode(self.component) })
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        // SAFETY: a live component.
        Status::from_raw(unsafe { self.binding.fmi2ExitInitializationMode(self.component) })
    }

    pub fn terminate(&mut self) -> Status {
        // SAFETY: a live component.
        Status::from_raw(unsafe { self.binding.fmi2Terminate(self.component) })
    }

    pub fn reset(&mut self) -> Status {
        // SAFETY: a live component.
        Status::from_raw(unsafe { self.binding.fmi2Reset(self.component) })
    }

    /// Does the FMU export the FMU state functions (used only where it says it can)?
    pub fn has_fmu_state(&self) -> bool {
        self.binding.fmi2GetFMUstate.is_ok()
            && self.binding.fmi2SetFMUstate.is_ok()
            && self.binding.fmi2FreeFMUstate.is_ok()
    }

    /// `fmi2GetFMUstate` into the one saved state (the FMU may reuse its memory); checked by the
    /// caller with `has_fmu_state`.
    pub fn save_state(&mut self) -> Status {
        // SAFETY: a live component whose binding has the function; the out-pointer holds null or
        // a state this instance gave and nobody else holds.
        Status::from_raw(unsafe {
            self.binding
                .fmi2GetFMUstate(self.component, &mut self.saved)
        })
    }

    /// `fmi2SetFMUstate` back to the saved state; `None` where none was saved.
    pub fn restore_state(&mut self) -> Option<Status> {
        if self.saved.is_null() {
            return None;
        }
        // SAFETY: as above; the state came from this instance and is not freed.
        Some(Status::from_raw(unsafe {
            self.binding.fmi2SetFMUstate(self.component, self.saved)
        }))
    }

    #[inline]
    pub fn do_step(&mut self, time: f64, h: f64) -> Status {
        // SAFETY: a live component.
        Status::from_raw(unsafe { (self.per_step.do_step)(self.component, time, h, 1) })
    }

    /// After fmi2Discard from fmi2DoStep: does the FMU ask to end the simulation, and when did its
    /// last step succeed? `None` where the FMU does not export the status functions.
    pub fn terminated(&mut self) -> Option<(bool, Option<f64>)> {
        if self.binding.fmi2GetBooleanStatus.is_err() {
            return None;
        }
        let mut flag = 0;
        // SAFETY: a live component; the status kind is one FMI 2.0 defines.
        let s = unsafe {
            self.binding.fmi2GetBooleanStatus(
                self.component,
                binding::fmi2StatusKind_fmi2Terminated,
                &mut flag,
            )
        };
        if Status::from_raw(s) != Status::Ok {
            return None;
        }
        let mut time = f64::NAN;
        let last = self.binding.fmi2GetRealStatus.is_ok()
            // SAFETY: as above.
            && Status::from_raw(unsafe {
                self.binding.fmi2GetRealStatus(
                    self.component,
                    binding::fmi2StatusKind_fmi2LastSuccessfulTime,
                    &mut time,
                )
            }) == Status::Ok;
        Some((flag != 0, last.then_some(time)))
    }

    get_set!(get_real, set_real, f64, fmi2GetReal, fmi2SetReal);
    get_set!(
        get_integer,
        set_integer,
        i32,
        fmi2GetInteger,
        fmi2SetInteger
    );
    // fmi2Boolean values: 0 or 1 as a C int.
    get_set!(
        get_boolean,
        set_boolean,
        i32,
        fmi2GetBoolean,
        fmi2SetBoolean
    );

    /// Strings are copied out at once: the FMU's pointers live only until its next call.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Status {
        assert_eq!(vrs.len(), out.len(), "fmi2GetString: lengths differ");
        let mut raw: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let status = Status::from_raw(unsafe {
            self.binding
                .fmi2GetString(self.component, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr())
        });
        if matches!(status, Status::Ok | Status::Warning) {
            copy_out(&raw, out);
        }
        status
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<Status> {
        assert_eq!(vrs.len(), values.len(), "fmi2SetString: lengths differ");
        let owned = c_strings(values)?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays hold vrs.len() elements; the strings live across the call.
        Ok(Status::from_raw(unsafe {
            self.binding
                .fmi2SetString(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_ptr())
        }))
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if !self.saved.is_null() {
            // SAFETY: a state of this live component, freed once.
            unsafe {
                self.binding
                    .fmi2FreeFMUstate(self.component, &mut self.saved)
            };
        }
        // SAFETY: the component is live and freed once.
        unsafe { self.binding.fmi2FreeInstance(self.component) }
    }
}

unsafe extern "C" {
    /// src/fmi2/logger.c: formats the printf-style message, then calls `cosim_fmi2_log`.
    fn cosim_fmi2_logger(
        environment: binding::fmi2ComponentEnvironment,
        instance: binding::fmi2String,
        status: binding::fmi2Status,
        category: binding::fmi2String,
        message: binding::fmi2String,
        ...
    );
}

/// An FMU's log message: kept by its instance's `FmuLog` (the environment we gave it) for failure
/// reports, and to the `log` crate with the instance name as target. NULL strings and unknown
/// statuses are tolerated; no panic may unwind into the FMU.
#[unsafe(no_mangle)]
extern "C" fn cosim_fmi2_log(
    environment: binding::fmi2ComponentEnvironment,
    instance: binding::fmi2String,
    status: binding::fmi2Status,
    category: binding::fmi2String,
    message: binding::fmi2String,
) {
    let _ = std::panic::catch_unwind(|| {
        let level = match Status::from_raw(status) {
            Status::Ok | Status::Pending => log::Level::Info,
            Status::Warning => log::Level::Warn,
            Status::Discard => log::Level::Trace,
            Status::Error | Status::Fatal | Status::Unknown(_) => log::Level::Error,
        };
        // SAFETY: a non-NULL environment is the boxed FmuLog of a live instance (Instance owns it
        // and frees the component first); an FMU that passes NULL is only shown, not kept.
        let kept = unsafe { environment.cast::<FmuLog>().as_ref() };
        crate::logging::fmu_message(
            kept,
            &lossy(instance),
            level,
            &lossy(category),
            &lossy(message),
        );
    });
}

unsafe extern "C" fn libc_calloc(count: usize, size: usize) -> *mut std::ffi::c_void {
    // SAFETY: the C allocator, as FMI 2.0 asks for.
    unsafe { calloc(count, size) }
}

unsafe extern "C" fn libc_free(p: *mut std::ffi::c_void) {
    // SAFETY: frees what libc_calloc gave out.
    unsafe { free(p) }
}

unsafe extern "C" {
    fn calloc(count: usize, size: usize) -> *mut std::ffi::c_void;
    fn free(p: *mut std::ffi::c_void);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris_are_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/res%")),
            "file:///tmp/a%20b/res%25"
        );
    }
}
