//! The generic runtime, driven through the same functions the C exports call, on a probe model.

// Tests compare against the platform's own math library.
#![allow(clippy::disallowed_methods)]
use fmi_export::codec::{DecodeError, Decoder, Encoder};
use fmi_export::fmi2::ffi::fmi2Status::*;
use fmi_export::fmi2::ffi::*;
use fmi_export::fmi2::testkit::{Slave, check_all_calls, check_state_machine};
use fmi_export::state::{Machine, State};
use fmi_export::{Depends, Model, ModelInfo, Notes, Values, Variable};

static VARS: [Variable; 6] = [
    Variable::real_parameter(0, "gain", 2.0).min(0.0),
    Variable::real_input(1, "u"),
    Variable::real_input(2, "fail"),
    Variable::real_output(3, "y").depends(Depends::On(&["u"]), Depends::On(&["u", "gain"])),
    Variable::real_output(4, "integral").depends(Depends::Nothing, Depends::Nothing),
    Variable::integer_parameter(0, "mode", 0),
];
static INFO: ModelInfo = ModelInfo::new("Probe", "test model", &VARS, 1.0, 0.1);

/// y = gain * u (feedthrough); integral += u h per step; `fail` = 1 fails the step, 2 panics.
#[derive(Clone)]
struct Probe {
    integral: f64,
    samples: u64,
}

impl Model for Probe {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn check_real(vr: u32, value: f64, _: &Values) -> Result<(), String> {
        if vr == 0 && value < 0.0 {
            Err("gain must be >= 0".into())
        } else {
            Ok(())
        }
    }
    fn check_integer(_: u32, value: i32, _: &Values) -> Result<(), String> {
        if value < 0 {
            Err("mode must be >= 0".into())
        } else {
            Ok(())
        }
    }
    fn initialize(values: &mut Values, _: f64, notes: &mut Notes) -> Result<Self, String> {
        if values.r(0) > 100.0 {
            return Err("gain = 200 is too large".into());
        }
        if values.r(0) == 0.0 {
            notes.warn("gain is zero");
        }
        values.set_r(4, 0.0);
        Ok(Probe {
            integral: 0.0,
            samples: 0,
        })
    }
    fn compute_outputs(&mut self, values: &mut Values, _: f64) -> Result<(), String> {
        self.samples += 1;
        values.set_r(3, values.r(0) * values.r(1));
        Ok(())
    }
    fn do_step(&mut self, values: &mut Values, _: f64, h: f64) -> Result<(), String> {
        match values.r(2) {
            1.0 => return Err("probe failure".into()),
            2.0 => panic!("probe panic"),
            _ => {}
        }
        self.integral += values.r(1) * h;
        values.set_r(4, self.integral);
        Ok(())
    }
    fn encode(&self, out: &mut Encoder) {
        out.f64(self.integral);
        out.u64(self.samples);
    }
    fn decode(input: &mut Decoder, _: &Values) -> Result<Self, DecodeError> {
        Ok(Probe {
            integral: input.finite()?,
            samples: input.u64()?,
        })
    }
}

type P = Slave<Probe>;

fn ready() -> P {
    let s = P::new("probe");
    assert_eq!(s.initialize(0.0), fmi2OK);
    s
}

