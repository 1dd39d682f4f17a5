//! `walkmimic kinematics` and `walkmimic model` as a user runs them.
use std::process::Command;

fn walkmimic(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_walkmimic"))
        .args(args)
        .output()
        .expect("run walkmimic");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn kinematics_json_has_the_documented_shape() {
    let (ok, out, err) = walkmimic(&["kinematics", "--q", "0,0,0,0.3,0,0,0,0,0,0.3,0,0", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["robot"], "toro");
    assert_eq!(v["urdf_sha256"].as_str().map(str::len), Some(64));
    assert!((v["mass"].as_f64().unwrap() - 74.689).abs() < 1e-3);
    assert_eq!(v["com"].as_array().unwrap().len(), 3);
    let jc = v["com_jacobian"].as_array().unwrap();
    assert_eq!(jc.len(), 3);
    assert!(jc.iter().all(|r| r.as_array().unwrap().len() == 18));
    for name in ["r_sole", "l_sole", "pelvis"] {
        let f = &v["frames"][name];
        assert_eq!(f["position"].as_array().unwrap().len(), 3, "{name}");
        assert_eq!(f["quaternion_wxyz"].as_array().unwrap().len(), 4, "{name}");
        let j = f["jacobian"].as_array().unwrap();
        assert_eq!(j.len(), 6, "{name}");
        assert!(j.iter().all(|r| r.as_array().unwrap().len() == 18));
    }
    // default base: bent knees lift the soles above z = 0 but the base stays
    // where the zero pose puts it
    let z = v["frames"]["pelvis"]["position"][2].as_f64().unwrap();
    assert!((z - 1.164279056).abs() < 1e-9, "pelvis z {z}");
    let sole_z = v["frames"]["r_sole"]["position"][2].as_f64().unwrap();
    assert!(sole_z > 0.01, "bent knee raises the sole: {sole_z}");
}

#[test]
fn kinematics_with_base_pose() {
    let (ok, out, err) = walkmimic(&[
        "kinematics",
        "--q",
        "0,0,0,0,0,0,0,0,0,0,0,0",
        "--base",
        "1,2,3,0,0,0,1",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let p: Vec<f64> = v["frames"]["pelvis"]["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(p, vec![1.0, 2.0, 3.0]);
    // yaw by pi: the right sole (y < 0 in the body) is at y > 2 in the world
    assert!(v["frames"]["r_sole"]["position"][1].as_f64().unwrap() > 2.0);
}

#[test]
fn kinematics_rejects_bad_input() {
    let (ok, _, err) = walkmimic(&["kinematics", "--q", "0,0,0", "--json"]);
    assert!(!ok);
    assert!(err.contains("12 joint angles"), "{err}");
    let (ok, _, err) = walkmimic(&[
        "kinematics",
        "--q",
        "0,0,0,0,0,0,0,0,0,0,0,0",
        "--base",
        "0,0,1,0,0,0,0",
    ]);
    assert!(!ok);
    assert!(err.contains("quaternion"), "{err}");
    let (ok, _, err) = walkmimic(&["kinematics", "--q", "0,0,0,NaN,0,0,0,0,0,0,0,0"]);
    assert!(!ok);
    assert!(err.contains("joint 3"), "{err}");
}

#[test]
fn model_summary() {
    let (ok, out, err) = walkmimic(&["model"]);
    assert!(ok, "{err}");
    assert!(out.contains("robot toro"));
    assert!(out.contains("r_knee"));
    assert!(out.contains("total mass 74.6891 kg"), "{out}");
    assert!(out.contains("base origin at z = 1.1643 m"), "{out}");
}
