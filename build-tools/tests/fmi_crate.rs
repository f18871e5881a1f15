//! The packaged FMI 3.0 FMUs (target/fmu/fmi3) through an importer we did not write: rust-fmi's
//! `fmi` crate 0.8 reads their model descriptions with its strict schema reader, instantiates them
//! for Co-Simulation and steps them; its raw bindings take the FMU state through serialization
//! (its safe API has no FMU state for FMI 3.0 yet).

use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet, binding};
use fmi::traits::FmiImport;
use std::path::PathBuf;

fn fmu(id: &str) -> PathBuf {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../target/fmu/fmi3/{id}.fmu"));
    assert!(
        path.exists(),
        "{} is missing: run cargo run --release -p build-tools -- package first",
        path.display()
    );
    path
}

/// Value references by name, from the crate's reading of the model description.
fn vr(import: &Fmi3Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variables
        .find_by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference()
}

fn step(cs: &mut fmi::fmi3::instance::InstanceCS, t: f64, h: f64) {
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    cs.do_step(
        t,
        h,
        true,
        &mut event,
        &mut terminate,
        &mut early,
        &mut last,
    )
    .expect("fmi3DoStep");
    assert!(!event && !terminate && !early);
    assert_eq!(last, t + h);
}

#[test]
fn the_plant_loads_steps_and_follows_a_constant_turn() {
    let import: Fmi3Import =
        fmi::import::from_path(fmu("SpherePlant")).expect("the fmi crate reads it");
    assert_eq!(import.model_description().fmi_version, "3.0");
    let mut cs = import
        .instantiate_cs("plant", false, true, false, false, &[])
        .expect("instantiate");
    let (u1, u2, beta) = (
        vr(&import, "motor1_speed"),
        vr(&import, "motor2_speed"),
        vr(&import, "beta"),
    );
    let psi = vr(&import, "psi");
    cs.enter_initialization_mode(None, 0.0, None).unwrap();
    cs.set_float64(&[vr(&import, "beta0")], &[0.3]).unwrap();
    cs.exit_initialization_mode().unwrap();
    cs.set_float64(&[u1, u2], &[2.0, 0.0]).unwrap();
    for k in 0..100 {
        step(&mut cs, k as f64 * 0.01, 0.01);
    }
    let mut out = [0.0; 2];
    cs.get_float64(&[beta, psi], &mut out).unwrap();
    // A constant lean turns the heading at u1 sin(beta) (the paper's kinematics).
    assert_eq!(out[0], 0.3);
    assert!((out[1] - 2.0 * 0.3f64.sin() * 1.0).abs() < 1e-12, "{out:?}");
}

#[test]
fn the_controller_loads_and_samples() {
    let import: Fmi3Import =
        fmi::import::from_path(fmu("SphereController")).expect("the fmi crate reads it");
    let mut cs = import
        .instantiate_cs("controller", false, true, false, false, &[])
        .expect("instantiate");
    cs.enter_initialization_mode(None, 0.0, None).unwrap();
    cs.set_int32(&[vr(&import, "trajectory")], &[2]).unwrap();
    cs.exit_initialization_mode().unwrap();
    let motors = [vr(&import, "motor1_speed"), vr(&import, "motor2_speed")];
    let mut u = [0.0; 2];
    for k in 0..10 {
        cs.get_float64(&motors, &mut u).unwrap();
        assert!(u.iter().all(|v| v.is_finite()));
        step(&mut cs, k as f64 * 0.01, 0.01);
    }
    let mut trajectory = [0];
    cs.get_int32(&[vr(&import, "trajectory")], &mut trajectory)
        .unwrap();
    assert_eq!(trajectory, [2]);
}

/// Instantiate with the raw bindings (the crate's safe instance keeps its pointer private).
unsafe fn raw_instance(
    import: &Fmi3Import,
    binding: &binding::Fmi3Binding,
    id: &str,
) -> binding::fmi3Instance {
    let name = std::ffi::CString::new(id).unwrap();
    let token =
        std::ffi::CString::new(import.model_description().instantiation_token.as_str()).unwrap();
    let c = unsafe {
        binding.fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(!c.is_null());
    c
}

#[test]
fn both_serialize_their_state_and_continue_from_it_identically() {
    for id in ["SpherePlant", "SphereController"] {
        let import: Fmi3Import = fmi::import::from_path(fmu(id)).unwrap();
        let b = import.binding(id).expect("the library loads");
        let first_output = import
            .model_description()
            .model_variables
            .iter_abstract()
            .find(|v| v.causality() == fmi::schema::fmi3::Causality::Output)
            .map(|v| v.value_reference())
            .unwrap();
        unsafe {
            let c = raw_instance(&import, &b, id);
            assert_eq!(
                b.fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
                binding::fmi3Status_fmi3OK
            );
            assert_eq!(b.fmi3ExitInitializationMode(c), binding::fmi3Status_fmi3OK);
            let do_step = |t: f64| {
                let (mut e, mut term, mut early, mut last) = (false, false, false, 0.0);
                b.fmi3DoStep(c, t, 0.01, true, &mut e, &mut term, &mut early, &mut last)
            };
            let read = || {
                let mut y = 0.0;
                b.fmi3GetFloat64(c, &first_output, 1, &mut y, 1);
                y
            };
            for k in 0..50 {
                assert_eq!(do_step(k as f64 * 0.01), binding::fmi3Status_fmi3OK);
            }
            let mut state = std::ptr::null_mut();
            assert_eq!(b.fmi3GetFMUState(c, &mut state), binding::fmi3Status_fmi3OK);
            let mut size = 0;
            assert_eq!(
                b.fmi3SerializedFMUStateSize(c, state, &mut size),
                binding::fmi3Status_fmi3OK
            );
            let mut bytes = vec![0u8; size];
            assert_eq!(
                b.fmi3SerializeFMUState(c, state, bytes.as_mut_ptr(), size),
                binding::fmi3Status_fmi3OK
            );
            assert_eq!(
                b.fmi3FreeFMUState(c, &mut state),
                binding::fmi3Status_fmi3OK
            );
            let ahead: Vec<f64> = (50..80)
                .map(|k| {
                    do_step(k as f64 * 0.01);
                    read()
                })
                .collect();
            let mut restored = std::ptr::null_mut();
            assert_eq!(
                b.fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut restored),
                binding::fmi3Status_fmi3OK
            );
            assert_eq!(b.fmi3SetFMUState(c, restored), binding::fmi3Status_fmi3OK);
            assert_eq!(
                b.fmi3FreeFMUState(c, &mut restored),
                binding::fmi3Status_fmi3OK
            );
            let again: Vec<f64> = (50..80)
                .map(|k| {
                    do_step(k as f64 * 0.01);
                    read()
                })
                .collect();
            assert_eq!(again, ahead, "{id}");
            b.fmi3FreeInstance(c);
        }
    }
}
