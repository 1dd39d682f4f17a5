//! `walkmimic_core::mvn`: encode -> parse round trips for every message
//! type (proptest), one hand-made byte string per error kind, and the
//! committed fuzz corpus replayed through the parser.
use proptest::prelude::*;
use walkmimic_core::mvn::*;

fn finite() -> impl Strategy<Value = f32> {
    -1.0e6f32..1.0e6f32
}
fn v3() -> impl Strategy<Value = [f32; 3]> {
    [finite(), finite(), finite()]
}
fn v4() -> impl Strategy<Value = [f32; 4]> {
    [finite(), finite(), finite(), finite()]
}
fn seg_id() -> impl Strategy<Value = i32> {
    1..=MAX_SEGMENT_ID
}
fn name() -> impl Strategy<Value = heapless::String<MAX_NAME_LEN>> {
    "[a-zA-Z0-9_ ]{0,32}".prop_map(|s| {
        let mut h = heapless::String::new();
        h.push_str(&s).unwrap();
        h
    })
}
fn hvec<T: std::fmt::Debug, const N: usize>(
    s: impl Strategy<Value = T>,
    max: usize,
) -> impl Strategy<Value = heapless::Vec<T, N>> {
    proptest::collection::vec(s, 0..=max)
        .prop_map(|v| v.into_iter().collect::<heapless::Vec<T, N>>())
}

fn payload() -> impl Strategy<Value = Payload> {
    prop_oneof![
        hvec(
            (seg_id(), v3(), v3()).prop_map(|(segment_id, position, euler_deg)| EulerItem {
                segment_id,
                position,
                euler_deg
            }),
            MAX_SEGMENT_ITEMS
        )
        .prop_map(Payload::PoseEuler),
        hvec(
            (seg_id(), v3(), v4()).prop_map(|(segment_id, position, quaternion_wxyz)| PoseItem {
                segment_id,
                position,
                quaternion_wxyz
            }),
            MAX_SEGMENT_ITEMS
        )
        .prop_map(Payload::PoseQuaternion),
        hvec(
            (seg_id(), 0..256i32, v3()).prop_map(|(s, i, position)| PointItem {
                point_id: s * 256 + i,
                position
            }),
            MAX_POINTS
        )
        .prop_map(Payload::PointPositions),
        hvec(
            (seg_id(), v3(), v4()).prop_map(|(segment_id, position, quaternion_wxyz)| PoseItem {
                segment_id,
                position,
                quaternion_wxyz
            }),
            MAX_SEGMENT_ITEMS
        )
        .prop_map(Payload::PoseUnity),
        "[a-z]{1,8}:[ -~]{0,40}(\n[a-z]{1,8}:[ -~]{0,40}){0,5}".prop_map(|s| {
            let mut text = heapless::String::new();
            text.push_str(&s).unwrap();
            Payload::MetaData(MetaData { text })
        }),
        (
            hvec(
                (name(), v3()).prop_map(|(name, position)| ScaleSegment { name, position }),
                30
            ),
            hvec(
                (any::<u16>(), any::<u16>(), name(), any::<u32>(), v3()).prop_map(
                    |(segment_id, point_id, name, flags, position)| ScalePoint {
                        segment_id,
                        point_id,
                        name,
                        flags,
                        position
                    }
                ),
                40
            )
        )
            .prop_map(|(segments, points)| Payload::ScaleInfo(ScaleInfo { segments, points })),
        hvec(
            (0..=MAX_SEGMENT_ID, 0..256i32, seg_id(), 0..256i32, v3()).prop_map(
                |(ps, pi, cs, ci, angles_deg)| JointAngleItem {
                    parent_point: ps * 256 + pi,
                    child_point: cs * 256 + ci,
                    angles_deg
                }
            ),
            MAX_JOINTS
        )
        .prop_map(Payload::JointAngles),
        hvec(
            (seg_id(), v3(), v3(), v3()).prop_map(
                |(segment_id, position, velocity, acceleration)| LinearItem {
                    segment_id,
                    position,
                    velocity,
                    acceleration
                }
            ),
            MAX_SEGMENT_ITEMS
        )
        .prop_map(Payload::LinearKinematics),
        hvec(
            (seg_id(), v4(), v3(), v3()).prop_map(
                |(segment_id, quaternion_wxyz, angular_velocity, angular_acceleration)| {
                    AngularItem {
                        segment_id,
                        quaternion_wxyz,
                        angular_velocity,
                        angular_acceleration,
                    }
                }
            ),
            MAX_SEGMENT_ITEMS
        )
        .prop_map(Payload::AngularKinematics),
        (v3(), proptest::option::of((v3(), v3()))).prop_map(|(position, velocity_acceleration)| {
            Payload::CenterOfMass(CenterOfMass {
                position,
                velocity_acceleration,
            })
        }),
        (0u8..24, 0u8..60, 0u8..60, 0u16..1000).prop_map(|(hours, minutes, seconds, millis)| {
            Payload::TimeCode(TimeOfDay {
                hours,
                minutes,
                seconds,
                millis,
            })
        }),
    ]
}

