//! Loading FMUs and running the coupled system: initialization in the order every exporter
//! survives, communication points from the step count ending exactly at the stop time,
//! preallocated value buffers, one get/set call per FMU, type and direction per step. Every FMU
//! is stepped through one slave interface (`slave.rs`), whatever its FMI interface.

mod clocked_values;
mod clocks;
mod cosimulation2;
mod cosimulation3;
pub mod crash;
mod ecco_run;
mod ecco_steps;
mod errors;
mod exchange;
mod fmu2;
mod fmu3;
mod fmu_calls;
pub mod isolated;
mod jacobian;
mod lanes;
mod load;
mod member;
mod model_exchange;
mod options;
mod pool;
mod schedule;
mod scheduled;
mod slave;
pub mod stepping;
mod tolerance;
mod wiring;

pub use ecco_run::{EccoReport, EccoRun};
pub use errors::Terminated;
pub use exchange::{LoopSettings, LoopStats};
pub use options::{Options, Override, Solvers};
pub use slave::Choice;
pub use tolerance::{DEFAULT_ME_RTOL, Origin, Tolerances};

use crate::algorithm::{self, Scheme};
use crate::system::model_description::{Fmi3Type, ScalarVariable, VarType};
use crate::system::resolve;
use crate::system::{SystemStructure, Value};
use anyhow::{Context, Result, anyhow, bail};
use exchange::{BusRef, Exchange, Stage};
use lanes::Lanes;
use member::Member;
use slave::Integration;

/// The size of a step from `now` to `to` within the communication step `(t, h, end)`: one that
/// spans it whole keeps its `h` exactly (as the grid computed it).
fn piece(now: f64, to: f64, (t, h, end): (f64, f64, f64)) -> f64 {
    if now == t && to == end { h } else { to - now }
}

/// Exchanges at one time before output clocks that keep ticking count as a cycle.
const MAX_CLOCK_ROUNDS: usize = 100;

/// How a recorded column is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    Real,
    /// Integer and Enumeration: whole numbers.
    Integer,
    /// 0 or 1.
    Boolean,
    /// Quoted text (RFC 4180 where needed).
    String,
    /// FMI 3.0 Int64 and UInt64: whole numbers beyond f64's exact 2^53, written digit for digit
    /// (as text; a [`Table`](crate::observer::Table) holds the nearest f64).
    Integer64,
}

impl ColumnKind {
    fn of(v: &ScalarVariable) -> ColumnKind {
        match v.var_type {
            VarType::Real => ColumnKind::Real,
            VarType::Integer if matches!(v.fmi3_type, Some(Fmi3Type::Int64 | Fmi3Type::UInt64)) => {
                ColumnKind::Integer64
            }
            VarType::Integer | VarType::Enumeration => ColumnKind::Integer,
            VarType::Boolean => ColumnKind::Boolean,
            VarType::String => ColumnKind::String,
        }
    }

    /// Written from text.
    pub fn is_text(self) -> bool {
        matches!(self, ColumnKind::String | ColumnKind::Integer64)
    }
}

/// The sizes the system's parameter bindings give the structural parameters that size the arrays
/// of `component` (description `md`), where they differ from those it was read at
/// (`ModelDescription::parse_sized` reads it at them; `cosim inspect` shows a system so).
pub fn system_array_sizes(
    system: &SystemStructure,
    component: &str,
    md: &crate::system::model_description::ModelDescription,
) -> Result<std::collections::HashMap<String, u64>> {
    wiring::resized_by(system, &[], component, md)
}

/// The stages in stepping order and which of them are algebraic loops: Gauss-Seidel from the
/// direct feedthrough of the connections, Jacobi one stage per member and no loops.
fn stage_order(
    members: &[Member],
    connections: &[crate::system::Connection],
    scheme: Scheme,
) -> (Vec<Vec<usize>>, Vec<bool>) {
    if scheme == Scheme::Jacobi {
        return (
            (0..members.len()).map(|i| vec![i]).collect(),
            vec![false; members.len()],
        );
    }
    let names: Vec<String> = members.iter().map(|m| m.name.clone()).collect();
    let mds: Vec<&_> = members.iter().map(|m| &m.md).collect();
    let dependencies = resolve::feedthrough_dependencies(&names, &mds, connections);
    let stages = algorithm::stages(members.len(), &dependencies);
    let loops = stages
        .iter()
        .map(|s| algorithm::is_loop(s, &dependencies))
        .collect();
    (stages, loops)
}

