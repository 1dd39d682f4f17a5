//! Every Jacobian against central finite differences of the kinematics
//! itself, at random configurations and velocities (proptest): frame
//! Jacobians (linear and angular), the COM Jacobian, and the centroidal
//! momentum matrix (linear and angular momentum about the COM rebuilt from
//! finite-difference body velocities).
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use walkmimic_core::kinematics::{
    Data, Pose, centroidal_map, forward_kinematics, frame_jacobian, frame_placement,
};
use walkmimic_core::robot::{MODEL, NQ, NV};

const EPS: f64 = 1e-6;
const TOL: f64 = 1e-6;

/// Configuration displaced by `h * v` (base velocity in world axes).
fn displaced(
    base: &Pose,
    q: &SVector<f64, NQ>,
    v: &SVector<f64, NV>,
    h: f64,
) -> (Pose, SVector<f64, NQ>) {
    let lin = Vector3::new(v[0], v[1], v[2]) * h;
    let ang = Vector3::new(v[3], v[4], v[5]) * h;
    let rot = Rotation3::new(ang) * base.rotation;
    let pose = Pose::from_parts(Translation3::from(base.translation.vector + lin), rot);
    let qd = SVector::<f64, NQ>::from_iterator((0..NQ).map(|i| q[i] + h * v[6 + i]));
    (pose, qd)
}

fn angular_velocity(r_minus: &Rotation3<f64>, r_plus: &Rotation3<f64>) -> Vector3<f64> {
    // log map of a tiny rotation: vee((R - Rᵀ)/2) = sin(θ) axis, and
    // sin θ = θ to 1e-12 here (acos-based angle() would lose 8 digits).
    let r = (r_plus * r_minus.inverse()).into_inner();
    Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) / (4.0 * EPS)
}

fn config() -> impl Strategy<Value = (Pose, SVector<f64, NQ>, SVector<f64, NV>)> {
    let q = proptest::collection::vec(0.0..1.0f64, NQ);
    let v = proptest::collection::vec(-1.0..1.0f64, NV);
    let p = proptest::collection::vec(-1.0..1.0f64, 3);
    let r = proptest::collection::vec(-3.0..3.0f64, 3);
    (q, v, p, r).prop_map(|(u, v, p, r)| {
        let q = SVector::<f64, NQ>::from_iterator(
            MODEL
                .joints
                .iter()
                .zip(&u)
                .map(|(j, u)| j.limits.lower + u * (j.limits.upper - j.limits.lower)),
        );
        let base = Pose::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_scaled_axis(Vector3::new(r[0], r[1], r[2])).to_rotation_matrix(),
        );
        (base, q, SVector::<f64, NV>::from_vec(v))
    })
}

fn assert_close(what: &str, got: &Vector3<f64>, want: &Vector3<f64>) {
    let err = (got - want).norm();
    assert!(
        err < TOL,
        "{what}: Jacobian gives {got:?}, finite differences {want:?} (error {err:.2e})"
    );
}

fn world_inertia(r: &Matrix3<f64>, i: &[f64; 6]) -> Matrix3<f64> {
    let m = Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2]);
    r * m * r.transpose()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn jacobians_match_finite_differences((base, q, v) in config()) {
        let mut data: Data<NQ, NV> = Data::new(&MODEL);
        let mut minus: Data<NQ, NV> = Data::new(&MODEL);
        let mut plus: Data<NQ, NV> = Data::new(&MODEL);
        forward_kinematics(&MODEL, &mut data, &base, &q).unwrap();
        centroidal_map(&MODEL, &mut data);
        let (bm, qm) = displaced(&base, &q, &v, -EPS);
        let (bp, qp) = displaced(&base, &q, &v, EPS);
        forward_kinematics(&MODEL, &mut minus, &bm, &qm).unwrap();
        forward_kinematics(&MODEL, &mut plus, &bp, &qp).unwrap();
        centroidal_map(&MODEL, &mut minus);
        centroidal_map(&MODEL, &mut plus);

        // every frame
        let mut jac = SMatrix::<f64, 6, NV>::zeros();
        for (idx, frame) in MODEL.frames.iter().enumerate() {
            frame_jacobian(&MODEL, &data, idx, &mut jac).unwrap();
            let jv = jac * v;
            let (pm, pp) = (
                frame_placement(&MODEL, &minus, idx).unwrap(),
                frame_placement(&MODEL, &plus, idx).unwrap(),
            );
            let lin_fd = (pp.translation.vector - pm.translation.vector) / (2.0 * EPS);
            let ang_fd = angular_velocity(&pm.rotation, &pp.rotation);
            assert_close(&format!("{} linear", frame.name), &jv.fixed_rows::<3>(0).into(), &lin_fd);
            assert_close(&format!("{} angular", frame.name), &jv.fixed_rows::<3>(3).into(), &ang_fd);
        }

        // COM
        let com_fd = (plus.com - minus.com) / (2.0 * EPS);
        assert_close("COM", &(data.j_com * v), &com_fd);

        // centroidal momentum from finite-difference body velocities
        let h = data.a_g * v;
        let mass_body = |i: Option<usize>| match i {
            None => MODEL.base_inertia.mass,
            Some(i) => MODEL.joints[i].inertia.mass,
        };
        let mut lin = Vector3::zeros();
        let mut ang = Vector3::zeros();
        let bodies = std::iter::once(None).chain((0..NQ).map(Some));
        for b in bodies {
            let (cm, cp, c0, rm, rp, r0, inertia) = match b {
                None => (minus.com_base, plus.com_base, data.com_base,
                         minus.world_from_base.rotation, plus.world_from_base.rotation,
                         data.world_from_base.rotation, MODEL.base_inertia.inertia),
                Some(i) => (minus.com_body[i], plus.com_body[i], data.com_body[i],
                            minus.world_from_body[i].rotation, plus.world_from_body[i].rotation,
                            data.world_from_body[i].rotation, MODEL.joints[i].inertia.inertia),
            };
            let m = mass_body(b);
            let cdot = (cp - cm) / (2.0 * EPS);
            let omega = angular_velocity(&rm, &rp);
            lin += cdot * m;
            ang += (c0 - data.com).cross(&cdot) * m + world_inertia(r0.matrix(), &inertia) * omega;
        }
        assert_close("linear momentum", &h.fixed_rows::<3>(0).into(), &lin);
        assert_close("angular momentum about the COM", &h.fixed_rows::<3>(3).into(), &ang);
    }
}

#[test]
fn non_finite_input_is_rejected() {
    use walkmimic_core::kinematics::KinematicsError;
    let mut data: Data<NQ, NV> = Data::new(&MODEL);
    let mut q = SVector::<f64, NQ>::zeros();
    q[3] = f64::NAN;
    assert!(matches!(
        forward_kinematics(&MODEL, &mut data, &Pose::identity(), &q),
        Err(KinematicsError::NonFiniteJoint { joint: 3, .. })
    ));
    let bad = Pose::from_parts(
        Translation3::new(f64::INFINITY, 0.0, 0.0),
        Rotation3::identity(),
    );
    assert_eq!(
        forward_kinematics(&MODEL, &mut data, &bad, &SVector::zeros()),
        Err(KinematicsError::NonFiniteBase)
    );
    let mut jac = SMatrix::<f64, 6, NV>::zeros();
    assert_eq!(
        frame_jacobian(&MODEL, &data, 999, &mut jac),
        Err(KinematicsError::NoSuchFrame { index: 999 })
    );
}
