//! The FMI 3.0 fuzz harness: inputs decode into FMI 3.0 calls (Co-Simulation and Model Exchange)
//! made through the exported C functions, with the checks of the FMI 2.0 harness:
//! - every fmi3Error/fmi3Fatal of a live instance comes with a logged message of that severity,
//!   and a NULL instance gets fmi3Error;
//! - a fatal instance refuses everything but fmi3FreeInstance; any other takes fmi3Reset;
//! - Float64 values read with fmi3OK are finite, after any sequence of steps or integration;
//! - a changed serialized state is refused; a state is freed only by the instance that owns it;
//! - nothing crashes, hangs or touches memory it should not.

mod api;
mod ops;

use crate::ops::{Blob, Guid, Point, Real, Refs, Slot, StateRef, Text};
use crate::{
    OneOf, Reached, VrArray, blob_bytes, cstring, cycled, each_op, each_op_or, out_ptr, pick,
    replay_with, texts,
};
pub use api::Api3;
use fmi_export::fmi3::ffi::*;
use ops::{ClockOp3, Op3};
use std::ffi::{CStr, c_char};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

const MAX_BLOBS: usize = 8;
/// The input byte before a clock op (`ClockOp3`).
const CLOCK_OP_MARKER: u8 = 0xC1;

#[derive(Default)]
struct Log {
    lines: Mutex<Vec<fmi3Status>>,
}

unsafe extern "C" fn capture(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    _: fmi3String,
    message: fmi3String,
) {
    let log = unsafe { &*(env as *const Log) };
    assert!(
        !message.is_null() && !unsafe { CStr::from_ptr(message) }.is_empty(),
        "an empty message"
    );
    if let Ok(mut lines) = log.lines.lock() {
        lines.push(status);
    }
}

struct Live {
    c: fmi3Instance,
    log: Box<Log>,
    fatal: bool,
    states: Vec<fmi3FMUState>,
}

struct Harness<'a> {
    api: &'a Api3,
    reached: Reached,
    slots: [Option<Live>; 2],
    /// States freed by fmi3FreeFMUState or with their instance: dangling, passed back on purpose.
    freed: Vec<fmi3FMUState>,
    blobs: Vec<Vec<u8>>,
    resources: std::ffi::CString,
}

impl<'a> Harness<'a> {
    fn new(api: &'a Api3) -> Self {
        Harness {
            api,
            reached: Reached::default(),
            slots: [None, None],
            freed: Vec::new(),
            blobs: Vec::new(),
            resources: cstring(&format!("{}/", std::env::temp_dir().display())),
        }
    }

    fn index(slot: Slot) -> usize {
        usize::from(slot.0 % 2)
    }

    fn instance(&self, slot: Slot) -> fmi3Instance {
        self.slots[Self::index(slot)]
            .as_ref()
            .map_or(null_mut(), |l| l.c)
    }

    fn is_fatal(&self, slot: Slot) -> bool {
        self.slots[Self::index(slot)]
            .as_ref()
            .is_some_and(|l| l.fatal)
    }

    /// Make one call on `slot` and check the status against the log and the fatal flag.
    fn call(
        &mut self,
        slot: Slot,
        what: &str,
        body: impl FnOnce(fmi3Instance) -> fmi3Status,
    ) -> fmi3Status {
        let i = Self::index(slot);
        let Some(live) = &self.slots[i] else {
            let status = body(null_mut());
            assert_eq!(status, fmi3Error, "{what} on a NULL instance");
            return status;
        };
        let before = live.log.lines.lock().expect("log").len();
        let was_fatal = live.fatal;
        let status = body(live.c);
        assert!(
            (fmi3OK..=fmi3Fatal).contains(&status),
            "{what} returned {status}"
        );
        let lines = live.log.lines.lock().expect("log");
        if status >= fmi3Error {
            assert!(
                lines[before..].iter().any(|s| *s >= fmi3Error),
                "{what} returned {status} without an error message"
            );
        }
        drop(lines);
        if was_fatal {
            assert_eq!(status, fmi3Error, "{what} accepted by a fatal instance");
        }
        if status >= fmi3Error {
            self.reached.errors += 1;
        }
        if status == fmi3Fatal {
            self.slots[i].as_mut().expect("live").fatal = true;
        }
        status
    }

