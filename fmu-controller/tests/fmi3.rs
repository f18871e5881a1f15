//! SphereController through its FMI 3.0 functions: the hostile-call table and the state machine
//! (Co-Simulation; Model Exchange is refused), and its samples equal to the FMI 2.0 ones.

use fmi_export::Interface;
use fmi_export::fmi2::testkit::Slave;
use fmi_export::fmi3 as x;
use fmi_export::fmi3::ffi::*;
use fmi_export::fmi3::testkit::{
    Reach, Slave3, check_hostile_calls, check_state_machine, instantiation_refused,
};
use fmu_controller::SphereController;

#[test]
fn hostile_calls_are_refused_with_reasons_in_every_state() {
    let failures = check_hostile_calls::<SphereController>(Interface::CoSimulation);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_call_with_a_fixed_state_chart_is_legal_exactly_where_fmi3_says() {
    let failures = check_state_machine::<SphereController>(Interface::CoSimulation);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn model_exchange_is_refused_with_a_reason() {
    assert!(instantiation_refused::<SphereController>(
        Interface::ModelExchange
    ));
}

#[test]
fn samples_equal_the_fmi2_ones_bit_for_bit() {
    type S = Slave<SphereController>;
    let two = S::new("c");
    two.initialize(0.0);
    let three = Slave3::<SphereController>::reached(Interface::CoSimulation, Reach::StepMode);
    let inputs: Vec<u32> = ["x", "y", "psi", "beta"].iter().map(|n| S::vr(n)).collect();
    let outputs: Vec<u32> = ["motor1_speed", "motor2_speed", "position_error"]
        .iter()
        .map(|n| S::vr(n))
        .collect();
    let (mut flags, mut last) = ([0u8; 3], 0.0);
    for k in 0..300 {
        let t = k as f64 * 0.01;
        let q = [0.1 * t, -0.05 * t, 0.2 + 0.01 * t, 0.05 * (t - 1.5)];
        two.set_real(&inputs, &q);
        let mut u3 = [0.0; 3];
        unsafe {
            assert_eq!(
                x::set_float64::<SphereController>(three.c, inputs.as_ptr(), 4, q.as_ptr(), 4),
                fmi3OK
            );
            x::get_float64::<SphereController>(three.c, outputs.as_ptr(), 3, u3.as_mut_ptr(), 3);
        }
        assert_eq!(two.get_real(&outputs).unwrap(), u3.to_vec(), "sample {k}");
        two.do_step(t, 0.01);
        unsafe {
            let [a, b, c] = flags.each_mut().map(|f| f as *mut u8);
            assert_eq!(
                x::do_step::<SphereController>(three.c, t, 0.01, 0, a, b, c, &mut last),
                fmi3OK
            );
        }
    }
}
