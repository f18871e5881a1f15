//! The C side of Model Exchange and of `fmi2GetDirectionalDerivative`: the same pointer, length
//! and state checks and panic containment as every other export.

use crate::Model;
use crate::c_abi::{guarded, slice, slice_mut};
use crate::fmi2::ffi::fmi2Status::*;
use crate::fmi2::ffi::*;
use crate::state::Function;

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2EnterEventMode", Function::EnterEventMode, |inst| {
            inst.enter_event_mode()
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guarded::<M>(
            c,
            "fmi2EnterContinuousTimeMode",
            Function::EnterContinuousTimeMode,
            |inst| inst.enter_continuous_time_mode(),
        )
    }
}

/// # Safety
/// FMI 2.0 contract: `info` is NULL or writable.
pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    unsafe {
        guarded::<M>(
            c,
            "fmi2NewDiscreteStates",
            Function::NewDiscreteStates,
            |inst| {
                if info.is_null() {
                    return inst.error("fmi2NewDiscreteStates: fmi2EventInfo pointer is NULL");
                }
                match inst.new_discrete_states() {
                    Ok(update) => {
                        *info = fmi2EventInfo {
                            newDiscreteStatesNeeded: fmi2False,
                            terminateSimulation: fmi2Boolean::from(update.terminate),
                            nominalsOfContinuousStatesChanged: fmi2False,
                            valuesOfContinuousStatesChanged: fmi2Boolean::from(
                                update.states_changed,
                            ),
                            nextEventTimeDefined: fmi2Boolean::from(
                                update.next_time_event.is_some(),
                            ),
                            nextEventTime: update.next_time_event.unwrap_or(0.0),
                        };
                        fmi2OK
                    }
                    Err(status) => status,
                }
            },
        )
    }
}

/// # Safety
/// FMI 2.0 contract: the two flags are writable.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    enter_event_mode: *mut fmi2Boolean,
    terminate: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guarded::<M>(
            c,
            "fmi2CompletedIntegratorStep",
            Function::CompletedIntegratorStep,
            |inst| {
                if enter_event_mode.is_null() || terminate.is_null() {
                    return inst.error(
                        "fmi2CompletedIntegratorStep: enterEventMode or terminateSimulation pointer is NULL",
                    );
                }
                // No step events: the model's discontinuities are all state or time events.
                *enter_event_mode = fmi2False;
                *terminate = fmi2False;
                fmi2OK
            },
        )
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetTime", Function::SetTime, |inst| {
            inst.set_time(time)
        })
    }
}

/// # Safety
/// FMI 2.0 contract: `x` holds `nx` values.
pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        guarded::<M>(
            c,
            "fmi2SetContinuousStates",
            Function::SetContinuousStates,
            |inst| match slice(x, nx) {
                Some(x) => inst.set_continuous_states(x),
                None => inst.error(&format!(
                    "fmi2SetContinuousStates: x[] is NULL (or too long) but nx = {nx}"
                )),
            },
        )
    }
}

macro_rules! vector_getter {
    ($fn_name:ident, $c_name:literal, $function:expr, $count:literal, $method:ident) => {
        /// # Safety
        /// FMI 2.0 contract: the array holds `n` writable values.
        pub unsafe fn $fn_name<M: Model>(
            c: fmi2Component,
            out: *mut fmi2Real,
            n: usize,
        ) -> fmi2Status {
            unsafe {
                guarded::<M>(c, $c_name, $function, |inst| match slice_mut(out, n) {
                    Some(out) => inst.$method(out),
                    None => inst.error(&format!(
                        concat!(
                            $c_name,
                            ": the array is NULL (or too long) but ",
                            $count,
                            " = {}"
                        ),
                        n
                    )),
                })
            }
        }
    };
}
vector_getter!(
    get_continuous_states,
    "fmi2GetContinuousStates",
    Function::GetContinuousStates,
    "nx",
    get_continuous_states
);
vector_getter!(
    get_derivatives,
    "fmi2GetDerivatives",
    Function::GetDerivatives,
    "nx",
    get_derivatives
);
vector_getter!(
    get_event_indicators,
    "fmi2GetEventIndicators",
    Function::GetEventIndicators,
    "ni",
    get_event_indicators
);
vector_getter!(
    get_nominals_of_continuous_states,
    "fmi2GetNominalsOfContinuousStates",
    Function::GetNominalsOfContinuousStates,
    "nx",
    get_nominals
);

/// # Safety
/// FMI 2.0 contract: the arrays hold `nu` and `nz` elements.
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    (unknowns, nu): (*const fmi2ValueReference, usize),
    (knowns, nz): (*const fmi2ValueReference, usize),
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    const NAME: &str = "fmi2GetDirectionalDerivative";
    unsafe {
        guarded::<M>(c, NAME, Function::GetDirectionalDerivative, |inst| {
            if !M::info().directional_derivatives {
                return inst.error(&format!(
                    "{NAME}: not supported: providesDirectionalDerivative is false"
                ));
            }
            let null = |what: &str, n: usize| {
                inst.error(&format!(
                    "{NAME}: {what} is NULL (or too long) but its length is {n}"
                ))
            };
            let Some(u) = slice(unknowns, nu) else {
                return null("vUnknown_ref[]", nu);
            };
            let Some(z) = slice(knowns, nz) else {
                return null("vKnown_ref[]", nz);
            };
            let Some(seed) = slice(dv_known, nz) else {
                return null("dvKnown[]", nz);
            };
            let Some(out) = slice_mut(dv_unknown, nu) else {
                return null("dvUnknown[]", nu);
            };
            inst.get_directional_derivative((u, z), seed, out)
        })
    }
}