    fn states(&self, slot: Slot) -> &[fmi3FMUState] {
        self.slots[Self::index(slot)]
            .as_ref()
            .map_or(&[], |l| &l.states)
    }

    fn state_pointer(&self, slot: Slot, which: StateRef) -> fmi3FMUState {
        let other = Slot(slot.0.wrapping_add(1));
        match which {
            StateRef::Own(i) => pick(self.states(slot), i),
            StateRef::Other(i) => pick(self.states(other), i),
            StateRef::Freed(i) => pick(&self.freed, i),
            StateRef::Null => None,
        }
        .unwrap_or(null_mut())
    }

    fn keep_state(&mut self, slot: Slot, state: fmi3FMUState) {
        let live = self.slots[Self::index(slot)].as_mut().expect("live");
        if !live.states.contains(&state) {
            live.states.push(state);
        }
    }

    fn refs(&self, refs: &Refs) -> VrArray {
        let (vrs, null) = match refs {
            Refs::Known(idx) => (
                idx.iter()
                    .filter_map(|&i| pick(&self.api.value_references, i))
                    .collect(),
                false,
            ),
            Refs::Raw(vrs) => (vrs.clone(), false),
            Refs::Null(n) => (vec![0; usize::from(*n)], true),
        };
        VrArray { vrs, null }
    }

    /// The instance's time, read as the Float64 `time`.
    fn time(&self, slot: Slot) -> f64 {
        let c = self.instance(slot);
        let mut t = 0.0;
        if !c.is_null() && !self.is_fatal(slot) {
            let time_vr = self.api.value_references
                [self.api.value_references.len() - 1 - self.api.event_indicators];
            unsafe { (self.api.get_float64)(c, &time_vr, 1, &mut t, 1) };
        }
        t
    }

