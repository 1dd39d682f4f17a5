//! Generates the selected robot's model source: a thin call into
//! `walkmimic_codegen` (robot chosen by `WALKMIMIC_ROBOT`, a sidecar path,
//! default `robots/toro.toml`).
fn main() {
    if let Err(e) = walkmimic_codegen::build_script_main() {
        eprintln!("walkmimic-core build: {e}");
        std::process::exit(1);
    }
}
