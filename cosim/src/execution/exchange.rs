//! The values exchanged at each communication point: one flat buffer per FMI type holding every
//! value read (the bus), and the list of get/set calls in the scheme's order, worked out once so
//! that a step is a walk over preallocated buffers. Plain Real connections (the common case) are
//! one copy per value; conversions and SSP transformations take a separate, general path. An
//! algebraic loop is a group of calls repeated until the values read stop changing.

use super::member::Member;
use crate::system::Transform;
use crate::system::model_description::VarType;
use crate::system::units::Linear;
use anyhow::{Result, bail};

/// A position on the bus: the buffer of one type and an index into it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct BusRef {
    pub ty: VarType,
    pub index: usize,
}

/// One connection, resolved: read slot `from` of `src` (its type and position among `src`'s reads
/// of that type) feeds input `vr` (of type `to_type`) of `dst`. `Exchange::new` turns `from` into a
/// bus position.
#[derive(Debug, Clone)]
pub(super) struct Link {
    pub src: usize,
    pub from: BusRef,
    pub dst: usize,
    pub vr: u32,
    pub to_type: VarType,
    pub transform: Transform,
    pub unit: Option<Linear>,
    pub label: String,
}

impl Link {
    fn plain_real(&self) -> bool {
        self.from.ty == VarType::Real
            && self.to_type == VarType::Real
            && self.transform == Transform::None
            && self.unit.is_none()
    }
}

#[derive(Debug, Default)]
pub(super) struct Bus {
    pub real: Vec<f64>,
    pub integer: Vec<i64>,
    pub boolean: Vec<i32>,
    pub string: Vec<String>,
}

impl Bus {
    /// A value as f64 (Integer, Enumeration and Boolean exactly; String has none).
    pub(super) fn number(&self, r: BusRef) -> f64 {
        match r.ty {
            VarType::Real => self.real[r.index],
            VarType::Integer | VarType::Enumeration => self.integer[r.index] as f64,
            VarType::Boolean => f64::from(self.boolean[r.index]),
            VarType::String => f64::NAN,
        }
    }
}

enum Call {
    /// fmi2Get* of `slave`'s read variables of one type into the bus from `start`.
    Read {
        slave: usize,
        ty: VarType,
        vrs: Vec<u32>,
        start: usize,
    },
    /// fmi2SetReal of inputs of `slave` straight from `bus.real[start..start + vrs.len()]`: the
    /// common case, where the sources were read in the order of the inputs they feed.
    SetRealFromBus {
        slave: usize,
        vrs: Vec<u32>,
        start: usize,
    },
    /// fmi2SetReal of inputs of `slave`, `values[j]` copied from `bus.real[sources[j]]` first.
    SetReal {
        slave: usize,
        vrs: Vec<u32>,
        values: Vec<f64>,
        sources: Vec<usize>,
    },
    /// One input set through conversions or a transformation.
    SetConverted { slave: usize, link: Link },
    /// Repeat `calls` until the values they read settle (an algebraic loop).
    Loop(Box<LoopGroup>),
}

struct LoopGroup {
    calls: Vec<Call>,
    /// The members' reads alone: the first guess, read before the first pass of a run.
    seed: Vec<Call>,
    seeded: bool,
    /// The bus positions the loop's calls read, compared between passes.
    watched: Vec<BusRef>,
    /// `instance.variable` of each watched value.
    names: Vec<String>,
    labels: Vec<String>,
    previous: Vec<f64>,
    previous_text: Vec<String>,
}

/// Fixed-point iteration settings and what it took.
#[derive(Debug, Clone, Copy)]
pub struct LoopSettings {
    /// A pass has converged when every value changed by at most `tolerance * max(1, |value|)`.
    pub tolerance: f64,
    pub max_iterations: usize,
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings {
            tolerance: 1e-10,
            max_iterations: 100,
        }
    }
}

/// What the algebraic loops took over a run: solves, passes in all, the most passes of one solve.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoopStats {
    pub solves: u64,
    pub iterations: u64,
    pub max_iterations: usize,
}

pub(super) struct Exchange {
    pub(super) bus: Bus,
    /// Where each slave's read variables of each type start in the bus: [real, int, bool, string].
    offsets: Vec<[usize; 4]>,
    calls: Vec<Call>,
    settings: LoopSettings,
    pub(super) stats: LoopStats,
}

