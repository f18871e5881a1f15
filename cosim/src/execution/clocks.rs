//! The time-based input clocks of one FMI 3.0 Model Exchange instance, which `cosim` activates at
//! their ticks, and the clocked variables around them. A clocked variable can be set or read only
//! while one of its clocks ticks (FMI 3.0, 2.2.9): between ticks its inputs are not passed on (the
//! next tick's exchange sets them) and its outputs read as they were at their last tick (sample and
//! hold). The execution makes every tick a point where the whole system exchanges its values
//! (`Slave::next_tick`), so that a sampled-data controller sees the plant at its own sample times
//! whatever the communication step.

use super::fmu_calls::{Interval, ModelExchangeCalls};
use crate::system::model_description::{Causality, ClockTiming, ModelDescription, VarType};
use anyhow::Result;
use std::collections::HashMap;

/// Two times closer than this (relative to their size, at least 1 s) are the same tick.
const SAME_TIME: f64 = 1e-12;

pub(super) fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_TIME * a.abs().max(b.abs()).max(1.0)
}

/// One input clock and when it ticks next.
#[derive(Debug)]
struct InputClock {
    vr: u32,
    timing: ClockTiming,
    /// Periodic clocks: ticks at `base + k * interval`.
    interval: Option<f64>,
    base: f64,
    k: u64,
    next: Option<f64>,
}

impl InputClock {
    fn schedule_periodic(&mut self, base: f64, interval: f64) {
        self.interval = Some(interval);
        self.base = base;
        self.k = 0;
        self.next = Some(base);
    }

    fn is_due(&self, t: f64) -> bool {
        self.next.is_some_and(|n| same_time(n, t) || n < t)
    }

    /// After a tick at `t`: the next one, as far as the master knows it.
    fn ticked(&mut self, t: f64) {
        match (self.timing, self.interval) {
            (ClockTiming::Countdown, _) | (_, None) => self.next = None,
            (_, Some(interval)) => {
                self.k += 1;
                let next = self.base + self.k as f64 * interval;
                // Never a tick at or before the one just taken.
                self.next = Some(if next > t { next } else { t + interval });
            }
        }
    }
}

/// Where the instance is with respect to its clocks.
#[derive(Debug, Clone, PartialEq)]
enum Phase {
    /// Instantiated or in Initialization Mode: clocked variables pass as any other.
    Initializing,
    /// These clocks tick now (Event Mode): clocked variables pass.
    Ticking(Vec<u32>),
    /// No clock ticks: clocked inputs are held back, clocked outputs read as last ticked.
    Between,
}

pub(super) struct InputClocks {
    clocks: Vec<InputClock>,
    /// Clocked inputs: value reference -> the clocks it ticks with.
    clocked_inputs: HashMap<u32, Vec<u32>>,
    /// Clocked outputs: value reference -> (bus class, the clocks it ticks with).
    clocked_outputs: HashMap<u32, (VarType, Vec<u32>)>,
    held_real: HashMap<u32, f64>,
    held_integer: HashMap<u32, i64>,
    held_string: HashMap<u32, String>,
    phase: Phase,
}

impl InputClocks {
    /// The time-based input clocks of `md`, or `None` where it has none.
    pub(super) fn of(md: &ModelDescription) -> Option<InputClocks> {
        let clocks: Vec<InputClock> = md
            .clocks
            .iter()
            .filter(|c| c.causality == Causality::Input && c.timing.is_time_based())
            .map(|c| InputClock {
                vr: c.value_reference,
                timing: c.timing,
                interval: None,
                base: 0.0,
                k: 0,
                next: None,
            })
            .collect();
        if clocks.is_empty() {
            return None;
        }
        let clocked = md.variables.iter().filter(|v| !v.clocks.is_empty());
        Some(InputClocks {
            clocks,
            clocked_inputs: clocked
                .clone()
                .filter(|v| v.causality == Causality::Input)
                .map(|v| (v.value_reference, v.clocks.clone()))
                .collect(),
            clocked_outputs: clocked
                .filter(|v| v.causality == Causality::Output)
                .map(|v| (v.value_reference, (v.var_type, v.clocks.clone())))
                .collect(),
            held_real: HashMap::new(),
            held_integer: HashMap::new(),
            held_string: HashMap::new(),
            phase: Phase::Initializing,
        })
    }

    /// Does every variable pass to the FMU now (Initialization Mode)?
    #[inline]
    pub(super) fn all_pass(&self) -> bool {
        self.phase == Phase::Initializing
    }

    fn ticks_with(&self, clocks: &[u32]) -> bool {
        matches!(&self.phase, Phase::Ticking(due) if clocks.iter().any(|c| due.contains(c)))
    }

    /// A clocked input whose clocks do not tick now: not passed on.
    pub(super) fn holds_input(&self, vr: u32) -> bool {
        self.clocked_inputs
            .get(&vr)
            .is_some_and(|clocks| !self.ticks_with(clocks))
    }

    /// A clocked output whose clocks do not tick now: its value at their last tick.
    fn holds_output(&self, vr: u32) -> bool {
        self.clocked_outputs
            .get(&vr)
            .is_some_and(|(_, clocks)| !self.ticks_with(clocks))
    }

