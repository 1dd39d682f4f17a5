//! The generated MuJoCo model agrees with the controller's model (both come
//! from robots/toro.urdf + toro.toml): mass, the sole frames and the whole
//! body COM at random joint angles and base placements; and its F/T sensors
//! agree with MuJoCo's own contact forces (the sensor ZMP is the centre of
//! pressure) while the robot stands; and every servo stops at its joint's
//! URDF effort limit, where the physics metrics count it as saturated.
//!
//! Run with `cargo test -p walkmimic-tests --features mujoco --test mujoco_model`
//! after `bash host/mujoco-setup.sh`.
use nalgebra::{SVector, Translation3, UnitQuaternion, Vector3};
use walkmimic::joint::JointInterface;
use walkmimic::mujoco::model::{self, PhysicsParams};
use walkmimic::mujoco::robot::MujocoRobot;
use walkmimic::mujoco::run::effort_saturated;
use walkmimic_core::control::balance::zmp_from_wrenches;
use walkmimic_core::control::pose::standing_pose;
use walkmimic_core::kinematics::{Data, Pose, center_of_mass, forward_kinematics, frame_placement};
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

fn robot_at(base: &Pose, q: &[f64; NQ]) -> MujocoRobot {
    let params = PhysicsParams::default();
    let mjcf = model::generate(&model::built_sidecar(), &params).expect("generate the MJCF");
    MujocoRobot::placed(mjcf, params, base, q, 0.001).expect("load the MJCF")
}

/// A deterministic pseudo-random joint vector inside the limits.
fn random_q(seed: u64) -> [f64; NQ] {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut q = [0.0; NQ];
    for (j, joint) in MODEL.joints.iter().enumerate() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (s >> 11) as f64 / (1u64 << 53) as f64;
        let (lo, hi) = (joint.limits.lower, joint.limits.upper);
        q[j] = lo + (hi - lo) * (0.1 + 0.8 * u);
    }
    q
}

#[test]
fn mass_sole_frames_and_com_match_the_controller_model() {
    let params = PhysicsParams::default();
    let mjcf = model::generate(&model::built_sidecar(), &params).expect("generate the MJCF");
    assert!(
        mjcf.notes.is_empty(),
        "TORO has no meshes: {:?}",
        mjcf.notes
    );
    for seed in 0..8u64 {
        let q = random_q(seed);
        let base = Pose::from_parts(
            Translation3::new(0.1 * seed as f64, -0.05, 1.3),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3 * seed as f64).into(),
        );
        let robot = robot_at(&base, &q);
        let mass: f64 = robot.model().body_subtreemass()[0];
        let mut data: Data<NQ, NV> = Data::new(&MODEL);
        forward_kinematics(&MODEL, &mut data, &base, &SVector::from(q)).unwrap();
        center_of_mass(&MODEL, &mut data);
        assert!(
            (mass - data.mass).abs() < 1e-6,
            "MuJoCo mass {mass} vs model {}",
            data.mass
        );
        let c = robot.contact();
        let com = Vector3::from(c.com);
        assert!(
            (com - data.com).norm() < 1e-9,
            "seed {seed}: COM MuJoCo {com:?} vs model {:?}",
            data.com
        );
        for (i, leg) in ROBOT.legs.iter().enumerate() {
            let s = frame_placement(&MODEL, &data, leg.sole_frame).unwrap();
            let p = Vector3::from(c.sole[i]);
            assert!(
                (p - s.translation.vector).norm() < 1e-9,
                "seed {seed} sole {i}: MuJoCo {p:?} vs model {:?}",
                s.translation.vector
            );
            let yaw = s.rotation.matrix()[(1, 0)].atan2(s.rotation.matrix()[(0, 0)]);
            assert!((yaw - c.sole_yaw[i]).abs() < 1e-9);
        }
        let (qm, _) = robot.joints();
        assert_eq!(qm, q);
    }
}

/// TORO in its standing pose (COM 1 m high) after `ticks` of holding it,
/// and the pose's joint angles.
fn standing_robot(ticks: usize) -> (MujocoRobot, [f64; NQ]) {
    let (base, q) = standing_pose(1.0).expect("standing pose");
    let mut robot = robot_at(&base, &q);
    for _ in 0..ticks {
        robot.write(&q).unwrap();
    }
    (robot, q)
}

