//! MVN sample -> [`HumanSample`].
//!
//! Input: the type-02 poses of one sample (required), and when the stream
//! carries them its type-20 joint angles, type-21 linear kinematics and
//! type-24 centre of mass. Type-02 positions and quaternions are already in
//! the world frame of [`crate::human`] (Z up, metres, segment frames aligned
//! with the world in the calibration pose), so poses are copied as they are.
//!
//! Leg angles: from type 20 when given, else computed from the segment
//! orientations with [`leg_angles_from_orientations`]. Type-20 angles are
//! `[x, y, z]` in degrees of MVN's ZXY decomposition in ISB segment axes
//! (z lateral: flexion; x anterior: abduction / inversion; y along the
//! bone: internal rotation), with MVN's signs the same on both sides; they
//! map as: hip flexion = z, hip abduction = x, hip internal rotation = y,
//! knee flexion = z, ankle dorsiflexion = z, ankle inversion = x.
//! Joints are found by the segments of their parent and child points
//! (jRightHip = Pelvis -> RightUpperLeg, ...), never by hard-coded point ids.
//!
//! Velocities: from type 21 when given; else the backward difference
//! against the previous sample when one is given and earlier; else zero
//! with [`VelocitySource::Unknown`].
use super::*;
use crate::mvn::{CenterOfMass, JointAngleItem, LinearItem, PoseItem};

/// The parts of one MVN sample.
#[derive(Clone, Copy, Debug)]
pub struct MvnParts<'a> {
    /// Time of the sample (s): the header time code / 1000.
    pub time: f64,
    /// Type-02 items.
    pub poses: &'a [PoseItem],
    /// Type-20 items, if received for this sample.
    pub joints: Option<&'a [JointAngleItem]>,
    /// Type-21 items, if received for this sample.
    pub linear: Option<&'a [LinearItem]>,
    /// Type-24 payload, if received for this sample.
    pub com: Option<&'a CenterOfMass>,
}

fn f64s<const N: usize>(v: [f32; N]) -> [f64; N] {
    v.map(f64::from)
}

fn pose_of(poses: &[PoseItem], seg: Segment) -> Result<&PoseItem, HumanError> {
    poses
        .iter()
        .find(|p| p.segment_id == seg.id())
        .ok_or(HumanError::MissingSegment { id: seg.id() })
}

fn joint_of(
    joints: &[JointAngleItem],
    parent: Segment,
    child: Segment,
) -> Result<[f64; 3], HumanError> {
    joints
        .iter()
        .find(|j| j.parent_segment() == parent.id() && j.child_segment() == child.id())
        .map(|j| f64s(j.angles_deg).map(f64::to_radians))
        .ok_or(HumanError::MissingJoint {
            parent_segment: parent.id(),
            child_segment: child.id(),
        })
}

/// Builds a [`HumanSample`] from one MVN sample.
///
/// Needs at least the pelvis and the four segments of each leg in the poses;
/// every quaternion given must have unit norm within 1e-3.
pub fn from_mvn(
    parts: &MvnParts<'_>,
    previous: Option<&HumanSample>,
) -> Result<HumanSample, HumanError> {
    let mut s = HumanSample::zero(parts.time);
    if !parts.time.is_finite() {
        return Err(HumanError::NonFinite);
    }
    for p in parts.poses {
        let Some(seg) = Segment::from_id(p.segment_id) else {
            continue; // props and fingers are not part of the body representation
        };
        let q = f64s(p.quaternion_wxyz);
        let n = libm::sqrt(q.iter().map(|v| v * v).sum::<f64>());
        if !n.is_finite() || (n - 1.0).abs() > 1e-3 {
            return Err(HumanError::NonUnitQuaternion {
                id: p.segment_id,
                norm: n,
            });
        }
        let position = f64s(p.position);
        if !position.iter().all(|v| v.is_finite()) {
            return Err(HumanError::NonFinite);
        }
        s.set_segment(
            seg,
            SegmentPose {
                position,
                orientation: q.map(|v| v / n),
            },
        );
    }
    pose_of(parts.poses, Segment::Pelvis)?;
    for side in Side::BOTH {
        let segs = [
            Segment::upper_leg(side),
            Segment::lower_leg(side),
            Segment::foot(side),
            Segment::toe(side),
        ];
        for seg in segs {
            pose_of(parts.poses, seg)?;
        }
        let i = side.index();
        s.feet[i].position = s.segment(Segment::foot(side)).position;
        s.toes[i].position = s.segment(Segment::toe(side)).position;
        s.legs[i] = match parts.joints {
            Some(j) => {
                let hip = joint_of(j, Segment::Pelvis, Segment::upper_leg(side))?;
                let knee = joint_of(j, Segment::upper_leg(side), Segment::lower_leg(side))?;
                let ankle = joint_of(j, Segment::lower_leg(side), Segment::foot(side))?;
                [hip[2], hip[0], hip[1], knee[2], ankle[2], ankle[0]]
            }
            None => {
                let m = |seg: Segment| rot::quat_to_mat(s.segment(seg).orientation);
                leg_angles_from_orientations(
                    side,
                    &m(Segment::Pelvis),
                    &m(Segment::upper_leg(side)),
                    &m(Segment::lower_leg(side)),
                    &m(Segment::foot(side)),
                )
            }
        };
    }
    if let Some(lin) = parts.linear {
        let vel = |seg: Segment| -> Result<[f64; 3], HumanError> {
            lin.iter()
                .find(|l| l.segment_id == seg.id())
                .map(|l| f64s(l.velocity))
                .ok_or(HumanError::MissingSegment { id: seg.id() })
        };
        for side in Side::BOTH {
            s.feet[side.index()].velocity = vel(Segment::foot(side))?;
            s.toes[side.index()].velocity = vel(Segment::toe(side))?;
        }
        s.velocity_source = VelocitySource::Measured;
    } else if let Some(prev) = previous.filter(|p| p.time < parts.time) {
        let dt = parts.time - prev.time;
        let d =
            |a: [f64; 3], b: [f64; 3]| [(a[0] - b[0]) / dt, (a[1] - b[1]) / dt, (a[2] - b[2]) / dt];
        for i in 0..2 {
            s.feet[i].velocity = d(s.feet[i].position, prev.feet[i].position);
            s.toes[i].velocity = d(s.toes[i].position, prev.toes[i].position);
        }
        s.velocity_source = VelocitySource::BackwardDifference;
    }
    if let Some(c) = parts.com {
        let (velocity, _) = c.velocity_acceleration.unwrap_or(([0.0; 3], [0.0; 3]));
        s.com = Some(PointState {
            position: f64s(c.position),
            velocity: f64s(velocity),
        });
    }
    if !s.is_finite() {
        return Err(HumanError::NonFinite);
    }
    Ok(s)
}
