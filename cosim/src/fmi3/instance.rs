//! One FMI 3.0 instance over the `fmi` crate's raw bindings: instantiation for Co-Simulation
//! (without Event Mode: the FMU handles its events inside `fmi3DoStep`, as FMPy's default does; or
//! with Event Mode and early return, the importer handling them), Model Exchange (the event
//! calls in `exchange.rs`) or Scheduled Execution (model partitions activated at their clocks'
//! ticks, the FMU's clock updates noted by a callback), the initialization calls, the FMU state,
//! typed getters and setters, and the step with its out-flags. Every call returns the FMU's
//! status; the slave decides what it means.

use super::per_step::PerStep;
use crate::c_text::{c_strings, copy_out, lossy};
use crate::logging::FmuLog;
use crate::system::model_description::Interface;
use anyhow::{Result, anyhow, bail};
use fmi::fmi3::binding;
use std::ffi::{CString, c_char};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// The status of one call, as FMI 3.0 names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    /// A value outside the standard's enumeration.
    Unknown(u32),
}

impl Status {
    #[inline]
    pub(super) fn from_raw(s: binding::fmi3Status) -> Status {
        match s {
            binding::fmi3Status_fmi3OK => Status::Ok,
            binding::fmi3Status_fmi3Warning => Status::Warning,
            binding::fmi3Status_fmi3Discard => Status::Discard,
            binding::fmi3Status_fmi3Error => Status::Error,
            binding::fmi3Status_fmi3Fatal => Status::Fatal,
            other => Status::Unknown(other),
        }
    }

    pub fn name(self) -> String {
        match self {
            Status::Ok => "fmi3OK".into(),
            Status::Warning => "fmi3Warning".into(),
            Status::Discard => "fmi3Discard".into(),
            Status::Error => "fmi3Error".into(),
            Status::Fatal => "fmi3Fatal".into(),
            Status::Unknown(v) => format!("an unknown status {v}"),
        }
    }
}

/// What `fmi3DoStep` reports besides its status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    pub status: Status,
    pub event_handling_needed: bool,
    pub terminate: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// What an instance is instantiated for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Use {
    pub interface: Interface,
    /// Co-Simulation with `eventModeUsed` and `earlyReturnAllowed`: the FMU returns from
    /// `fmi3DoStep` at its events and the importer handles them in Event Mode.
    pub event_mode: bool,
    /// The clock functions are called.
    pub clocked: bool,
    /// Among the clocks are output clocks (read with `fmi3GetClock`).
    pub output_clocks: bool,
    /// Structural parameters are set, in Configuration Mode.
    pub configured: bool,
}

