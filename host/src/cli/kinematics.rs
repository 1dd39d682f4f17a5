//! `walkmimic kinematics` (being written).
/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {}
/// Runs it.
pub fn run(_a: Args) -> super::CliResult { Err("walkmimic kinematics: not written yet".into()) }
