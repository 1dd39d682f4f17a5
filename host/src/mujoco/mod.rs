//! MuJoCo physics (feature `mujoco`): the robot as a dynamics simulator
//! sees it, driven through the same [`crate::joint::JointInterface`] the
//! EtherCAT backend implements.
//!
//! * [`model`]: the MJCF, generated from the URDF + sidecar;
//! * [`robot`]: [`robot::MujocoRobot`], the joint interface (position
//!   servos, encoders, foot F/T sensors, IMU, contacts, falls, pushes);
//! * [`run`]: a simulation on MuJoCo with the physics metrics (falls, ZMP
//!   against the support polygon, contact forces, foot slip);
//! * [`report`], [`cli`]: the physics part of a report and
//!   `walkmimic sim --physics mujoco`;
//! * [`render`]: offscreen snapshots (EGL, Mesa's software renderer is
//!   fine) in a strip, after \[P\] Fig. 5.
//!
//! The library comes from `bash host/mujoco-setup.sh` (PyPI wheel
//! `mujoco==3.17.0`, unpacked into `third_party/mujoco/`).
pub mod cli;
pub mod model;
pub mod render;
pub mod report;
pub mod robot;
pub mod run;

pub use model::{PhysicsParams, ServoGains};
pub use robot::{MujocoRobot, Push};
