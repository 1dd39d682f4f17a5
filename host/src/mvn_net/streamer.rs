//! The stand-in streamer: a recording sent like a live suit.
//!
//! Per sample, in this order: `MXTP02` (23 segments: positions and
//! quaternions; segments the recording lacks are sent with the pose of
//! their nearest present ancestor), `MXTP20` (the six leg joints: hips,
//! knees, ankles, angles `[x, y, z]` in degrees as MVN's ZXY, mapped from
//! the sample's [`HumanDof`] angles as [`walkmimic_core::human::mvn`]
//! reads them back) and `MXTP24` (the 36-byte form) when the sample has a
//! centre of mass. Header: sample counter from 0 counting every sample sent
//! (also across loops), datagram counter 0x80 (one datagram per type and
//! sample), time code = ms since the start of the replay at the
//! recording's clock, the character id, 23 body segments, no props or
//! fingers, payload size. Samples leave on an absolute schedule
//! (`start + (t_i - t_0) / speed`), so timing errors do not accumulate.
//!
//! Joint point ids: the child point is index 1 of the child segment, the
//! parent point index 1 of the parent segment, except at the pelvis, where
//! the right hip is point 3 and the left hip point 4 (the protocol sheet's
//! right-hip example is parent 259 = pelvis point 3, child 4097). Receivers
//! match joints by segment pair, so only the segment part matters.
use crate::recording::Recording;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use walkmimic_core::human::{HumanSample, Segment};
use walkmimic_core::model::{HumanDof, Side};
use walkmimic_core::mvn::{
    self, CenterOfMass, Datagram, Header, JointAngleItem, MAX_DATAGRAM_LEN, MessageType, Payload,
    PoseItem,
};

/// Replay settings.
#[derive(Clone, Debug)]
pub struct ReplayOptions {
    /// Speed factor (1.0 = real time).
    pub speed: f64,
    /// Start again at the end (until `stop` is set).
    pub looped: bool,
    /// Character id in the headers.
    pub character_id: u8,
    /// Set to stop a looped (or long) replay.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        ReplayOptions {
            speed: 1.0,
            looped: false,
            character_id: 0,
            stop: None,
        }
    }
}

/// What a replay did.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayReport {
    /// Samples sent.
    pub samples: u64,
    /// Datagrams sent.
    pub datagrams: u64,
    /// Wall-clock time from the first send to the end of the last sample's
    /// period (s).
    pub wall_s: f64,
    /// Wall-clock time from the first to the last send (s).
    pub first_to_last_s: f64,
}

/// Parent segment of each segment in the MVN tree (the pelvis has none).
fn parent(s: Segment) -> Option<Segment> {
    use Segment::*;
    Some(match s {
        Pelvis => return None,
        L5 => Pelvis,
        L3 => L5,
        T12 => L3,
        T8 => T12,
        Neck => T8,
        Head => Neck,
        RightShoulder | LeftShoulder => T8,
        RightUpperArm => RightShoulder,
        RightForeArm => RightUpperArm,
        RightHand => RightForeArm,
        LeftUpperArm => LeftShoulder,
        LeftForeArm => LeftUpperArm,
        LeftHand => LeftForeArm,
        RightUpperLeg | LeftUpperLeg => Pelvis,
        RightLowerLeg => RightUpperLeg,
        RightFoot => RightLowerLeg,
        RightToe => RightFoot,
        LeftLowerLeg => LeftUpperLeg,
        LeftFoot => LeftLowerLeg,
        LeftToe => LeftFoot,
    })
}

fn f32s<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|x| x as f32)
}

/// The leg joints of type 20: (parent segment, parent point, child segment).
pub const LEG_JOINTS: [(Segment, i32, Segment); 6] = [
    (Segment::Pelvis, 3, Segment::RightUpperLeg),
    (Segment::RightUpperLeg, 1, Segment::RightLowerLeg),
    (Segment::RightLowerLeg, 1, Segment::RightFoot),
    (Segment::Pelvis, 4, Segment::LeftUpperLeg),
    (Segment::LeftUpperLeg, 1, Segment::LeftLowerLeg),
    (Segment::LeftLowerLeg, 1, Segment::LeftFoot),
];

