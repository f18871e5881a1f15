#![no_main]
//! The master's model-description, SSD/SSV/SSM and archive loaders on arbitrary bytes.

use fuzz_harness::loaders::{LoaderReach, run_loaders};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    run_loaders(data, &mut LoaderReach::default());
});
