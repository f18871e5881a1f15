//! fmi3Get/fmi3Set of every FMI 3.0 type. The models have Float64 and Int32 variables; the other
//! types have none, and a value reference given to them is refused with what it names instead.
//! `time` and the event indicators are Float64 variables of FMI 3.0 that can be read.

use super::guard::guarded3;
use super::references::{Named, References};
use crate::c_abi::{null_array, slice, slice_mut};
use crate::fmi2::ffi::fmi2Status::{self, *};
use crate::fmi3::ffi::*;
use crate::instance::Instance;
use crate::state::Function;
use crate::{Model, ModelInfo, Type};

pub(super) fn references<M: Model>(inst: &Instance<M>) -> References {
    let layout = inst.layout();
    References::from_counts(
        layout.real.len(),
        layout.integer.len(),
        M::info().event_indicators,
    )
    .with_clock(M::info().sample_clock.is_some())
}

/// What a value reference names, for a refusal.
pub(super) fn what_is(info: &ModelInfo, refs: &References, vr: u32) -> String {
    let variable = |ty, fmi2_vr| {
        info.variables
            .iter()
            .find(|v| v.value_type() == ty && v.value_reference == fmi2_vr)
            .map_or(String::new(), |v| format!(" `{}`", v.name))
    };
    match refs.name(vr) {
        Named::Real(r) => format!("the Float64 variable{}", variable(Type::Real, r)),
        Named::Integer(i) => format!("the Int32 variable{}", variable(Type::Integer, i)),
        Named::Time => "the Float64 variable `time`".into(),
        Named::Indicator(i) => format!("the Float64 variable `eventIndicator{i}`"),
        Named::Clock => format!("the Clock `{}`", info.sample_clock.map_or("", |c| c.name)),
        Named::Nothing => "no variable of this FMU".into(),
    }
}

#[cold]
#[inline(never)]
fn wrong_type<M: Model>(inst: &Instance<M>, function: &str, ty: &str, vr: u32) -> fmi2Status {
    let refs = references(inst);
    inst.error(&format!(
        "{function}: value reference {vr} is {}, not a {ty} variable",
        what_is(M::info(), &refs, vr)
    ))
}

/// Scalars only: `nValues` must equal `nValueReferences`.
#[inline]
fn check_count<M: Model>(inst: &Instance<M>, function: &str, nvr: usize, n: usize) -> fmi2Status {
    if n == nvr {
        return fmi2OK;
    }
    count_differs(inst, function, nvr, n)
}

#[cold]
#[inline(never)]
fn count_differs<M: Model>(inst: &Instance<M>, function: &str, nvr: usize, n: usize) -> fmi2Status {
    inst.error(&format!(
        "{function}: nValues = {n}, but the {nvr} variables asked for are scalars: {nvr} values"
    ))
}

/// The event indicators, for a read of `eventIndicator{i}`.
fn indicators<M: Model>(inst: &mut Instance<M>) -> Result<Vec<f64>, fmi2Status> {
    let mut z = vec![0.0; M::info().event_indicators];
    match inst.get_event_indicators(&mut z) {
        fmi2OK => Ok(z),
        s => Err(s),
    }
}

/// A model with a sample clock: whether each of `vrs` (FMI 2.0 value references of `ty`; those
/// outside the type's table are skipped) can be accessed now; clocked inputs and outputs only
/// while the clock ticks.
#[inline]
fn clocked_access<M: Model>(
    inst: &Instance<M>,
    function: &str,
    ty: Type,
    vrs: &[u32],
) -> fmi2Status {
    if M::info().sample_clock.is_none() {
        return fmi2OK;
    }
    clocked_access_now(inst, function, ty, vrs)
}

#[inline(never)]
fn clocked_access_now<M: Model>(
    inst: &Instance<M>,
    function: &str,
    ty: Type,
    vrs: &[u32],
) -> fmi2Status {
    let table = match ty {
        Type::Real => &inst.layout().real,
        Type::Integer => &inst.layout().integer,
    };
    for v in vrs.iter().filter_map(|vr| table.get(*vr as usize)) {
        if let Err(s) = inst.check_clocked_access(v, function) {
            return s;
        }
    }
    fmi2OK
}

const GET_FLOAT64: &str = "fmi3GetFloat64";

/// Float64 reads: the model's Real variables in one call where that is all they are (every
/// step), else one by one with `time` and the event indicators.
#[inline]
fn get_float64_values<M: Model>(
    inst: &mut Instance<M>,
    vrs: &[u32],
    out: &mut [f64],
) -> fmi2Status {
    // Value references past the Reals (time, event indicators) are no clocked variables.
    if clocked_access(inst, GET_FLOAT64, Type::Real, vrs) != fmi2OK {
        return fmi2Error;
    }
    inst.get_real_or(vrs, out, |inst, (vrs, out), _| {
        get_float64_one_by_one(inst, vrs, out)
    })
}

/// Float64 reads that name `time` or event indicators (or no variable).
#[inline(never)]
fn get_float64_one_by_one<M: Model>(
    inst: &mut Instance<M>,
    vrs: &[u32],
    out: &mut [f64],
) -> fmi2Status {
    const NAME: &str = GET_FLOAT64;
    let refs = references(inst);
    let mut event_indicators = None;
    for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
        match refs.name(*vr) {
            Named::Real(r) => match inst.get_real(&[r], std::slice::from_mut(slot)) {
                fmi2OK => {}
                s => return s,
            },
            Named::Time => *slot = inst.time(),
            Named::Indicator(i) => {
                if event_indicators.is_none() {
                    match indicators(inst) {
                        Ok(z) => event_indicators = Some(z),
                        Err(s) => return s,
                    }
                }
                *slot = event_indicators.as_ref().map_or(0.0, |z| z[i]);
            }
            Named::Integer(_) | Named::Clock | Named::Nothing => {
                return wrong_type(inst, NAME, "Float64", *vr);
            }
        }
    }
    fmi2OK
}

