#![no_main]
//! The master's model-description, SSD/SSV/SSM and archive loaders on arbitrary bytes.

use libfuzzer_sys::fuzz_target;
use sphere_fmu_fuzz::loaders::{LoaderReach, run_loaders};

fuzz_target!(|data: &[u8]| {
    run_loaders(data, &mut LoaderReach::default());
});
