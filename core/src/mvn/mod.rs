//! The Xsens MVN real-time network stream ("MXTP" datagrams): parse and encode.
//!
//! MVN Analyze/Animate sends each captured sample as UDP datagrams, one per
//! message type. A datagram is a 24-byte big-endian [`Header`] followed by a
//! payload whose layout depends on the message type ([`MessageType`]). This
//! module turns one datagram into a fixed-capacity [`Datagram`] without
//! allocating ([`parse`]) and writes one back ([`encode`]); the encoder serves
//! the tests and the stand-in streamer (`walkmimic replay`).
//!
//! Every malformed input is a [`MvnError`] naming what is wrong and where;
//! nothing here panics on any input (the `mvn_parse` fuzz target checks it).
//!
//! Units and frames are those of the wire (see `shared/xsens/MVN-PROTOCOL.md`):
//! type 02 positions in metres in a right-handed Z-up frame with
//! scalar-first quaternions; type 01 in centimetres, Y-up, Euler angles in
//! degrees; type 20 joint angles in degrees (ZXY as MVNX `jointAngle`).
//! Conversion into the controller's representation lives in
//! [`crate::human`].
//!
//! ```
//! use walkmimic_core::mvn::{self, CenterOfMass, Datagram, Header, MessageType, MvnError, Payload};
//! let dg = Datagram {
//!     header: Header::single(MessageType::CenterOfMass, 7, 1234),
//!     payload: Payload::CenterOfMass(CenterOfMass { position: [0.0, 0.1, 0.9], velocity_acceleration: None }),
//! };
//! let mut buf = [0u8; 64];
//! let n = mvn::encode(&dg, &mut buf).unwrap();
//! assert_eq!(&buf[..6], b"MXTP24");
//! let back = mvn::parse(&buf[..n]).unwrap();
//! assert_eq!(back.payload, dg.payload);
//! assert_eq!((back.header.sample_counter, back.header.payload_size), (7, 12));
//! assert_eq!(mvn::parse(&buf[..10]), Err(MvnError::TruncatedHeader { len: 10 }));
//! ```

mod encode;
mod parse;

pub use encode::{encode, encoded_len};
pub use parse::{parse, parse_header};

/// Length of the datagram header in bytes.
pub const HEADER_LEN: usize = 24;

/// The default UDP port MVN streams to.
pub const DEFAULT_PORT: u16 = 9763;

/// Number of body segments in an MVN skeleton.
pub const BODY_SEGMENTS: usize = 23;

/// Highest segment id a datagram may carry: 23 body segments, then up to 4
/// props (24-27), then 2 x 20 finger segments (28-67).
pub const MAX_SEGMENT_ID: i32 = 67;

/// Capacity of per-segment item lists (types 01, 02, 05, 21, 22):
/// 23 body segments + 4 props + 40 finger segments.
pub const MAX_SEGMENT_ITEMS: usize = 67;

/// Capacity of the joint list of type 20 (MVN sends 28).
pub const MAX_JOINTS: usize = 64;

/// Capacity of the point list of type 03 (the item count is a `u8`).
pub const MAX_POINTS: usize = 255;

/// Capacity of the segment list of one type-13 datagram.
pub const MAX_SCALE_SEGMENTS: usize = 72;

/// Capacity of the point list of one type-13 datagram.
pub const MAX_SCALE_POINTS: usize = 128;

/// Capacity in bytes of a name in type 13.
pub const MAX_NAME_LEN: usize = 32;

/// Capacity in bytes of the meta-data string of type 12.
pub const MAX_META_LEN: usize = 2048;

/// Largest datagram the encoder writes or a receiver needs to read
/// (a UDP payload cannot be longer).
pub const MAX_DATAGRAM_LEN: usize = 65_507;

/// Names of the 23 body segments, index = segment id - 1.
pub const SEGMENT_NAMES: [&str; BODY_SEGMENTS] = [
    "Pelvis",
    "L5",
    "L3",
    "T12",
    "T8",
    "Neck",
    "Head",
    "RightShoulder",
    "RightUpperArm",
    "RightForeArm",
    "RightHand",
    "LeftShoulder",
    "LeftUpperArm",
    "LeftForeArm",
    "LeftHand",
    "RightUpperLeg",
    "RightLowerLeg",
    "RightFoot",
    "RightToe",
    "LeftUpperLeg",
    "LeftLowerLeg",
    "LeftFoot",
    "LeftToe",
];

