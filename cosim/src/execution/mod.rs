//! Loading FMUs and running the coupled system: initialization in the order every exporter
//! survives, communication points from the step count ending exactly at the stop time,
//! preallocated value buffers, one get/set call per FMU, type and direction per step.

mod continuous;
mod exchange;
mod slave;
mod tolerance;

pub use exchange::{LoopSettings, LoopStats};
pub use slave::Choice;
pub use tolerance::{DEFAULT_ME_RTOL, Origin, Tolerances};

use crate::algorithm::{self, Scheme};
use crate::system::model_description::Interface;
use crate::system::model_description::{Causality, VarType};
use crate::system::resolve;
use crate::system::{SystemStructure, Transform, Value};
use anyhow::{Context, Result, anyhow, bail};
use continuous::Continuous;
use exchange::{BusRef, Exchange, Link, Stage};
use slave::{Slave, check, find_instance};

/// A start value override `instance.variable=value` (the instance may be `subsystem.instance`).
#[derive(Debug, Clone)]
pub struct Override {
    pub instance: String,
    pub variable: String,
    pub value: String,
}

impl std::str::FromStr for Override {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}`: expected INSTANCE.VARIABLE=VALUE"))?;
        let (instance, variable) = name
            .split_once('.')
            .ok_or_else(|| format!("`{s}`: expected INSTANCE.VARIABLE=VALUE"))?;
        Ok(Override {
            instance: instance.trim().into(),
            variable: variable.trim().into(),
            value: value.trim().into(),
        })
    }
}

#[derive(Debug, Clone)]
pub struct Options {
    pub scheme: Scheme,
    pub overrides: Vec<Override>,
    /// Variables to record as (instance, variable); `None`: every output.
    pub record: Option<Vec<(String, String)>>,
    /// Ask the FMUs for their info messages too.
    pub fmu_logging: bool,
    /// Start values the FMU does not hold after initialization are errors instead of warnings.
    pub strict: bool,
    pub loops: LoopSettings,
    /// `--interface INSTANCE=cs|me|any`: overrides the system's `implementation` per instance.
    pub interfaces: Vec<(String, Choice)>,
    pub tolerances: Tolerances,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            scheme: Scheme::GaussSeidel,
            overrides: Vec::new(),
            record: None,
            fmu_logging: false,
            strict: false,
            loops: LoopSettings::default(),
            interfaces: Vec::new(),
            tolerances: Tolerances::default(),
        }
    }
}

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

/// The communication grid (in sphere-math, so that its pure-math loop and test importers use the
/// same points as the master).
pub use step_grid::Grid;

/// An FMU ended the simulation (fmi2Discard, then fmi2Terminated): the run stops there, cleanly.
#[derive(Debug)]
pub struct Terminated {
    pub instance: String,
    pub time: f64,
}

impl std::fmt::Display for Terminated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} asked to terminate the simulation at t = {} (fmi2Discard, then fmi2Terminated)",
            self.instance, self.time
        )
    }
}

impl std::error::Error for Terminated {}

pub struct Execution {
    slaves: Vec<Slave>,
    /// Start values from the system, per slave: (variable index, value).
    system_starts: Vec<Vec<(usize, Value)>>,
    stages: Vec<Vec<usize>>,
    loops: Vec<bool>,
    exchange: Exchange,
    /// Bus positions of the recorded variables.
    recorded: Vec<BusRef>,
    columns: Vec<String>,
    kinds: Vec<ColumnKind>,
    row: Vec<f64>,
    texts: Vec<String>,
    strict: bool,
    tolerances: Tolerances,
    /// Where an FMU ended the last run early.
    pub terminated: Option<f64>,
    pub start_time: f64,
}

/// `name` split into an instance of `slaves` and the rest (instances may contain dots).
fn split_name(slaves: &[Slave], instance: &str, variable: &str) -> Result<(usize, String)> {
    let full = format!("{instance}.{variable}");
    slaves
        .iter()
        .enumerate()
        .filter(|(_, s)| full.starts_with(&format!("{}.", s.name)))
        .max_by_key(|(_, s)| s.name.len())
        .map(|(i, s)| (i, full[s.name.len() + 1..].to_string()))
        .ok_or_else(|| find_instance(instance, slaves).unwrap_err())
}

/// The FMI 2.0 rules an FMU's model description breaks, each as a warning naming the instance,
/// the FMU, the variable and the rule; `--strict` makes the first an error.
fn report_violations(
    instance: &str,
    fmu: &std::path::Path,
    md: &crate::system::model_description::ModelDescription,
    strict: bool,
) -> Result<()> {
    for v in &md.violations {
        let text = format!("{instance} ({}): {v}", fmu.display());
        if strict {
            bail!("{text} (--strict)");
        }
        log::warn!("{text}");
    }
    Ok(())
}

impl Execution {
    pub fn new(system: &SystemStructure, options: &Options) -> Result<Execution> {
        let mut slaves: Vec<Slave> = Vec::new();
        for c in &system.components {
            if slaves.iter().any(|s| s.name == c.name) {
                bail!("two components are named {}", c.name);
            }
            let from_system: Choice = c
                .implementation
                .parse()
                .map_err(|e| anyhow!("component {}: implementation: {e}", c.name))?;
            let choice = options
                .interfaces
                .iter()
                .rev()
                .find(|(n, _)| *n == c.name)
                .map_or(from_system, |(_, ch)| *ch);
            let slave = Slave::load(&c.name, &c.fmu, choice, options.fmu_logging)?;
            report_violations(&c.name, &c.fmu, &slave.md, options.strict)?;
            if let Some(other) = slaves.iter().find(|s| s.md.guid == slave.md.guid)
                && slave
                    .md
                    .capabilities
                    .can_be_instantiated_only_once_per_process
            {
                bail!(
                    "components {} and {} are both {} ({}), which says canBeInstantiatedOnlyOncePerProcess=\"true\": it cannot be instantiated twice in one process",
                    other.name,
                    c.name,
                    slave.md.model_identifier,
                    c.fmu.display()
                );
            }
            slaves.push(slave);
        }
        let mds: Vec<&_> = slaves.iter().map(|s| &s.md).collect();
        let resolved = resolve::resolve(system, &mds)?;
        let mut system_starts = vec![Vec::new(); slaves.len()];
        for s in &resolved.starts {
            let ci = find_instance(&s.component, &slaves)?;
            let vi = slaves[ci].variable(&s.variable)?;
            system_starts[ci].push((vi, s.value.clone()));
        }
        // Connections.
        let mut links: Vec<Link> = Vec::new();
        for k in &resolved.connections {
            let label = k.label();
            let src =
                find_instance(&k.from.0, &slaves).with_context(|| format!("connection {label}"))?;
            let dst =
                find_instance(&k.to.0, &slaves).with_context(|| format!("connection {label}"))?;
            let sv = slaves[src]
                .variable(&k.from.1)
                .with_context(|| format!("connection {label}"))?;
            let dv = slaves[dst]
                .variable(&k.to.1)
                .with_context(|| format!("connection {label}"))?;
            let (a, b) = (&slaves[src].md.variables[sv], &slaves[dst].md.variables[dv]);
            if b.causality != Causality::Input {
                bail!(
                    "connection {label}: {}.{} is {}, a connection must end at an input",
                    k.to.0,
                    k.to.1,
                    b.causality.name()
                );
            }
            let (to_type, vr) = (b.var_type, b.value_reference);
            if links
                .iter()
                .any(|l| l.dst == dst && l.vr == vr && l.to_type == to_type)
            {
                bail!(
                    "connection {label}: {}.{} already has a source",
                    k.to.0,
                    k.to.1
                );
            }
            let transform = match &k.transform {
                // Item names become numbers once, from both FMUs' enumeration types.
                Transform::EnumerationMap(m) => {
                    let md_a = &slaves[src].md;
                    let md_b = &slaves[dst].md;
                    let mut pairs = Vec::new();
                    for (x, y) in m {
                        let vx = resolve::coerce(md_a, a, &Value::Enumeration(x.clone()))
                            .with_context(|| format!("connection {label}: mapping source {x}"))?;
                        let vy = resolve::coerce(md_b, b, &Value::Enumeration(y.clone()))
                            .with_context(|| format!("connection {label}: mapping target {y}"))?;
                        if let (Value::Integer(vx), Value::Integer(vy)) = (vx, vy) {
                            pairs.push((vx, vy));
                        }
                    }
                    Transform::IntegerMap(pairs)
                }
                other => other.clone(),
            };
            // Connected outputs take the first read slots, recorded variables the next.
            let (ty, slot) = slaves[src].read_slot(sv);
            links.push(Link {
                src,
                from: BusRef { ty, index: slot },
                dst,
                vr,
                to_type,
                transform,
                unit: k.unit_conversion,
                label,
            });
        }
        let names: Vec<String> = slaves.iter().map(|s| s.name.clone()).collect();
        let mds: Vec<&_> = slaves.iter().map(|s| &s.md).collect();
        let dependencies = resolve::feedthrough_dependencies(&names, &mds, &resolved.connections);
        let stage_lists: Vec<Vec<usize>> = match options.scheme {
            Scheme::GaussSeidel => algorithm::stages(slaves.len(), &dependencies),
            Scheme::Jacobi => (0..slaves.len()).map(|i| vec![i]).collect(),
        };
        let loops: Vec<bool> = stage_lists
            .iter()
            .map(|s| options.scheme == Scheme::GaussSeidel && algorithm::is_loop(s, &dependencies))
            .collect();
        let mut recorded_slots = Vec::new();
        let mut columns = Vec::new();
        let mut kinds = Vec::new();
        let wanted: Vec<(usize, usize)> = match &options.record {
            None => slaves
                .iter()
                .enumerate()
                .flat_map(|(ci, s)| {
                    s.md.variables
                        .iter()
                        .enumerate()
                        .filter(|(_, v)| v.causality == Causality::Output)
                        .map(move |(vi, _)| (ci, vi))
                })
                .collect(),
            Some(list) => list
                .iter()
                .map(|(instance, variable)| {
                    let (ci, var) = split_name(&slaves, instance, variable)
                        .with_context(|| format!("--record {instance}.{variable}"))?;
                    let vi = slaves[ci]
                        .variable(&var)
                        .with_context(|| format!("--record {instance}.{variable}"))?;
                    Ok((ci, vi))
                })
                .collect::<Result<Vec<_>>>()?,
        };
        for (ci, vi) in wanted {
            let v = &slaves[ci].md.variables[vi];
            kinds.push(match v.var_type {
                VarType::Real => ColumnKind::Real,
                VarType::Integer | VarType::Enumeration => ColumnKind::Integer,
                VarType::Boolean => ColumnKind::Boolean,
                VarType::String => ColumnKind::String,
            });
            columns.push(format!("{}.{}", slaves[ci].name, v.name));
            recorded_slots.push((ci, slaves[ci].read_slot(vi)));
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
            &slaves,
            &links,
            &stages,
            options.scheme == Scheme::Jacobi,
            options.loops,
        );
        let recorded: Vec<BusRef> = recorded_slots
            .into_iter()
            .map(|(ci, (ty, slot))| exchange.position(ci, ty, slot))
            .collect();
        let row = vec![0.0; recorded.len()];
        let texts = vec![String::new(); kinds.iter().filter(|k| **k == ColumnKind::String).count()];
        for l in &links {
            slaves[l.dst].receives_inputs = true;
        }
        if let Some((name, _)) = options
            .interfaces
            .iter()
            .find(|(n, _)| !slaves.iter().any(|s| s.name == *n))
        {
            find_instance(name, &slaves).context("--interface")?;
        }
        let mut execution = Execution {
            slaves,
            tolerances: options.tolerances,
            system_starts,
            stages: stage_lists,
            loops,
            exchange,
            recorded,
            columns,
            kinds,
            row,
            texts,
            strict: options.strict,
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

    pub fn column_kinds(&self) -> &[ColumnKind] {
        &self.kinds
    }

    /// The stages in order, a loop as `{a, b}`.
    pub fn order(&self) -> Vec<String> {
        self.stages
            .iter()
            .zip(&self.loops)
            .map(|(s, &is_loop)| {
                let names: Vec<&str> = s.iter().map(|&i| self.slaves[i].name.as_str()).collect();
                if is_loop {
                    format!("{{{}}}", names.join(", "))
                } else {
                    names.join(", ")
                }
            })
            .collect()
    }

    pub fn loop_stats(&self) -> LoopStats {
        self.exchange.stats
    }

    pub fn has_loops(&self) -> bool {
        self.loops.iter().any(|l| *l)
    }

    /// Exchange values at one communication point in the scheme's order.
    fn exchange(&mut self, time: f64) -> Result<()> {
        self.exchange.run(&mut self.slaves, time)
    }

    /// Check the grid against the FMUs' capabilities.
    pub fn grid(&self, stop: f64, h: f64) -> Result<Grid> {
        let grid = Grid::new(self.start_time, stop, h).map_err(anyhow::Error::msg)?;
        if grid.shortened
            && let Some(s) = self
                .slaves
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
        for s in &mut self.slaves {
            s.continuous = None;
            let (tolerance, _) = self.tolerances.for_fmu(&s.md);
            let r = s.instance.setup_experiment(tolerance, t0, stop);
            check(s, "fmi2SetupExperiment", t0, r)?;
            s.apply_start_values(t0)?;
            let r = s.instance.enter_initialization_mode();
            check(s, "fmi2EnterInitializationMode", t0, r)?;
        }
        self.exchange(t0)?;
        for s in &mut self.slaves {
            let r = s.instance.exit_initialization_mode();
            check(s, "fmi2ExitInitializationMode", t0, r)?;
            if s.md.interface == Interface::ModelExchange {
                let rtol = self.tolerances.for_fmu(&s.md).0.unwrap_or(DEFAULT_ME_RTOL);
                s.continuous = Some(Continuous::start(s, t0, rtol, self.tolerances.atol)?);
            }
        }
        for s in &mut self.slaves {
            for d in s.start_values_not_held(t0)? {
                let text = format!("start value not held: {d} (the FMU ignored or changed it)");
                if self.strict {
                    bail!("{text} (--strict)");
                }
                log::warn!("{text}");
            }
        }
        Ok(())
    }

    /// Replace the command-line start values (the system's stay) for the next `initialize`.
    pub fn set_overrides(&mut self, overrides: &[Override]) -> Result<()> {
        let mut starts = self.system_starts.clone();
        for o in overrides {
            let what = format!("--set {}.{}", o.instance, o.variable);
            let (ci, var) =
                split_name(&self.slaves, &o.instance, &o.variable).context(what.clone())?;
            let s = &self.slaves[ci];
            let vi = s.variable(&var).context(what.clone())?;
            let v = &s.md.variables[vi];
            resolve::check_settable(v).map_err(|e| anyhow!("{what}: `{}.{}`: {e}", s.name, var))?;
            let value = resolve::parse_text(&s.md, v, &o.value)
                .with_context(|| format!("{what}: {} is {}", var, v.var_type.name()))?;
            starts[ci].retain(|(i, _)| *i != vi);
            starts[ci].push((vi, value));
        }
        for (s, values) in self.slaves.iter_mut().zip(starts) {
            s.set_start_values(values);
        }
        Ok(())
    }

    /// Every FMU back to its start values, ready for `initialize` (sweeps reuse loaded FMUs).
    pub fn reset(&mut self) -> Result<()> {
        for s in &mut self.slaves {
            let r = s.instance.reset();
            check(s, "fmi2Reset", 0.0, r)?;
            crate::logging::clear(&s.name);
        }
        Ok(())
    }

    #[inline]
    fn step(&mut self, time: f64, h: f64) -> Result<()> {
        for s in &mut self.slaves {
            if let Some(mut c) = s.continuous.take() {
                let result = c.advance(s, time, time + h);
                s.continuous = Some(c);
                result?;
                continue;
            }
            let r = s.instance.do_step(time, h);
            if r == crate::fmi2::Status::Discard
                && let Some((true, last)) = s.instance.terminated()
            {
                return Err(anyhow::Error::new(Terminated {
                    instance: s.name.clone(),
                    time: last.unwrap_or(time),
                }));
            }
            check(s, "fmi2DoStep", time, r)?;
        }
        Ok(())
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
            if k == ColumnKind::String {
                self.texts[t].clone_from(&bus.string[r.index]);
                t += 1;
            }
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
        self.around_inputs(t, Continuous::before_inputs)?;
        self.exchange(t)?;
        self.around_inputs(t, Continuous::after_inputs)?;
        if let Some(o) = observer {
            self.record(t, o)?;
        }
        if let Some(h) = step {
            self.step(t, h)?;
        }
        Ok(())
    }

    /// The Model Exchange slaves' event handling around the inputs set at a communication point.
    #[inline]
    fn around_inputs(
        &mut self,
        t: f64,
        f: fn(&mut Continuous, &mut Slave, f64) -> Result<()>,
    ) -> Result<()> {
        for s in &mut self.slaves {
            if let Some(mut c) = s.continuous.take() {
                let result = f(&mut c, s, t);
                s.continuous = Some(c);
                result?;
            }
        }
        Ok(())
    }

    /// Per instance: the relative tolerance given to `fmi2SetupExperiment` (and the solver), and
    /// where it came from.
    pub fn tolerance_report(&self) -> Vec<(String, Option<f64>, Origin)> {
        self.slaves
            .iter()
            .map(|s| {
                let (t, origin) = self.tolerances.for_fmu(&s.md);
                (s.name.clone(), t, origin)
            })
            .collect()
    }

    /// Per Model Exchange instance: (name, solver steps accepted, rejected, right-hand side
    /// evaluations, events).
    pub fn solver_report(&self) -> Vec<(String, crate::solver::Stats, u64)> {
        self.slaves
            .iter()
            .filter_map(|s| {
                let c = s.continuous.as_ref()?;
                Some((s.name.clone(), c.solver_stats(), c.events))
            })
            .collect()
    }

    pub fn terminate(&mut self, time: f64) -> Result<()> {
        for s in &mut self.slaves {
            let r = s.instance.terminate();
            check(s, "fmi2Terminate", time, r)?;
        }
        Ok(())
    }

    /// Initialize, then step to `stop`, recording every communication point (if observed); the
    /// last point is `stop` exactly. Returns the wall time of the stepping loop alone.
    pub fn run(
        &mut self,
        stop: f64,
        h: f64,
        mut observer: Option<&mut dyn Observer>,
        progress: &dyn Fn(usize, usize),
    ) -> Result<std::time::Duration> {
        let grid = self.grid(stop, h)?;
        let n = grid.steps;
        self.initialize(stop)?;
        let started = std::time::Instant::now();
        for k in 0..=n {
            let this_point: Option<&mut dyn Observer> = match observer {
                Some(ref mut o) => Some(&mut **o),
                None => None,
            };
            let step = (k < n).then(|| grid.step(k));
            match self.point(grid.time(k), step, this_point) {
                Err(e) if e.downcast_ref::<Terminated>().is_some() => {
                    // The rows up to the last whole communication point stay.
                    log::warn!("{e}; the run ends at t = {}", grid.time(k));
                    self.terminated = Some(grid.time(k));
                    break;
                }
                other => other?,
            }
            if k % 1024 == 0 {
                progress(k, n);
            }
        }
        if let Some(observer) = observer {
            observer.finish()?;
        }
        let elapsed = started.elapsed();
        progress(n, n);
        self.terminate(self.terminated.unwrap_or(stop))?;
        Ok(elapsed)
    }
}

#[cfg(test)]
mod tests;
