//! URDF + sidecar to Rust source (being written).