/// The message types of the protocol sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MessageType {
    /// 01: segment positions (cm) and Euler angles (deg), Y-up.
    PoseEuler,
    /// 02: segment positions (m) and quaternions, Z-up.
    PoseQuaternion,
    /// 03: point positions (cm), Y-up.
    PointPositions,
    /// 05: as 02 in Unity order, local rotations, Y-up left-handed.
    PoseUnity,
    /// 12: meta data (`key:value` lines).
    MetaData,
    /// 13: scale information.
    ScaleInfo,
    /// 20: joint angles (deg).
    JointAngles,
    /// 21: linear segment kinematics.
    LinearKinematics,
    /// 22: angular segment kinematics.
    AngularKinematics,
    /// 24: centre of mass (12 or 36 bytes).
    CenterOfMass,
    /// 25: time code (time of day).
    TimeCode,
}

impl MessageType {
    /// Every message type, in numeric order.
    pub const ALL: [MessageType; 11] = [
        MessageType::PoseEuler,
        MessageType::PoseQuaternion,
        MessageType::PointPositions,
        MessageType::PoseUnity,
        MessageType::MetaData,
        MessageType::ScaleInfo,
        MessageType::JointAngles,
        MessageType::LinearKinematics,
        MessageType::AngularKinematics,
        MessageType::CenterOfMass,
        MessageType::TimeCode,
    ];

    /// The two-digit number of the type (`MXTP02` is 2).
    pub const fn number(self) -> u8 {
        match self {
            MessageType::PoseEuler => 1,
            MessageType::PoseQuaternion => 2,
            MessageType::PointPositions => 3,
            MessageType::PoseUnity => 5,
            MessageType::MetaData => 12,
            MessageType::ScaleInfo => 13,
            MessageType::JointAngles => 20,
            MessageType::LinearKinematics => 21,
            MessageType::AngularKinematics => 22,
            MessageType::CenterOfMass => 24,
            MessageType::TimeCode => 25,
        }
    }

    /// The type with that number, if the protocol sheet knows it.
    pub const fn from_number(n: u8) -> Option<MessageType> {
        Some(match n {
            1 => MessageType::PoseEuler,
            2 => MessageType::PoseQuaternion,
            3 => MessageType::PointPositions,
            5 => MessageType::PoseUnity,
            12 => MessageType::MetaData,
            13 => MessageType::ScaleInfo,
            20 => MessageType::JointAngles,
            21 => MessageType::LinearKinematics,
            22 => MessageType::AngularKinematics,
            24 => MessageType::CenterOfMass,
            25 => MessageType::TimeCode,
            _ => return None,
        })
    }

    /// Bytes per item for the types made of fixed-size items.
    pub const fn item_size(self) -> Option<usize> {
        match self {
            MessageType::PoseEuler => Some(28),
            MessageType::PoseQuaternion | MessageType::PoseUnity => Some(32),
            MessageType::PointPositions => Some(16),
            MessageType::JointAngles => Some(20),
            MessageType::LinearKinematics => Some(40),
            MessageType::AngularKinematics => Some(44),
            _ => None,
        }
    }
}

/// The 24-byte datagram header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Message type (bytes 4-5, ASCII digits).
    pub message_type: MessageType,
    /// Sample counter.
    pub sample_counter: u32,
    /// Datagram counter: bit 7 = last datagram of the sample, bits 0-6 = index.
    pub datagram_counter: u8,
    /// Number of items in this datagram. [`encode`] writes the payload's
    /// actual count here.
    pub item_count: u8,
    /// Time code: ms since the start of the recording.
    pub time_code_ms: u32,
    /// Character id (0-based).
    pub character_id: u8,
    /// Number of body segments (23; 0 before MVN 2019).
    pub body_segment_count: u8,
    /// Number of props (0-4).
    pub prop_count: u8,
    /// Number of finger-tracking segments (0 or 40).
    pub finger_segment_count: u8,
    /// The two reserved bytes, as received.
    pub reserved: [u8; 2],
    /// Payload size in bytes (0 before MVN 2018). [`encode`] writes the
    /// payload's actual size here.
    pub payload_size: u16,
}