#[test]
fn every_function_in_every_state_follows_the_masks() {
    let mut failures = check_state_machine::<Probe>();
    failures.extend(check_all_calls::<Probe>("error", &|| {
        let s = ready();
        s.set("fail", 1.0);
        assert_eq!(s.do_step(0.0, 0.1), fmi2Error);
        assert_eq!(s.machine(), Machine::Live(State::Error));
        s
    }));
    failures.extend(check_all_calls::<Probe>("fatal", &|| {
        let s = ready();
        s.set("fail", 2.0);
        assert_eq!(s.do_step(0.0, 0.1), fmi2Fatal);
        s
    }));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_panic_becomes_fatal_with_a_message() {
    let s = ready();
    s.set("fail", 2.0);
    assert_eq!(s.do_step(0.0, 0.1), fmi2Fatal);
    assert!(
        s.last_message().contains("internal error: probe panic"),
        "{:?}",
        s.messages()
    );
    assert_eq!(s.reset(), fmi2Error);
    assert!(s.last_message().contains("illegal call in state fatal"));
}

#[test]
fn error_state_recovers_by_reset_or_set_state() {
    let s = ready();
    let good = s.get_state().unwrap();
    s.set("fail", 1.0);
    assert_eq!(s.do_step(0.0, 0.1), fmi2Error);
    assert!(s.last_message().contains("probe failure"));
    assert_eq!(s.set_state(good), fmi2OK);
    assert_eq!(s.machine(), Machine::Live(State::StepComplete));
    assert_eq!(s.do_step(0.0, 0.1), fmi2OK);
    assert_eq!(s.free_state(good), fmi2OK);
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.initialize(0.0), fmi2OK);
}

