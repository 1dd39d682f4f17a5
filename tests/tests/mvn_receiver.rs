//! The live receiver fed with hand-made datagram sequences over real UDP on
//! 127.0.0.1: samples split over several datagrams (parts out of order),
//! other characters, late completion (stale), sample-counter wrap-around,
//! and the statistics for each.
use std::net::UdpSocket;
use std::time::{Duration, Instant};
use walkmimic::mvn_net::{HandoffReader, LiveSample, Receiver, ReceiverConfig, ReceiverStats};
use walkmimic_core::human::{Segment, leg_orientations_from_angles, rot};
use walkmimic_core::model::{HumanDof, Side};
use walkmimic_core::mvn::{self, Datagram, Header, JointAngleItem, MessageType, Payload, PoseItem};

fn poses(knee: f64) -> Vec<PoseItem> {
    let pelvis = rot::rz(0.0);
    let mut m = [pelvis; 23];
    for side in Side::BOTH {
        let (t, s, f) =
            leg_orientations_from_angles(side, &pelvis, &[0.0, 0.0, 0.0, knee, 0.0, 0.0]);
        m[Segment::upper_leg(side).index()] = t;
        m[Segment::lower_leg(side).index()] = s;
        m[Segment::foot(side).index()] = f;
        m[Segment::toe(side).index()] = f;
    }
    (0..23)
        .map(|i| PoseItem {
            segment_id: i as i32 + 1,
            position: [0.01 * i as f32, 0.0, 1.0],
            quaternion_wxyz: rot::mat_to_quat(&m[i]).map(|v| v as f32),
        })
        .collect()
}

struct Link {
    tx: UdpSocket,
    rx: Receiver,
    reader: HandoffReader<LiveSample>,
    buf: Vec<u8>,
}

impl Link {
    fn new() -> Link {
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        let (rx, reader) = Receiver::spawn(ReceiverConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            sender: Some(tx.local_addr().unwrap()),
            ..Default::default()
        })
        .unwrap();
        Link {
            tx,
            rx,
            reader,
            buf: vec![0u8; 8192],
        }
    }
    fn send(&mut self, d: &Datagram) {
        let n = mvn::encode(d, &mut self.buf).unwrap();
        self.tx
            .send_to(&self.buf[..n], self.rx.local_addr())
            .unwrap();
    }
    /// Type 02 of sample `n` in `parts` datagrams, sent in the order given.
    fn send_poses(&mut self, n: u32, knee: f64, order: &[usize], parts: usize, character: u8) {
        let p = poses(knee);
        let chunk = p.len().div_ceil(parts);
        for &k in order {
            let items: heapless::Vec<PoseItem, { mvn::MAX_SEGMENT_ITEMS }> =
                p.iter().skip(k * chunk).take(chunk).copied().collect();
            let mut h = Header::single(MessageType::PoseQuaternion, n, n.wrapping_mul(10));
            h.character_id = character;
            h.body_segment_count = 0; // a split sample: the counts do not add up per datagram
            h.datagram_counter = k as u8 | if k + 1 == parts { 0x80 } else { 0 };
            self.send(&Datagram {
                header: h,
                payload: Payload::PoseQuaternion(items),
            });
        }
    }
    fn send_joints(&mut self, n: u32, knee_deg: f32) {
        let mut j = heapless::Vec::new();
        for (p, c, a) in [
            (1, 16, [0.0, 0.0, 0.0]),
            (16, 17, [0.0, 0.0, knee_deg]),
            (17, 18, [0.0, 0.0, 0.0]),
            (1, 20, [0.0, 0.0, 0.0]),
            (20, 21, [0.0, 0.0, knee_deg]),
            (21, 22, [0.0, 0.0, 0.0]),
        ] {
            j.push(JointAngleItem {
                parent_point: p * 256 + 2,
                child_point: c * 256 + 1,
                angles_deg: a,
            })
            .unwrap();
        }
        self.send(&Datagram {
            header: Header::single(MessageType::JointAngles, n, n.wrapping_mul(10)),
            payload: Payload::JointAngles(j),
        });
    }
    fn settle(&mut self, received: u64) -> (LiveSample, ReceiverStats) {
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.rx.stats().received + self.rx.stats().foreign < received
            && Instant::now() < deadline
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(20));
        (self.reader.read(), self.rx.stats())
    }
}

