//! The fuzz harness: decode the input into FMI calls, make them through the exported C
//! functions, and check what must hold whatever the caller does:
//! - every fmi2Error/fmi2Fatal of a live instance comes with a logged message of that severity;
//! - a fatal instance refuses everything but fmi2FreeInstance; any other takes fmi2Reset;
//! - values read with fmi2OK are finite, after any sequence of steps;
//! - a changed serialized state is refused; a state is freed only by the instance that owns it;
//! - nothing crashes, hangs or (under a sanitizer or valgrind) touches memory it should not.

mod api;
pub mod fmi3;
pub mod loaders;
mod ops;
pub mod protocol;

pub use api::Api;
use arbitrary::{Arbitrary, Unstructured};
use fmi_export::fmi2::ffi::fmi2Status::*;
use fmi_export::fmi2::ffi::*;
use fmi_export::fmi2::testkit::{LogSink, callbacks};
use ops::*;
use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

const MAX_OPS: usize = 64;
const MAX_BLOBS: usize = 8;

struct Live {
    c: fmi2Component,
    sink: Box<LogSink>,
    fatal: bool,
    states: Vec<fmi2FMUstate>,
}

/// What one input reached, so a replay of the corpus can show that it goes deep.
#[derive(Debug, Default, Clone, Copy)]
pub struct Reached {
    pub instances: u32,
    pub steps: u32,
    pub restores: u32,
    pub deserialized: u32,
    pub refused_blobs: u32,
    pub errors: u32,
    /// Completed ticks of a sample clock (FMI 3.0).
    pub ticks: u32,
}

impl std::ops::AddAssign for Reached {
    fn add_assign(&mut self, o: Reached) {
        self.instances += o.instances;
        self.steps += o.steps;
        self.restores += o.restores;
        self.deserialized += o.deserialized;
        self.ticks += o.ticks;
        self.refused_blobs += o.refused_blobs;
        self.errors += o.errors;
    }
}

struct Harness<'a> {
    api: &'a Api,
    reached: Reached,
    slots: [Option<Live>; 2],
    /// States freed by fmi2FreeFMUstate or with their instance: dangling, passed back on purpose.
    freed: Vec<fmi2FMUstate>,
    blobs: Vec<Vec<u8>>,
    resource_uri: CString,
}

pub(crate) fn cstring(text: &str) -> CString {
    CString::new(text.replace('\0', "")).expect("NULs removed")
}

pub(crate) fn texts(list: &[Text]) -> (Vec<Option<CString>>, Vec<fmi2String>) {
    let owned: Vec<Option<CString>> = list
        .iter()
        .map(|t| match t {
            Text::Some(s) => Some(cstring(s)),
            Text::Null => None,
        })
        .collect();
    let pointers = owned
        .iter()
        .map(|o| o.as_ref().map_or(null(), |s| s.as_ptr()))
        .collect();
    (owned, pointers)
}

/// The `vr` argument: its count, and a pointer that may be NULL whatever the count.
pub(crate) struct VrArray {
    pub(crate) vrs: Vec<u32>,
    pub(crate) null: bool,
}

impl VrArray {
    pub(crate) fn len(&self) -> usize {
        self.vrs.len()
    }
    pub(crate) fn ptr(&self) -> *const u32 {
        if self.null { null() } else { self.vrs.as_ptr() }
    }
}

/// `n` values taken from `values` in turn (`default` when it is empty).
pub(crate) fn cycled<T: Copy>(values: &[T], n: usize, default: T) -> Vec<T> {
    (0..n)
        .map(|k| {
            values
                .get(k % values.len().max(1))
                .copied()
                .unwrap_or(default)
        })
        .collect()
}

/// An output array's pointer, or NULL.
pub(crate) fn out_ptr<T>(out: &mut [T], null: bool) -> *mut T {
    if null { null_mut() } else { out.as_mut_ptr() }
}

pub(crate) fn pick<T: Copy>(list: &[T], i: u8) -> Option<T> {
    (!list.is_empty()).then(|| list[usize::from(i) % list.len()])
}

impl<'a> Harness<'a> {
    fn new(api: &'a Api) -> Self {
        let dir = std::env::temp_dir();
        Harness {
            api,
            reached: Reached::default(),
            slots: [None, None],
            freed: Vec::new(),
            blobs: Vec::new(),
            resource_uri: cstring(&format!("file://{}", dir.display())),
        }
    }

