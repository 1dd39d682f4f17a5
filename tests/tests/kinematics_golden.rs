//! Kinematics against an independent rigid-body library: golden values
//! computed by pinocchio from the same URDFs (`tests/golden/make_golden.py`,
//! regenerate as described in `tests/golden/README.md`). Positions,
//! orientations, COM, frame Jacobians, the COM Jacobian and the centroidal
//! momentum matrix must agree to 1e-9.
use nalgebra::{Quaternion, SMatrix, SVector, Translation3, UnitQuaternion};
use serde_json::Value;
use walkmimic_core::kinematics::{
    Data, Pose, centroidal_map, forward_kinematics, frame_jacobian, frame_placement,
};
use walkmimic_core::model::Model;

const TOL: f64 = 1e-9;

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("rows").iter().map(nums).collect()
}

fn close(what: &str, case: usize, got: f64, want: f64, worst: &mut f64) {
    let err = (got - want).abs();
    *worst = worst.max(err);
    assert!(
        err <= TOL,
        "case {case}: {what}: got {got:.15}, pinocchio {want:.15} (error {err:.2e})"
    );
}

fn check_matrix<const R: usize>(
    what: &str,
    case: usize,
    got: &SMatrix<f64, R, 18>,
    want: &[Vec<f64>],
    worst: &mut f64,
) {
    assert_eq!(want.len(), R, "{what} rows");
    for (r, row) in want.iter().enumerate() {
        assert_eq!(row.len(), 18, "{what} columns");
        for (c, w) in row.iter().enumerate() {
            close(&format!("{what}[{r}][{c}]"), case, got[(r, c)], *w, worst);
        }
    }
}

/// Compares `model` with the golden file; returns the largest error seen.
fn check_golden(model: &Model<12>, golden_file: &str) -> f64 {
    let path = walkmimic_tests::workspace_root()
        .join("tests/golden")
        .join(golden_file);
    let golden: Value = serde_json::from_str(
        &std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .expect("golden JSON");
    assert_eq!(
        golden["urdf_sha256"].as_str(),
        Some(model.urdf_sha256),
        "{golden_file} was made from another URDF than the model: regenerate it (tests/golden/README.md)"
    );
    let order: Vec<&str> = golden["joint_order"]
        .as_array()
        .expect("joint_order")
        .iter()
        .map(|v| v.as_str().expect("name"))
        .collect();
    let ours: Vec<&str> = model.joints.iter().map(|j| j.name).collect();
    assert_eq!(order, ours, "joint order");
    let cases = golden["cases"].as_array().expect("cases");
    assert!(cases.len() >= 50, "at least 50 configurations");
    let mut data: Data<12, 18> = Data::new(model);
    let mut jac = SMatrix::<f64, 6, 18>::zeros();
    let mut worst: f64 = 0.0;
    for (i, case) in cases.iter().enumerate() {
        let p = nums(&case["base_position"]);
        let qw = nums(&case["base_quaternion_wxyz"]);
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(qw[0], qw[1], qw[2], qw[3]));
        let base = Pose::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            rot.to_rotation_matrix(),
        );
        let q = SVector::<f64, 12>::from_vec(nums(&case["q"]));
        forward_kinematics(model, &mut data, &base, &q).expect("finite configuration");
        centroidal_map(model, &mut data);
        close(
            "mass",
            i,
            data.mass,
            case["mass"].as_f64().expect("mass"),
            &mut worst,
        );
        for (k, w) in nums(&case["com"]).iter().enumerate() {
            close(&format!("com[{k}]"), i, data.com[k], *w, &mut worst);
        }
        check_matrix(
            "com_jacobian",
            i,
            &data.j_com,
            &matrix(&case["com_jacobian"]),
            &mut worst,
        );
        check_matrix(
            "centroidal_matrix",
            i,
            &data.a_g,
            &matrix(&case["centroidal_matrix"]),
            &mut worst,
        );
        let frames = case["frames"].as_object().expect("frames");
        assert!(frames.len() >= 3, "sole frames and base frame");
        for (name, f) in frames {
            let idx = model
                .frame_index(name)
                .unwrap_or_else(|| panic!("frame {name} missing from the model"));
            let pose = frame_placement(model, &data, idx).expect("frame");
            for (k, w) in nums(&f["position"]).iter().enumerate() {
                close(
                    &format!("{name}.position[{k}]"),
                    i,
                    pose.translation.vector[k],
                    *w,
                    &mut worst,
                );
            }
            for (r, row) in matrix(&f["rotation"]).iter().enumerate() {
                for (c, w) in row.iter().enumerate() {
                    close(
                        &format!("{name}.rotation[{r}][{c}]"),
                        i,
                        pose.rotation.matrix()[(r, c)],
                        *w,
                        &mut worst,
                    );
                }
            }
            // The quaternion is the same rotation up to sign.
            let uq = UnitQuaternion::from_rotation_matrix(&pose.rotation);
            let w = nums(&f["quaternion_wxyz"]);
            let s = if uq.w * w[0] + uq.i * w[1] + uq.j * w[2] + uq.k * w[3] < 0.0 {
                -1.0
            } else {
                1.0
            };
            for (k, (g, w)) in [uq.w, uq.i, uq.j, uq.k].iter().zip(&w).enumerate() {
                close(&format!("{name}.quaternion[{k}]"), i, s * g, *w, &mut worst);
            }
            frame_jacobian(model, &data, idx, &mut jac).expect("frame");
            check_matrix(
                &format!("{name}.jacobian"),
                i,
                &jac,
                &matrix(&f["jacobian"]),
                &mut worst,
            );
        }
    }
    worst
}

