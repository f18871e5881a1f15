//! Through the C ABI of a loaded binary: every function in every state an importer reaches by
//! legal calls (against the standard's chart in `fmi_export::fmi2::testkit::standard_allows`), then the
//! hostile calls a careless importer makes. Every line is printed, so the report of one platform
//! can be compared with another's; a mismatch with the expectation is a failure.

use crate::library::{DISCARD, ERROR, Fmu, FmuState, Instance, OK, Status, status_name};

/// A hostile call: its label, the call, a text its log must contain.
type Case<'a> = (&'static str, Box<dyn Fn() -> Status + 'a>, &'static str);
use fmi_export::fmi2::ffi::{
    fmi2CoSimulation, fmi2DoStepStatus, fmi2FMUstate, fmi2LastSuccessfulTime, fmi2ModelExchange,
    fmi2PendingStatus, fmi2String, fmi2Terminated,
};
use fmi_export::fmi2::testkit::{Call, standard_allows};
use fmi_export::state::{Machine, State};
use std::ffi::CString;

pub struct Report {
    pub lines: Vec<String>,
    pub failures: Vec<String>,
}

impl Report {
    fn record(&mut self, label: &str, status: Status, log: &[String], ok: bool) {
        let first = log.first().map_or("", String::as_str);
        self.lines
            .push(format!("{label}\t{}\t{first}", status_name(status)));
        if !ok {
            self.failures
                .push(format!("{label}: {} {log:?}", status_name(status)));
        }
    }
}

/// A new instance brought to `state` by legal calls.
fn reach<'a>(fmu: &'a Fmu, state: State) -> Instance<'a> {
    let s = fmu.instantiate("table").expect("fmi2Instantiate");
    let ok = match state {
        State::Instantiated => true,
        State::InitializationMode => s.setup(0.0, None) == OK && s.enter_init() == OK,
        State::StepComplete => {
            s.setup(0.0, None) == OK && s.enter_init() == OK && s.exit_init() == OK
        }
        State::Terminated => {
            s.setup(0.0, None) == OK
                && s.enter_init() == OK
                && s.exit_init() == OK
                && s.terminate() == OK
        }
        _ => unreachable!("not reached by legal calls"),
    };
    assert!(ok, "reaching {state:?}: {:?}", s.messages());
    s
}