/// An observer gets every communication point, t_0 included.
pub trait Observer {
    /// Numbers of every column (a String column's number is NaN).
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()>;

    /// A row with String columns: `texts` holds the text of each String column, in column order.
    fn record_with_text(&mut self, time: f64, values: &[f64], _texts: &[String]) -> Result<()> {
        self.record(time, values)
    }

    /// Everything recorded is stored (written, flushed); called before the run's clock stops.
    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}

/// The communication grid (its own crate, so that the pure-math loop and the test importers use
/// the same points as the engine).
pub use step_grid::Grid;

/// A system loaded and wired, ready to run (repeatedly: `reset`, then `run` again).
pub struct Execution {
    members: Vec<Member>,
    /// The thread each member's calls run on.
    lanes: Lanes,
    /// Start values from the system, per member: (variable index, value).
    system_starts: Vec<Vec<(usize, Value)>>,
    /// The inputs connections end at, as (member, value reference).
    connected_inputs: Vec<(usize, u32)>,
    stages: Vec<Vec<usize>>,
    loops: Vec<bool>,
    /// The members some connection feeds and for which new inputs are an event, and the ones
    /// with clocks (whose ticks happen at exchange points).
    receiving: Vec<usize>,
    /// The members with clocks: their ticks between communication points are exchange points.
    clocked: Vec<usize>,
    /// Output clocks that trigger other members' input clocks, and the members they are of
    /// (stepped first: a tick inside a step ends the step there for everyone).
    clock_links: Vec<wiring::ClockLink>,
    clock_sources: Vec<usize>,
    /// Co-Simulation members that cannot take a step of another size (named for the refusal).
    fixed_step: Vec<String>,
    exchange: Exchange,
    /// Bus positions of the recorded variables.
    recorded: Vec<BusRef>,
    columns: Vec<String>,
    kinds: Vec<ColumnKind>,
    row: Vec<f64>,
    texts: Vec<String>,
    strict: bool,
    tolerances: Tolerances,
    solvers: Solvers,
    /// The system's algorithm, the run's choice over it, ECCO's settings and rollback, and the
    /// power bonds ECCO reads.
    system_algorithm: Option<algorithm::Algorithm>,
    algorithm: Option<algorithm::AlgorithmKind>,
    ecco: algorithm::ecco::EccoSettings,
    rollback: bool,
    bonds: Vec<ecco_run::Bond>,
    /// The scheme the run steps in (an OSP configuration's is Jacobi).
    scheme: Scheme,
    /// What the last ECCO run did.
    last_ecco: Option<EccoReport>,
    /// Where an FMU ended the last run early.
    pub terminated: Option<f64>,
    pub start_time: f64,
}