#[test]
fn toro_matches_pinocchio() {
    let worst = check_golden(&walkmimic_core::robot::MODEL, "toro_kinematics.json");
    eprintln!("TORO: largest difference to pinocchio {worst:.2e}");
}

#[test]
fn talos_matches_pinocchio() {
    #[cfg(talos_missing)]
    panic!("{}", walkmimic_tests::TALOS_MISSING);
    #[cfg(not(talos_missing))]
    {
        use walkmimic_tests::talos;
        // TALOS's hips turn yaw, roll, pitch: another order than TORO's.
        let axes: Vec<[f64; 3]> = talos::MODEL.joints[..3].iter().map(|j| j.axis).collect();
        assert_eq!(
            axes,
            vec![[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        let worst = check_golden(&talos::MODEL, "talos_kinematics.json");
        eprintln!("TALOS: largest difference to pinocchio {worst:.2e}");
    }
}

/// The fact sheet's checks (shared/robots/TORO-FACTS.md).
#[test]
fn toro_fact_sheet() {
    use walkmimic_core::robot::{MODEL, NQ, NV, ROBOT};
    let mut data: Data<NQ, NV> = Data::new(&MODEL);
    forward_kinematics(&MODEL, &mut data, &Pose::identity(), &SVector::zeros()).expect("fk");
    centroidal_map(&MODEL, &mut data);
    assert!((data.mass - 74.69).abs() < 0.005, "mass {}", data.mass);
    for leg in &ROBOT.legs {
        let sole = frame_placement(&MODEL, &data, leg.sole_frame).expect("sole");
        let height = -sole.translation.vector.z;
        // 0.1254789680 + 0.120 + 0.3999000880 + 0.400 + 0.1189, "1.1643" on the sheet
        let expected = 0.1254789680 + 0.120 + 0.3999000880 + 0.400 + 0.1189;
        assert!(
            (height - expected).abs() < 1e-12,
            "pelvis {height} above the sole"
        );
        assert!(
            (height - 1.1643).abs() < 5e-5,
            "pelvis {height} above the sole"
        );
    }
    let com_height = data.com.z + 0.1254789680 + 0.120 + 0.3999000880 + 0.400 + 0.1189;
    assert!(
        (com_height - 1.017).abs() < 0.01,
        "COM {com_height} m above the ground"
    );
    assert!((data.com.x + 0.010).abs() < 0.005, "COM x {}", data.com.x);
}
