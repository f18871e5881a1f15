//! FMI 3.0 clocks as the description states them: which kind (`intervalVariability`), and for a
//! constant one its interval and shift.

use super::super::types::{Causality, Clock, ClockTiming};
use super::super::xml::number;
use anyhow::{Context, Result, bail};
use roxmltree::Node;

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
