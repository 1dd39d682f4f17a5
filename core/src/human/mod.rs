//! The human motion the controller follows: one fixed-size, `Copy`
//! [`HumanSample`] per capture instant, whatever the source (live Xsens MVN,
//! MVNX, BVH or C3D recordings).
//!
//! # Frames and units
//! World frame: right-handed, Z up, X forward as the source gives it (MVN:
//! the frame set at calibration), metres, seconds. Segment orientations are
//! *anatomical*: every segment frame is aligned with the world (X forward,
//! Y left, Z up) when the person stands upright facing +X (the MVN N-pose
//! convention), and quaternions are `(w, x, y, z)`, rotating segment to world
//! coordinates.
//!
//! # Joint angles
//! Per leg, the six [`HumanDof`] angles in radians with zero in the
//! anatomical standing pose and the same signs on both sides (flexion,
//! abduction, internal rotation, dorsiflexion, inversion positive). They are
//! the Cardan angles of the child segment in its parent, rotation sequence
//! Y (lateral), X (forward), Z (up):
//! ```text
//!   R_parent^T R_child = R_y(θ_y) R_x(θ_x) R_z(θ_z)
//!   hip   (pelvis -> thigh):  flexion = -θ_y, abduction = σ θ_x, internal rotation = -σ θ_z
//!   knee  (thigh  -> shank):  flexion = θ_y
//!   ankle (shank  -> foot):   dorsiflexion = -θ_y, inversion = -σ θ_x
//! ```
//! with σ = +1 for the left leg and −1 for the right leg (the midline is at
//! −Y for the left side and +Y for the right side). This matches MVN's
//! `jointAngle` (ZXY in ISB segment axes) up to the axis naming; see
//! [`mvn`] for how type-20 angles map onto it.
//!
//! # Feet
//! [`HumanSample::foot`] is the ankle joint centre (origin of the MVN foot
//! segment), [`HumanSample::toe`] the ball of the foot (origin of the MVN toe
//! segment), each with its world velocity; how the velocity was obtained is
//! in [`HumanSample::velocity_source`].
//!
//! ```
//! use walkmimic_core::human::{HumanSample, leg_angles_from_orientations, leg_orientations_from_angles, rot};
//! use walkmimic_core::model::{HumanDof, Side};
//! // A left leg with 30 deg hip flexion and 60 deg knee flexion, built as
//! // segment orientations and read back in the convention.
//! let pelvis = rot::rz(0.5);
//! let angles = [30f64.to_radians(), 0.0, 0.0, 60f64.to_radians(), 0.0, 0.0];
//! let (thigh, shank, foot) = leg_orientations_from_angles(Side::Left, &pelvis, &angles);
//! let mut s = HumanSample::zero(0.0);
//! s.legs[Side::Left.index()] = leg_angles_from_orientations(Side::Left, &pelvis, &thigh, &shank, &foot);
//! assert!((s.angle(Side::Left, HumanDof::KneeFlexion) - 60f64.to_radians()).abs() < 1e-12);
//! // Flexing the hip moves the knee forward: the thigh's -z points to +x.
//! assert!(-(rot::mat_tmul(&pelvis, &thigh)[0][2]) > 0.25);
//! ```
pub mod mvn;

use crate::model::{HumanDof, Side};

/// Number of body segments (MVN skeleton).
pub const SEGMENTS: usize = 23;

/// The 23 MVN body segments; the discriminant is the MVN segment id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Segment {
    Pelvis = 1,
    L5,
    L3,
    T12,
    T8,
    Neck,
    Head,
    RightShoulder,
    RightUpperArm,
    RightForeArm,
    RightHand,
    LeftShoulder,
    LeftUpperArm,
    LeftForeArm,
    LeftHand,
    RightUpperLeg,
    RightLowerLeg,
    RightFoot,
    RightToe,
    LeftUpperLeg,
    LeftLowerLeg,
    LeftFoot,
    LeftToe,
}

