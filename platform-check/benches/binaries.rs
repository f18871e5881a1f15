//! The packaged binaries through their C ABI, several builds in one run: each entry of
//! `PLATFORM_CHECK_BENCH` (`label=PLANT_DIR|CONTROLLER_DIR;...`, unpacked FMU folders) is loaded
//! and timed on the same two steps as the in-process benches of fmu-plant and fmu-controller.
//! `scripts/bench_binaries.sh` builds the baseline and the variants and calls this.
use criterion::{Criterion, criterion_group, criterion_main};
use platform_check::library::{Fmu, OK};
use std::hint::black_box;

fn variants() -> Vec<(String, Fmu, Fmu)> {
    let spec = std::env::var("PLATFORM_CHECK_BENCH").unwrap_or_default();
    spec.split(';')
        .filter(|s| !s.is_empty())
        .map(|entry| {
            let (label, dirs) = entry.split_once('=').expect("label=PLANT|CONTROLLER");
            let (plant, controller) = dirs.split_once('|').expect("PLANT|CONTROLLER");
            let load = |d: &str| Fmu::load(d.as_ref()).unwrap_or_else(|e| panic!("{d}: {e}"));
            (label.to_string(), load(plant), load(controller))
        })
        .collect()
}

fn steps(c: &mut Criterion) {
    let variants = variants();
    assert!(
        !variants.is_empty(),
        "set PLATFORM_CHECK_BENCH (see scripts/bench_binaries.sh)"
    );
    let mut group = c.benchmark_group("binaries h=0.01");
    for (label, plant, controller) in &variants {
        group.bench_function(format!("{label}: plant set 2, fmi2DoStep, get 5"), |b| {
            let p = plant.instantiate("bench").expect("plant");
            assert!(p.setup(0.0, None) == OK && p.enter_init() == OK && p.exit_init() == OK);
            let inputs = [plant.vr("motor1_speed"), plant.vr("motor2_speed")];
            let outputs: Vec<u32> = ["x", "y", "psi", "beta", "phi"]
                .iter()
                .map(|n| plant.vr(n))
                .collect();
            let (mut k, mut values) = (0u64, [0.0; 5]);
            b.iter(|| {
                p.set_reals(&inputs, &[1.1, 0.02]);
                p.do_step(k as f64 * 0.01, 0.01);
                p.get_reals_into(&outputs, &mut values);
                k += 1;
                black_box(values[0])
            });
        });
        group.bench_function(
            format!("{label}: controller set 4, fmi2DoStep, get 2"),
            |b| {
                let s = controller.instantiate("bench").expect("controller");
                assert!(s.setup(0.0, None) == OK && s.enter_init() == OK && s.exit_init() == OK);
                let inputs: Vec<u32> = ["x", "y", "psi", "beta"]
                    .iter()
                    .map(|n| controller.vr(n))
                    .collect();
                let outputs = [controller.vr("motor1_speed"), controller.vr("motor2_speed")];
                let (mut k, mut values) = (0u64, [0.0; 2]);
                b.iter(|| {
                    let t = k as f64 * 0.01;
                    s.set_reals(&inputs, &[0.01 * t, 0.2, 0.1, 0.02]);
                    s.do_step(t, 0.01);
                    s.get_reals_into(&outputs, &mut values);
                    k += 1;
                    black_box(values[0])
                });
            },
        );
    }
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
