//! The two ways an FMU call ends a run, as every slave reports them: the FMU asked to terminate
//! (a clean end), or a call failed (its message names the instance, the model, the call, the time
//! and what the FMU logged).

/// An FMU ended the simulation: the run stops there, cleanly.
#[derive(Debug)]
pub struct Terminated {
    pub instance: String,
    pub time: f64,
    /// How the FMU said so (the call and its flag).
    pub how: &'static str,
}

impl std::fmt::Display for Terminated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} asked to terminate the simulation at t = {} ({})",
            self.instance, self.time, self.how
        )
    }
}

impl std::error::Error for Terminated {}

/// How an instance of either version checks the status of its calls: OK passes straight
/// through, anything else is looked at out of line (`unusual`: a warning logged, a failure named),
/// so that the per-step path costs a comparison.
pub(super) trait StatusCheck {
    type Status: Copy + PartialEq;
    const OK: Self::Status;

    fn unusual(&self, function: &str, time: f64, status: Self::Status) -> anyhow::Result<()>;

    #[inline]
    fn check(&self, function: &str, time: f64, status: Self::Status) -> anyhow::Result<()> {
        if status == Self::OK {
            Ok(())
        } else {
            self.unusual(function, time, status)
        }
    }
}

/// A call that failed: the instance, its model, the call, the time, the status and what the FMU
/// itself logged (both FMI versions report alike).
pub(super) fn call_failed(
    instance: &str,
    model_identifier: &str,
    function: &str,
    time: f64,
    status: &str,
    logged: &[String],
) -> anyhow::Error {
    let log = if logged.is_empty() {
        " (the FMU logged nothing)".to_string()
    } else {
        format!("; the FMU logged:\n    {}", logged.join("\n    "))
    };
    anyhow::anyhow!(
        "{instance} ({model_identifier}): {function} at t = {time} failed: {status}{log}"
    )
}
