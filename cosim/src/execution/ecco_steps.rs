//! A run whose communication step ECCO controls (`algorithm::ecco`): after each step the power
//! bonds' variables are read from the FMUs (inputs as set for the step, outputs as it left them,
//! as libcosim reads them), and their energy residual sets the next step. With rollback, a step
//! above the tolerance is taken again, smaller, from the FMU states saved before it. Clock ticks
//! inside a step stay exchange points of their own, as under fixed step.

use super::ecco_run::EccoRun;
use super::{Execution, Observer};
use crate::algorithm::ecco::{BondPowers, error_estimate};
use anyhow::{Result, bail};
use std::sync::Mutex;

impl Execution {
    /// Every member's state saved (rollback), or the ones that cannot named.
    pub(super) fn check_rollback(&self) -> Result<()> {
        let cannot: Vec<String> = self
            .members
            .iter()
            .filter(|m| !m.slave.can_save_state())
            .map(|m| format!("{} ({})", m.name, m.md.model_identifier))
            .collect();
        if !cannot.is_empty() {
            bail!(
                "--rollback sets the FMUs back to their state before a step, and {} cannot (its model does not say canGetAndSetFMUstate, or it runs as Model Exchange, in Event Mode or in a worker process)",
                cannot.join(", ")
            );
        }
        if !self.clocked.is_empty() {
            bail!(
                "--rollback does not take steps with clock ticks inside them again: the system has clocks"
            );
        }
        Ok(())
    }

    fn read_real(&mut self, (ci, vr): (usize, u32), t: f64) -> Result<f64> {
        let read = Mutex::new(f64::NAN);
        self.lanes.each_of(&mut self.members, &[ci], |m| {
            let mut out = [0.0];
            m.slave.get_real(&[vr], &mut out, t)?;
            *read.lock().unwrap_or_else(|p| p.into_inner()) = out[0];
            Ok(())
        })?;
        Ok(read.into_inner().unwrap_or_else(|p| p.into_inner()))
    }

    /// Each bond's powers at `t`, read from the FMUs.
    fn bond_powers(&mut self, t: f64) -> Result<Vec<BondPowers>> {
        let mut out = Vec::with_capacity(self.bonds.len());
        for i in 0..self.bonds.len() {
            let [ua, ya, ub, yb] = self.bonds[i].vars;
            out.push(BondPowers {
                a: self.read_real(ua, t)? * self.read_real(ya, t)?,
                b: self.read_real(ub, t)? * self.read_real(yb, t)?,
            });
        }
        Ok(out)
    }

    /// The next point of an ECCO run: exchange and record it, then (unless it is the stop time)
    /// step at the controller's size, again smaller where rollback rejects it.
    pub(super) fn ecco_point(
        &mut self,
        run: &mut EccoRun,
        observer: Option<&mut dyn Observer>,
    ) -> Result<()> {
        let t = run.time();
        self.exchange_point(t)?;
        if let Some(o) = observer {
            self.record(t, o)?;
        }
        if run.at_end() {
            return Ok(());
        }
        let mut size = run.controller.step().min(run.end - run.now);
        loop {
            if run.rollback {
                self.lanes
                    .each(&mut self.members, |m| m.slave.save_state(t))?;
            }
            let to = run.time_at(run.now + size);
            let h = to - t;
            if self.clocked.is_empty() {
                self.step(t, h)?;
            } else {
                self.step_through_ticks(t, h)?;
            }
            let powers = self.bond_powers(to)?;
            let err = error_estimate(&powers, h, run.controller.params());
            if run.rollback
                && let Some(smaller) = run.controller.retry(err, size, h)
            {
                self.lanes
                    .each(&mut self.members, |m| m.slave.restore_state(t))?;
                log::debug!(
                    "t = {t}: step {h} s rejected (error {err:.3}), again at {} s",
                    smaller as f64 / 1e9
                );
                run.retries += 1;
                size = smaller;
                continue;
            }
            run.controller.accept(err, h);
            run.smallest = run.smallest.min(h);
            run.largest = run.largest.max(h);
            run.now += size;
            return Ok(());
        }
    }
}
