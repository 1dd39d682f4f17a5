//! Shared helpers of the walkmimic benchmarks (each bench is a divan binary
//! in `benches/benches/`; run them with `cargo bench -p walkmimic-benches`).
