//! The phases of building an execution from a system: the members loaded, the system's start
//! values placed, the connections turned into links between read slots and inputs, and the
//! recorded variables chosen.

use super::exchange::{BusRef, Link};
use super::isolated::{self, Place};
use super::lanes::{self, Lanes, Shared};
use super::load::{Described, describe, instantiate, unpack};
use super::member::{Member, find_instance};
use super::options::{Options, Override};
use super::slave::{Choice, Slave};
use crate::system::model_description::{
    Causality, FmiVersion, Interface, ModelDescription, ScalarVariable,
};
use crate::system::resolve::{self, Resolved};
use crate::system::{Connection, SystemStructure, Transform, Value};
use anyhow::{Context, Result, anyhow, bail};
use std::collections::HashMap;
use std::sync::Arc;

/// A component described, before it is instantiated on its lane (an isolated one is loaded: its
/// instance lives in its worker).
enum Pending {
    Here(Described),
    Loaded(ModelDescription, Box<dyn Slave>),
}

impl Pending {
    fn md(&self) -> &ModelDescription {
        match self {
            Pending::Here(d) => &d.md,
            Pending::Loaded(md, _) => md,
        }
    }
}

/// Every component loaded through the interface its system (or `--interface`) asks for, its
/// model description's rule violations reported, and FMUs that allow one instance per process
/// refused a second; each instantiated on the lane it is placed on (`lanes`), lanes at once.
pub(super) fn load_members(
    system: &SystemStructure,
    options: &Options,
) -> Result<(Vec<Member>, Lanes)> {
    // Before anything is loaded: a name mistyped costs no worker and no instance.
    if let Some(name) = options
        .isolation
        .named()
        .into_iter()
        .find(|n| !system.components.iter().any(|c| c.name == *n))
    {
        let names: Vec<&str> = system.components.iter().map(|c| c.name.as_str()).collect();
        bail!(
            "--isolate/--remote: unknown instance `{name}` (the system has: {})",
            names.join(", ")
        );
    }
    let workers = system
        .components
        .iter()
        .filter(|c| options.isolation.place(&c.name) == Place::Worker)
        .count();
    let spin = isolated::spin_for(&options.isolation, workers);
    let mut pending: Vec<Pending> = Vec::new();
    // Each FMU file unpacked once, however many instances it has.
    let mut unpacked: HashMap<&std::path::Path, Arc<tempfile::TempDir>> = HashMap::new();
    let mut named = std::collections::HashSet::new();
    for c in &system.components {
        if !named.insert(c.name.as_str()) {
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
        let sizes = |md: &ModelDescription| resized_by(system, &options.overrides, &c.name, md);
        let place = options.isolation.place(&c.name);
        let p = match &place {
            Place::Here => {
                let dir = match unpacked.get(c.fmu.as_path()) {
                    Some(dir) => dir.clone(),
                    None => unpacked
                        .entry(&c.fmu)
                        .or_insert(unpack(&c.name, &c.fmu)?)
                        .clone(),
                };
                Pending::Here(describe(
                    &c.name,
                    &c.fmu,
                    dir,
                    choice,
                    options.event_mode,
                    &sizes,
                )?)
            }
            elsewhere => {
                let (md, slave) = isolated::load(
                    elsewhere,
                    &options.isolation,
                    &isolated::Component {
                        name: &c.name,
                        fmu: &c.fmu,
                        choice,
                        logging: options.fmu_logging,
                        wants_event_mode: options.event_mode,
                        sizes: &sizes,
                    },
                    spin,
                )?;
                Pending::Loaded(md, slave)
            }
        };
        let md = p.md();
        report_violations(&c.name, &c.fmu, md, options.strict)?;
        // Once per process: an instance in a worker (or on another host) has a process of its own.
        if place == Place::Here
            && md.capabilities.can_be_instantiated_only_once_per_process
            && let Some(other) = pending.iter().zip(&system.components).find(|(o, oc)| {
                o.md().guid == md.guid && options.isolation.place(&oc.name) == Place::Here
            })
        {
            bail!(
                "components {} and {} are both {} ({}), which says canBeInstantiatedOnlyOncePerProcess=\"true\": it cannot be instantiated twice in one process",
                other.1.name,
                c.name,
                md.model_identifier,
                c.fmu.display()
            );
        }
        pending.push(p);
    }
    let clocked = pending.iter().any(|p| !p.md().clocks.is_empty());
    // On the master's thread: an FMU that allows one instance per process (it may keep global
    // state), and isolated FMI 2.0 Co-Simulation instances (their workers step at once already:
    // fmi2DoStep is sent without waiting for its reply).
    let pinned: Vec<bool> = pending
        .iter()
        .map(|p| match p {
            Pending::Here(d) => d.md.capabilities.can_be_instantiated_only_once_per_process,
            Pending::Loaded(md, _) => {
                md.fmi_version == FmiVersion::V2 && md.interface == Interface::CoSimulation
            }
        })
        .collect();
    let movable = pinned.iter().filter(|p| !**p).count();
    let threads = lanes::threads(options.threads, movable, clocked);
    if clocked && options.threads.is_some_and(|t| t > 1) {
        log::warn!("--threads: a system with clocks is stepped on one thread");
    }
    let lanes = Lanes::new(threads, lanes::place(&pinned, threads))?;
    log::debug!(
        "the FMUs step on {threads} thread(s): lanes {:?}",
        lanes.of()
    );
    let members = instantiate_on_lanes(system, options, pending, &lanes)?;
    if let Err(e) = instances_named(options, &members) {
        lanes.free(members);
        return Err(e);
    }
    Ok((members, lanes))
}

/// The instances `--interface` and `--solver` name exist.
fn instances_named(options: &Options, members: &[Member]) -> Result<()> {
    if let Some((name, _)) = options
        .interfaces
        .iter()
        .find(|(n, _)| !members.iter().any(|m| m.name == *n))
    {
        find_instance(name, members).context("--interface")?;
    }
    if let Some((name, _)) = options
        .solvers
        .per_instance
        .iter()
        .find(|(n, _)| !members.iter().any(|m| m.name == *n))
    {
        find_instance(name, members).context("--solver")?;
    }
    Ok(())
}

/// Each described component instantiated on its lane (lanes at once); where one fails, those
/// instantiated are freed on theirs and the first failure in the system's order is returned.
fn instantiate_on_lanes(
    system: &SystemStructure,
    options: &Options,
    pending: Vec<Pending>,
    lanes: &Lanes,
) -> Result<Vec<Member>> {
    type Made = Option<Result<(ModelDescription, Box<dyn Slave>)>>;
    let mut slots: Vec<(Option<Pending>, Made)> =
        pending.into_iter().map(|p| (Some(p), None)).collect();
    let shared = Shared::new(&mut slots);
    let n = system.components.len();
    let all: Vec<usize> = (0..n).collect();
    let logging = options.fmu_logging;
    lanes.pool().run(lanes.busy(), &|lane| {
        for &i in all.iter().filter(|&&i| lanes.of()[i] == lane) {
            // SAFETY: slot i is this lane's alone.
            let (p, made) = unsafe { shared.get(i) };
            *made = p.take().map(|p| match p {
                Pending::Here(d) => instantiate(&system.components[i].name, d, logging),
                Pending::Loaded(md, slave) => Ok((md, slave)),
            });
        }
        Ok(())
    })?;
    let mut made: Vec<Option<(ModelDescription, Box<dyn Slave>)>> = Vec::with_capacity(n);
    let mut failed = None;
    for (_, m) in slots {
        match m {
            Some(Ok(loaded)) => made.push(Some(loaded)),
            Some(Err(e)) => {
                failed.get_or_insert(e);
                made.push(None);
            }
            None => made.push(None),
        }
    }
    if let Some(e) = failed {
        lanes.free(made);
        return Err(e);
    }
    Ok(made
        .into_iter()
        .zip(&system.components)
        .map(|(m, c)| {
            let (md, slave) = m.expect("every slot is filled where none failed");
            Member::new(&c.name, md, slave)
        })
        .collect())
}

/// The values the system's bindings (the lowest level, then the latest) and `--set` (the last)
/// give the structural parameters that size `md`'s arrays, where they differ from the sizes it
/// was read at: its description is read again with them. A value that reaches a structural
/// parameter another way (through a system connector) is checked against the sizes later
/// (`check_starts`).
pub(super) fn resized_by(
    system: &SystemStructure,
    overrides: &[Override],
    component: &str,
    md: &ModelDescription,
) -> Result<HashMap<String, u64>> {
    if md.array_sizes.is_empty() {
        // Nothing to size (a system of many instances would look through every binding for each).
        return Ok(HashMap::new());
    }
    let mut chosen: HashMap<String, ((usize, usize), u64)> = HashMap::new();
    let sizing = |name: &str| md.array_sizes.iter().find(|(n, _)| n == name);
    let variable = |name: &str| md.index_of(name).map(|i| &md.variables[i]);
    let size_of = |v: &ScalarVariable, value: &Value, what: &str| -> Result<u64> {
        match resolve::coerce(md, v, value).with_context(|| what.to_string())? {
            Value::Integer(n) => {
                u64::try_from(n).map_err(|_| anyhow!("{what}: {n} is no array size"))
            }
            other => bail!("{what}: {other} is no array size"),
        }
    };
    for (order, a) in system.assignments.iter().enumerate() {
        let crate::system::Endpoint::Component {
            component: c,
            connector,
        } = &a.target
        else {
            continue;
        };
        if c != component || sizing(connector).is_none() {
            continue;
        }
        let Some(v) = variable(connector) else {
            continue;
        };
        let what = format!("parameter {c}.{connector} ({})", a.origin);
        let size = size_of(v, &a.value, &what)?;
        let rank = resolve::precedence(a.level, order);
        match chosen.get(connector.as_str()) {
            Some((r, _)) if *r <= rank => {}
            _ => {
                chosen.insert(connector.clone(), (rank, size));
            }
        }
    }
    for o in overrides {
        let full = format!("{}.{}", o.instance, o.variable);
        // The component a run sets it on (`split_name`'s rule: the longest name that fits).
        let names = system.components.iter().map(|c| c.name.as_str());
        let Some(name) = owner(names, &full)
            .filter(|&(i, _)| system.components[i].name == component)
            .map(|(_, rest)| rest)
        else {
            continue;
        };
        let Some(v) = variable(name).filter(|_| sizing(name).is_some()) else {
            continue;
        };
        let what = format!("start value {full}");
        let value = resolve::parse_text(md, v, &o.value).with_context(|| what.clone())?;
        chosen.insert(name.to_string(), ((0, 0), size_of(v, &value, &what)?));
    }
    Ok(chosen
        .into_iter()
        .filter(|(name, (_, size))| sizing(name).is_some_and(|(_, at)| *at != Some(*size)))
        .map(|(name, (_, size))| (name, size))
        .collect())
}

/// The start values of each member (system and `--set`) checked against what its description
/// was read for: a structural parameter that sizes arrays holds the size they have, and an array
/// without start values (one a structural parameter resized, whose old start values do not fit
/// it) is set and connected whole or not at all: cosim cannot know the elements it would not pass.
/// `connected`: the inputs connections end at, as (member, value reference).
pub(super) fn check_starts(
    members: &[(&str, &ModelDescription)],
    starts: &[Vec<(usize, Value)>],
    connected: &[(usize, u32)],
) -> Result<()> {
    for (ci, ((instance, md), values)) in members.iter().zip(starts).enumerate() {
        for (vi, value) in values {
            let v = &md.variables[*vi];
            if let Some((_, Some(size))) = md.array_sizes.iter().find(|(n, _)| *n == v.name)
                && *value != Value::Integer(*size as i64)
            {
                bail!(
                    "{instance}.{} = {value}: its arrays were sized at {} = {size} when the system was loaded; a structural parameter that sizes arrays takes its value from the system or --set at load, not later",
                    v.name,
                    v.name
                );
            }
        }
        let given = values
            .iter()
            .map(|(vi, _)| md.variables[*vi].value_reference)
            .chain(
                connected
                    .iter()
                    .filter(|(c, _)| *c == ci)
                    .map(|(_, vr)| *vr),
            );
        // Array -> (an element given, how many are not).
        let mut partial: HashMap<u32, (u32, usize)> = HashMap::new();
        for vr in given {
            let Some(e) = md.array_elements.iter().find(|e| e.value_reference == vr) else {
                continue;
            };
            let v = md.variables.iter().find(|v| v.value_reference == vr);
            if v.is_some_and(|v| v.start.is_none()) {
                partial.entry(e.array).or_insert((vr, e.len)).1 -= 1;
            }
        }
        if let Some((vr, _)) = partial.values().find(|(_, missing)| *missing > 0) {
            let name = md
                .variables
                .iter()
                .find(|v| v.value_reference == *vr)
                .map_or("", |v| v.name.as_str());
            let array = name.split('[').next().unwrap_or(name);
            bail!(
                "{instance}.{name} is set or connected, but the array {array} has no start values (a structural parameter resized it, or the model description gives none), so cosim cannot pass the elements it is not given: set or connect every element of {array}, or none"
            );
        }
    }
    Ok(())
}

/// The FMI 2.0 or 3.0 rules an FMU's model description breaks, each as a warning naming the instance,
/// the FMU, the variable and the rule; `--strict` makes the first an error.
fn report_violations(
    instance: &str,
    fmu: &std::path::Path,
    md: &ModelDescription,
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

/// The system's start values, per member: (variable index, value).
pub(super) fn system_starts(
    resolved: &Resolved,
    members: &[Member],
) -> Result<Vec<Vec<(usize, Value)>>> {
    let mut starts = vec![Vec::new(); members.len()];
    for s in &resolved.starts {
        let ci = find_instance(&s.component, members)?;
        let vi = members[ci].variable(&s.variable)?;
        starts[ci].push((vi, s.value.clone()));
    }
    Ok(starts)
}

/// Every connection as a link from a read slot of its source to an input of its destination;
/// connected outputs take the first read slots.
pub(super) fn links(resolved: &Resolved, members: &mut [Member]) -> Result<Vec<Link>> {
    let mut links: Vec<Link> = Vec::new();
    for k in &resolved.connections {
        let link = link(k, members, &links).with_context(|| format!("connection {}", k.label()))?;
        links.push(link);
    }
    Ok(links)
}

/// An output clock of `src` that triggers an input clock of `dst` (value references).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct ClockLink {
    pub src: usize,
    pub src_clock: u32,
    pub dst: usize,
    pub dst_clock: u32,
    /// `a.out -> b.in`.
    pub label: String,
}

/// The system's clock connections between members, each end's slave able to take part: the
/// source reads its output clocks at its events (Model Exchange, or Co-Simulation in Event
/// Mode), the destination activates its input clocks.
pub(super) fn clock_links(resolved: &Resolved, members: &mut [Member]) -> Result<Vec<ClockLink>> {
    let mut links = Vec::new();
    for k in &resolved.clock_links {
        let label = format!("clock connection {}", k.label());
        let src = find_instance(&k.from.0, members).context(label.clone())?;
        let dst = find_instance(&k.to.0, members).context(label.clone())?;
        let vr_of = |m: &Member, name: &str| {
            m.md.clocks
                .iter()
                .find(|c| c.name == name)
                .map(|c| c.value_reference)
                .with_context(|| format!("{label}: {} has no clock {name}", m.md.model_identifier))
        };
        let (src_clock, dst_clock) = (
            vr_of(&members[src], &k.from.1)?,
            vr_of(&members[dst], &k.to.1)?,
        );
        for (i, role) in [
            (src, "reads output clocks"),
            (dst, "activates input clocks"),
        ] {
            if members[i].slave.clocks().is_none() {
                let m = &members[i];
                bail!(
                    "{label}: {} ({}) is a Co-Simulation FMU without Event Mode (no hasEventMode=\"true\"), and cosim {role} only in Event Mode",
                    m.name,
                    m.md.model_identifier
                );
            }
        }
        let known = members[src]
            .slave
            .clocks_mut()
            .is_some_and(|c| c.link_output(src_clock));
        if !known {
            bail!(
                "{label}: internal: {} is no output clock of {}",
                k.from.1,
                k.from.0
            );
        }
        links.push(ClockLink {
            src,
            src_clock,
            dst,
            dst_clock,
            label: k.label(),
        });
    }
    Ok(links)
}

fn link(k: &Connection, members: &mut [Member], earlier: &[Link]) -> Result<Link> {
    let src = find_instance(&k.from.0, members)?;
    let dst = find_instance(&k.to.0, members)?;
    let sv = members[src].variable(&k.from.1)?;
    let dv = members[dst].variable(&k.to.1)?;
    let b = &members[dst].md.variables[dv];
    if b.causality != Causality::Input {
        bail!(
            "{}.{} is {}, a connection must end at an input",
            k.to.0,
            k.to.1,
            b.causality.name()
        );
    }
    let (to_type, vr) = (b.var_type, b.value_reference);
    if earlier
        .iter()
        .any(|l| l.dst == dst && l.vr == vr && l.to_type == to_type)
    {
        bail!("{}.{} already has a source", k.to.0, k.to.1);
    }
    let transform = match &k.transform {
        // Item names become numbers once, from both FMUs' enumeration types.
        Transform::EnumerationMap(m) => {
            let (md_a, md_b) = (&members[src].md, &members[dst].md);
            let (a, b) = (&md_a.variables[sv], &md_b.variables[dv]);
            let mut pairs = Vec::new();
            for (x, y) in m {
                let vx = resolve::coerce(md_a, a, &Value::Enumeration(x.clone()))
                    .with_context(|| format!("mapping source {x}"))?;
                let vy = resolve::coerce(md_b, b, &Value::Enumeration(y.clone()))
                    .with_context(|| format!("mapping target {y}"))?;
                if let (Value::Integer(vx), Value::Integer(vy)) = (vx, vy) {
                    pairs.push((vx, vy));
                }
            }
            Transform::IntegerMap(pairs)
        }
        other => other.clone(),
    };
    let (ty, slot) = members[src].read_slot(sv);
    Ok(Link {
        src,
        from: BusRef { ty, index: slot },
        dst,
        vr,
        to_type,
        transform,
        unit: k.unit_conversion,
        label: k.label(),
    })
}

/// The (member, variable) pairs recorded: `--record`'s, or every output.
pub(super) fn recorded_variables(
    record: Option<&[(String, String)]>,
    members: &[Member],
) -> Result<Vec<(usize, usize)>> {
    let Some(list) = record else {
        return Ok(members
            .iter()
            .enumerate()
            .flat_map(|(ci, m)| {
                m.md.variables
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.causality == Causality::Output)
                    .map(move |(vi, _)| (ci, vi))
            })
            .collect());
    };
    list.iter()
        .map(|(instance, variable)| {
            let what = || format!("recording {instance}.{variable}");
            let (ci, var) = split_name(members, instance, variable).with_context(what)?;
            let vi = members[ci].variable(&var).with_context(what)?;
            Ok((ci, vi))
        })
        .collect()
}

/// `instance.variable` split into a member and the rest (instances may contain dots).
pub(super) fn split_name(
    members: &[Member],
    instance: &str,
    variable: &str,
) -> Result<(usize, String)> {
    let full = format!("{instance}.{variable}");
    let (i, rest) = owner(members.iter().map(|m| m.name.as_str()), &full)
        .ok_or_else(|| find_instance(instance, members).unwrap_err())?;
    Ok((i, rest.to_string()))
}

/// Of `names`, the longest that `full` begins with followed by a dot: its position, and what
/// follows it.
fn owner<'n, 'f>(names: impl Iterator<Item = &'n str>, full: &'f str) -> Option<(usize, &'f str)> {
    names
        .enumerate()
        .filter_map(|(i, n)| Some((i, n.len(), full.strip_prefix(n)?.strip_prefix('.')?)))
        .max_by_key(|&(_, len, _)| len)
        .map(|(i, _, rest)| (i, rest))
}

#[cfg(test)]
mod tests;
