//! # walkmimic-core
//!
//! The allocation-free control core of walkmimic: a humanoid robot imitates a
//! walking human live (Hu, Ott, Lee: *Online human walking imitation in task
//! and joint space based on quadratic programming*, cited as \[P\]).
//!
//! `#![no_std]` without `alloc`: the compiler proves that nothing here
//! allocates. Every buffer is sized at compile time; capacities that input
//! could exceed return an error.
//!
//! - [`model`]: the immutable robot model types;
//! - [`robot`]: the robot selected at build time (generated from its URDF);
//! - [`kinematics`]: floating-base forward kinematics, Jacobians, COM and
//!   centroidal momentum on caller-owned [`kinematics::Data`].
#![no_std]
#![deny(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod cia402;
pub mod control;
pub mod human;
pub mod kinematics;
pub mod metrics;
pub mod model;
pub mod mvn;
pub mod param;
pub mod pattern;
pub mod qp;
pub mod robot;
