//! One FMU instance: the state machine, argument checks and the calls into the model, in safe
//! Rust. `export.rs` turns the C arguments into the slices and values used here.

use crate::api::{Api, Call};
use crate::codec::{self, DecodeError, Decoder, Encoder};
use crate::fmi2::ffi::fmi2Status::{self, *};
use crate::logging::{Category, Logger};
use crate::state::{Function, Machine, State};
use crate::variables::Causality;
use crate::variables::Settable;
use crate::{Layout, Model, Notes, Type, Values, Variable};
use std::any::TypeId;
use std::path::PathBuf;

mod clock;
mod exchange;

const INSTANCE_TAG: u64 = 0x5346_4d55_2d49_4e53;

/// A get or set as its messages name it: the call and the value type.
type Access = (Call, Type);

/// Whether the feedthrough outputs reflect the inputs currently set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outputs {
    /// Computed from the current inputs at the current time.
    Fresh,
    /// An input or parameter changed since they were computed.
    Stale,
    /// Held from the last committed sample until new inputs arrive.
    Held,
}

/// The interface an instance was instantiated for (`fmi2Type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    /// May an instance of this interface be in `state`? (The shared states belong to both.)
    fn has(self, state: State) -> bool {
        use State::*;
        match state {
            Instantiated | InitializationMode | Terminated | Error => true,
            EventMode | ContinuousTimeMode => self == Interface::ModelExchange,
            _ => self == Interface::CoSimulation,
        }
    }
}

/// Everything an FMU state holds: the values, the model's internal state and the timing.
#[derive(Clone)]
struct Core<M> {
    state: State,
    values: Values,
    model: Option<M>,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    outputs: Outputs,
    /// FMI 3.0 sample clock: activated in Event Mode, until the tick is committed.
    clock_ticking: bool,
}

/// An FMU state handed out by `fmi2GetFMUstate`. The instance that made it owns it until
/// `fmi2FreeFMUstate` or `fmi2FreeInstance`.
pub struct Snapshot<M> {
    core: Core<M>,
}

#[repr(C)]
pub struct Instance<M: Model> {
    tag: u64,
    model_type: TypeId,
    pub(crate) machine: Machine,
    pub(crate) logger: Logger,
    pub(crate) interface: Interface,
    /// The FMI version it was instantiated through: the names in its messages.
    pub(crate) api: Api,
    layout: Layout,
    resource_dir: Option<PathBuf>,
    core: Core<M>,
    /// The FMU states handed out and not yet freed: a pointer is dereferenced only when it is
    /// found here, so freed, foreign or made-up pointers are refused without being read.
    states: Vec<*mut Snapshot<M>>,
}

/// Relative tolerance on communication points: masters compute t_k = t0 + k h in floating point.
#[inline]
fn time_tolerance(t: f64, h: f64) -> f64 {
    let (t, h) = (t.abs(), h.abs());
    let larger = if t > h { t } else { h };
    1e-9 * if larger > 1.0 { larger } else { 1.0 }
}

impl<M: Model> Core<M> {
    fn new(layout: &Layout) -> Core<M> {
        Core {
            state: State::Instantiated,
            values: layout.start_values(),
            model: None,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            outputs: Outputs::Stale,
            clock_ticking: false,
        }
    }
}

impl<M: Model> Instance<M> {
    pub fn new(
        logger: Logger,
        (api, interface): (Api, Interface),
        layout: Layout,
        resource_dir: Option<PathBuf>,
    ) -> Self {
        let core = Core::new(&layout);
        Instance {
            tag: INSTANCE_TAG,
            model_type: TypeId::of::<M>(),
            machine: Machine::Live(State::Instantiated),
            logger,
            interface,
            api,
            layout,
            resource_dir,
            core,
            states: Vec::new(),
        }
    }

    /// True when this memory really is a live instance of this model.
    pub fn is_genuine(&self) -> bool {
        self.tag == INSTANCE_TAG && self.model_type == TypeId::of::<M>()
    }

    pub fn retire(&mut self) {
        self.tag = 0;
    }

    pub fn resource_dir(&self) -> Option<&PathBuf> {
        self.resource_dir.as_ref()
    }

