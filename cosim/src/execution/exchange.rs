//! The values exchanged at each communication point: one flat buffer per FMI type holding every
//! value read (the bus), and the list of get/set calls in the scheme's order, worked out once so
//! that a step is a walk over preallocated buffers. Plain Real connections (the common case) are
//! one copy per value; conversions and SSP transformations take a separate, general path. An
//! algebraic loop is a group of calls repeated until the values read stop changing.

use super::lanes::{Lanes, Shared};
use super::member::Member;
use super::schedule::{self, Footprint, Part};
use crate::system::Transform;
use crate::system::model_description::VarType;
use crate::system::units::Linear;
use anyhow::{Result, bail};
use std::sync::Mutex;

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
    /// Where the loop's members sit on several lanes: how its passes and its seed are shared.
    parts: Option<(Vec<Part>, Vec<Part>)>,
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
    /// With more than one lane: which calls run at once, on which lanes.
    parts: Option<Vec<Part>>,
    settings: LoopSettings,
    /// Behind a lock: a loop may be solved on any lane.
    stats: Mutex<LoopStats>,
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
        lanes: &Lanes,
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
                        parts: None,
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
        let parts = (!lanes.serial()).then(|| share(&mut calls, lanes));
        Exchange {
            bus: Bus {
                real: vec![0.0; totals[0]],
                integer: vec![0; totals[1]],
                boolean: vec![0; totals[2]],
                string: vec![String::new(); totals[3]],
            },
            offsets,
            calls,
            parts,
            settings,
            stats: Mutex::new(LoopStats::default()),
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

    /// What the algebraic loops took so far.
    pub(super) fn stats(&self) -> LoopStats {
        *self.stats.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The bus position of a slave's read slot.
    pub(super) fn position(&self, slave: usize, ty: VarType, slot: usize) -> BusRef {
        bus_position(&self.offsets, slave, ty, slot)
    }

    #[inline(always)]
    pub(super) fn run(&mut self, slaves: &mut [Member], lanes: &Lanes, time: f64) -> Result<()> {
        let Exchange {
            bus,
            calls,
            parts,
            settings,
            stats,
            ..
        } = self;
        let members = Shared::new(slaves);
        let ctx = Ctx {
            bus: RawBus::new(bus),
            members: &members,
            lanes,
            time,
            settings: *settings,
            stats,
        };
        match parts {
            None => run_calls(calls, &ctx),
            Some(parts) => run_parts(parts, calls, &ctx),
        }
    }
}

/// What one call touches (see `schedule`).
fn footprint(call: &Call, f: &mut Footprint) {
    let span = |slot: usize, start: usize, n: usize| (start..start + n).map(move |i| (slot, i));
    match call {
        Call::Read {
            slave,
            ty,
            vrs,
            start,
        } => {
            f.members.push(*slave);
            f.writes.extend(span(type_slot(*ty), *start, vrs.len()));
        }
        Call::SetRealFromBus { slave, vrs, start } => {
            f.members.push(*slave);
            f.reads.extend(span(0, *start, vrs.len()));
        }
        Call::SetReal { slave, sources, .. } => {
            f.members.push(*slave);
            f.reads.extend(sources.iter().map(|&i| (0, i)));
        }
        Call::SetConverted { slave, link } => {
            f.members.push(*slave);
            f.reads.push((type_slot(link.from.ty), link.from.index));
        }
        Call::Loop(g) => g.calls.iter().chain(&g.seed).for_each(|c| footprint(c, f)),
    }
}

fn parts_of(calls: &[Call], lanes: &Lanes) -> Vec<Part> {
    let footprints: Vec<Footprint> = calls
        .iter()
        .map(|c| {
            let mut f = Footprint::default();
            footprint(c, &mut f);
            f
        })
        .collect();
    schedule::parts(&footprints, lanes.of(), lanes.threads())
}

/// The parts of `calls`, and of the loops among them whose members sit on several lanes.
fn share(calls: &mut [Call], lanes: &Lanes) -> Vec<Part> {
    let parts = parts_of(calls, lanes);
    for part in &parts {
        if let Part::Across(i) = part
            && let Call::Loop(g) = &mut calls[*i]
        {
            g.parts = Some((parts_of(&g.calls, lanes), parts_of(&g.seed, lanes)));
        }
    }
    parts
}

/// The bus as the lanes share it during one exchange: each call takes slices of the values it
/// reads or writes, and calls running at once on different lanes touch disjoint values
/// (`schedule`), so no two lanes ever hold the same value mutably.
#[derive(Clone, Copy)]
struct RawBus {
    real: (*mut f64, usize),
    integer: (*mut i64, usize),
    boolean: (*mut i32, usize),
    string: (*mut String, usize),
}

// SAFETY: see the type's comment; the bus outlives every job (`Exchange::run` holds it).
unsafe impl Send for RawBus {}
unsafe impl Sync for RawBus {}

/// # Safety
/// No other lane touches these values while the slice lives.
#[allow(clippy::mut_from_ref)]
unsafe fn values_mut<'a, T>((p, len): (*mut T, usize), start: usize, n: usize) -> &'a mut [T] {
    assert!(
        start + n <= len,
        "internal: bus values {start}..{} of {len}",
        start + n
    );
    // SAFETY: in bounds; exclusive by the caller's promise.
    unsafe { std::slice::from_raw_parts_mut(p.add(start), n) }
}

/// # Safety
/// No other lane writes these values while the slice lives.
unsafe fn values<'a, T>((p, len): (*mut T, usize), start: usize, n: usize) -> &'a [T] {
    assert!(
        start + n <= len,
        "internal: bus values {start}..{} of {len}",
        start + n
    );
    // SAFETY: in bounds; not written meanwhile by the caller's promise.
    unsafe { std::slice::from_raw_parts(p.add(start), n) }
}

impl RawBus {
    fn new(bus: &mut Bus) -> RawBus {
        fn raw<T>(v: &mut [T]) -> (*mut T, usize) {
            (v.as_mut_ptr(), v.len())
        }
        RawBus {
            real: raw(&mut bus.real),
            integer: raw(&mut bus.integer),
            boolean: raw(&mut bus.boolean),
            string: raw(&mut bus.string),
        }
    }

    /// # Safety
    /// No other lane writes the value meanwhile.
    unsafe fn number(&self, r: BusRef) -> f64 {
        // SAFETY: the caller's promise.
        unsafe {
            match r.ty {
                VarType::Real => values(self.real, r.index, 1)[0],
                VarType::Integer | VarType::Enumeration => {
                    values(self.integer, r.index, 1)[0] as f64
                }
                VarType::Boolean => f64::from(values(self.boolean, r.index, 1)[0]),
                VarType::String => f64::NAN,
            }
        }
    }
}

/// One exchange's shared state, as every lane sees it.
struct Ctx<'a> {
    bus: RawBus,
    members: &'a Shared<Member>,
    lanes: &'a Lanes,
    time: f64,
    settings: LoopSettings,
    stats: &'a Mutex<LoopStats>,
}

