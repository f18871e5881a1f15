//! Loading FMUs and running the coupled system: communication points from the step count,
//! preallocated value buffers, one get/set call per FMU and direction per step.

mod exchange;
mod slave;

use crate::algorithm::{self, Dependency, Scheme};
use crate::system::model_description::VarType;
use crate::system::{SystemStructure, Value};
use anyhow::{Context, Result, anyhow, bail};
use exchange::{Exchange, Link};
use fmi::fmi2::instance::{CoSimulation, Common};
use slave::{Slave, check, find_instance, resolve_start_values};

/// A start value override `instance.variable=value`.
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
    /// Variables to record as (instance, variable); `None`: every Real output.
    pub record: Option<Vec<(String, String)>>,
    /// Ask the FMUs for their info messages too.
    pub fmu_logging: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            scheme: Scheme::GaussSeidel,
            overrides: Vec::new(),
            record: None,
            fmu_logging: false,
        }
    }
}

pub struct Execution {
    slaves: Vec<Slave>,
    system_starts: Vec<(usize, String, Value)>,
    order: Vec<usize>,
    exchange: Exchange,
    /// Bus positions of the recorded variables.
    recorded: Vec<usize>,
    columns: Vec<String>,
    row: Vec<f64>,
    pub start_time: f64,
}

/// An observer gets every communication point, t_0 included.
pub trait Observer {
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()>;

    /// Everything recorded is stored (written, flushed); called before the run's clock stops.
    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}

impl Execution {
    pub fn new(system: &SystemStructure, options: &Options) -> Result<Execution> {
        let mut slaves = Vec::new();
        for c in &system.components {
            if slaves.iter().any(|s: &Slave| s.name == c.name) {
                bail!("two components are named {}", c.name);
            }
            slaves.push(Slave::load(&c.name, &c.fmu, options.fmu_logging)?);
        }
        let system_starts: Vec<(usize, String, Value)> = system
            .components
            .iter()
            .enumerate()
            .flat_map(|(ci, c)| c.parameters.iter().map(move |(n, v)| (ci, n.clone(), *v)))
            .collect();
        resolve_start_values(&mut slaves, &system_starts, &options.overrides)?;
        // Connections.
        let mut resolved = Vec::new();
        let mut dependencies = Vec::new();
        for k in &system.connections {
            let label = format!("{}.{} -> {}.{}", k.from.0, k.from.1, k.to.0, k.to.1);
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
            if a.var_type != b.var_type {
                bail!(
                    "connection {label}: type mismatch, {} is {} but {} is {}",
                    k.from.1,
                    a.var_type.name(),
                    k.to.1,
                    b.var_type.name()
                );
            }
            if a.var_type != VarType::Real {
                bail!(
                    "connection {label}: only Real connections are supported, this one is {}",
                    a.var_type.name()
                );
            }
            if a.causality != "output" {
                bail!(
                    "connection {label}: {}.{} is {}, a connection must start at an output",
                    k.from.0,
                    k.from.1,
                    a.causality
                );
            }
            if b.causality != "input" {
                bail!(
                    "connection {label}: {}.{} is {}, a connection must end at an input",
                    k.to.0,
                    k.to.1,
                    b.causality
                );
            }
            if resolved
                .iter()
                .any(|(_, _, d, dvr)| *d == dst && *dvr == b.value_reference)
            {
                bail!(
                    "connection {label}: {}.{} already has a source",
                    k.to.0,
                    k.to.1
                );
            }
            if slaves[dst].md.has_feedthrough_from(dv) {
                dependencies.push(Dependency {
                    from: src,
                    to: dst,
                    label: label.clone(),
                });
            }
            resolved.push((src, a.value_reference, dst, b.value_reference));
        }
        let order = match options.scheme {
            Scheme::GaussSeidel => {
                algorithm::order(slaves.len(), &dependencies).map_err(|e| anyhow!(e))?
            }
            Scheme::Jacobi => (0..slaves.len()).collect(),
        };
        let links: Vec<Link> = resolved
            .into_iter()
            .map(|(src, svr, dst, vr)| Link {
                src,
                slot: slaves[src].read_slot(svr),
                dst,
                vr,
            })
            .collect();
        // Recorded variables.
        let mut recorded = Vec::new();
        let mut columns = Vec::new();
        match &options.record {
            None => {
                for (ci, slave) in slaves.iter_mut().enumerate() {
                    let outputs: Vec<(u32, String)> = slave
                        .md
                        .variables
                        .iter()
                        .filter(|v| v.causality == "output" && v.var_type == VarType::Real)
                        .map(|v| (v.value_reference, v.name.clone()))
                        .collect();
                    for (vr, name) in outputs {
                        recorded.push((ci, slave.read_slot(vr)));
                        columns.push(format!("{}.{name}", slave.name));
                    }
                }
            }
            Some(list) => {
                for (instance, variable) in list {
                    let ci = find_instance(instance, &slaves)
                        .with_context(|| format!("--record {instance}.{variable}"))?;
                    let vi = slaves[ci].variable(variable)?;
                    let v = &slaves[ci].md.variables[vi];
                    if v.var_type != VarType::Real {
                        bail!(
                            "--record {instance}.{variable}: only Real variables can be recorded, it is {}",
                            v.var_type.name()
                        );
                    }
                    let vr = v.value_reference;
                    recorded.push((ci, slaves[ci].read_slot(vr)));
                    columns.push(format!("{instance}.{variable}"));
                }
            }
        }
        let exchange = Exchange::new(&slaves, &links, &order, options.scheme);
        let recorded: Vec<usize> = recorded
            .into_iter()
            .map(|(ci, slot)| exchange.index(ci, slot))
            .collect();
        let row = vec![0.0; recorded.len()];
        Ok(Execution {
            slaves,
            system_starts,
            order,
            exchange,
            recorded,
            columns,
            row,
            start_time: system.start_time,
        })
    }