    fn index(slot: Slot) -> usize {
        usize::from(slot.0 % 2)
    }

    fn component(&self, slot: Slot) -> fmi2Component {
        self.slots[Self::index(slot)]
            .as_ref()
            .map_or(null_mut(), |l| l.c)
    }

    /// Make one call on `slot` and check the status against the log and the fatal flag.
    fn call(
        &mut self,
        slot: Slot,
        what: &str,
        body: impl FnOnce(fmi2Component) -> fmi2Status,
    ) -> fmi2Status {
        let i = Self::index(slot);
        let Some(live) = &self.slots[i] else {
            let status = body(null_mut());
            assert_eq!(status, fmi2Error, "{what} on a NULL component");
            return status;
        };
        let before = live.sink.lines.lock().expect("log").len();
        let was_fatal = live.fatal;
        let status = body(live.c);
        let lines = live.sink.lines.lock().expect("log");
        if status >= fmi2Error {
            let logged = lines[before..].iter().any(|(s, _, _)| *s >= fmi2Error);
            assert!(
                logged,
                "{what} returned {status:?} without an error message"
            );
        }
        if was_fatal {
            assert_eq!(status, fmi2Error, "{what} accepted by a fatal instance");
        }
        drop(lines);
        if status >= fmi2Error {
            self.reached.errors += 1;
        }
        if status == fmi2Fatal {
            self.slots[i].as_mut().expect("live").fatal = true;
        }
        status
    }

    fn is_fatal(&self, slot: Slot) -> bool {
        self.slots[Self::index(slot)]
            .as_ref()
            .is_some_and(|l| l.fatal)
    }

    fn states(&self, slot: Slot) -> &[fmi2FMUstate] {
        self.slots[Self::index(slot)]
            .as_ref()
            .map_or(&[], |l| &l.states)
    }

    fn state_pointer(&self, slot: Slot, which: StateRef) -> fmi2FMUstate {
        let other = Slot(slot.0.wrapping_add(1));
        match which {
            StateRef::Own(i) => pick(self.states(slot), i),
            StateRef::Other(i) => pick(self.states(other), i),
            StateRef::Freed(i) => pick(&self.freed, i),
            StateRef::Null => None,
        }
        .unwrap_or(null_mut())
    }

