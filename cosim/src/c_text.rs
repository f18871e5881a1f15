//! C strings across the FMI boundary, as both importers pass them: the FMU's copied out at once
//! (its pointers live only until its next call), ours held for the length of one call.

use anyhow::{Result, anyhow};
use std::ffi::{CStr, CString, c_char};

/// An FMU's string (NULL as `(NULL)`), invalid UTF-8 replaced.
pub(crate) fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        return "(NULL)".to_string();
    }
    // SAFETY: a NUL-terminated string from the FMU, alive for this call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// The strings a getter returned, copied into `out` (a NULL pointer as the empty string).
pub(crate) fn copy_out(raw: &[*const c_char], out: &mut [String]) {
    for (o, &p) in out.iter_mut().zip(raw) {
        o.clear();
        if !p.is_null() {
            // SAFETY: the FMU returned a NUL-terminated string, valid until its next call.
            o.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
        }
    }
}

/// Values as C strings for a setter (keep them alive across the call).
pub(crate) fn c_strings(values: &[String]) -> Result<Vec<CString>> {
    values
        .iter()
        .map(|v| CString::new(v.as_str()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|_| anyhow!("a String value contains a NUL character"))
}
