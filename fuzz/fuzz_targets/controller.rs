#![no_main]
//! Arbitrary FMI call sequences against SphereController's exported C functions.

use fmu_controller::fmi2_exports as exports;
use fuzz_harness::{Api, api};
use libfuzzer_sys::fuzz_target;

static API: std::sync::LazyLock<Api> =
    std::sync::LazyLock::new(|| api!(exports, fmu_controller::SphereController));

fuzz_target!(|data: &[u8]| {
    fuzz_harness::run(&API, data);
});