impl Segment {
    /// All segments in id order.
    pub const ALL: [Segment; SEGMENTS] = [
        Segment::Pelvis,
        Segment::L5,
        Segment::L3,
        Segment::T12,
        Segment::T8,
        Segment::Neck,
        Segment::Head,
        Segment::RightShoulder,
        Segment::RightUpperArm,
        Segment::RightForeArm,
        Segment::RightHand,
        Segment::LeftShoulder,
        Segment::LeftUpperArm,
        Segment::LeftForeArm,
        Segment::LeftHand,
        Segment::RightUpperLeg,
        Segment::RightLowerLeg,
        Segment::RightFoot,
        Segment::RightToe,
        Segment::LeftUpperLeg,
        Segment::LeftLowerLeg,
        Segment::LeftFoot,
        Segment::LeftToe,
    ];

    /// MVN segment id (1-23).
    pub const fn id(self) -> i32 {
        self as i32
    }

    /// Index into per-segment arrays (id - 1).
    pub const fn index(self) -> usize {
        self as usize - 1
    }

    /// The segment with MVN id `id`.
    pub fn from_id(id: i32) -> Option<Segment> {
        let i = usize::try_from(id).ok()?.checked_sub(1)?;
        Segment::ALL.get(i).copied()
    }

    /// MVN name (`"RightUpperLeg"`).
    pub fn name(self) -> &'static str {
        crate::mvn::SEGMENT_NAMES
            .get(self.index())
            .copied()
            .unwrap_or("?")
    }

    /// Thigh (upper leg) of `side`.
    pub const fn upper_leg(side: Side) -> Segment {
        match side {
            Side::Right => Segment::RightUpperLeg,
            Side::Left => Segment::LeftUpperLeg,
        }
    }
    /// Shank (lower leg) of `side`.
    pub const fn lower_leg(side: Side) -> Segment {
        match side {
            Side::Right => Segment::RightLowerLeg,
            Side::Left => Segment::LeftLowerLeg,
        }
    }
    /// Foot of `side`.
    pub const fn foot(side: Side) -> Segment {
        match side {
            Side::Right => Segment::RightFoot,
            Side::Left => Segment::LeftFoot,
        }
    }
    /// Toe of `side`.
    pub const fn toe(side: Side) -> Segment {
        match side {
            Side::Right => Segment::RightToe,
            Side::Left => Segment::LeftToe,
        }
    }
}

/// Index of a [`HumanDof`] in per-leg arrays (hip flexion 0 ... ankle inversion 5).
pub const fn dof_index(dof: HumanDof) -> usize {
    match dof {
        HumanDof::HipFlexion => 0,
        HumanDof::HipAbduction => 1,
        HumanDof::HipInternalRotation => 2,
        HumanDof::KneeFlexion => 3,
        HumanDof::AnkleDorsiflexion => 4,
        HumanDof::AnkleInversion => 5,
    }
}

/// The six leg degrees of freedom in per-leg array order.
pub const DOFS: [HumanDof; 6] = [
    HumanDof::HipFlexion,
    HumanDof::HipAbduction,
    HumanDof::HipInternalRotation,
    HumanDof::KneeFlexion,
    HumanDof::AnkleDorsiflexion,
    HumanDof::AnkleInversion,
];

/// Pose of one segment in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentPose {
    /// Segment origin (m).
    pub position: [f64; 3],
    /// Orientation `(w, x, y, z)`, segment to world, anatomical frame.
    pub orientation: [f64; 4],
}

impl SegmentPose {
    /// Origin at zero, identity orientation.
    pub const IDENTITY: SegmentPose = SegmentPose {
        position: [0.0; 3],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
}

/// Position and velocity of a point in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointState {
    /// Position (m).
    pub position: [f64; 3],
    /// Velocity (m/s).
    pub velocity: [f64; 3],
}

impl PointState {
    /// At the origin, at rest.
    pub const ZERO: PointState = PointState {
        position: [0.0; 3],
        velocity: [0.0; 3],
    };
}

/// Where the velocities of a sample come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocitySource {
    /// Measured by the source (MVN type 21, MVNX `velocity`).
    Measured,
    /// Backward difference against the previous live sample.
    BackwardDifference,
    /// Central differences over the recording after light filtering.
    CentralDifference,
    /// Not known (first live sample without type 21): zeros.
    Unknown,
}

