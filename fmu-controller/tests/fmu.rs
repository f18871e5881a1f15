//! SphereController through its FMI functions.

// Tests compare against the platform's own math library.
#![allow(clippy::disallowed_methods)]
use fmi_export::State;
use fmi_export::fmi2::ffi::fmi2Status::*;
use fmi_export::fmi2::testkit::{Slave, check_all_calls, check_state_machine};
use fmi_export::state::Machine;
use fmu_controller::SphereController;
use sphere_math::controller::position_error;
use sphere_math::kinematics::{CompensatedConfig, Hold, advance, tracked_pseudo_inverse};
use sphere_math::reference::Trajectory;
use sphere_math::scenario::{Scenario, StartValue, scenario, settings, simulate};

type C = Slave<SphereController>;

const MEASURED: [&str; 4] = ["x", "y", "psi", "beta"];

fn measure(c: &C, q: [f64; 4]) {
    let vrs: Vec<u32> = MEASURED.iter().map(|n| C::vr(n)).collect();
    assert_eq!(c.set_real(&vrs, &q), fmi2OK);
}

fn speeds(c: &C) -> [f64; 2] {
    [c.get("motor1_speed"), c.get("motor2_speed")]
}

#[test]
fn model_description_is_generated_from_the_variable_table() {
    fmi_export::fmi2::testkit::check_committed_model_description(
        &fmu_controller::variables::INFO,
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/SphereController.xml"
        ),
    );
}

#[test]
fn fmi3_model_description_is_generated_from_the_variable_table() {
    fmi_export::fmi2::testkit::check_committed_fmi3_model_description(
        &fmu_controller::variables::INFO,
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/fmi3/SphereController.xml"
        ),
    );
}

/// An external reference rate near f64::MAX makes the control law overflow: fmi2DoStep fails
/// and the instance is in the Error state.
fn failed_step() -> C {
    let c = C::new("c");
    c.set_int("trajectory", 0);
    c.initialize(0.0);
    assert_eq!(c.set("dpsi_ref_in", f64::MAX), fmi2OK);
    measure(&c, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(c.do_step(0.0, 0.01), fmi2Error);
    assert!(
        c.last_message().contains("non-finite"),
        "{}",
        c.last_message()
    );
    c
}

#[test]
fn every_function_in_every_state_follows_the_masks() {
    let mut failures = check_state_machine::<SphereController>();
    failures.extend(check_all_calls::<SphereController>("error", &failed_step));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let c = failed_step();
    assert_eq!(c.machine(), Machine::Live(State::Error));
    assert_eq!(c.reset(), fmi2OK, "reset leaves the Error state");
    assert_eq!(c.initialize(0.0), fmi2OK);
}

#[test]
fn defaults_follow_the_spec() {
    let c = C::new("c");
    c.initialize(0.0);
    let expected = [
        ("R", 0.3),
        ("A", 10.0),
        ("B", 1.0),
        ("D", 1.0),
        ("fx", 1.5),
        ("fy", 1.5),
        ("fpsi", 1.0),
        ("fbeta", 5.0),
        ("motor1_max_speed", 3.0),
        ("motor1_max_accel", 5.0),
        ("motor2_max_speed", 1.0),
        ("motor2_max_accel", 2.0),
        ("motor1_speed0", 0.0),
        ("motor2_speed0", 0.0),
        ("noise_sigma", 0.0),
        ("line_x0", 0.0),
        ("line_y0", 0.0),
        ("line_heading", 0.0),
        ("line_speed", 0.3),
        ("circle_cx", 0.0),
        ("circle_cy", 0.0),
        ("circle_radius", 2.0),
        ("circle_rate", 0.15),
        ("circle_phase", 0.0),
    ];
    for (name, v) in expected {
        assert_eq!(c.get(name), v, "{name}");
    }
    assert_eq!(
        c.get_integer(&[C::vr("noise_seed"), C::vr("trajectory")]),
        Ok(vec![1, 2])
    );
    // Default circle reference at t = 0.
    assert_eq!(c.get("x_ref"), 2.0);
    assert_eq!(c.get("beta_ref"), (0.3f64 / 2.0).atan());
    assert_eq!(
        speeds(&c),
        [0.0, 0.0],
        "at t_0 the outputs equal the initial motor speeds"
    );
}

#[test]
fn invalid_parameters_are_refused_naming_the_variable() {
    let c = C::new("c");
    for (name, v) in [
        ("R", 0.0),
        ("A", -1.0),
        ("B", -0.1),
        ("D", -2.0),
        ("motor1_max_speed", -1.0),
        ("motor2_max_accel", -1.0),
        ("circle_radius", 0.0),
        ("noise_sigma", -0.1),
        ("fx", f64::NAN),
        ("line_speed", f64::INFINITY),
    ] {
        assert_eq!(c.set(name, v), fmi2Error, "{name}");
        assert!(
            c.last_message().contains(&format!("`{name}`")),
            "{}",
            c.last_message()
        );
    }
    assert_eq!(c.set_int("trajectory", 3), fmi2Error);
    assert!(
        c.last_message()
            .contains("`trajectory` = 3 rejected: trajectory = 3 is unknown")
    );
    assert_eq!(c.set("motor2_speed0", 1.5), fmi2OK);
    c.setup(0.0, None);
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), fmi2Error);
    assert!(
        c.last_message()
            .contains("motor2_speed0 = 1.5 exceeds motor2_max_speed = 1")
    );
    c.set("motor2_speed0", 0.5);
    assert_eq!(c.exit_initialization_mode(), fmi2OK);
    assert_eq!(speeds(&c), [0.0, 0.5]);
    assert_eq!(c.set("fx", 2.0), fmi2Error, "fixed after initialization");
}

