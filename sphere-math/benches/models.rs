//! The two models' math alone: one plant step and one controller sample + commit.
use criterion::{Criterion, criterion_group, criterion_main};
use sphere_math::controller::ControllerState;
use sphere_math::kinematics::{Actuation, CompensatedConfig, Config, Hold, Tracked, advance};
use sphere_math::reference::Reference;
use sphere_math::scenario::{SPHERE_RADIUS, circle_trajectory, controller_params, scenario};
use std::hint::black_box;

fn plant(c: &mut Criterion) {
    for h in [0.001, 0.01, 0.1] {
        c.bench_function(&format!("plant step h={h}"), |b| {
            let mut p = CompensatedConfig::new(Config::new(2.5, 0.0, 3.44, 0.1, 0.0));
            let hold = Hold {
                u1: 1.1,
                u2: 0.02,
                ..Hold::default()
            };
            b.iter(|| advance(black_box(&mut p), black_box(&hold), SPHERE_RADIUS, 1.2, h));
        });
    }
}

fn controller(c: &mut Criterion) {
    let circle = scenario("circle").expect("the circle scenario");
    let params = controller_params(&circle);
    let path = Reference::new(circle_trajectory(), SPHERE_RADIUS);
    c.bench_function("controller sample+commit", |b| {
        let mut state = ControllerState::new(Actuation::zeros(), 1);
        let mut t = 0.0;
        b.iter(|| {
            t += 0.01;
            let d = path.at(t);
            let s = params.sample(&state, black_box(&Tracked::new(2.0, 0.1, 3.2, 0.1)), &d, t);
            state.commit(&s);
        });
    });
}

criterion_group!(benches, plant, controller);
criterion_main!(benches);