    pub(super) fn held_real(&self, vr: u32) -> Option<f64> {
        self.holds_output(vr)
            .then(|| self.held_real.get(&vr).copied().unwrap_or_default())
    }

    pub(super) fn held_integer(&self, vr: u32) -> Option<i64> {
        self.holds_output(vr)
            .then(|| self.held_integer.get(&vr).copied().unwrap_or_default())
    }

    /// Booleans are held as 0 or 1.
    pub(super) fn held_boolean(&self, vr: u32) -> Option<i32> {
        self.held_integer(vr).map(|v| i32::from(v != 0))
    }

    pub(super) fn held_string(&self, vr: u32) -> Option<String> {
        self.holds_output(vr)
            .then(|| self.held_string.get(&vr).cloned().unwrap_or_default())
    }

    /// The earliest time a clock ticks next, once initialized.
    pub(super) fn next_tick(&self) -> Option<f64> {
        if self.phase == Phase::Initializing {
            return None;
        }
        self.clocks
            .iter()
            .filter_map(|c| c.next)
            .min_by(f64::total_cmp)
    }

    /// Still in Initialization Mode at `t0`: every clock's interval and shift (as the FMU or its
    /// description gives them), and every clocked output read once.
    pub(super) fn initialize<F: ModelExchangeCalls>(&mut self, fmu: &mut F, t0: f64) -> Result<()> {
        for c in &mut self.clocks {
            match c.timing {
                ClockTiming::Constant { interval, shift } => {
                    c.schedule_periodic(t0 + shift, interval)
                }
                ClockTiming::Fixed | ClockTiming::Tunable | ClockTiming::Changing => {
                    match fmu.clock_interval(c.vr, t0)? {
                        Interval::Changed(i) | Interval::Unchanged(i) => {
                            let shift = fmu.clock_shift(c.vr, t0)?;
                            c.schedule_periodic(t0 + shift, i);
                        }
                        Interval::NotYetKnown => c.next = None,
                    }
                }
                ClockTiming::Countdown => match fmu.clock_interval(c.vr, t0)? {
                    Interval::Changed(i) => c.next = Some(t0 + i),
                    _ => c.next = None,
                },
                ClockTiming::Triggered => c.next = None,
            }
        }
        let all: Vec<u32> = self.clocks.iter().map(|c| c.vr).collect();
        self.read_outputs(fmu, &all, t0)
    }

    /// Initialization is over: from here on clocked variables pass only at ticks.
    pub(super) fn initialized(&mut self) {
        self.phase = Phase::Between;
    }

    /// Are clocks active now (Event Mode, between their activation and the update)?
    pub(super) fn ticking(&self) -> bool {
        matches!(self.phase, Phase::Ticking(_))
    }

    /// Does a clock tick at `t` (or did one fall due before it)?
    pub(super) fn any_due(&self, t: f64) -> bool {
        self.phase != Phase::Initializing && self.clocks.iter().any(|c| c.is_due(t))
    }

    /// In Event Mode at `t`: activate the clocks due now. Returns whether any is.
    pub(super) fn activate_due<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        t: f64,
    ) -> Result<bool> {
        let due: Vec<u32> = self
            .clocks
            .iter()
            .filter(|c| c.is_due(t))
            .map(|c| c.vr)
            .collect();
        if due.is_empty() {
            return Ok(false);
        }
        fmu.activate_clocks(&due, t)?;
        self.phase = Phase::Ticking(due);
        Ok(true)
    }

    /// The ticking clocks' inputs are set: their outputs read (before the update commits the tick
    /// and deactivates them).
    pub(super) fn before_update<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        t: f64,
    ) -> Result<()> {
        if let Phase::Ticking(due) = &self.phase {
            let due = due.clone();
            self.read_outputs(fmu, &due, t)?;
        }
        Ok(())
    }

    /// After the event iteration at `t` (still in Event Mode): the ticked clocks scheduled on,
    /// and what the FMU now says of the intervals it may change.
    pub(super) fn after_event<F: ModelExchangeCalls>(&mut self, fmu: &mut F, t: f64) -> Result<()> {
        if self.phase == Phase::Initializing {
            return Ok(());
        }
        let ticked = match std::mem::replace(&mut self.phase, Phase::Between) {
            Phase::Ticking(due) => due,
            _ => Vec::new(),
        };
        for c in &mut self.clocks {
            if ticked.contains(&c.vr) {
                c.ticked(t);
            }
            let asks = matches!(
                c.timing,
                ClockTiming::Tunable | ClockTiming::Changing | ClockTiming::Countdown
            );
            if asks && let Interval::Changed(i) = fmu.clock_interval(c.vr, t)? {
                match c.timing {
                    ClockTiming::Countdown => c.next = Some(t + i),
                    _ => {
                        // The new interval counts from this event.
                        c.schedule_periodic(t, i);
                        c.ticked(t);
                    }
                }
            }
        }
        Ok(())
    }

    /// The clocked outputs of any of `clocks`, read now and held.
    fn read_outputs<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        clocks: &[u32],
        t: f64,
    ) -> Result<()> {
        for (vr, (class, by)) in &self.clocked_outputs {
            if !by.iter().any(|c| clocks.contains(c)) {
                continue;
            }
            let vrs = std::slice::from_ref(vr);
            match class {
                VarType::Real => {
                    let mut v = [0.0];
                    fmu.get_real(vrs, &mut v, t)?;
                    self.held_real.insert(*vr, v[0]);
                }
                VarType::Integer | VarType::Enumeration => {
                    let mut v = [0];
                    fmu.get_integer(vrs, &mut v, t)?;
                    self.held_integer.insert(*vr, v[0]);
                }
                VarType::Boolean => {
                    let mut v = [0];
                    fmu.get_boolean(vrs, &mut v, t)?;
                    self.held_integer.insert(*vr, i64::from(v[0]));
                }
                VarType::String => {
                    let mut v = [String::new()];
                    fmu.get_string(vrs, &mut v, t)?;
                    let [text] = v;
                    self.held_string.insert(*vr, text);
                }
            }
        }
        Ok(())
    }

    /// Back to the instantiated state (after `fmi3Reset`).
    pub(super) fn reset(&mut self) {
        self.phase = Phase::Initializing;
        for c in &mut self.clocks {
            c.next = None;
            c.interval = None;
        }
    }
}