/// The FMI 3.0 functions an importer of `how` calls that `binding` lacks.
fn missing_symbols(b: &binding::Fmi3Binding, how: Use) -> Vec<&'static str> {
    let mut missing = Vec::new();
    macro_rules! need {
        ($($f:ident),*) => {
            {$(if b.$f.is_err() {
                missing.push(stringify!($f));
            })*}
        };
    }
    match how.interface {
        Interface::CoSimulation => need!(fmi3InstantiateCoSimulation, fmi3DoStep),
        Interface::ScheduledExecution => need!(
            fmi3InstantiateScheduledExecution,
            fmi3ActivateModelPartition
        ),
        Interface::ModelExchange => need!(
            fmi3InstantiateModelExchange,
            fmi3EnterEventMode,
            fmi3UpdateDiscreteStates,
            fmi3EnterContinuousTimeMode,
            fmi3CompletedIntegratorStep,
            fmi3SetTime,
            fmi3SetContinuousStates,
            fmi3GetContinuousStateDerivatives,
            fmi3GetEventIndicators,
            fmi3GetContinuousStates,
            fmi3GetNominalsOfContinuousStates,
            fmi3GetNumberOfContinuousStates,
            fmi3GetNumberOfEventIndicators
        ),
    }
    if how.event_mode {
        need!(
            fmi3EnterEventMode,
            fmi3UpdateDiscreteStates,
            fmi3EnterStepMode
        );
    }
    if how.clocked {
        need!(fmi3SetClock, fmi3GetIntervalDecimal, fmi3GetShiftDecimal);
        if how.output_clocks {
            need!(fmi3GetClock);
        }
    }
    if how.configured {
        need!(fmi3EnterConfigurationMode, fmi3ExitConfigurationMode);
    }
    need!(
        fmi3FreeInstance,
        fmi3EnterInitializationMode,
        fmi3ExitInitializationMode,
        fmi3Terminate,
        fmi3Reset,
        fmi3GetFloat32,
        fmi3GetFloat64,
        fmi3GetInt8,
        fmi3GetUInt8,
        fmi3GetInt16,
        fmi3GetUInt16,
        fmi3GetInt32,
        fmi3GetInt64,
        fmi3GetBoolean,
        fmi3GetString,
        fmi3SetFloat32,
        fmi3SetFloat64,
        fmi3SetInt8,
        fmi3SetUInt8,
        fmi3SetInt16,
        fmi3SetUInt16,
        fmi3SetInt32,
        fmi3SetInt64,
        fmi3SetBoolean,
        fmi3SetString
    );
    missing
}

pub struct Instance {
    pub(super) binding: binding::Fmi3Binding,
    pub(super) instance: binding::fmi3Instance,
    per_step: PerStep,
    /// What this instance logged; the environment pointer given to the FMU (boxed: fixed address).
    log: Box<Logged>,
    /// The FMU state `save_state` took last (null: none), freed before the instance.
    saved: binding::fmi3FMUState,
}

/// The instance's name (FMI 3.0's logger callback does not pass it), its kept lines, and
/// whether it called `clockUpdate` (Scheduled Execution) since last asked.
struct Logged {
    name: String,
    lines: FmuLog,
    clock_update: AtomicBool,
}

// Used by one thread at a time, as FMI asks of an importer.
unsafe impl Send for Instance {}

/// An FMU state of one instance (`fmi3GetFMUState`), to be set back or freed by it.
pub struct FmuState(binding::fmi3FMUState);

/// A typed pair of getter and setter over the binding (or, for the types exchanged at every
/// step, over the functions copied out of it), lengths checked by the caller's slices.
macro_rules! typed {
    ($get:ident, $set:ident, $t:ty, $fget:ident, $fset:ident) => {
        typed!($get, $set, $t, $fget, $fset, binding);
    };
    (per step: $get:ident, $set:ident, $t:ty, $fget:ident, $fset:ident) => {
        typed!($get, $set, $t, $fget, $fset, per_step);
    };
    // The call of `$f` (the binding's method) or of the copied pointer `$p`.
    (@call $s:ident, binding, $f:ident, $p:ident, $($arg:expr),*) => { $s.binding.$f($($arg),*) };
    (@call $s:ident, per_step, $f:ident, $p:ident, $($arg:expr),*) => { ($s.per_step.$p)($($arg),*) };
    ($get:ident, $set:ident, $t:ty, $fget:ident, $fset:ident, $via:ident) => {
        #[inline]
        pub fn $get(&mut self, vrs: &[u32], out: &mut [$t]) -> Status {
            // One value per scalar, or an array's values behind its one value reference.
            assert!(
                out.len() >= vrs.len(),
                concat!(stringify!($fget), ": too few values")
            );
            // SAFETY: a live instance whose binding has the function (checked at instantiation);
            // `out` holds the values of every value reference (nValues = out.len()).
            Status::from_raw(unsafe {
                typed!(@call self, $via, $fget, $get,
                    self.instance,
                    vrs.as_ptr(),
                    vrs.len(),
                    out.as_mut_ptr(),
                    out.len()
                )
            })
        }
        #[inline]
        pub fn $set(&mut self, vrs: &[u32], values: &[$t]) -> Status {
            assert!(
                values.len() >= vrs.len(),
                concat!(stringify!($fset), ": too few values")
            );
            // SAFETY: as above.
            Status::from_raw(unsafe {
                typed!(@call self, $via, $fset, $set,
                    self.instance,
                    vrs.as_ptr(),
                    vrs.len(),
                    values.as_ptr(),
                    values.len()
                )
            })
        }
    };
}