fn datagram() -> impl Strategy<Value = Datagram> {
    (
        payload(),
        any::<u32>(),
        any::<u8>(),
        any::<u32>(),
        any::<u8>(),
        any::<[u8; 2]>(),
    )
        .prop_map(
            |(payload, sample_counter, datagram_counter, time_code_ms, character_id, reserved)| {
                let t = payload.message_type();
                // The pose types' segment counts must add up to the item count.
                let (body, props) = match &payload {
                    Payload::PoseEuler(_)
                    | Payload::PoseQuaternion(_)
                    | Payload::PoseUnity(_)
                    | Payload::LinearKinematics(_)
                    | Payload::AngularKinematics(_) => (0u8, 0u8),
                    _ => (23, 2),
                };
                Datagram {
                    header: Header {
                        message_type: t,
                        sample_counter,
                        datagram_counter,
                        item_count: 0,
                        time_code_ms,
                        character_id,
                        body_segment_count: body,
                        prop_count: props,
                        finger_segment_count: 0,
                        reserved,
                        payload_size: 0,
                    },
                    payload,
                }
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn encode_then_parse_gives_the_same_values(dg in datagram()) {
        let mut buf = vec![0u8; MAX_DATAGRAM_LEN];
        let n = encode(&dg, &mut buf).unwrap();
        prop_assert_eq!(n, HEADER_LEN + encoded_len(&dg.payload));
        let back = parse(&buf[..n]).unwrap();
        let mut want = dg.clone();
        want.header.item_count = dg.payload.item_count() as u8;
        want.header.payload_size = encoded_len(&dg.payload) as u16;
        prop_assert_eq!(back, want);
    }

    #[test]
    fn pose_items_with_matching_segment_counts_round_trip(
        items in proptest::collection::vec((seg_id(), v3(), v4()), 1..=67usize),
        props in 0u8..=4,
    ) {
        let n = items.len();
        let props = props.min(n as u8);
        let poses: heapless::Vec<PoseItem, MAX_SEGMENT_ITEMS> = items
            .into_iter()
            .map(|(segment_id, position, quaternion_wxyz)| PoseItem { segment_id, position, quaternion_wxyz })
            .collect();
        let mut header = Header::single(MessageType::PoseQuaternion, 7, 9);
        header.body_segment_count = n as u8 - props;
        header.prop_count = props;
        let dg = Datagram { header, payload: Payload::PoseQuaternion(poses) };
        let mut buf = [0u8; 4096];
        let len = encode(&dg, &mut buf).unwrap();
        let back = parse(&buf[..len]).unwrap();
        prop_assert_eq!(back.payload, dg.payload);
    }

    #[test]
    fn parse_never_panics_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse(&bytes);
    }
}

fn header_bytes(ty: &[u8; 2], items: u8, payload_size: u16, body: u8) -> Vec<u8> {
    let mut b = b"MXTP".to_vec();
    b.extend_from_slice(ty);
    b.extend_from_slice(&42u32.to_be_bytes());
    b.push(0x80);
    b.push(items);
    b.extend_from_slice(&1234u32.to_be_bytes());
    b.extend_from_slice(&[0, body, 0, 0, 0, 0]);
    b.extend_from_slice(&payload_size.to_be_bytes());
    assert_eq!(b.len(), HEADER_LEN);
    b
}

fn pose_item(id: i32, q: [f32; 4]) -> Vec<u8> {
    let mut b = id.to_be_bytes().to_vec();
    for v in [0.1f32, 0.2, 0.9].into_iter().chain(q) {
        b.extend_from_slice(&v.to_be_bytes());
    }
    b
}

#[test]
fn every_error_kind_from_hand_made_bytes() {
    use MvnError::*;
    let q = [1.0, 0.0, 0.0, 0.0];
    // Truncated header.
    assert_eq!(parse(b"MXTP02\0\0"), Err(TruncatedHeader { len: 8 }));
    // Wrong magic.
    let mut b = header_bytes(b"02", 0, 0, 0);
    b[0..4].copy_from_slice(b"MXTQ");
    assert_eq!(parse(&b), Err(BadMagic { found: *b"MXTQ" }));
    // Type digits.
    assert_eq!(
        parse(&header_bytes(b"0x", 0, 0, 0)),
        Err(BadTypeDigits { found: *b"0x" })
    );
    assert_eq!(
        parse(&header_bytes(b"07", 0, 0, 0)),
        Err(UnknownMessageType { number: 7 })
    );
    // Payload size larger than the datagram.
    let mut b = header_bytes(b"02", 1, 64, 0);
    b.extend(pose_item(1, q));
    assert_eq!(
        parse(&b),
        Err(PayloadSizeMismatch {
            declared: 64,
            available: 32
        })
    );
    // Trailing bytes after the declared payload.
    let mut b = header_bytes(b"02", 1, 32, 0);
    b.extend(pose_item(1, q));
    b.extend([0, 0]);
    assert_eq!(parse(&b), Err(TrailingBytes { count: 2 }));
    // Item count that does not fit the payload.
    let mut b = header_bytes(b"02", 2, 32, 0);
    b.extend(pose_item(1, q));
    assert_eq!(
        parse(&b),
        Err(ItemCountMismatch {
            message_type: 2,
            items: 2,
            item_size: 32,
            payload: 32
        })
    );
    // Item count against the header's segment count.
    let mut b = header_bytes(b"02", 1, 32, 23);
    b.extend(pose_item(1, q));
    assert_eq!(
        parse(&b),
        Err(SegmentCountMismatch {
            items: 1,
            expected: 23
        })
    );
    // Truncated item (variable-length type: scale info with a missing float).
    let mut p = 1i32.to_be_bytes().to_vec();
    p.extend(3i32.to_be_bytes());
    p.extend(b"abc");
    p.extend(1.0f32.to_be_bytes());
    let mut b = header_bytes(b"13", 1, p.len() as u16, 0);
    b.extend(&p);
    assert_eq!(
        parse(&b),
        Err(TruncatedItem {
            index: 0,
            offset: 15,
            needed: 4,
            available: 0
        })
    );
    // String length past the end; negative string length.
    let mut p = 50i32.to_be_bytes().to_vec();
    p.extend(b"name:x");
    let mut b = header_bytes(b"12", 1, p.len() as u16, 0);
    b.extend(&p);
    assert_eq!(
        parse(&b),
        Err(StringPastEnd {
            offset: 0,
            len: 50,
            available: 6
        })
    );
    let mut p = (-1i32).to_be_bytes().to_vec();
    p.extend(b"x");
    let mut b = header_bytes(b"12", 1, 5, 0);
    b.extend(&p);
    assert_eq!(
        parse(&b),
        Err(StringPastEnd {
            offset: 0,
            len: -1,
            available: 1
        })
    );
    // Invalid UTF-8, and a time code that is not HH:MM:SS.mmm.
    let mut p = 2i32.to_be_bytes().to_vec();
    p.extend([0xff, 0xfe]);
    let mut b = header_bytes(b"12", 1, 6, 0);
    b.extend(&p);
    assert_eq!(parse(&b), Err(BadString { offset: 0 }));
    let mut p = 12i32.to_be_bytes().to_vec();
    p.extend(b"25:00:00.000");
    let mut b = header_bytes(b"25", 1, 16, 0);
    b.extend(&p);
    assert_eq!(parse(&b), Err(BadString { offset: 0 }));
    // Non-finite floats.
    let mut b = header_bytes(b"02", 1, 32, 0);
    b.extend(pose_item(1, [f32::NAN, 0.0, 0.0, 0.0]));
    assert_eq!(
        parse(&b),
        Err(NonFinite {
            index: 0,
            field: FloatField::Quaternion
        })
    );
    let mut b = header_bytes(b"24", 1, 12, 0);
    for v in [0.0f32, f32::INFINITY, 0.0] {
        b.extend(v.to_be_bytes());
    }
    assert_eq!(
        parse(&b),
        Err(NonFinite {
            index: 0,
            field: FloatField::Position
        })
    );
    // Unknown segment, joint and point ids.
    let mut b = header_bytes(b"02", 2, 64, 0);
    b.extend(pose_item(1, q));
    b.extend(pose_item(99, q));
    assert_eq!(parse(&b), Err(UnknownSegment { index: 1, id: 99 }));
    let mut b = header_bytes(b"20", 1, 20, 0);
    b.extend(259i32.to_be_bytes());
    b.extend((100 * 256 + 1i32).to_be_bytes());
    b.extend([0u8; 12]);
    assert_eq!(
        parse(&b),
        Err(UnknownJoint {
            index: 0,
            parent: 259,
            child: 25601
        })
    );
    let mut b = header_bytes(b"03", 1, 16, 0);
    b.extend(5i32.to_be_bytes());
    b.extend([0u8; 12]);
    assert_eq!(parse(&b), Err(UnknownPoint { index: 0, id: 5 }));
    // Capacity: more scale segments than this build holds.
    let mut b = header_bytes(b"13", 1, 4, 0);
    b.extend(1000i32.to_be_bytes());
    assert_eq!(
        parse(&b),
        Err(CapacityExceeded {
            needed: 1000,
            capacity: MAX_SCALE_SEGMENTS
        })
    );
    // Centre of mass of neither 12 nor 36 bytes.
    let mut b = header_bytes(b"24", 1, 16, 0);
    b.extend([0u8; 16]);
    assert_eq!(parse(&b), Err(BadCenterOfMassSize { payload: 16 }));
    // Encoder errors.
    let dg = Datagram {
        header: Header::single(MessageType::CenterOfMass, 0, 0),
        payload: Payload::CenterOfMass(CenterOfMass {
            position: [0.0; 3],
            velocity_acceleration: None,
        }),
    };
    assert_eq!(
        encode(&dg, &mut [0u8; 30]),
        Err(BufferTooSmall {
            needed: 36,
            available: 30
        })
    );
    let dg = Datagram {
        header: Header::single(MessageType::TimeCode, 0, 0),
        payload: Payload::TimeCode(TimeOfDay {
            hours: 24,
            minutes: 0,
            seconds: 0,
            millis: 0,
        }),
    };
    assert_eq!(
        encode(&dg, &mut [0u8; 64]).map_err(|e| e.kind()),
        Err(MvnErrorKind::Unencodable)
    );
}

#[test]
fn both_sizes_of_type_24() {
    for (n, with_va) in [(12u16, false), (36, true)] {
        let mut b = header_bytes(b"24", 1, n, 0);
        for i in 0..n / 4 {
            b.extend((i as f32).to_be_bytes());
        }
        let d = parse(&b).unwrap();
        let Payload::CenterOfMass(c) = d.payload else {
            panic!("type 24 gives {:?}", d.payload)
        };
        assert_eq!(c.position, [0.0, 1.0, 2.0]);
        assert_eq!(c.velocity_acceleration.is_some(), with_va);
        if let Some((v, a)) = c.velocity_acceleration {
            assert_eq!((v, a), ([3.0, 4.0, 5.0], [6.0, 7.0, 8.0]));
        }
    }
}

#[test]
fn payload_size_zero_means_the_rest_of_the_datagram() {
    // Streams before MVN 2018 send 0 in the payload size field.
    let mut b = header_bytes(b"02", 1, 0, 0);
    b.extend(pose_item(3, [1.0, 0.0, 0.0, 0.0]));
    let d = parse(&b).unwrap();
    assert_eq!(d.header.payload_size, 0);
    assert_eq!(d.payload.item_count(), 1);
}

#[test]
fn every_error_kind_has_a_distinct_name_and_index() {
    let names: std::collections::HashSet<_> = MvnErrorKind::ALL.iter().map(|k| k.name()).collect();
    assert_eq!(names.len(), MvnErrorKind::COUNT);
    for (i, k) in MvnErrorKind::ALL.iter().enumerate() {
        assert_eq!(k.index(), i);
    }
}

/// The committed `cargo fuzz` corpus goes through the parser, and each
/// input that parses re-encodes to a datagram that parses to the same value.
#[test]
fn fuzz_corpus_replays_through_the_parser() {
    let dir = walkmimic_tests::workspace_root().join("core/fuzz/corpus/mvn_parse");
    let entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e} (the committed fuzz corpus)", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    assert!(
        entries.len() >= 10,
        "corpus at {} has only {} inputs",
        dir.display(),
        entries.len()
    );
    let mut parsed = 0;
    let mut buf = vec![0u8; MAX_DATAGRAM_LEN];
    for p in &entries {
        let bytes = std::fs::read(p).unwrap();
        if let Ok(d) = parse(&bytes) {
            parsed += 1;
            let n = encode(&d, &mut buf).unwrap();
            let again = parse(&buf[..n]).unwrap();
            assert_eq!(again.payload, d.payload, "{}", p.display());
        }
    }
    assert!(parsed > 0, "no corpus input parses");
}