impl Header {
    /// A header for a sample sent in one datagram (`datagram_counter` 0x80)
    /// of a 23-segment suit without props or fingers.
    pub const fn single(message_type: MessageType, sample_counter: u32, time_code_ms: u32) -> Self {
        Header {
            message_type,
            sample_counter,
            datagram_counter: 0x80,
            item_count: 0,
            time_code_ms,
            character_id: 0,
            body_segment_count: BODY_SEGMENTS as u8,
            prop_count: 0,
            finger_segment_count: 0,
            reserved: [0; 2],
            payload_size: 0,
        }
    }

    /// Whether this datagram closes its sample (bit 7 of the datagram counter).
    pub const fn is_last(&self) -> bool {
        self.datagram_counter & 0x80 != 0
    }

    /// Index of this datagram within its sample (bits 0-6).
    pub const fn datagram_index(&self) -> u8 {
        self.datagram_counter & 0x7f
    }
}

/// A segment pose with Euler angles (type 01): centimetres, degrees, Y-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerItem {
    /// Segment id.
    pub segment_id: i32,
    /// Position (cm), Y-up.
    pub position: [f32; 3],
    /// Euler angles (deg): `R = Rz(rz) Ry(ry) Rx(rx)` of `[rx, ry, rz]`.
    pub euler_deg: [f32; 3],
}

/// A segment pose with a quaternion (types 02 and 05).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseItem {
    /// Segment id.
    pub segment_id: i32,
    /// Position (type 02: m, Z-up).
    pub position: [f32; 3],
    /// Orientation quaternion `(w, x, y, z)`: segment to global.
    pub quaternion_wxyz: [f32; 4],
}

/// A tracked point (type 03).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointItem {
    /// Point id: 256 x segment id + point index.
    pub point_id: i32,
    /// Position (cm), Y-up.
    pub position: [f32; 3],
}

/// One joint's angles (type 20).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointAngleItem {
    /// Parent point id (256 x segment id + point index).
    pub parent_point: i32,
    /// Child point id.
    pub child_point: i32,
    /// Joint angles (deg), ZXY as MVNX `jointAngle`: `[x, y, z]` values in
    /// wire order.
    pub angles_deg: [f32; 3],
}

impl JointAngleItem {
    /// Segment id of the parent point.
    pub const fn parent_segment(&self) -> i32 {
        self.parent_point >> 8
    }
    /// Segment id of the child point.
    pub const fn child_segment(&self) -> i32 {
        self.child_point >> 8
    }
}

/// Linear kinematics of one segment (type 21): m, m/s, m/s^2, Z-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearItem {
    /// Segment id.
    pub segment_id: i32,
    /// Position (m).
    pub position: [f32; 3],
    /// Velocity (m/s).
    pub velocity: [f32; 3],
    /// Acceleration (m/s^2).
    pub acceleration: [f32; 3],
}

/// Angular kinematics of one segment (type 22).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngularItem {
    /// Segment id.
    pub segment_id: i32,
    /// Orientation quaternion `(w, x, y, z)`.
    pub quaternion_wxyz: [f32; 4],
    /// Angular velocity (rad/s).
    pub angular_velocity: [f32; 3],
    /// Angular acceleration (rad/s^2).
    pub angular_acceleration: [f32; 3],
}

/// Centre of mass (type 24). The 12-byte form carries the position only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CenterOfMass {
    /// Position (m).
    pub position: [f32; 3],
    /// Velocity and acceleration (m/s, m/s^2), present in the 36-byte form.
    pub velocity_acceleration: Option<([f32; 3], [f32; 3])>,
}

/// Time of day (type 25), from `HH:MM:SS.mmm`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeOfDay {
    /// Hours (0-23).
    pub hours: u8,
    /// Minutes (0-59).
    pub minutes: u8,
    /// Seconds (0-59).
    pub seconds: u8,
    /// Milliseconds (0-999).
    pub millis: u16,
}

impl TimeOfDay {
    /// Milliseconds since midnight.
    pub const fn ms_of_day(&self) -> u32 {
        ((self.hours as u32 * 60 + self.minutes as u32) * 60 + self.seconds as u32) * 1000
            + self.millis as u32
    }
}

/// A segment's scale entry (type 13).
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleSegment {
    /// Segment name.
    pub name: heapless::String<MAX_NAME_LEN>,
    /// Segment origin position (m), Z-up.
    pub position: [f32; 3],
}

