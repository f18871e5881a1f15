//! A safe driver for FMUs built on this crate, for tests: it calls the same generic functions
//! that the exported C symbols forward to, captures the log, and checks every FMI function in
//! every reachable state against the allowed-state masks.

use crate::fmi2::export as x;
use crate::fmi2::ffi::fmi2Status::*;
use crate::fmi2::ffi::*;
use crate::state::{Function, Machine, State};
use crate::{Causality, Model};
use std::ffi::{CStr, CString, c_void};
use std::marker::PhantomData;
use std::sync::Mutex;

mod exchange;

/// Log lines as (status, category, message).
#[derive(Default)]
pub struct LogSink {
    pub lines: Mutex<Vec<(fmi2Status, String, String)>>,
}

impl LogSink {
    /// The messages logged so far.
    pub fn messages(&self) -> Vec<String> {
        self.lines
            .lock()
            .map(|l| l.iter().map(|(_, _, m)| m.clone()).collect())
            .unwrap_or_default()
    }

    pub fn clear(&self) {
        if let Ok(mut l) = self.lines.lock() {
            l.clear();
        }
    }
}

type PlainLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    fmi2String,
);

/// Our FMUs always log through a constant "%s" format, so the single variadic argument is the
/// message; a non-variadic receiver reads it the same way under the C calling convention.
unsafe extern "C" fn capture(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    let sink = unsafe { &*(env as *const LogSink) };
    let text = |p: fmi2String| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    assert_eq!(
        text(format),
        "%s",
        "messages must be passed as an argument of a \"%s\" format"
    );
    if let Ok(mut lines) = sink.lines.lock() {
        lines.push((status, text(category), text(message)));
    }
}

pub fn callbacks(sink: &LogSink) -> fmi2CallbackFunctions {
    // SAFETY: same arguments in the same registers; see `capture`.
    let logger = unsafe {
        std::mem::transmute::<
            PlainLogger,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(capture)
    };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: sink as *const LogSink as *mut c_void,
    }
}

/// An FMU state handed out by the instance under test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FmuState(pub fmi2FMUstate);

pub struct Slave<M: Model> {
    pub c: fmi2Component,
    sink: Box<LogSink>,
    _model: PhantomData<M>,
}

fn cstring(s: &str) -> CString {
    CString::new(s).expect("no NUL")
}

impl<M: Model> Slave<M> {
    pub fn new(name: &str) -> Slave<M> {
        let guid = cstring(M::info().guid());
        Slave::instantiate(Some(&cstring(name)), fmi2CoSimulation, Some(&guid), None)
            .unwrap_or_else(|log| panic!("fmi2Instantiate failed: {log:?}"))
    }

    /// `fmi2Instantiate` with the given arguments; on NULL, the log it wrote.
    pub fn instantiate(
        name: Option<&CStr>,
        kind: fmi2Type,
        guid: Option<&CStr>,
        resources: Option<&CStr>,
    ) -> Result<Slave<M>, Vec<String>> {
        let sink = Box::new(LogSink::default());
        let functions = callbacks(&sink);
        let p = |s: Option<&CStr>| s.map_or(std::ptr::null(), CStr::as_ptr);
        let c = unsafe {
            x::instantiate::<M>(
                p(name),
                kind,
                p(guid),
                p(resources),
                &functions,
                fmi2False,
                fmi2True,
            )
        };
        let slave = Slave {
            c,
            sink,
            _model: PhantomData,
        };
        if c.is_null() {
            let log = slave.messages();
            std::mem::forget(slave);
            Err(log)
        } else {
            Ok(slave)
        }
    }

    pub fn messages(&self) -> Vec<String> {
        self.sink.messages()
    }

    pub fn log(&self) -> Vec<(fmi2Status, String, String)> {
        self.sink
            .lines
            .lock()
            .map(|l| l.clone())
            .unwrap_or_default()
    }

    pub fn last_message(&self) -> String {
        self.messages().pop().unwrap_or_default()
    }