impl Instance {
    /// Load the library and instantiate it for `how`.
    pub fn instantiate(
        library: &Path,
        how: Use,
        name: &str,
        token: &str,
        resources: &Path,
        logging: bool,
    ) -> Result<Instance> {
        // SAFETY: loading a shared library runs its initializers; that is what importing an FMU is.
        let binding = unsafe { binding::Fmi3Binding::new(library) }
            .map_err(|e| anyhow!("cannot load {}: {e}", library.display()))?;
        let missing = missing_symbols(&binding, how);
        if !missing.is_empty() {
            bail!(
                "{} does not export {}",
                library.display(),
                missing.join(", ")
            );
        }
        let per_step = PerStep::of(&binding)
            .ok_or_else(|| anyhow!("{} lacks a getter or setter", library.display()))?;
        let log = Box::new(Logged {
            name: name.to_string(),
            lines: FmuLog::default(),
            clock_update: AtomicBool::new(false),
        });
        let c_name = CString::new(name).map_err(|_| anyhow!("instance name contains NUL"))?;
        let c_token =
            CString::new(token).map_err(|_| anyhow!("the instantiationToken contains NUL"))?;
        // FMI 3.0 passes the resources as a native path ending in a separator.
        let mut resources = resources.to_string_lossy().into_owned();
        resources.push(std::path::MAIN_SEPARATOR);
        let c_resources =
            CString::new(resources).map_err(|_| anyhow!("the resource path contains NUL"))?;
        let environment: binding::fmi3InstanceEnvironment =
            std::ptr::from_ref::<Logged>(&log).cast_mut().cast();
        // SAFETY: valid C strings; the environment (the boxed log) outlives the instance.
        let instance = unsafe {
            match how.interface {
                Interface::CoSimulation => binding.fmi3InstantiateCoSimulation(
                    c_name.as_ptr(),
                    c_token.as_ptr(),
                    c_resources.as_ptr(),
                    false,
                    logging,
                    how.event_mode,
                    how.event_mode,
                    std::ptr::null(),
                    0,
                    environment,
                    Some(log_message),
                    None,
                ),
                Interface::ModelExchange => binding.fmi3InstantiateModelExchange(
                    c_name.as_ptr(),
                    c_token.as_ptr(),
                    c_resources.as_ptr(),
                    false,
                    logging,
                    environment,
                    Some(log_message),
                ),
                Interface::ScheduledExecution => binding.fmi3InstantiateScheduledExecution(
                    c_name.as_ptr(),
                    c_token.as_ptr(),
                    c_resources.as_ptr(),
                    false,
                    logging,
                    environment,
                    Some(log_message),
                    Some(clock_update),
                    Some(no_preemption),
                    Some(no_preemption),
                ),
            }
        };
        if instance.is_null() {
            bail!(
                "fmi3Instantiate{} returned NULL; the FMU logged: {:?}",
                how.interface.name(),
                log.lines.recent()
            );
        }
        Ok(Instance {
            binding,
            instance,
            per_step,
            log,
            saved: std::ptr::null_mut(),
        })
    }

    /// The last lines this instance logged.
    pub fn log(&self) -> &FmuLog {
        &self.log.lines
    }

    /// Scheduled Execution: did the FMU call `clockUpdate` since the last call of this?
    pub fn take_clock_update(&self) -> bool {
        self.log.clock_update.swap(false, Ordering::Relaxed)
    }