    pub fn error(&self, message: &str) -> fmi2Status {
        self.logger.log(Category::Error, message);
        fmi2Error
    }

    pub fn info(&self, message: &str) {
        self.logger.log(Category::Info, message);
    }

    pub fn fatal(&mut self, message: &str) -> fmi2Status {
        self.machine = Machine::Fatal;
        self.logger.log(Category::Fatal, message);
        fmi2Fatal
    }

    /// The allowed-state check every function starts with.
    #[inline]
    pub fn allowed(&self, function: Function, name: &str) -> bool {
        function.allows(self.machine) || self.illegal_call(name)
    }

    #[cold]
    #[inline(never)]
    fn illegal_call(&self, name: &str) -> bool {
        self.error(&format!(
            "{name}: illegal call in state {}",
            self.api.state_name(self.machine)
        ));
        false
    }

    fn live_state(&self) -> State {
        match self.machine {
            Machine::Live(s) => s,
            Machine::Fatal => State::Error,
        }
    }

    fn enter(&mut self, state: State) {
        self.machine = Machine::Live(state);
        self.core.state = state;
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&[u8]]) -> fmi2Status {
        match self.logger.configure(on, categories) {
            Ok(()) => fmi2OK,
            Err(e) => self.error(&format!("{}: {e}", self.api.name(Call::SetDebugLogging))),
        }
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> fmi2Status {
        if !start.is_finite() {
            return self.error(&format!(
                "{}: startTime {start} is not finite",
                self.api.name(Call::SetupExperiment)
            ));
        }
        if let Some(stop) = stop
            && (stop.is_nan() || stop < start)
        {
            return self.error(&format!(
                "{}: stopTime {stop} is before startTime {start}",
                self.api.name(Call::SetupExperiment)
            ));
        }
        self.core.start_time = start;
        self.core.time = start;
        self.core.stop_time = stop;
        fmi2OK
    }

    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        self.enter(State::InitializationMode);
        self.core.model = None;
        self.core.outputs = Outputs::Stale;
        fmi2OK
    }

    /// Build the model from the parameters if they changed; log its warnings.
    fn ensure_initialized(&mut self) -> Result<(), String> {
        if self.core.model.is_none() {
            let mut notes = Notes::default();
            let model = M::initialize(&mut self.core.values, self.core.start_time, &mut notes)?;
            for w in &notes.warnings {
                self.logger.log(Category::Warning, w);
            }
            self.core.model = Some(model);
            self.core.outputs = Outputs::Stale;
        }
        Ok(())
    }

    /// Bring the outputs up to date with the inputs (direct feedthrough), unless they are held.
    #[inline]
    fn refresh_outputs(&mut self, force: bool) -> Result<(), String> {
        // Fresh or held outputs imply a built model (both are set only after a computation).
        match self.core.outputs {
            Outputs::Fresh => return Ok(()),
            Outputs::Held if !force => return Ok(()),
            _ => {}
        }
        self.recompute_outputs()
    }

    #[inline(never)]
    fn recompute_outputs(&mut self) -> Result<(), String> {
        match self.live_state() {
            State::InitializationMode => self.ensure_initialized()?,
            // After a failure the values stay as they were, for the importer to inspect.
            State::Error => return Ok(()),
            _ => {}
        }
        let core = &mut self.core;
        if let Some(model) = core.model.as_mut() {
            model.compute_outputs(&mut core.values, core.time)?;
            core.outputs = Outputs::Fresh;
        }
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> fmi2Status {
        if let Err(e) = self.refresh_outputs(true) {
            // Stay in initialization mode: the caller can correct the parameter and try again.
            self.core.model = None;
            return self.error(&format!(
                "{}: {e}",
                self.api.name(Call::ExitInitializationMode)
            ));
        }
        // Model Exchange goes on in event mode, where the importer runs the initial event iteration.
        self.enter(match self.interface {
            Interface::CoSimulation => State::StepComplete,
            Interface::ModelExchange => State::EventMode,
        });
        self.info(&format!("initialized at t = {}", self.core.time));
        fmi2OK
    }

    pub fn terminate(&mut self) -> fmi2Status {
        self.enter(State::Terminated);
        fmi2OK
    }

    pub fn reset(&mut self) -> fmi2Status {
        self.core = Core::new(&self.layout);
        self.machine = Machine::Live(State::Instantiated);
        self.info("reset to start values");
        fmi2OK
    }

    #[cold]
    #[inline(never)]
    fn unknown_reference(&self, n: usize, vr: u32, function: &str, type_name: &str) -> fmi2Status {
        self.error(&format!(
            "{function}: unknown {type_name} value reference {vr} (this FMU has {n} {type_name} variables, value references 0..{})",
            n.saturating_sub(1)
        ))
    }

    /// The names of a call and its value type, for a message: looked up only when one is written.
    fn names(&self, (call, ty): Access) -> (&'static str, &'static str) {
        let type_name = match ty {
            Type::Real => self.api.real(),
            Type::Integer => self.api.integer(),
        };
        (self.api.name(call), type_name)
    }

    #[cold]
    #[inline(never)]
    fn unknown_in(&self, n: usize, vr: u32, access: Access) -> fmi2Status {
        let (function, type_name) = self.names(access);
        self.unknown_reference(n, vr, function, type_name)
    }

    /// Copy the values at `vrs` into `out`, once the outputs are up to date; the first value
    /// reference outside the type's table goes to `unknown`, with the whole call.
    fn read<T: Copy>(
        &mut self,
        of_type: fn(&Values) -> &[T],
        (vrs, out): (&[u32], &mut [T]),
        access: Access,
        unknown: impl FnOnce(&mut Self, (&[u32], &mut [T]), u32) -> fmi2Status,
    ) -> fmi2Status {
        if let Err(e) = self.refresh_outputs(false) {
            return self.error(&format!("{}: {e}", self.names(access).0));
        }
        let values = of_type(&self.core.values);
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            match values.get(*vr as usize) {
                Some(v) => *slot = *v,
                None => return unknown(self, (vrs, out), *vr),
            }
        }
        fmi2OK
    }

    #[inline(always)]
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        // The refusals capture nothing, so that the per-step path passes nothing for them.
        self.get_real_or(vrs, out, |inst, _, vr| {
            inst.unknown_in(inst.layout.real.len(), vr, (Call::GetReal, Type::Real))
        })
    }

    /// [`get_real`](Self::get_real), with `unknown` taking over a call that names a value
    /// reference past the Real variables (FMI 3.0 numbers `time` and more there).
    #[inline(always)]
    pub fn get_real_or(
        &mut self,
        vrs: &[u32],
        out: &mut [f64],
        unknown: impl FnOnce(&mut Self, (&[u32], &mut [f64]), u32) -> fmi2Status,
    ) -> fmi2Status {
        if self.layout.derivative_range.is_some()
            && vrs.iter().any(|vr| self.layout.is_derivative(*vr))
            && let Err(status) = self.refresh_derivatives(self.api.name(Call::GetReal))
        {
            return status;
        }
        self.read(
            |v| &v.real,
            (vrs, out),
            (Call::GetReal, Type::Real),
            unknown,
        )
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> fmi2Status {
        let access = (Call::GetInteger, Type::Integer);
        self.read(
            |v| &v.integer,
            (vrs, out),
            access,
            |inst, _, vr| {
                inst.unknown_in(
                    inst.layout.integer.len(),
                    vr,
                    (Call::GetInteger, Type::Integer),
                )
            },
        )
    }

    /// This FMU has no Boolean or String variables: any value reference is unknown.
    pub fn no_variables_of_type(&self, vrs: &[u32], function: &str, type_name: &str) -> fmi2Status {
        match vrs.first() {
            None => fmi2OK,
            Some(vr) => self.unknown_reference(0, *vr, function, type_name),
        }
    }

    /// Checks the whole batch before writing any of it, so that a rejected call changes nothing.
    #[cold]
    #[inline(never)]
    fn not_settable(&self, v: &Variable, function: &str) -> fmi2Status {
        let what = match v.causality {
            Causality::Parameter => format!("fixed parameter `{}`", v.name),
            Causality::Input => format!("input `{}`", v.name),
            Causality::Output => format!("output `{}`", v.name),
            Causality::Local => format!("local variable `{}`", v.name),
        };
        let reason = match v.causality {
            Causality::Output | Causality::Local => "it is computed by the FMU".to_string(),
            _ => format!("not allowed in state {}", self.api.state_name(self.machine)),
        };
        self.error(&format!("{function}: {what} cannot be set: {reason}"))
    }

    #[cold]
    #[inline(never)]
    fn not_finite(&self, v: &Variable, value: f64) -> fmi2Status {
        self.error(&format!(
            "{}: `{}` = {value} rejected: the value must be finite; `{}` keeps {}",
            self.api.name(Call::SetReal),
            v.name,
            v.name,
            self.core.values.real[v.value_reference as usize]
        ))
    }

    #[cold]
    #[inline(never)]
    fn rejected(&self, function: &str, v: &Variable, value: &str, reason: &str) -> fmi2Status {
        self.error(&format!(
            "{function}: `{}` = {value} rejected: {reason}",
            v.name
        ))
    }

    fn mark_changed(&mut self, any_parameter: bool) {
        if any_parameter || self.live_state() == State::InitializationMode {
            self.core.model = None;
            self.core.outputs = Outputs::Stale;
        } else if self.layout.feedthrough {
            self.core.outputs = Outputs::Stale;
        }
    }

    /// The checks every set makes before a value is written: known, settable now. Returns
    /// whether it is a parameter.
    #[inline]
    fn check_set(
        &self,
        (table, variables): (&[Settable], &[&'static Variable]),
        vr: u32,
        (access, unknown): (Access, impl Fn(&Self, u32) -> fmi2Status),
    ) -> Result<bool, fmi2Status> {
        let Some(slot) = table.get(vr as usize) else {
            return Err(unknown(self, vr));
        };
        if slot.states & self.live_state() as u16 == 0 {
            return Err(self.not_settable(variables[vr as usize], self.names(access).0));
        }
        Ok(slot.parameter)
    }

    /// The model's checks of the parameters among `vrs` (`table` and `variables` of one type).
    #[cold]
    #[inline(never)]
    fn check_parameters<T: Copy + std::fmt::Display>(
        &self,
        (table, variables): (&[Settable], &[&'static Variable]),
        (vrs, values): (&[u32], &[T]),
        check: fn(u32, T, &Values) -> Result<(), String>,
        access: Access,
    ) -> Result<(), fmi2Status> {
        let function = self.names(access).0;
        for (vr, value) in vrs.iter().zip(values) {
            if table[*vr as usize].parameter
                && let Err(e) = check(*vr, *value, &self.core.values)
            {
                let v = variables[*vr as usize];
                return Err(self.rejected(function, v, &value.to_string(), &e));
            }
        }
        Ok(())
    }

    #[inline(always)]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        self.set_real_or(vrs, values, |inst, vr| {
            inst.unknown_in(inst.layout.real.len(), vr, (Call::SetReal, Type::Real))
        })
    }

    /// [`set_real`](Self::set_real), with `unknown` refusing a value reference past the Real
    /// variables (FMI 3.0 names what it is instead).
    #[inline(always)]
    pub fn set_real_or(
        &mut self,
        vrs: &[u32],
        values: &[f64],
        unknown: impl Fn(&Self, u32) -> fmi2Status,
    ) -> fmi2Status {
        let mut any_parameter = false;
        let access = (Call::SetReal, Type::Real);
        for (vr, value) in vrs.iter().zip(values) {
            let table = (&self.layout.real_settable[..], &self.layout.real[..]);
            match self.check_set(table, *vr, (access, &unknown)) {
                Ok(parameter) => any_parameter |= parameter,
                Err(s) => return s,
            }
            if !value.is_finite() {
                return self.not_finite(self.layout.real[*vr as usize], *value);
            }
        }
        // The model's own checks apply to parameters only, so the per-step input loop above
        // stays free of calls.
        let table = (&self.layout.real_settable[..], &self.layout.real[..]);
        if any_parameter
            && let Err(s) = self.check_parameters(table, (vrs, values), M::check_real, access)
        {
            return s;
        }
        for (vr, value) in vrs.iter().zip(values) {
            self.core.values.real[*vr as usize] = *value;
        }
        if !vrs.is_empty() {
            self.mark_changed(any_parameter);
        }
        fmi2OK
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        let mut any_parameter = false;
        let access = (Call::SetInteger, Type::Integer);
        let unknown = |inst: &Self, vr| {
            inst.unknown_in(
                inst.layout.integer.len(),
                vr,
                (Call::SetInteger, Type::Integer),
            )
        };
        for vr in vrs {
            let table = (&self.layout.integer_settable[..], &self.layout.integer[..]);
            match self.check_set(table, *vr, (access, unknown)) {
                Ok(parameter) => any_parameter |= parameter,
                Err(s) => return s,
            }
        }
        let table = (&self.layout.integer_settable[..], &self.layout.integer[..]);
        if any_parameter
            && let Err(s) = self.check_parameters(table, (vrs, values), M::check_integer, access)
        {
            return s;
        }
        for (vr, value) in vrs.iter().zip(values) {
            self.core.values.integer[*vr as usize] = *value;
        }
        if !vrs.is_empty() {
            self.mark_changed(any_parameter);
        }
        fmi2OK
    }

    #[inline(always)]
    pub fn do_step(&mut self, point: f64, h: f64) -> fmi2Status {
        let time = self.core.time;
        // Named only in a message: this runs at every step.
        let api = self.api;
        let name = || api.name(Call::DoStep);
        // Plain comparisons (NaN fails them): this runs at every step.
        if !(h > 0.0 && h < f64::INFINITY) {
            return self.error(&format!(
                "{}: communicationStepSize must be positive and finite, got {h}",
                name()
            ));
        }
        // The time reached must be a number too: a step from near f64::MAX would overflow it.
        if !(point + h).is_finite() {
            return self.error(&format!(
                "{}: a step from {point} by {h} ends at {}: the time overflows",
                name(),
                point + h
            ));
        }
        let off = (point - time).abs();
        if off.is_nan() || off > time_tolerance(time, h) {
            return self.error(&format!(
                "{}: currentCommunicationPoint {point} does not match the instance's time {time}",
                name()
            ));
        }
        if let Some(stop) = self.core.stop_time
            && point + h > stop + time_tolerance(stop, h)
        {
            return self.error(&format!(
                "{}: step from {point} by {h} would pass the stop time {stop} set in {}",
                name(),
                self.api.name(Call::SetupExperiment)
            ));
        }
        // The model steps from the instance's own time: outputs were sampled at it, and the
        // caller's point may differ from it by rounding.
        // Without feedthrough the outputs do not depend on the inputs: nothing to recompute.
        let result = self
            .refresh_outputs(self.layout.feedthrough)
            .and_then(|()| {
                let core = &mut self.core;
                match core.model.as_mut() {
                    Some(model) => model.do_step(&mut core.values, core.time, h),
                    None => Err("model not initialized".to_string()),
                }
            });
        match result {
            Ok(()) => {
                self.core.time = point + h;
                self.core.outputs = Outputs::Held;
                fmi2OK
            }
            Err(e) => {
                self.enter(State::Error);
                self.error(&format!("{} at t = {point}, h = {h}: {e}", name()))
            }
        }
    }

    pub fn time(&self) -> f64 {
        self.core.time
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    pub fn snapshot(&self) -> Box<Snapshot<M>> {
        Box::new(Snapshot {
            core: self.core.clone(),
        })
    }

    /// Hand a state out to the importer; this instance keeps ownership.
    pub fn adopt(&mut self, snapshot: Box<Snapshot<M>>) -> *mut Snapshot<M> {
        let raw = Box::into_raw(snapshot);
        self.states.push(raw);
        raw
    }

    /// True when this instance handed `state` out and has not freed it.
    pub fn owns(&self, state: *mut Snapshot<M>) -> bool {
        self.states.contains(&state)
    }

    /// Free a state this instance owns (callers have checked with `owns`).
    pub fn release(&mut self, state: &mut Snapshot<M>) {
        let state: *mut Snapshot<M> = state;
        if let Some(i) = self.states.iter().position(|&p| p == state) {
            self.states.swap_remove(i);
            // SAFETY: from Box::into_raw, removed from `states` so freed exactly once.
            drop(unsafe { Box::from_raw(state) });
        }
    }

    pub fn overwrite_snapshot(&self, target: &mut Snapshot<M>) {
        target.core = self.core.clone();
    }

    pub fn restore(&mut self, snapshot: &Snapshot<M>) -> fmi2Status {
        self.core = snapshot.core.clone();
        self.machine = Machine::Live(self.core.state);
        fmi2OK
    }

    pub fn serialize(&self, snapshot: &Snapshot<M>) -> Vec<u8> {
        let c = &snapshot.core;
        let mut e = Encoder::default();
        e.u64(c.state as u64);
        e.f64(c.time);
        e.f64(c.start_time);
        e.u8(u8::from(c.stop_time.is_some()));
        e.f64(c.stop_time.unwrap_or(0.0));
        e.u8(match c.outputs {
            Outputs::Fresh => 0,
            Outputs::Stale => 1,
            Outputs::Held => 2,
        });
        e.u64(c.values.real.len() as u64);
        c.values.real.iter().for_each(|v| e.f64(*v));
        e.u64(c.values.integer.len() as u64);
        c.values.integer.iter().for_each(|v| e.i32(*v));
        match &c.model {
            Some(m) => {
                e.u8(1);
                m.encode(&mut e);
            }
            None => e.u8(0),
        }
        if M::info().sample_clock.is_some() {
            e.u8(u8::from(c.clock_ticking));
        }
        codec::frame(M::info().guid(), e)
    }

    pub fn deserialize(&self, data: &[u8]) -> Result<Box<Snapshot<M>>, DecodeError> {
        let mut d = codec::unframe(M::info().guid(), data)?;
        let bad = |what: &str| DecodeError(format!("invalid state data: {what}"));
        let state = u16::try_from(d.u64()?)
            .ok()
            .and_then(State::from_bits)
            .ok_or_else(|| bad("unknown FMI state"))?;
        if !self.interface.has(state) {
            return Err(bad(&format!(
                "the state was taken in {} of the other interface (this instance is {:?})",
                Machine::Live(state),
                self.interface
            )));
        }
        let time = d.finite()?;
        let start_time = d.finite()?;
        let has_stop = d.u8()? == 1;
        let stop = d.f64()?;
        let outputs = match d.u8()? {
            0 => Outputs::Fresh,
            1 => Outputs::Stale,
            2 => Outputs::Held,
            _ => return Err(bad("unknown output status")),
        };
        let n_real = d.u64()?;
        if n_real != self.layout.real.len() as u64 {
            return Err(bad("wrong number of Real variables"));
        }
        let real = (0..n_real)
            .map(|_| d.finite())
            .collect::<Result<Vec<_>, _>>()?;
        let n_int = d.u64()?;
        if n_int != self.layout.integer.len() as u64 {
            return Err(bad("wrong number of Integer variables"));
        }
        let integer = (0..n_int).map(|_| d.i32()).collect::<Result<Vec<_>, _>>()?;
        let values = Values { real, integer };
        let model = match d.u8()? {
            0 => None,
            1 => Some(M::decode(&mut d, &values)?),
            _ => return Err(bad("model flag")),
        };
        let clock_ticking = match M::info().sample_clock {
            None => false,
            Some(_) => match d.u8()? {
                0 => false,
                1 => true,
                _ => return Err(bad("clock flag")),
            },
        };
        if clock_ticking && state != State::EventMode {
            return Err(bad("a clock ticks outside Event Mode"));
        }
        if !d.is_empty() {
            return Err(bad("trailing bytes after the model state"));
        }
        Ok(Box::new(Snapshot {
            core: Core {
                state,
                values,
                model,
                time,
                start_time,
                stop_time: has_stop.then_some(stop),
                outputs,
                clock_ticking,
            },
        }))
    }
}

impl<M: Model> Drop for Instance<M> {
    /// fmi2FreeInstance frees everything the FMU allocated, FMU states the importer kept included.
    fn drop(&mut self) {
        for state in self.states.drain(..) {
            // SAFETY: from Box::into_raw and still owned, as in `release`.
            drop(unsafe { Box::from_raw(state) });
        }
    }
}

/// Helper for `Model::decode` implementations.
pub fn decode_finite_array<const N: usize>(d: &mut Decoder) -> Result<[f64; N], DecodeError> {
    let mut out = [0.0; N];
    for slot in &mut out {
        *slot = d.finite()?;
    }
    Ok(out)
}