/// One instant of human motion (see the [module docs](self) for frames,
/// units and conventions). Fixed-size and `Copy`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HumanSample {
    /// Time (s) since the start of the recording or stream.
    pub time: f64,
    /// Segment poses, index [`Segment::index`].
    pub segments: [SegmentPose; SEGMENTS],
    /// Bit `i` set: `segments[i]` was given by the source (else identity).
    pub segments_present: u32,
    /// Leg angles (rad): `legs[side.index()][dof_index(dof)]`.
    pub legs: [[f64; 6]; 2],
    /// Ankle joint centre per side (`Side::index`).
    pub feet: [PointState; 2],
    /// Ball of the foot per side.
    pub toes: [PointState; 2],
    /// Where the velocities come from.
    pub velocity_source: VelocitySource,
    /// Centre of mass, when the source gives it (velocity zero if unknown).
    pub com: Option<PointState>,
}

impl HumanSample {
    /// A sample at `time` with every segment at identity, all angles zero.
    pub const fn zero(time: f64) -> Self {
        HumanSample {
            time,
            segments: [SegmentPose::IDENTITY; SEGMENTS],
            segments_present: 0,
            legs: [[0.0; 6]; 2],
            feet: [PointState::ZERO; 2],
            toes: [PointState::ZERO; 2],
            velocity_source: VelocitySource::Unknown,
            com: None,
        }
    }

    /// The angle (rad) of `dof` on `side`.
    pub fn angle(&self, side: Side, dof: HumanDof) -> f64 {
        self.legs[side.index()][dof_index(dof)]
    }

    /// Sets the angle (rad) of `dof` on `side`.
    pub fn set_angle(&mut self, side: Side, dof: HumanDof, value: f64) {
        self.legs[side.index()][dof_index(dof)] = value;
    }

    /// Ankle joint centre of `side` (position and velocity).
    pub fn foot(&self, side: Side) -> &PointState {
        &self.feet[side.index()]
    }

    /// Ball of the foot of `side` (position and velocity).
    pub fn toe(&self, side: Side) -> &PointState {
        &self.toes[side.index()]
    }

    /// Pose of `segment`.
    pub fn segment(&self, segment: Segment) -> &SegmentPose {
        &self.segments[segment.index()]
    }

    /// Whether the source gave `segment`.
    pub fn has_segment(&self, segment: Segment) -> bool {
        self.segments_present & (1 << segment.index()) != 0
    }

    /// Sets the pose of `segment` and marks it present.
    pub fn set_segment(&mut self, segment: Segment, pose: SegmentPose) {
        self.segments[segment.index()] = pose;
        self.segments_present |= 1 << segment.index();
    }

    /// Whether every number in the sample is finite.
    pub fn is_finite(&self) -> bool {
        let f = |v: &[f64]| v.iter().all(|x| x.is_finite());
        f(&[self.time])
            && self
                .segments
                .iter()
                .all(|s| f(&s.position) && f(&s.orientation))
            && self.legs.iter().all(|l| f(l))
            && self
                .feet
                .iter()
                .chain(self.toes.iter())
                .all(|p| f(&p.position) && f(&p.velocity))
            && self.com.is_none_or(|c| f(&c.position) && f(&c.velocity))
    }
}

/// Why a sample could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HumanError {
    /// A segment needed for the legs is missing.
    MissingSegment {
        /// MVN segment id.
        id: i32,
    },
    /// A quaternion is far from unit length.
    NonUnitQuaternion {
        /// MVN segment id.
        id: i32,
        /// Its norm.
        norm: f64,
    },
    /// Joint angles (type 20) were given but a leg joint is missing.
    MissingJoint {
        /// Parent segment id of the missing joint.
        parent_segment: i32,
        /// Child segment id of the missing joint.
        child_segment: i32,
    },
    /// A value is not finite.
    NonFinite,
}

impl core::fmt::Display for HumanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            HumanError::MissingSegment { id } => write!(f, "segment {id} is missing"),
            HumanError::NonUnitQuaternion { id, norm } => {
                write!(f, "segment {id}: quaternion norm {norm} is not 1")
            }
            HumanError::MissingJoint {
                parent_segment,
                child_segment,
            } => write!(
                f,
                "joint angles given but the joint between segments {parent_segment} and {child_segment} is missing"
            ),
            HumanError::NonFinite => write!(f, "non-finite value"),
        }
    }
}

impl core::error::Error for HumanError {}