fn run_parts(parts: &[Part], calls: &mut [Call], ctx: &Ctx) -> Result<()> {
    let shared = Shared::new(calls);
    for part in parts {
        match part {
            Part::Together { lanes, calls } => ctx.lanes.pool().run(lanes, &|lane| {
                for &i in &calls[lane] {
                    // SAFETY: a part gives each call to one lane.
                    run_call(unsafe { shared.get(i) }, ctx)?;
                }
                Ok(())
            })?,
            Part::Across(i) => {
                // SAFETY: no lane runs meanwhile.
                let Call::Loop(group) = (unsafe { shared.get(*i) }) else {
                    bail!("internal: only a loop's calls sit on several lanes");
                };
                solve_loop(group, ctx)?;
            }
        }
    }
    Ok(())
}

#[inline]
fn run_calls(calls: &mut [Call], ctx: &Ctx) -> Result<()> {
    for call in calls {
        run_call(call, ctx)?;
    }
    Ok(())
}

#[inline(always)]
fn run_call(call: &mut Call, ctx: &Ctx) -> Result<()> {
    let time = ctx.time;
    // SAFETY (every `get` and bus slice below): the call's member and the values it touches
    // are this lane's alone during its part (`schedule`).
    match call {
        Call::Read {
            slave,
            ty,
            vrs,
            start,
        } => read(
            unsafe { ctx.members.get(*slave) },
            *ty,
            vrs,
            *start,
            ctx.bus,
            time,
        ),
        Call::SetRealFromBus { slave, vrs, start } => {
            let values = unsafe { values(ctx.bus.real, *start, vrs.len()) };
            unsafe { ctx.members.get(*slave) }
                .slave
                .set_real(vrs, values, time)
        }
        Call::SetReal {
            slave,
            vrs,
            values: buffer,
            sources,
        } => {
            for (v, &i) in buffer.iter_mut().zip(sources.iter()) {
                *v = unsafe { values(ctx.bus.real, i, 1) }[0];
            }
            unsafe { ctx.members.get(*slave) }
                .slave
                .set_real(vrs, buffer, time)
        }
        Call::SetConverted { slave, link } => {
            set_converted(unsafe { ctx.members.get(*slave) }, link, ctx.bus, time)
        }
        Call::Loop(group) => solve_loop(group, ctx),
    }
}

