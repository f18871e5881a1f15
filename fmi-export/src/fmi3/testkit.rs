//! FMI 3.0 test driver for FMUs built on this crate: instances made through the same generic
//! functions the exported symbols forward to, with the log captured, and the hostile-call table
//! of FMI 2.0 redone for 3.0 (every pointer NULL, wrong value references and counts, non-finite
//! values, calls out of state, the functions not provided) in every reachable state.

use crate::fmi3 as x;
use crate::fmi3::ffi::*;
use crate::{Interface, Model};
use std::ffi::{CStr, CString, c_char};
use std::marker::PhantomData;
use std::ptr::{null, null_mut};
use std::sync::Mutex;

/// Log lines as (status, category, message).
#[derive(Default)]
pub struct Log {
    pub lines: Mutex<Vec<(fmi3Status, String, String)>>,
}

impl Log {
    pub fn messages(&self) -> Vec<String> {
        self.lines
            .lock()
            .map(|l| l.iter().map(|(_, _, m)| m.clone()).collect())
            .unwrap_or_default()
    }

    fn count(&self) -> usize {
        self.lines.lock().map(|l| l.len()).unwrap_or(0)
    }
}

unsafe extern "C" fn capture(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let log = unsafe { &*(env as *const Log) };
    let text = |p: fmi3String| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    if let Ok(mut lines) = log.lines.lock() {
        lines.push((status, text(category), text(message)));
    }
}

/// The states of FMI 3.0 an instance of ours can be in, and how a test gets there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reach {
    Instantiated,
    InitializationMode,
    StepMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
}

impl Reach {
    pub const CO_SIMULATION: [Reach; 4] = [
        Reach::Instantiated,
        Reach::InitializationMode,
        Reach::StepMode,
        Reach::Terminated,
    ];
    pub const MODEL_EXCHANGE: [Reach; 5] = [
        Reach::Instantiated,
        Reach::InitializationMode,
        Reach::EventMode,
        Reach::ContinuousTimeMode,
        Reach::Terminated,
    ];

    fn name(self) -> &'static str {
        match self {
            Reach::Instantiated => "Instantiated",
            Reach::InitializationMode => "Initialization Mode",
            Reach::StepMode => "Step Mode",
            Reach::EventMode => "Event Mode",
            Reach::ContinuousTimeMode => "Continuous-Time Mode",
            Reach::Terminated => "Terminated",
        }
    }
}

/// One FMI 3.0 instance with its log; freed on drop.
pub struct Slave3<M: Model> {
    pub c: fmi3Instance,
    pub log: Box<Log>,
    pub interface: Interface,
    _model: PhantomData<M>,
}

impl<M: Model> Slave3<M> {
    pub fn new(interface: Interface) -> Slave3<M> {
        Slave3::with_resource_path(interface, None)
    }

    /// Instantiated with `resource_path` as the importer's resourcePath (NULL for `None`).
    pub fn with_resource_path(interface: Interface, resource_path: Option<&CStr>) -> Slave3<M> {
        let log = Box::new(Log::default());
        let token = CString::new(M::info().guid()).expect("ASCII");
        let request = x::Request {
            function: "test",
            interface,
            instance_name: c"test".as_ptr(),
            token: token.as_ptr(),
            resource_path: resource_path.map_or(null(), CStr::as_ptr),
            logging_on: fmi3True,
            environment: &*log as *const Log as fmi3InstanceEnvironment,
            log: Some(capture),
        };
        let c = unsafe { x::instantiate::<M>(request, None) };
        assert!(!c.is_null(), "instantiate: {:?}", log.messages());
        Slave3 {
            c,
            log,
            interface,
            _model: PhantomData,
        }
    }

