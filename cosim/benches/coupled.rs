//! One coupled SphereRobot communication step in the master (target/fmu/SphereRobot.ssp, built by
//! build-tools): without recording, and with every output recorded as CSV, once into a file and
//! once with the text discarded (formatting without the disk); and the `circle` loop with the plant
//! through either interface.
use cosim::execution::{Choice, Execution, Observer, Options, Tolerances};
use cosim::observer::CsvObserver;
use cosim::system::model_description::Interface;
use cosim::system::ssp;
use criterion::{Criterion, criterion_group, criterion_main};
use std::path::PathBuf;
use std::time::{Duration, Instant};

const H: f64 = 0.01;

fn coupled(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/SphereRobot.ssp");
    let system = ssp::load(&path).expect("target/fmu/SphereRobot.ssp: run the packager first");
    let dir = tempfile::tempdir().unwrap();
    let mut execution = Execution::new(&system, &Options::default()).unwrap();
    // A very long run: the bench never reaches its stop time.
    execution.initialize(1e9).unwrap();
    let mut k = 0usize;
    let mut group = c.benchmark_group("coupled step h=0.01");
    group.bench_function("no recording", |b| {
        b.iter(|| {
            execution.communication_point(k, H, None, false).unwrap();
            k += 1;
        })
    });
    let columns = execution.columns().to_vec();
    // Each timed batch gets a fresh observer, finished (written, flushed) inside the timing.
    let mut recorded = |iters: u64, observer: &mut CsvObserver| -> Duration {
        let started = Instant::now();
        for _ in 0..iters {
            execution
                .communication_point(k, H, Some(observer), false)
                .unwrap();
            k += 1;
        }
        observer.finish().unwrap();
        started.elapsed()
    };
    group.bench_function("all 18 outputs to a CSV file", |b| {
        b.iter_custom(|iters| {
            let file = dir.path().join("bench.csv");
            let mut csv = CsvObserver::create(&file, &columns).unwrap();
            let elapsed = recorded(iters, &mut csv);
            std::fs::remove_file(file).unwrap();
            elapsed
        })
    });
    group.bench_function("all 18 outputs as CSV text, discarded", |b| {
        b.iter_custom(|iters| {
            let mut csv = CsvObserver::to_writer(std::io::sink(), &columns).unwrap();
            recorded(iters, &mut csv)
        })
    });
    group.finish();
}

/// The `circle` loop with the plant as Model Exchange (integrated by the master at rtol 1e-8)
/// against the plant as Co-Simulation (its exact step), in the same run.
fn plant_interfaces(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/SphereRobot.ssp");
    let system = ssp::load(&path).expect("target/fmu/SphereRobot.ssp: run the packager first");
    let mut group = c.benchmark_group("circle loop step h=0.01");
    for (label, interface) in [
        ("plant as CS", Interface::CoSimulation),
        ("plant as ME, rtol 1e-8", Interface::ModelExchange),
    ] {
        let options = Options {
            interfaces: vec![("plant".to_string(), Choice::Only(interface))],
            tolerances: Tolerances {
                rtol: Some(1e-8),
                atol: None,
            },
            ..Options::default()
        };
        let mut execution = Execution::new(&system, &options).unwrap();
        execution.initialize(1e9).unwrap();
        let mut k = 0usize;
        group.bench_function(label, |b| {
            b.iter(|| {
                execution.communication_point(k, H, None, false).unwrap();
                k += 1;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, coupled, plant_interfaces);
criterion_main!(benches);
