//! The generator on TORO (golden snapshot of the generated source) and on
//! broken URDFs (each error names the offending element).
use std::path::{Path, PathBuf};
use walkmimic_codegen::{CodegenError, Sidecar, describe_str, generate, sha256_hex};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn toro_urdf() -> String {
    std::fs::read_to_string(root().join("robots/toro.urdf")).expect("robots/toro.urdf")
}

fn toro_sidecar() -> Sidecar {
    Sidecar::read(&root().join("robots/toro.toml")).expect("robots/toro.toml")
}

/// Validates a modified TORO URDF.
fn check(urdf: &str) -> Result<walkmimic_codegen::Description, CodegenError> {
    describe_str(
        &toro_sidecar(),
        urdf,
        Path::new("broken.urdf"),
        sha256_hex(urdf.as_bytes()),
    )
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "pattern {from:?} must occur once"
    );
    text.replacen(from, to, 1)
}

/// The generated source for TORO is the committed snapshot. After an
/// intended change, regenerate it with
/// `WALKMIMIC_UPDATE_SNAPSHOTS=1 cargo test -p walkmimic-codegen`.
#[test]
fn toro_snapshot() {
    let (source, _) = generate(&root().join("robots/toro.toml"), None).expect("TORO generates");
    let snap = root().join("codegen/tests/snapshots/toro.rs.snap");
    if std::env::var_os("WALKMIMIC_UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&snap, &source).expect("write snapshot");
    }
    let want = std::fs::read_to_string(&snap).expect("snapshot exists");
    assert!(source.starts_with("// generated, do not edit\n"));
    let sha = sha256_hex(&std::fs::read(root().join("robots/toro.urdf")).unwrap());
    assert!(
        source.contains(&format!("// urdf sha256: {sha}")),
        "stamped with the URDF hash"
    );
    assert!(
        source == want,
        "generated TORO source differs from codegen/tests/snapshots/toro.rs.snap \
         (if intended, regenerate with WALKMIMIC_UPDATE_SNAPSHOTS=1)"
    );
}

#[test]
fn toro_structure() {
    let d = check(&toro_urdf()).expect("valid");
    assert_eq!(d.joints.len(), 12);
    assert_eq!(d.frames.len(), 30);
    assert_eq!(d.held.len(), 15, "torso, 12 arm, 2 neck joints held");
    assert!((d.total_mass() - 74.68905964).abs() < 1e-8);
    // the trunk, arms and head are merged into the base
    assert!(d.base_links.iter().any(|l| l == "head"));
    // the foot body carries the sole link
    assert_eq!(
        d.joints[5].links,
        vec!["r_foot".to_string(), "r_sole".to_string()]
    );
    assert_eq!(d.joints[3].parent, Some(2));
    assert_eq!(d.joints[6].parent, None);
}

#[test]
fn loop_is_named() {
    // r_shank becomes the child of a second joint: a closed loop
    let urdf = replace_once(
        &toro_urdf(),
        "<link name=\"r_shank\">",
        "<joint name=\"extra\" type=\"fixed\"><parent link=\"l_shank\"/><child link=\"r_shank\"/></joint>\n  <link name=\"r_shank\">",
    );
    let e = check(&urdf).unwrap_err();
    assert!(
        matches!(&e, CodegenError::NotATree { link, .. } if link == "r_shank"),
        "{e}"
    );
    assert!(
        e.to_string().contains("r_shank") && e.to_string().contains("loop"),
        "{e}"
    );
}

#[test]
fn missing_link_is_named() {
    let urdf = replace_once(
        &toro_urdf(),
        "<child link=\"r_shank\"/>",
        "<child link=\"r_shin\"/>",
    );
    let e = check(&urdf).unwrap_err();
    assert_eq!(
        e,
        CodegenError::MissingLink {
            joint: "r_knee".into(),
            role: "child",
            link: "r_shin".into()
        }
    );
    assert!(e.to_string().contains("r_shin"));
}

#[test]
fn unsupported_joint_types_are_named() {
    for kind in ["planar", "floating", "prismatic"] {
        let urdf = replace_once(
            &toro_urdf(),
            "<joint name=\"r_knee\" type=\"revolute\">",
            &format!("<joint name=\"r_knee\" type=\"{kind}\">"),
        );
        let e = check(&urdf).unwrap_err();
        assert!(
            matches!(&e, CodegenError::UnsupportedJoint { joint, kind: k } if joint == "r_knee" && k.contains(kind)),
            "{kind}: {e}"
        );
    }
}

#[test]
fn mimic_leg_joint_is_named() {
    let urdf = replace_once(
        &toro_urdf(),
        "<limit lower=\"0.0\" upper=\"1.8326\" velocity=\"3.0718\" effort=\"165\"/>\n  </joint>\n  <link name=\"r_shank\">",
        "<limit lower=\"0.0\" upper=\"1.8326\" velocity=\"3.0718\" effort=\"165\"/>\n    <mimic joint=\"l_knee\"/>\n  </joint>\n  <link name=\"r_shank\">",
    );
    let e = check(&urdf).unwrap_err();
    assert!(
        matches!(&e, CodegenError::UnsupportedJoint { joint, kind } if joint == "r_knee" && kind.contains("mimic")),
        "{e}"
    );
}

#[test]
fn nan_in_origin_is_named() {
    let urdf = replace_once(
        &toro_urdf(),
        "<child link=\"r_shank\"/>\n    <origin xyz=\"0 0 -0.3999000880\"",
        "<child link=\"r_shank\"/>\n    <origin xyz=\"0 NaN -0.3999000880\"",
    );
    let e = check(&urdf).unwrap_err();
    assert!(
        matches!(&e, CodegenError::NotFinite { element, .. } if element.contains("r_knee") && element.contains("origin")),
        "{e}"
    );
    assert!(e.to_string().contains("NaN"), "{e}");
}

#[test]
fn missing_inertia_on_a_moving_link_is_named() {
    let urdf = replace_once(
        &toro_urdf(),
        "-0.00749 -0.16979\" rpy=\"0 0 0\"/>\n      <mass value=\"5.70354\"/>",
        "-0.00749 -0.16979\" rpy=\"0 0 0\"/>\n      <mass value=\"0\"/>",
    );
    let e = check(&urdf).unwrap_err();
    assert!(
        matches!(&e, CodegenError::MissingInertia { joint, links } if joint == "r_knee" && links.contains("r_shank")),
        "{e}"
    );
}

#[test]
fn unlisted_moving_joint_is_named() {
    let mut sidecar = toro_sidecar();
    sidecar.held.remove("neck_pitch");
    let urdf = toro_urdf();
    let e = describe_str(&sidecar, &urdf, Path::new("toro.urdf"), String::new()).unwrap_err();
    assert!(e.to_string().contains("neck_pitch"), "{e}");
}

#[test]
fn leg_listed_child_first_is_named() {
    let mut sidecar = toro_sidecar();
    sidecar.legs.right.joints.swap(2, 3);
    let e = describe_str(
        &sidecar,
        &toro_urdf(),
        Path::new("toro.urdf"),
        String::new(),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("r_hip_yaw") || e.to_string().contains("r_knee"),
        "{e}"
    );
}

#[test]
fn malformed_xml_is_reported() {
    let e = check("<robot name=\"x\"><link name=\"a\"></robot>").unwrap_err();
    assert!(matches!(e, CodegenError::Urdf { .. }), "{e}");
}