impl Execution {
    /// Load every FMU of `system`, resolve its connections and start values, and work out the
    /// step order and the value exchange.
    pub fn new(system: &SystemStructure, options: &Options) -> Result<Execution> {
        let (members, lanes) = wiring::load_members(system, options)?;
        // Until the execution owns them, a failure frees each instance on its lane.
        let mut placed = lanes::Placed::new(members, lanes);
        let (members, placed_lanes) = (&mut placed.members, &placed.lanes);
        let mds: Vec<&_> = members.iter().map(|m| &m.md).collect();
        let resolved = resolve::resolve(system, &mds)?;
        let system_starts = wiring::system_starts(&resolved, members)?;
        let links = wiring::links(&resolved, members)?;
        let clock_links = wiring::clock_links(&resolved, members)?;
        let mut clock_sources: Vec<usize> = clock_links.iter().map(|l| l.src).collect();
        clock_sources.sort_unstable();
        clock_sources.dedup();
        // Those that cannot try a step first step for real first (stable: index order within).
        clock_sources.sort_by_key(|&i| members[i].slave.can_probe());
        // An OSP configuration runs as libcosim runs it: Jacobi.
        let scheme = if system.algorithm.is_some() {
            Scheme::Jacobi
        } else {
            options.scheme
        };
        let bonds = ecco_run::resolve_bonds(&system.power_bonds, members)?;
        let (stage_lists, loops) = stage_order(members, &resolved.connections, scheme);
        // Recorded variables take the read slots after the connected outputs'.
        let wanted = wiring::recorded_variables(options.record.as_deref(), members)?;
        let mut columns = Vec::new();
        let mut kinds = Vec::new();
        let mut recorded_slots = Vec::new();
        for (ci, vi) in wanted {
            let v = &members[ci].md.variables[vi];
            kinds.push(ColumnKind::of(v));
            columns.push(format!("{}.{}", members[ci].name, v.name));
            recorded_slots.push((ci, members[ci].read_slot(vi)));
        }
        let stages: Vec<Stage> = stage_lists
            .iter()
            .zip(&loops)
            .map(|(s, &is_loop)| {
                if is_loop {
                    Stage::Loop(s.clone())
                } else {
                    Stage::Single(s[0])
                }
            })
            .collect();
        let exchange = Exchange::new(
            members,
            &links,
            &stages,
            scheme == Scheme::Jacobi,
            options.loops,
            placed_lanes.as_ref().expect("placed until `into_parts`"),
        );
        let recorded: Vec<BusRef> = recorded_slots
            .into_iter()
            .map(|(ci, (ty, slot))| exchange.position(ci, ty, slot))
            .collect();
        let texts = vec![String::new(); kinds.iter().filter(|k| k.is_text()).count()];
        let (members, lanes) = placed.into_parts();
        let mut execution = Execution {
            receiving: (0..members.len())
                .filter(|&i| {
                    let fed = links.iter().any(|l| l.dst == i);
                    let slave = &members[i].slave;
                    (fed && slave.inputs_are_events()) || slave.has_clocks()
                })
                .collect(),
            clocked: (0..members.len())
                .filter(|&i| members[i].slave.has_clocks())
                .collect(),
            clock_links,
            clock_sources,
            fixed_step: members
                .iter()
                .filter(|m| !m.md.capabilities.can_handle_variable_step)
                .map(|m| format!("{} ({})", m.name, m.md.model_identifier))
                .collect(),
            members,
            lanes,
            tolerances: options.tolerances,
            solvers: with_system_solvers(&options.solvers, system),
            connected_inputs: links.iter().map(|l| (l.dst, l.vr)).collect(),
            system_starts,
            stages: stage_lists,
            loops,
            exchange,
            row: vec![0.0; recorded.len()],
            recorded,
            columns,
            kinds,
            texts,
            strict: options.strict,
            system_algorithm: system.algorithm,
            algorithm: options.algorithm,
            ecco: options.ecco,
            rollback: options.rollback,
            bonds,
            scheme,
            last_ecco: None,
            terminated: None,
            start_time: system.start_time,
        };
        execution.set_overrides(&options.overrides)?;
        Ok(execution)
    }

    /// `time,<instance>.<variable>,...` without the time.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// How each column of [`columns`](Self::columns) is written (its FMI type).
    pub fn column_kinds(&self) -> &[ColumnKind] {
        &self.kinds
    }

    /// The stages in order, a loop as `{a, b}`.
    pub fn order(&self) -> Vec<String> {
        self.stages
            .iter()
            .zip(&self.loops)
            .map(|(s, &is_loop)| {
                let names: Vec<&str> = s.iter().map(|&i| self.members[i].name.as_str()).collect();
                if is_loop {
                    format!("{{{}}}", names.join(", "))
                } else {
                    names.join(", ")
                }
            })
            .collect()
    }

    /// The scheme the FMUs are stepped in.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// What the last run's ECCO did (`None` where it ran at a fixed step).
    pub fn ecco_report(&self) -> Option<EccoReport> {
        self.last_ecco
    }

    /// The algebraic loops' iteration counts so far.
    pub fn loop_stats(&self) -> LoopStats {
        self.exchange.stats()
    }

    /// Whether the step order holds an algebraic loop (solved by fixed-point iteration).
    pub fn has_loops(&self) -> bool {
        self.loops.iter().any(|l| *l)
    }

    /// Exchange values at one communication point in the scheme's order.
    #[inline(always)]
    fn exchange(&mut self, time: f64) -> Result<()> {
        self.exchange.run(&mut self.members, &self.lanes, time)
    }