/// One call with valid arguments; states are taken from `donor` where `s` may not make one.
fn call(s: &Instance, state: State, call: Call, donor: &Instance) -> Status {
    let api = s.api();
    let c = s.c;
    let input = s
        .fmu
        .variables
        .iter()
        .find(|v| v.causality == "input" && v.type_name == "Real")
        .map(|v| v.value_reference);
    let vr = [0u32];
    let mut real = [0.0f64];
    let mut int = [0i32];
    let mut string: [fmi2String; 1] = [std::ptr::null()];
    let owner = if standard_allows(Call::GetFMUstate, Machine::Live(state)) {
        s
    } else {
        donor
    };
    let state_of = || owner.get_state().expect("FMU state");
    unsafe {
        match call {
            Call::SetDebugLogging => (api.set_debug_logging)(c, 1, 0, std::ptr::null()),
            Call::SetupExperiment => (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            Call::EnterInitializationMode => (api.enter_initialization_mode)(c),
            Call::ExitInitializationMode => (api.exit_initialization_mode)(c),
            Call::Terminate => (api.terminate)(c),
            Call::Reset => (api.reset)(c),
            Call::GetReal => (api.get_real)(c, vr.as_ptr(), 1, real.as_mut_ptr()),
            Call::GetInteger => (api.get_integer)(c, vr.as_ptr(), 0, int.as_mut_ptr()),
            Call::GetBoolean => (api.get_boolean)(c, vr.as_ptr(), 0, int.as_mut_ptr()),
            Call::GetString => (api.get_string)(c, vr.as_ptr(), 0, string.as_mut_ptr()),
            Call::SetReal => match input {
                Some(i) => (api.set_real)(c, [i].as_ptr(), 1, [0.0].as_ptr()),
                None => (api.set_real)(c, vr.as_ptr(), 0, real.as_ptr()),
            },
            Call::SetInteger => (api.set_integer)(c, vr.as_ptr(), 0, int.as_ptr()),
            Call::SetBoolean => (api.set_boolean)(c, vr.as_ptr(), 0, int.as_ptr()),
            Call::SetString => (api.set_string)(c, vr.as_ptr(), 0, string.as_ptr()),
            Call::GetFMUstate => {
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                let status = (api.get_fmu_state)(c, &mut st);
                if !st.is_null() {
                    s.free_state(FmuState(st));
                }
                status
            }
            Call::SetFMUstate => {
                let st = state_of();
                let status = (api.set_fmu_state)(c, st.0);
                owner.free_state(st);
                status
            }
            Call::FreeFMUstate => {
                let mut st = state_of().0;
                let status = (api.free_fmu_state)(c, &mut st);
                if !st.is_null() {
                    owner.free_state(FmuState(st));
                }
                status
            }
            Call::SerializedFMUstateSize => {
                let st = state_of();
                let mut n = 0usize;
                let status = (api.serialized_size)(c, st.0, &mut n);
                owner.free_state(st);
                status
            }
            Call::SerializeFMUstate => {
                let st = state_of();
                let size = owner.serialize(st).expect("serialize").len();
                let mut buf = vec![0u8; size];
                let status = (api.serialize)(c, st.0, buf.as_mut_ptr() as *mut _, size);
                owner.free_state(st);
                status
            }
            Call::DeSerializeFMUstate => {
                let blob = owner.snapshot().expect("serialize");
                let mut out: fmi2FMUstate = std::ptr::null_mut();
                let status = (api.deserialize)(c, blob.as_ptr() as *const _, blob.len(), &mut out);
                if !out.is_null() {
                    s.free_state(FmuState(out));
                }
                status
            }
            Call::GetDirectionalDerivative => {
                // An FMU that provides them is asked d(first output)/d(first input).
                let output = s
                    .fmu
                    .variables
                    .iter()
                    .find(|v| v.causality == "output" && v.type_name == "Real")
                    .map_or(0, |v| v.value_reference);
                let (unknown, known) = if s.fmu.directional_derivatives {
                    ([output], [input.unwrap_or(0)])
                } else {
                    (vr, vr)
                };
                (api.get_directional_derivative)(
                    c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    [1.0].as_ptr(),
                    real.as_mut_ptr(),
                )
            }
            Call::SetRealInputDerivatives => {
                (api.set_real_input_derivatives)(c, vr.as_ptr(), 1, [1].as_ptr(), [0.0].as_ptr())
            }
            Call::GetRealOutputDerivatives => (api.get_real_output_derivatives)(
                c,
                vr.as_ptr(),
                1,
                [1].as_ptr(),
                real.as_mut_ptr(),
            ),
            Call::DoStep => (api.do_step)(c, 0.0, 0.01, 1),
            Call::CancelStep => (api.cancel_step)(c),
            Call::GetStatus => (api.get_status)(c, fmi2DoStepStatus, &mut int[0]),
            Call::GetRealStatus => (api.get_real_status)(c, fmi2LastSuccessfulTime, &mut real[0]),
            Call::GetIntegerStatus => {
                (api.get_integer_status)(c, fmi2LastSuccessfulTime, &mut int[0])
            }
            Call::GetBooleanStatus => (api.get_boolean_status)(c, fmi2Terminated, &mut int[0]),
            Call::GetStringStatus => (api.get_string_status)(c, fmi2PendingStatus, &mut string[0]),
        }
    }
}

/// The four states every importer reaches, times every function.
pub fn state_machine(fmu: &Fmu, report: &mut Report) {
    let donor = reach(fmu, State::StepComplete);
    for state in [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::Terminated,
    ] {
        let machine = Machine::Live(state);
        for c in Call::ALL {
            let s = reach(fmu, state);
            s.clear_log();
            let status = call(&s, state, c, &donor);
            let log = s.messages();
            let ok = if standard_allows(c, machine) {
                let provided = c == Call::GetDirectionalDerivative && fmu.directional_derivatives;
                let legal = if provided {
                    OK
                } else {
                    c.legal_status() as Status
                };
                status == legal
                    && (status != ERROR || log.iter().any(|m| m.contains("not supported")))
            } else {
                let expected = format!("illegal call in state {machine}");
                status == ERROR && log.iter().any(|m| m.contains(&expected))
            };
            report.record(&format!("{machine}\t{c:?}"), status, &log, ok);
            let reset = s.reset();
            if reset != OK {
                report.failures.push(format!(
                    "{machine} {c:?}: fmi2Reset afterwards: {}",
                    status_name(reset)
                ));
            }
        }
    }
}

/// `fmi2Instantiate` must have answered NULL with a message containing `why`.
fn expect_null(report: &mut Report, label: &str, r: Result<Instance, Vec<String>>, why: &str) {
    match r {
        Ok(_) => report.record(label, OK, &[], false),
        Err(log) => {
            let ok = log.iter().any(|m| m.contains(why));
            report.record(label, ERROR, &log, ok);
        }
    }
}

/// The calls a careless importer makes: each refused with a message, the instance still usable.
pub fn hostile(fmu: &Fmu, report: &mut Report) {
    let guid = CString::new(fmu.guid.as_str()).expect("GUID");
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").expect("GUID");
    expect_null(
        report,
        "instantiate\twrong GUID",
        fmu.instantiate_with("h", fmi2CoSimulation, Some(&wrong), None),
        "does not match",
    );
    expect_null(
        report,
        "instantiate\tNULL GUID",
        fmu.instantiate_with("h", fmi2CoSimulation, None, None),
        "fmuGUID is NULL",
    );
    let me = fmu.instantiate_with("h", fmi2ModelExchange, Some(&guid), None);
    if fmu.model_exchange {
        // Offered: it must instantiate (and is freed at once).
        let ok = me.is_ok();
        report.record("instantiate\tModel Exchange", OK, &[], ok);
    } else {
        expect_null(report, "instantiate\tModel Exchange", me, "Co-Simulation");
    }
    // SAFETY: NULL callbacks: the FMU must answer NULL without calling anything.
    let c = unsafe {
        (fmu.api.instantiate)(
            c"h".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    report.record(
        "instantiate\tNULL callbacks",
        if c.is_null() { ERROR } else { OK },
        &[],
        c.is_null(),
    );
    let bad_uri = CString::new("http://example/resources").expect("URI");
    match fmu.instantiate_with("h", fmi2CoSimulation, Some(&guid), Some(&bad_uri)) {
        Ok(s) => {
            // Our models read no resources: the URI is not looked at, and nothing is warned of.
            let log = s.messages();
            let ok = log.is_empty();
            report.record("instantiate\tnon-file resource URI", OK, &log, ok);
        }
        Err(log) => report.record("instantiate\tnon-file resource URI", ERROR, &log, false),
    }
    match fmu.instantiate("h") {
        Ok(s) => {
            let log = s.messages();
            report.record(
                "instantiate\tthis platform's resource URI",
                OK,
                &log,
                log.is_empty(),
            );
        }
        Err(log) => report.record(
            "instantiate\tthis platform's resource URI",
            ERROR,
            &log,
            false,
        ),
    }
    // SAFETY: NULL instances must be refused before anything is read through them.
    unsafe {
        (fmu.api.free_instance)(std::ptr::null_mut());
        let status = (fmu.api.do_step)(std::ptr::null_mut(), 0.0, 0.01, 1);
        report.record("NULL instance\tfmi2DoStep", status, &[], status == ERROR);
        let mut v = 0.0;
        let status = (fmu.api.get_real)(std::ptr::null_mut(), [0].as_ptr(), 1, &mut v);
        report.record("NULL instance\tfmi2GetReal", status, &[], status == ERROR);
        let version = std::ffi::CStr::from_ptr((fmu.api.version)())
            .to_string_lossy()
            .into_owned();
        let platform = std::ffi::CStr::from_ptr((fmu.api.types_platform)())
            .to_string_lossy()
            .into_owned();
        let ok = version == "2.0" && platform == "default";
        report.record(&format!("version\t{version} {platform}"), OK, &[], ok);
    }

    let s = reach(fmu, State::StepComplete);
    let input = fmu
        .variables
        .iter()
        .find(|v| v.causality == "input" && v.type_name == "Real")
        .map(|v| v.value_reference)
        .expect("a Real input");
    let parameter = fmu
        .variables
        .iter()
        .find(|v| v.causality == "parameter" && v.type_name == "Real")
        .map(|v| v.value_reference)
        .expect("a Real parameter");
    let out = [0.0f64; 2];
    // SAFETY: each call passes what its label says; the FMU must check it.
    let cases: Vec<Case> = vec![
        (
            "fmi2GetReal\tNULL value references, nvr = 1",
            Box::new(|| unsafe {
                (fmu.api.get_real)(s.c, std::ptr::null(), 1, out.as_ptr() as *mut f64)
            }),
            "NULL",
        ),
        (
            "fmi2GetReal\tunknown value reference",
            Box::new(|| unsafe {
                (fmu.api.get_real)(s.c, [999_999].as_ptr(), 1, out.as_ptr() as *mut f64)
            }),
            "999999",
        ),
        (
            "fmi2GetInteger\ta Real's value reference",
            Box::new(|| unsafe {
                (fmu.api.get_integer)(s.c, [input].as_ptr(), 1, [0i32].as_ptr() as *mut i32)
            }),
            "",
        ),
        (
            "fmi2SetReal\tNaN input",
            Box::new(|| unsafe {
                (fmu.api.set_real)(s.c, [input].as_ptr(), 1, [f64::NAN].as_ptr())
            }),
            "",
        ),
        (
            "fmi2SetReal\tparameter after initialization",
            Box::new(|| unsafe {
                (fmu.api.set_real)(s.c, [parameter].as_ptr(), 1, [1.0].as_ptr())
            }),
            "",
        ),
        (
            "fmi2DoStep\twrong communication point",
            Box::new(|| unsafe { (fmu.api.do_step)(s.c, 5.0, 0.01, 1) }),
            "",
        ),
        (
            "fmi2DoStep\tnegative step",
            Box::new(|| unsafe { (fmu.api.do_step)(s.c, 0.0, -0.01, 1) }),
            "",
        ),
        (
            "fmi2DoStep\tNaN step",
            Box::new(|| unsafe { (fmu.api.do_step)(s.c, 0.0, f64::NAN, 1) }),
            "",
        ),
        (
            "fmi2DeSerializeFMUstate\tgarbage bytes",
            Box::new(|| unsafe {
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                let junk = [7u8; 64];
                (fmu.api.deserialize)(s.c, junk.as_ptr() as *const _, junk.len(), &mut st)
            }),
            "",
        ),
        (
            "fmi2SerializeFMUstate\tbuffer too small",
            Box::new(|| unsafe {
                let st = s.get_state().expect("state");
                let mut buf = [0u8; 4];
                let status = (fmu.api.serialize)(s.c, st.0, buf.as_mut_ptr() as *mut _, buf.len());
                s.free_state(st);
                status
            }),
            "",
        ),
        (
            "fmi2SetDebugLogging\tunknown category",
            Box::new(|| unsafe {
                let cat = [c"noSuchCategory".as_ptr()];
                (fmu.api.set_debug_logging)(s.c, 1, 1, cat.as_ptr())
            }),
            "noSuchCategory",
        ),
    ];
    for (label, run, needle) in cases {
        s.clear_log();
        let status = run();
        let log = s.messages();
        let refused = status == ERROR || status == DISCARD;
        let ok = refused && !log.is_empty() && log.iter().any(|m| m.contains(needle));
        report.record(label, status, &log, ok);
        // The instance stays usable: back to a clean state, one more legal step.
        let recovered = s.reset() == OK
            && s.setup(0.0, None) == OK
            && s.enter_init() == OK
            && s.exit_init() == OK
            && s.do_step(0.0, 0.01) == OK;
        if !recovered {
            report
                .failures
                .push(format!("{label}: unusable afterwards: {:?}", s.messages()));
        }
    }
}
