//! Datagram encoder: [`Datagram`] -> bytes (for tests and the stand-in streamer).
use super::*;

struct Writer<'a> {
    out: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) -> Result<(), MvnError> {
        let available = self.out.len();
        let end = self.pos + b.len();
        match self.out.get_mut(self.pos..end) {
            Some(dst) => {
                dst.copy_from_slice(b);
                self.pos = end;
                Ok(())
            }
            None => Err(MvnError::BufferTooSmall {
                needed: end,
                available,
            }),
        }
    }
    fn i32(&mut self, v: i32) -> Result<(), MvnError> {
        self.bytes(&v.to_be_bytes())
    }
    fn f32s(&mut self, v: &[f32]) -> Result<(), MvnError> {
        for x in v {
            self.bytes(&x.to_be_bytes())?;
        }
        Ok(())
    }
    fn string(&mut self, s: &str) -> Result<(), MvnError> {
        let len = i32::try_from(s.len()).map_err(|_| MvnError::Unencodable { value: s.len() })?;
        self.i32(len)?;
        self.bytes(s.as_bytes())
    }
}

/// Payload length in bytes of `payload` on the wire.
pub fn encoded_len(payload: &Payload) -> usize {
    match payload {
        Payload::MetaData(m) => 4 + m.text.len(),
        Payload::ScaleInfo(s) => {
            8 + s
                .segments
                .iter()
                .map(|g| 4 + g.name.len() + 12)
                .sum::<usize>()
                + s.points
                    .iter()
                    .map(|p| 4 + 4 + p.name.len() + 4 + 12)
                    .sum::<usize>()
        }
        Payload::CenterOfMass(c) => {
            if c.velocity_acceleration.is_some() {
                36
            } else {
                12
            }
        }
        Payload::TimeCode(_) => 16,
        other => {
            // Fixed-size items: every other variant has an item size.
            other.message_type().item_size().unwrap_or(0) * other.item_count()
        }
    }
}

/// Writes `dg` into `out` and returns the number of bytes written.
///
/// The header's message type, item count and payload size are taken from
/// the payload (whatever `dg.header` says for them); every other header
/// field is written as given.
pub fn encode(dg: &Datagram, out: &mut [u8]) -> Result<usize, MvnError> {
    let payload_len = encoded_len(&dg.payload);
    let payload_size =
        u16::try_from(payload_len).map_err(|_| MvnError::Unencodable { value: payload_len })?;
    let items = dg.payload.item_count();
    let item_count = u8::try_from(items).map_err(|_| MvnError::Unencodable { value: items })?;
    let needed = HEADER_LEN + payload_len;
    if out.len() < needed {
        return Err(MvnError::BufferTooSmall {
            needed,
            available: out.len(),
        });
    }
    let h = &dg.header;
    let n = dg.payload.message_type().number();
    let mut w = Writer { out, pos: 0 };
    w.bytes(b"MXTP")?;
    w.bytes(&[b'0' + n / 10, b'0' + n % 10])?;
    w.bytes(&h.sample_counter.to_be_bytes())?;
    w.bytes(&[h.datagram_counter, item_count])?;
    w.bytes(&h.time_code_ms.to_be_bytes())?;
    w.bytes(&[
        h.character_id,
        h.body_segment_count,
        h.prop_count,
        h.finger_segment_count,
    ])?;
    w.bytes(&h.reserved)?;
    w.bytes(&payload_size.to_be_bytes())?;
    match &dg.payload {
        Payload::PoseEuler(v) => {
            for it in v {
                w.i32(it.segment_id)?;
                w.f32s(&it.position)?;
                w.f32s(&it.euler_deg)?;
            }
        }
        Payload::PoseQuaternion(v) | Payload::PoseUnity(v) => {
            for it in v {
                w.i32(it.segment_id)?;
                w.f32s(&it.position)?;
                w.f32s(&it.quaternion_wxyz)?;
            }
        }
        Payload::PointPositions(v) => {
            for it in v {
                w.i32(it.point_id)?;
                w.f32s(&it.position)?;
            }
        }
        Payload::JointAngles(v) => {
            for it in v {
                w.i32(it.parent_point)?;
                w.i32(it.child_point)?;
                w.f32s(&it.angles_deg)?;
            }
        }
        Payload::LinearKinematics(v) => {
            for it in v {
                w.i32(it.segment_id)?;
                w.f32s(&it.position)?;
                w.f32s(&it.velocity)?;
                w.f32s(&it.acceleration)?;
            }
        }
        Payload::AngularKinematics(v) => {
            for it in v {
                w.i32(it.segment_id)?;
                w.f32s(&it.quaternion_wxyz)?;
                w.f32s(&it.angular_velocity)?;
                w.f32s(&it.angular_acceleration)?;
            }
        }
        Payload::CenterOfMass(c) => {
            w.f32s(&c.position)?;
            if let Some((v, a)) = &c.velocity_acceleration {
                w.f32s(v)?;
                w.f32s(a)?;
            }
        }
        Payload::MetaData(m) => w.string(&m.text)?,
        Payload::ScaleInfo(s) => {
            w.i32(s.segments.len() as i32)?;
            for g in &s.segments {
                w.string(&g.name)?;
                w.f32s(&g.position)?;
            }
            w.i32(s.points.len() as i32)?;
            for p in &s.points {
                w.bytes(&p.segment_id.to_be_bytes())?;
                w.bytes(&p.point_id.to_be_bytes())?;
                w.string(&p.name)?;
                w.bytes(&p.flags.to_be_bytes())?;
                w.f32s(&p.position)?;
            }
        }
        Payload::TimeCode(t) => {
            if t.hours > 23 || t.minutes > 59 || t.seconds > 59 || t.millis > 999 {
                return Err(MvnError::Unencodable {
                    value: t.ms_of_day() as usize,
                });
            }
            let mut s = [0u8; 12];
            let two = |v: u8| [b'0' + v / 10, b'0' + v % 10];
            s[0..2].copy_from_slice(&two(t.hours));
            s[2] = b':';
            s[3..5].copy_from_slice(&two(t.minutes));
            s[5] = b':';
            s[6..8].copy_from_slice(&two(t.seconds));
            s[8] = b'.';
            let ms = t.millis;
            s[9] = b'0' + (ms / 100) as u8;
            s[10] = b'0' + (ms / 10 % 10) as u8;
            s[11] = b'0' + (ms % 10) as u8;
            w.i32(12)?;
            w.bytes(&s)?;
        }
    }
    Ok(w.pos)
}
