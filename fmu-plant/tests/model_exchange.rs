//! SpherePlant as a Model Exchange FMU, through its FMI functions: the hybrid lean stop, the FMU
//! state holding the mode, the exact Jacobian against finite differences, and refused calls.

use fmi_export::fmi2::ffi::fmi2Status::*;
use fmi_export::fmi2::ffi::{fmi2False, fmi2True};
use fmi_export::fmi2::testkit::Slave;
use fmu_plant::SpherePlant;
use fmu_plant::model::vr;
use sphere_math::hybrid::{self, LeanMode};
use sphere_math::kinematics::{Config, Hold};

type S = Slave<SpherePlant>;
const N: usize = 5;
const STATES: [u32; 5] = [vr::X, vr::Y, vr::PSI, vr::BETA, vr::PHI];
const DERIVATIVES: [u32; 5] = [16, 17, 18, 19, 20];

/// In continuous-time mode after the initial event iteration, leaning from `beta0` at `u2`.
fn running(beta0: f64, u1: f64, u2: f64) -> S {
    let s = S::new_model_exchange("me");
    assert_eq!(s.set("beta0", beta0), fmi2OK);
    assert_eq!(s.set("psi0", 0.4), fmi2OK);
    assert_eq!(s.setup(0.0, None), fmi2OK);
    assert_eq!(s.enter_initialization_mode(), fmi2OK);
    assert_eq!(s.set("motor1_speed", u1), fmi2OK);
    assert_eq!(s.set("motor2_speed", u2), fmi2OK);
    assert_eq!(s.exit_initialization_mode(), fmi2OK);
    let info = s.new_discrete_states().expect("initial event iteration");
    assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
    assert_eq!(info.nextEventTimeDefined, fmi2False);
    assert_eq!(s.enter_continuous_time_mode(), fmi2OK);
    s
}

fn hold(s: &S) -> Hold {
    Hold {
        u1: s.get("motor1_speed"),
        u2: s.get("motor2_speed"),
        slip_vx: s.get("slip_vx"),
        slip_vy: s.get("slip_vy"),
    }
}

