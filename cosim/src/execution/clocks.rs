//! The clocks of one FMI 3.0 instance (Model Exchange, or Co-Simulation in Event Mode) and the
//! clocked variables around them. `cosim` activates the time-based input clocks at their ticks and
//! a triggered input clock when the output clock of another FMU that the system connects to it
//! ticks; it reads the output clocks (`fmi3GetClock`) at every event of the FMU. The execution
//! makes every tick a point where the whole system exchanges its values (`Slave::next_tick`, and
//! `waiting_at` for an output clock that ticks inside a step), so that a sampled-data controller
//! sees the plant at its own sample times whatever the communication step.

use super::fmu_calls::{Interval, ModelExchangeCalls};
use crate::system::model_description::{Causality, ClockTiming, ModelDescription, VarType};
use anyhow::Result;
use std::collections::HashMap;

/// Two times closer than this (relative to their size, at least 1 s) are the same tick.
const SAME_TIME: f64 = 1e-12;

pub(super) fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_TIME * a.abs().max(b.abs()).max(1.0)
}

/// A periodic clock's interval from the FMU is positive (a countdown's may be zero: now).
fn periodic_interval(fmu: &str, vr: u32, interval: f64) -> Result<()> {
    if interval > 0.0 {
        Ok(())
    } else {
        anyhow::bail!(
            "{fmu}: fmi3GetIntervalDecimal gave the periodic clock {vr} the interval {interval}: a periodic clock's interval is positive"
        )
    }
}

/// A slave's output clocks read in Event Mode at `t` (`Clocks::read_output_clocks`), where it
/// has clocks; true where a linked one ticks and the FMU waits for the system's exchange.
pub(super) fn output_clock_ticked<F: ModelExchangeCalls>(
    clocks: &mut Option<Clocks>,
    fmu: &mut F,
    t: f64,
) -> Result<bool> {
    clocks
        .as_mut()
        .map_or(Ok(false), |c| c.read_output_clocks(fmu, t))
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
    /// A triggered clock whose source ticked: due at the exchange point now.
    triggered: bool,
}

impl InputClock {
    fn new(vr: u32, timing: ClockTiming) -> InputClock {
        InputClock {
            vr,
            timing,
            interval: None,
            base: 0.0,
            k: 0,
            next: None,
            triggered: false,
        }
    }

    fn schedule_periodic(&mut self, base: f64, interval: f64) {
        self.interval = Some(interval);
        self.base = base;
        self.k = 0;
        self.next = Some(base);
    }

    fn is_due(&self, t: f64) -> bool {
        self.triggered || self.next.is_some_and(|n| same_time(n, t) || n < t)
    }

    /// After a tick at `t`: the next one, as far as the master knows it.
    fn ticked(&mut self, t: f64) {
        self.triggered = false;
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
    /// These clocks (input and output) tick now (Event Mode): their clocked variables pass.
    Ticking(Vec<u32>),
    /// No clock ticks: clocked inputs are held back, clocked outputs read as last ticked.
    Between,
}

pub(super) struct Clocks {
    clocks: Vec<InputClock>,
    /// Output clocks, read at every event of the FMU.
    outputs: Vec<u32>,
    /// The output clocks the system connects to other FMUs' input clocks.
    linked: Vec<u32>,
    /// Linked output clocks that ticked, not yet taken by the execution.
    output_ticks: Vec<u32>,
    /// The FMU waits in Event Mode at this time for the exchange of its linked output clocks'
    /// ticks (the event's update comes after it).
    waiting: Option<f64>,
    /// Clocked inputs: value reference -> the clocks it ticks with.
    clocked_inputs: HashMap<u32, Vec<u32>>,
    /// Clocked outputs: value reference -> (bus class, the clocks it ticks with).
    clocked_outputs: HashMap<u32, (VarType, Vec<u32>)>,
    held_real: HashMap<u32, f64>,
    held_integer: HashMap<u32, i64>,
    held_string: HashMap<u32, String>,
    phase: Phase,
    /// Out of Initialization Mode: ticks are scheduled.
    started: bool,
    /// An output clock ticked (its clocked outputs were read anew) since last asked.
    outputs_changed: bool,
}

impl Clocks {
    /// The input and output clocks of `md`, or `None` where it has none.
    pub(super) fn of(md: &ModelDescription) -> Option<Clocks> {
        let clocks: Vec<InputClock> = md
            .clocks
            .iter()
            .filter(|c| c.causality == Causality::Input)
            .map(|c| InputClock::new(c.value_reference, c.timing))
            .collect();
        let outputs: Vec<u32> = md
            .clocks
            .iter()
            .filter(|c| c.causality == Causality::Output)
            .map(|c| c.value_reference)
            .collect();
        if clocks.is_empty() && outputs.is_empty() {
            return None;
        }
        let clocked = md.variables.iter().filter(|v| !v.clocks.is_empty());
        Some(Clocks {
            clocks,
            outputs,
            linked: Vec::new(),
            output_ticks: Vec::new(),
            waiting: None,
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
            started: false,
            outputs_changed: false,
        })
    }

