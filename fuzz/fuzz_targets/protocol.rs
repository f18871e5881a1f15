#![no_main]
//! The isolation protocol's decoder (requests and replies) on arbitrary bytes.

use fuzz_harness::protocol::{ProtocolReach, run_protocol};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    run_protocol(data, &mut ProtocolReach::default());
});
