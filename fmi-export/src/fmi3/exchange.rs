//! Model Exchange, the event update, directional and adjoint derivatives, and the FMU state
//! through FMI 3.0's signatures, over the instance methods FMI 2.0 uses.

use super::guard::{all_writable, guarded3, status, unsupported};
use super::references::References;
use crate::Model;
use crate::c_abi::{null_array, slice, slice_mut};
use crate::fmi2::export;
use crate::fmi2::ffi::fmi2Status::*;
use crate::fmi3::ffi::*;
use crate::instance::Instance;
use crate::state::Function;

/// # Safety
/// FMI 3.0 contract: the six out-pointers are writable.
pub unsafe fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    flags: [*mut fmi3Boolean; 5],
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    const NAME: &str = "fmi3UpdateDiscreteStates";
    unsafe {
        guarded3::<M>(c, NAME, Function::NewDiscreteStates, |inst| {
            if !all_writable(&flags) || next_event_time.is_null() {
                return inst.error(&format!("{NAME}: an out-pointer is NULL"));
            }
            let [
                need_update,
                terminate,
                nominals_changed,
                values_changed,
                time_defined,
            ] = flags;
            match inst.new_discrete_states() {
                Ok(update) => {
                    // The model settles its discrete state in one call.
                    *need_update = fmi3False;
                    *terminate = u8::from(update.terminate);
                    *nominals_changed = fmi3False;
                    *values_changed = u8::from(update.states_changed);
                    *time_defined = u8::from(update.next_time_event.is_some());
                    *next_event_time = update.next_time_event.unwrap_or(0.0);
                    fmi2OK
                }
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract: the two flags are writable.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi3Instance,
    _no_set_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    const NAME: &str = "fmi3CompletedIntegratorStep";
    unsafe {
        guarded3::<M>(c, NAME, Function::CompletedIntegratorStep, |inst| {
            if !all_writable(&[enter_event_mode, terminate]) {
                return inst.error(&format!(
                    "{NAME}: enterEventMode or terminateSimulation is NULL"
                ));
            }
            // No step events: the model's discontinuities are all state or time events.
            *enter_event_mode = fmi3False;
            *terminate = fmi3False;
            fmi2OK
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_time<M: Model>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, "fmi3SetTime", Function::SetTime, |inst| {
            inst.set_time(time)
        })
    }
}

/// # Safety
/// FMI 3.0 contract: `x` holds `n` values.
pub unsafe fn set_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *const fmi3Float64,
    n: usize,
) -> fmi3Status {
    const NAME: &str = "fmi3SetContinuousStates";
    unsafe {
        guarded3::<M>(c, NAME, Function::SetContinuousStates, |inst| {
            match slice(x, n) {
                Some(x) => inst.set_continuous_states(x),
                None => null_array(inst, NAME, "continuousStates[]", n),
            }
        })
    }
}

macro_rules! vector_getter {
    ($fn_name:ident, $c_name:literal, $function:expr, $method:ident) => {
        /// # Safety
        /// FMI 3.0 contract: the array holds `n` writable values.
        pub unsafe fn $fn_name<M: Model>(
            c: fmi3Instance,
            out: *mut fmi3Float64,
            n: usize,
        ) -> fmi3Status {
            unsafe {
                guarded3::<M>(c, $c_name, $function, |inst| match slice_mut(out, n) {
                    Some(out) => inst.$method(out),
                    None => null_array(inst, $c_name, "the array", n),
                })
            }
        }
    };
}
vector_getter!(
    get_continuous_state_derivatives,
    "fmi3GetContinuousStateDerivatives",
    Function::GetDerivatives,
    get_derivatives
);
vector_getter!(
    get_event_indicators,
    "fmi3GetEventIndicators",
    Function::GetEventIndicators,
    get_event_indicators
);
vector_getter!(
    get_continuous_states,
    "fmi3GetContinuousStates",
    Function::GetContinuousStates,
    get_continuous_states
);
vector_getter!(
    get_nominals_of_continuous_states,
    "fmi3GetNominalsOfContinuousStates",
    Function::GetNominalsOfContinuousStates,
    get_nominals
);

/// `fmi3GetNumberOfEventIndicators` and `fmi3GetNumberOfContinuousStates`: structural, any state.
///
/// # Safety
/// FMI 3.0 contract: `n` is writable.
pub unsafe fn get_number<M: Model>(
    c: fmi3Instance,
    name: &str,
    n: *mut usize,
    count: fn(&Instance<M>) -> usize,
) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, name, Function::Any, |inst| {
            if n.is_null() {
                return inst.error(&format!("{name}: the count pointer is NULL"));
            }
            *n = count(inst);
            fmi2OK
        })
    }
}

