//! SpherePlant through its FMI functions.

// Tests compare against the platform's own math library.
#![allow(clippy::disallowed_methods)]
use fmi_export::State;
use fmi_export::fmi2::ffi::fmi2Status::*;
use fmi_export::fmi2::testkit::{LogSink, Slave, callbacks, check_all_calls, check_state_machine};
use fmi_export::state::Machine;
use fmu_plant::SpherePlant;
use sphere_math::kinematics::{CompensatedConfig, Config, Hold, advance};

type S = Slave<SpherePlant>;

const OUTPUTS: [&str; 5] = ["x", "y", "psi", "beta", "phi"];

fn outputs(s: &S) -> Vec<f64> {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| S::vr(n)).collect();
    s.get_real(&vrs).unwrap()
}

#[test]
fn model_description_is_generated_from_the_variable_table() {
    fmi_export::fmi2::testkit::check_committed_model_description(
        &fmu_plant::model::INFO,
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/SpherePlant.xml"
        ),
    );
}

#[test]
fn fmi3_model_description_is_generated_from_the_variable_table() {
    fmi_export::fmi2::testkit::check_committed_fmi3_model_description(
        &fmu_plant::model::INFO,
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/fmi3/SpherePlant.xml"
        ),
    );
}

/// Motor speeds that would overflow the configuration make fmi2DoStep fail: the Error state.
fn failed_step() -> S {
    let s = S::new("p");
    s.initialize(0.0);
    assert_eq!(s.set("motor1_speed", f64::MAX), fmi2OK);
    assert_eq!(s.do_step(0.0, 1e10), fmi2Error);
    s
}

#[test]
fn every_function_in_every_state_follows_the_masks() {
    let mut failures = check_state_machine::<SpherePlant>();
    failures.extend(check_all_calls::<SpherePlant>("error", &failed_step));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let s = failed_step();
    assert_eq!(s.machine(), Machine::Live(State::Error));
    assert_eq!(s.reset(), fmi2OK, "reset leaves the Error state");
    assert_eq!(s.initialize(0.0), fmi2OK);
}

#[test]
fn outputs_start_at_the_initial_configuration() {
    let s = S::new("p");
    for (name, v) in [
        ("x0", 1.0),
        ("y0", -2.0),
        ("psi0", 7.0),
        ("beta0", -0.5),
        ("phi0", 3.0),
    ] {
        assert_eq!(s.set(name, v), fmi2OK);
    }
    s.setup(0.0, None);
    s.enter_initialization_mode();
    assert_eq!(
        outputs(&s),
        vec![1.0, -2.0, 7.0, -0.5, 3.0],
        "initial unknowns"
    );
    assert_eq!(s.exit_initialization_mode(), fmi2OK);
    assert_eq!(outputs(&s), vec![1.0, -2.0, 7.0, -0.5, 3.0]);
    assert_eq!(s.get("R"), 0.3);
    assert_eq!(s.get("beta_max"), 1.2);
}

#[test]
fn invalid_parameters_are_refused_naming_the_variable() {
    let s = S::new("p");
    for (name, v, expect) in [
        ("R", 0.0, "R must be > 0"),
        ("R", -1.0, "R must be > 0"),
        ("beta_max", 1.6, "beta_max must lie in (0, pi/2)"),
        ("beta_max", 0.0, "beta_max must lie in (0, pi/2)"),
        ("x0", f64::INFINITY, "must be finite"),
        ("motor1_speed", f64::NAN, "must be finite"),
    ] {
        assert_eq!(s.set(name, v), fmi2Error, "{name}");
        let m = s.last_message();
        assert!(
            m.contains(&format!("`{name}`")) && m.contains(expect),
            "{m}"
        );
    }
    assert_eq!(s.set("beta0", 1.3), fmi2OK);
    s.setup(0.0, None);
    s.enter_initialization_mode();
    assert_eq!(s.exit_initialization_mode(), fmi2Error);
    assert!(
        s.last_message()
            .contains("beta0 = 1.3 lies beyond the stop beta_max = 1.2")
    );
    assert_eq!(s.set("beta0", 1.0), fmi2OK);
    assert_eq!(s.exit_initialization_mode(), fmi2OK);
    assert_eq!(s.set("R", 0.5), fmi2Error, "fixed after initialization");
    assert_eq!(s.get("R"), 0.3);
}