/// 3x3 rotation matrices (row-major) and quaternions `(w, x, y, z)`.
pub mod rot {
    /// A row-major 3x3 matrix.
    pub type Mat3 = [[f64; 3]; 3];

    /// Rotation matrix of a unit quaternion `(w, x, y, z)`.
    pub fn quat_to_mat(q: [f64; 4]) -> Mat3 {
        let [w, x, y, z] = q;
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// Unit quaternion `(w, x, y, z)` with `w >= 0` of a rotation matrix.
    pub fn mat_to_quat(m: &Mat3) -> [f64; 4] {
        let tr = m[0][0] + m[1][1] + m[2][2];
        let q = if tr > 0.0 {
            let s = libm::sqrt(tr + 1.0) * 2.0;
            [
                0.25 * s,
                (m[2][1] - m[1][2]) / s,
                (m[0][2] - m[2][0]) / s,
                (m[1][0] - m[0][1]) / s,
            ]
        } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
            let s = libm::sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]) * 2.0;
            [
                (m[2][1] - m[1][2]) / s,
                0.25 * s,
                (m[0][1] + m[1][0]) / s,
                (m[0][2] + m[2][0]) / s,
            ]
        } else if m[1][1] > m[2][2] {
            let s = libm::sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]) * 2.0;
            [
                (m[0][2] - m[2][0]) / s,
                (m[0][1] + m[1][0]) / s,
                0.25 * s,
                (m[1][2] + m[2][1]) / s,
            ]
        } else {
            let s = libm::sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]) * 2.0;
            [
                (m[1][0] - m[0][1]) / s,
                (m[0][2] + m[2][0]) / s,
                (m[1][2] + m[2][1]) / s,
                0.25 * s,
            ]
        };
        let n = libm::sqrt(q.iter().map(|v| v * v).sum::<f64>());
        let sign = if q[0] < 0.0 { -1.0 } else { 1.0 };
        q.map(|v| sign * v / n)
    }

    /// `a^T b`.
    pub fn mat_tmul(a: &Mat3, b: &Mat3) -> Mat3 {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
            }
        }
        m
    }

    /// `m v`.
    pub fn mat_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
    }

    /// `mᵀ v`.
    pub fn mat_tvec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
    }

    /// `a b`.
    pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
            }
        }
        m
    }

    /// Rotation about X by `a` (rad).
    pub fn rx(a: f64) -> Mat3 {
        let (s, c) = (libm::sin(a), libm::cos(a));
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    }
    /// Rotation about Y by `a` (rad).
    pub fn ry(a: f64) -> Mat3 {
        let (s, c) = (libm::sin(a), libm::cos(a));
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }
    /// Rotation about Z by `a` (rad).
    pub fn rz(a: f64) -> Mat3 {
        let (s, c) = (libm::sin(a), libm::cos(a));
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    }

    /// Cardan angles `(θ_y, θ_x, θ_z)` with `m = R_y(θ_y) R_x(θ_x) R_z(θ_z)`.
    pub fn cardan_yxz(m: &Mat3) -> (f64, f64, f64) {
        let sx = (-m[1][2]).clamp(-1.0, 1.0);
        (
            libm::atan2(m[0][2], m[2][2]),
            libm::asin(sx),
            libm::atan2(m[1][0], m[1][1]),
        )
    }

    /// The matrix with columns `x`, `y`, `z`.
    pub fn from_columns(x: [f64; 3], y: [f64; 3], z: [f64; 3]) -> Mat3 {
        [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
    }

    /// `a - b`.
    pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    /// Dot product.
    pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    /// Cross product.
    pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    /// Euclidean norm.
    pub fn norm(a: [f64; 3]) -> f64 {
        libm::sqrt(dot(a, a))
    }
    /// `a / |a|`, or `None` for a (near) zero vector.
    pub fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
        let n = norm(a);
        (n > 1e-12 && n.is_finite()).then(|| a.map(|v| v / n))
    }
}

/// σ of the [module docs](self): +1 for the left leg, −1 for the right
/// (the midline is at −Y for the left side, +Y for the right side).
fn midline_sign(side: Side) -> f64 {
    match side {
        Side::Left => 1.0,
        Side::Right => -1.0,
    }
}

