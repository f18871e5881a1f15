//! The FMI 3.0 side of the C ABI checks: the instance checked and the call guarded as for FMI
//! 2.0 with the FMI 3.0 status, functions the model does not offer refused, and whether output
//! arrays may be written.

use crate::Model;
use crate::c_abi::guarded;
use crate::fmi2::ffi::fmi2Status;
use crate::fmi3::ffi::*;
use crate::instance::Instance;
use crate::state::Function;

/// FMI 2.0 and 3.0 number their statuses alike (3.0 has no Pending, never returned here).
#[inline]
pub(crate) fn status(s: fmi2Status) -> fmi3Status {
    s as fmi3Status
}

/// [`guarded`] with the FMI 3.0 status.
///
/// # Safety
/// `c` is NULL or a pointer returned by an `fmi3Instantiate...` of this library.
#[inline]
pub(crate) unsafe fn guarded3<M: Model>(
    c: fmi3Instance,
    name: &str,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi3Status {
    status(unsafe { guarded::<M>(c, name, function, body) })
}

/// A function this FMU does not provide: refused with `reason` in every state.
///
/// # Safety
/// As for [`guarded3`].
pub unsafe fn unsupported<M: Model>(c: fmi3Instance, name: &str, reason: &str) -> fmi3Status {
    unsafe {
        guarded3::<M>(c, name, Function::Any, |inst| {
            inst.error(&format!("{name}: not supported: {reason}"))
        })
    }
}

/// Whether every out-pointer of a call can be written (none is NULL).
pub(crate) fn all_writable<T>(pointers: &[*mut T]) -> bool {
    pointers.iter().all(|p| !p.is_null())
}