/// The FMI 2.0 value references of Int32 variables, or the refusal of the first that is none.
fn integer_references<M: Model>(
    inst: &Instance<M>,
    function: &str,
    vrs: &[u32],
) -> Result<Vec<u32>, fmi2Status> {
    let refs = references(inst);
    vrs.iter()
        .map(|vr| {
            refs.integer(*vr)
                .ok_or_else(|| wrong_type(inst, function, "Int32", *vr))
        })
        .collect()
}

/// The checks every scalar getter makes (arrays, `nValues`) before `body` reads into the values.
///
/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `values` `n_values` elements.
#[inline]
unsafe fn getter<M: Model, T>(
    (c, name): (fmi3Instance, &str),
    (vr, nvr): (*const fmi3ValueReference, usize),
    (values, n_values): (*mut T, usize),
    body: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> fmi2Status,
) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, name, Function::GetValueFmi3, |inst| {
            let Some(vrs) = slice(vr, nvr) else {
                return null_array(inst, name, "valueReferences[]", nvr);
            };
            if check_count(inst, name, nvr, n_values) != fmi2OK {
                return fmi2Error;
            }
            let Some(out) = slice_mut(values, nvr) else {
                return null_array(inst, name, "values[]", nvr);
            };
            body(inst, vrs, out)
        })
    }
}

/// The checks every scalar setter makes before `body` writes the values.
///
/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `values` `n_values` elements.
#[inline]
unsafe fn setter<M: Model, T>(
    (c, name, function): (fmi3Instance, &str, Function),
    (vr, nvr): (*const fmi3ValueReference, usize),
    (values, n_values): (*const T, usize),
    body: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> fmi2Status,
) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, name, function, |inst| {
            let Some(vrs) = slice(vr, nvr) else {
                return null_array(inst, name, "valueReferences[]", nvr);
            };
            if check_count(inst, name, nvr, n_values) != fmi2OK {
                return fmi2Error;
            }
            let Some(vals) = slice(values, nvr) else {
                return null_array(inst, name, "values[]", nvr);
            };
            body(inst, vrs, vals)
        })
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `values` `n_values` elements.
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let call = (c, GET_FLOAT64);
    unsafe { getter::<M, _>(call, (vr, nvr), (values, n_values), get_float64_values) }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `values` `n_values` elements.
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const NAME: &str = "fmi3SetFloat64";
    let call = (c, NAME, Function::SetReal);
    unsafe {
        setter::<M, _>(call, (vr, nvr), (values, n_values), |inst, vrs, vals| {
            // A value reference past the Reals is refused by what it names, in the one pass
            // over the call that checks every value reference anyway.
            let other_type =
                |inst: &Instance<M>, vr| wrong_type(inst, NAME, "settable Float64", vr);
            match clocked_access(inst, NAME, Type::Real, vrs) {
                fmi2OK => inst.set_real_or(vrs, vals, other_type),
                refused => refused,
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `values` `n_values` elements.
pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    const NAME: &str = "fmi3GetInt32";
    unsafe {
        getter::<M, _>(
            (c, NAME),
            (vr, nvr),
            (values, n_values),
            |inst, vrs, out| match integer_references(inst, NAME, vrs) {
                Ok(mapped) => match clocked_access(inst, NAME, Type::Integer, &mapped) {
                    fmi2OK => inst.get_integer(&mapped, out),
                    refused => refused,
                },
                Err(s) => s,
            },
        )
    }
}

/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` and `values` `n_values` elements.
pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    const NAME: &str = "fmi3SetInt32";
    let call = (c, NAME, Function::SetOther);
    unsafe {
        setter::<M, _>(call, (vr, nvr), (values, n_values), |inst, vrs, vals| {
            match integer_references(inst, NAME, vrs) {
                Ok(mapped) => match clocked_access(inst, NAME, Type::Integer, &mapped) {
                    fmi2OK => inst.set_integer(&mapped, vals),
                    refused => refused,
                },
                Err(s) => s,
            }
        })
    }
}

/// A get or set of a type this FMU has no variables of: fine for no value references, else
/// refused, naming what the first one is.
///
/// # Safety
/// FMI 3.0 contract: `vr` holds `nvr` elements; `n_values` is `Some` where the call has one.
pub unsafe fn no_variables<M: Model>(
    c: fmi3Instance,
    (name, ty): (&str, &str),
    function: Function,
    (vr, nvr): (*const fmi3ValueReference, usize),
    n_values: Option<usize>,
) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, name, function, |inst| {
            let Some(vrs) = slice(vr, nvr) else {
                return null_array(inst, name, "valueReferences[]", nvr);
            };
            if let Some(n) = n_values
                && check_count(inst, name, nvr, n) != fmi2OK
            {
                return fmi2Error;
            }
            match vrs.first() {
                None => fmi2OK,
                Some(vr) => wrong_type(inst, name, ty, *vr),
            }
        })
    }
}