    /// After a successful step every Float64 must be readable and finite.
    fn check_outputs(&mut self, slot: Slot) {
        let vrs = self.api.float64_references.clone();
        let mut out = vec![f64::NAN; vrs.len()];
        let get = self.api.get_float64;
        let status = self.call(slot, "fmi3GetFloat64(all)", |c| unsafe {
            get(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), vrs.len())
        });
        assert_eq!(
            status, fmi3OK,
            "all Float64 variables readable after a step"
        );
        assert!(
            out.iter().all(|v| v.is_finite()),
            "non-finite value {out:?}"
        );
    }

    fn free(&mut self, slot: Slot) {
        if let Some(live) = self.slots[Self::index(slot)].take() {
            unsafe { (self.api.free_instance)(live.c) };
            self.freed.extend(live.states);
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn instantiate(
        &mut self,
        slot: Slot,
        model_exchange: bool,
        name: Text,
        token: Guid,
        resources: Option<Text>,
        (event_mode_used, required, log, logging_on): (bool, u8, bool, bool),
    ) {
        let api = self.api;
        self.free(slot);
        let name = match name {
            Text::Some(s) => Some(cstring(&s)),
            Text::Null => None,
        };
        let token = match token {
            Guid::Right => Some(cstring(api.token)),
            Guid::Wrong(s) => Some(cstring(&s)),
            Guid::Null => None,
        };
        let resources = match resources {
            None => Some(self.resources.clone()),
            Some(Text::Some(s)) => Some(cstring(&s)),
            Some(Text::Null) => None,
        };
        let sink = Box::new(Log::default());
        let env = &*sink as *const Log as fmi3InstanceEnvironment;
        let callback: fmi3LogMessageCallback = if log { Some(capture) } else { None };
        let p = |s: &Option<std::ffi::CString>| s.as_ref().map_or(null(), |s| s.as_ptr());
        let required_vrs = vec![0u32; usize::from(required % 4)];
        let c = unsafe {
            if model_exchange {
                (api.instantiate_me)(
                    p(&name),
                    p(&token),
                    p(&resources),
                    0,
                    u8::from(logging_on),
                    env,
                    callback,
                )
            } else {
                (api.instantiate_cs)(
                    p(&name),
                    p(&token),
                    p(&resources),
                    0,
                    u8::from(logging_on),
                    u8::from(event_mode_used),
                    0,
                    required_vrs.as_ptr(),
                    required_vrs.len(),
                    env,
                    callback,
                    None,
                )
            }
        };
        if c.is_null() {
            if log {
                assert!(
                    !sink.lines.lock().expect("log").is_empty(),
                    "instantiation refused without a message"
                );
            }
            return;
        }
        self.reached.instances += 1;
        assert!(
            name.is_some() && token == Some(cstring(api.token)),
            "instantiated without name or right token"
        );
        assert!(
            !model_exchange || api.model_exchange,
            "a Co-Simulation-only FMU instantiated for Model Exchange"
        );
        assert!(
            model_exchange || api.clock.is_none(),
            "a clocked FMU instantiated for Co-Simulation"
        );
        assert!(
            model_exchange || (!event_mode_used && required_vrs.is_empty()),
            "accepted what it cannot honour"
        );
        if !log {
            // Without logMessage the reasons are lost: keep the instance out of the log checks.
            unsafe { (api.free_instance)(c) };
            return;
        }
        self.slots[Self::index(slot)] = Some(Live {
            c,
            log: sink,
            fatal: false,
            states: Vec::new(),
        });
    }

    fn apply(&mut self, op: Op3) {
        let api = self.api;
        match op {
            Op3::Instantiate {
                slot,
                model_exchange,
                name,
                token,
                resources,
                event_mode_used,
                required,
                log,
                logging_on,
            } => self.instantiate(
                slot,
                model_exchange,
                name,
                token,
                resources,
                (event_mode_used, required, log, logging_on),
            ),
            Op3::Free(slot) => self.free(slot),
            Op3::SetDebugLogging {
                slot,
                on,
                categories,
                count,
            } => {
                let (_owned, pointers) = texts(categories.as_deref().unwrap_or(&[]));
                let (ptr, n) = match &categories {
                    Some(_) => (pointers.as_ptr(), pointers.len()),
                    None => (null(), usize::from(count)),
                };
                self.call(slot, "fmi3SetDebugLogging", |c| unsafe {
                    (api.set_debug_logging)(c, u8::from(on), n, ptr)
                });
            }
            Op3::EnterInitializationMode {
                slot,
                tolerance,
                start,
                stop,
            } => {
                self.call(slot, "fmi3EnterInitializationMode", |c| unsafe {
                    (api.enter_initialization_mode)(
                        c,
                        u8::from(tolerance.is_some()),
                        tolerance.map_or(0.0, Real::value),
                        start.value(),
                        u8::from(stop.is_some()),
                        stop.map_or(0.0, Real::value),
                    )
                });
            }
            Op3::ExitInitializationMode(slot) => {
                self.call(slot, "fmi3ExitInitializationMode", |c| unsafe {
                    (api.exit_initialization_mode)(c)
                });
            }
            Op3::EnterEventMode(slot) => {
                self.call(slot, "fmi3EnterEventMode", |c| unsafe {
                    (api.enter_event_mode)(c)
                });
            }
            Op3::Terminate(slot) => {
                self.call(slot, "fmi3Terminate", |c| unsafe { (api.terminate)(c) });
            }
            Op3::Reset(slot) => {
                let (fatal, live) = (self.is_fatal(slot), !self.instance(slot).is_null());
                let status = self.call(slot, "fmi3Reset", |c| unsafe { (api.reset)(c) });
                if live && !fatal {
                    assert_eq!(status, fmi3OK, "fmi3Reset refused by a non-fatal instance");
                }
            }
            Op3::GetFloat64 {
                slot,
                refs,
                count_error,
                null_values,
            } => {
                let vr = self.refs(&refs);
                let n = vr.len().saturating_add_signed(isize::from(count_error % 3));
                let mut out = vec![f64::NAN; n.max(vr.len())];
                let values = out_ptr(&mut out, null_values);
                let status = self.call(slot, "fmi3GetFloat64", |c| unsafe {
                    (api.get_float64)(c, vr.ptr(), vr.len(), values, n)
                });
                if status == fmi3OK {
                    assert!(
                        out[..vr.len()].iter().all(|v| v.is_finite()),
                        "fmi3GetFloat64 of {:?} gave {out:?}",
                        vr.vrs
                    );
                }
            }
            Op3::SetFloat64 {
                slot,
                refs,
                values,
                count_error,
            } => {
                let vr = self.refs(&refs);
                let v: Vec<f64> = cycled(&values, vr.len(), Real::Zero)
                    .into_iter()
                    .map(Real::value)
                    .collect();
                let n = vr
                    .len()
                    .saturating_add_signed(isize::from(count_error % 3))
                    .min(v.len());
                self.call(slot, "fmi3SetFloat64", |c| unsafe {
                    (api.set_float64)(c, vr.ptr(), vr.len(), v.as_ptr(), n)
                });
            }
            Op3::GetInt32 {
                slot,
                refs,
                null_values,
            } => {
                let vr = self.refs(&refs);
                let mut out = vec![0; vr.len()];
                let values = out_ptr(&mut out, null_values);
                self.call(slot, "fmi3GetInt32", |c| unsafe {
                    (api.get_int32)(c, vr.ptr(), vr.len(), values, vr.len())
                });
            }
            Op3::SetInt32 { slot, refs, values } => {
                let vr = self.refs(&refs);
                let v = cycled(&values, vr.len(), 0);
                self.call(slot, "fmi3SetInt32", |c| unsafe {
                    (api.set_int32)(c, vr.ptr(), vr.len(), v.as_ptr(), vr.len())
                });
            }
            Op3::OtherType { slot, refs, which } => {
                let vr = self.refs(&refs);
                let n = vr.len();
                let status = self.call(slot, "a type without variables", |c| unsafe {
                    match which % 3 {
                        0 => (api.get_boolean)(c, vr.ptr(), n, vec![0u8; n].as_mut_ptr(), n),
                        1 => (api.set_uint64)(c, vr.ptr(), n, vec![0u64; n].as_ptr(), n),
                        _ => (api.get_clock)(c, vr.ptr(), n, vec![0u8; n].as_mut_ptr()),
                    }
                });
                let clocked = which % 3 == 2 && api.clock.is_some();
                assert!(
                    status != fmi3OK || n == 0 || clocked,
                    "a value of a type the model has none of"
                );
            }
            Op3::GetFmuState {
                slot,
                into,
                null_pointer,
            } => {
                let mut state = into
                    .and_then(|i| pick(self.states(slot), i))
                    .unwrap_or(null_mut());
                let target = if null_pointer {
                    null_mut()
                } else {
                    &mut state as *mut fmi3FMUState
                };
                let status = self.call(slot, "fmi3GetFMUState", |c| unsafe {
                    (api.get_fmu_state)(c, target)
                });
                if status == fmi3OK && !null_pointer {
                    self.keep_state(slot, state);
                }
            }
            Op3::SetFmuState(slot, which) => {
                let state = self.state_pointer(slot, which);
                let status = self.call(slot, "fmi3SetFMUState", |c| unsafe {
                    (api.set_fmu_state)(c, state)
                });
                if status == fmi3OK {
                    self.reached.restores += 1;
                    assert!(
                        self.states(slot).contains(&state),
                        "restored a state it does not own"
                    );
                }
            }
            Op3::FreeFmuState(slot, which) => {
                let original = self.state_pointer(slot, which);
                let mut state = original;
                let status = self.call(slot, "fmi3FreeFMUState", |c| unsafe {
                    (api.free_fmu_state)(c, &mut state)
                });
                if status == fmi3OK && !original.is_null() {
                    assert!(state.is_null(), "fmi3FreeFMUState left the pointer set");
                    let live = self.slots[Self::index(slot)].as_mut().expect("live");
                    let at = live
                        .states
                        .iter()
                        .position(|&s| s == original)
                        .expect("freed a state it does not own");
                    live.states.swap_remove(at);
                    self.freed.push(original);
                }
            }
            Op3::SerializedSize {
                slot,
                state,
                null_size,
            } => {
                let state = self.state_pointer(slot, state);
                let mut size = 0usize;
                let target = if null_size {
                    null_mut()
                } else {
                    &mut size as *mut usize
                };
                self.call(slot, "fmi3SerializedFMUStateSize", |c| unsafe {
                    (api.serialized_fmu_state_size)(c, state, target)
                });
            }
            Op3::Serialize {
                slot,
                state,
                size_error,
                null_buffer,
            } => {
                let state = self.state_pointer(slot, state);
                let mut size = 0usize;
                let c = self.instance(slot);
                if !c.is_null() && !self.is_fatal(slot) {
                    unsafe { (api.serialized_fmu_state_size)(c, state, &mut size) };
                }
                let size = size.saturating_add_signed(isize::from(size_error));
                let mut buffer = vec![0u8; size];
                let ptr = if null_buffer {
                    null_mut()
                } else {
                    buffer.as_mut_ptr()
                };
                let status = self.call(slot, "fmi3SerializeFMUState", |c| unsafe {
                    (api.serialize_fmu_state)(c, state, ptr, size)
                });
                if status == fmi3OK && !null_buffer && self.blobs.len() < MAX_BLOBS {
                    self.blobs.push(buffer);
                }
            }
            Op3::Deserialize { slot, blob, into } => self.deserialize(slot, blob, into),
            Op3::Derivative {
                slot,
                adjoint,
                unknowns,
                knowns,
                seed,
                seed_error,
                sensitivity_error,
            } => {
                let (u, k) = (self.refs(&unknowns), self.refs(&knowns));
                let seeds = if adjoint { u.len() } else { k.len() };
                let results = if adjoint { k.len() } else { u.len() };
                let n_seed = seeds.saturating_add_signed(isize::from(seed_error % 2));
                let n_out = results.saturating_add_signed(isize::from(sensitivity_error % 2));
                let v: Vec<f64> = cycled(&seed, n_seed.max(seeds), Real::Zero)
                    .into_iter()
                    .map(Real::value)
                    .collect();
                let mut out = vec![f64::NAN; n_out.max(results)];
                let f = if adjoint {
                    api.adjoint
                } else {
                    api.directional
                };
                let status = self.call(slot, "a derivative", |c| unsafe {
                    f(
                        c,
                        u.ptr(),
                        u.len(),
                        k.ptr(),
                        k.len(),
                        v.as_ptr(),
                        n_seed,
                        out.as_mut_ptr(),
                        n_out,
                    )
                });
                if status == fmi3OK {
                    assert!(
                        out[..results].iter().all(|x| x.is_finite()),
                        "a non-finite derivative {out:?}"
                    );
                }
            }
            Op3::DoStep {
                slot,
                point,
                h,
                null_flags,
            } => {
                let t = match point {
                    Point::Current(offset) => self.time(slot) + offset.value(),
                    Point::Absolute(t) => t.value(),
                };
                let (mut a, mut b, mut e, mut last) = (0u8, 0u8, 0u8, 0.0);
                let flag = |f: &mut u8| if null_flags { null_mut() } else { f as *mut u8 };
                let (pa, pb, pe) = (flag(&mut a), flag(&mut b), flag(&mut e));
                let status = self.call(slot, "fmi3DoStep", |c| unsafe {
                    (api.do_step)(c, t, h.value(), 1, pa, pb, pe, &mut last)
                });
                if status == fmi3OK {
                    self.reached.steps += 1;
                    assert_eq!(
                        (a, b, e),
                        (0, 0, 0),
                        "an event, a termination or an early return"
                    );
                    self.check_outputs(slot);
                }
            }
            Op3::Run { slot, h, steps } => {
                for _ in 0..steps {
                    let t = self.time(slot);
                    let (mut a, mut b, mut e, mut last) = (0u8, 0u8, 0u8, 0.0);
                    let status = self.call(slot, "fmi3DoStep", |c| unsafe {
                        (api.do_step)(c, t, h.value(), 1, &mut a, &mut b, &mut e, &mut last)
                    });
                    if status != fmi3OK {
                        return;
                    }
                    self.reached.steps += 1;
                }
                if !self.instance(slot).is_null() && steps > 0 {
                    self.check_outputs(slot);
                }
            }
            Op3::UpdateDiscreteStates { slot, null_flags } => {
                let mut flags = [0u8; 5];
                let mut next = 0.0;
                let p = flags
                    .each_mut()
                    .map(|f| if null_flags { null_mut() } else { f as *mut u8 });
                self.call(slot, "fmi3UpdateDiscreteStates", |c| unsafe {
                    (api.update_discrete_states)(c, p[0], p[1], p[2], p[3], p[4], &mut next)
                });
            }
            Op3::EnterContinuousTimeMode(slot) => {
                self.call(slot, "fmi3EnterContinuousTimeMode", |c| unsafe {
                    (api.enter_continuous_time_mode)(c)
                });
            }
            Op3::CompletedIntegratorStep { slot, null_flags } => {
                let (mut a, mut b) = (0u8, 0u8);
                let (pa, pb) = if null_flags {
                    (null_mut(), null_mut())
                } else {
                    (&mut a as *mut u8, &mut b as *mut u8)
                };
                self.call(slot, "fmi3CompletedIntegratorStep", |c| unsafe {
                    (api.completed_integrator_step)(c, 1, pa, pb)
                });
            }
            Op3::SetTime(slot, point) => {
                let t = match point {
                    Point::Current(offset) => self.time(slot) + offset.value(),
                    Point::Absolute(t) => t.value(),
                };
                self.call(slot, "fmi3SetTime", |c| unsafe { (api.set_time)(c, t) });
            }
            Op3::SetContinuousStates {
                slot,
                values,
                count,
                null_values,
            } => {
                let n = count.map_or(api.states, usize::from);
                let v: Vec<f64> = cycled(&values, n, Real::Zero)
                    .into_iter()
                    .map(Real::value)
                    .collect();
                let ptr = if null_values { null() } else { v.as_ptr() };
                self.call(slot, "fmi3SetContinuousStates", |c| unsafe {
                    (api.set_continuous_states)(c, ptr, n)
                });
            }
            Op3::GetVector {
                slot,
                which,
                count,
                null_values,
            } => {
                let (f, n) = match which % 4 {
                    0 => (api.get_derivatives, api.states),
                    1 => (api.get_event_indicators, api.event_indicators),
                    2 => (api.get_continuous_states, api.states),
                    _ => (api.get_nominals, api.states),
                };
                let n = count.map_or(n, usize::from);
                let mut out = vec![f64::NAN; n];
                let ptr = out_ptr(&mut out, null_values);
                let status =
                    self.call(slot, "a Model Exchange vector", |c| unsafe { f(c, ptr, n) });
                if status == fmi3OK {
                    assert!(out.iter().all(|v| v.is_finite()), "non-finite {out:?}");
                }
            }
            Op3::Integrate { slot, h, steps } => self.integrate(slot, h.value(), steps),
            Op3::Unsupported(slot, which) => {
                let status = self.call(slot, "an unsupported function", |c| unsafe {
                    match which % 3 {
                        0 => (api.enter_step_mode)(c),
                        1 => (api.enter_configuration_mode)(c),
                        _ => (api.evaluate_discrete_states)(c),
                    }
                });
                assert_eq!(
                    status, fmi3Error,
                    "an unsupported function answered {status}"
                );
            }
            Op3::Version => {
                let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_owned();
                assert_eq!(text((api.version)()).to_str(), Ok("3.0"));
            }
        }
    }

    fn deserialize(&mut self, slot: Slot, blob: Blob, into: Option<u8>) {
        let Some((bytes, changed, null_bytes)) = blob_bytes(&self.blobs, blob) else {
            return;
        };
        let mut state = into
            .and_then(|i| pick(self.states(slot), i))
            .unwrap_or(null_mut());
        let ptr = if null_bytes { null() } else { bytes.as_ptr() };
        let deserialize = self.api.deserialize_fmu_state;
        let status = self.call(slot, "fmi3DeserializeFMUState", |c| unsafe {
            deserialize(c, ptr, bytes.len(), &mut state)
        });
        if changed && status == fmi3Error {
            self.reached.refused_blobs += 1;
        }
        if status == fmi3OK {
            self.reached.deserialized += 1;
            assert!(!changed, "accepted a corrupted state blob");
            self.keep_state(slot, state);
        }
    }

    fn clock(&mut self, slot: Slot, refs: &Refs, which: u8, active: bool) {
        let api = self.api;
        let vr = self.refs(refs);
        let n = vr.len();
        let (mut values, mut qualifiers) = (vec![0.0; n], vec![-1; n]);
        let status = self.call(slot, "a clock function", |c| unsafe {
            match which % 4 {
                0 => (api.set_clock)(c, vr.ptr(), n, vec![u8::from(active); n].as_ptr()),
                1 => (api.get_clock)(c, vr.ptr(), n, vec![0u8; n].as_mut_ptr()),
                2 => (api.get_interval_decimal)(
                    c,
                    vr.ptr(),
                    n,
                    values.as_mut_ptr(),
                    qualifiers.as_mut_ptr(),
                ),
                _ => (api.get_shift_decimal)(c, vr.ptr(), n, values.as_mut_ptr()),
            }
        });
        if status == fmi3OK && n > 0 {
            assert!(api.clock.is_some(), "a clock call accepted without clocks");
            assert!(
                values.iter().all(|v| v.is_finite() && *v >= 0.0),
                "an interval or shift {values:?}"
            );
            if which % 4 == 2 {
                assert!(
                    qualifiers
                        .iter()
                        .all(|q| [fmi3IntervalChanged, fmi3IntervalUnchanged].contains(q)),
                    "qualifiers {qualifiers:?}"
                );
                assert!(values.iter().all(|v| *v > 0.0), "a zero interval");
            }
        }
    }

    /// One tick as a Model Exchange master makes it: a refused call ends it (the harness's other
    /// checks still apply); a completed tick reads finite outputs and asks for nothing more.
    fn tick(&mut self, slot: Slot, h: f64, inputs: &[Real]) {
        let api = self.api;
        let Some(clock) = api.clock else { return };
        let t = self.time(slot) + h;
        let vrs = api.clocked_inputs.clone();
        let given: Vec<f64> = inputs.iter().map(|r| r.value()).collect();
        let values = cycled(&given, vrs.len(), 0.0);
        let ok = |h: &mut Self, name: &str, body: &dyn Fn(fmi3Instance) -> fmi3Status| {
            h.call(slot, name, body) == fmi3OK
        };
        let entered = ok(self, "fmi3SetTime", &|c| unsafe { (api.set_time)(c, t) })
            && ok(self, "fmi3EnterEventMode", &|c| unsafe {
                (api.enter_event_mode)(c)
            })
            && ok(self, "fmi3SetClock", &|c| unsafe {
                (api.set_clock)(c, [clock].as_ptr(), 1, [fmi3True].as_ptr())
            })
            && ok(self, "fmi3SetFloat64(inputs)", &|c| unsafe {
                (api.set_float64)(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
            });
        if !entered {
            return;
        }
        let outputs = api.float64_references.clone();
        let mut out = vec![f64::NAN; outputs.len()];
        let read = self.call(slot, "fmi3GetFloat64(all)", |c| unsafe {
            (api.get_float64)(
                c,
                outputs.as_ptr(),
                outputs.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        });
        if read == fmi3OK {
            assert!(
                out.iter().all(|v| v.is_finite()),
                "non-finite sample {out:?}"
            );
        }
        let (mut flags, mut next) = ([0u8; 5], 0.0);
        let p = flags.each_mut().map(|f| f as *mut u8);
        let update = self.call(slot, "fmi3UpdateDiscreteStates", |c| unsafe {
            (api.update_discrete_states)(c, p[0], p[1], p[2], p[3], p[4], &mut next)
        });
        if update != fmi3OK {
            return;
        }
        assert_eq!(flags, [0; 5], "a tick asks for nothing more");
        self.reached.steps += 1;
        self.reached.ticks += 1;
        self.call(slot, "fmi3EnterContinuousTimeMode", |c| unsafe {
            (api.enter_continuous_time_mode)(c)
        });
    }

    /// Explicit Euler over the state vector, as a fixed-step solver drives Model Exchange.
    fn integrate(&mut self, slot: Slot, h: f64, steps: u8) {
        let api = self.api;
        let n = api.states;
        for _ in 0..steps {
            let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
            let t = self.time(slot);
            if self.call(slot, "fmi3GetContinuousStates", |c| unsafe {
                (api.get_continuous_states)(c, x.as_mut_ptr(), n)
            }) != fmi3OK
                || self.call(slot, "fmi3GetContinuousStateDerivatives", |c| unsafe {
                    (api.get_derivatives)(c, dx.as_mut_ptr(), n)
                }) != fmi3OK
            {
                return;
            }
            let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
            if self.call(slot, "fmi3SetTime", |c| unsafe { (api.set_time)(c, t + h) }) != fmi3OK
                || self.call(slot, "fmi3SetContinuousStates", |c| unsafe {
                    (api.set_continuous_states)(c, next.as_ptr(), n)
                }) != fmi3OK
            {
                return;
            }
            self.reached.steps += 1;
        }
    }
}

impl Drop for Harness<'_> {
    fn drop(&mut self) {
        self.free(Slot(0));
        self.free(Slot(1));
    }
}

/// Run one fuzz input: up to `MAX_OPS` calls, then free whatever is left.
pub fn run(api: &Api3, data: &[u8]) -> Reached {
    let mut harness = Harness::new(api);
    match api.clock {
        None => each_op(data, |op: Op3| harness.apply(op)),
        Some(_) => each_op_or(data, CLOCK_OP_MARKER, |op: OneOf<Op3, ClockOp3>| match op {
            OneOf::Common(op) => harness.apply(op),
            OneOf::Extra(ClockOp3::Clock {
                slot,
                refs,
                which,
                active,
            }) => harness.clock(slot, &refs, which, active),
            OneOf::Extra(ClockOp3::Tick { slot, h, inputs }) => {
                harness.tick(slot, h.value(), &inputs)
            }
        }),
    }
    let reached = harness.reached;
    drop(harness);
    reached
}

/// Replay every input of a corpus directory; returns the total reached and the input count.
pub fn replay(api: &Api3, dir: &std::path::Path) -> (Reached, usize) {
    replay_with(dir, |data| run(api, data))
}

/// `corpus_test3!(fmi3_exports, ModelType, "dir")`: replays `corpus/dir` and checks it goes deep.
#[macro_export]
macro_rules! corpus_test3 {
    ($e:ident, $model:ty, $dir:literal) => {
        #[test]
        fn fmi3_corpus_replays_cleanly_and_reaches_deep_states() {
            let api = $crate::api3!($e, $model);
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(concat!("../fuzz/corpus/", $dir));
            let (reached, inputs) = $crate::fmi3::replay(&api, &dir);
            println!("{inputs} inputs: {reached:?}");
            assert!(inputs >= 100, "corpus has only {inputs} inputs");
            assert!(reached.instances > 0 && reached.steps > 0, "{reached:?}");
            assert!(reached.restores > 0 && reached.deserialized > 0, "{reached:?}");
            assert!(reached.refused_blobs > 0, "{reached:?}");
            assert!(api.clock.is_none() || reached.ticks > 0, "{reached:?}");
        }
    };
}