#[inline(always)]
fn read(
    m: &mut Member,
    ty: VarType,
    vrs: &[u32],
    start: usize,
    bus: RawBus,
    time: f64,
) -> Result<()> {
    let (s, n) = (&mut m.slave, vrs.len());
    // SAFETY: the member's read slots are written by this call alone (`schedule`).
    unsafe {
        match ty {
            VarType::Real => s.get_real(vrs, values_mut(bus.real, start, n), time),
            VarType::Integer | VarType::Enumeration => {
                s.get_integer(vrs, values_mut(bus.integer, start, n), time)
            }
            VarType::Boolean => s.get_boolean(vrs, values_mut(bus.boolean, start, n), time),
            VarType::String => s.get_string(vrs, values_mut(bus.string, start, n), time),
        }
    }
}

#[cold]
fn set_converted(m: &mut Member, l: &Link, bus: RawBus, time: f64) -> Result<()> {
    let vr = [l.vr];
    let s = &mut m.slave;
    let at = l.from.index;
    // SAFETY: the link's source is not written while its part runs (`schedule`).
    unsafe {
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
                    VarType::Integer | VarType::Enumeration => values(bus.integer, at, 1)[0],
                    VarType::Boolean => i64::from(values(bus.boolean, at, 1)[0]),
                    _ => bail!("{}: internal: no integer conversion", l.label),
                };
                if let Transform::IntegerMap(m) = &l.transform {
                    v = m.iter().find(|(a, _)| *a == v).map_or(v, |(_, b)| *b);
                }
                s.set_integer(&vr, &[v], time)
            }
            VarType::Boolean => {
                let mut v = values(bus.boolean, at, 1)[0] != 0;
                if let Transform::BooleanMap(m) = &l.transform {
                    v = m.iter().find(|(a, _)| *a == v).map_or(v, |(_, b)| *b);
                }
                s.set_boolean(&vr, &[i32::from(v)], time)
            }
            VarType::String => s.set_string(&vr, values(bus.string, at, 1), time),
        }
    }
}

/// # Safety
/// No other lane writes the loop's values meanwhile (they are its members' reads).
unsafe fn snapshot(group: &mut LoopGroup, bus: RawBus) {
    group.previous.clear();
    group.previous_text.clear();
    for r in &group.watched {
        // SAFETY: the caller's promise.
        unsafe {
            if r.ty == VarType::String {
                group
                    .previous_text
                    .push(values(bus.string, r.index, 1)[0].clone());
            } else {
                group.previous.push(bus.number(*r));
            }
        }
    }
}

/// The largest scaled change since the snapshot, with the bus position where it is.
///
/// # Safety
/// As for `snapshot`.
unsafe fn residual(group: &LoopGroup, bus: RawBus) -> (f64, usize) {
    let (mut worst, mut at, mut n, mut t) = (0.0f64, 0, 0, 0);
    for (k, r) in group.watched.iter().enumerate() {
        let change = if r.ty == VarType::String {
            t += 1;
            // SAFETY: the caller's promise.
            if unsafe { &values(bus.string, r.index, 1)[0] } == &group.previous_text[t - 1] {
                0.0
            } else {
                f64::INFINITY
            }
        } else {
            n += 1;
            // SAFETY: the caller's promise.
            let (old, new) = (group.previous[n - 1], unsafe { bus.number(*r) });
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
fn solve_loop(group: &mut LoopGroup, ctx: &Ctx) -> Result<()> {
    let (time, settings) = (ctx.time, ctx.settings);
    if !group.seeded {
        // Inputs inside the loop start from what the FMUs output now, not from zeros.
        match &group.parts {
            Some((_, seed)) => run_parts(seed, &mut group.seed, ctx)?,
            None => run_calls(&mut group.seed, ctx)?,
        }
        group.seeded = true;
    }
    let mut iterations = 0;
    loop {
        // SAFETY: the loop's values are its members' reads, written by its own calls alone,
        // and those are done.
        unsafe { snapshot(group, ctx.bus) };
        match &group.parts {
            Some((passes, _)) => run_parts(passes, &mut group.calls, ctx)?,
            None => run_calls(&mut group.calls, ctx)?,
        }
        iterations += 1;
        let (change, at) = unsafe { residual(group, ctx.bus) };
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
    let mut stats = ctx.stats.lock().unwrap_or_else(|p| p.into_inner());
    stats.solves += 1;
    stats.iterations += iterations as u64;
    stats.max_iterations = stats.max_iterations.max(iterations);
    Ok(())
}
