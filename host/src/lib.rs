//! # walkmimic (host)
//!
//! The std shell around [`walkmimic_core`]: the command line, and (as the
//! issues land) the real-time thread, the Xsens network reader, recordings,
//! joint interfaces and reports. The host only moves data in and out of the
//! core; it owns every thread and all I/O.
pub mod builtin;
pub mod cli;
#[cfg(feature = "ethercat")]
pub mod ethercat;
pub mod joint;
pub mod lifecycle;
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod mvn_net;
pub mod patterns;
pub mod plant;
pub mod recording;
pub mod report;
pub mod rt;
pub mod safety;
pub mod sim;
