//! What every C function of both front ends does before it trusts its arguments: the instance
//! pointer checked (NULL, or not a live instance of this FMU), the state machine asked, panics
//! contained as a fatal status, and C arrays and strings turned into slices only where their
//! pointer and length allow it.

use crate::Model;
use crate::fmi2::ffi::fmi2Status::*;
use crate::fmi2::ffi::{fmi2Component, fmi2Status, fmi2String};
use crate::instance::Instance;
use crate::state::Function;
use std::any::Any;
use std::ffi::CStr;
use std::panic::{AssertUnwindSafe, catch_unwind};

pub(crate) fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// # Safety
/// `c` is NULL or a pointer returned by `fmi2Instantiate` of this library.
pub(crate) unsafe fn instance<'a, M: Model>(
    c: fmi2Component,
    name: &str,
) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        eprintln!(
            "{}: {name}: the instance pointer is NULL",
            M::info().model_identifier
        );
        return None;
    }
    // SAFETY: non-NULL; the importer passes back what fmi2Instantiate returned. The tag check
    // catches a component of another FMU or an already freed one in most cases.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if !inst.is_genuine() {
        eprintln!(
            "{}: {name}: the instance pointer is not a live instance of this FMU",
            M::info().model_identifier
        );
        return None;
    }
    Some(inst)
}

/// Run `body` on a checked instance in an allowed state, containing any panic as fmi2Fatal.
///
/// # Safety
/// As for [`instance`].
pub unsafe fn guarded<M: Model>(
    c: fmi2Component,
    name: &str,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    let Some(inst) = (unsafe { instance::<M>(c, name) }) else {
        return fmi2Error;
    };
    if !inst.allowed(function, name) {
        return fmi2Error;
    }
    let raw: *mut Instance<M> = inst;
    // SAFETY: `raw` is the live instance from above; the closure holds the only reference.
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *raw }))) {
        Ok(status) => status,
        Err(payload) => {
            let text = panic_text(payload.as_ref());
            // SAFETY: the instance memory is still valid; its contents are declared fatal.
            unsafe { &mut *raw }.fatal(&format!("{name}: internal error: {text}"))
        }
    }
}

/// A C array as a slice: NULL is allowed only for an empty array.
///
/// # Safety
/// A non-NULL `p` points to `n` readable elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return None;
    }
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// A non-NULL `p` points to `n` writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return None;
    }
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

pub(crate) fn null_array<M: Model>(
    inst: &Instance<M>,
    function: &str,
    what: &str,
    n: usize,
) -> fmi2Status {
    inst.error(&format!(
        "{function}: {what} is NULL (or too long) but nvr = {n}"
    ))
}

/// # Safety
/// A non-NULL `s` is a NUL-terminated string.
pub(crate) unsafe fn c_str<'a>(s: fmi2String) -> Option<&'a CStr> {
    if s.is_null() {
        None
    } else {
        Some(unsafe { CStr::from_ptr(s) })
    }
}
