//! With the `mujoco` feature: an rpath to the MuJoCo library that
//! `bash host/mujoco-setup.sh` installs (`MUJOCO_DYNAMIC_LINK_DIR`, set in
//! `.cargo/config.toml`), so `walkmimic` runs without `LD_LIBRARY_PATH`, and
//! a clear message when the library is not installed yet.
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo::rerun-if-env-changed=CARGO_FEATURE_MUJOCO");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") else {
        panic!(
            "the `mujoco` feature needs MUJOCO_DYNAMIC_LINK_DIR (set by .cargo/config.toml of \
             the walkmimic workspace); run `bash host/mujoco-setup.sh` first"
        );
    };
    let dir = std::path::PathBuf::from(dir);
    println!(
        "cargo::rerun-if-changed={}",
        dir.join("libmujoco.so").display()
    );
    if !dir.join("libmujoco.so").exists() {
        panic!(
            "the `mujoco` feature needs the MuJoCo 3.17 library in {}: run `bash host/mujoco-setup.sh`",
            dir.display()
        );
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
}
