//! SpherePlant through its FMI 3.0 functions: the hostile-call table and the state machine in
//! both interfaces, and the Co-Simulation step equal to the FMI 2.0 one bit for bit.

use fmi_export::Interface;
use fmi_export::fmi2::testkit::Slave;
use fmi_export::fmi3 as x;
use fmi_export::fmi3::ffi::*;
use fmi_export::fmi3::testkit::{Reach, Slave3, check_hostile_calls, check_state_machine};
use fmu_plant::SpherePlant;

#[test]
fn hostile_calls_are_refused_with_reasons_in_every_state_of_both_interfaces() {
    for interface in [Interface::CoSimulation, Interface::ModelExchange] {
        let failures = check_hostile_calls::<SpherePlant>(interface);
        assert!(
            failures.is_empty(),
            "{interface:?}:\n{}",
            failures.join("\n")
        );
    }
}

#[test]
fn every_call_with_a_fixed_state_chart_is_legal_exactly_where_fmi3_says() {
    for interface in [Interface::CoSimulation, Interface::ModelExchange] {
        let failures = check_state_machine::<SpherePlant>(interface);
        assert!(
            failures.is_empty(),
            "{interface:?}:\n{}",
            failures.join("\n")
        );
    }
}

#[test]
fn the_co_simulation_step_is_the_fmi2_step_bit_for_bit() {
    let two = Slave::<SpherePlant>::new("p");
    two.initialize(0.0);
    let three = Slave3::<SpherePlant>::reached(Interface::CoSimulation, Reach::StepMode);
    let inputs = [
        Slave::<SpherePlant>::vr("motor1_speed"),
        Slave::<SpherePlant>::vr("motor2_speed"),
    ];
    let outputs: Vec<u32> = ["x", "y", "psi", "beta", "phi"]
        .iter()
        .map(|n| Slave::<SpherePlant>::vr(n))
        .collect();
    let (mut flags, mut last) = ([0u8; 3], 0.0);
    for k in 0..500 {
        let t = k as f64 * 0.01;
        let u = [1.0 + 0.01 * (k % 37) as f64, 0.3 - 0.002 * (k % 53) as f64];
        two.set_real(&inputs, &u);
        unsafe {
            assert_eq!(
                x::set_float64::<SpherePlant>(three.c, inputs.as_ptr(), 2, u.as_ptr(), 2),
                fmi3OK
            );
            let [a, b, c] = flags.each_mut().map(|f| f as *mut u8);
            assert_eq!(
                x::do_step::<SpherePlant>(three.c, t, 0.01, 0, a, b, c, &mut last),
                fmi3OK
            );
        }
        two.do_step(t, 0.01);
        let mut y3 = [0.0; 5];
        unsafe {
            x::get_float64::<SpherePlant>(three.c, outputs.as_ptr(), 5, y3.as_mut_ptr(), 5);
        }
        assert_eq!(two.get_real(&outputs).unwrap(), y3.to_vec(), "step {k}");
        assert_eq!(last, t + 0.01);
        assert_eq!(flags, [0; 3], "no events, no termination, no early return");
    }
}

#[test]
fn scheduled_execution_and_a_wrong_token_are_refused() {
    let token = std::ffi::CString::new(fmu_plant::model::INFO.guid()).unwrap();
    let request = |token: *const std::ffi::c_char| x::Request {
        function: "fmi3InstantiateScheduledExecution",
        interface: Interface::CoSimulation,
        instance_name: c"p".as_ptr(),
        token,
        resource_path: std::ptr::null(),
        logging_on: fmi3False,
        environment: std::ptr::null_mut(),
        log: None,
    };
    let refusal = Some("this FMU does not offer Scheduled Execution".to_string());
    let c = unsafe { x::instantiate::<SpherePlant>(request(token.as_ptr()), refusal) };
    assert!(c.is_null());
    for wrong in [
        c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
        std::ptr::null(),
    ] {
        assert!(unsafe { x::instantiate::<SpherePlant>(request(wrong), None) }.is_null());
    }
}
