//! SphereControllerClocked through its FMI 3.0 functions: its model description, the hostile-call
//! table and the state chart in Model Exchange, the clock's rules (clocked variables only while it
//! ticks, its interval and shift, what it refuses), and its ticks giving the samples of the FMI 2.0
//! controller bit for bit.

use fmi_export::Interface;
use fmi_export::fmi2::testkit::Slave;
use fmi_export::fmi3 as x;
use fmi_export::fmi3::ffi::*;
use fmi_export::fmi3::references::References;
use fmi_export::fmi3::testkit::{
    Reach, Slave3, check_hostile_calls, check_state_machine, instantiation_refused,
};
use fmu_controller_clocked::SphereControllerClocked as C;
use fmu_controller_clocked::variables::{INFO, SAMPLE_PERIOD};
use sphere_controller::SphereController;

const MEASURED: [&str; 4] = ["x", "y", "psi", "beta"];
const OUTPUTS: [&str; 3] = ["motor1_speed", "motor2_speed", "position_error"];

fn vr(name: &str) -> u32 {
    let v = INFO.variable(name).expect("a variable of the table");
    References::of(&INFO).of_variable(v)
}

fn clock() -> u32 {
    References::of(&INFO).clock()
}

fn ok(s: &Slave3<C>, status: fmi3Status, what: &str) {
    assert_eq!(status, fmi3OK, "{what}: {:?}", s.log.messages());
}

fn refused(s: &Slave3<C>, status: fmi3Status, what: &str, reason: &str) {
    assert_eq!(status, fmi3Error, "{what} must be refused");
    let log = s.log.messages();
    assert!(
        log.last().is_some_and(|m| m.contains(reason)),
        "{what}: expected a reason containing {reason:?}, log {log:?}"
    );
}

fn set(s: &Slave3<C>, vrs: &[u32], values: &[f64]) -> fmi3Status {
    let n = vrs.len();
    unsafe { x::set_float64::<C>(s.c, vrs.as_ptr(), n, values.as_ptr(), n) }
}

fn get(s: &Slave3<C>, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
    let mut out = vec![0.0; vrs.len()];
    let n = vrs.len();
    let status = unsafe { x::get_float64::<C>(s.c, vrs.as_ptr(), n, out.as_mut_ptr(), n) };
    (status, out)
}

fn set_clock(s: &Slave3<C>, active: bool) -> fmi3Status {
    unsafe { x::clocks::set_clock::<C>(s.c, [clock()].as_ptr(), 1, [u8::from(active)].as_ptr()) }
}

fn update(s: &Slave3<C>) -> (fmi3Status, [u8; 5]) {
    let mut flags = [9u8; 5];
    let mut next = 0.0;
    let ptrs = flags.each_mut().map(|f| f as *mut u8);
    let status = unsafe { x::update_discrete_states::<C>(s.c, ptrs, &mut next) };
    (status, flags)
}

fn interval(s: &Slave3<C>) -> (fmi3Status, f64, fmi3IntervalQualifier) {
    let (mut t, mut q) = (0.0, -1);
    let status =
        unsafe { x::clocks::get_interval_decimal::<C>(s.c, [clock()].as_ptr(), 1, &mut t, &mut q) };
    (status, t, q)
}

/// One tick at `t` from Continuous-Time Mode (or the initial Event Mode): the outputs sampled.
fn tick(s: &Slave3<C>, t: f64, q: &[f64; 4], first: bool) -> Vec<f64> {
    unsafe {
        if !first {
            ok(s, x::set_time::<C>(s.c, t), "fmi3SetTime");
            ok(s, x::enter_event_mode::<C>(s.c), "fmi3EnterEventMode");
        }
    }
    ok(s, set_clock(s, true), "fmi3SetClock");
    let measured: Vec<u32> = MEASURED.iter().map(|n| vr(n)).collect();
    ok(s, set(s, &measured, q), "setting the measured state");
    let outputs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let (status, u) = get(s, &outputs);
    ok(s, status, "reading the commands");
    let (status, flags) = update(s);
    ok(s, status, "fmi3UpdateDiscreteStates");
    assert_eq!(
        flags, [0; 5],
        "no further iteration, no time event, nothing changed"
    );
    ok(
        s,
        unsafe { x::enter_continuous_time_mode::<C>(s.c) },
        "fmi3EnterContinuousTimeMode",
    );
    u
}

#[test]
fn model_description_is_generated_from_the_variable_table() {
    fmi_export::fmi2::testkit::check_committed_fmi3_model_description(
        &INFO,
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/fmi3/SphereControllerClocked.xml"
        ),
    );
}