/// Values of `vrs` while clocks do not tick: clocked outputs as held at their last tick, the
/// others read.
pub(super) fn get_held<T: Clone>(
    vrs: &[u32],
    out: &mut [T],
    held: impl Fn(u32) -> Option<T>,
    mut read: impl FnMut(&[u32], &mut [T]) -> Result<()>,
) -> Result<()> {
    for (vr, o) in vrs.iter().zip(out) {
        match held(*vr) {
            Some(v) => *o = v,
            None => read(std::slice::from_ref(vr), std::slice::from_mut(o))?,
        }
    }
    Ok(())
}

/// Values set between ticks: the clocked ones wait for the next tick's exchange, the others pass.
pub(super) fn set_unclocked<T>(
    vrs: &[u32],
    values: &[T],
    held: impl Fn(u32) -> bool,
    mut write: impl FnMut(&[u32], &[T]) -> Result<()>,
) -> Result<()> {
    for (vr, v) in vrs.iter().zip(values) {
        if !held(*vr) {
            write(std::slice::from_ref(vr), std::slice::from_ref(v))?;
        }
    }
    Ok(())
}

/// A slave's value functions over its `fmu` and `clocks: Option<InputClocks>` fields: clocked
/// variables pass only while their clocks tick, the others (and all, without clocks or in
/// Initialization Mode) straight through.
macro_rules! clocked_values {
    () => {
        $crate::execution::clocks::clocked_values!(get get_real, f64, held_real);
        $crate::execution::clocks::clocked_values!(get get_integer, i64, held_integer);
        $crate::execution::clocks::clocked_values!(get get_boolean, i32, held_boolean);
        $crate::execution::clocks::clocked_values!(get get_string, String, held_string);
        $crate::execution::clocks::clocked_values!(set set_real, f64);
        $crate::execution::clocks::clocked_values!(set set_integer, i64);
        $crate::execution::clocks::clocked_values!(set set_boolean, i32);
        $crate::execution::clocks::clocked_values!(set set_string, String);
    };
    (get $name:ident, $t:ty, $held:ident) => {
        #[inline]
        fn $name(&mut self, vrs: &[u32], out: &mut [$t], t: f64) -> anyhow::Result<()> {
            match &self.clocks {
                Some(c) if !c.all_pass() => {
                    let fmu = &mut self.fmu;
                    $crate::execution::clocks::get_held(
                        vrs,
                        out,
                        |vr| c.$held(vr),
                        |v, o| fmu.$name(v, o, t),
                    )
                }
                _ => self.fmu.$name(vrs, out, t),
            }
        }
    };
    (set $name:ident, $t:ty) => {
        #[inline]
        fn $name(&mut self, vrs: &[u32], values: &[$t], t: f64) -> anyhow::Result<()> {
            match &self.clocks {
                Some(c) if !c.all_pass() => {
                    let fmu = &mut self.fmu;
                    $crate::execution::clocks::set_unclocked(
                        vrs,
                        values,
                        |vr| c.holds_input(vr),
                        |v, x| fmu.$name(v, x, t),
                    )
                }
                _ => self.fmu.$name(vrs, values, t),
            }
        }
    };
}
pub(super) use clocked_values;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_ticks_are_multiples_of_the_interval_not_sums() {
        let mut c = InputClock {
            vr: 1,
            timing: ClockTiming::Fixed,
            interval: None,
            base: 0.0,
            k: 0,
            next: None,
        };
        c.schedule_periodic(0.0, 0.01);
        for _ in 0..1000 {
            let t = c.next.unwrap();
            c.ticked(t);
        }
        assert_eq!(c.next, Some(1000.0 * 0.01));
        assert!(same_time(0.1, 10.0 * 0.01) && !same_time(0.1, 0.1 + 1e-9));
    }
}
