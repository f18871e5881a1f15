//! Replays the committed corpus without instrumentation (stable, part of the test command): the
//! harness's checks hold for every input, and the corpus reaches the deep states.

use sphere_fmu_fuzz::{api, replay};

#[test]
fn corpus_replays_cleanly_and_reaches_deep_states() {
    let api = api!(exports, fmu_plant::SpherePlant);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/plant");
    let (reached, inputs) = replay(&api, &dir);
    println!("{inputs} inputs: {reached:?}");
    assert!(inputs >= 100, "corpus has only {inputs} inputs");
    assert!(reached.instances > 0 && reached.steps > 0, "{reached:?}");
    assert!(
        reached.restores > 0 && reached.deserialized > 0,
        "{reached:?}"
    );
    assert!(reached.refused_blobs > 0, "{reached:?}");
}

use fmu_plant::fmi2_exports as exports;
