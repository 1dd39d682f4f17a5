//! `walkmimic_core::human`: the MVN sample -> `HumanSample` conversion and
//! the joint-angle convention (angles built into segment orientations come
//! back out; type-20 angles map as documented; errors are typed).
use proptest::prelude::*;
use walkmimic_core::human::mvn::{MvnParts, from_mvn};
use walkmimic_core::human::rot::{self, Mat3};
use walkmimic_core::human::{
    DOFS, HumanError, Segment, VelocitySource, knee_flexion_from_points,
    leg_angles_from_orientations, leg_line_abduction, leg_orientations_from_angles,
};
use walkmimic_core::model::{HumanDof, Side};
use walkmimic_core::mvn::{CenterOfMass, JointAngleItem, LinearItem, PoseItem};

fn pose(seg: Segment, p: [f64; 3], m: &Mat3) -> PoseItem {
    let q = rot::mat_to_quat(m);
    PoseItem {
        segment_id: seg.id(),
        position: p.map(|v| v as f32),
        quaternion_wxyz: q.map(|v| v as f32),
    }
}

/// A full 23-segment type-02 sample with the given leg angles and pelvis yaw.
fn poses(angles: &[[f64; 6]; 2], yaw: f64) -> Vec<PoseItem> {
    let pelvis = rot::rz(yaw);
    let mut out = Vec::new();
    for seg in Segment::ALL {
        let p = [seg.id() as f64 * 0.01, 0.0, 1.0];
        out.push(pose(seg, p, &pelvis));
    }
    for side in Side::BOTH {
        let (t, s, f) = leg_orientations_from_angles(side, &pelvis, &angles[side.index()]);
        for (seg, m) in [
            (Segment::upper_leg(side), t),
            (Segment::lower_leg(side), s),
            (Segment::foot(side), f),
            (Segment::toe(side), f),
        ] {
            let i = out.iter().position(|p| p.segment_id == seg.id()).unwrap();
            out[i] = pose(seg, [seg.id() as f64 * 0.01, 0.1, 0.5], &m);
        }
    }
    out
}

fn angle() -> impl Strategy<Value = f64> {
    (-60.0f64..60.0).prop_map(f64::to_radians)
}
fn leg() -> impl Strategy<Value = [f64; 6]> {
    (
        angle(),
        angle(),
        angle(),
        (0.0f64..120.0).prop_map(f64::to_radians),
        angle(),
        angle(),
    )
        .prop_map(|(a, b, c, d, e, f)| [a, b, c, d, e, f])
}

proptest! {
    #[test]
    fn angles_built_into_orientations_come_back(r in leg(), l in leg(), yaw in -3.1f64..3.1) {
        let angles = [r, l];
        let p = poses(&angles, yaw);
        let s = from_mvn(&MvnParts { time: 1.0, poses: &p, joints: None, linear: None, com: None }, None).unwrap();
        for side in Side::BOTH {
            for (k, d) in DOFS.iter().enumerate() {
                // f32 quaternions on the wire: about 1e-6 rad.
                prop_assert!((s.angle(side, *d) - angles[side.index()][k]).abs() < 1e-4,
                    "{side:?} {d:?}: {} vs {}", s.angle(side, *d), angles[side.index()][k]);
            }
        }
    }

    #[test]
    fn leg_angles_are_an_inverse(a in leg(), side in prop_oneof![Just(Side::Left), Just(Side::Right)]) {
        let pelvis = rot::ry(0.2);
        let (t, s, f) = leg_orientations_from_angles(side, &pelvis, &a);
        let b = leg_angles_from_orientations(side, &pelvis, &t, &s, &f);
        for k in 0..6 {
            prop_assert!((a[k] - b[k]).abs() < 1e-9);
        }
    }
}

