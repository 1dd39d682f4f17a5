//! Fuzz target: `walkmimic_core::mvn::parse` on arbitrary bytes must never
//! panic; whatever parses re-encodes to bytes that parse to the same value,
//! and type-02 poses go through the human conversion without panicking.
#![no_main]
use libfuzzer_sys::fuzz_target;
use walkmimic_core::human::mvn::{MvnParts, from_mvn};
use walkmimic_core::mvn::{MAX_DATAGRAM_LEN, Payload, encode, parse};

fuzz_target!(|data: &[u8]| {
    let Ok(d) = parse(data) else { return };
    let mut buf = vec![0u8; MAX_DATAGRAM_LEN];
    let n = encode(&d, &mut buf).expect("a parsed datagram encodes");
    let again = parse(&buf[..n]).expect("an encoded datagram parses");
    assert_eq!(again.payload, d.payload);
    if let Payload::PoseQuaternion(poses) = &d.payload {
        let parts = MvnParts {
            time: d.header.time_code_ms as f64 / 1000.0,
            poses,
            joints: None,
            linear: None,
            com: None,
        };
        let _ = from_mvn(&parts, None);
    }
});