/// A point's scale entry (type 13).
#[derive(Clone, Debug, PartialEq)]
pub struct ScalePoint {
    /// Segment id.
    pub segment_id: u16,
    /// Point index within the segment.
    pub point_id: u16,
    /// Point name.
    pub name: heapless::String<MAX_NAME_LEN>,
    /// Characteristic flags.
    pub flags: u32,
    /// Position (m), Z-up.
    pub position: [f32; 3],
}

/// Scale information (type 13, one self-contained datagram of a series).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ScaleInfo {
    /// Segment entries of this datagram.
    pub segments: heapless::Vec<ScaleSegment, MAX_SCALE_SEGMENTS>,
    /// Point entries of this datagram.
    pub points: heapless::Vec<ScalePoint, MAX_SCALE_POINTS>,
}

/// Meta data (type 12): `key:value` lines.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MetaData {
    /// The raw string.
    pub text: heapless::String<MAX_META_LEN>,
}

impl MetaData {
    /// The value of `key` (the text after the first `:` of the first line
    /// whose key is `key`), trimmed.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.pairs().find(|(k, _)| *k == key).map(|(_, v)| v)
    }

    /// Every `key:value` line, both sides trimmed (lines without `:` skipped).
    pub fn pairs(&self) -> impl Iterator<Item = (&str, &str)> {
        self.text.lines().filter_map(|l| {
            let (k, v) = l.split_once(':')?;
            Some((k.trim(), v.trim()))
        })
    }
}

/// The payload of one datagram.
///
/// Every variant is stored inline at its fixed capacity (no heap in
/// `core`), so the enum is as large as its largest variant (type 13).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Payload {
    /// Type 01.
    PoseEuler(heapless::Vec<EulerItem, MAX_SEGMENT_ITEMS>),
    /// Type 02.
    PoseQuaternion(heapless::Vec<PoseItem, MAX_SEGMENT_ITEMS>),
    /// Type 03.
    PointPositions(heapless::Vec<PointItem, MAX_POINTS>),
    /// Type 05.
    PoseUnity(heapless::Vec<PoseItem, MAX_SEGMENT_ITEMS>),
    /// Type 12.
    MetaData(MetaData),
    /// Type 13.
    ScaleInfo(ScaleInfo),
    /// Type 20.
    JointAngles(heapless::Vec<JointAngleItem, MAX_JOINTS>),
    /// Type 21.
    LinearKinematics(heapless::Vec<LinearItem, MAX_SEGMENT_ITEMS>),
    /// Type 22.
    AngularKinematics(heapless::Vec<AngularItem, MAX_SEGMENT_ITEMS>),
    /// Type 24.
    CenterOfMass(CenterOfMass),
    /// Type 25.
    TimeCode(TimeOfDay),
}

impl Payload {
    /// The message type this payload belongs to.
    pub const fn message_type(&self) -> MessageType {
        match self {
            Payload::PoseEuler(_) => MessageType::PoseEuler,
            Payload::PoseQuaternion(_) => MessageType::PoseQuaternion,
            Payload::PointPositions(_) => MessageType::PointPositions,
            Payload::PoseUnity(_) => MessageType::PoseUnity,
            Payload::MetaData(_) => MessageType::MetaData,
            Payload::ScaleInfo(_) => MessageType::ScaleInfo,
            Payload::JointAngles(_) => MessageType::JointAngles,
            Payload::LinearKinematics(_) => MessageType::LinearKinematics,
            Payload::AngularKinematics(_) => MessageType::AngularKinematics,
            Payload::CenterOfMass(_) => MessageType::CenterOfMass,
            Payload::TimeCode(_) => MessageType::TimeCode,
        }
    }

    /// Number of items as the header counts them.
    pub fn item_count(&self) -> usize {
        match self {
            Payload::PoseEuler(v) => v.len(),
            Payload::PoseQuaternion(v) | Payload::PoseUnity(v) => v.len(),
            Payload::PointPositions(v) => v.len(),
            Payload::MetaData(_) => 1,
            Payload::ScaleInfo(s) => s.segments.len() + s.points.len(),
            Payload::JointAngles(v) => v.len(),
            Payload::LinearKinematics(v) => v.len(),
            Payload::AngularKinematics(v) => v.len(),
            Payload::CenterOfMass(_) => 1,
            Payload::TimeCode(_) => 1,
        }
    }
}

/// One parsed datagram.
#[derive(Clone, Debug, PartialEq)]
pub struct Datagram {
    /// Its header.
    pub header: Header,
    /// Its payload (of the header's message type).
    pub payload: Payload,
}