#[test]
fn instantiate_refuses_bad_arguments_with_a_reason() {
    let guid = std::ffi::CString::new(INFO.guid()).unwrap();
    let name = c"p";
    let refuse = |n: Option<&std::ffi::CStr>, kind, g: Option<&std::ffi::CStr>, expect: &str| {
        let log = P::instantiate(n, kind, g, None)
            .err()
            .expect("NULL expected");
        assert!(
            log.iter().any(|m| m.contains(expect)),
            "{log:?} lacks {expect}"
        );
    };
    refuse(
        Some(name),
        fmi2CoSimulation,
        Some(c"{wrong}"),
        "does not match",
    );
    refuse(Some(name), fmi2CoSimulation, None, "fmuGUID is NULL");
    refuse(
        Some(name),
        fmi2ModelExchange,
        Some(&guid),
        "Co-Simulation FMU only",
    );
    refuse(None, fmi2CoSimulation, Some(&guid), "instanceName is NULL");
    refuse(
        Some(c""),
        fmi2CoSimulation,
        Some(&guid),
        "instanceName is empty",
    );
    // NULL callbacks and a NULL logger cannot be logged to; they must still give NULL.
    let c = unsafe {
        fmi_export::fmi2::export::instantiate::<Probe>(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    let f = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let c = unsafe {
        fmi_export::fmi2::export::instantiate::<Probe>(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &f,
            0,
            0,
        )
    };
    assert!(c.is_null());
    // Resource locations in every common spelling are accepted.
    for uri in [
        c"file:///tmp/a%20b/resources",
        c"file:/tmp/x",
        c"file://localhost/tmp/x",
    ] {
        assert!(P::instantiate(Some(name), fmi2CoSimulation, Some(&guid), Some(uri)).is_ok());
    }
}

#[test]
fn resource_uris_decode_to_paths() {
    use fmi_export::fmi2::export::resource_path;
    assert_eq!(
        resource_path("file:///a/b%20c").unwrap(),
        std::path::PathBuf::from("/a/b c")
    );
    assert_eq!(
        resource_path("file:/a/b").unwrap(),
        std::path::PathBuf::from("/a/b")
    );
    assert_eq!(
        resource_path("file://localhost/a").unwrap(),
        std::path::PathBuf::from("/a")
    );
    assert!(resource_path("http://host/a").is_err());
    assert!(resource_path("file:///a%zz").is_err());
}

#[test]
fn bad_values_are_refused_and_change_nothing() {
    let s = ready();
    assert_eq!(s.set_real(&[1, 2], &[3.0, 0.0]), fmi2OK);
    // A batch with one bad entry is refused whole.
    assert_eq!(s.set_real(&[1, 2], &[5.0, f64::NAN]), fmi2Error);
    assert!(
        s.last_message().contains("`fail` = NaN rejected"),
        "{}",
        s.last_message()
    );
    assert_eq!(s.get("y"), 6.0);
    assert_eq!(s.set_real(&[99], &[1.0]), fmi2Error);
    assert!(s.last_message().contains("unknown Real value reference 99"));
    assert_eq!(s.set("y", 1.0), fmi2Error);
    assert!(s.last_message().contains("output `y` cannot be set"));
    assert_eq!(s.set("gain", 1.0), fmi2Error);
    assert!(
        s.last_message()
            .contains("fixed parameter `gain` cannot be set: not allowed in state stepComplete")
    );
    assert_eq!(s.set_int("mode", 1), fmi2Error);
    assert_eq!(s.get_integer(&[7]), Err(fmi2Error));
    assert!(
        s.last_message()
            .contains("unknown Integer value reference 7")
    );
    // NULL arrays with a non-zero count.
    let status = unsafe {
        fmi_export::fmi2::export::get_real::<Probe>(s.c, std::ptr::null(), 1, std::ptr::null_mut())
    };
    assert_eq!(status, fmi2Error);
    assert!(s.last_message().contains("vr[] is NULL"));
    let status = unsafe {
        fmi_export::fmi2::export::set_real::<Probe>(s.c, [1u32].as_ptr(), 1, std::ptr::null())
    };
    assert_eq!(status, fmi2Error);
    assert!(s.last_message().contains("value[] is NULL"));
    // Boolean and String: this model has none.
    let status = unsafe {
        fmi_export::fmi2::export::get_boolean::<Probe>(s.c, [0u32].as_ptr(), 1, [0].as_mut_ptr())
    };
    assert_eq!(status, fmi2Error);
    assert!(
        s.last_message()
            .contains("unknown Boolean value reference 0")
    );
    // NULL component.
    let status =
        unsafe { fmi_export::fmi2::export::do_step::<Probe>(std::ptr::null_mut(), 0.0, 0.1) };
    assert_eq!(status, fmi2Error);
    // The instance is still fine.
    assert_eq!(s.do_step(0.0, 0.1), fmi2OK);
    assert!((s.get("integral") - 0.3).abs() < 1e-15);
}

#[test]
fn parameters_are_checked_at_set_and_at_initialization() {
    let s = P::new("p");
    assert_eq!(s.set("gain", -1.0), fmi2Error);
    assert!(
        s.last_message()
            .contains("`gain` = -1 rejected: gain must be >= 0")
    );
    assert_eq!(s.set_int("mode", -3), fmi2Error);
    assert!(s.last_message().contains("mode must be >= 0"));
    assert_eq!(s.set("gain", 200.0), fmi2OK);
    assert_eq!(s.setup(0.0, None), fmi2OK);
    assert_eq!(s.enter_initialization_mode(), fmi2OK);
    assert_eq!(s.exit_initialization_mode(), fmi2Error);
    assert!(s.last_message().contains("gain = 200 is too large"));
    // Still in initialization mode: correct the value and go on.
    assert_eq!(s.set("gain", 0.0), fmi2OK);
    assert_eq!(s.exit_initialization_mode(), fmi2OK);
    let log = s.log();
    assert!(log.iter().any(|(st, cat, m)| *st == fmi2Warning
        && cat == "logStatusWarning"
        && m == "gain is zero"));
}

#[test]
fn feedthrough_outputs_follow_inputs_and_hold_after_a_step() {
    let s = P::new("p");
    s.setup(0.0, None);
    s.enter_initialization_mode();
    s.set("u", 1.5);
    assert_eq!(
        s.get("y"),
        3.0,
        "initialization mode computes from the inputs"
    );
    assert_eq!(s.exit_initialization_mode(), fmi2OK);
    assert_eq!(s.get("y"), 3.0);
    assert_eq!(s.do_step(0.0, 0.1), fmi2OK);
    assert_eq!(s.get("y"), 3.0);
    s.set("u", 2.0);
    assert_eq!(s.get("y"), 4.0);
    assert_eq!(s.get("y"), 4.0);
    assert_eq!(s.do_step(0.1, 0.1), fmi2OK);
    assert!((s.get("integral") - 0.35).abs() < 1e-15);
}

#[test]
fn do_step_checks_time_step_and_stop() {
    let s = P::new("p");
    s.setup(1.0, Some(1.25));
    s.enter_initialization_mode();
    s.exit_initialization_mode();
    assert_eq!(s.do_step(0.0, 0.1), fmi2Error);
    assert!(
        s.last_message()
            .contains("currentCommunicationPoint 0 does not match the instance's time 1")
    );
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(s.do_step(1.0, h), fmi2Error);
        assert!(
            s.last_message()
                .contains("communicationStepSize must be positive")
        );
    }
    assert_eq!(s.do_step(1.0, 0.1), fmi2OK);
    assert_eq!(
        s.do_step(1.1 + 1e-12, 0.05),
        fmi2OK,
        "a point within rounding of the time is accepted"
    );
    assert_eq!(s.do_step(1.15, 0.2), fmi2Error);
    assert!(s.last_message().contains("would pass the stop time 1.25"));
    assert_eq!(s.do_step(1.15, 0.1), fmi2OK);
    assert_eq!(s.real_status(fmi2LastSuccessfulTime), (fmi2OK, 1.25));
    assert_eq!(s.real_status(fmi2DoStepStatus).0, fmi2Discard);
}

fn run(s: &P, from: usize, n: usize) -> Vec<f64> {
    (from..from + n)
        .map(|k| {
            s.set("u", (k as f64).sin());
            let y = s.get("y");
            assert_eq!(s.do_step(k as f64 * 0.1, 0.1), fmi2OK);
            y + s.get("integral")
        })
        .collect()
}

#[test]
fn fmu_state_round_trips_bit_for_bit() {
    let s = ready();
    run(&s, 0, 5);
    let state = s.get_state().unwrap();
    let blob = s.serialize(state).unwrap();
    let first = run(&s, 5, 10);
    assert_eq!(s.set_state(state), fmi2OK);
    assert_eq!(run(&s, 5, 10), first);
    // Into another instance through the serialized form.
    let other = P::new("other");
    let restored = other.deserialize(&blob).unwrap();
    assert_eq!(other.set_state(restored), fmi2OK);
    assert_eq!(run(&other, 5, 10), first);
    assert_eq!(other.free_state(restored), fmi2OK);
    // Overwriting an existing state in place.
    let mut st = state.0;
    assert_eq!(
        unsafe { fmi_export::fmi2::export::get_fmu_state::<Probe>(s.c, &mut st) },
        fmi2OK
    );
    assert_eq!(st, state.0);
    assert_eq!(s.free_state(state), fmi2OK);
}

#[test]
fn bad_state_blobs_are_refused() {
    let s = ready();
    let state = s.get_state().unwrap();
    let blob = s.serialize(state).unwrap();
    s.free_state(state);
    let mut corrupt = blob.clone();
    let mid = corrupt.len() / 2;
    corrupt[mid] ^= 0x40;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("corrupted", corrupt, "checksum"),
        ("truncated", blob[..blob.len() - 3].to_vec(), "checksum"),
        ("empty", vec![], "bad tag"),
        (
            "foreign",
            b"not a state at all, just bytes".to_vec(),
            "bad tag",
        ),
    ];
    for (what, data, expect) in cases {
        assert_eq!(s.deserialize(&data), Err(fmi2Error), "{what}");
        assert!(
            s.last_message().contains(expect),
            "{what}: {}",
            s.last_message()
        );
    }
    // Wrong size handed to fmi2SerializeFMUstate.
    let state = s.get_state().unwrap();
    let mut buf = vec![0u8; 4];
    let status = unsafe {
        fmi_export::fmi2::export::serialize_fmu_state::<Probe>(
            s.c,
            state.0,
            buf.as_mut_ptr() as *mut fmi2Byte,
            4,
        )
    };
    assert_eq!(status, fmi2Error);
    assert!(s.last_message().contains("size is 4"));
    // A state pointer that is not ours.
    let mut junk = [0u64; 8];
    assert_eq!(
        s.set_state(fmi_export::fmi2::testkit::FmuState(
            junk.as_mut_ptr() as fmi2FMUstate
        )),
        fmi2Error
    );
    assert!(s.last_message().contains("not a live state"));
    s.free_state(state);
}

