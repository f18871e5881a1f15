//! Replays the committed FMI 3.0 corpus without instrumentation (stable, part of the test
//! command): the harness's checks hold for every input, and the corpus reaches the deep states.

use fmu_plant::fmi3_exports;

fuzz_harness::corpus_test3!(fmi3_exports, fmu_plant::SpherePlant, "plant3");
