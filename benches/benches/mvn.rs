//! Xsens MVN input benchmark: what the receiver thread does per sample.
//!
//! - `parse02` / `encode02`: one 23-segment MXTP02 datagram (760 bytes);
//! - `parse20`: one 28-joint MXTP20 datagram;
//! - `from_mvn_02`: a sample from type 02 alone (angles from orientations);
//! - `from_mvn_02_20`: with type-20 angles;
//! - `handoff_write_read`: publishing a `HumanSample` in the receiver's
//!   triple buffer and reading it (one thread: the uncontended cost);
//! - peer: `copy760`, copying the same 760 bytes (the floor any parser
//!   pays once), to give ratios.
//!
//! The summary (printed first) gives median, p99 and max per operation over
//! 20 000 runs each and the ratio of medians to `copy760`; divan then
//! measures each itself.
use std::hint::black_box;
use std::time::Instant;
use walkmimic_core::human::mvn::{MvnParts, from_mvn};
use walkmimic_core::human::{HumanSample, leg_orientations_from_angles, rot};
use walkmimic_core::model::Side;
use walkmimic_core::mvn::{self, Datagram, Header, JointAngleItem, MessageType, Payload, PoseItem};

fn poses() -> heapless::Vec<PoseItem, { mvn::MAX_SEGMENT_ITEMS }> {
    let pelvis = rot::rz(0.3);
    let mut m = [pelvis; 23];
    for side in Side::BOTH {
        let (t, s, f) =
            leg_orientations_from_angles(side, &pelvis, &[0.3, 0.1, 0.05, 0.6, 0.1, 0.05]);
        let base = if side == Side::Right { 15 } else { 19 };
        m[base] = t;
        m[base + 1] = s;
        m[base + 2] = f;
        m[base + 3] = f;
    }
    (0..23)
        .map(|i| PoseItem {
            segment_id: i as i32 + 1,
            position: [0.01 * i as f32, 0.1, 0.9],
            quaternion_wxyz: rot::mat_to_quat(&m[i]).map(|v| v as f32),
        })
        .collect()
}

fn joints() -> heapless::Vec<JointAngleItem, { mvn::MAX_JOINTS }> {
    let pairs = [
        (1, 16),
        (16, 17),
        (17, 18),
        (18, 19),
        (1, 20),
        (20, 21),
        (21, 22),
        (22, 23),
    ];
    (0..28)
        .map(|i| {
            let (p, c) = pairs[i % pairs.len()];
            JointAngleItem {
                parent_point: p * 256 + 2,
                child_point: c * 256 + 1,
                angles_deg: [1.0, 2.0, 30.0],
            }
        })
        .collect()
}

fn bytes(d: &Datagram) -> Vec<u8> {
    let mut b = vec![0u8; 4096];
    let n = mvn::encode(d, &mut b).unwrap();
    b.truncate(n);
    b
}

fn d02() -> Datagram {
    Datagram {
        header: Header::single(MessageType::PoseQuaternion, 1, 2),
        payload: Payload::PoseQuaternion(poses()),
    }
}
fn d20() -> Datagram {
    Datagram {
        header: Header::single(MessageType::JointAngles, 1, 2),
        payload: Payload::JointAngles(joints()),
    }
}

fn time(mut f: impl FnMut()) -> (f64, f64, f64) {
    let mut t: Vec<f64> = (0..20_000)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e9
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[t.len() * 99 / 100], t[t.len() - 1])
}

fn main() {
    let b02 = bytes(&d02());
    let b20 = bytes(&d20());
    let p = poses();
    let j = joints();
    let mut out = vec![0u8; 4096];
    let mut copy = vec![0u8; b02.len()];
    let (mut w, mut r) = walkmimic::mvn_net::handoff(HumanSample::zero(0.0));
    let rows: Vec<(&str, (f64, f64, f64))> = vec![
        ("copy760", time(|| copy.copy_from_slice(black_box(&b02)))),
        (
            "parse02",
            time(|| {
                let _ = black_box(mvn::parse(black_box(&b02)));
            }),
        ),
        ("encode02", {
            let d = d02();
            time(|| {
                let _ = black_box(mvn::encode(black_box(&d), &mut out));
            })
        }),
        (
            "parse20",
            time(|| {
                let _ = black_box(mvn::parse(black_box(&b20)));
            }),
        ),
        (
            "from_mvn_02",
            time(|| {
                let parts = MvnParts {
                    time: 1.0,
                    poses: black_box(&p),
                    joints: None,
                    linear: None,
                    com: None,
                };
                let _ = black_box(from_mvn(&parts, None));
            }),
        ),
        (
            "from_mvn_02_20",
            time(|| {
                let parts = MvnParts {
                    time: 1.0,
                    poses: black_box(&p),
                    joints: Some(black_box(&j)),
                    linear: None,
                    com: None,
                };
                let _ = black_box(from_mvn(&parts, None));
            }),
        ),
        (
            "handoff_write_read",
            time(|| {
                w.write(black_box(HumanSample::zero(1.0)));
                black_box(r.read());
            }),
        ),
    ];
    let base = rows[0].1.0;
    println!(
        "{:<20} {:>10} {:>10} {:>10} {:>12}",
        "operation", "median ns", "p99 ns", "max ns", "vs copy760"
    );
    for (name, (m, p99, max)) in &rows {
        println!(
            "{name:<20} {m:>10.0} {p99:>10.0} {max:>10.0} {:>11.1}x",
            m / base
        );
    }
    divan::main();
}

#[divan::bench]
fn parse02(b: divan::Bencher) {
    let x = bytes(&d02());
    b.bench(|| mvn::parse(black_box(&x)).map(|d| d.header.sample_counter));
}

#[divan::bench]
fn parse20(b: divan::Bencher) {
    let x = bytes(&d20());
    b.bench(|| mvn::parse(black_box(&x)).map(|d| d.header.sample_counter));
}

#[divan::bench]
fn encode02(b: divan::Bencher) {
    let d = d02();
    let mut out = vec![0u8; 4096];
    b.bench_local(|| mvn::encode(black_box(&d), &mut out));
}

#[divan::bench]
fn from_mvn_02(b: divan::Bencher) {
    let p = poses();
    b.bench(|| {
        from_mvn(
            &MvnParts {
                time: 1.0,
                poses: black_box(&p),
                joints: None,
                linear: None,
                com: None,
            },
            None,
        )
    });
}

#[divan::bench]
fn copy760(b: divan::Bencher) {
    let x = bytes(&d02());
    let mut y = vec![0u8; x.len()];
    b.bench_local(|| y.copy_from_slice(black_box(&x)));
}

#[divan::bench]
fn handoff_write_read(b: divan::Bencher) {
    let (mut w, mut r) = walkmimic::mvn_net::handoff(HumanSample::zero(0.0));
    b.bench_local(|| {
        w.write(black_box(HumanSample::zero(1.0)));
        r.read().time
    });
}