#[test]
fn states_are_owned_by_their_instance() {
    let s = ready();
    let other = ready();
    let state = s.get_state().unwrap();
    // Another instance refuses it without reading it, and the owner still takes it.
    assert_eq!(other.set_state(state), fmi2Error);
    assert!(other.last_message().contains("from another instance"));
    assert_eq!(s.set_state(state), fmi2OK);
    // A freed state is refused, not read.
    assert_eq!(s.free_state(state), fmi2OK);
    assert_eq!(s.set_state(state), fmi2Error);
    assert!(s.last_message().contains("not a live state"));
    assert_eq!(s.free_state(state), fmi2Error);
    // States still held at fmi2FreeInstance are freed with it (valgrind checks this in
    // tests/test_memory.py); a deserialized one counts as handed out too.
    let kept = s.get_state().unwrap();
    let blob = s.serialize(kept).unwrap();
    s.deserialize(&blob).unwrap();
    drop(s);
}

#[test]
fn debug_logging_categories() {
    let s = P::new("p");
    let set = |on, cats: &[&std::ffi::CStr]| {
        let ptrs: Vec<fmi2String> = cats.iter().map(|c| c.as_ptr()).collect();
        unsafe {
            fmi_export::fmi2::export::set_debug_logging::<Probe>(s.c, on, ptrs.len(), ptrs.as_ptr())
        }
    };
    assert_eq!(set(fmi2True, &[c"logStatusWarning", c"logAll"]), fmi2OK);
    assert_eq!(set(fmi2True, &[c"logNonsense"]), fmi2Error);
    assert!(
        s.last_message()
            .contains("unknown log category \"logNonsense\"")
    );
    assert_eq!(set(fmi2False, &[]), fmi2OK);
    s.set("gain", 0.0);
    s.initialize(0.0);
    assert!(
        !s.messages().iter().any(|m| m == "gain is zero"),
        "warnings are off"
    );
}