    /// Scheduled Execution: run the model partition of input clock `clock` at `time`.
    pub fn activate_model_partition(&mut self, clock: u32, time: f64) -> Status {
        // SAFETY: a live instance whose binding has the function (checked for this interface).
        Status::from_raw(unsafe {
            self.binding
                .fmi3ActivateModelPartition(self.instance, clock, time)
        })
    }

    pub fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        // SAFETY: a live instance.
        Status::from_raw(unsafe {
            self.binding.fmi3EnterInitializationMode(
                self.instance,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        })
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        // SAFETY: a live instance.
        Status::from_raw(unsafe { self.binding.fmi3ExitInitializationMode(self.instance) })
    }

    pub fn terminate(&mut self) -> Status {
        // SAFETY: a live instance.
        Status::from_raw(unsafe { self.binding.fmi3Terminate(self.instance) })
    }

    /// Only for an instance of `Use::configured` (the functions are checked then).
    pub fn enter_configuration_mode(&mut self) -> Status {
        // SAFETY: a live instance whose binding has the function (checked at instantiation).
        Status::from_raw(unsafe { self.binding.fmi3EnterConfigurationMode(self.instance) })
    }

    pub fn exit_configuration_mode(&mut self) -> Status {
        // SAFETY: as `enter_configuration_mode`.
        Status::from_raw(unsafe { self.binding.fmi3ExitConfigurationMode(self.instance) })
    }

    pub fn reset(&mut self) -> Status {
        // SAFETY: a live instance.
        Status::from_raw(unsafe { self.binding.fmi3Reset(self.instance) })
    }