/// The FMU's wiring: stepping it equals stepping the math directly, bit for bit.
#[test]
fn stepping_the_fmu_equals_the_exact_step() {
    let s = S::new("p");
    s.set("psi0", 0.2);
    s.initialize(0.0);
    let mut reference = CompensatedConfig::new(Config::new(0.0, 0.0, 0.2, 0.0, 0.0));
    let h = 0.01;
    let mut highest_beta: f64 = 0.0;
    for k in 0..3000 {
        let t = k as f64 * h;
        let hold = Hold {
            u1: 2.0 * (0.5 * t).sin(),
            u2: 0.3 * (0.2 * t).cos(),
            slip_vx: 0.01,
            slip_vy: -0.02,
        };
        s.set_real(
            &[
                S::vr("motor1_speed"),
                S::vr("motor2_speed"),
                S::vr("slip_vx"),
                S::vr("slip_vy"),
            ],
            &[hold.u1, hold.u2, hold.slip_vx, hold.slip_vy],
        );
        assert_eq!(s.do_step(t, h), fmi2OK);
        advance(&mut reference, &hold, 0.3, 1.2, h);
        assert_eq!(
            outputs(&s),
            reference.value().iter().copied().collect::<Vec<_>>()
        );
        highest_beta = highest_beta.max(s.get("beta"));
    }
    assert_eq!(highest_beta, 1.2, "the cosine drove beta into the stop");
}

fn drive(s: &S, from: usize, n: usize) -> Vec<Vec<f64>> {
    (from..from + n)
        .map(|k| {
            let t = k as f64 * 0.01;
            s.set_real(
                &[S::vr("motor1_speed"), S::vr("motor2_speed")],
                &[1.0 + t.sin(), 0.2 * t.cos()],
            );
            assert_eq!(s.do_step(t, 0.01), fmi2OK);
            outputs(s)
        })
        .collect()
}

#[test]
fn state_save_restore_and_serialize_continue_bit_identically() {
    let s = S::new("p");
    s.initialize(0.0);
    drive(&s, 0, 100);
    let st = s.get_state().unwrap();
    let blob = s.serialize(st).unwrap();
    let ahead = drive(&s, 100, 200);
    s.set_state(st);
    assert_eq!(drive(&s, 100, 200), ahead);
    let other = S::new("q");
    let restored = other.deserialize(&blob).unwrap();
    assert_eq!(other.set_state(restored), fmi2OK);
    assert_eq!(drive(&other, 100, 200), ahead);
    other.free_state(restored);
    s.free_state(st);
    assert_eq!(s.reset(), fmi2OK);
    s.initialize(0.0);
    assert_eq!(
        outputs(&s),
        vec![0.0; 5],
        "reset returns to the start values"
    );
}

#[test]
fn instances_stepped_in_parallel_threads_equal_a_sequential_run() {
    let run = |beta0: f64| {
        let s = S::new("t");
        s.set("beta0", beta0);
        s.initialize(0.0);
        drive(&s, 0, 2000)
    };
    let starts: Vec<f64> = (0..8).map(|i| 0.1 * i as f64).collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = starts
            .iter()
            .map(|&b| scope.spawn(move || run(b)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (&beta0, result) in starts.iter().zip(&parallel) {
        assert_eq!(*result, run(beta0), "beta0 = {beta0}");
    }
    assert_ne!(parallel[0], parallel[1]);
}

/// The exported C symbols themselves, as an importer calls them.
#[test]
fn exported_symbols_work() {
    use fmu_plant::fmi2_exports::*;
    use std::ffi::{CStr, CString};
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
        let sink = Box::new(LogSink::default());
        let cb = callbacks(&sink);
        let guid = CString::new(fmu_plant::model::INFO.guid()).unwrap();
        let c = fmi2Instantiate(
            c"sym".as_ptr(),
            1,
            guid.as_ptr(),
            c"file:///tmp".as_ptr(),
            &cb,
            0,
            1,
        );
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2SetReal(c, [7u32].as_ptr(), 1, [1.0].as_ptr()), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), fmi2OK);
        let mut phi = [0.0];
        assert_eq!(
            fmi2GetReal(c, [15u32].as_ptr(), 1, phi.as_mut_ptr()),
            fmi2OK
        );
        assert_eq!(phi[0], 1.0);
        assert_eq!(
            fmi2GetReal(c, [21u32].as_ptr(), 1, phi.as_mut_ptr()),
            fmi2Error
        );
        assert_eq!(fmi2CancelStep(c), fmi2Error);
        fmi2FreeInstance(c);
        let lines = sink.lines.lock().unwrap();
        assert!(
            lines
                .iter()
                .any(|(_, _, m)| m.contains("unknown Real value reference 21"))
        );
        assert!(
            lines
                .iter()
                .any(|(_, _, m)| m.contains("illegal call in state stepComplete"))
        );
    }
}