    /// Check the grid against the FMUs' capabilities.
    pub fn grid(&self, stop: f64, h: f64) -> Result<Grid> {
        let grid = Grid::new(self.start_time, stop, h).map_err(anyhow::Error::msg)?;
        if grid.shortened
            && let Some(s) = self
                .members
                .iter()
                .find(|s| !s.md.capabilities.can_handle_variable_step)
        {
            bail!(
                "{stop} - {} is not a whole number of steps of {h}, so the last step would be shorter, but {} ({}) says canHandleVariableCommunicationStepSize=\"false\"; choose a step that divides the interval",
                self.start_time,
                s.name,
                s.md.model_identifier
            );
        }
        Ok(grid)
    }

    /// Instantiated -> setup experiment -> start values -> initialization mode with the connected
    /// values exchanged (loops iterated) -> exit; then every start value is read back.
    pub fn initialize(&mut self, stop: f64) -> Result<()> {
        let t0 = self.start_time;
        self.terminated = None;
        self.exchange.reseed();
        let (tolerances, solvers) = (&self.tolerances, &self.solvers);
        self.lanes.each(&mut self.members, |m| {
            let (tolerance, _) = tolerances.for_fmu(&m.md);
            m.slave.setup(tolerance, t0, stop)?;
            m.apply_start_values(t0)?;
            m.slave.enter_initialization(t0)
        })?;
        self.exchange.run(&mut self.members, &self.lanes, t0)?;
        self.lanes.each(&mut self.members, |m| {
            let (tolerance, _) = tolerances.for_fmu(&m.md);
            let integration = Integration {
                tolerance,
                atol: tolerances.atol,
                method: solvers.for_instance(&m.name),
            };
            m.slave.exit_initialization(t0, &integration)
        })?;
        let not_held = std::sync::Mutex::new(Vec::new());
        self.lanes.each(&mut self.members, |m| {
            let found = m.start_values_not_held(t0)?;
            let mut all = not_held.lock().unwrap_or_else(|p| p.into_inner());
            all.extend(found.into_iter().map(|d| (m.name.clone(), d)));
            Ok(())
        })?;
        let mut not_held = not_held.into_inner().unwrap_or_else(|p| p.into_inner());
        // In the members' order, whatever lane found them first.
        not_held.sort_by_key(|(name, _)| self.members.iter().position(|m| m.name == *name));
        for (_, d) in not_held {
            let text = format!("start value not held: {d} (the FMU ignored or changed it)");
            if self.strict {
                bail!("{text} (--strict)");
            }
            log::warn!("{text}");
        }
        Ok(())
    }

    /// Replace the command-line start values (the system's stay) for the next `initialize`.
    pub fn set_overrides(&mut self, overrides: &[Override]) -> Result<()> {
        let mut starts = self.system_starts.clone();
        for o in overrides {
            let what = format!("start value {}.{}", o.instance, o.variable);
            let (ci, var) = wiring::split_name(&self.members, &o.instance, &o.variable)
                .context(what.clone())?;
            let s = &self.members[ci];
            let vi = s.variable(&var).context(what.clone())?;
            let v = &s.md.variables[vi];
            resolve::check_settable(v).map_err(|e| anyhow!("{what}: `{}.{}`: {e}", s.name, var))?;
            let value = resolve::parse_text(&s.md, v, &o.value)
                .with_context(|| format!("{what}: {} is {}", var, v.var_type.name()))?;
            starts[ci].retain(|(i, _)| *i != vi);
            starts[ci].push((vi, value));
        }
        let described: Vec<(&str, &_)> = self
            .members
            .iter()
            .map(|m| (m.name.as_str(), &m.md))
            .collect();
        wiring::check_starts(&described, &starts, &self.connected_inputs)?;
        for (s, values) in self.members.iter_mut().zip(starts) {
            s.set_start_values(values);
        }
        Ok(())
    }

    /// Every FMU back to its start values, ready for `initialize` (sweeps reuse loaded FMUs).
    pub fn reset(&mut self) -> Result<()> {
        self.lanes.each(&mut self.members, |m| m.slave.reset())
    }