    #[inline]
    pub fn do_step(&mut self, time: f64, h: f64) -> StepOutcome {
        let (mut event, mut terminate, mut early) = (false, false, false);
        let mut last = time;
        // SAFETY: a live instance; the out-pointers are valid for the call.
        let status = Status::from_raw(unsafe {
            (self.per_step.do_step)(
                self.instance,
                time,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        });
        StepOutcome {
            status,
            event_handling_needed: event,
            terminate,
            early_return: early,
            last_successful_time: last,
        }
    }

    typed!(
        per step: get_float64,
        set_float64,
        f64,
        fmi3GetFloat64,
        fmi3SetFloat64
    );
    typed!(
        get_float32,
        set_float32,
        f32,
        fmi3GetFloat32,
        fmi3SetFloat32
    );
    typed!(get_int8, set_int8, i8, fmi3GetInt8, fmi3SetInt8);
    typed!(get_uint8, set_uint8, u8, fmi3GetUInt8, fmi3SetUInt8);
    typed!(get_int16, set_int16, i16, fmi3GetInt16, fmi3SetInt16);
    typed!(get_uint16, set_uint16, u16, fmi3GetUInt16, fmi3SetUInt16);
    typed!(per step: get_int32, set_int32, i32, fmi3GetInt32, fmi3SetInt32);
    typed!(get_int64, set_int64, i64, fmi3GetInt64, fmi3SetInt64);
    typed!(get_uint32, set_uint32, u32, fmi3GetUInt32, fmi3SetUInt32);
    typed!(get_uint64, set_uint64, u64, fmi3GetUInt64, fmi3SetUInt64);

    /// Booleans as bytes: an FMU that writes something other than 0 or 1 cannot make an invalid
    /// Rust `bool`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [u8]) -> Status {
        assert!(out.len() >= vrs.len(), "fmi3GetBoolean: too few values");
        // SAFETY: a live instance; `out` holds vrs.len() bytes, read back as bytes only.
        Status::from_raw(unsafe {
            self.binding.fmi3GetBoolean(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr().cast::<bool>(),
                out.len(),
            )
        })
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        assert!(values.len() >= vrs.len(), "fmi3SetBoolean: too few values");
        // SAFETY: as above.
        Status::from_raw(unsafe {
            self.binding.fmi3SetBoolean(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        })
    }

    /// Strings are copied out at once: the FMU's pointers live only until its next call.
    /// One value per scalar, or an array's values behind its one value reference (as for the
    /// other types, nValues = out.len()).
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Status {
        assert!(out.len() >= vrs.len(), "fmi3GetString: too few values");
        let mut raw: Vec<*const c_char> = vec![std::ptr::null(); out.len()];
        // SAFETY: a live instance; `raw` holds nValues pointers.
        let s = Status::from_raw(unsafe {
            self.binding.fmi3GetString(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                raw.as_mut_ptr(),
                raw.len(),
            )
        });
        if matches!(s, Status::Ok | Status::Warning) {
            copy_out(&raw, out);
        }
        s
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<Status> {
        assert!(values.len() >= vrs.len(), "fmi3SetString: too few values");
        let owned = c_strings(values)?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ptrs` holds nValues pointers; the strings live across the call.
        Ok(Status::from_raw(unsafe {
            self.binding.fmi3SetString(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_ptr(),
                ptrs.len(),
            )
        }))
    }
}

impl Instance {
    /// Does the FMU export the UInt32 and UInt64 getters and setters (needed only by models with
    /// such variables)?
    pub fn has_unsigned_wide(&self) -> bool {
        self.binding.fmi3GetUInt32.is_ok()
            && self.binding.fmi3SetUInt32.is_ok()
            && self.binding.fmi3GetUInt64.is_ok()
            && self.binding.fmi3SetUInt64.is_ok()
    }

    /// Does the FMU export the FMU state functions (used only where it says it can)?
    pub fn has_fmu_state(&self) -> bool {
        self.binding.fmi3GetFMUState.is_ok()
            && self.binding.fmi3SetFMUState.is_ok()
            && self.binding.fmi3FreeFMUState.is_ok()
    }

    /// `fmi3GetFMUState`: a copy of the instance's state (checked by the caller with
    /// `has_fmu_state`), `None` where the FMU gave none.
    pub fn get_fmu_state(&mut self) -> (Status, Option<FmuState>) {
        let mut state: binding::fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a live instance whose binding has the function; one out-pointer.
        let s =
            Status::from_raw(unsafe { self.binding.fmi3GetFMUState(self.instance, &mut state) });
        (s, (!state.is_null()).then_some(FmuState(state)))
    }

    /// `fmi3SetFMUState`: back to a state this instance gave.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> Status {
        // SAFETY: as above; the state came from this instance and is not freed yet.
        Status::from_raw(unsafe { self.binding.fmi3SetFMUState(self.instance, state.0) })
    }

    /// `fmi3GetFMUState` into the one saved state (the FMU may reuse its memory); checked by the
    /// caller with `has_fmu_state`.
    pub fn save_state(&mut self) -> Status {
        // SAFETY: a live instance whose binding has the function; the out-pointer holds null or
        // a state this instance gave and nobody else holds.
        Status::from_raw(unsafe { self.binding.fmi3GetFMUState(self.instance, &mut self.saved) })
    }

    /// `fmi3SetFMUState` back to the saved state; `None` where none was saved.
    pub fn restore_state(&mut self) -> Option<Status> {
        if self.saved.is_null() {
            return None;
        }
        // SAFETY: as above; the state came from this instance and is not freed.
        Some(Status::from_raw(unsafe {
            self.binding.fmi3SetFMUState(self.instance, self.saved)
        }))
    }

    /// `fmi3FreeFMUState`.
    pub fn free_fmu_state(&mut self, state: FmuState) -> Status {
        let mut raw = state.0;
        // SAFETY: as above; the state is freed once (it is moved in).
        Status::from_raw(unsafe { self.binding.fmi3FreeFMUState(self.instance, &mut raw) })
    }

    /// Does the FMU export the Binary getter and setter (needed only by models with Binaries)?
    pub fn has_binary(&self) -> bool {
        self.binding.fmi3GetBinary.is_ok() && self.binding.fmi3SetBinary.is_ok()
    }

    /// Binary values, copied out at once (the FMU's pointers live until its next call).
    pub fn get_binary(&mut self, vrs: &[u32], out: &mut [Vec<u8>]) -> Status {
        assert!(out.len() >= vrs.len(), "fmi3GetBinary: too few values");
        let mut sizes = vec![0usize; out.len()];
        let mut values: Vec<*const u8> = vec![std::ptr::null(); out.len()];
        // SAFETY: a live instance whose binding has the function (checked by the caller with
        // `has_binary`); the arrays hold nValues sizes and pointers.
        let s = Status::from_raw(unsafe {
            self.binding.fmi3GetBinary(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_mut_ptr(),
                values.as_mut_ptr(),
                values.len(),
            )
        });
        if matches!(s, Status::Ok | Status::Warning) {
            for ((o, p), n) in out.iter_mut().zip(values).zip(sizes) {
                o.clear();
                if !p.is_null() && n > 0 {
                    // SAFETY: the FMU gave `n` bytes at `p`, valid until its next call.
                    o.extend_from_slice(unsafe { std::slice::from_raw_parts(p, n) });
                }
            }
        }
        s
    }

    pub fn set_binary(&mut self, vrs: &[u32], values: &[Vec<u8>]) -> Status {
        assert!(values.len() >= vrs.len(), "fmi3SetBinary: too few values");
        let sizes: Vec<usize> = values.iter().map(Vec::len).collect();
        let pointers: Vec<*const u8> = values.iter().map(|v| v.as_ptr()).collect();
        // SAFETY: as above; the bytes live across the call.
        Status::from_raw(unsafe {
            self.binding.fmi3SetBinary(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_ptr(),
                pointers.as_ptr(),
                pointers.len(),
            )
        })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if !self.saved.is_null() {
            // SAFETY: a state of this live instance, freed once.
            unsafe {
                self.binding
                    .fmi3FreeFMUState(self.instance, &mut self.saved)
            };
        }
        // SAFETY: the instance is live and freed once; the log it may write to is freed after.
        unsafe { self.binding.fmi3FreeInstance(self.instance) }
    }
}

/// Scheduled Execution's `clockUpdate`: the FMU's clocks changed (an output clock ticked, an
/// interval is known); noted for the importer, which asks after the activation returns.
unsafe extern "C" fn clock_update(environment: binding::fmi3InstanceEnvironment) {
    // SAFETY: as in `log_message`; an atomic store cannot unwind.
    if let Some(logged) = unsafe { environment.cast::<Logged>().as_ref() } {
        logged.clock_update.store(true, Ordering::Relaxed);
    }
}

/// Scheduled Execution's preemption locks: cosim activates one partition at a time, on one
/// thread, so nothing preempts and there is nothing to lock.
unsafe extern "C" fn no_preemption() {}

/// FMI 3.0's logger: kept by the instance's log and shown with its name as target. NULL strings
/// and unknown statuses are tolerated; no panic may unwind into the FMU.
unsafe extern "C" fn log_message(
    environment: binding::fmi3InstanceEnvironment,
    status: binding::fmi3Status,
    category: binding::fmi3String,
    message: binding::fmi3String,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the environment is the boxed `Logged` of a live instance (freed after the
        // instance); an FMU that passes NULL is ignored.
        let Some(logged) = (unsafe { environment.cast::<Logged>().as_ref() }) else {
            return;
        };
        let level = match Status::from_raw(status) {
            Status::Ok => log::Level::Info,
            Status::Warning => log::Level::Warn,
            Status::Discard => log::Level::Trace,
            Status::Error | Status::Fatal | Status::Unknown(_) => log::Level::Error,
        };
        crate::logging::fmu_message(
            Some(&logged.lines),
            &logged.name,
            level,
            &lossy(category),
            &lossy(message),
        );
    });
}