#[test]
fn instances_in_threads_are_independent() {
    let results: Vec<Vec<f64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                scope.spawn(|| {
                    let s = ready();
                    run(&s, 0, 200)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let sequential = run(&ready(), 0, 200);
    assert!(results.iter().all(|r| *r == sequential));
}

#[test]
fn model_description_lists_structure() {
    let xml = fmi_export::fmi2::xml::model_description(&INFO);
    assert!(xml.contains(&format!("guid=\"{}\"", INFO.guid())));
    assert!(
        xml.contains(r#"<Unknown index="4" dependencies="2"/>"#),
        "{xml}"
    );
    assert!(xml.contains(r#"<Unknown index="5" dependencies=""/>"#));
    assert!(xml.contains(r#"<Unknown index="4" dependencies="1 2"/>"#));
    assert!(xml.contains(r#"<Integer start="0"/>"#));
}

#[test]
fn a_fatal_instance_is_freed_quietly() {
    let s = ready();
    s.set("fail", 2.0);
    assert_eq!(s.do_step(0.0, 0.1), fmi2Fatal);
    s.clear_log();
    unsafe { fmi_export::fmi2::export::free_instance::<Probe>(s.c) };
    assert!(s.messages().is_empty(), "{:?}", s.messages());
    // Already freed: the driver must not free it again.
    std::mem::forget(s);
}
