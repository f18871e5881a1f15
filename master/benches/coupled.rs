//! One coupled SphereRobot communication step in the master (target/fmu/SphereRobot.ssp, built by
//! build-tools), without recording and with every output recorded to CSV.
use criterion::{Criterion, criterion_group, criterion_main};
use master::execution::{Execution, Observer, Options};
use master::observer::CsvObserver;
use master::system::ssp;
use std::path::PathBuf;

fn coupled(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/SphereRobot.ssp");
    let system = ssp::load(&path).expect("target/fmu/SphereRobot.ssp: run the packager first");
    let h = 0.01;
    let mut group = c.benchmark_group("coupled step h=0.01");
    for record in [false, true] {
        let mut execution = Execution::new(&system, &Options::default()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut csv =
            CsvObserver::create(&dir.path().join("bench.csv"), execution.columns()).unwrap();
        // A very long run: the bench never reaches its stop time.
        execution.initialize(1e9).unwrap();
        let mut k = 0usize;
        let name = if record {
            "all 18 outputs to CSV"
        } else {
            "no recording"
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                let observer: Option<&mut dyn Observer> =
                    if record { Some(&mut csv) } else { None };
                execution
                    .communication_point(k, h, observer, false)
                    .unwrap();
                k += 1;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, coupled);
criterion_main!(benches);
