//! Replays the loaders' committed corpus without instrumentation (part of the test command): no
//! input panics, and the corpus reaches every loader with accepted and refused inputs.

use fuzz_harness::loaders::{LoaderReach, run_loaders};

#[test]
fn loader_corpus_replays_cleanly_and_reaches_every_loader() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/loaders");
    let mut reach = LoaderReach::default();
    let mut inputs = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let data = std::fs::read(entry.unwrap().path()).unwrap();
        run_loaders(&data, &mut reach);
        inputs += 1;
    }
    println!("{inputs} inputs: {reach:?}");
    assert!(inputs >= 20, "corpus has only {inputs} inputs");
    assert!(
        reach.descriptions > 0
            && reach.systems > 0
            && reach.archives > 0
            && reach.resolved > 0
            && reach.osp > 0,
        "{reach:?}"
    );
    assert!(reach.errors > 0, "{reach:?}");
}
