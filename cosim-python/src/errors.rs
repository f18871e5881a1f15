//! How failures reach Python: one exception class, `CosimError`, carrying cosim's message; and
//! the wrapper that lets a simulation's FMUs run without the GIL on their own thread.

use cosim::execution::isolated::WorkerFault;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _native,
    CosimError,
    PyException,
    "A run, a load or a call that cosim refused or an FMU failed: its text is cosim's message \
     (the FMU, the function, the time); `time` is the communication point it happened at (or \
     None), `instance` and `function` are set where an isolated FMU's worker failed."
);

/// What moves into `Python::detach` and back on the same thread: the classes are unsendable
/// (Python cannot hand them to another thread), so a simulation's FMUs stay on their thread.
pub struct OnThisThread<T>(pub T);
// SAFETY: made and unwrapped on one thread (detach runs its closure on the calling thread).
unsafe impl<T> Send for OnThisThread<T> {}

impl<T> OnThisThread<T> {
    /// By method, so that a closure captures the wrapper whole, not its fields.
    pub fn into_inner(self) -> T {
        self.0
    }
}

/// A `CosimError` with `message` and the time of the point it happened at.
pub fn error(message: &str, time: Option<f64>) -> PyErr {
    Python::attach(|py| {
        let err = CosimError::new_err(message.to_string());
        let value = err.value(py);
        let _ = value.setattr("message", message);
        let _ = value.setattr("time", time);
        let _ = value.setattr("instance", py.None());
        let _ = value.setattr("function", py.None());
        err
    })
}

/// An engine error as a `CosimError`: its whole chain of causes, and what a worker fault names.
pub fn not_ok(e: &anyhow::Error, time: Option<f64>) -> PyErr {
    let fault = e.downcast_ref::<WorkerFault>();
    let err = error(&format!("{e:#}"), fault.and_then(|f| f.time).or(time));
    if let Some(f) = fault {
        Python::attach(|py| {
            let value = err.value(py);
            let _ = value.setattr("instance", &f.instance);
            let _ = value.setattr("function", f.function);
        });
    }
    err
}
