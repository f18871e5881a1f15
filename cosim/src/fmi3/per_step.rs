//! The FMI 3.0 functions called at every communication step, copied out of the binding once
//! (as the FMI 2.0 instance does): a call is then one indirect jump, without the binding's
//! per-call check that the symbol was found.

use fmi::fmi3::binding;

type Instance = binding::fmi3Instance;
type Get<T> =
    unsafe extern "C" fn(Instance, *const u32, usize, *mut T, usize) -> binding::fmi3Status;
type Set<T> =
    unsafe extern "C" fn(Instance, *const u32, usize, *const T, usize) -> binding::fmi3Status;
type DoStep = unsafe extern "C" fn(
    Instance,
    f64,
    f64,
    bool,
    *mut bool,
    *mut bool,
    *mut bool,
    *mut f64,
) -> binding::fmi3Status;

pub(super) struct PerStep {
    pub(super) get_float64: Get<f64>,
    pub(super) set_float64: Set<f64>,
    pub(super) get_int32: Get<i32>,
    pub(super) set_int32: Set<i32>,
    pub(super) do_step: DoStep,
}

/// fmi3DoStep of a Model Exchange or Scheduled Execution FMU, which need not export one: never
/// called by their slaves, and an error if it were.
unsafe extern "C" fn no_do_step(
    _: Instance,
    _: f64,
    _: f64,
    _: bool,
    _: *mut bool,
    _: *mut bool,
    _: *mut bool,
    _: *mut f64,
) -> binding::fmi3Status {
    binding::fmi3Status_fmi3Error
}

impl PerStep {
    /// `None` where the binding lacks a getter or setter (`missing_symbols` names it first).
    pub(super) fn of(b: &binding::Fmi3Binding) -> Option<PerStep> {
        Some(PerStep {
            get_float64: *b.fmi3GetFloat64.as_ref().ok()?,
            set_float64: *b.fmi3SetFloat64.as_ref().ok()?,
            get_int32: *b.fmi3GetInt32.as_ref().ok()?,
            set_int32: *b.fmi3SetInt32.as_ref().ok()?,
            do_step: b.fmi3DoStep.as_ref().map_or(no_do_step as DoStep, |f| *f),
        })
    }
}