#[test]
fn unstable_priorities_are_warned_about() {
    let c = C::new("c");
    c.set("fy", 5.0);
    c.set("fbeta", 5.0);
    assert_eq!(c.initialize(0.0), fmi2OK);
    let log = c.log();
    assert!(
        log.iter().any(|(s, cat, m)| *s == fmi2Warning
            && cat == "logStatusWarning"
            && m.contains("fbeta = 5 <= fy = 5")),
        "{log:?}"
    );
    let quiet = C::new("q");
    quiet.initialize(0.0);
    assert!(!quiet.log().iter().any(|(s, _, _)| *s == fmi2Warning));
}

#[test]
fn outputs_follow_inputs_hold_after_a_step_and_reads_do_not_advance() {
    let c = C::new("c");
    c.set("motor1_max_accel", 1000.0);
    c.set("motor2_max_accel", 1000.0);
    c.initialize(0.0);
    measure(&c, [2.5, 0.0, 3.4, 0.0]);
    assert_eq!(speeds(&c), [0.0, 0.0]);
    assert_eq!(c.do_step(0.0, 0.01), fmi2OK);
    measure(&c, [2.5, 0.01, 3.4, 0.0]);
    let first = speeds(&c);
    assert_ne!(first, [0.0, 0.0]);
    for _ in 0..5 {
        assert_eq!(speeds(&c), first, "repeated reads return the same sample");
    }
    measure(&c, [2.4, 0.01, 3.4, 0.0]);
    let changed = speeds(&c);
    assert_ne!(
        changed, first,
        "a new measurement at the same instant replaces the sample"
    );
    assert_eq!(c.do_step(0.01, 0.01), fmi2OK);
    assert_eq!(speeds(&c), changed, "outputs hold until new inputs arrive");
    // A step with no new inputs commits the sample computed from the inputs currently set.
    assert_eq!(c.do_step(0.02, 0.01), fmi2OK);
    let held = speeds(&c);
    assert_ne!(held, changed);
}

/// The scenario's controller start values, from the same table the SSP and the master use.
fn configure(c: &C, s: &Scenario) {
    for (instance, name, value) in settings(s) {
        let status = match (instance, value) {
            ("controller", StartValue::Real(v)) => c.set(name, v),
            ("controller", StartValue::Integer(v)) => c.set_int(name, v),
            _ => fmi2OK,
        };
        assert_eq!(status, fmi2OK, "{name}");
    }
}