    /// Every member from `time` to `time + h`, lanes at once.
    #[inline]
    fn step(&mut self, time: f64, h: f64) -> Result<()> {
        self.lanes
            .each(&mut self.members, |m| m.slave.step(time, h))
    }

    fn record(&mut self, time: f64, observer: &mut dyn Observer) -> Result<()> {
        let bus = &self.exchange.bus;
        for (slot, &r) in self.row.iter_mut().zip(self.recorded.iter()) {
            *slot = bus.number(r);
        }
        if self.texts.is_empty() {
            return observer.record(time, &self.row);
        }
        let mut t = 0;
        for (&r, &k) in self.recorded.iter().zip(&self.kinds) {
            match k {
                ColumnKind::String => self.texts[t].clone_from(&bus.string[r.index]),
                ColumnKind::Integer64 => {
                    use std::fmt::Write;
                    self.texts[t].clear();
                    let _ = write!(self.texts[t], "{}", bus.integer[r.index]);
                }
                _ => continue,
            }
            t += 1;
        }
        observer.record_with_text(time, &self.row, &self.texts)
    }

    /// Number of communication steps from the start time to `stop`.
    pub fn steps(&self, stop: f64, h: f64) -> Result<usize> {
        Ok(self.grid(stop, h)?.steps)
    }

    /// One communication point t_k = t0 + k h on an unbounded grid: exchange, record (if
    /// observed), then step to t_{k+1} unless `last` (the benchmarks' endless run).
    pub fn communication_point(
        &mut self,
        k: usize,
        h: f64,
        observer: Option<&mut dyn Observer>,
        last: bool,
    ) -> Result<()> {
        let t = self.start_time + k as f64 * h;
        self.point(t, if last { None } else { Some(h) }, observer)
    }

    #[inline]
    fn point(
        &mut self,
        t: f64,
        step: Option<f64>,
        observer: Option<&mut dyn Observer>,
    ) -> Result<()> {
        self.exchange_point(t)?;
        if let Some(o) = observer {
            self.record(t, o)?;
        }
        if let Some(h) = step {
            if self.clocked.is_empty() {
                self.step(t, h)?;
            } else {
                self.step_through_ticks(t, h)?;
            }
        }
        Ok(())
    }

    /// The values exchanged at `t`; new inputs are an event for FMUs that have events (Model
    /// Exchange), and where a clock ticks at `t` it is activated there. Where an output clock
    /// ticks in the exchange, it is repeated at `t` (superdense time): the input clocks the tick
    /// feeds are triggered in the next round, and the values it clocks are exchanged (and
    /// recorded) as they are after it; until no output clock ticks anew.
    #[inline(always)]
    fn exchange_point(&mut self, t: f64) -> Result<()> {
        if self.clocked.is_empty() {
            return self.exchange_round(t);
        }
        for _ in 0..MAX_CLOCK_ROUNDS {
            self.trigger_linked_clocks(t)?;
            // Only the ticks of this round's events count.
            for &i in &self.clocked {
                if let Some(c) = self.members[i].slave.clocks_mut() {
                    c.take_outputs_changed();
                }
            }
            self.exchange_round(t)?;
            let mut again = false;
            for &i in &self.clocked {
                let slave = &mut self.members[i].slave;
                again |= slave.stopped_at().is_some();
                again |= slave.clocks_mut().is_some_and(|c| c.take_outputs_changed());
            }
            if !again {
                return Ok(());
            }
        }
        bail!(
            "at t = {t}, output clocks kept ticking through {MAX_CLOCK_ROUNDS} exchanges in a row (a cycle of clock connections?)"
        )
    }

    #[inline(always)]
    fn exchange_round(&mut self, t: f64) -> Result<()> {
        if !self.receiving.is_empty() {
            self.lanes
                .each_of(&mut self.members, &self.receiving, |m| {
                    m.slave.before_inputs(t)
                })?;
        }
        self.exchange(t)?;
        if !self.receiving.is_empty() {
            self.lanes
                .each_of(&mut self.members, &self.receiving, |m| {
                    m.slave.after_inputs(t)
                })?;
        }
        Ok(())
    }

