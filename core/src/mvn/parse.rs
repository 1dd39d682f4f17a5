//! Datagram parser: bytes -> [`Datagram`], no allocation, no panics.
use super::*;

/// A bounds-checked big-endian reader over a payload.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Reader { bytes, pos: 0 }
    }

    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    /// Takes `n` bytes for item `index`.
    fn take(&mut self, n: usize, index: usize) -> Result<&'a [u8], MvnError> {
        let end = self.pos.checked_add(n);
        match end.and_then(|e| self.bytes.get(self.pos..e)) {
            Some(s) => {
                self.pos += n;
                Ok(s)
            }
            None => Err(MvnError::TruncatedItem {
                index,
                offset: self.pos,
                needed: n,
                available: self.remaining(),
            }),
        }
    }

    fn array<const N: usize>(&mut self, index: usize) -> Result<[u8; N], MvnError> {
        let s = self.take(N, index)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    fn i32(&mut self, index: usize) -> Result<i32, MvnError> {
        Ok(i32::from_be_bytes(self.array(index)?))
    }

    fn u32(&mut self, index: usize) -> Result<u32, MvnError> {
        Ok(u32::from_be_bytes(self.array(index)?))
    }

    fn u16(&mut self, index: usize) -> Result<u16, MvnError> {
        Ok(u16::from_be_bytes(self.array(index)?))
    }

    fn f32s<const N: usize>(
        &mut self,
        index: usize,
        field: FloatField,
    ) -> Result<[f32; N], MvnError> {
        let mut out = [0f32; N];
        for v in out.iter_mut() {
            let x = f32::from_be_bytes(self.array(index)?);
            if !x.is_finite() {
                return Err(MvnError::NonFinite { index, field });
            }
            *v = x;
        }
        Ok(out)
    }

    /// An i32-length-prefixed UTF-8 string.
    fn string(&mut self, index: usize) -> Result<&'a str, MvnError> {
        let offset = self.pos;
        let len = self.i32(index)?;
        let available = self.remaining();
        let n = usize::try_from(len).ok().filter(|&n| n <= available);
        let Some(n) = n else {
            return Err(MvnError::StringPastEnd {
                offset,
                len,
                available,
            });
        };
        let bytes = self.take(n, index)?;
        core::str::from_utf8(bytes).map_err(|_| MvnError::BadString { offset })
    }
}

fn bounded_string<const N: usize>(s: &str) -> Result<heapless::String<N>, MvnError> {
    let mut out = heapless::String::new();
    out.push_str(s).map_err(|_| MvnError::CapacityExceeded {
        needed: s.len(),
        capacity: N,
    })?;
    Ok(out)
}

fn push<T, const N: usize>(v: &mut heapless::Vec<T, N>, item: T) -> Result<(), MvnError> {
    v.push(item).map_err(|_| MvnError::CapacityExceeded {
        needed: N + 1,
        capacity: N,
    })
}

fn check_segment(index: usize, id: i32) -> Result<(), MvnError> {
    if is_known_segment(id) {
        Ok(())
    } else {
        Err(MvnError::UnknownSegment { index, id })
    }
}

/// Parses the 24-byte header only (magic, type digits and known type are
/// checked; the payload is not looked at).
pub fn parse_header(bytes: &[u8]) -> Result<Header, MvnError> {
    let Some(h) = bytes.get(..HEADER_LEN) else {
        return Err(MvnError::TruncatedHeader { len: bytes.len() });
    };
    let mut r = Reader::new(h);
    let magic: [u8; 4] = r.array(0)?;
    if &magic != b"MXTP" {
        return Err(MvnError::BadMagic { found: magic });
    }
    let digits: [u8; 2] = r.array(0)?;
    if !digits.iter().all(u8::is_ascii_digit) {
        return Err(MvnError::BadTypeDigits { found: digits });
    }
    let number = (digits[0] - b'0') * 10 + (digits[1] - b'0');
    let Some(message_type) = MessageType::from_number(number) else {
        return Err(MvnError::UnknownMessageType { number });
    };
    let sample_counter = r.u32(0)?;
    let [datagram_counter, item_count] = r.array(0)?;
    let time_code_ms = r.u32(0)?;
    let [
        character_id,
        body_segment_count,
        prop_count,
        finger_segment_count,
    ] = r.array(0)?;
    let reserved = r.array(0)?;
    let payload_size = r.u16(0)?;
    Ok(Header {
        message_type,
        sample_counter,
        datagram_counter,
        item_count,
        time_code_ms,
        character_id,
        body_segment_count,
        prop_count,
        finger_segment_count,
        reserved,
        payload_size,
    })
}

