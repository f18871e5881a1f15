//! Loading FMUs and running the coupled system: communication points from the step count,
//! preallocated value buffers, one get/set call per FMU and direction per step.

use crate::algorithm::{self, Dependency, Scheme};
use crate::system::model_description::{ModelDescription, VarType};
use crate::system::{SystemStructure, Value};
use anyhow::{Context, Result, anyhow, bail};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::FmiImport;

/// The FMI 2.0 CS functions the master calls: checked up front, since the `fmi` crate panics when
/// one is missing.
const REQUIRED_SYMBOLS: [&str; 12] = [
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2DoStep",
];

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

/// Inputs of one FMU set together, each fed from (component, read slot).
#[derive(Default)]
struct Inputs {
    vrs: Vec<u32>,
    values: Vec<f64>,
    sources: Vec<(usize, usize)>,
}

struct Slave {
    name: String,
    md: ModelDescription,
    instance: InstanceCS,
    _import: Fmi2Import,
    /// Real variables read each step (connected outputs and recorded variables).
    read_vrs: Vec<u32>,
    read_values: Vec<f64>,
    /// [set before the FMU's outputs are read (feedthrough), set after all are read].
    inputs: [Inputs; 2],
    start_values: Vec<(u32, VarType, Value)>,
}

pub struct Execution {
    slaves: Vec<Slave>,
    system_starts: Vec<(usize, String, Value)>,
    order: Vec<usize>,
    scheme: Scheme,
    recorded: Vec<(usize, usize)>,
    columns: Vec<String>,
    row: Vec<f64>,
    pub start_time: f64,
}

/// An observer gets every communication point, t_0 included.
pub trait Observer {
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()>;
}

fn failure(
    slave: &Slave,
    function: &str,
    time: f64,
    error: &dyn std::fmt::Display,
) -> anyhow::Error {
    let lines = crate::logging::recent(&slave.name);
    let log = if lines.is_empty() {
        " (the FMU logged nothing)".to_string()
    } else {
        format!("; the FMU logged:\n    {}", lines.join("\n    "))
    };
    anyhow!(
        "{} ({}): {function} at t = {time} failed: {error}{log}",
        slave.name,
        slave.md.model_identifier
    )
}

fn check(
    slave: &Slave,
    function: &str,
    time: f64,
    result: Result<Fmi2Res, Fmi2Error>,
) -> Result<()> {
    match result {
        Ok(Fmi2Res::OK) => Ok(()),
        Ok(Fmi2Res::Warning) => {
            log::warn!(target: &slave.name, "{function} at t = {time} returned fmi2Warning");
            Ok(())
        }
        Ok(Fmi2Res::Pending) => Err(failure(
            slave,
            function,
            time,
            &"fmi2Pending (asynchronous steps are not supported)",
        )),
        Err(e) => Err(failure(slave, function, time, &e)),
    }
}

fn check_symbols(library: &std::path::Path) -> Result<()> {
    // SAFETY: loading the FMU's library only to look its symbols up; it is loaded again by `fmi`.
    let lib = unsafe { libloading::Library::new(library) }
        .with_context(|| format!("cannot load {}", library.display()))?;
    let missing: Vec<&str> = REQUIRED_SYMBOLS
        .iter()
        .copied()
        .filter(|s| unsafe { lib.get::<*const ()>(s.as_bytes()) }.is_err())
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} does not export {}",
            library.display(),
            missing.join(", ")
        );
    }
    Ok(())
}

fn parse_start(value: &str, ty: VarType, what: &str) -> Result<Value> {
    Ok(match ty {
        VarType::Real => Value::Real(
            value
                .parse()
                .map_err(|_| anyhow!("{what}: `{value}` is not a number"))?,
        ),
        VarType::Integer | VarType::Enumeration => Value::Integer(
            value
                .parse()
                .map_err(|_| anyhow!("{what}: `{value}` is not an integer"))?,
        ),
        VarType::Boolean => Value::Boolean(match value {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => bail!("{what}: `{value}` is not a Boolean (true/false)"),
        }),
        VarType::String => bail!("{what}: String variables cannot be set"),
    })
}

