//! Replays the committed corpus of the clocked controller (Model Exchange, its sample clock)
//! without instrumentation: the harness's checks hold for every input, and it reaches the ticks.

use fmu_controller_clocked::fmi3_exports;

fuzz_harness::corpus_test3!(
    fmi3_exports,
    fmu_controller_clocked::SphereControllerClocked,
    "controller_clocked3"
);
