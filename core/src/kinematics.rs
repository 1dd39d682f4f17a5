//! Floating-base kinematics (being written).