/// Controller FMU + exact plant step in the paper's order; must equal the pure-math loop.
fn closed_loop(
    _s: &Scenario,
    c: &C,
    from: usize,
    to: usize,
    plant: &mut CompensatedConfig,
) -> Vec<[f64; 3]> {
    let h = 0.01;
    let mut out = Vec::new();
    for k in from..to {
        let t = k as f64 * h;
        let p = plant.value();
        measure(c, [p[0], p[1], p[2], p[3]]);
        let u = speeds(c);
        out.push([c.get("position_error"), u[0], u[1]]);
        assert_eq!(c.do_step(t, h), fmi2OK);
        advance(
            plant,
            &Hold {
                u1: u[0],
                u2: u[1],
                ..Hold::default()
            },
            0.3,
            1.2,
            h,
        );
    }
    out
}

#[test]
fn closed_loop_through_the_fmu_equals_the_math_bit_for_bit() {
    for name in ["line", "circle-noise"] {
        let s = scenario(name).unwrap();
        let c = C::new(name);
        configure(&c, &s);
        assert_eq!(c.initialize(0.0), fmi2OK);
        let mut plant = CompensatedConfig::new(s.initial);
        let n = (s.stop / 0.01) as usize;
        let fmu = closed_loop(&s, &c, 0, n, &mut plant);
        let math = simulate(&s, 0.01);
        for (k, (a, b)) in fmu.iter().zip(&math).enumerate() {
            let expected = [position_error(&b.error), b.motor_speed[0], b.motor_speed[1]];
            assert_eq!(*a, expected, "{name} at step {k}");
        }
        let steady = fmu[n / 2..].iter().map(|r| r[0]).fold(0.0, f64::max);
        if name == "line" {
            assert!(steady < 0.035, "line steady max position error {steady}");
        }
    }
}

#[test]
fn noise_is_part_of_the_state_and_reset_restarts_it() {
    let s = scenario("circle-noise").unwrap();
    let c = C::new("c");
    configure(&c, &s);
    c.initialize(0.0);
    let mut plant = CompensatedConfig::new(s.initial);
    closed_loop(&s, &c, 0, 500, &mut plant);
    let state = c.get_state().unwrap();
    let blob = c.serialize(state).unwrap();
    let saved_plant = plant;
    let ahead = closed_loop(&s, &c, 500, 1000, &mut plant);
    c.set_state(state);
    let mut p2 = saved_plant;
    assert_eq!(
        closed_loop(&s, &c, 500, 1000, &mut p2),
        ahead,
        "get/set state reproduces the noise"
    );
    let other = C::new("other");
    let restored = other.deserialize(&blob).unwrap();
    other.set_state(restored);
    let mut p3 = saved_plant;
    assert_eq!(
        closed_loop(&s, &other, 500, 1000, &mut p3),
        ahead,
        "the serialized state too"
    );
    other.free_state(restored);
    c.free_state(state);
    // Same seed, same run, after a reset.
    let run = |c: &C| {
        configure(c, &s);
        c.initialize(0.0);
        let mut p = CompensatedConfig::new(s.initial);
        closed_loop(&s, c, 0, 300, &mut p)
    };
    assert_eq!(c.reset(), fmi2OK);
    let first = run(&c);
    assert_eq!(c.reset(), fmi2OK);
    assert_eq!(run(&c), first);
    c.reset();
    configure(&c, &s);
    c.set_int("noise_seed", 2);
    c.initialize(0.0);
    let mut p = CompensatedConfig::new(s.initial);
    assert_ne!(
        closed_loop(&s, &c, 0, 300, &mut p),
        first,
        "another seed, other noise"
    );
}

#[test]
fn external_reference_with_zero_error_commands_the_feed_forward() {
    let c = C::new("c");
    c.set_int("trajectory", 0);
    c.set("motor1_max_accel", 1e6);
    c.set("motor1_max_speed", 100.0);
    c.set("motor2_max_accel", 1e6);
    c.initialize(0.0);
    let path = Trajectory::Circle {
        cx: 0.0,
        cy: 0.0,
        radius: 2.0,
        rate: 0.15,
        phase: 0.0,
    };
    let names = [
        "x_ref_in",
        "y_ref_in",
        "psi_ref_in",
        "beta_ref_in",
        "dx_ref_in",
        "dy_ref_in",
        "dpsi_ref_in",
        "dbeta_ref_in",
    ];
    for k in 0..10 {
        let t = k as f64 * 0.1;
        let d = path.at(t, 0.3);
        let vrs: Vec<u32> = names.iter().map(|n| C::vr(n)).collect();
        let vals: Vec<f64> = d.q.iter().chain(d.q_dot.iter()).copied().collect();
        c.set_real(&vrs, &vals);
        measure(&c, [d.q[0], d.q[1], d.q[2], d.q[3]]);
        let cmd = [c.get("motor1_speed_cmd"), c.get("motor2_speed_cmd")];
        let ff = path.feed_forward(0.3);
        assert!(
            (cmd[0] - ff[0]).abs() < 1e-12 && cmd[1].abs() < 1e-12,
            "{cmd:?} vs {ff}"
        );
        assert_eq!(c.get("x_ref"), d.q[0]);
        assert_eq!(c.get("position_error"), 0.0);
        c.do_step(t, 0.1);
    }
}

