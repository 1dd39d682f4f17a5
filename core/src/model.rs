//! The immutable robot model (pinocchio's `Model` half of the Model/Data split).
//!
//! A [`Model`] is a tree of rigid bodies hanging from a floating base. Body 0
//! is the base (the URDF root link, with every link fixed or *held* to it
//! merged in); body `i + 1` is the child of moving joint `i`. The joints are
//! stored in the controller's order (the sidecar's leg order), which is also a
//! topological order: a joint's parent body always comes before it.
//!
//! Everything here is plain data that `walkmimic-codegen` writes as Rust
//! source at build time (see [`crate::robot`]). Nothing is computed when the
//! model is read; kinematic quantities live in [`crate::kinematics::Data`].
//!
//! Conventions: metres, kilograms, radians. A [`Placement`] `a_from_b` maps
//! coordinates in frame `b` to frame `a`: `p_a = R p_b + t`.

/// A rigid transform `a_from_b`, stored as plain arrays so that generated code
/// can build it in a `static` without calling any function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Origin of frame `b` in frame `a`.
    pub translation: [f64; 3],
    /// Rotation matrix, row-major: column `k` is axis `k` of `b` in `a`.
    pub rotation: [[f64; 3]; 3],
}

impl Placement {
    /// The identity placement.
    pub const IDENTITY: Placement = Placement {
        translation: [0.0; 3],
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
}

/// Spatial inertia of one rigid body, in that body's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: [f64; 3],
    /// Rotational inertia about the COM in body axes:
    /// `[ixx, iyy, izz, ixy, ixz, iyz]` (kg m^2).
    pub inertia: [f64; 6],
}

/// How a moving joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about an axis, with position limits.
    Revolute,
    /// Rotation about an axis without position limits (its `lower`/`upper`
    /// are `-inf`/`+inf`).
    Continuous,
}

/// Limits of one joint, from the URDF `<limit>` element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lowest position (rad).
    pub lower: f64,
    /// Highest position (rad).
    pub upper: f64,
    /// Largest speed (rad/s).
    pub velocity: f64,
    /// Largest torque (N m).
    pub effort: f64,
}

/// One moving joint together with the body it carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// URDF joint name.
    pub name: &'static str,
    /// Joint kind.
    pub kind: JointKind,
    /// The body this joint hangs from: `None` for the base, `Some(j)` for the
    /// body carried by joint `j` (always `j` < this joint's index).
    pub parent: Option<usize>,
    /// Placement of the joint frame (at zero angle) in the parent body frame.
    pub parent_from_joint: Placement,
    /// Unit rotation axis in the joint frame.
    pub axis: [f64; 3],
    /// Joint limits.
    pub limits: JointLimits,
    /// Inertia of the body this joint carries, in the joint (= body) frame.
    pub inertia: Inertia,
}

/// A named frame rigidly attached to a body (every URDF link is one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Frame (link) name.
    pub name: &'static str,
    /// Body it is attached to: `None` for the base, `Some(j)` for joint `j`'s body.
    pub body: Option<usize>,
    /// Placement of the frame in its body's frame.
    pub body_from_frame: Placement,
}

/// The kinematic and inertial model of a robot with `NQ` moving joints and a
/// floating base.
#[derive(Clone, Copy, Debug)]
pub struct Model<const NQ: usize> {
    /// Robot name (from the sidecar).
    pub name: &'static str,
    /// Hex sha256 of the URDF file the model was generated from.
    pub urdf_sha256: &'static str,
    /// Name of the base link (the URDF root).
    pub base_link: &'static str,
    /// Inertia of the base body (everything rigidly attached to the root).
    pub base_inertia: Inertia,
    /// Moving joints in controller order.
    pub joints: [Joint; NQ],
    /// Every named frame.
    pub frames: &'static [Frame],
}

impl<const NQ: usize> Model<NQ> {
    /// Index of the frame called `name`, if there is one.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Index of the joint called `name`, if there is one.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Total mass of the robot (kg).
    pub fn total_mass(&self) -> f64 {
        self.joints
            .iter()
            .fold(self.base_inertia.mass, |m, j| m + j.inertia.mass)
    }
}

/// Side of the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// Right side.
    Right,
    /// Left side.
    Left,
}

impl Side {
    /// Both sides, right first (the controller's leg order).
    pub const BOTH: [Side; 2] = [Side::Right, Side::Left];

    /// Index of this side in per-leg arrays (right 0, left 1).
    pub const fn index(self) -> usize {
        match self {
            Side::Right => 0,
            Side::Left => 1,
        }
    }

    /// The other side.
    pub const fn other(self) -> Side {
        match self {
            Side::Right => Side::Left,
            Side::Left => Side::Right,
        }
    }
}

/// One human leg degree of freedom, in the convention of
/// [`crate::human`]: all angles in radians, zero in the anatomical standing
/// pose, signs as named (flexion, abduction, internal rotation, dorsiflexion,
/// inversion positive) and therefore the same on both sides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HumanDof {
    /// Hip flexion (thigh forward) positive.
    HipFlexion,
    /// Hip abduction (thigh away from the midline) positive.
    HipAbduction,
    /// Hip internal rotation (toes turn in) positive.
    HipInternalRotation,
    /// Knee flexion positive.
    KneeFlexion,
    /// Ankle dorsiflexion (toes up) positive.
    AnkleDorsiflexion,
    /// Ankle inversion (sole turns toward the midline) positive.
    AnkleInversion,
}

/// A rectangle in a sole frame's x/y plane: the support area of one foot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoleRect {
    /// Rear (heel) edge, x.
    pub x_min: f64,
    /// Front (toe) edge, x.
    pub x_max: f64,
    /// Right edge, y.
    pub y_min: f64,
    /// Left edge, y.
    pub y_max: f64,
}

impl SoleRect {
    /// The rectangle's middle (x, y) in the sole frame.
    pub fn middle(&self) -> (f64, f64) {
        (
            0.5 * (self.x_min + self.x_max),
            0.5 * (self.y_min + self.y_max),
        )
    }
}

/// How one robot leg joint follows a human joint:
/// `q_robot = sign * q_human + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HumanMapping {
    /// The human degree of freedom.
    pub human: HumanDof,
    /// `+1.0` or `-1.0`.
    pub sign: f64,
    /// Offset in radians.
    pub offset: f64,
}

/// What the controller knows about one leg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// Which side.
    pub side: Side,
    /// Indices of the leg's six joints in [`Model::joints`], hip to ankle.
    pub joints: [usize; 6],
    /// Index of the knee joint.
    pub knee: usize,
    /// Index of the sole frame in [`Model::frames`].
    pub sole_frame: usize,
    /// The sole rectangle in the sole frame.
    pub sole: SoleRect,
}

/// A joint that is not controlled and held at a fixed angle (its body is
/// merged into its parent in the model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldJoint {
    /// URDF joint name.
    pub name: &'static str,
    /// The angle it is held at (rad).
    pub angle: f64,
}

/// The sidecar's information for the controller: what a URDF cannot say.
#[derive(Clone, Copy, Debug)]
pub struct RobotInfo<const NQ: usize> {
    /// Right leg then left leg.
    pub legs: [Leg; 2],
    /// Per joint (controller order): which human angle it follows.
    pub human_map: [HumanMapping; NQ],
    /// The joints held fixed, with their angles.
    pub held: &'static [HeldJoint],
    /// Index of the base link's frame in [`Model::frames`].
    pub base_frame: usize,
}