    /// `time,<instance>.<variable>,...` without the time.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    pub fn order(&self) -> Vec<&str> {
        self.order
            .iter()
            .map(|&i| self.slaves[i].name.as_str())
            .collect()
    }

    /// Exchange values at one communication point in the scheme's order.
    fn exchange(&mut self, time: f64) -> Result<()> {
        self.exchange.run(&mut self.slaves, time)
    }

    /// Start values, setup, initialization mode with one exchange, exit.
    pub fn initialize(&mut self, stop: f64) -> Result<()> {
        let t0 = self.start_time;
        for s in &mut self.slaves {
            s.apply_start_values()?;
            let r = s.instance.setup_experiment(None, t0, Some(stop));
            check(s, "fmi2SetupExperiment", t0, r)?;
            let r = s.instance.enter_initialization_mode();
            check(s, "fmi2EnterInitializationMode", t0, r)?;
        }
        self.exchange(t0)?;
        for s in &mut self.slaves {
            let r = s.instance.exit_initialization_mode();
            check(s, "fmi2ExitInitializationMode", t0, r)?;
        }
        Ok(())
    }

    /// Replace the command-line start values (the system's stay) for the next `initialize`.
    pub fn set_overrides(&mut self, overrides: &[Override]) -> Result<()> {
        resolve_start_values(&mut self.slaves, &self.system_starts, overrides)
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

    fn step(&mut self, time: f64, h: f64) -> Result<()> {
        for s in &mut self.slaves {
            let r = s.instance.do_step(time, h, true);
            check(s, "fmi2DoStep", time, r)?;
        }
        Ok(())
    }

    fn record(&mut self, time: f64, observer: &mut dyn Observer) -> Result<()> {
        for (slot, &i) in self.row.iter_mut().zip(self.recorded.iter()) {
            *slot = self.exchange.value(i);
        }
        observer.record(time, &self.row)
    }

    /// Number of communication steps from the start time to `stop`.
    pub fn steps(&self, stop: f64, h: f64) -> Result<usize> {
        if !(h > 0.0 && h.is_finite()) {
            bail!("the step size must be positive, got {h}");
        }
        let span = stop - self.start_time;
        let n = (span / h).round();
        if n.is_nan() || n < 1.0 || ((n * h - span).abs() > 1e-9 * span.abs().max(1.0)) {
            bail!(
                "the stop time {stop} is not a whole number of steps of {h} after the start time {}",
                self.start_time
            );
        }
        Ok(n as usize)
    }

    /// One communication point t_k = t0 + k h: exchange, record (if observed), then step to t_{k+1}
    /// unless `last`.
    pub fn communication_point(
        &mut self,
        k: usize,
        h: f64,
        observer: Option<&mut dyn Observer>,
        last: bool,
    ) -> Result<()> {
        let t = self.start_time + k as f64 * h;
        self.exchange(t)?;
        if let Some(o) = observer {
            self.record(t, o)?;
        }
        if !last {
            self.step(t, h)?;
        }
        Ok(())
    }

    pub fn terminate(&mut self, time: f64) -> Result<()> {
        for s in &mut self.slaves {
            let r = s.instance.terminate();
            check(s, "fmi2Terminate", time, r)?;
        }
        Ok(())
    }

    /// Initialize, then step to `stop`, recording every communication point t_k = t0 + k h (if
    /// observed).
    /// Returns the wall time of the stepping loop alone.
    pub fn run(
        &mut self,
        stop: f64,
        h: f64,
        mut observer: Option<&mut dyn Observer>,
        progress: &dyn Fn(usize, usize),
    ) -> Result<std::time::Duration> {
        let n = self.steps(stop, h)?;
        self.initialize(stop)?;
        let started = std::time::Instant::now();
        for k in 0..=n {
            let this_point: Option<&mut dyn Observer> = match observer {
                Some(ref mut o) => Some(&mut **o),
                None => None,
            };
            self.communication_point(k, h, this_point, k == n)?;
            if k % 1024 == 0 {
                progress(k, n);
            }
        }
        if let Some(observer) = observer {
            observer.finish()?;
        }
        let elapsed = started.elapsed();
        progress(n, n);
        self.terminate(stop)?;
        Ok(elapsed)
    }
}
