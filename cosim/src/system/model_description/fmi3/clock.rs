//! FMI 3.0 clocks as the description states them: which kind (`intervalVariability`), and for a
//! constant one its interval and shift.

use super::super::{Causality, number};
use anyhow::{Context, Result, bail};
use roxmltree::Node;

/// When an FMI 3.0 clock ticks (its `intervalVariability`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockTiming {
    /// Periodic with an interval and shift the description states.
    Constant { interval: f64, shift: f64 },
    /// Periodic; interval and shift asked of the FMU in Initialization Mode.
    Fixed,
    /// Periodic; the interval may change at an event (asked again after each).
    Tunable,
    /// Aperiodic; the interval asked again after each event.
    Changing,
    /// The FMU announces the time to the next tick at an event.
    Countdown,
    /// Ticks when something triggers it (another FMU's output clock; the FMU itself for outputs).
    Triggered,
}

impl ClockTiming {
    pub fn describe(self) -> String {
        match self {
            ClockTiming::Constant { interval, shift } => {
                format!("periodic, interval {interval} s, shift {shift} s")
            }
            ClockTiming::Fixed => "periodic, interval fixed by the FMU".into(),
            ClockTiming::Tunable => "periodic, interval tunable".into(),
            ClockTiming::Changing => "interval changing at events".into(),
            ClockTiming::Countdown => "countdown".into(),
            ClockTiming::Triggered => "triggered".into(),
        }
    }

    /// Ticks at times the master can know (an input clock of this kind is activated by cosim).
    pub fn is_time_based(self) -> bool {
        !matches!(self, ClockTiming::Triggered)
    }
}

/// One `<Clock>` variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Clock {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub timing: ClockTiming,
    /// Scheduled Execution: the order partitions run in at one time (lower first).
    pub priority: Option<u32>,
}

/// A `<Clock>` variable: its causality and when it ticks.
pub(super) fn clock(node: Node, name: &str, value_reference: u32) -> Result<Clock> {
    let what = format!("clock {name}");
    let causality = match node.attribute("causality").unwrap_or("local") {
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        other => bail!("{what}: causality=\"{other}\" is not a clock's (input, output or local)"),
    };
    let decimal = |name| number::<f64>(node, name, &what);
    let timing = match node.attribute("intervalVariability") {
        Some("constant") => {
            let interval = match decimal("intervalDecimal")? {
                Some(i) => i,
                None => {
                    let counter = number::<f64>(node, "intervalCounter", &what)?;
                    let resolution = number::<f64>(node, "resolution", &what)?;
                    counter.zip(resolution).map(|(c, r)| c / r).with_context(|| {
                        format!("{what}: a constant clock needs intervalDecimal (or intervalCounter and resolution)")
                    })?
                }
            };
            if !(interval > 0.0 && interval.is_finite()) {
                bail!("{what}: intervalDecimal=\"{interval}\" is not a positive interval");
            }
            let shift = decimal("shiftDecimal")?.unwrap_or(0.0);
            ClockTiming::Constant { interval, shift }
        }
        Some("fixed") => ClockTiming::Fixed,
        Some("tunable") => ClockTiming::Tunable,
        Some("changing") => ClockTiming::Changing,
        Some("countdown") => ClockTiming::Countdown,
        Some("triggered") => ClockTiming::Triggered,
        other => bail!(
            "{what}: intervalVariability=\"{}\" is not one of constant, fixed, tunable, changing, countdown, triggered",
            other.unwrap_or("")
        ),
    };
    Ok(Clock {
        name: name.to_string(),
        value_reference,
        causality,
        timing,
        priority: number::<u32>(node, "priority", &what)?,
    })
}