/// Which float field of an item was not finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FloatField {
    /// A position.
    Position,
    /// A quaternion.
    Quaternion,
    /// Euler angles.
    Euler,
    /// Joint angles.
    JointAngles,
    /// A velocity.
    Velocity,
    /// An acceleration.
    Acceleration,
    /// An angular velocity.
    AngularVelocity,
    /// An angular acceleration.
    AngularAcceleration,
}

/// Why a datagram was rejected (or could not be encoded).
///
/// One `Copy` enum with the offending values; [`MvnError::kind`] gives the
/// field-less [`MvnErrorKind`] that receivers count by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MvnError {
    /// Fewer than 24 bytes.
    TruncatedHeader {
        /// Bytes received.
        len: usize,
    },
    /// The first four bytes are not `MXTP`.
    BadMagic {
        /// The bytes found.
        found: [u8; 4],
    },
    /// Bytes 4-5 are not two ASCII digits.
    BadTypeDigits {
        /// The bytes found.
        found: [u8; 2],
    },
    /// Two digits, but a message type the protocol sheet does not define.
    UnknownMessageType {
        /// The number found.
        number: u8,
    },
    /// The header's payload size does not fit the bytes after the header.
    PayloadSizeMismatch {
        /// Payload size in the header.
        declared: usize,
        /// Bytes after the header.
        available: usize,
    },
    /// The item count times the item size is not the payload size.
    ItemCountMismatch {
        /// Message type number.
        message_type: u8,
        /// Item count in the header.
        items: usize,
        /// Bytes per item.
        item_size: usize,
        /// Payload bytes.
        payload: usize,
    },
    /// The item count disagrees with the header's segment, prop and finger
    /// counts (pose types only, when the header gives them).
    SegmentCountMismatch {
        /// Item count in the header.
        items: usize,
        /// Body segments + props + finger segments in the header.
        expected: usize,
    },
    /// An item (or a field of a variable-length payload) runs past the end.
    TruncatedItem {
        /// Index of the item.
        index: usize,
        /// Byte offset in the payload where it starts.
        offset: usize,
        /// Bytes it needs.
        needed: usize,
        /// Bytes left.
        available: usize,
    },
    /// A string's length is negative or runs past the end of the payload.
    StringPastEnd {
        /// Byte offset in the payload of the length field.
        offset: usize,
        /// The length found.
        len: i32,
        /// Bytes left after the length field.
        available: usize,
    },
    /// A string is not UTF-8 (or a time code is not `HH:MM:SS.mmm`).
    BadString {
        /// Byte offset in the payload of the length field.
        offset: usize,
    },
    /// A float field is NaN or infinite.
    NonFinite {
        /// Index of the item.
        index: usize,
        /// Which field.
        field: FloatField,
    },
    /// A segment id outside 1..=67.
    UnknownSegment {
        /// Index of the item.
        index: usize,
        /// The id found.
        id: i32,
    },
    /// A joint whose parent or child point does not name a known segment.
    UnknownJoint {
        /// Index of the item.
        index: usize,
        /// Parent point id.
        parent: i32,
        /// Child point id.
        child: i32,
    },
    /// A point id whose segment is not known.
    UnknownPoint {
        /// Index of the item.
        index: usize,
        /// The point id found.
        id: i32,
    },
    /// More items (or a longer string) than this build's fixed capacity.
    CapacityExceeded {
        /// How many were needed.
        needed: usize,
        /// The capacity.
        capacity: usize,
    },
    /// Bytes left over after a variable-length payload.
    TrailingBytes {
        /// How many.
        count: usize,
    },
    /// A type-24 payload that is neither 12 nor 36 bytes.
    BadCenterOfMassSize {
        /// Payload bytes.
        payload: usize,
    },
    /// The encoder's output buffer is too small.
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
        /// Bytes available.
        available: usize,
    },
    /// A value the encoder cannot represent on the wire (more than 255
    /// items, a payload over 65535 bytes, a time-of-day field out of range).
    Unencodable {
        /// The value.
        value: usize,
    },
}