    fn keep_state(&mut self, slot: Slot, state: fmi2FMUstate) {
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

    fn time(&self, slot: Slot) -> f64 {
        let mut t = 0.0;
        let c = self.component(slot);
        if !c.is_null() && !self.is_fatal(slot) {
            unsafe { (self.api.get_real_status)(c, fmi2LastSuccessfulTime, &mut t) };
        }
        t
    }

    /// After a successful step every Real must be readable and finite.
    fn check_outputs(&mut self, slot: Slot) {
        let vrs = self.api.real_references.clone();
        let mut out = vec![f64::NAN; vrs.len()];
        let get = self.api.get_real;
        let status = self.call(slot, "fmi2GetReal(all)", |c| unsafe {
            get(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        });
        let log = self.slots[Self::index(slot)]
            .as_ref()
            .map(|l| l.sink.messages())
            .unwrap_or_default();
        assert_eq!(status, fmi2OK, "all Reals readable after a step: {log:?}");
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

    fn apply(&mut self, op: Op) {
        let api = self.api;
        match op {
            Op::Instantiate {
                slot,
                name,
                kind,
                guid,
                resources,
                callbacks: cb,
                visible,
                logging_on,
            } => {
                self.free(slot);
                let name = match name {
                    Text::Some(s) => Some(cstring(&s)),
                    Text::Null => None,
                };
                let guid = match guid {
                    Guid::Right => Some(cstring(api.guid)),
                    Guid::Wrong(s) => Some(cstring(&s)),
                    Guid::Null => None,
                };
                let resources = match resources {
                    Resources::Null => None,
                    Resources::Existing => Some(self.resource_uri.clone()),
                    Resources::Text(s) => Some(cstring(&s)),
                };
                let kind = match kind {
                    Kind::CoSimulation => fmi2CoSimulation,
                    Kind::ModelExchange => fmi2ModelExchange,
                    Kind::Other(k) => k,
                };
                let sink = Box::new(LogSink::default());
                let mut functions = callbacks(&sink);
                if let Callbacks::NoLogger = cb {
                    functions.logger = None;
                }
                let functions_ptr = match cb {
                    Callbacks::Null => null(),
                    _ => &functions as *const fmi2CallbackFunctions,
                };
                let p = |s: &Option<CString>| s.as_ref().map_or(null(), |s| s.as_ptr());
                let c = unsafe {
                    (api.instantiate)(
                        p(&name),
                        kind,
                        p(&guid),
                        p(&resources),
                        functions_ptr,
                        fmi2Boolean::from(visible),
                        fmi2Boolean::from(logging_on),
                    )
                };
                if !c.is_null() {
                    self.reached.instances += 1;
                    assert!(
                        name.is_some() && guid.is_some(),
                        "instantiated without name or GUID"
                    );
                    assert!(
                        kind == fmi2CoSimulation
                            || (kind == fmi2ModelExchange && api.model_exchange),
                        "instantiated as kind {kind}"
                    );
                    self.slots[Self::index(slot)] = Some(Live {
                        c,
                        sink,
                        fatal: false,
                        states: Vec::new(),
                    });
                } else if matches!(cb, Callbacks::Logger) {
                    let lines = sink.lines.lock().expect("log");
                    assert!(
                        !lines.is_empty(),
                        "fmi2Instantiate failed without a message"
                    );
                }
            }
            Op::Free(slot) => self.free(slot),
            Op::SetDebugLogging {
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
                self.call(slot, "fmi2SetDebugLogging", |c| unsafe {
                    (api.set_debug_logging)(c, fmi2Boolean::from(on), n, ptr)
                });
            }
            Op::SetupExperiment {
                slot,
                tolerance,
                start,
                stop,
            } => {
                self.call(slot, "fmi2SetupExperiment", |c| unsafe {
                    (api.setup_experiment)(
                        c,
                        fmi2Boolean::from(tolerance.is_some()),
                        tolerance.map_or(0.0, Real::value),
                        start.value(),
                        fmi2Boolean::from(stop.is_some()),
                        stop.map_or(0.0, Real::value),
                    )
                });
            }
            Op::EnterInitializationMode(slot) => {
                self.call(slot, "fmi2EnterInitializationMode", |c| unsafe {
                    (api.enter_initialization_mode)(c)
                });
            }
            Op::ExitInitializationMode(slot) => {
                self.call(slot, "fmi2ExitInitializationMode", |c| unsafe {
                    (api.exit_initialization_mode)(c)
                });
            }
            Op::Terminate(slot) => {
                self.call(slot, "fmi2Terminate", |c| unsafe { (api.terminate)(c) });
            }
            Op::Reset(slot) => {
                let fatal = self.is_fatal(slot);
                let live = !self.component(slot).is_null();
                let status = self.call(slot, "fmi2Reset", |c| unsafe { (api.reset)(c) });
                if live && !fatal {
                    assert_eq!(status, fmi2OK, "fmi2Reset refused by a non-fatal instance");
                }
            }
            Op::GetReal {
                slot,
                refs,
                null_values,
            } => {
                let vr = self.refs(&refs);
                let mut out = vec![f64::NAN; vr.len()];
                let values = out_ptr(&mut out, null_values);
                let status = self.call(slot, "fmi2GetReal", |c| unsafe {
                    (api.get_real)(c, vr.ptr(), vr.len(), values)
                });
                if status == fmi2OK {
                    assert!(
                        out.iter().all(|v| v.is_finite()),
                        "fmi2GetReal gave {out:?}"
                    );
                }
            }
            Op::GetInteger {
                slot,
                refs,
                null_values,
            } => {
                let vr = self.refs(&refs);
                let mut out = vec![0; vr.len()];
                let values = out_ptr(&mut out, null_values);
                self.call(slot, "fmi2GetInteger", |c| unsafe {
                    (api.get_integer)(c, vr.ptr(), vr.len(), values)
                });
            }
            Op::GetBoolean(slot, refs) => {
                let vr = self.refs(&refs);
                let mut out = vec![0; vr.len()];
                self.call(slot, "fmi2GetBoolean", |c| unsafe {
                    (api.get_boolean)(c, vr.ptr(), vr.len(), out.as_mut_ptr())
                });
            }
            Op::GetString(slot, refs) => {
                let vr = self.refs(&refs);
                let mut out: Vec<fmi2String> = vec![null(); vr.len()];
                self.call(slot, "fmi2GetString", |c| unsafe {
                    (api.get_string)(c, vr.ptr(), vr.len(), out.as_mut_ptr())
                });
            }
            Op::SetReal {
                slot,
                refs,
                values,
                null_values,
            } => {
                let vr = self.refs(&refs);
                let values: Vec<f64> = values.iter().map(|v| v.value()).collect();
                let vals = cycled(&values, vr.len(), 0.0);
                let v = if null_values { null() } else { vals.as_ptr() };
                self.call(slot, "fmi2SetReal", |c| unsafe {
                    (api.set_real)(c, vr.ptr(), vr.len(), v)
                });
            }
            Op::SetInteger { slot, refs, values } => {
                let vr = self.refs(&refs);
                let vals = cycled(&values, vr.len(), 0);
                self.call(slot, "fmi2SetInteger", |c| unsafe {
                    (api.set_integer)(c, vr.ptr(), vr.len(), vals.as_ptr())
                });
            }
            Op::SetBoolean(slot, refs, values) => {
                let vr = self.refs(&refs);
                let vals = cycled(&values, vr.len(), 0);
                self.call(slot, "fmi2SetBoolean", |c| unsafe {
                    (api.set_boolean)(c, vr.ptr(), vr.len(), vals.as_ptr())
                });
            }
            Op::SetString(slot, refs, values) => {
                let vr = self.refs(&refs);
                let (_owned, mut pointers) = texts(&values);
                pointers.resize(vr.len(), null());
                self.call(slot, "fmi2SetString", |c| unsafe {
                    (api.set_string)(c, vr.ptr(), vr.len(), pointers.as_ptr())
                });
            }
            Op::GetFmuState {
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
                    &mut state as *mut _
                };
                let status = self.call(slot, "fmi2GetFMUstate", |c| unsafe {
                    (api.get_fmu_state)(c, target)
                });
                if status == fmi2OK {
                    assert!(!state.is_null(), "fmi2GetFMUstate OK without a state");
                    self.keep_state(slot, state);
                }
            }
            Op::SetFmuState(slot, which) => {
                let state = self.state_pointer(slot, which);
                let status = self.call(slot, "fmi2SetFMUstate", |c| unsafe {
                    (api.set_fmu_state)(c, state)
                });
                if status == fmi2OK {
                    self.reached.restores += 1;
                    assert!(
                        self.states(slot).contains(&state),
                        "took a state it does not own"
                    );
                }
            }
            Op::FreeFmuState(slot, which) => {
                let original = self.state_pointer(slot, which);
                let mut state = original;
                let status = self.call(slot, "fmi2FreeFMUstate", |c| unsafe {
                    (api.free_fmu_state)(c, &mut state)
                });
                if status == fmi2OK && !original.is_null() {
                    assert!(state.is_null(), "fmi2FreeFMUstate left the pointer set");
                    let live = self.slots[Self::index(slot)].as_mut().expect("live");
                    let at = live.states.iter().position(|&s| s == original);
                    let at = at.expect("freed a state it does not own");
                    live.states.swap_remove(at);
                    self.freed.push(original);
                }
            }
            Op::SerializedSize {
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
                self.call(slot, "fmi2SerializedFMUstateSize", |c| unsafe {
                    (api.serialized_fmu_state_size)(c, state, target)
                });
            }
            Op::Serialize {
                slot,
                state,
                size_error,
                null_buffer,
            } => {
                let state = self.state_pointer(slot, state);
                let mut size = 0usize;
                let c = self.component(slot);
                if !c.is_null() && !self.is_fatal(slot) {
                    unsafe { (api.serialized_fmu_state_size)(c, state, &mut size) };
                }
                let size = size.saturating_add_signed(isize::from(size_error));
                let mut buffer = vec![0u8; size];
                let ptr = if null_buffer {
                    null_mut()
                } else {
                    buffer.as_mut_ptr() as *mut fmi2Byte
                };
                let status = self.call(slot, "fmi2SerializeFMUstate", |c| unsafe {
                    (api.serialize_fmu_state)(c, state, ptr, size)
                });
                if status == fmi2OK && !null_buffer && self.blobs.len() < MAX_BLOBS {
                    self.blobs.push(buffer);
                }
            }
            Op::Deserialize { slot, blob, into } => {
                let Some((bytes, changed, null_bytes)) = blob_bytes(&self.blobs, blob) else {
                    return;
                };
                let mut state = into
                    .and_then(|i| pick(self.states(slot), i))
                    .unwrap_or(null_mut());
                let ptr = if null_bytes {
                    null()
                } else {
                    bytes.as_ptr() as *const fmi2Byte
                };
                let status = self.call(slot, "fmi2DeSerializeFMUstate", |c| unsafe {
                    (api.deserialize_fmu_state)(c, ptr, bytes.len(), &mut state)
                });
                if changed && status == fmi2Error {
                    self.reached.refused_blobs += 1;
                }
                if status == fmi2OK {
                    self.reached.deserialized += 1;
                    assert!(!changed, "accepted a corrupted state blob");
                    self.keep_state(slot, state);
                }
            }
            Op::Unsupported(slot, which) => {
                let vr = [0u32];
                let order = [1];
                let mut value = [0.0];
                let status = self.call(slot, "an unsupported function", |c| unsafe {
                    match which % 4 {
                        0 => (api.get_directional_derivative)(
                            c,
                            vr.as_ptr(),
                            1,
                            vr.as_ptr(),
                            1,
                            value.as_ptr(),
                            value.as_mut_ptr(),
                        ),
                        1 => (api.set_real_input_derivatives)(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            value.as_ptr(),
                        ),
                        2 => (api.get_real_output_derivatives)(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            value.as_mut_ptr(),
                        ),
                        _ => (api.cancel_step)(c),
                    }
                });
                assert_eq!(
                    status, fmi2Error,
                    "an unsupported function answered {status:?}"
                );
            }
            Op::DoStep {
                slot,
                point,
                h,
                no_set_prior,
            } => {
                let t = match point {
                    Point::Current(offset) => self.time(slot) + offset.value(),
                    Point::Absolute(t) => t.value(),
                };
                let status = self.call(slot, "fmi2DoStep", |c| unsafe {
                    (api.do_step)(c, t, h.value(), fmi2Boolean::from(no_set_prior))
                });
                if status == fmi2OK {
                    self.reached.steps += 1;
                    self.check_outputs(slot);
                }
            }
            Op::Run { slot, h, steps } => {
                for _ in 0..steps {
                    let t = self.time(slot);
                    let status = self.call(slot, "fmi2DoStep", |c| unsafe {
                        (api.do_step)(c, t, h.value(), fmi2True)
                    });
                    if status != fmi2OK {
                        return;
                    }
                    self.reached.steps += 1;
                }
                if !self.component(slot).is_null() && steps > 0 {
                    self.check_outputs(slot);
                }
            }
            Op::GetStatus {
                slot,
                function,
                kind,
                null_value,
            } => {
                let kind = fmi2StatusKind::from(kind);
                macro_rules! ask {
                    ($f:ident, $t:ty, $init:expr) => {{
                        let mut v: $t = $init;
                        let p = if null_value {
                            null_mut()
                        } else {
                            &mut v as *mut $t
                        };
                        self.call(slot, stringify!($f), |c| unsafe { (api.$f)(c, kind, p) })
                    }};
                }
                match function {
                    StatusFn::Status => ask!(get_status, fmi2Status, fmi2OK),
                    StatusFn::Real => ask!(get_real_status, f64, 0.0),
                    StatusFn::Integer => ask!(get_integer_status, i32, 0),
                    StatusFn::Boolean => ask!(get_boolean_status, i32, 0),
                    StatusFn::String => ask!(get_string_status, fmi2String, null()),
                };
            }
            Op::Versions => {
                let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_owned();
                assert_eq!(text((api.types_platform)()).to_str(), Ok("default"));
                assert_eq!(text((api.version)()).to_str(), Ok("2.0"));
            }
        }
    }
}

impl Drop for Harness<'_> {
    fn drop(&mut self) {
        self.free(Slot(0));
        self.free(Slot(1));
    }
}

/// Decode up to `MAX_OPS` ops from one fuzz input with `next` (which applies each), stopping at
/// the first that does not decode or when the input is used up.
fn decode_ops<'a>(
    data: &'a [u8],
    mut next: impl FnMut(&mut Unstructured<'a>) -> arbitrary::Result<()>,
) {
    let mut input = Unstructured::new(data);
    for _ in 0..MAX_OPS {
        if next(&mut input).is_err() || input.is_empty() {
            break;
        }
    }
}

/// Decode up to `MAX_OPS` calls from one fuzz input and apply each.
pub(crate) fn each_op<'a, O: Arbitrary<'a>>(data: &'a [u8], mut apply: impl FnMut(O)) {
    decode_ops(data, |input| O::arbitrary(input).map(&mut apply));
}

/// An op of a target with extra ops ([`each_op_or`]): one of every target's, or an extra one.
pub(crate) enum OneOf<O, E> {
    Common(O),
    Extra(E),
}

/// As [`each_op`], with a second kind of op where the next byte is `marker`: a target with extra
/// ops decodes the corpora of the others (almost) as they do, so that they seed it.
pub(crate) fn each_op_or<'a, O: Arbitrary<'a>, E: Arbitrary<'a>>(
    data: &'a [u8],
    marker: u8,
    mut apply: impl FnMut(OneOf<O, E>),
) {
    decode_ops(data, |input| {
        if input.peek_bytes(1) == Some(&[marker]) {
            let _ = input.bytes(1);
            E::arbitrary(input).map(|op| apply(OneOf::Extra(op)))
        } else {
            O::arbitrary(input).map(|op| apply(OneOf::Common(op)))
        }
    });
}

