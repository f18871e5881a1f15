//! An FMI 3.0 Scheduled Execution FMU as a slave (FMI 3.0, chapter 5): no step of its own; at each
//! tick of an input clock `cosim` runs that clock's model partition
//! (`fmi3ActivateModelPartition`) at the tick's time, after the exchange has set the clock's
//! inputs and before its outputs are read. Partitions due at one time run one after the other in
//! the order of their clocks' `priority` (lower first), on one thread: nothing preempts, so the
//! preemption locks have nothing to do. After each partition the FMU's output clocks are read and,
//! where it called `clockUpdate`, the intervals it may change: a countdown clock that falls due
//! now runs at the same time. Time-based input clocks tick as in Model Exchange; a triggered one
//! where the output clock connected to it ticks.

use super::clocked_values::clocked_values;
use super::clocks::Clocks;
use super::fmu_calls::{ScheduledCalls, delegate_phases};
use super::slave::{Integration, Slave};
use crate::system::model_description::ModelDescription;
use anyhow::{Result, bail};
use std::collections::HashMap;

/// Partitions run at one time before the FMU counts as scheduling itself without end.
const MAX_PARTITIONS_AT_ONCE: usize = 1000;

pub(super) struct ScheduledExecution<F> {
    fmu: F,
    clocks: Option<Clocks>,
    /// Input clock -> its priority (none: after every clock that has one).
    priority: HashMap<u32, u32>,
    /// The input clocks due at this exchange point whose partitions have not run yet.
    due: Vec<u32>,
}

impl<F: ScheduledCalls> ScheduledExecution<F> {
    pub(super) fn new(fmu: F, md: &ModelDescription) -> ScheduledExecution<F> {
        ScheduledExecution {
            fmu,
            clocks: Clocks::of(md),
            priority: md
                .clocks
                .iter()
                .map(|c| (c.value_reference, c.priority.unwrap_or(u32::MAX)))
                .collect(),
            due: Vec::new(),
        }
    }

    /// The due partitions at `t`, highest priority first, each followed by what it changed: the
    /// output clocks, and the intervals where the FMU said they changed (a countdown clock due
    /// now joins the ones to run).
    fn run_due_partitions(&mut self, t: f64) -> Result<()> {
        let Some(clocks) = &mut self.clocks else {
            return Ok(());
        };
        let mut ran = 0;
        while !self.due.is_empty() {
            let priority = &self.priority;
            let next = (0..self.due.len())
                .min_by_key(|&i| (priority.get(&self.due[i]).copied(), i))
                .unwrap_or(0);
            let clock = self.due.remove(next);
            log::debug!(
                "{}: model partition of clock {clock} at t = {t}",
                self.fmu.name()
            );
            let updated = self.fmu.activate_model_partition(clock, t)?;
            clocks.partition_ran(&mut self.fmu, clock, t)?;
            clocks.read_output_clocks(&mut self.fmu, t)?;
            if updated {
                clocks.ask_intervals(&mut self.fmu, t)?;
                self.due.extend(clocks.take_due(t));
            }
            ran += 1;
            if ran > MAX_PARTITIONS_AT_ONCE {
                bail!(
                    "{} ({}): more than {MAX_PARTITIONS_AT_ONCE} model partitions fell due at t = {t}",
                    self.fmu.name(),
                    self.fmu.model_identifier()
                );
            }
        }
        Ok(())
    }
}

impl<F: ScheduledCalls> Slave for ScheduledExecution<F> {
    delegate_phases!();
    clocked_values!(before_get run_due_partitions);

    fn exit_initialization(&mut self, t0: f64, _: &Integration) -> Result<()> {
        if let Some(c) = &mut self.clocks {
            c.initialize(&mut self.fmu, t0)?;
        }
        // Into Clock Activation Mode.
        self.fmu.exit_initialization(t0)?;
        if let Some(c) = &mut self.clocks {
            c.initialized();
        }
        Ok(())
    }

    fn inputs_are_events(&self) -> bool {
        self.clocks.is_some()
    }

    /// The clocks due now tick: their clocked inputs pass; their partitions run once the inputs
    /// are set (at the first read, or after the exchange).
    fn before_inputs(&mut self, t: f64) -> Result<()> {
        if let Some(c) = &mut self.clocks {
            // The output clocks' ticks of the last round have been taken by the execution.
            c.stop_waiting();
            if c.any_due(t) {
                self.due.extend(c.take_due(t));
            }
        }
        Ok(())
    }

    fn after_inputs(&mut self, t: f64) -> Result<()> {
        self.run_due_partitions(t)?;
        if let Some(c) = &mut self.clocks {
            // A linked output clock that ticked stays waiting: the next round at `t` takes it.
            c.activations_done();
        }
        Ok(())
    }

    /// Time passes: a partition runs only at its clock's ticks (exchange points).
    fn step(&mut self, _t: f64, _h: f64) -> Result<()> {
        Ok(())
    }

    /// Nothing happens inside a step: its clocks tick at exchange points only.
    fn can_probe(&self) -> bool {
        true
    }

    fn clocks(&self) -> Option<&Clocks> {
        self.clocks.as_ref()
    }

    fn clocks_mut(&mut self) -> Option<&mut Clocks> {
        self.clocks.as_mut()
    }

    fn reset(&mut self) -> Result<()> {
        self.due.clear();
        if let Some(c) = &mut self.clocks {
            c.reset();
        }
        self.fmu.reset()
    }
}
