//! Replays the committed corpus without instrumentation (stable, part of the test command): the
//! harness's checks hold for every input, and the corpus reaches the deep states.

use fmu_controller::fmi2_exports;

fuzz_harness::corpus_test!(fmi2_exports, fmu_controller::SphereController, "controller");