#[test]
fn variable_steps_use_the_elapsed_time() {
    let c = C::new("c");
    c.initialize(0.0);
    measure(&c, [0.0, 0.0, 0.0, 0.0]);
    c.do_step(0.0, 0.05);
    measure(&c, [0.0, 0.0, 0.0, 0.0]);
    // Rate limit over the actual 0.05 s: |w1| <= 5 * 0.05.
    let w = speeds(&c);
    assert!(
        (w[0].abs() - 0.25).abs() < 1e-15 || w[0].abs() < 0.25,
        "{w:?}"
    );
    c.do_step(0.05, 0.3);
    measure(&c, [0.0, 0.0, 0.0, 0.0]);
    let w2 = speeds(&c);
    assert!(
        (w2[0] - w[0]).abs() <= 5.0 * 0.3 + 1e-12 && (w2[0] - w[0]).abs() > 5.0 * 0.05,
        "{w:?} {w2:?}"
    );
    // The pseudo-inverse used is G^+ at the measured state.
    let g = tracked_pseudo_inverse(0.0, 0.0, 0.3);
    assert!(g[(0, 0)] == 0.0);
}

#[test]
fn instances_stepped_in_parallel_threads_equal_a_sequential_run() {
    // Each thread runs its own scenario with noise (the generator is per instance), all at once.
    let names = [
        "line",
        "circle",
        "line-noise",
        "circle-noise",
        "line",
        "circle",
        "line-noise",
        "circle-noise",
    ];
    let run = |name: &str| {
        let s = scenario(name).unwrap();
        let c = C::new(name);
        configure(&c, &s);
        assert_eq!(c.initialize(0.0), fmi2OK);
        let mut plant = CompensatedConfig::new(s.initial);
        closed_loop(&s, &c, 0, 3000, &mut plant)
    };
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = names.iter().map(|n| scope.spawn(move || run(n))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (name, result) in names.iter().zip(&parallel) {
        assert_eq!(*result, run(name), "{name}");
    }
    assert_ne!(parallel[0], parallel[2], "noise changes the run");
}

#[test]
fn model_exchange_is_refused_the_controller_being_sampled() {
    use fmi_export::fmi2::ffi::fmi2ModelExchange;
    use std::ffi::CString;
    let guid = CString::new(<SphereController as fmi_export::Model>::info().guid()).unwrap();
    let name = CString::new("c").unwrap();
    let log = C::instantiate(Some(&name), fmi2ModelExchange, Some(&guid), None)
        .err()
        .expect("the controller is Co-Simulation only");
    assert!(
        log.iter()
            .any(|m| m.contains("Co-Simulation FMU only: it is a sampled system")),
        "{log:?}"
    );
    let log = C::instantiate(Some(&name), 7, Some(&guid), None)
        .err()
        .unwrap();
    assert!(log.iter().any(|m| m.contains("fmuType 7")), "{log:?}");
    let xml =
        fmi_export::fmi2::xml::model_description(<SphereController as fmi_export::Model>::info());
    assert!(!xml.contains("<ModelExchange") && !xml.contains("<Derivatives>"));
    // The Model Exchange functions are exported and refuse a Co-Simulation instance.
    let c = C::new("cs");
    assert_eq!(c.initialize(0.0), fmi2OK);
    assert_eq!(c.enter_event_mode(), fmi2Error);
    assert!(
        c.last_message()
            .contains("fmi2EnterEventMode: illegal call in state stepComplete")
    );
    assert_eq!(c.do_step(0.0, 0.01), fmi2OK, "still usable");
}