    /// The input clocks fed by the output clocks that ticked, triggered for the exchange at `t`.
    fn trigger_linked_clocks(&mut self, t: f64) -> Result<()> {
        let mut ticked = Vec::new();
        for &src in &self.clock_sources {
            ticked.clear();
            if let Some(c) = self.members[src].slave.clocks_mut() {
                c.take_output_ticks(&mut ticked);
            }
            for link in self.clock_links.iter().filter(|l| l.src == src) {
                if !ticked.contains(&link.src_clock) {
                    continue;
                }
                log::debug!("t = {t}: clock tick {}", link.label);
                let dst = &mut self.members[link.dst];
                if !dst
                    .slave
                    .clocks_mut()
                    .is_some_and(|c| c.trigger(link.dst_clock))
                {
                    bail!(
                        "internal: clock {} of {} is no triggered input clock",
                        link.dst_clock,
                        dst.name
                    );
                }
            }
        }
        Ok(())
    }

    /// Member `i` from `now` to `to` (see `piece`).
    fn step_member(&mut self, i: usize, now: f64, to: f64, step: (f64, f64, f64)) -> Result<()> {
        self.members[i].slave.step(now, piece(now, to, step))
    }

    /// From `t` to `t + h` with every clock tick in between an exchange point (not recorded): the
    /// input clocks' known ticks, and the ticks of output clocks that trigger other FMUs' input
    /// clocks, which end the step where they happen (their FMUs are stepped first).
    #[inline(never)]
    fn step_through_ticks(&mut self, t: f64, h: f64) -> Result<()> {
        let end = t + h;
        let (mut now, mut in_place) = (t, 0);
        loop {
            let tick = self
                .clocked
                .iter()
                .filter_map(|&i| self.members[i].slave.next_tick())
                .filter(|&tick| tick > now && !clocks::same_time(tick, now))
                .min_by(f64::total_cmp);
            let mut to = match tick {
                Some(tick) if tick < end && !clocks::same_time(tick, end) => tick,
                // The last piece ends at t + h as computed by the caller's grid.
                _ => end,
            };
            // With more than one clock source, those that can try a step say where theirs would
            // end early: the step ends at the first such event for all of them.
            if self.clock_sources.len() > 1 {
                for n in 0..self.clock_sources.len() {
                    let i = self.clock_sources[n];
                    if !self.members[i].slave.can_probe() {
                        continue;
                    }
                    let size = piece(now, to, (t, h, end));
                    if let Some(at) = self.members[i].slave.probe(now, size)?
                        && at < to
                    {
                        to = at;
                    }
                }
            }
            // Clock sources first: one whose linked output clock ticks stops there.
            let mut stopped_by: Option<usize> = None;
            for n in 0..self.clock_sources.len() {
                let i = self.clock_sources[n];
                // An earlier source ticked where the step began: the others wait there with it.
                if clocks::same_time(to, now) {
                    continue;
                }
                self.step_member(i, now, to, (t, h, end))?;
                if let Some(at) = self.members[i].slave.stopped_at()
                    && at < to
                    && !clocks::same_time(at, to)
                {
                    if n > 0 {
                        let ahead: Vec<&str> = self.clock_sources[..n]
                            .iter()
                            .map(|&j| self.members[j].name.as_str())
                            .collect();
                        bail!(
                            "an output clock of {} ticked at t = {at}, inside a step that {} had already taken to t = {to}; cosim cannot step an FMU back: use a communication step no longer than the time between their clocks' ticks, or FMUs that can get and set their state (canGetAndSetFMUState), which cosim tries a step with first",
                            self.members[i].name,
                            ahead.join(", ")
                        );
                    }
                    to = at;
                    stopped_by = Some(i);
                }
            }
            if to != end && !self.fixed_step.is_empty() {
                let what = match stopped_by {
                    Some(i) => format!("an output clock of {} ticks", self.members[i].name),
                    None => "a clock ticks".to_string(),
                };
                bail!(
                    "{what} at t = {to}, between the communication points {t} and {end}, and {} cannot handle variable communication step sizes: use a communication step that the clock intervals are multiples of",
                    self.fixed_step.join(", ")
                );
            }
            // An output clock ticking where the step began: another exchange there, no step.
            in_place = if clocks::same_time(to, now) {
                in_place + 1
            } else {
                0
            };
            if in_place > MAX_CLOCK_ROUNDS {
                bail!(
                    "at t = {now}, output clocks kept ticking at the start of every step ({MAX_CLOCK_ROUNDS} times in a row)"
                );
            }
            if in_place == 0 {
                for i in 0..self.members.len() {
                    if !self.clock_sources.contains(&i) {
                        self.step_member(i, now, to, (t, h, end))?;
                    }
                }
            }
            if to == end {
                return Ok(());
            }
            self.exchange_point(to)?;
            now = to;
        }
    }

