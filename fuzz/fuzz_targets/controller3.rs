#![no_main]
//! Arbitrary FMI 3.0 call sequences against SphereController's exported C functions.

use fmu_controller::fmi3_exports as exports;
use fuzz_harness::{api3, fmi3::Api3};
use libfuzzer_sys::fuzz_target;

static API: std::sync::LazyLock<Api3> =
    std::sync::LazyLock::new(|| api3!(exports, fmu_controller::SphereController));

fuzz_target!(|data: &[u8]| {
    fuzz_harness::fmi3::run(&API, data);
});
