//! walkmimic-codegen CLI (being written).
fn main() {}