#[test]
fn the_table_is_the_controllers_and_the_sample_period() {
    let controller = sphere_controller::variables::VARIABLES;
    assert_eq!(INFO.variables[..controller.len()], controller[..]);
    let period = INFO.variable("sample_period").expect("sample_period");
    assert_eq!(period.value_reference, SAMPLE_PERIOD);
    assert!(INFO.layout().is_ok());
    assert_ne!(INFO.guid(), sphere_controller::variables::INFO.guid());
}

#[test]
fn hostile_calls_are_refused_with_reasons_in_every_state() {
    let failures = check_hostile_calls::<C>(Interface::ModelExchange);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_call_with_a_fixed_state_chart_is_legal_exactly_where_fmi3_says() {
    let failures = check_state_machine::<C>(Interface::ModelExchange);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn co_simulation_is_refused_with_a_reason() {
    assert!(instantiation_refused::<C>(Interface::CoSimulation));
}

#[test]
fn no_continuous_states_and_no_event_indicators() {
    let s = Slave3::<C>::reached(Interface::ModelExchange, Reach::ContinuousTimeMode);
    let mut n = 9;
    let count = x::continuous_state_count::<C>;
    ok(
        &s,
        unsafe { x::get_number::<C>(s.c, "n", &mut n, count) },
        "states",
    );
    assert_eq!(n, 0);
    let mut none: [f64; 0] = [];
    let derivatives =
        unsafe { x::get_continuous_state_derivatives::<C>(s.c, none.as_mut_ptr(), 0) };
    ok(
        &s,
        derivatives,
        "fmi3GetContinuousStateDerivatives with nx = 0",
    );
    let indicators = unsafe { x::get_event_indicators::<C>(s.c, none.as_mut_ptr(), 0) };
    ok(&s, indicators, "fmi3GetEventIndicators with nz = 0");
}

#[test]
fn ticks_give_the_fmi2_controllers_samples_bit_for_bit() {
    type S = Slave<SphereController>;
    let two = S::new("c");
    two.initialize(0.0);
    let three = Slave3::<C>::reached(Interface::ModelExchange, Reach::InitializationMode);
    ok(
        &three,
        unsafe { x::exit_initialization_mode::<C>(three.c) },
        "exit",
    );
    let inputs: Vec<u32> = MEASURED.iter().map(|n| S::vr(n)).collect();
    let outputs: Vec<u32> = OUTPUTS.iter().map(|n| S::vr(n)).collect();
    // The ticks of a periodic clock: t_i = t_(i-1) + interval, as the FMI 2.0 instance's time
    // advances by h from each communication point.
    let mut t = 0.0;
    for k in 0..300 {
        let q = [0.1 * t, -0.05 * t, 0.2 + 0.01 * t, 0.05 * (t - 1.5)];
        two.set_real(&inputs, &q);
        let sampled = two.get_real(&outputs).unwrap();
        two.do_step(t, 0.01);
        assert_eq!(tick(&three, t, &q, k == 0), sampled, "sample {k}");
        t += 0.01;
    }
}

#[test]
fn clocked_variables_are_accessible_only_while_the_clock_ticks() {
    let s = Slave3::<C>::reached(Interface::ModelExchange, Reach::InitializationMode);
    let u = [vr("motor1_speed")];
    // Initialization Mode: the initial values.
    ok(
        &s,
        get(&s, &u).0,
        "reading an output in Initialization Mode",
    );
    ok(&s, unsafe { x::exit_initialization_mode::<C>(s.c) }, "exit");
    refused(
        &s,
        get(&s, &u).0,
        "an output in Event Mode, clock inactive",
        "is clocked by `sample`",
    );
    refused(
        &s,
        set(&s, &[vr("x")], &[1.0]),
        "an input in Event Mode, clock inactive",
        "is clocked by `sample`",
    );
    // Parameters are not clocked; the reads of `time` neither.
    ok(&s, get(&s, &[vr("R")]).0, "a parameter");
    ok(&s, set_clock(&s, true), "fmi3SetClock");
    ok(&s, get(&s, &u).0, "an output while the clock ticks");
    refused(
        &s,
        unsafe { x::enter_continuous_time_mode::<C>(s.c) },
        "leaving Event Mode with the tick open",
        "call fmi3UpdateDiscreteStates first",
    );
    ok(&s, update(&s).0, "fmi3UpdateDiscreteStates");
    let mut active = 9;
    let get_clock = unsafe { x::clocks::get_clock::<C>(s.c, [clock()].as_ptr(), 1, &mut active) };
    ok(&s, get_clock, "fmi3GetClock");
    assert_eq!(active, 0, "the tick is committed: the clock is inactive");
    refused(&s, get(&s, &u).0, "an output after the tick", "is clocked");
    ok(
        &s,
        unsafe { x::enter_continuous_time_mode::<C>(s.c) },
        "fmi3EnterContinuousTimeMode",
    );
    refused(
        &s,
        get(&s, &u).0,
        "an output in Continuous-Time Mode",
        "is clocked",
    );
    refused(
        &s,
        set_clock(&s, true),
        "fmi3SetClock in Continuous-Time Mode",
        "illegal call",
    );
}

#[test]
fn the_interval_is_the_parameter_new_in_initialization_then_unchanged() {
    let s = Slave3::<C>::reached(Interface::ModelExchange, Reach::Instantiated);
    refused(
        &s,
        interval(&s).0,
        "fmi3GetIntervalDecimal before initialization",
        "illegal call",
    );
    refused(
        &s,
        set(&s, &[SAMPLE_PERIOD], &[0.0]),
        "sample_period = 0",
        "sample_period must be > 0",
    );
    ok(
        &s,
        set(&s, &[SAMPLE_PERIOD], &[0.02]),
        "sample_period = 0.02",
    );
    ok(
        &s,
        unsafe { x::enter_initialization_mode::<C>(s.c, 0, 0.0, 0.0, 0, 0.0) },
        "init",
    );
    assert_eq!(interval(&s), (fmi3OK, 0.02, fmi3IntervalChanged));
    let mut shift = 9.0;
    let shift_call =
        unsafe { x::clocks::get_shift_decimal::<C>(s.c, [clock()].as_ptr(), 1, &mut shift) };
    ok(&s, shift_call, "fmi3GetShiftDecimal");
    assert_eq!(shift, 0.0);
    ok(&s, unsafe { x::exit_initialization_mode::<C>(s.c) }, "exit");
    assert_eq!(interval(&s), (fmi3OK, 0.02, fmi3IntervalUnchanged));
    refused(
        &s,
        set(&s, &[SAMPLE_PERIOD], &[0.05]),
        "sample_period after initialization",
        "cannot be set",
    );
    let call = ("fmi3SetIntervalDecimal", x::clocks::SET_INTERVAL);
    let set_interval = unsafe { x::clocks::not_offered::<C>(s.c, call, [clock()].as_ptr(), 1) };
    refused(
        &s,
        set_interval,
        "fmi3SetIntervalDecimal",
        "intervalVariability=\"fixed\"",
    );
    let (mut t, mut q) = (0.0, 0);
    let wrong =
        unsafe { x::clocks::get_interval_decimal::<C>(s.c, [vr("x")].as_ptr(), 1, &mut t, &mut q) };
    refused(&s, wrong, "the interval of a Float64", "not a Clock");
}

#[test]
fn an_fmu_state_taken_during_a_tick_resumes_it() {
    let s = Slave3::<C>::reached(Interface::ModelExchange, Reach::InitializationMode);
    ok(&s, unsafe { x::exit_initialization_mode::<C>(s.c) }, "exit");
    ok(&s, set_clock(&s, true), "fmi3SetClock");
    ok(&s, set(&s, &[vr("x"), vr("y")], &[0.3, -0.2]), "inputs");
    let mut state = std::ptr::null_mut();
    ok(
        &s,
        unsafe { x::get_fmu_state::<C>(s.c, &mut state) },
        "get state",
    );
    let mut size = 0;
    ok(
        &s,
        unsafe { x::serialized_fmu_state_size::<C>(s.c, state, &mut size) },
        "size",
    );
    let mut bytes = vec![0u8; size];
    ok(
        &s,
        unsafe { x::serialize_fmu_state::<C>(s.c, state, bytes.as_mut_ptr(), size) },
        "serialize",
    );
    let outputs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let (_, before) = get(&s, &outputs);
    ok(&s, update(&s).0, "commit");
    let mut restored = std::ptr::null_mut();
    ok(
        &s,
        unsafe { x::deserialize_fmu_state::<C>(s.c, bytes.as_ptr(), size, &mut restored) },
        "deserialize",
    );
    ok(
        &s,
        unsafe { x::set_fmu_state::<C>(s.c, restored) },
        "set state",
    );
    let (status, again) = get(&s, &outputs);
    ok(&s, status, "the tick is open again");
    assert_eq!(again, before);
}
