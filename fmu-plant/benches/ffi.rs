//! SpherePlant through its exported C functions (set the inputs, step, get the outputs) against the
//! same step as pure Rust, in one run: the FFI and runtime cost.
use criterion::{Criterion, criterion_group, criterion_main};
use fmi_export::fmi2::testkit::{LogSink, callbacks};
use fmu_plant::fmi2_exports::*;
use sphere_math::kinematics::{CompensatedConfig, Config, Hold, advance};
use std::ffi::CString;
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("plant h=0.01");
    group.bench_function("pure Rust step", |b| {
        let mut p = CompensatedConfig::new(Config::zeros());
        b.iter(|| {
            advance(
                &mut p,
                black_box(&Hold {
                    u1: 1.1,
                    u2: 0.02,
                    ..Hold::default()
                }),
                0.3,
                1.2,
                0.01,
            )
        });
    });
    group.bench_function(
        "C ABI: set 2 inputs, fmi2DoStep, get 5 outputs",
        |b| unsafe {
            let sink = Box::new(LogSink::default());
            let cb = callbacks(&sink);
            let guid = CString::new(fmu_plant::model::INFO.guid()).unwrap();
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
            let (inputs, outputs) = ([7u32, 8], [11u32, 12, 13, 14, 15]);
            let mut values = [0.0; 5];
            let mut k = 0u64;
            b.iter(|| {
                fmi2SetReal(comp, inputs.as_ptr(), 2, [1.1, 0.02].as_ptr());
                fmi2DoStep(comp, k as f64 * 0.01, 0.01, 1);
                fmi2GetReal(comp, outputs.as_ptr(), 5, values.as_mut_ptr());
                k += 1;
                black_box(values[0])
            });
            fmi2FreeInstance(comp);
        },
    );
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