/// The kind of an [`MvnError`], without its fields (for statistics).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum MvnErrorKind {
    /// [`MvnError::TruncatedHeader`].
    TruncatedHeader,
    /// [`MvnError::BadMagic`].
    BadMagic,
    /// [`MvnError::BadTypeDigits`].
    BadTypeDigits,
    /// [`MvnError::UnknownMessageType`].
    UnknownMessageType,
    /// [`MvnError::PayloadSizeMismatch`].
    PayloadSizeMismatch,
    /// [`MvnError::ItemCountMismatch`].
    ItemCountMismatch,
    /// [`MvnError::SegmentCountMismatch`].
    SegmentCountMismatch,
    /// [`MvnError::TruncatedItem`].
    TruncatedItem,
    /// [`MvnError::StringPastEnd`].
    StringPastEnd,
    /// [`MvnError::BadString`].
    BadString,
    /// [`MvnError::NonFinite`].
    NonFinite,
    /// [`MvnError::UnknownSegment`].
    UnknownSegment,
    /// [`MvnError::UnknownJoint`].
    UnknownJoint,
    /// [`MvnError::UnknownPoint`].
    UnknownPoint,
    /// [`MvnError::CapacityExceeded`].
    CapacityExceeded,
    /// [`MvnError::TrailingBytes`].
    TrailingBytes,
    /// [`MvnError::BadCenterOfMassSize`].
    BadCenterOfMassSize,
    /// [`MvnError::BufferTooSmall`].
    BufferTooSmall,
    /// [`MvnError::Unencodable`].
    Unencodable,
}

impl MvnErrorKind {
    /// Number of kinds (length of a per-kind counter array).
    pub const COUNT: usize = 19;

    /// Every kind, in `repr` order.
    pub const ALL: [MvnErrorKind; Self::COUNT] = [
        MvnErrorKind::TruncatedHeader,
        MvnErrorKind::BadMagic,
        MvnErrorKind::BadTypeDigits,
        MvnErrorKind::UnknownMessageType,
        MvnErrorKind::PayloadSizeMismatch,
        MvnErrorKind::ItemCountMismatch,
        MvnErrorKind::SegmentCountMismatch,
        MvnErrorKind::TruncatedItem,
        MvnErrorKind::StringPastEnd,
        MvnErrorKind::BadString,
        MvnErrorKind::NonFinite,
        MvnErrorKind::UnknownSegment,
        MvnErrorKind::UnknownJoint,
        MvnErrorKind::UnknownPoint,
        MvnErrorKind::CapacityExceeded,
        MvnErrorKind::TrailingBytes,
        MvnErrorKind::BadCenterOfMassSize,
        MvnErrorKind::BufferTooSmall,
        MvnErrorKind::Unencodable,
    ];

    /// Index of this kind in [`MvnErrorKind::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// A snake_case name for reports.
    pub const fn name(self) -> &'static str {
        match self {
            MvnErrorKind::TruncatedHeader => "truncated_header",
            MvnErrorKind::BadMagic => "bad_magic",
            MvnErrorKind::BadTypeDigits => "bad_type_digits",
            MvnErrorKind::UnknownMessageType => "unknown_message_type",
            MvnErrorKind::PayloadSizeMismatch => "payload_size_mismatch",
            MvnErrorKind::ItemCountMismatch => "item_count_mismatch",
            MvnErrorKind::SegmentCountMismatch => "segment_count_mismatch",
            MvnErrorKind::TruncatedItem => "truncated_item",
            MvnErrorKind::StringPastEnd => "string_past_end",
            MvnErrorKind::BadString => "bad_string",
            MvnErrorKind::NonFinite => "non_finite",
            MvnErrorKind::UnknownSegment => "unknown_segment",
            MvnErrorKind::UnknownJoint => "unknown_joint",
            MvnErrorKind::UnknownPoint => "unknown_point",
            MvnErrorKind::CapacityExceeded => "capacity_exceeded",
            MvnErrorKind::TrailingBytes => "trailing_bytes",
            MvnErrorKind::BadCenterOfMassSize => "bad_center_of_mass_size",
            MvnErrorKind::BufferTooSmall => "buffer_too_small",
            MvnErrorKind::Unencodable => "unencodable",
        }
    }
}