    /// Per instance: the relative tolerance given to `fmi2SetupExperiment` (and the solver), and
    /// where it came from.
    pub fn tolerance_report(&self) -> Vec<(String, Option<f64>, Origin)> {
        self.members
            .iter()
            .map(|s| {
                let (t, origin) = self.tolerances.for_fmu(&s.md);
                (s.name.clone(), t, origin)
            })
            .collect()
    }

    /// Per Model Exchange instance: (name, what its solver took, event iterations).
    pub fn solver_report(&self) -> Vec<(String, crate::solver::Report, u64)> {
        self.members
            .iter()
            .filter_map(|m| {
                let (stats, events) = m.slave.solver_report()?;
                Some((m.name.clone(), stats, events))
            })
            .collect()
    }

    /// `fmi2Terminate` on every FMU at `time` (`run` does it after the last point).
    pub fn terminate(&mut self, time: f64) -> Result<()> {
        self.lanes
            .each(&mut self.members, |m| m.slave.terminate(time))
    }

    /// The threads the FMUs step on (see `Options::threads`).
    pub fn threads(&self) -> usize {
        self.lanes.threads()
    }

    /// Initialize, then step to `stop`, recording every communication point (if observed); the
    /// last point is `stop` exactly. Returns the wall time of the stepping loop alone.
    pub fn run(
        &mut self,
        stop: f64,
        h: f64,
        observer: Option<&mut dyn Observer>,
        progress: &dyn Fn(usize, usize),
    ) -> Result<std::time::Duration> {
        let result = self.run_to(stop, h, observer, progress);
        if let Err(e) = &result
            && let Some(fault) = e.downcast_ref::<isolated::WorkerFault>()
        {
            // An isolated FMU's worker ended: the others end as in a normal end.
            let t = fault.time.unwrap_or(self.start_time);
            let _ = self.lanes.each(&mut self.members, |m| {
                if let Err(other) = m.slave.terminate(t) {
                    log::warn!("after the fault: {other:#}");
                }
                Ok(())
            });
        }
        result
    }

    fn run_to(
        &mut self,
        stop: f64,
        h: f64,
        mut observer: Option<&mut dyn Observer>,
        progress: &dyn Fn(usize, usize),
    ) -> Result<std::time::Duration> {
        let mut stepping = self.begin(stop, h)?;
        let started = std::time::Instant::now();
        loop {
            let this_point: Option<&mut dyn Observer> = match observer {
                Some(ref mut o) => Some(&mut **o),
                None => None,
            };
            let k = stepping.points();
            if !self.advance(&mut stepping, this_point)? {
                break;
            }
            if k % 1024 == 0 {
                progress(k, stepping.steps());
            }
        }
        // The clock stops when the rows are stored, before the FMUs terminate.
        if let Some(o) = observer.as_mut() {
            o.finish()?;
        }
        let elapsed = started.elapsed();
        progress(stepping.steps(), stepping.steps());
        self.last_ecco = stepping
            .ecco()
            .map(|run| run.report(stepping.points().saturating_sub(1)));
        self.end(&stepping, None)?;
        Ok(elapsed)
    }
}

impl Drop for Execution {
    /// Each instance is freed on the thread that made it.
    fn drop(&mut self) {
        self.lanes.free(std::mem::take(&mut self.members));
    }
}

/// The command line's solvers with the system's own (its components' annotations) between the
/// run's default and the command line's per-instance choices, which win.
fn with_system_solvers(given: &Solvers, system: &SystemStructure) -> Solvers {
    let from_system = system.components.iter().filter_map(|c| {
        let method = c.solver.as_deref()?.parse().ok()?;
        Some((c.name.clone(), method))
    });
    Solvers {
        default: given.default,
        per_instance: from_system
            .chain(given.per_instance.iter().cloned())
            .collect(),
    }
}

#[cfg(test)]
mod tests;
