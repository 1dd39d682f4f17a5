//! Generates the selected robot's model source (see `walkmimic_codegen`).
//! TEMPORARY while the generator is being written: writes an empty file.
fn main() {
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").unwrap()).join("robot.rs");
    std::fs::write(out, "").unwrap();
}