impl Slave {
    fn load(name: &str, fmu: &std::path::Path, logging: bool) -> Result<Slave> {
        if !fmu.exists() {
            bail!(
                "component {name}: FMU file {} does not exist",
                fmu.display()
            );
        }
        let import: Fmi2Import = fmi::import::from_path(fmu)
            .map_err(|e| anyhow!("component {name}: cannot open {}: {e}", fmu.display()))?;
        let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
            .with_context(|| {
                format!(
                    "component {name}: {} has no modelDescription.xml",
                    fmu.display()
                )
            })?;
        let md = ModelDescription::parse(&xml)
            .with_context(|| format!("component {name} ({})", fmu.display()))?;
        let library = import.archive_path().join(
            import
                .shared_lib_path(&md.model_identifier)
                .map_err(|e| anyhow!("component {name}: {e}"))?,
        );
        if !library.exists() {
            bail!(
                "component {name}: {} has no binary for this platform ({})",
                fmu.display(),
                library.display()
            );
        }
        check_symbols(&library).with_context(|| format!("component {name}"))?;
        crate::logging::clear(name);
        let instance = import.instantiate_cs(name, false, logging).map_err(|e| {
            let lines = crate::logging::recent(name);
            anyhow!(
                "component {name} ({}): fmi2Instantiate failed: {e}; the FMU logged: {lines:?}",
                md.model_identifier
            )
        })?;
        Ok(Slave {
            name: name.to_string(),
            md,
            instance,
            _import: import,
            read_vrs: Vec::new(),
            read_values: Vec::new(),
            inputs: [Inputs::default(), Inputs::default()],
            start_values: Vec::new(),
        })
    }

    fn variable(&self, name: &str) -> Result<usize> {
        self.md.index_of(name).ok_or_else(|| {
            let mut known: Vec<&str> = self.md.variables.iter().map(|v| v.name.as_str()).collect();
            known.sort_unstable();
            anyhow!(
                "unknown variable `{}.{name}` ({} has: {})",
                self.name,
                self.md.model_identifier,
                known.join(", ")
            )
        })
    }

    fn read_slot(&mut self, vr: u32) -> usize {
        match self.read_vrs.iter().position(|v| *v == vr) {
            Some(i) => i,
            None => {
                self.read_vrs.push(vr);
                self.read_values.push(0.0);
                self.read_vrs.len() - 1
            }
        }
    }

    fn apply_start_values(&mut self) -> Result<()> {
        for i in 0..self.start_values.len() {
            let (vr, _, value) = self.start_values[i];
            let result = match value {
                Value::Real(v) => self.instance.set_real(&[vr], &[v]),
                Value::Integer(v) => self.instance.set_integer(&[vr], &[v]),
                Value::Boolean(v) => self.instance.set_boolean(&[vr], &[i32::from(v)]),
            };
            let name = self
                .md
                .variables
                .iter()
                .find(|x| x.value_reference == vr)
                .map_or("?", |x| x.name.as_str());
            check(
                self,
                &format!("setting start value {name} = {value}"),
                0.0,
                result,
            )?;
        }
        Ok(())
    }

    fn set_inputs(&mut self, late: bool, time: f64) -> Result<()> {
        let inputs = &self.inputs[usize::from(late)];
        if inputs.vrs.is_empty() {
            return Ok(());
        }
        let result = self.instance.set_real(&inputs.vrs, &inputs.values);
        check(self, "fmi2SetReal", time, result)
    }

    fn read(&mut self, time: f64) -> Result<()> {
        if self.read_vrs.is_empty() {
            return Ok(());
        }
        let result = self
            .instance
            .get_real(&self.read_vrs, &mut self.read_values);
        check(self, "fmi2GetReal", time, result)
    }
}

/// The system's start values, then the overrides, checked against each FMU's variables.
fn resolve_start_values(
    slaves: &mut [Slave],
    system_starts: &[(usize, String, Value)],
    overrides: &[Override],
) -> Result<()> {
    let mut starts: Vec<(usize, String, Value)> = system_starts.to_vec();
    for s in slaves.iter_mut() {
        s.start_values.clear();
    }
    for o in overrides {
        let ci = find_instance(&o.instance, slaves)
            .with_context(|| format!("--set {}.{}", o.instance, o.variable))?;
        let vi = slaves[ci].variable(&o.variable)?;
        let ty = slaves[ci].md.variables[vi].var_type;
        starts.push((
            ci,
            o.variable.clone(),
            parse_start(
                &o.value,
                ty,
                &format!("--set {}.{}", o.instance, o.variable),
            )?,
        ));
    }
    for (ci, name, value) in starts {
        let s = &mut slaves[ci];
        let vi = s.variable(&name)?;
        let v = &s.md.variables[vi];
        if v.causality != "parameter" && v.causality != "input" {
            bail!(
                "`{}.{name}` is {} {}: only parameters and inputs take start values",
                s.name,
                v.causality,
                v.var_type.name()
            );
        }
        let value = match (v.var_type, value) {
            (VarType::Real, Value::Integer(i)) => Value::Real(f64::from(i)),
            (VarType::Real, Value::Real(_))
            | (VarType::Integer | VarType::Enumeration, Value::Integer(_))
            | (VarType::Boolean, Value::Boolean(_)) => value,
            (VarType::Integer | VarType::Enumeration, Value::Real(r)) if r.fract() == 0.0 => {
                Value::Integer(r as i32)
            }
            (ty, value) => bail!(
                "`{}.{name}` is {}, the value {value} does not fit",
                s.name,
                ty.name()
            ),
        };
        let entry = (v.value_reference, v.var_type, value);
        s.start_values
            .retain(|(vr, ty, _)| !(*vr == entry.0 && *ty == entry.1));
        s.start_values.push(entry);
    }
    Ok(())
}