#[test]
fn model_exchange_is_declared_beside_co_simulation() {
    let xml = fmi_export::fmi2::xml::model_description(&fmu_plant::model::INFO);
    assert!(xml.contains(r#"<ModelExchange modelIdentifier="SpherePlant""#));
    assert!(xml.contains(r#"<CoSimulation modelIdentifier="SpherePlant""#));
    assert!(xml.contains(r#"numberOfEventIndicators="2""#));
    assert!(xml.contains(r#"<ScalarVariable name="der(beta)" valueReference="19""#));
    assert!(
        xml.contains(r#"derivative="15""#),
        "der(beta) names beta, index 15"
    );
    assert!(xml.contains("<Derivatives>"));
}

#[test]
fn derivatives_follow_the_hybrid_ode_and_read_as_variables_too() {
    let s = running(0.3, 1.5, 0.2);
    assert_eq!(s.nominals(N).unwrap(), vec![1.0; N]);
    let x = s.continuous_states(N).unwrap();
    assert_eq!(x, vec![0.0, 0.0, 0.4, 0.3, 0.0]);
    let p = Config::from_column_slice(&x);
    let expected = hybrid::derivatives(&p, &hold(&s), LeanMode::Free, 0.3);
    assert_eq!(s.derivatives(N).unwrap(), expected.as_slice());
    assert_eq!(s.get_real(&DERIVATIVES).unwrap(), expected.as_slice());
    let z = s.event_indicators(2).unwrap();
    assert_eq!(z, vec![1.2 - 0.3, 0.3 + 1.2]);
    assert_eq!(s.completed_integrator_step(), Ok((false, false)));
    // A new state vector is published as the outputs.
    let moved = [1.0, 2.0, 3.0, 0.5, 4.0];
    assert_eq!(s.set_time(0.7), fmi2OK);
    assert_eq!(s.set_continuous_states(&moved), fmi2OK);
    assert_eq!(s.get_real(&STATES).unwrap(), moved);
}

#[test]
fn the_stop_is_a_mode_entered_and_left_at_events_without_chattering() {
    let s = running(1.0, 1.5, 0.2);
    // The solver stepped just past the stop: the indicator changed sign.
    assert_eq!(
        s.set_continuous_states(&[0.1, 0.2, 0.5, 1.2 + 1e-9, 0.3]),
        fmi2OK
    );
    assert!(s.event_indicators(2).unwrap()[0] < 0.0);
    assert_eq!(s.enter_event_mode(), fmi2OK);
    let info = s.new_discrete_states().unwrap();
    assert_eq!(info.valuesOfContinuousStatesChanged, fmi2True);
    assert_eq!(s.continuous_states(N).unwrap()[3], 1.2, "put on the stop");
    let again = s.new_discrete_states().unwrap();
    assert_eq!(again.valuesOfContinuousStatesChanged, fmi2False, "settled");
    assert_eq!(s.enter_continuous_time_mode(), fmi2OK);
    // Held: the lean does not move and the indicators stay positive while the drive pushes.
    assert_eq!(s.derivatives(N).unwrap()[3], 0.0);
    let z = s.event_indicators(2).unwrap();
    assert!(z[0] > 0.0 && z[1] > 0.0, "{z:?}");

    // The FMU state holds the mode: saved at the stop, restored after leaving it.
    let at_stop = s.get_state().unwrap();
    let bytes = s.serialize(s.get_state().unwrap()).unwrap();
    assert_eq!(s.enter_event_mode(), fmi2OK);
    assert_eq!(s.set("motor2_speed", -0.3), fmi2OK);
    assert!(
        s.event_indicators(2).unwrap()[0] < 0.0,
        "the drive reversed"
    );
    s.new_discrete_states().unwrap();
    assert_eq!(s.enter_continuous_time_mode(), fmi2OK);
    assert_eq!(s.derivatives(N).unwrap()[3], -0.3, "free again");
    assert_eq!(s.set_state(at_stop), fmi2OK);
    assert_eq!(s.set("motor2_speed", 0.2), fmi2OK);
    assert_eq!(s.derivatives(N).unwrap()[3], 0.0, "restored at the stop");
    let restored = S::new_model_exchange("copy");
    let state = restored.deserialize(&bytes).unwrap();
    assert_eq!(restored.set_state(state), fmi2OK);
    assert_eq!(restored.derivatives(N).unwrap()[3], 0.0);
    // A Co-Simulation instance refuses a state taken in Model Exchange's continuous-time mode.
    let cs = S::new("cs");
    assert_eq!(cs.deserialize(&bytes).err(), Some(fmi2Error));
    assert!(
        cs.last_message().contains("other interface"),
        "{}",
        cs.last_message()
    );
}

#[test]
fn the_directional_derivatives_are_the_exact_jacobian() {
    for (beta0, u2) in [(0.3, 0.2), (1.2, 0.4)] {
        let s = running(beta0, 1.3, u2);
        assert_eq!(s.set("slip_vx", 0.05), fmi2OK);
        assert_eq!(
            s.set_continuous_states(&[0.2, -0.1, 0.9, beta0, 2.0]),
            fmi2OK
        );
        let knowns: Vec<u32> = STATES.iter().chain(&vr::INPUTS).copied().collect();
        let base = s.continuous_states(N).unwrap();
        for (j, known) in knowns.iter().enumerate() {
            let mut seed = vec![0.0; knowns.len()];
            seed[j] = 1.0;
            let exact = s
                .directional_derivative(&DERIVATIVES, &knowns, &seed)
                .unwrap();
            let eps = 1e-6;
            let at = |delta: f64| {
                if j < N {
                    let mut x = base.clone();
                    x[j] += delta;
                    assert_eq!(s.set_continuous_states(&x), fmi2OK);
                } else {
                    let v = s.get_real(&[*known]).unwrap()[0];
                    assert_eq!(s.set_real(&[*known], &[v + delta]), fmi2OK);
                }
                let d = s.derivatives(N).unwrap();
                if j < N {
                    assert_eq!(s.set_continuous_states(&base), fmi2OK);
                } else {
                    let v = s.get_real(&[*known]).unwrap()[0];
                    assert_eq!(s.set_real(&[*known], &[v - delta]), fmi2OK);
                }
                d
            };
            let (hi, lo) = (at(eps), at(-eps));
            for r in 0..N {
                let fd = (hi[r] - lo[r]) / (2.0 * eps);
                assert!(
                    (exact[r] - fd).abs() < 1e-7,
                    "beta0 {beta0}: d der{r} / d vr {known}: exact {} fd {fd}",
                    exact[r]
                );
            }
        }
        // Outputs are the states themselves.
        let seed = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let d = s.directional_derivative(&STATES, &knowns, &seed).unwrap();
        assert_eq!(d, vec![0.0, 0.0, 1.0, 0.0, 0.0]);
    }
}

#[test]
fn bad_model_exchange_calls_are_refused_with_a_reason() {
    let s = running(0.3, 1.0, 0.1);
    let check = |status: fmi_export::fmi2::ffi::fmi2Status, needle: &str| {
        assert_eq!(status, fmi2Error);
        assert!(s.last_message().contains(needle), "{}", s.last_message());
    };
    check(
        s.continuous_states(4).unwrap_err(),
        "nx = 4, but this FMU has 5",
    );
    check(
        s.event_indicators(3).unwrap_err(),
        "ni = 3, but this FMU has 2",
    );
    check(
        s.set_continuous_states(&[0.0, f64::NAN, 0.0, 0.0, 0.0]),
        "x[1] (`y`) = NaN is not finite",
    );
    assert_eq!(s.continuous_states(N).unwrap()[1], 0.0, "unchanged");
    check(s.set_time(f64::INFINITY), "not finite");
    check(
        s.do_step(0.0, 0.1),
        "illegal call in state continuousTimeMode",
    );
    check(s.new_discrete_states().unwrap_err(), "illegal call");
    check(
        s.directional_derivative(&DERIVATIVES[..1], &[vr::R], &[1.0])
            .unwrap_err(),
        "known `R`",
    );
    check(
        s.directional_derivative(&[vr::MOTOR1_SPEED], &[vr::X], &[1.0])
            .unwrap_err(),
        "unknown `motor1_speed`",
    );
    check(
        s.directional_derivative(&[99], &[vr::X], &[1.0])
            .unwrap_err(),
        "unknown Real value reference 99",
    );
    // The instance is still usable.
    assert!(s.derivatives(N).is_ok());
    assert_eq!(s.terminate(), fmi2OK);
    assert!(s.continuous_states(N).is_ok());

    let cs = S::new("cs");
    cs.initialize(0.0);
    assert_eq!(cs.set_time(1.0), fmi2Error);
    assert!(
        cs.last_message()
            .contains("fmi2SetTime: illegal call in state stepComplete")
    );
    assert_eq!(cs.derivatives(N).unwrap_err(), fmi2Error);
}

/// The Model Exchange functions in every state an ME instance reaches, against the standard's
/// state table (FMI 2.0 section 3.2.3), written out here independently of the runtime's masks.
#[test]
fn model_exchange_functions_follow_the_state_table() {
    #[derive(Debug, Clone, Copy, PartialEq)]
    enum At {
        Instantiated,
        Initialization,
        Event,
        Continuous,
        Terminated,
    }
    use At::*;
    let reach = |at: At| {
        let s = S::new_model_exchange("table");
        if at == Instantiated {
            return s;
        }
        assert_eq!(s.setup(0.0, None), fmi2OK);
        assert_eq!(s.enter_initialization_mode(), fmi2OK);
        if at == Initialization {
            return s;
        }
        assert_eq!(s.exit_initialization_mode(), fmi2OK);
        s.new_discrete_states().unwrap();
        match at {
            Event => {}
            Continuous => assert_eq!(s.enter_continuous_time_mode(), fmi2OK),
            _ => assert_eq!(s.terminate(), fmi2OK),
        }
        s
    };
    type Call = fn(&S) -> fmi_export::fmi2::ffi::fmi2Status;
    fn status<T>(
        r: Result<T, fmi_export::fmi2::ffi::fmi2Status>,
    ) -> fmi_export::fmi2::ffi::fmi2Status {
        r.map_or_else(|e| e, |_| fmi2OK)
    }
    let calls: [(&str, Call, &[At]); 11] = [
        (
            "fmi2EnterEventMode",
            |s| s.enter_event_mode(),
            &[Event, Continuous],
        ),
        (
            "fmi2NewDiscreteStates",
            |s| status(s.new_discrete_states()),
            &[Event],
        ),
        (
            "fmi2EnterContinuousTimeMode",
            |s| s.enter_continuous_time_mode(),
            &[Event],
        ),
        (
            "fmi2CompletedIntegratorStep",
            |s| status(s.completed_integrator_step()),
            &[Continuous],
        ),
        ("fmi2SetTime", |s| s.set_time(0.0), &[Event, Continuous]),
        (
            "fmi2SetContinuousStates",
            |s| s.set_continuous_states(&[0.0; 5]),
            &[Continuous],
        ),
        (
            "fmi2GetEventIndicators",
            |s| status(s.event_indicators(2)),
            &[Initialization, Event, Continuous, Terminated],
        ),
        (
            "fmi2GetContinuousStates",
            |s| status(s.continuous_states(N)),
            &[Initialization, Event, Continuous, Terminated],
        ),
        (
            "fmi2GetDerivatives",
            |s| status(s.derivatives(N)),
            &[Event, Continuous, Terminated],
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            |s| status(s.nominals(N)),
            &[Instantiated, Event, Continuous, Terminated],
        ),
        ("fmi2DoStep", |s| s.do_step(0.0, 0.1), &[]),
    ];
    let mut wrong = Vec::new();
    for at in [Instantiated, Initialization, Event, Continuous, Terminated] {
        for (name, call, allowed) in &calls {
            let s = reach(at);
            let got = call(&s);
            let expected = if allowed.contains(&at) {
                fmi2OK
            } else {
                fmi2Error
            };
            if got != expected {
                wrong.push(format!("{name} in {at:?}: {got:?}, expected {expected:?}"));
            }
            if expected == fmi2Error && !s.last_message().contains("illegal call") {
                wrong.push(format!("{name} in {at:?}: {}", s.last_message()));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