    /// A new instance in `state`.
    pub fn reached(interface: Interface, state: Reach) -> Slave3<M> {
        let s = Slave3::new(interface);
        let ok = |status: fmi3Status, what: &str| {
            assert_eq!(status, fmi3OK, "{what}: {:?}", s.log.messages())
        };
        unsafe {
            if state != Reach::Instantiated {
                let init = x::enter_initialization_mode::<M>(s.c, 0, 0.0, 0.0, 0, 0.0);
                ok(init, "fmi3EnterInitializationMode");
            }
            if matches!(state, Reach::InitializationMode | Reach::Instantiated) {
                return s;
            }
            ok(
                x::exit_initialization_mode::<M>(s.c),
                "fmi3ExitInitializationMode",
            );
            if state == Reach::ContinuousTimeMode
                || (state == Reach::Terminated && interface == Interface::ModelExchange)
            {
                let mut flags = [0u8; 5];
                let mut next = 0.0;
                let ptrs = flags.each_mut().map(|f| f as *mut u8);
                ok(
                    x::update_discrete_states::<M>(s.c, ptrs, &mut next),
                    "update",
                );
                ok(
                    x::enter_continuous_time_mode::<M>(s.c),
                    "fmi3EnterContinuousTimeMode",
                );
            }
            if state == Reach::Terminated {
                ok(x::terminate::<M>(s.c), "fmi3Terminate");
            }
        }
        s
    }
}

impl<M: Model> Drop for Slave3<M> {
    fn drop(&mut self) {
        unsafe { x::free_instance::<M>(self.c) }
    }
}

/// Whether an instantiation for `interface` with the right token is refused (NULL): for an
/// interface the model does not offer. No logMessage: the reason goes to stderr.
pub fn instantiation_refused<M: Model>(interface: Interface) -> bool {
    let token = CString::new(M::info().guid()).expect("ASCII");
    let request = x::Request {
        function: "test",
        interface,
        instance_name: c"refused".as_ptr(),
        token: token.as_ptr(),
        resource_path: null(),
        logging_on: fmi3False,
        environment: null_mut(),
        log: None,
    };
    let c = unsafe { x::instantiate::<M>(request, None) };
    if !c.is_null() {
        unsafe { x::free_instance::<M>(c) };
    }
    c.is_null()
}

