//! The robot selected at build time.
//!
//! `build.rs` runs `walkmimic-codegen` on the sidecar named by the
//! environment variable `WALKMIMIC_ROBOT` (default `robots/toro.toml`) and
//! the URDF it names; the generated source (stamped with the URDF's sha256)
//! is included here. It defines the sizes [`NQ`] and [`NV`], the
//! [`MODEL`], the controller's [`ROBOT`] information and index constants in
//! [`joints`] and [`frames`].

// The URDF's numbers are data (e.g. a limit of 1.5708 rad), not attempts at π/2.
#![allow(clippy::approx_constant)]

use crate::model::{
    Frame, HeldJoint, HumanDof, HumanMapping, Inertia, Joint, JointKind, JointLimits, Leg, Model,
    Placement, RobotInfo, Side, SoleRect,
};

include!(concat!(env!("OUT_DIR"), "/robot.rs"));
