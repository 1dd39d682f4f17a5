//! Fuzz target: arbitrary bytes decoded into a QP
//! (`walkmimic_core::qp::decode`), solved cold and warm; any panic, hang,
//! out-of-bounds access or broken invariant is a finding.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Err(e) = walkmimic_core::qp::decode::fuzz_case(data) {
        panic!("invariant broken: {e}");
    }
});