#[test]
fn sensor_wrenches_agree_with_the_contact_forces_while_standing() {
    // 1 s of holding the pose: the servos settle, the soles carry the weight
    let (mut robot, _) = standing_robot(1000);
    let weight = robot.model().body_subtreemass()[0] * 9.81;
    let c = *robot.contact();
    let sensed = robot.sensor_wrenches();
    let fz: f64 = sensed.iter().map(|w| w.force[2]).sum();
    assert!(
        (fz - weight).abs() < 0.01 * weight,
        "sensed vertical force {fz} N vs weight {weight} N"
    );
    for (i, (s, w)) in sensed.iter().zip(&c.wrench).enumerate() {
        for k in 0..3 {
            assert!(
                (s.force[k] - w.force[k]).abs() < 2.0,
                "foot {i} force {k}: sensor {} vs contacts {}",
                s.force[k],
                w.force[k]
            );
            assert!(
                (s.torque[k] - w.torque[k]).abs() < 0.5,
                "foot {i} torque {k}: sensor {} vs contacts {}",
                s.torque[k],
                w.torque[k]
            );
        }
    }
    let zmp = zmp_from_wrenches(c.sole, sensed, 0.0).expect("loaded");
    let cop = c.cop.expect("in contact");
    assert!(
        ((zmp[0] - cop[0]).powi(2) + (zmp[1] - cop[1]).powi(2)).sqrt() < 1e-3,
        "sensor ZMP {zmp:?} vs centre of pressure {cop:?}"
    );
    // standing still, the ZMP is under the COM
    assert!(
        ((zmp[0] - c.com[0]).powi(2) + (zmp[1] - c.com[1]).powi(2)).sqrt() < 5e-3,
        "ZMP {zmp:?} vs COM {:?}",
        c.com
    );
    // the read() the controller gets carries the same wrenches, in each
    // sole's own axes as a foot sensor measures them (the soles stand flat:
    // nearly the world's)
    let state = robot.read().unwrap();
    let local = robot.sensor_wrenches_sole_axes();
    assert_eq!(state.wrenches, Some(local));
    for (l, w) in local.iter().zip(&sensed) {
        let (nl, nw) = (
            l.force.iter().map(|x| x * x).sum::<f64>().sqrt(),
            w.force.iter().map(|x| x * x).sum::<f64>().sqrt(),
        );
        assert!(
            (nl - nw).abs() < 1e-9 * nw,
            "a rotation keeps |f|: {nl} vs {nw}"
        );
        assert!(
            (l.force[2] - w.force[2]).abs() < 0.01 * w.force[2],
            "{l:?} vs {w:?}"
        );
    }
    assert!(robot.fall().is_none(), "{:?}", robot.fall());
}

#[test]
fn every_servo_stops_at_its_effort_limit() {
    let (mut robot, q) = standing_robot(500);
    let held = robot.servo_torques();
    assert_eq!(
        effort_saturated(&held),
        [false; NQ],
        "standing still: {held:?} N m"
    );
    for j in 0..NQ {
        let limits = MODEL.joints[j].limits;
        // 0.05 rad off the command: five times what the servo needs to
        // reach its limit (kp = effort / 0.01 rad), toward the joint's
        // middle so the command stays inside its range
        let step = if q[j] < (limits.lower + limits.upper) / 2.0 {
            0.05
        } else {
            -0.05
        };
        let mut off = q;
        off[j] += step;
        robot.write(&off).unwrap();
        let torque = robot.servo_torques();
        let name = MODEL.joints[j].name;
        assert!(
            (torque[j].abs() - limits.effort).abs() <= 1e-9 * limits.effort,
            "{name}: servo torque {} N m, effort limit {} N m",
            torque[j],
            limits.effort
        );
        assert!(
            torque[j].signum() == step.signum(),
            "{name}: the servo pushes toward its command"
        );
        let saturated = effort_saturated(&torque);
        assert!(saturated[j], "{name} at its limit is not counted");
        // back to the pose: the robot settles again
        for _ in 0..200 {
            robot.write(&q).unwrap();
        }
        assert_eq!(
            effort_saturated(&robot.servo_torques()),
            [false; NQ],
            "{name}: a servo stays at its limit after the pose is commanded again"
        );
    }
}