/// The datagrams of one sample (02, 20, then 24 if the sample has a COM).
pub fn sample_datagrams(
    s: &HumanSample,
    sample_counter: u32,
    time_code_ms: u32,
    character_id: u8,
) -> Vec<Datagram> {
    let header = |t: MessageType| Header {
        character_id,
        ..Header::single(t, sample_counter, time_code_ms)
    };
    let mut poses = heapless::Vec::new();
    for seg in Segment::ALL {
        let mut src = seg;
        while !s.has_segment(src) {
            match parent(src) {
                Some(p) => src = p,
                None => break,
            }
        }
        let p = s.segment(src);
        let _ = poses.push(PoseItem {
            segment_id: seg.id(),
            position: f32s(p.position),
            quaternion_wxyz: f32s(p.orientation),
        });
    }
    let mut joints = heapless::Vec::new();
    for (ps, pp, cs) in LEG_JOINTS {
        let side = if matches!(
            cs,
            Segment::RightUpperLeg | Segment::RightLowerLeg | Segment::RightFoot
        ) {
            Side::Right
        } else {
            Side::Left
        };
        let a = |d: HumanDof| s.angle(side, d).to_degrees() as f32;
        let angles_deg = match cs {
            Segment::RightUpperLeg | Segment::LeftUpperLeg => [
                a(HumanDof::HipAbduction),
                a(HumanDof::HipInternalRotation),
                a(HumanDof::HipFlexion),
            ],
            Segment::RightLowerLeg | Segment::LeftLowerLeg => [0.0, 0.0, a(HumanDof::KneeFlexion)],
            _ => [
                a(HumanDof::AnkleInversion),
                0.0,
                a(HumanDof::AnkleDorsiflexion),
            ],
        };
        let _ = joints.push(JointAngleItem {
            parent_point: ps.id() * 256 + pp,
            child_point: cs.id() * 256 + 1,
            angles_deg,
        });
    }
    let mut out = vec![
        Datagram {
            header: header(MessageType::PoseQuaternion),
            payload: Payload::PoseQuaternion(poses),
        },
        Datagram {
            header: header(MessageType::JointAngles),
            payload: Payload::JointAngles(joints),
        },
    ];
    if let Some(c) = s.com {
        out.push(Datagram {
            header: header(MessageType::CenterOfMass),
            payload: Payload::CenterOfMass(CenterOfMass {
                position: f32s(c.position),
                velocity_acceleration: Some((f32s(c.velocity), [0.0; 3])),
            }),
        });
    }
    out
}

fn sleep_until(t: Instant) {
    loop {
        let now = Instant::now();
        if now >= t {
            return;
        }
        let left = t - now;
        if left > Duration::from_micros(1500) {
            std::thread::sleep(left - Duration::from_millis(1));
        } else if left > Duration::from_micros(100) {
            std::thread::sleep(Duration::from_micros(50));
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Streams `rec` from `socket` to `target` (see the module docs).
pub fn replay(
    rec: &Recording,
    socket: &UdpSocket,
    target: SocketAddr,
    opts: &ReplayOptions,
) -> io::Result<ReplayReport> {
    if !(opts.speed.is_finite() && opts.speed > 0.0) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("bad replay speed {}", opts.speed),
        ));
    }
    let (Some(first), Some(last)) = (rec.samples.first(), rec.samples.last()) else {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "recording without samples",
        ));
    };
    let period = 1.0 / rec.rate_hz;
    let lap = last.time - first.time + period;
    let mut buf = vec![0u8; MAX_DATAGRAM_LEN];
    let stopped = || {
        opts.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    };
    let mut counter: u32 = 0;
    let mut datagrams = 0;
    let start = Instant::now();
    let mut last_send = start;
    let mut end_rec = 0.0;
    let mut laps = 0u64;
    'outer: loop {
        for s in &rec.samples {
            if stopped() {
                break 'outer;
            }
            let t_rec = laps as f64 * lap + (s.time - first.time);
            sleep_until(start + Duration::from_secs_f64(t_rec / opts.speed));
            let tc = (t_rec * 1000.0).round() as u32;
            for dg in sample_datagrams(s, counter, tc, opts.character_id) {
                let n = mvn::encode(&dg, &mut buf)
                    .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e.to_string()))?;
                socket.send_to(&buf[..n], target)?;
                datagrams += 1;
            }
            last_send = Instant::now();
            end_rec = t_rec + period;
            counter = counter.wrapping_add(1);
        }
        laps += 1;
        if !opts.looped {
            break;
        }
    }
    // The last sample lasts one period.
    sleep_until(start + Duration::from_secs_f64(end_rec / opts.speed));
    Ok(ReplayReport {
        samples: u64::from(counter),
        datagrams,
        wall_s: start.elapsed().as_secs_f64(),
        first_to_last_s: (last_send - start).as_secs_f64(),
    })
}