#[test]
fn signs_are_the_same_on_both_sides() {
    // Hip flexion moves the knee forward (+x) on both sides; abduction moves
    // the thigh away from the midline; internal rotation turns the toes in.
    let pelvis = rot::rz(0.0);
    for side in Side::BOTH {
        let lateral = if side == Side::Left { 1.0 } else { -1.0 };
        let dir = |a: [f64; 6]| {
            let (t, _, f) = leg_orientations_from_angles(side, &pelvis, &a);
            let down = [-t[0][2], -t[1][2], -t[2][2]]; // -z of the thigh
            let toes = [f[0][0], f[1][0], f[2][0]]; // x of the foot
            (down, toes)
        };
        let (d, _) = dir([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(d[0] > 0.2, "{side:?} flexion: knee forward {d:?}");
        let (d, _) = dir([0.0, 0.3, 0.0, 0.0, 0.0, 0.0]);
        assert!(
            d[1] * lateral > 0.2,
            "{side:?} abduction: away from midline {d:?}"
        );
        let (_, t) = dir([0.0, 0.0, 0.3, 0.0, 0.0, 0.0]);
        assert!(
            t[1] * lateral < -0.2,
            "{side:?} internal rotation: toes in {t:?}"
        );
        let (_, t) = dir([0.0, 0.0, 0.0, 0.0, 0.3, 0.0]);
        assert!(t[2] > 0.2, "{side:?} dorsiflexion: toes up {t:?}");
        let (t, s, f) =
            leg_orientations_from_angles(side, &pelvis, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.3]);
        let _ = (t, s);
        let sole = [-f[0][2], -f[1][2], -f[2][2]];
        assert!(
            sole[1] * lateral < -0.2,
            "{side:?} inversion: sole toward midline {sole:?}"
        );
    }
}

#[test]
fn type_20_angles_map_onto_the_convention() {
    let p = poses(&[[0.0; 6]; 2], 0.0);
    let j = |ps: Segment, cs: Segment, a: [f32; 3]| JointAngleItem {
        parent_point: ps.id() * 256 + 3,
        child_point: cs.id() * 256 + 1,
        angles_deg: a,
    };
    let joints = vec![
        j(Segment::Pelvis, Segment::RightUpperLeg, [5.0, 6.0, 30.0]),
        j(
            Segment::RightUpperLeg,
            Segment::RightLowerLeg,
            [1.0, 2.0, 45.0],
        ),
        j(
            Segment::RightLowerLeg,
            Segment::RightFoot,
            [7.0, 8.0, -10.0],
        ),
        j(Segment::Pelvis, Segment::LeftUpperLeg, [-5.0, -6.0, 20.0]),
        j(
            Segment::LeftUpperLeg,
            Segment::LeftLowerLeg,
            [0.0, 0.0, 60.0],
        ),
        j(Segment::LeftLowerLeg, Segment::LeftFoot, [3.0, 0.0, 15.0]),
    ];
    let s = from_mvn(
        &MvnParts {
            time: 0.5,
            poses: &p,
            joints: Some(&joints),
            linear: None,
            com: None,
        },
        None,
    )
    .unwrap();
    let deg = |side, d| s.angle(side, d).to_degrees();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-4;
    assert!(close(deg(Side::Right, HumanDof::HipFlexion), 30.0));
    assert!(close(deg(Side::Right, HumanDof::HipAbduction), 5.0));
    assert!(close(deg(Side::Right, HumanDof::HipInternalRotation), 6.0));
    assert!(close(deg(Side::Right, HumanDof::KneeFlexion), 45.0));
    assert!(close(deg(Side::Right, HumanDof::AnkleDorsiflexion), -10.0));
    assert!(close(deg(Side::Right, HumanDof::AnkleInversion), 7.0));
    assert!(close(deg(Side::Left, HumanDof::HipAbduction), -5.0));
    assert!(close(deg(Side::Left, HumanDof::KneeFlexion), 60.0));
    assert!(close(deg(Side::Left, HumanDof::AnkleInversion), 3.0));
    // A missing leg joint is an error, not a silent default.
    let e = from_mvn(
        &MvnParts {
            time: 0.5,
            poses: &p,
            joints: Some(&joints[..5]),
            linear: None,
            com: None,
        },
        None,
    );
    assert_eq!(
        e,
        Err(HumanError::MissingJoint {
            parent_segment: 21,
            child_segment: 22
        })
    );
}

#[test]
fn velocities_come_from_type_21_or_differences() {
    let p0 = poses(&[[0.0; 6]; 2], 0.0);
    let mut p1 = p0.clone();
    for it in p1.iter_mut() {
        it.position[0] += 0.05;
    }
    let a = from_mvn(
        &MvnParts {
            time: 1.0,
            poses: &p0,
            joints: None,
            linear: None,
            com: None,
        },
        None,
    )
    .unwrap();
    assert_eq!(a.velocity_source, VelocitySource::Unknown);
    let b = from_mvn(
        &MvnParts {
            time: 1.1,
            poses: &p1,
            joints: None,
            linear: None,
            com: None,
        },
        Some(&a),
    )
    .unwrap();
    assert_eq!(b.velocity_source, VelocitySource::BackwardDifference);
    for side in Side::BOTH {
        assert!(
            (b.foot(side).velocity[0] - 0.5).abs() < 1e-5,
            "{:?}",
            b.foot(side).velocity
        );
        assert!(b.toe(side).velocity[1].abs() < 1e-6);
    }
    let lin: Vec<LinearItem> = Segment::ALL
        .iter()
        .map(|s| LinearItem {
            segment_id: s.id(),
            position: [0.0; 3],
            velocity: [1.0, 2.0, s.id() as f32],
            acceleration: [0.0; 3],
        })
        .collect();
    let com = CenterOfMass {
        position: [0.1, 0.2, 0.9],
        velocity_acceleration: Some(([1.2, 0.0, 0.0], [0.0; 3])),
    };
    let c = from_mvn(
        &MvnParts {
            time: 1.2,
            poses: &p1,
            joints: None,
            linear: Some(&lin),
            com: Some(&com),
        },
        Some(&b),
    )
    .unwrap();
    assert_eq!(c.velocity_source, VelocitySource::Measured);
    assert_eq!(c.foot(Side::Left).velocity, [1.0, 2.0, 22.0]);
    assert_eq!(c.toe(Side::Right).velocity, [1.0, 2.0, 19.0]);
    let cm = c.com.unwrap();
    assert!((cm.position[2] - 0.9).abs() < 1e-6 && (cm.velocity[0] - 1.2).abs() < 1e-6);
}

#[test]
fn bad_samples_are_typed_errors() {
    let p = poses(&[[0.0; 6]; 2], 0.0);
    let without = |seg: Segment| {
        p.iter()
            .copied()
            .filter(|x| x.segment_id != seg.id())
            .collect::<Vec<_>>()
    };
    let parts = |poses: &[PoseItem]| {
        from_mvn(
            &MvnParts {
                time: 0.0,
                poses,
                joints: None,
                linear: None,
                com: None,
            },
            None,
        )
    };
    assert_eq!(
        parts(&without(Segment::Pelvis)),
        Err(HumanError::MissingSegment { id: 1 })
    );
    assert_eq!(
        parts(&without(Segment::LeftToe)),
        Err(HumanError::MissingSegment { id: 23 })
    );
    // Upper-body segments are optional.
    assert!(parts(&without(Segment::Head)).is_ok());
    let mut q = p.clone();
    q[3].quaternion_wxyz = [0.5, 0.0, 0.0, 0.0];
    assert!(matches!(
        parts(&q),
        Err(HumanError::NonUnitQuaternion { id: 4, .. })
    ));
    let nan = from_mvn(
        &MvnParts {
            time: f64::NAN,
            poses: &p,
            joints: None,
            linear: None,
            com: None,
        },
        None,
    );
    assert_eq!(nan, Err(HumanError::NonFinite));
}

#[test]
fn knee_from_points_is_signed() {
    let hip = [0.0, 0.0, 1.0];
    let knee = [0.0, 0.0, 0.55];
    let left = [0.0, 1.0, 0.0];
    let bent = [-0.3, 0.0, 0.2]; // ankle behind the knee line: flexion
    let hyper = [0.05, 0.0, 0.1]; // ankle slightly in front: hyperextension
    let f = knee_flexion_from_points(hip, knee, bent, left).unwrap();
    assert!(f > 0.5, "{f}");
    let h = knee_flexion_from_points(hip, knee, hyper, left).unwrap();
    assert!(h < 0.0 && h > -0.2, "{h}");
    assert!(knee_flexion_from_points(hip, hip, bent, left).is_none());
}

#[test]
fn segment_ids_and_names_agree_with_the_protocol_sheet() {
    for (i, s) in Segment::ALL.iter().enumerate() {
        assert_eq!(s.id(), i as i32 + 1);
        assert_eq!(Segment::from_id(s.id()), Some(*s));
        assert_eq!(s.name(), walkmimic_core::mvn::SEGMENT_NAMES[i]);
    }
    assert_eq!(Segment::from_id(0), None);
    assert_eq!(Segment::from_id(24), None);
    assert_eq!(Segment::RightUpperLeg.id(), 16);
    assert_eq!(Segment::LeftToe.name(), "LeftToe");
}

proptest! {
    #[test]
    fn the_leg_line_abduction_is_the_roll_first_hip_that_reaches_the_ankle(
        yaw in -3.0f64..3.0,
        tilt in -0.2f64..0.2,
        roll in -0.4f64..0.4,
        pitch in -0.8f64..0.8,
        knee in 0.0f64..1.5,
        left in proptest::bool::ANY,
    ) {
        // A robot leg: hip roll about the pelvis's forward axis first, then
        // the pitch and the knee in the leg's own plane. Whatever the
        // pitch and knee, the line from the hip to the ankle has the roll
        // as its abduction (sign: away from the midline).
        let side = if left { Side::Left } else { Side::Right };
        let sigma = if left { 1.0 } else { -1.0 };
        let pelvis = rot::mat_mul(&rot::rz(yaw), &rot::ry(tilt));
        let hip = [0.3, -0.2, 0.95];
        // thigh 0.45 m, shank 0.42 m, in the leg plane (x forward, z up)
        let (t, sh) = (0.45, 0.42);
        let in_plane = [
            -t * pitch.sin() - sh * (pitch - knee).sin(),
            0.0,
            -t * pitch.cos() - sh * (pitch - knee).cos(),
        ];
        let d = rot::mat_vec(&rot::mat_mul(&pelvis, &rot::rx(sigma * roll)), in_plane);
        let ankle = [hip[0] + d[0], hip[1] + d[1], hip[2] + d[2]];
        let a = leg_line_abduction(side, &pelvis, hip, ankle).expect("the line points down");
        prop_assert!((a - roll).abs() < 1e-9, "{a} vs {roll}");
    }
}

#[test]
fn the_leg_line_differs_from_the_thigh_by_the_knees_frontal_angle() {
    // A knee-in (valgus) leg: the thigh abducted 4 deg, the shank coming
    // back 8 deg towards the midline. The thigh's abduction is +4 deg; the
    // hip-to-ankle line (equal segment lengths) points straight down.
    let pelvis = rot::rz(0.3);
    let (abd, valgus) = (4f64.to_radians(), 8f64.to_radians());
    for (side, sigma) in [(Side::Left, 1.0), (Side::Right, -1.0)] {
        let hip = [0.0, 0.0, 1.0];
        let thigh = [0.0, sigma * 0.45 * abd.sin(), -0.45 * abd.cos()];
        let shank_a = abd - valgus;
        let shank = [0.0, sigma * 0.45 * shank_a.sin(), -0.45 * shank_a.cos()];
        let leg = [
            thigh[0] + shank[0],
            thigh[1] + shank[1],
            thigh[2] + shank[2],
        ];
        let d = rot::mat_vec(&pelvis, leg);
        let ankle = [hip[0] + d[0], hip[1] + d[1], hip[2] + d[2]];
        let a = leg_line_abduction(side, &pelvis, hip, ankle).expect("points down");
        assert!(
            (a - (abd - valgus / 2.0)).abs() < 1e-3,
            "{side:?}: {:.2} deg",
            a.to_degrees()
        );
        // a line that does not point down has no abduction
        assert_eq!(
            leg_line_abduction(side, &pelvis, hip, [0.0, 0.0, 1.2]),
            None
        );
        assert_eq!(leg_line_abduction(side, &pelvis, hip, hip), None);
    }
}