    pub fn clear_log(&self) {
        self.sink.clear();
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        let defined = if stop.is_some() { fmi2True } else { fmi2False };
        unsafe {
            x::setup_experiment::<M>(self.c, fmi2False, 0.0, start, defined, stop.unwrap_or(0.0))
        }
    }
    pub fn enter_initialization_mode(&self) -> fmi2Status {
        unsafe { x::enter_initialization_mode::<M>(self.c) }
    }
    pub fn exit_initialization_mode(&self) -> fmi2Status {
        unsafe { x::exit_initialization_mode::<M>(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        unsafe { x::terminate::<M>(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        unsafe { x::reset::<M>(self.c) }
    }
    /// setup_experiment(start), enter and exit initialization mode.
    pub fn initialize(&self, start: f64) -> fmi2Status {
        self.setup(start, None)
            .max(self.enter_initialization_mode())
            .max(self.exit_initialization_mode())
    }

    pub fn vr(name: &str) -> u32 {
        M::info()
            .variable(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    }

    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { x::set_real::<M>(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn set(&self, name: &str, value: f64) -> fmi2Status {
        self.set_real(&[Self::vr(name)], &[value])
    }
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { x::set_integer::<M>(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn set_int(&self, name: &str, value: i32) -> fmi2Status {
        self.set_integer(&[Self::vr(name)], &[value])
    }
    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, fmi2Status> {
        let mut out = vec![f64::NAN; vrs.len()];
        match unsafe { x::get_real::<M>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) } {
            fmi2OK => Ok(out),
            s => Err(s),
        }
    }
    pub fn get(&self, name: &str) -> f64 {
        self.get_real(&[Self::vr(name)])
            .unwrap_or_else(|s| panic!("get {name}: {s:?} {:?}", self.messages()))[0]
    }
    pub fn get_integer(&self, vrs: &[u32]) -> Result<Vec<i32>, fmi2Status> {
        let mut out = vec![0; vrs.len()];
        match unsafe { x::get_integer::<M>(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) } {
            fmi2OK => Ok(out),
            s => Err(s),
        }
    }
    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { x::do_step::<M>(self.c, t, h) }
    }
    pub fn get_state(&self) -> Result<FmuState, fmi2Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        match unsafe { x::get_fmu_state::<M>(self.c, &mut s) } {
            fmi2OK => Ok(FmuState(s)),
            e => Err(e),
        }
    }
    pub fn set_state(&self, s: FmuState) -> fmi2Status {
        unsafe { x::set_fmu_state::<M>(self.c, s.0) }
    }
    pub fn free_state(&self, s: FmuState) -> fmi2Status {
        let mut p = s.0;
        unsafe { x::free_fmu_state::<M>(self.c, &mut p) }
    }
    pub fn serialize(&self, state: FmuState) -> Result<Vec<u8>, fmi2Status> {
        let s = state.0;
        let mut size = 0usize;
        let status = unsafe { x::serialized_fmu_state_size::<M>(self.c, s, &mut size) };
        if status != fmi2OK {
            return Err(status);
        }
        let mut buf = vec![0u8; size];
        match unsafe {
            x::serialize_fmu_state::<M>(self.c, s, buf.as_mut_ptr() as *mut fmi2Byte, size)
        } {
            fmi2OK => Ok(buf),
            e => Err(e),
        }
    }
    pub fn deserialize(&self, data: &[u8]) -> Result<FmuState, fmi2Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        match unsafe {
            x::deserialize_fmu_state::<M>(
                self.c,
                data.as_ptr() as *const fmi2Byte,
                data.len(),
                &mut s,
            )
        } {
            fmi2OK => Ok(FmuState(s)),
            e => Err(e),
        }
    }
    pub fn real_status(&self, kind: fmi2StatusKind) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        let s = unsafe {
            x::get_status::<M, f64>(self.c, "fmi2GetRealStatus", kind, &mut v, x::real_status)
        };
        (s, v)
    }
    pub fn machine(&self) -> Machine {
        unsafe { &*(self.c as *const crate::Instance<M>) }.machine
    }
}

impl<M: Model> Drop for Slave<M> {
    fn drop(&mut self) {
        unsafe { x::free_instance::<M>(self.c) };
    }
}

/// Every FMI 2.0 function that takes an instance, called with valid arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Call {
    pub const ALL: [Call; 30] = [
        Call::SetDebugLogging,
        Call::SetupExperiment,
        Call::EnterInitializationMode,
        Call::ExitInitializationMode,
        Call::Terminate,
        Call::Reset,
        Call::GetReal,
        Call::GetInteger,
        Call::GetBoolean,
        Call::GetString,
        Call::SetReal,
        Call::SetInteger,
        Call::SetBoolean,
        Call::SetString,
        Call::GetFMUstate,
        Call::SetFMUstate,
        Call::FreeFMUstate,
        Call::SerializedFMUstateSize,
        Call::SerializeFMUstate,
        Call::DeSerializeFMUstate,
        Call::GetDirectionalDerivative,
        Call::SetRealInputDerivatives,
        Call::GetRealOutputDerivatives,
        Call::DoStep,
        Call::CancelStep,
        Call::GetStatus,
        Call::GetRealStatus,
        Call::GetIntegerStatus,
        Call::GetBooleanStatus,
        Call::GetStringStatus,
    ];

    pub fn function(self) -> Function {
        use Call::*;
        match self {
            SetDebugLogging => Function::SetDebugLogging,
            SetupExperiment => Function::SetupExperiment,
            EnterInitializationMode => Function::EnterInitializationMode,
            ExitInitializationMode => Function::ExitInitializationMode,
            Terminate => Function::Terminate,
            Reset => Function::Reset,
            GetReal | GetInteger | GetBoolean | GetString => Function::GetValue,
            SetReal => Function::SetReal,
            SetInteger | SetBoolean | SetString => Function::SetOther,
            GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => Function::FmuState,
            GetDirectionalDerivative => Function::GetDirectionalDerivative,
            SetRealInputDerivatives => Function::SetRealInputDerivatives,
            GetRealOutputDerivatives => Function::GetRealOutputDerivatives,
            DoStep => Function::DoStep,
            CancelStep => Function::CancelStep,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                Function::GetStatus
            }
        }
    }

    /// The status a legal call with valid arguments answers.
    pub fn legal_status(self) -> fmi2Status {
        use Call::*;
        match self {
            GetDirectionalDerivative
            | SetRealInputDerivatives
            | GetRealOutputDerivatives
            | CancelStep => fmi2Error,
            GetStatus | GetIntegerStatus | GetStringStatus => fmi2Discard,
            _ => fmi2OK,
        }
    }
}

impl<M: Model> Slave<M> {
    /// Call one function with valid arguments. FMU states come from this instance where the
    /// standard lets it make one, else from `donor` (the call is then refused before reading it).
    pub fn call(&self, call: Call, donor: &Slave<M>) -> fmi2Status {
        let c = self.c;
        let info = M::info();
        let first_real = 0u32;
        let input = info
            .variables
            .iter()
            .find(|v| v.causality == Causality::Input && v.value_type() == crate::Type::Real)
            .map(|v| v.value_reference);
        let mut real = [0.0f64; 1];
        let mut int = [0i32; 1];
        let mut boolean = [0i32; 1];
        let mut string: [fmi2String; 1] = [std::ptr::null()];
        let vr = [first_real];
        let owner = if standard_allows(Call::GetFMUstate, self.machine()) {
            self
        } else {
            donor
        };
        let state = || owner.get_state().expect("FMU state");
        let time = instance_time(self);
        unsafe {
            match call {
                Call::SetDebugLogging => {
                    x::set_debug_logging::<M>(c, fmi2True, 0, std::ptr::null())
                }
                Call::SetupExperiment => {
                    x::setup_experiment::<M>(c, fmi2False, 0.0, 0.0, fmi2False, 0.0)
                }
                Call::EnterInitializationMode => x::enter_initialization_mode::<M>(c),
                Call::ExitInitializationMode => x::exit_initialization_mode::<M>(c),
                Call::Terminate => x::terminate::<M>(c),
                Call::Reset => x::reset::<M>(c),
                Call::GetReal => x::get_real::<M>(c, vr.as_ptr(), 1, real.as_mut_ptr()),
                Call::GetInteger => x::get_integer::<M>(c, vr.as_ptr(), 0, int.as_mut_ptr()),
                Call::GetBoolean => x::get_boolean::<M>(c, vr.as_ptr(), 0, boolean.as_mut_ptr()),
                Call::GetString => x::get_string::<M>(c, vr.as_ptr(), 0, string.as_mut_ptr()),
                Call::SetReal => match input {
                    Some(i) => x::set_real::<M>(c, [i].as_ptr(), 1, [0.0].as_ptr()),
                    None => x::set_real::<M>(c, vr.as_ptr(), 0, real.as_ptr()),
                },
                Call::SetInteger => x::set_integer::<M>(c, vr.as_ptr(), 0, int.as_ptr()),
                Call::SetBoolean => x::set_boolean::<M>(c, vr.as_ptr(), 0, boolean.as_ptr()),
                Call::SetString => x::set_string::<M>(c, vr.as_ptr(), 0, string.as_ptr()),
                Call::GetFMUstate => {
                    let mut s: fmi2FMUstate = std::ptr::null_mut();
                    let status = x::get_fmu_state::<M>(c, &mut s);
                    if !s.is_null() {
                        x::free_fmu_state::<M>(c, &mut s);
                    }
                    status
                }
                Call::SetFMUstate => {
                    let s = state();
                    let status = x::set_fmu_state::<M>(c, s.0);
                    owner.free_state(s);
                    status
                }
                Call::FreeFMUstate => {
                    // A state of this instance's own, so the free itself is what is tested.
                    let mut s = state().0;
                    let status = x::free_fmu_state::<M>(c, &mut s);
                    if !s.is_null() {
                        owner.free_state(FmuState(s));
                    }
                    status
                }
                Call::SerializedFMUstateSize => {
                    let s = state();
                    let mut n = 0usize;
                    let status = x::serialized_fmu_state_size::<M>(c, s.0, &mut n);
                    owner.free_state(s);
                    status
                }
                Call::SerializeFMUstate => {
                    let s = state();
                    let size = owner.serialize(s).expect("serialize").len();
                    let mut buf = vec![0u8; size];
                    let status = x::serialize_fmu_state::<M>(
                        c,
                        s.0,
                        buf.as_mut_ptr() as *mut fmi2Byte,
                        size,
                    );
                    owner.free_state(s);
                    status
                }
                Call::DeSerializeFMUstate => {
                    let s = state();
                    let blob = owner.serialize(s).expect("serialize");
                    owner.free_state(s);
                    let mut out: fmi2FMUstate = std::ptr::null_mut();
                    let status = x::deserialize_fmu_state::<M>(
                        c,
                        blob.as_ptr() as *const fmi2Byte,
                        blob.len(),
                        &mut out,
                    );
                    if !out.is_null() {
                        x::free_fmu_state::<M>(c, &mut out);
                    }
                    status
                }
                Call::GetDirectionalDerivative => x::unsupported::<M>(
                    c,
                    "fmi2GetDirectionalDerivative",
                    Function::GetDirectionalDerivative,
                    "test",
                ),
                Call::SetRealInputDerivatives => x::unsupported::<M>(
                    c,
                    "fmi2SetRealInputDerivatives",
                    Function::SetRealInputDerivatives,
                    "test",
                ),
                Call::GetRealOutputDerivatives => x::unsupported::<M>(
                    c,
                    "fmi2GetRealOutputDerivatives",
                    Function::GetRealOutputDerivatives,
                    "test",
                ),
                Call::DoStep => x::do_step::<M>(c, time, 0.01),
                Call::CancelStep => {
                    x::unsupported::<M>(c, "fmi2CancelStep", Function::CancelStep, "test")
                }
                Call::GetStatus => {
                    let mut v = fmi2OK;
                    x::get_status::<M, fmi2Status>(
                        c,
                        "fmi2GetStatus",
                        fmi2DoStepStatus,
                        &mut v,
                        x::no_status,
                    )
                }
                Call::GetRealStatus => x::get_status::<M, f64>(
                    c,
                    "fmi2GetRealStatus",
                    fmi2LastSuccessfulTime,
                    &mut real[0],
                    x::real_status,
                ),
                Call::GetIntegerStatus => x::get_status::<M, i32>(
                    c,
                    "fmi2GetIntegerStatus",
                    fmi2LastSuccessfulTime,
                    &mut int[0],
                    x::no_status,
                ),
                Call::GetBooleanStatus => x::get_status::<M, i32>(
                    c,
                    "fmi2GetBooleanStatus",
                    fmi2Terminated,
                    &mut boolean[0],
                    x::boolean_status,
                ),
                Call::GetStringStatus => x::get_status::<M, fmi2String>(
                    c,
                    "fmi2GetStringStatus",
                    fmi2PendingStatus,
                    &mut string[0],
                    x::no_status,
                ),
            }
        }
    }
}

fn instance_time<M: Model>(slave: &Slave<M>) -> f64 {
    if slave.c.is_null() {
        return 0.0;
    }
    let inst = unsafe { &*(slave.c as *const crate::Instance<M>) };
    inst.time()
}

/// The FMI 2.0 Co-Simulation state chart, written out per call independently of `state.rs`'s masks
/// so that a wrong mask is caught. StepInProgress is never reached: our fmi2DoStep is synchronous.
pub fn standard_allows(call: Call, machine: Machine) -> bool {
    use Call::*;
    use State::*;
    let Machine::Live(state) = machine else {
        return false;
    };
    let states: &[State] = match call {
        SetDebugLogging
        | Reset
        | GetFMUstate
        | SetFMUstate
        | FreeFMUstate
        | SerializedFMUstateSize
        | SerializeFMUstate
        | DeSerializeFMUstate => &[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        SetupExperiment | EnterInitializationMode => &[Instantiated],
        ExitInitializationMode => &[InitializationMode],
        Terminate => &[StepComplete, StepFailed],
        GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => &[
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => {
            &[Instantiated, InitializationMode, StepComplete]
        }
        GetRealOutputDerivatives => &[StepComplete, StepFailed, StepCanceled, Terminated, Error],
        DoStep => &[StepComplete],
        CancelStep => &[StepInProgress],
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
            &[StepComplete, StepInProgress, StepFailed, Terminated]
        }
    };
    states.contains(&state)
}

/// Bring a new instance to a state of the standard's state chart by legal calls.
pub fn reach<M: Model>(target: State) -> Option<Slave<M>> {
    let s = Slave::<M>::new("table");
    let ok = match target {
        State::Instantiated => true,
        State::InitializationMode => {
            s.setup(0.0, None) == fmi2OK && s.enter_initialization_mode() == fmi2OK
        }
        State::StepComplete => s.initialize(0.0) == fmi2OK,
        State::Terminated => s.initialize(0.0) == fmi2OK && s.terminate() == fmi2OK,
        _ => return None,
    };
    ok.then_some(s)
}

/// Call every function in the state `make` produces; return a description of each mismatch with
/// the allowed-state masks. After each call the instance must still accept `fmi2Reset` (or be
/// fatal, where only `fmi2FreeInstance` is left).
pub fn check_all_calls<M: Model>(label: &str, make: &dyn Fn() -> Slave<M>) -> Vec<String> {
    let mut failures = Vec::new();
    let donor = reach::<M>(State::StepComplete).expect("donor");
    for call in Call::ALL {
        let slave = make();
        let machine = slave.machine();
        slave.clear_log();
        let status = slave.call(call, &donor);
        let legal = standard_allows(call, machine);
        let log = slave.messages();
        if legal {
            if status != call.legal_status() {
                failures.push(format!(
                    "{label}: {call:?} legal, answered {status:?}, log {log:?}"
                ));
            }
            if status == fmi2Error && !log.iter().any(|m| m.contains("not supported")) {
                failures.push(format!(
                    "{label}: {call:?} refused without a reason: {log:?}"
                ));
            }
        } else {
            let expected = format!("illegal call in state {machine}");
            if status != fmi2Error || !log.iter().any(|m| m.contains(&expected)) {
                failures.push(format!(
                    "{label}: {call:?} illegal, answered {status:?}, log {log:?}"
                ));
            }
        }
        if slave.machine() != Machine::Fatal && slave.reset() != fmi2OK {
            failures.push(format!(
                "{label}: after {call:?} fmi2Reset failed: {:?}",
                slave.messages()
            ));
        }
    }
    failures
}

/// The table over the four states every model reaches by legal calls.
pub fn check_state_machine<M: Model>() -> Vec<String> {
    let mut failures = Vec::new();
    for state in [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::Terminated,
    ] {
        let label = format!("{}", Machine::Live(state));
        failures.extend(check_all_calls::<M>(&label, &|| {
            reach::<M>(state).expect("reachable")
        }));
    }
    failures
}

/// The committed modelDescription.xml must be what the variable table generates; with
/// `UPDATE_MODEL_DESCRIPTION` set it is rewritten first.
pub fn check_committed_model_description(info: &'static crate::ModelInfo, path: &str) {
    check_committed(info, path, crate::fmi2::xml::model_description);
}

/// The same for the FMI 3.0 modelDescription.xml.
pub fn check_committed_fmi3_model_description(info: &'static crate::ModelInfo, path: &str) {
    check_committed(info, path, crate::fmi3::xml::model_description);
}

fn check_committed(
    info: &'static crate::ModelInfo,
    path: &str,
    render: fn(&'static crate::ModelInfo) -> String,
) {
    let generated = render(info);
    if std::env::var_os("UPDATE_MODEL_DESCRIPTION").is_some() {
        std::fs::write(path, &generated).expect("writing modelDescription.xml");
    }
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        committed == generated,
        "{path} is out of date with the variable table of {}: run UPDATE_MODEL_DESCRIPTION=1 cargo test",
        info.model_identifier
    );
}