/// The four buffers of the bus, in `type_slot` order.
const BUS_TYPES: [VarType; 4] = [
    VarType::Real,
    VarType::Integer,
    VarType::Boolean,
    VarType::String,
];

fn type_slot(ty: VarType) -> usize {
    match ty {
        VarType::Real => 0,
        VarType::Integer | VarType::Enumeration => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

/// Where each slave's reads of each type start on the bus, and the bus's sizes.
fn bus_layout(slaves: &[Member]) -> (Vec<[usize; 4]>, [usize; 4]) {
    let mut offsets = Vec::with_capacity(slaves.len());
    let mut totals = [0usize; 4];
    for s in slaves {
        offsets.push(totals);
        for ty in BUS_TYPES {
            totals[type_slot(ty)] += s.reads.list_of(ty).len();
        }
    }
    (offsets, totals)
}

fn bus_position(offsets: &[[usize; 4]], slave: usize, ty: VarType, slot: usize) -> BusRef {
    BusRef {
        ty,
        index: offsets[slave][type_slot(ty)] + slot,
    }
}

/// A stage of the exchange: one FMU, or the FMUs of one algebraic loop.
pub(super) enum Stage {
    Single(usize),
    Loop(Vec<usize>),
}

impl Exchange {
    /// Each slave's reads are placed on the bus in turn. Stages run in order: each FMU gets the
    /// inputs whose sources were read in an earlier stage, then is read; inside a loop the
    /// members' mutual inputs are set and read again until they settle; the remaining inputs
    /// (sources later in the order, without feedthrough) are set after all reads. Jacobi: one
    /// stage per FMU with every input set after all reads.
    pub(super) fn new(
        slaves: &[Member],
        links: &[Link],
        stages: &[Stage],
        jacobi: bool,
        settings: LoopSettings,
    ) -> Self {
        let (offsets, totals) = bus_layout(slaves);
        let position = |slave, ty, slot| bus_position(&offsets, slave, ty, slot);
        let links: Vec<Link> = links
            .iter()
            .map(|l| Link {
                from: position(l.src, l.from.ty, l.from.index),
                ..l.clone()
            })
            .collect();
        let stage_of = |c: usize| {
            stages
                .iter()
                .position(|s| match s {
                    Stage::Single(i) => *i == c,
                    Stage::Loop(m) => m.contains(&c),
                })
                .expect("every slave is in a stage")
        };
        #[derive(PartialEq)]
        enum When {
            Early,
            InLoop,
            Late,
        }
        let when = |l: &Link| {
            if jacobi {
                return When::Late;
            }
            let (a, b) = (stage_of(l.src), stage_of(l.dst));
            if a < b {
                When::Early
            } else if a == b && matches!(stages[a], Stage::Loop(_)) {
                When::InLoop
            } else {
                When::Late
            }
        };
        let sets = |slave: usize, which: When| -> Vec<Call> {
            let chosen: Vec<&Link> = links
                .iter()
                .filter(|l| l.dst == slave && when(l) == which)
                .collect();
            let (plain, converted): (Vec<&Link>, Vec<&Link>) =
                chosen.into_iter().partition(|l| l.plain_real());
            let mut calls = Vec::new();
            if !plain.is_empty() {
                let vrs = plain.iter().map(|l| l.vr).collect();
                let sources: Vec<usize> = plain.iter().map(|l| l.from.index).collect();
                let start = sources[0];
                calls.push(
                    if sources.iter().enumerate().all(|(j, &i)| i == start + j) {
                        Call::SetRealFromBus { slave, vrs, start }
                    } else {
                        Call::SetReal {
                            slave,
                            vrs,
                            values: vec![0.0; plain.len()],
                            sources,
                        }
                    },
                );
            }
            calls.extend(converted.into_iter().map(|l| Call::SetConverted {
                slave,
                link: l.clone(),
            }));
            calls
        };
        let reads = |slave: usize| -> Vec<Call> {
            BUS_TYPES
                .into_iter()
                .filter(|&ty| !slaves[slave].reads.list_of(ty).is_empty())
                .map(|ty| Call::Read {
                    slave,
                    ty,
                    vrs: slaves[slave].reads.list_of(ty).to_vec(),
                    start: offsets[slave][type_slot(ty)],
                })
                .collect()
        };
        let mut calls = Vec::new();
        for stage in stages {
            match stage {
                Stage::Single(i) => {
                    calls.extend(sets(*i, When::Early));
                    calls.extend(reads(*i));
                }
                Stage::Loop(members) => {
                    for &m in members {
                        calls.extend(sets(m, When::Early));
                    }
                    let mut inner = Vec::new();
                    let mut seed = Vec::new();
                    let mut watched = Vec::new();
                    let mut names = Vec::new();
                    for &m in members {
                        inner.extend(sets(m, When::InLoop));
                        inner.extend(reads(m));
                        seed.extend(reads(m));
                        for ty in BUS_TYPES {
                            let vrs = slaves[m].reads.list_of(ty);
                            watched.extend((0..vrs.len()).map(|slot| position(m, ty, slot)));
                            names.extend(vrs.iter().map(|&vr| slaves[m].name_of(ty, vr)));
                        }
                    }
                    let labels = links
                        .iter()
                        .filter(|l| when(l) == When::InLoop && members.contains(&l.dst))
                        .map(|l| l.label.clone())
                        .collect();
                    calls.push(Call::Loop(Box::new(LoopGroup {
                        calls: inner,
                        seed,
                        seeded: false,
                        previous: vec![0.0; watched.len()],
                        previous_text: Vec::new(),
                        watched,
                        names,
                        labels,
                    })));
                }
            }
        }
        for i in 0..slaves.len() {
            calls.extend(sets(i, When::Late));
        }
        Exchange {
            bus: Bus {
                real: vec![0.0; totals[0]],
                integer: vec![0; totals[1]],
                boolean: vec![0; totals[2]],
                string: vec![String::new(); totals[3]],
            },
            offsets,
            calls,
            settings,
            stats: LoopStats::default(),
        }
    }

    /// A new run: loops start again from the FMUs' own outputs.
    pub(super) fn reseed(&mut self) {
        for c in &mut self.calls {
            if let Call::Loop(g) = c {
                g.seeded = false;
            }
        }
    }

    /// The bus position of a slave's read slot.
    pub(super) fn position(&self, slave: usize, ty: VarType, slot: usize) -> BusRef {
        bus_position(&self.offsets, slave, ty, slot)
    }

    pub(super) fn run(&mut self, slaves: &mut [Member], time: f64) -> Result<()> {
        let Exchange {
            bus,
            calls,
            settings,
            stats,
            ..
        } = self;
        run_calls(calls, bus, slaves, time, *settings, stats)
    }
}

fn run_calls(
    calls: &mut [Call],
    bus: &mut Bus,
    slaves: &mut [Member],
    time: f64,
    settings: LoopSettings,
    stats: &mut LoopStats,
) -> Result<()> {
    for call in calls {
        match call {
            Call::Read {
                slave,
                ty,
                vrs,
                start,
            } => read(&mut slaves[*slave], *ty, vrs, *start, bus, time)?,
            Call::SetRealFromBus { slave, vrs, start } => {
                let values = &bus.real[*start..*start + vrs.len()];
                slaves[*slave].slave.set_real(vrs, values, time)?;
            }
            Call::SetReal {
                slave,
                vrs,
                values,
                sources,
            } => {
                for (v, &i) in values.iter_mut().zip(sources.iter()) {
                    *v = bus.real[i];
                }
                slaves[*slave].slave.set_real(vrs, values, time)?;
            }
            Call::SetConverted { slave, link } => {
                set_converted(&mut slaves[*slave], link, bus, time)?
            }
            Call::Loop(group) => solve_loop(group, bus, slaves, time, settings, stats)?,
        }
    }
    Ok(())
}

#[inline]
fn read(
    m: &mut Member,
    ty: VarType,
    vrs: &[u32],
    start: usize,
    bus: &mut Bus,
    time: f64,
) -> Result<()> {
    let end = start + vrs.len();
    let s = &mut m.slave;
    match ty {
        VarType::Real => s.get_real(vrs, &mut bus.real[start..end], time),
        VarType::Integer | VarType::Enumeration => {
            s.get_integer(vrs, &mut bus.integer[start..end], time)
        }
        VarType::Boolean => s.get_boolean(vrs, &mut bus.boolean[start..end], time),
        VarType::String => s.get_string(vrs, &mut bus.string[start..end], time),
    }
}

#[cold]
fn set_converted(m: &mut Member, l: &Link, bus: &Bus, time: f64) -> Result<()> {
    let vr = [l.vr];
    let s = &mut m.slave;
    match l.to_type {
        VarType::Real => {
            let mut v = bus.number(l.from);
            if let Some(u) = l.unit {
                v = u.apply(v);
            }
            if let Transform::Linear(t) = &l.transform {
                v = t.apply(v);
            }
            s.set_real(&vr, &[v], time)
        }
        VarType::Integer | VarType::Enumeration => {
            let mut v = match l.from.ty {
                VarType::Integer | VarType::Enumeration => bus.integer[l.from.index],
                VarType::Boolean => i64::from(bus.boolean[l.from.index]),
                _ => bail!("{}: internal: no integer conversion", l.label),
            };
            if let Transform::IntegerMap(m) = &l.transform {
                v = m.iter().find(|(a, _)| *a == v).map_or(v, |(_, b)| *b);
            }
            s.set_integer(&vr, &[v], time)
        }
        VarType::Boolean => {
            let mut v = bus.boolean[l.from.index] != 0;
            if let Transform::BooleanMap(m) = &l.transform {
                v = m.iter().find(|(a, _)| *a == v).map_or(v, |(_, b)| *b);
            }
            s.set_boolean(&vr, &[i32::from(v)], time)
        }
        VarType::String => s.set_string(&vr, std::slice::from_ref(&bus.string[l.from.index]), time),
    }
}

fn snapshot(group: &mut LoopGroup, bus: &Bus) {
    group.previous.clear();
    group.previous_text.clear();
    for r in &group.watched {
        if r.ty == VarType::String {
            group.previous_text.push(bus.string[r.index].clone());
        } else {
            group.previous.push(bus.number(*r));
        }
    }
}

/// The largest scaled change since the snapshot, with the bus position where it is.
fn residual(group: &LoopGroup, bus: &Bus) -> (f64, usize) {
    let (mut worst, mut at, mut n, mut t) = (0.0f64, 0, 0, 0);
    for (k, r) in group.watched.iter().enumerate() {
        let change = if r.ty == VarType::String {
            t += 1;
            if bus.string[r.index] == group.previous_text[t - 1] {
                0.0
            } else {
                f64::INFINITY
            }
        } else {
            n += 1;
            let (old, new) = (group.previous[n - 1], bus.number(*r));
            if old == new {
                0.0
            } else {
                (new - old).abs() / new.abs().max(1.0)
            }
        };
        if change > worst || change.is_nan() {
            worst = change;
            at = k;
        }
    }
    (worst, at)
}

#[cold]
fn solve_loop(
    group: &mut LoopGroup,
    bus: &mut Bus,
    slaves: &mut [Member],
    time: f64,
    settings: LoopSettings,
    stats: &mut LoopStats,
) -> Result<()> {
    if !group.seeded {
        // Inputs inside the loop start from what the FMUs output now, not from zeros.
        run_calls(&mut group.seed, bus, slaves, time, settings, stats)?;
        group.seeded = true;
    }
    let mut iterations = 0;
    loop {
        snapshot(group, bus);
        run_calls(&mut group.calls, bus, slaves, time, settings, stats)?;
        iterations += 1;
        let (change, at) = residual(group, bus);
        // A second pass is needed to see that the inputs set from the first one change nothing.
        if iterations >= 2 && change <= settings.tolerance {
            break;
        }
        if iterations >= settings.max_iterations {
            bail!(
                "the algebraic loop {} did not converge at t = {time}: {} iterations, last relative change {change:e} (tolerance {:e}) in {}",
                group.labels.join(", "),
                iterations,
                settings.tolerance,
                group.names.get(at).map_or("?", |n| n.as_str())
            );
        }
    }
    stats.solves += 1;
    stats.iterations += iterations as u64;
    stats.max_iterations = stats.max_iterations.max(iterations);
    Ok(())
}