impl MvnError {
    /// The field-less kind of this error.
    pub const fn kind(&self) -> MvnErrorKind {
        match self {
            MvnError::TruncatedHeader { .. } => MvnErrorKind::TruncatedHeader,
            MvnError::BadMagic { .. } => MvnErrorKind::BadMagic,
            MvnError::BadTypeDigits { .. } => MvnErrorKind::BadTypeDigits,
            MvnError::UnknownMessageType { .. } => MvnErrorKind::UnknownMessageType,
            MvnError::PayloadSizeMismatch { .. } => MvnErrorKind::PayloadSizeMismatch,
            MvnError::ItemCountMismatch { .. } => MvnErrorKind::ItemCountMismatch,
            MvnError::SegmentCountMismatch { .. } => MvnErrorKind::SegmentCountMismatch,
            MvnError::TruncatedItem { .. } => MvnErrorKind::TruncatedItem,
            MvnError::StringPastEnd { .. } => MvnErrorKind::StringPastEnd,
            MvnError::BadString { .. } => MvnErrorKind::BadString,
            MvnError::NonFinite { .. } => MvnErrorKind::NonFinite,
            MvnError::UnknownSegment { .. } => MvnErrorKind::UnknownSegment,
            MvnError::UnknownJoint { .. } => MvnErrorKind::UnknownJoint,
            MvnError::UnknownPoint { .. } => MvnErrorKind::UnknownPoint,
            MvnError::CapacityExceeded { .. } => MvnErrorKind::CapacityExceeded,
            MvnError::TrailingBytes { .. } => MvnErrorKind::TrailingBytes,
            MvnError::BadCenterOfMassSize { .. } => MvnErrorKind::BadCenterOfMassSize,
            MvnError::BufferTooSmall { .. } => MvnErrorKind::BufferTooSmall,
            MvnError::Unencodable { .. } => MvnErrorKind::Unencodable,
        }
    }
}

impl core::fmt::Display for MvnError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            MvnError::TruncatedHeader { len } => {
                write!(f, "truncated header: {len} bytes, need {HEADER_LEN}")
            }
            MvnError::BadMagic { found } => write!(f, "bad magic {found:02x?}, expected \"MXTP\""),
            MvnError::BadTypeDigits { found } => {
                write!(
                    f,
                    "message type bytes {found:02x?} are not two ASCII digits"
                )
            }
            MvnError::UnknownMessageType { number } => {
                write!(f, "unknown message type {number:02}")
            }
            MvnError::PayloadSizeMismatch {
                declared,
                available,
            } => write!(
                f,
                "header payload size {declared} does not fit the {available} bytes after the header"
            ),
            MvnError::ItemCountMismatch {
                message_type,
                items,
                item_size,
                payload,
            } => write!(
                f,
                "type {message_type:02}: {items} items x {item_size} bytes != payload of {payload} bytes"
            ),
            MvnError::SegmentCountMismatch { items, expected } => write!(
                f,
                "{items} items but the header counts {expected} segments + props + fingers"
            ),
            MvnError::TruncatedItem {
                index,
                offset,
                needed,
                available,
            } => write!(
                f,
                "item {index} at payload offset {offset} needs {needed} bytes, {available} left"
            ),
            MvnError::StringPastEnd {
                offset,
                len,
                available,
            } => write!(
                f,
                "string at payload offset {offset}: length {len} but {available} bytes left"
            ),
            MvnError::BadString { offset } => {
                write!(f, "string at payload offset {offset} is not valid")
            }
            MvnError::NonFinite { index, field } => {
                write!(f, "item {index}: non-finite {field:?}")
            }
            MvnError::UnknownSegment { index, id } => {
                write!(f, "item {index}: unknown segment id {id}")
            }
            MvnError::UnknownJoint {
                index,
                parent,
                child,
            } => write!(
                f,
                "item {index}: unknown joint (parent point {parent}, child point {child})"
            ),
            MvnError::UnknownPoint { index, id } => {
                write!(f, "item {index}: unknown point id {id}")
            }
            MvnError::CapacityExceeded { needed, capacity } => {
                write!(f, "{needed} entries exceed the capacity of {capacity}")
            }
            MvnError::TrailingBytes { count } => write!(f, "{count} trailing bytes after payload"),
            MvnError::BadCenterOfMassSize { payload } => {
                write!(
                    f,
                    "centre-of-mass payload of {payload} bytes (need 12 or 36)"
                )
            }
            MvnError::BufferTooSmall { needed, available } => {
                write!(f, "output buffer of {available} bytes, need {needed}")
            }
            MvnError::Unencodable { value } => write!(f, "value {value} cannot be encoded"),
        }
    }
}

impl core::error::Error for MvnError {}

/// Whether `id` names a segment a datagram may carry (1..=67).
pub const fn is_known_segment(id: i32) -> bool {
    id >= 1 && id <= MAX_SEGMENT_ID
}