type Call<M> = (&'static str, fn(&Slave3<M>) -> fmi3Status);

/// Calls every one of which is wrong in any state: each must return fmi3Error and log why.
/// A value reference no FMU of ours has.
const BAD_VR: u32 = 99_999;

fn hostile<M: Model>() -> Vec<Call<M>> {
    vec![
        ("fmi3GetFloat64, vr NULL", |s| unsafe {
            let mut v = [0.0];
            x::get_float64::<M>(s.c, null(), 1, v.as_mut_ptr(), 1)
        }),
        ("fmi3GetFloat64, values NULL", |s| unsafe {
            x::get_float64::<M>(s.c, [0u32].as_ptr(), 1, null_mut(), 1)
        }),
        ("fmi3GetFloat64, nValues wrong", |s| unsafe {
            let mut v = [0.0; 2];
            x::get_float64::<M>(s.c, [0u32].as_ptr(), 1, v.as_mut_ptr(), 2)
        }),
        ("fmi3GetFloat64, unknown vr", |s| unsafe {
            let mut v = [0.0];
            x::get_float64::<M>(s.c, [BAD_VR].as_ptr(), 1, v.as_mut_ptr(), 1)
        }),
        ("fmi3SetFloat64, NaN", |s| unsafe {
            x::set_float64::<M>(
                s.c,
                [first_input::<M>()].as_ptr(),
                1,
                [f64::NAN].as_ptr(),
                1,
            )
        }),
        ("fmi3SetFloat64, unknown vr", |s| unsafe {
            x::set_float64::<M>(s.c, [BAD_VR].as_ptr(), 1, [0.0].as_ptr(), 1)
        }),
        ("fmi3SetFloat64, a Real then an unknown vr", |s| unsafe {
            let vrs = [first_input::<M>(), BAD_VR];
            x::set_float64::<M>(s.c, vrs.as_ptr(), 2, [0.0, 0.0].as_ptr(), 2)
        }),
        ("fmi3SetFloat64, nValues wrong", |s| unsafe {
            x::set_float64::<M>(s.c, [first_input::<M>()].as_ptr(), 1, [0.0; 2].as_ptr(), 2)
        }),
        ("fmi3SetFloat64, values NULL", |s| unsafe {
            x::set_float64::<M>(s.c, [0u32].as_ptr(), 1, null(), 1)
        }),
        ("fmi3GetInt32 of a Float64", |s| unsafe {
            let mut v = [0];
            x::get_int32::<M>(s.c, [0u32].as_ptr(), 1, v.as_mut_ptr(), 1)
        }),
        ("fmi3SetInt32, unknown vr", |s| unsafe {
            x::set_int32::<M>(s.c, [BAD_VR].as_ptr(), 1, [1].as_ptr(), 1)
        }),
        ("fmi3GetBoolean, any vr", |s| unsafe {
            let call = ("fmi3GetBoolean", "Boolean");
            let f = crate::state::Function::GetValueFmi3;
            x::no_variables::<M>(s.c, call, f, ([0u32].as_ptr(), 1), Some(1))
        }),
        ("fmi3DoStep, out-pointers NULL", |s| unsafe {
            x::do_step::<M>(
                s.c,
                0.0,
                0.01,
                0,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
            )
        }),
        ("fmi3DoStep, only lastSuccessfulTime NULL", |s| unsafe {
            let (mut a, mut b, mut c) = (0u8, 0u8, 0u8);
            x::do_step::<M>(s.c, 0.0, 0.01, 0, &mut a, &mut b, &mut c, null_mut())
        }),
        ("fmi3DoStep, only eventHandlingNeeded NULL", |s| unsafe {
            let (mut b, mut c, mut t) = (0u8, 0u8, 0.0);
            x::do_step::<M>(s.c, 0.0, 0.01, 0, null_mut(), &mut b, &mut c, &mut t)
        }),
        ("fmi3DoStep, h NaN", |s| unsafe {
            let (mut a, mut b, mut c, mut t) = (0u8, 0u8, 0u8, 0.0);
            x::do_step::<M>(s.c, 0.0, f64::NAN, 0, &mut a, &mut b, &mut c, &mut t)
        }),
        ("fmi3DoStep, the time overflows", |s| unsafe {
            let (mut a, mut b, mut c, mut t) = (0u8, 0u8, 0u8, 0.0);
            x::do_step::<M>(s.c, 0.0, f64::MAX, 0, &mut a, &mut b, &mut c, &mut t);
            x::do_step::<M>(s.c, t, f64::MAX, 0, &mut a, &mut b, &mut c, &mut t)
        }),
        ("fmi3UpdateDiscreteStates, NULL", |s| unsafe {
            x::update_discrete_states::<M>(s.c, [null_mut(); 5], null_mut())
        }),
        ("fmi3CompletedIntegratorStep, NULL", |s| unsafe {
            x::completed_integrator_step::<M>(s.c, 0, null_mut(), null_mut())
        }),
        ("fmi3SetContinuousStates, NULL", |s| unsafe {
            x::set_continuous_states::<M>(s.c, null(), 5)
        }),
        ("fmi3GetContinuousStateDerivatives, wrong n", |s| unsafe {
            let mut v = [0.0; 9];
            x::get_continuous_state_derivatives::<M>(s.c, v.as_mut_ptr(), 9)
        }),
        ("fmi3GetEventIndicators, NULL", |s| unsafe {
            x::get_event_indicators::<M>(s.c, null_mut(), 3)
        }),
        ("fmi3GetDirectionalDerivative, NULL", |s| unsafe {
            let k = (null(), 1);
            x::derivative::<M>(s.c, false, k, k, (null(), 1), (null_mut(), 1))
        }),
        ("fmi3GetAdjointDerivative, unknown vr", |s| unsafe {
            let (mut out, v) = ([0.0], [BAD_VR]);
            let vrs = (v.as_ptr(), 1);
            x::derivative::<M>(
                s.c,
                true,
                vrs,
                vrs,
                ([1.0].as_ptr(), 1),
                (out.as_mut_ptr(), 1),
            )
        }),
        ("fmi3GetFMUState, NULL", |s| unsafe {
            x::get_fmu_state::<M>(s.c, null_mut())
        }),
        ("fmi3SetFMUState, made up", |s| unsafe {
            x::set_fmu_state::<M>(s.c, 0x1234 as fmi3FMUState)
        }),
        ("fmi3DeserializeFMUState, garbage", |s| unsafe {
            let mut state = null_mut();
            x::deserialize_fmu_state::<M>(s.c, [1u8, 2, 3].as_ptr(), 3, &mut state)
        }),
        ("fmi3SetDebugLogging, unknown category", |s| unsafe {
            let names: [*const c_char; 1] = [c"noSuchCategory".as_ptr()];
            x::set_debug_logging::<M>(s.c, fmi3True, 1, names.as_ptr())
        }),
        ("fmi3SetDebugLogging, categories NULL", |s| unsafe {
            x::set_debug_logging::<M>(s.c, fmi3True, 2, null())
        }),
        ("fmi3GetIntervalDecimal of a Float64", |s| unsafe {
            let (mut interval, mut qualifier) = ([0.0], [0]);
            let (t, q) = (interval.as_mut_ptr(), qualifier.as_mut_ptr());
            x::clocks::get_interval_decimal::<M>(s.c, [0u32].as_ptr(), 1, t, q)
        }),
        ("fmi3SetClock of a Float64", |s| unsafe {
            x::clocks::set_clock::<M>(s.c, [0u32].as_ptr(), 1, [fmi3True].as_ptr())
        }),
        ("fmi3SetShiftFraction, a vr", |s| unsafe {
            let call = ("fmi3SetShiftFraction", x::clocks::FRACTIONS);
            x::clocks::not_offered::<M>(s.c, call, [0u32].as_ptr(), 1)
        }),
        ("fmi3GetNumberOfContinuousStates, NULL", |s| unsafe {
            let count = x::continuous_state_count::<M>;
            x::get_number::<M>(s.c, "fmi3GetNumberOfContinuousStates", null_mut(), count)
        }),
        ("fmi3EnterConfigurationMode", |s| unsafe {
            x::unsupported::<M>(
                s.c,
                "fmi3EnterConfigurationMode",
                "no structural parameters",
            )
        }),
    ]
}

/// The first input's value reference (every model of ours has inputs).
fn first_input<M: Model>() -> u32 {
    M::info()
        .variables
        .iter()
        .find(|v| v.causality == crate::Causality::Input)
        .map_or(0, |v| v.value_reference)
}

/// Every hostile call in every reachable state of `interface`, on a fresh instance each: fmi3Error
/// with a logged reason, and the instance answers a structural question afterwards. Also every
/// call on a NULL instance. Returns the failures.
pub fn check_hostile_calls<M: Model>(interface: Interface) -> Vec<String> {
    let mut failures = Vec::new();
    let states: &[Reach] = match interface {
        Interface::CoSimulation => &Reach::CO_SIMULATION,
        Interface::ModelExchange => &Reach::MODEL_EXCHANGE,
    };
    for &state in states {
        for (name, call) in hostile::<M>() {
            let s = Slave3::<M>::reached(interface, state);
            let before = s.log.count();
            let status = call(&s);
            if status != fmi3Error {
                failures.push(format!("{name} in {}: status {status}", state.name()));
            }
            if s.log.count() == before {
                failures.push(format!("{name} in {}: no reason logged", state.name()));
            }
            let mut n = 0;
            let count = x::continuous_state_count::<M>;
            let probe = unsafe { x::get_number::<M>(s.c, "probe", &mut n, count) };
            if probe != fmi3OK {
                failures.push(format!(
                    "{name} in {}: instance unusable afterwards",
                    state.name()
                ));
            }
        }
    }
    let null_instance = Slave3::<M> {
        c: null_mut(),
        log: Box::default(),
        interface,
        _model: PhantomData,
    };
    for (name, call) in hostile::<M>() {
        if call(&null_instance) != fmi3Error {
            failures.push(format!("{name} on a NULL instance: not fmi3Error"));
        }
    }
    std::mem::forget(null_instance);
    failures
}

/// The calls whose legal states the standard fixes, with valid arguments: fmi3OK in exactly the
/// states listed, elsewhere fmi3Error with "illegal call in state ..." logged. A model with a
/// sample clock takes inputs only before Event Mode (and during ticks, which no state here is):
/// elsewhere the refusal names the clock; and it takes fmi3SetClock in Event Mode.
pub fn check_state_machine<M: Model>(interface: Interface) -> Vec<String> {
    use Reach::*;
    type Legal<M> = (&'static str, &'static [Reach], fn(&Slave3<M>) -> fmi3Status);
    let clocked = M::info().sample_clock.is_some();
    let inputs_settable: &'static [Reach] = if clocked {
        &[Instantiated, InitializationMode]
    } else {
        &[
            Instantiated,
            InitializationMode,
            StepMode,
            EventMode,
            ContinuousTimeMode,
        ]
    };
    let mut calls: Vec<Legal<M>> = vec![
        ("fmi3EnterInitializationMode", &[Instantiated], |s| unsafe {
            x::enter_initialization_mode::<M>(s.c, 0, 0.0, 0.0, 0, 0.0)
        }),
        (
            "fmi3ExitInitializationMode",
            &[InitializationMode],
            |s| unsafe { x::exit_initialization_mode::<M>(s.c) },
        ),
        ("fmi3DoStep", &[StepMode], |s| unsafe {
            let (mut a, mut b, mut c, mut t) = (0u8, 0u8, 0u8, 0.0);
            x::do_step::<M>(s.c, 0.0, 0.01, 0, &mut a, &mut b, &mut c, &mut t)
        }),
        ("fmi3EnterEventMode", &[ContinuousTimeMode], |s| unsafe {
            x::enter_event_mode::<M>(s.c)
        }),
        ("fmi3EnterContinuousTimeMode", &[EventMode], |s| unsafe {
            x::enter_continuous_time_mode::<M>(s.c)
        }),
        (
            "fmi3GetFloat64",
            &[
                Instantiated,
                InitializationMode,
                StepMode,
                EventMode,
                ContinuousTimeMode,
                Terminated,
            ],
            |s| unsafe {
                let mut v = [0.0];
                x::get_float64::<M>(s.c, [0u32].as_ptr(), 1, v.as_mut_ptr(), 1)
            },
        ),
        ("fmi3SetFloat64 of an input", inputs_settable, |s| unsafe {
            x::set_float64::<M>(s.c, [first_input::<M>()].as_ptr(), 1, [0.5].as_ptr(), 1)
        }),
        (
            "fmi3Terminate",
            &[StepMode, EventMode, ContinuousTimeMode],
            |s| unsafe { x::terminate::<M>(s.c) },
        ),
    ];
    if clocked {
        calls.push(("fmi3SetClock", &[EventMode], |s| unsafe {
            let clock = crate::fmi3::references::References::of(M::info()).clock();
            x::clocks::set_clock::<M>(s.c, [clock].as_ptr(), 1, [fmi3False].as_ptr())
        }));
    }
    let states: &[Reach] = match interface {
        Interface::CoSimulation => &Reach::CO_SIMULATION,
        Interface::ModelExchange => &Reach::MODEL_EXCHANGE,
    };
    let mut failures = Vec::new();
    for &state in states {
        for (name, legal, call) in &calls {
            let s = Slave3::<M>::reached(interface, state);
            let status = call(&s);
            let allowed = legal.contains(&state);
            if allowed && status != fmi3OK {
                failures.push(format!(
                    "{name} in {}: refused: {:?}",
                    state.name(),
                    s.log.messages()
                ));
            }
            let refusal = if clocked
                && *name == "fmi3SetFloat64 of an input"
                && matches!(state, EventMode | ContinuousTimeMode)
            {
                "is clocked by".to_string()
            } else {
                format!("illegal call in state {}", state.name())
            };
            if !allowed
                && (status != fmi3Error || !s.log.messages().iter().any(|m| m.contains(&refusal)))
            {
                failures.push(format!(
                    "{name} in {}: status {status}, log {:?}",
                    state.name(),
                    s.log.messages()
                ));
            }
        }
    }
    failures
}
