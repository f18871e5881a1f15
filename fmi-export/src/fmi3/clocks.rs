//! The clock functions of FMI 3.0. A model without clocks accepts an empty list and refuses any
//! value reference; a model with a sample clock ([`crate::ModelInfo::with_sample_clock`]) is
//! activated with fmi3SetClock in Event Mode and tells its interval (the parameter's value) and
//! shift (0) in Initialization and Event Mode. What the clock does not offer (fractions, an
//! interval or shift set by the importer) is refused with the reason.

use super::guard::guarded3;
use super::references::Named;
use super::values::{references, what_is};
use crate::c_abi::{null_array, slice, slice_mut};
use crate::fmi2::ffi::fmi2Status::{self, *};
use crate::fmi3::ffi::*;
use crate::instance::Instance;
use crate::state::{Function, State};
use crate::{Model, SampleClock};

/// The model's clock, once every value reference of the call is found to name it.
fn the_clock<M: Model>(
    inst: &Instance<M>,
    name: &str,
    vrs: &[u32],
) -> Result<Option<&'static SampleClock>, fmi2Status> {
    let info = M::info();
    let Some(clock) = &info.sample_clock else {
        return match vrs.first() {
            None => Ok(None),
            Some(vr) => Err(inst.error(&format!(
                "{name}: value reference {vr} is no clock: this FMU has no clocks"
            ))),
        };
    };
    let refs = references(inst);
    match vrs.iter().find(|vr| refs.name(**vr) != Named::Clock) {
        Some(vr) => Err(inst.error(&format!(
            "{name}: value reference {vr} is {}, not a Clock (the clock `{}` is {})",
            what_is(info, &refs, *vr),
            clock.name,
            refs.clock()
        ))),
        None => Ok(Some(clock)),
    }
}

/// The checks every clock function makes: the value references and the other arrays given.
///
/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` elements.
unsafe fn clock_call<M: Model>(
    (c, name, function): (fmi3Instance, &str, Function),
    (vr, nvr): (*const fmi3ValueReference, usize),
    body: impl FnOnce(&mut Instance<M>, &'static SampleClock, usize) -> fmi2Status,
) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, name, function, |inst| {
            let Some(vrs) = slice(vr, nvr) else {
                return null_array(inst, name, "valueReferences[]", nvr);
            };
            match the_clock(inst, name, vrs) {
                Err(s) => s,
                Ok(None) => fmi2OK,
                Ok(Some(_)) if vrs.is_empty() => fmi2OK,
                Ok(Some(clock)) => body(inst, clock, vrs.len()),
            }
        })
    }
}

/// The mask of a clock function: where the model has a clock, the standard's states; without
/// one, every state (the refusal names the missing clock rather than the state).
fn mask<M: Model>(with_clock: Function) -> Function {
    match M::info().sample_clock {
        Some(_) => with_clock,
        None => Function::Any,
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` and `values` hold `nvr` elements.
pub unsafe fn set_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    const NAME: &str = "fmi3SetClock";
    let call = (c, NAME, mask::<M>(Function::NewDiscreteStates));
    unsafe {
        clock_call::<M>(call, (vr, nvr), |inst, _, n| {
            let Some(values) = slice(values, n) else {
                return null_array(inst, NAME, "values[]", n);
            };
            // Repeated references: the last value given wins, as for any variable.
            inst.set_clock(values.last().is_some_and(|v| *v != fmi3False));
            fmi2OK
        })
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` and `values` hold `nvr` elements.
pub unsafe fn get_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    const NAME: &str = "fmi3GetClock";
    let call = (c, NAME, mask::<M>(Function::NewDiscreteStates));
    unsafe {
        clock_call::<M>(call, (vr, nvr), |inst, _, n| {
            let Some(out) = slice_mut(values, n) else {
                return null_array(inst, NAME, "values[]", n);
            };
            out.fill(u8::from(inst.clock_ticking()));
            fmi2OK
        })
    }
}

/// The interval is the parameter's value; the importer hears it as new in Initialization Mode
/// and as unchanged afterwards (a fixed clock cannot change once initialized).
///
/// # Safety
/// FMI 3.0 contract: `vr`, `intervals` and `qualifiers` hold `nvr` elements.
pub unsafe fn get_interval_decimal<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    intervals: *mut fmi3Float64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    const NAME: &str = "fmi3GetIntervalDecimal";
    let call = (c, NAME, mask::<M>(Function::ClockTiming));
    unsafe {
        clock_call::<M>(call, (vr, nvr), |inst, clock, n| {
            let (Some(intervals), Some(qualifiers)) =
                (slice_mut(intervals, n), slice_mut(qualifiers, n))
            else {
                return null_array(inst, NAME, "intervals[] or qualifiers[]", n);
            };
            let interval = match inst.clock_interval(clock) {
                Ok(t) => t,
                Err(s) => return s,
            };
            let qualifier = match inst.machine {
                crate::state::Machine::Live(State::InitializationMode) => fmi3IntervalChanged,
                _ => fmi3IntervalUnchanged,
            };
            intervals.fill(interval);
            qualifiers.fill(qualifier);
            fmi2OK
        })
    }
}

/// The first tick is at the start time.
///
/// # Safety
/// FMI 3.0 contract: `vr` and `shifts` hold `nvr` elements.
pub unsafe fn get_shift_decimal<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    shifts: *mut fmi3Float64,
) -> fmi3Status {
    const NAME: &str = "fmi3GetShiftDecimal";
    let call = (c, NAME, mask::<M>(Function::ClockTiming));
    unsafe {
        clock_call::<M>(call, (vr, nvr), |inst, _, n| match slice_mut(shifts, n) {
            Some(out) => {
                out.fill(0.0);
                fmi2OK
            }
            None => null_array(inst, NAME, "shifts[]", n),
        })
    }
}

/// A clock function the sample clock does not offer, refused in every state with `reason`; a
/// model without clocks refuses any value reference as no clock.
///
/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` elements.
pub unsafe fn not_offered<M: Model>(
    c: fmi3Instance,
    (name, reason): (&str, &str),
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    let call = (c, name, Function::Any);
    unsafe {
        clock_call::<M>(call, (vr, nvr), |inst, clock, _| {
            inst.error(&format!(
                "{name}: not offered by the clock `{}` (its interval is the parameter `{}`): {reason}",
                clock.name, clock.interval
            ))
        })
    }
}

/// Why the functions [`not_offered`] refuses are not offered.
pub const FRACTIONS: &str = "the clock's times are decimal (supportsFraction=\"false\")";
pub const SET_INTERVAL: &str = "the interval is a fixed parameter of the FMU (intervalVariability=\"fixed\"): set it before fmi3ExitInitializationMode";
pub const SET_SHIFT: &str =
    "the first tick is at the start time: the shift is 0 and not set by the importer";