#[test]
fn split_samples_are_reassembled_in_any_order() {
    let mut l = Link::new();
    // Sample 0 in 3 parts, reversed; sample 1 in 2 parts; sample 2 opens
    // the learning phase's end.
    l.send_poses(0, 0.2, &[2, 1, 0], 3, 0);
    l.send_poses(1, 0.4, &[1, 0], 2, 0);
    // Sample 0 is published when sample 1 starts (learning), then sample 1.
    let (s, st) = l.settle(5);
    assert_eq!((s.seq, s.sample_counter), (2, 1), "{st:?}");
    l.send_poses(2, 0.6, &[0, 1], 2, 0);
    let (s, st) = l.settle(7);
    assert_eq!((s.sample_counter, st.published), (2, 3), "{st:?}");
    // All 23 segments arrived and the angles come from the orientations.
    assert!(Segment::ALL.iter().all(|g| s.human.has_segment(*g)));
    assert!((s.human.angle(Side::Left, HumanDof::KneeFlexion) - 0.6).abs() < 1e-4);
    assert_eq!(s.time_code_ms, 20);
    // Parts of one sample out of order are neither lost nor reordered.
    assert_eq!(
        (st.lost, st.duplicated, st.reordered, st.stale),
        (0, 0, 0, 0),
        "{st:?}"
    );
    // A duplicated part is a duplicate.
    l.send_poses(3, 0.1, &[0, 0, 1], 2, 0);
    let (s, st) = l.settle(10);
    assert_eq!((s.sample_counter, st.duplicated), (3, 1), "{st:?}");
}

#[test]
fn type_20_makes_samples_wait_for_their_joint_angles() {
    let mut l = Link::new();
    for n in 0..3 {
        l.send_poses(n, 0.0, &[0], 1, 0);
        l.send_joints(n, 20.0 + n as f32);
    }
    let (s, st) = l.settle(6);
    assert_eq!((s.sample_counter, st.published), (2, 3), "{st:?}");
    assert!(
        (s.human
            .angle(Side::Right, HumanDof::KneeFlexion)
            .to_degrees()
            - 22.0)
            .abs()
            < 1e-4
    );
    // Sample 3's poses alone do not complete it: the stream carries type 20.
    l.send_poses(3, 0.0, &[0], 1, 0);
    let (s, _) = l.settle(7);
    assert_eq!(s.sample_counter, 2);
    l.send_joints(3, 40.0);
    let (s, _) = l.settle(8);
    assert_eq!(s.sample_counter, 3);
    // Sample 5 completes, then sample 4: 4 is stale, the handoff keeps 5.
    l.send_poses(5, 0.0, &[0], 1, 0);
    l.send_joints(5, 50.0);
    l.send_poses(4, 0.0, &[0], 1, 0);
    l.send_joints(4, 45.0);
    let (s, st) = l.settle(12);
    assert_eq!(s.sample_counter, 5);
    assert!(
        (s.human
            .angle(Side::Left, HumanDof::KneeFlexion)
            .to_degrees()
            - 50.0)
            .abs()
            < 1e-4
    );
    // Sample 4 arrived after 5: two reordered datagrams, counted lost on
    // arrival of 5 and recovered, too late to be used (stale).
    assert_eq!((st.reordered, st.lost, st.stale), (2, 0, 2), "{st:?}");
    assert_eq!(st.published, 5);
}

#[test]
fn other_characters_and_wraparound() {
    let mut l = Link::new();
    let start = u32::MAX - 2;
    for k in 0..6u32 {
        let n = start.wrapping_add(k);
        l.send_poses(n, 0.1 * k as f64, &[0], 1, 0);
        // The same sample counter from a second suit is ignored.
        l.send_poses(n, 1.0, &[0], 1, 1);
    }
    let (s, st) = l.settle(12);
    assert_eq!(st.other_character, 6);
    assert_eq!(st.published, 6, "{st:?}");
    assert_eq!(s.sample_counter, 2, "u32::MAX - 2 + 5 wraps to 2");
    assert_eq!((st.lost, st.reordered, st.duplicated), (0, 0, 0), "{st:?}");
    assert!((s.human.angle(Side::Right, HumanDof::KneeFlexion) - 0.5).abs() < 1e-4);
    // A gap of 3 samples is 3 lost.
    l.send_poses(6, 0.0, &[0], 1, 0);
    let (_, st) = l.settle(13);
    assert_eq!(st.lost, 3, "{st:?}");
}