/// Run one fuzz input: up to `MAX_OPS` calls, then free whatever is left.
pub fn run(api: &Api, data: &[u8]) -> Reached {
    let mut harness = Harness::new(api);
    each_op(data, |op: Op| harness.apply(op));
    let reached = harness.reached;
    drop(harness);
    reached
}

/// Replay every input of a corpus directory through `run`; the total reached and the input count.
pub(crate) fn replay_with(
    dir: &std::path::Path,
    run: impl Fn(&[u8]) -> Reached,
) -> (Reached, usize) {
    let mut total = Reached::default();
    let mut inputs = 0;
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let data = std::fs::read(entry.expect("corpus entry").path()).expect("corpus file");
        total += run(&data);
        inputs += 1;
    }
    (total, inputs)
}

/// Replay every input of a corpus directory; returns the total reached and the input count.
pub fn replay(api: &Api, dir: &std::path::Path) -> (Reached, usize) {
    replay_with(dir, |data| run(api, data))
}

/// The bytes a `Blob` stands for: (bytes, changed from a saved blob, passed as NULL). `None` when
/// it names a saved blob and there is none.
pub(crate) fn blob_bytes(saved: &[Vec<u8>], blob: Blob) -> Option<(Vec<u8>, bool, bool)> {
    Some(match blob {
        Blob::Saved { index, flips, cut } => {
            let i = pick(&(0..saved.len()).collect::<Vec<_>>(), index)?;
            let mut bytes = saved[i].clone();
            for (at, mask) in flips {
                if !bytes.is_empty() {
                    let n = bytes.len();
                    bytes[usize::from(at) % n] ^= mask;
                }
            }
            if let Some(cut) = cut {
                bytes.truncate(usize::from(cut));
            }
            let changed = bytes != saved[i];
            (bytes, changed, false)
        }
        Blob::Raw(bytes) => (bytes, false, false),
        Blob::Null(n) => (vec![0; usize::from(n)], false, true),
    })
}

/// `corpus_test!(exports_module, ModelType, "dir")`: a test that replays `corpus/dir` (one test
/// binary per FMU: two FMU libraries cannot link into one) and checks the corpus goes deep.
#[macro_export]
macro_rules! corpus_test {
    ($e:ident, $model:ty, $dir:literal) => {
        #[test]
        fn corpus_replays_cleanly_and_reaches_deep_states() {
            let api = $crate::api!($e, $model);
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(concat!("../fuzz/corpus/", $dir));
            let (reached, inputs) = $crate::replay(&api, &dir);
            println!("{inputs} inputs: {reached:?}");
            assert!(inputs >= 100, "corpus has only {inputs} inputs");
            assert!(reached.instances > 0 && reached.steps > 0, "{reached:?}");
            assert!(reached.restores > 0 && reached.deserialized > 0, "{reached:?}");
            assert!(reached.refused_blobs > 0, "{reached:?}");
        }
    };
}
