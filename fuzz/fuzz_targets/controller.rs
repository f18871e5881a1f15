#![no_main]
//! Arbitrary FMI call sequences against SphereController's exported C functions.

use fmu_controller::fmi2_exports as exports;
use libfuzzer_sys::fuzz_target;
use sphere_fmu_fuzz::{Api, api};

static API: std::sync::LazyLock<Api> =
    std::sync::LazyLock::new(|| api!(exports, fmu_controller::SphereController));

fuzz_target!(|data: &[u8]| {
    sphere_fmu_fuzz::run(&API, data);
});