/// Parses one datagram.
///
/// The payload is the header's `payload_size` bytes after the header, or all
/// of them when that field is 0 (streams before MVN 2018); a declared size
/// larger than what follows is [`MvnError::PayloadSizeMismatch`], bytes
/// after the declared payload are [`MvnError::TrailingBytes`]. For types made
/// of fixed-size items the item count must account for the payload exactly.
pub fn parse(bytes: &[u8]) -> Result<Datagram, MvnError> {
    let header = parse_header(bytes)?;
    let rest = bytes.get(HEADER_LEN..).unwrap_or(&[]);
    let declared = header.payload_size as usize;
    let payload_bytes = if declared == 0 {
        rest
    } else {
        match rest.get(..declared) {
            Some(p) => p,
            None => {
                return Err(MvnError::PayloadSizeMismatch {
                    declared,
                    available: rest.len(),
                });
            }
        }
    };
    if declared != 0 && rest.len() > declared {
        return Err(MvnError::TrailingBytes {
            count: rest.len() - declared,
        });
    }
    let mt = header.message_type;
    let items = header.item_count as usize;
    if let Some(item_size) = mt.item_size()
        && items * item_size != payload_bytes.len()
    {
        return Err(MvnError::ItemCountMismatch {
            message_type: mt.number(),
            items,
            item_size,
            payload: payload_bytes.len(),
        });
    }
    let is_pose = matches!(
        mt,
        MessageType::PoseEuler
            | MessageType::PoseQuaternion
            | MessageType::PoseUnity
            | MessageType::LinearKinematics
            | MessageType::AngularKinematics
    );
    if is_pose && header.body_segment_count != 0 {
        let expected = header.body_segment_count as usize
            + header.prop_count as usize
            + header.finger_segment_count as usize;
        if expected != items {
            return Err(MvnError::SegmentCountMismatch { items, expected });
        }
    }
    let mut r = Reader::new(payload_bytes);
    let payload = match mt {
        MessageType::PoseEuler => {
            let mut v = heapless::Vec::new();
            for i in 0..items {
                let segment_id = r.i32(i)?;
                check_segment(i, segment_id)?;
                let position = r.f32s(i, FloatField::Position)?;
                let euler_deg = r.f32s(i, FloatField::Euler)?;
                push(
                    &mut v,
                    EulerItem {
                        segment_id,
                        position,
                        euler_deg,
                    },
                )?;
            }
            Payload::PoseEuler(v)
        }
        MessageType::PoseQuaternion | MessageType::PoseUnity => {
            let mut v = heapless::Vec::new();
            for i in 0..items {
                let segment_id = r.i32(i)?;
                check_segment(i, segment_id)?;
                let position = r.f32s(i, FloatField::Position)?;
                let quaternion_wxyz = r.f32s(i, FloatField::Quaternion)?;
                push(
                    &mut v,
                    PoseItem {
                        segment_id,
                        position,
                        quaternion_wxyz,
                    },
                )?;
            }
            if mt == MessageType::PoseUnity {
                Payload::PoseUnity(v)
            } else {
                Payload::PoseQuaternion(v)
            }
        }
        MessageType::PointPositions => {
            let mut v = heapless::Vec::new();
            for i in 0..items {
                let point_id = r.i32(i)?;
                if !is_known_segment(point_id >> 8) {
                    return Err(MvnError::UnknownPoint {
                        index: i,
                        id: point_id,
                    });
                }
                let position = r.f32s(i, FloatField::Position)?;
                push(&mut v, PointItem { point_id, position })?;
            }
            Payload::PointPositions(v)
        }
        MessageType::JointAngles => {
            let mut v = heapless::Vec::new();
            for i in 0..items {
                let parent_point = r.i32(i)?;
                let child_point = r.i32(i)?;
                // Ergonomic joints may refer to a vertical reference (segment 0).
                let parent_ok = parent_point >= 0 && (parent_point >> 8) <= MAX_SEGMENT_ID;
                let child_ok = is_known_segment(child_point >> 8) && child_point >= 0;
                if !parent_ok || !child_ok {
                    return Err(MvnError::UnknownJoint {
                        index: i,
                        parent: parent_point,
                        child: child_point,
                    });
                }
                let angles_deg = r.f32s(i, FloatField::JointAngles)?;
                push(
                    &mut v,
                    JointAngleItem {
                        parent_point,
                        child_point,
                        angles_deg,
                    },
                )?;
            }
            Payload::JointAngles(v)
        }
        MessageType::LinearKinematics => {
            let mut v = heapless::Vec::new();
            for i in 0..items {
                let segment_id = r.i32(i)?;
                check_segment(i, segment_id)?;
                let position = r.f32s(i, FloatField::Position)?;
                let velocity = r.f32s(i, FloatField::Velocity)?;
                let acceleration = r.f32s(i, FloatField::Acceleration)?;
                push(
                    &mut v,
                    LinearItem {
                        segment_id,
                        position,
                        velocity,
                        acceleration,
                    },
                )?;
            }
            Payload::LinearKinematics(v)
        }
        MessageType::AngularKinematics => {
            let mut v = heapless::Vec::new();
            for i in 0..items {
                let segment_id = r.i32(i)?;
                check_segment(i, segment_id)?;
                let quaternion_wxyz = r.f32s(i, FloatField::Quaternion)?;
                let angular_velocity = r.f32s(i, FloatField::AngularVelocity)?;
                let angular_acceleration = r.f32s(i, FloatField::AngularAcceleration)?;
                push(
                    &mut v,
                    AngularItem {
                        segment_id,
                        quaternion_wxyz,
                        angular_velocity,
                        angular_acceleration,
                    },
                )?;
            }
            Payload::AngularKinematics(v)
        }
        MessageType::CenterOfMass => {
            let n = payload_bytes.len();
            if n != 12 && n != 36 {
                return Err(MvnError::BadCenterOfMassSize { payload: n });
            }
            let position = r.f32s(0, FloatField::Position)?;
            let velocity_acceleration = if n == 36 {
                let vel = r.f32s(0, FloatField::Velocity)?;
                let acc = r.f32s(0, FloatField::Acceleration)?;
                Some((vel, acc))
            } else {
                None
            };
            Payload::CenterOfMass(CenterOfMass {
                position,
                velocity_acceleration,
            })
        }
        MessageType::MetaData => {
            let s = r.string(0)?;
            Payload::MetaData(MetaData {
                text: bounded_string(s)?,
            })
        }
        MessageType::ScaleInfo => {
            let mut info = ScaleInfo::default();
            let n_seg = r.i32(0)?;
            let n_seg = usize::try_from(n_seg).map_err(|_| MvnError::CapacityExceeded {
                needed: 0,
                capacity: MAX_SCALE_SEGMENTS,
            })?;
            if n_seg > MAX_SCALE_SEGMENTS {
                return Err(MvnError::CapacityExceeded {
                    needed: n_seg,
                    capacity: MAX_SCALE_SEGMENTS,
                });
            }
            for i in 0..n_seg {
                let name = bounded_string(r.string(i)?)?;
                let position = r.f32s(i, FloatField::Position)?;
                push(&mut info.segments, ScaleSegment { name, position })?;
            }
            let n_pt = r.i32(n_seg)?;
            let n_pt = usize::try_from(n_pt).map_err(|_| MvnError::CapacityExceeded {
                needed: 0,
                capacity: MAX_SCALE_POINTS,
            })?;
            if n_pt > MAX_SCALE_POINTS {
                return Err(MvnError::CapacityExceeded {
                    needed: n_pt,
                    capacity: MAX_SCALE_POINTS,
                });
            }
            for j in 0..n_pt {
                let i = n_seg + j;
                let segment_id = r.u16(i)?;
                let point_id = r.u16(i)?;
                let name = bounded_string(r.string(i)?)?;
                let flags = r.u32(i)?;
                let position = r.f32s(i, FloatField::Position)?;
                push(
                    &mut info.points,
                    ScalePoint {
                        segment_id,
                        point_id,
                        name,
                        flags,
                        position,
                    },
                )?;
            }
            Payload::ScaleInfo(info)
        }
        MessageType::TimeCode => {
            let offset = r.pos;
            let s = r.string(0)?;
            Payload::TimeCode(parse_time_of_day(s).ok_or(MvnError::BadString { offset })?)
        }
    };
    if r.remaining() != 0 {
        return Err(MvnError::TrailingBytes {
            count: r.remaining(),
        });
    }
    Ok(Datagram { header, payload })
}

/// `HH:MM:SS.mmm` -> [`TimeOfDay`].
fn parse_time_of_day(s: &str) -> Option<TimeOfDay> {
    let b = s.as_bytes();
    if b.len() != 12
        || b.get(2) != Some(&b':')
        || b.get(5) != Some(&b':')
        || b.get(8) != Some(&b'.')
    {
        return None;
    }
    let num = |r: core::ops::Range<usize>| -> Option<u16> {
        let mut v: u16 = 0;
        for &c in b.get(r)? {
            if !c.is_ascii_digit() {
                return None;
            }
            v = v * 10 + u16::from(c - b'0');
        }
        Some(v)
    };
    let t = TimeOfDay {
        hours: num(0..2)? as u8,
        minutes: num(3..5)? as u8,
        seconds: num(6..8)? as u8,
        millis: num(9..12)?,
    };
    (t.hours < 24 && t.minutes < 60 && t.seconds < 60).then_some(t)
}