pub fn event_indicator_count<M: Model>(_inst: &Instance<M>) -> usize {
    M::info().event_indicators
}

pub fn continuous_state_count<M: Model>(inst: &Instance<M>) -> usize {
    inst.layout().states.len()
}

/// Directional (`adjoint` false) or adjoint derivatives. The value references are FMI 3.0's:
/// only Float64 variables, which keep their FMI 2.0 numbers.
///
/// # Safety
/// FMI 3.0 contract: each array holds its count of elements.
pub unsafe fn derivative<M: Model>(
    c: fmi3Instance,
    adjoint: bool,
    (unknowns, n_unknowns): (*const fmi3ValueReference, usize),
    (knowns, n_knowns): (*const fmi3ValueReference, usize),
    (seed, n_seed): (*const fmi3Float64, usize),
    (sensitivity, n_sensitivity): (*mut fmi3Float64, usize),
) -> fmi3Status {
    let name = if adjoint {
        "fmi3GetAdjointDerivative"
    } else {
        "fmi3GetDirectionalDerivative"
    };
    if !M::info().directional_derivatives {
        let reason = "this FMU declares providesDirectionalDerivatives=\"false\"";
        return unsafe { unsupported::<M>(c, name, reason) };
    }
    unsafe {
        guarded3::<M>(c, name, Function::GetDirectionalDerivative, |inst| {
            let (Some(u), Some(k)) = (slice(unknowns, n_unknowns), slice(knowns, n_knowns)) else {
                return inst.error(&format!("{name}: unknowns[] or knowns[] is NULL"));
            };
            // The seed runs over the knowns (directional) or the unknowns (adjoint).
            let (seeds, sensitivities) = if adjoint {
                (n_unknowns, n_knowns)
            } else {
                (n_knowns, n_unknowns)
            };
            if n_seed != seeds || n_sensitivity != sensitivities {
                return inst.error(&format!(
                    "{name}: nSeed = {n_seed} and nSensitivity = {n_sensitivity}, but {n_unknowns} unknowns and {n_knowns} knowns (scalars) need {seeds} and {sensitivities}"
                ));
            }
            let (Some(v), Some(out)) = (slice(seed, n_seed), slice_mut(sensitivity, n_sensitivity))
            else {
                return inst.error(&format!("{name}: seed[] or sensitivity[] is NULL"));
            };
            let first_not_real =
                References::from_counts(inst.layout().real.len(), 0, 0).first_not_real();
            if let Some(vr) = u.iter().chain(k).find(|vr| **vr >= first_not_real) {
                return inst.error(&format!(
                    "{name}: value reference {vr} is not a Float64 variable"
                ));
            }
            if adjoint {
                inst.get_adjoint_derivative((u, k), v, out)
            } else {
                inst.get_directional_derivative((u, k), v, out)
            }
        })
    }
}

macro_rules! fmu_state {
    ($($fn_name:ident($($arg:ident: $t:ty),*) => $inner:ident, $c_name:literal;)*) => {$(
        /// # Safety
        /// FMI 3.0 contract.
        pub unsafe fn $fn_name<M: Model>(c: fmi3Instance, $($arg: $t),*) -> fmi3Status {
            status(unsafe { export::$inner::<M>($c_name, c, $($arg),*) })
        }
    )*};
}
fmu_state! {
    get_fmu_state(state: *mut fmi3FMUState) => get_fmu_state_as, "fmi3GetFMUState";
    set_fmu_state(state: fmi3FMUState) => set_fmu_state_as, "fmi3SetFMUState";
    free_fmu_state(state: *mut fmi3FMUState) => free_fmu_state_as, "fmi3FreeFMUState";
    serialized_fmu_state_size(state: fmi3FMUState, size: *mut usize) =>
        serialized_fmu_state_size_as, "fmi3SerializedFMUStateSize";
}

/// # Safety
/// FMI 3.0 contract: `bytes` holds `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let bytes = bytes as *mut crate::fmi2::ffi::fmi2Byte;
    status(unsafe {
        export::serialize_fmu_state_as::<M>("fmi3SerializeFMUState", c, state, bytes, size)
    })
}

/// # Safety
/// FMI 3.0 contract: `bytes` holds `size` readable bytes.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    let bytes = bytes as *const crate::fmi2::ffi::fmi2Byte;
    status(unsafe {
        export::deserialize_fmu_state_as::<M>("fmi3DeserializeFMUState", c, bytes, size, state)
    })
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    status(unsafe {
        export::set_debug_logging_as::<M>("fmi3SetDebugLogging", c, on != fmi3False, n, categories)
    })
}

/// # Safety
/// `c` is NULL or from an `fmi3Instantiate...` of this library; not used afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    unsafe { export::free_instance_as::<M>("fmi3FreeInstance", c) }
}
