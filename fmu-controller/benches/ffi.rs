//! SphereController through its exported C functions (set the measurement, get the commands, step)
//! against the same sample as pure Rust, in one run.
use criterion::{Criterion, criterion_group, criterion_main};
use fmi_export::fmi2::testkit::{LogSink, callbacks};
use fmu_controller::fmi2_exports::*;
use fmu_controller::variables::vr;
use sphere_math::controller::ControllerState;
use sphere_math::kinematics::{Actuation, Tracked};
use sphere_math::reference::Reference;
use sphere_math::scenario::{SPHERE_RADIUS, circle_trajectory, controller_params, scenario};
use std::ffi::CString;
use std::hint::black_box;

fn sample(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller h=0.01");
    group.bench_function("pure Rust sample+commit", |b| {
        let circle = scenario("circle").expect("the circle scenario");
        let params = controller_params(&circle);
        // As the FMU holds it: the trajectory's constants worked out once.
        let path = Reference::new(circle_trajectory(), SPHERE_RADIUS);
        let mut state = ControllerState::new(Actuation::zeros(), 1);
        let mut k = 0u64;
        b.iter(|| {
            let t = k as f64 * 0.01;
            let s = params.sample(
                &state,
                black_box(&Tracked::new(2.0, 0.1, 3.2, 0.1)),
                &path.at(t),
                t,
            );
            state.commit(&s);
            k += 1;
        });
    });
    group.bench_function(
        "C ABI: set 4 inputs, get 2 outputs, fmi2DoStep",
        |b| unsafe {
            let sink = Box::new(LogSink::default());
            let cb = callbacks(&sink);
            let guid = CString::new(fmu_controller::variables::INFO.guid()).unwrap();
            let comp = fmi2Instantiate(
                c"bench".as_ptr(),
                1,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            );
            fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0);
            fmi2EnterInitializationMode(comp);
            fmi2ExitInitializationMode(comp);
            let inputs = [
                vr::MEASURED,
                vr::MEASURED + 1,
                vr::MEASURED + 2,
                vr::MEASURED + 3,
            ];
            let outputs = [vr::MOTOR1_SPEED, vr::MOTOR2_SPEED];
            let mut u = [0.0; 2];
            let mut k = 0u64;
            b.iter(|| {
                fmi2SetReal(comp, inputs.as_ptr(), 4, [2.0, 0.1, 3.2, 0.1].as_ptr());
                fmi2GetReal(comp, outputs.as_ptr(), 2, u.as_mut_ptr());
                fmi2DoStep(comp, k as f64 * 0.01, 0.01, 1);
                k += 1;
                black_box(u[0])
            });
            fmi2FreeInstance(comp);
        },
    );
    group.finish();
}

criterion_group!(benches, sample);
criterion_main!(benches);