    /// The system connects output clock `vr` to another FMU's input clock: a tick of it stops the
    /// FMU where it ticks, for the exchange. False where `vr` is none of its output clocks.
    pub(super) fn link_output(&mut self, vr: u32) -> bool {
        let known = self.outputs.contains(&vr);
        if known && !self.linked.contains(&vr) {
            self.linked.push(vr);
        }
        known
    }

    /// Input clock `vr` ticks at this exchange point (its source ticked). False where `vr` is
    /// none of its triggered input clocks.
    pub(super) fn trigger(&mut self, vr: u32) -> bool {
        match self
            .clocks
            .iter_mut()
            .find(|c| c.vr == vr && c.timing == ClockTiming::Triggered)
        {
            Some(c) => {
                c.triggered = true;
                true
            }
            None => false,
        }
    }

    /// The linked output clocks that ticked since the last call, appended to `into`.
    pub(super) fn take_output_ticks(&mut self, into: &mut Vec<u32>) {
        into.append(&mut self.output_ticks);
    }

    /// Did an output clock tick since the last call (its clocked outputs hold new values)?
    pub(super) fn take_outputs_changed(&mut self) -> bool {
        std::mem::take(&mut self.outputs_changed)
    }

    /// Where the FMU waits in Event Mode for the exchange of an output clock's tick.
    pub(super) fn waiting_at(&self) -> Option<f64> {
        self.waiting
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

    /// The earliest time a time-based input clock ticks next, once initialized.
    pub(super) fn next_tick(&self) -> Option<f64> {
        if !self.started {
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
                            periodic_interval(fmu.name(), c.vr, i)?;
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
        let all: Vec<u32> = self
            .clocks
            .iter()
            .map(|c| c.vr)
            .chain(self.outputs.iter().copied())
            .collect();
        self.read_outputs(fmu, &all, t0)
    }

    /// Initialization is over: from here on clocked variables pass only at ticks.
    pub(super) fn initialized(&mut self) {
        self.started = true;
        if self.phase == Phase::Initializing {
            self.phase = Phase::Between;
        }
    }

    /// Are clocks active now (Event Mode, between their activation and the update)?
    pub(super) fn ticking(&self) -> bool {
        matches!(self.phase, Phase::Ticking(_))
    }

    /// Does an input clock tick at `t` (or did one fall due before it)?
    pub(super) fn any_due(&self, t: f64) -> bool {
        self.started && self.clocks.iter().any(|c| c.is_due(t))
    }

    fn now_ticking(&mut self, vrs: &[u32]) {
        match &mut self.phase {
            Phase::Ticking(due) => due.extend_from_slice(vrs),
            _ => self.phase = Phase::Ticking(vrs.to_vec()),
        }
    }

    /// The input clocks due at `t` that are not yet active in this event, now counted as
    /// ticking (their clocked inputs pass).
    pub(super) fn take_due(&mut self, t: f64) -> Vec<u32> {
        let due: Vec<u32> = self
            .clocks
            .iter()
            .filter(|c| c.is_due(t) && !self.ticks_with(&[c.vr]))
            .map(|c| c.vr)
            .collect();
        if !due.is_empty() {
            self.now_ticking(&due);
        }
        due
    }

    /// In Event Mode at `t`: activate the input clocks due now (those not already active in
    /// this event). Returns whether any is.
    pub(super) fn activate_due<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        t: f64,
    ) -> Result<bool> {
        let due = self.take_due(t);
        if due.is_empty() {
            return Ok(false);
        }
        fmu.activate_clocks(&due, t)?;
        Ok(true)
    }

    /// Scheduled Execution: input clock `vr`'s partition ran at `t`: its clocked outputs read
    /// and held, its next tick scheduled.
    pub(super) fn partition_ran<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        vr: u32,
        t: f64,
    ) -> Result<()> {
        self.read_outputs(fmu, &[vr], t)?;
        if let Some(c) = self.clocks.iter_mut().find(|c| c.vr == vr) {
            c.ticked(t);
        }
        Ok(())
    }

