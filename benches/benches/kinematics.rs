//! One full kinematics update for the selected robot (TORO by default):
//! forward kinematics of every body, the two sole and the pelvis frame
//! Jacobians, the COM Jacobian and the centroidal momentum matrix — what the
//! controller needs each tick — and its parts.
use nalgebra::{SMatrix, SVector, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;
use walkmimic_benches::Sampler;
use walkmimic_core::kinematics::{
    Data, Pose, centroidal_map, com_jacobian, forward_kinematics, frame_jacobian,
};
use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};

fn configuration() -> (Pose, SVector<f64, NQ>) {
    let base = Pose::from_parts(
        Translation3::new(0.1, -0.05, 1.1),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.05, -0.1, 0.3)).to_rotation_matrix(),
    );
    let q = SVector::<f64, NQ>::from_iterator(MODEL.joints.iter().map(|j| {
        let (lo, hi) = (j.limits.lower.max(-1.0), j.limits.upper.min(1.0));
        lo + 0.37 * (hi - lo)
    }));
    (base, q)
}

struct Jacobians {
    sole_r: SMatrix<f64, 6, NV>,
    sole_l: SMatrix<f64, 6, NV>,
    pelvis: SMatrix<f64, 6, NV>,
}

fn full_update(data: &mut Data<NQ, NV>, jac: &mut Jacobians, base: &Pose, q: &SVector<f64, NQ>) {
    forward_kinematics(&MODEL, data, base, q).expect("finite");
    frame_jacobian(&MODEL, data, ROBOT.legs[0].sole_frame, &mut jac.sole_r).expect("frame");
    frame_jacobian(&MODEL, data, ROBOT.legs[1].sole_frame, &mut jac.sole_l).expect("frame");
    frame_jacobian(&MODEL, data, ROBOT.base_frame, &mut jac.pelvis).expect("frame");
    centroidal_map(&MODEL, data); // includes COM and COM Jacobian
}

fn fresh() -> (Data<NQ, NV>, Jacobians) {
    (
        Data::new(&MODEL),
        Jacobians {
            sole_r: SMatrix::zeros(),
            sole_l: SMatrix::zeros(),
            pelvis: SMatrix::zeros(),
        },
    )
}

#[divan::bench]
fn full_kinematics_update(b: divan::Bencher) {
    let (mut data, mut jac) = fresh();
    let (base, q) = configuration();
    b.bench_local(|| full_update(&mut data, &mut jac, black_box(&base), black_box(&q)));
}

#[divan::bench]
fn forward_kinematics_only(b: divan::Bencher) {
    let (mut data, _) = fresh();
    let (base, q) = configuration();
    b.bench_local(|| forward_kinematics(&MODEL, &mut data, black_box(&base), black_box(&q)));
}

#[divan::bench]
fn com_jacobian_only(b: divan::Bencher) {
    let (mut data, _) = fresh();
    let (base, q) = configuration();
    forward_kinematics(&MODEL, &mut data, &base, &q).expect("finite");
    b.bench_local(|| com_jacobian(&MODEL, black_box(&mut data)));
}

#[divan::bench]
fn centroidal_map_only(b: divan::Bencher) {
    let (mut data, _) = fresh();
    let (base, q) = configuration();
    forward_kinematics(&MODEL, &mut data, &base, &q).expect("finite");
    b.bench_local(|| centroidal_map(&MODEL, black_box(&mut data)));
}

fn main() {
    divan::main();
    let (base, q) = configuration();
    let mut s = Sampler::default();
    let (mut data, mut jac) = fresh();
    s.run(
        "full update (FK, 3 frame Jac, COM Jac, A_G)",
        200_000,
        || full_update(&mut data, &mut jac, black_box(&base), black_box(&q)),
    );
    s.run("forward kinematics (13 bodies)", 200_000, || {
        forward_kinematics(&MODEL, &mut data, black_box(&base), black_box(&q))
    });
    s.run("one frame Jacobian", 200_000, || {
        frame_jacobian(
            &MODEL,
            &data,
            ROBOT.legs[0].sole_frame,
            black_box(&mut jac.sole_r),
        )
    });
    s.run("COM + COM Jacobian", 200_000, || {
        com_jacobian(&MODEL, black_box(&mut data))
    });
    s.run("centroidal map (incl. COM Jacobian)", 200_000, || {
        centroidal_map(&MODEL, black_box(&mut data))
    });
    s.print(
        &format!("kinematics of {} (NQ = {NQ}, NV = {NV})", MODEL.name),
        "full update (FK, 3 frame Jac, COM Jac, A_G)",
    );
}
