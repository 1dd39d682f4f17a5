//! Generates the TALOS model (the second humanoid of the kinematics tests)
//! with walkmimic-codegen when its URDF can be found: `WALKMIMIC_TALOS_URDF`,
//! else `python3 tests/golden/find_talos_urdf.py` (from the PyPI package
//! example-robot-data). When it cannot, the cfg `talos_missing` is set and
//! the TALOS tests fail with the reason.
use std::path::PathBuf;
use std::process::Command;

fn main() {
    mujoco_rpath();
    println!("cargo::rustc-check-cfg=cfg(talos_missing)");
    println!("cargo:rerun-if-env-changed=WALKMIMIC_TALOS_URDF");
    println!("cargo:rerun-if-changed=../robots/talos.toml");
    println!("cargo:rerun-if-changed=golden/find_talos_urdf.py");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR")).join("talos.rs");
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let urdf = match std::env::var_os("WALKMIMIC_TALOS_URDF") {
        Some(p) => Ok(PathBuf::from(p)),
        None => Command::new("python3")
            .arg(manifest.join("golden/find_talos_urdf.py"))
            .output()
            .map_err(|e| format!("cannot run python3: {e}"))
            .and_then(|o| {
                if o.status.success() {
                    Ok(PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
                } else {
                    Err(String::from_utf8_lossy(&o.stderr).trim().to_string())
                }
            }),
    };
    let generated = urdf.and_then(|u| {
        println!("cargo:rerun-if-changed={}", u.display());
        walkmimic_codegen::generate(&manifest.join("../robots/talos.toml"), Some(&u))
            .map(|(src, _)| src)
            .map_err(|e| e.to_string())
    });
    match generated {
        Ok(src) => std::fs::write(out, src).expect("write talos.rs"),
        Err(reason) => {
            std::fs::write(out, "").expect("write talos.rs");
            println!("cargo:rustc-cfg=talos_missing");
            let reason = format!(
                "the TALOS URDF is not available ({reason}); install it with \
                 `pip install example-robot-data==6.0.0` or point WALKMIMIC_TALOS_URDF at talos_reduced.urdf"
            );
            println!(
                "cargo:rustc-env=WALKMIMIC_TALOS_MISSING={}",
                reason.replace('\n', " ")
            );
        }
    }
}

/// With the `mujoco` feature: an rpath to the MuJoCo library of
/// `bash host/mujoco-setup.sh` (`MUJOCO_DYNAMIC_LINK_DIR`, set in
/// `.cargo/config.toml`), so the test binaries run without `LD_LIBRARY_PATH`.
fn mujoco_rpath() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    if let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") {
        println!(
            "cargo::rustc-link-arg=-Wl,-rpath,{}",
            PathBuf::from(dir).display()
        );
    }
}
