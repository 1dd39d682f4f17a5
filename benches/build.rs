//! With the `mujoco` feature: an rpath to the MuJoCo library of
//! `bash host/mujoco-setup.sh` (`MUJOCO_DYNAMIC_LINK_DIR`, set in
//! `.cargo/config.toml`), so the benchmarks run without `LD_LIBRARY_PATH`.
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    if let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") {
        println!(
            "cargo::rustc-link-arg=-Wl,-rpath,{}",
            std::path::PathBuf::from(dir).display()
        );
    }
}