    /// Scheduled Execution: the ticks of this time are over (their values are held).
    pub(super) fn activations_done(&mut self) {
        if self.started {
            self.phase = Phase::Between;
        }
    }

    /// Scheduled Execution: the exchange that carried the output clocks' ticks has begun.
    pub(super) fn stop_waiting(&mut self) {
        self.waiting = None;
    }

    /// In Event Mode at `t`, before the update: which output clocks tick (their clocked outputs
    /// read and held). Returns whether a linked one does: then the FMU waits in Event Mode for
    /// the exchange (the execution takes the ticks and triggers the input clocks they feed).
    pub(super) fn read_output_clocks<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        t: f64,
    ) -> Result<bool> {
        if self.outputs.is_empty() {
            return Ok(false);
        }
        let mut active = vec![false; self.outputs.len()];
        fmu.ticking_output_clocks(&self.outputs, &mut active, t)?;
        let ticked: Vec<u32> = self
            .outputs
            .iter()
            .zip(&active)
            .filter(|(_, a)| **a)
            .map(|(vr, _)| *vr)
            .collect();
        if ticked.is_empty() {
            return Ok(false);
        }
        self.now_ticking(&ticked);
        self.read_outputs(fmu, &ticked, t)?;
        self.outputs_changed = true;
        let linked: Vec<u32> = ticked
            .into_iter()
            .filter(|vr| self.linked.contains(vr))
            .collect();
        if linked.is_empty() {
            return Ok(false);
        }
        self.output_ticks.extend(linked);
        self.waiting = Some(t);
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
        self.waiting = None;
        let ticked = match std::mem::replace(&mut self.phase, Phase::Between) {
            Phase::Ticking(due) => due,
            other => {
                self.phase = other;
                Vec::new()
            }
        };
        if !self.started {
            return Ok(());
        }
        for c in self.clocks.iter_mut().filter(|c| ticked.contains(&c.vr)) {
            c.ticked(t);
        }
        self.ask_intervals(fmu, t)
    }

    /// At an event at `t`: the intervals of the clocks whose interval the FMU may change, asked;
    /// a changed one counts from `t`.
    pub(super) fn ask_intervals<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        t: f64,
    ) -> Result<()> {
        for c in &mut self.clocks {
            let asks = matches!(
                c.timing,
                ClockTiming::Tunable | ClockTiming::Changing | ClockTiming::Countdown
            );
            if asks && let Interval::Changed(i) = fmu.clock_interval(c.vr, t)? {
                match c.timing {
                    // Zero: it ticks now.
                    ClockTiming::Countdown => c.next = Some(t + i),
                    _ => {
                        periodic_interval(fmu.name(), c.vr, i)?;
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
        self.started = false;
        self.waiting = None;
        self.output_ticks.clear();
        for c in &mut self.clocks {
            c.next = None;
            c.interval = None;
            c.triggered = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_ticks_are_multiples_of_the_interval_not_sums() {
        let mut c = InputClock::new(1, ClockTiming::Fixed);
        c.schedule_periodic(0.0, 0.01);
        for _ in 0..1000 {
            let t = c.next.unwrap();
            c.ticked(t);
        }
        assert_eq!(c.next, Some(1000.0 * 0.01));
        assert!(same_time(0.1, 10.0 * 0.01) && !same_time(0.1, 0.1 + 1e-9));
    }

    #[test]
    fn only_output_clocks_link_and_only_triggered_input_clocks_are_triggered() {
        let md = ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="R" instantiationToken="t">
              <ModelExchange modelIdentifier="R"/><ModelVariables>
              <Clock name="out" valueReference="1" causality="output" intervalVariability="triggered"/>
              <Clock name="in" valueReference="2" causality="input" intervalVariability="triggered"/>
              <Clock name="fixed" valueReference="3" causality="input" intervalVariability="fixed"/>
              </ModelVariables></fmiModelDescription>"#,
        )
        .unwrap();
        let mut c = Clocks::of(&md).unwrap();
        assert!(c.link_output(1) && !c.link_output(2) && !c.link_output(3));
        assert!(!c.trigger(1) && !c.trigger(3));
        c.initialized();
        assert!(!c.any_due(0.5));
        assert!(c.trigger(2));
        // Due now whatever the time; no tick of its own to schedule.
        assert!(c.any_due(0.5) && c.next_tick().is_none());
        let mut ticks = Vec::new();
        c.take_output_ticks(&mut ticks);
        assert!(ticks.is_empty() && c.waiting_at().is_none());
        c.reset();
        assert!(!c.any_due(0.5));
    }
}