fn find_instance(name: &str, slaves: &[Slave]) -> Result<usize> {
    slaves.iter().position(|s| s.name == name).ok_or_else(|| {
        let names: Vec<&str> = slaves.iter().map(|s| s.name.as_str()).collect();
        anyhow!(
            "unknown instance `{name}` (the system has: {})",
            names.join(", ")
        )
    })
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
        let find = |name: &str, slaves: &[Slave]| {
            slaves.iter().position(|s| s.name == name).ok_or_else(|| {
                let names: Vec<&str> = slaves.iter().map(|s| s.name.as_str()).collect();
                anyhow!(
                    "unknown instance `{name}` (the system has: {})",
                    names.join(", ")
                )
            })
        };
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
            let src = find(&k.from.0, &slaves).with_context(|| format!("connection {label}"))?;
            let dst = find(&k.to.0, &slaves).with_context(|| format!("connection {label}"))?;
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
        let position = |c: usize| order.iter().position(|&o| o == c).expect("ordered");
        for (src, svr, dst, dvr) in resolved {
            let slot = slaves[src].read_slot(svr);
            let early = options.scheme == Scheme::GaussSeidel && position(src) < position(dst);
            let inputs = &mut slaves[dst].inputs[usize::from(!early)];
            inputs.vrs.push(dvr);
            inputs.values.push(0.0);
            inputs.sources.push((src, slot));
        }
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
                    let ci = find(instance, &slaves)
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
        let row = vec![0.0; recorded.len()];
        Ok(Execution {
            slaves,
            system_starts,
            order,
            scheme: options.scheme,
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

    fn gather(&mut self, late: bool) {
        for i in 0..self.slaves.len() {
            self.gather_one(i, late);
        }
    }

    /// Exchange values at one communication point in the scheme's order.
    fn exchange(&mut self, time: f64) -> Result<()> {
        match self.scheme {
            Scheme::GaussSeidel => {
                for k in 0..self.order.len() {
                    let i = self.order[k];
                    self.gather_one(i, false);
                    self.slaves[i].set_inputs(false, time)?;
                    self.slaves[i].read(time)?;
                }
            }
            Scheme::Jacobi => {
                for s in &mut self.slaves {
                    s.read(time)?;
                }
            }
        }
        self.gather(true);
        for s in &mut self.slaves {
            s.set_inputs(true, time)?;
        }
        Ok(())
    }

    /// Copy the values read from the sources into one FMU's input buffer.
    fn gather_one(&mut self, i: usize, late: bool) {
        let group = usize::from(late);
        for j in 0..self.slaves[i].inputs[group].sources.len() {
            let (src, slot) = self.slaves[i].inputs[group].sources[j];
            let v = self.slaves[src].read_values[slot];
            self.slaves[i].inputs[group].values[j] = v;
        }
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
        for (k, &(ci, slot)) in self.recorded.iter().enumerate() {
            self.row[k] = self.slaves[ci].read_values[slot];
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

    /// Initialize, then step to `stop`, recording every communication point t_k = t0 + k h.
    /// Returns the wall time of the stepping loop alone.
    pub fn run(
        &mut self,
        stop: f64,
        h: f64,
        observer: &mut dyn Observer,
        progress: &dyn Fn(usize, usize),
    ) -> Result<std::time::Duration> {
        let n = self.steps(stop, h)?;
        self.initialize(stop)?;
        let started = std::time::Instant::now();
        for k in 0..=n {
            self.communication_point(k, h, Some(&mut *observer), k == n)?;
            if k % 1024 == 0 {
                progress(k, n);
            }
        }
        let elapsed = started.elapsed();
        progress(n, n);
        self.terminate(stop)?;
        Ok(elapsed)
    }
}