/// The six leg angles of `side` from anatomical segment orientations
/// (pelvis, thigh, shank, foot; see the [module docs](self) for the
/// convention).
pub fn leg_angles_from_orientations(
    side: Side,
    pelvis: &rot::Mat3,
    thigh: &rot::Mat3,
    shank: &rot::Mat3,
    foot: &rot::Mat3,
) -> [f64; 6] {
    let sigma = midline_sign(side);
    let (hy, hx, hz) = rot::cardan_yxz(&rot::mat_tmul(pelvis, thigh));
    let (ky, _, _) = rot::cardan_yxz(&rot::mat_tmul(thigh, shank));
    let (ay, ax, _) = rot::cardan_yxz(&rot::mat_tmul(shank, foot));
    [-hy, sigma * hx, -sigma * hz, ky, -ay, -sigma * ax]
}

/// Anatomical orientations that produce the given leg angles: the inverse of
/// [`leg_angles_from_orientations`] for thigh, shank and foot given the
/// pelvis orientation (foot rotation about its long axis zero).
pub fn leg_orientations_from_angles(
    side: Side,
    pelvis: &rot::Mat3,
    angles: &[f64; 6],
) -> (rot::Mat3, rot::Mat3, rot::Mat3) {
    let sigma = midline_sign(side);
    let [hf, ha, hi, kf, ad, ai] = *angles;
    let hip = rot::mat_mul(
        &rot::mat_mul(&rot::ry(-hf), &rot::rx(sigma * ha)),
        &rot::rz(-sigma * hi),
    );
    let thigh = rot::mat_mul(pelvis, &hip);
    let shank = rot::mat_mul(&thigh, &rot::ry(kf));
    let ankle = rot::mat_mul(&rot::ry(-ad), &rot::rx(-sigma * ai));
    let foot = rot::mat_mul(&shank, &ankle);
    (thigh, shank, foot)
}

/// Abduction (rad, positive away from the midline) of the line from the
/// hip joint centre to the ankle joint centre of `side`, in the frontal
/// plane of the pelvis (`pelvis` the pelvis's anatomical orientation):
/// `atan2(σ d_y, −d_z)` with `d` the hip-to-ankle vector in pelvis axes
/// (σ as in the [module docs](self)). For a leg whose knee bends in the
/// leg's own plane behind a roll-first hip (TORO's: hip roll, then pitch)
/// this is the hip roll that puts the ankle where the line points,
/// whatever the hip and knee flexion. It differs from the thigh's
/// [`HumanDof::HipAbduction`] by the knee's frontal-plane angle (varus or
/// valgus), which such a robot knee does not have. `None` if the points
/// coincide or the line does not point down.
pub fn leg_line_abduction(
    side: Side,
    pelvis: &rot::Mat3,
    hip: [f64; 3],
    ankle: [f64; 3],
) -> Option<f64> {
    let w = rot::sub(ankle, hip);
    rot::unit(w)?;
    let d = rot::mat_tvec(pelvis, w);
    (-d[2] > 1e-6).then(|| libm::atan2(midline_sign(side) * d[1], -d[2]))
}

/// Knee flexion (rad) from three joint centres: the angle between the thigh
/// (knee to hip) and the shank (knee to ankle) subtracted from π, so 0 for a
/// straight leg. Signed with `lateral` (the leg's lateral axis, pointing
/// left): negative (hyperextension) when the shank swings in front of the
/// thigh line. `None` if two points coincide.
pub fn knee_flexion_from_points(
    hip: [f64; 3],
    knee: [f64; 3],
    ankle: [f64; 3],
    lateral: [f64; 3],
) -> Option<f64> {
    let up = rot::unit(rot::sub(hip, knee))?;
    let down = rot::unit(rot::sub(ankle, knee))?;
    let c = rot::dot(up, down).clamp(-1.0, 1.0);
    let flex = core::f64::consts::PI - libm::acos(c);
    // Thigh direction continued downwards is -up; flexion bends the shank
    // backwards, i.e. rotates -up towards -x: positive about +y (left).
    let s = rot::dot(rot::cross(rot::sub([0.0; 3], up), down), lateral);
    Some(if s < -1e-9 && flex > 1e-6 {
        -flex
    } else {
        flex
    })
}
