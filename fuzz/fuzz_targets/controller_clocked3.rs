#![no_main]
//! Arbitrary FMI 3.0 call sequences against SphereControllerClocked's exported C functions: Model
//! Exchange with its sample clock.

use fmu_controller_clocked::fmi3_exports as exports;
use libfuzzer_sys::fuzz_target;
use sphere_fmu_fuzz::{api3, fmi3::Api3};

static API: std::sync::LazyLock<Api3> =
    std::sync::LazyLock::new(|| api3!(exports, fmu_controller_clocked::SphereControllerClocked));

fuzz_target!(|data: &[u8]| {
    sphere_fmu_fuzz::fmi3::run(&API, data);
});
